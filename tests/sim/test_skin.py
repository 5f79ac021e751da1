"""Per-chip skin on real PyBullet contacts: a small sphere probes the taxels.

The probe is a separate PyBullet body placed on a taxel (world pose from the link pose and
`Torso.mount`), pushed 1.5 mm into the surface along the taxel normal. Kinematic probes only run
collision detection (the skin then reads stiffness x depth); physical probes push the sphere
with a force-limited constraint and step the physics (the skin reads the solver force).
"""

from __future__ import annotations

import numpy as np
import pybullet
import pytest

from devrobot.config import PhysicsConfig, SkinConfig
from devrobot.icub import CHIP_SLOTS, SKIN_PARTS, TAXEL_OFFSETS, part_kind
from devrobot.sim.scene import SelfTouchScene
from devrobot.sim.skin import Skin
from devrobot.sim.skin_layout import part_layout

pytestmark = pytest.mark.physics

RADIUS = 0.004  # m, probe sphere
DEPTH = 0.0015  # m, probe penetration
PARKED = (0.0, 0.0, 10.0)

# SPEC 2.2, typed in: always-zero forearm slots (1-based, inclusive) and live hand slots.
FOREARM_DEAD_1BASED = ((193, 204), (217, 252), (265, 288), (325, 336), (361, 384))
HAND_LIVE = (range(0, 60), range(96, 144))
N_CHIPS = {"hand": 9, "forearm": 23}
PORT = {"hand": 192, "forearm": 384}


def skin_module_has_numba() -> bool:
    import devrobot.sim.skin as skin_module

    return skin_module.HAVE_NUMBA


def dead_mask(kind: str) -> np.ndarray:
    """Slots that must always read 0: dead ranges, plus thermal pads 6 and 10 of every chip."""
    dead = np.zeros(PORT[kind], dtype=bool)
    if kind == "forearm":
        for first, last in FOREARM_DEAD_1BASED:
            dead[first - 1 : last] = True
    else:
        dead[:] = True
        for r in HAND_LIVE:
            dead[list(r)] = False
    dead[6::12] = True
    dead[10::12] = True
    return dead


DEAD = {kind: dead_mask(kind) for kind in PORT}
CHIPS = [(part, chip) for part in SKIN_PARTS for chip in range(N_CHIPS[part_kind(part)])]


class Probe:
    """A small sphere in the scene, moved onto taxels."""

    def __init__(self, scene: SelfTouchScene, radius: float = RADIUS, mass: float = 0.002):
        self.scene = scene
        self.radius = radius
        c = scene.backend.client
        shape = c.createCollisionShape(pybullet.GEOM_SPHERE, radius=radius)
        self.body = c.createMultiBody(baseMass=mass, baseCollisionShapeIndex=shape,
                                      basePosition=PARKED)  # fmt: skip
        self.layouts = {part: part_layout(part) for part in SKIN_PARTS}

    def taxel(self, part: str, slot: int) -> tuple[np.ndarray, np.ndarray]:
        """World position and outward normal of one taxel, now."""
        torso = self.scene.torso
        layout = self.layouts[part]
        index, local = torso.mount(layout.links[slot])
        pos, rot = torso.link_world_poses([index])
        frame_rot = rot[0] @ local[:3, :3]
        frame_pos = rot[0] @ local[:3, 3] + pos[0]
        return frame_rot @ layout.positions[slot] + frame_pos, frame_rot @ layout.normals[slot]

    def all_taxels_world(self) -> dict[str, np.ndarray]:
        return {part: np.array([self.taxel(part, s)[0] for s in self.layouts[part].taxel_slots])
                for part in SKIN_PARTS}  # fmt: skip

    def press(self, point, normal, depth: float = DEPTH):
        """Kinematic probe: sphere `depth` into the surface at `point`; returns the contacts."""
        centre = np.asarray(point) + np.asarray(normal) * (self.radius - depth)
        c = self.scene.backend.client
        c.resetBasePositionAndOrientation(self.body, centre.tolist(), (0, 0, 0, 1))
        self.scene.backend.detect_collisions()
        return self.scene.torso.contacts()

    def park(self):
        """Move the probe far away. Always park between two presses: teleporting the sphere
        straight from one taxel to another can leave Bullet's old contact manifold behind
        for a query (a stale point, deep along the old normal)."""
        c = self.scene.backend.client
        c.resetBasePositionAndOrientation(self.body, PARKED, (0, 0, 0, 1))
        c.resetBaseVelocity(self.body, (0, 0, 0), (0, 0, 0))
        self.scene.backend.detect_collisions()
        assert not (self.scene.torso.contacts().body_b == self.body).any()


def centre_slot(part: str, chip: int) -> int:
    return CHIP_SLOTS[part_kind(part)][chip] * 12 + 3


def chip_slots(part: str, chip: int) -> np.ndarray:
    first = CHIP_SLOTS[part_kind(part)][chip] * 12
    return np.arange(first, first + 12)


@pytest.fixture(scope="module")
def rig():
    """Pressure-mode scene (default skin) and icubsim-mode scene, each with a probe."""
    scenes = {
        "pressure": SelfTouchScene(skin=SkinConfig(mode="pressure")),
        "icubsim": SelfTouchScene(skin=SkinConfig(mode="icubsim")),
    }
    probes = {mode: Probe(scene) for mode, scene in scenes.items()}
    torso = scenes["pressure"].torso
    noise_free = Skin(torso, SkinConfig(noise_std=0.0))
    world = probes["pressure"].all_taxels_world()
    yield scenes, probes, noise_free, world
    for scene in scenes.values():
        scene.close()


def assert_dead_slots_zero(ports: dict[str, np.ndarray]) -> None:
    for part, values in ports.items():
        kind = part_kind(part)
        assert values.shape == (PORT[kind],), part
        assert not values[DEAD[kind]].any(), f"{part}: always-zero slot non-zero"


# -- layout --------------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["hand", "forearm"])
def test_right_layout_is_the_left_one_mirrored(kind):
    left, right = part_layout(f"left_{kind}"), part_layout(f"right_{kind}")
    mirror = np.array([1.0, -1.0, 1.0])
    np.testing.assert_array_equal(right.positions, left.positions * mirror)
    np.testing.assert_array_equal(right.normals, left.normals * mirror)
    np.testing.assert_array_equal(right.chip_of_slot, left.chip_of_slot)
    assert right.links == tuple("right_" + n[5:] if n else "" for n in left.links)


@pytest.mark.parametrize("part", SKIN_PARTS)
def test_layout_port_structure(part):
    layout = part_layout(part)
    kind = part_kind(part)
    assert layout.positions.shape == (PORT[kind], 3)
    assert layout.n_chips == N_CHIPS[kind]
    live = layout.chip_of_slot >= 0
    assert live.sum() == 10 * N_CHIPS[kind]
    np.testing.assert_array_equal(live, ~DEAD[kind])
    assert not layout.positions[~live].any() and not layout.normals[~live].any()
    np.testing.assert_allclose(np.linalg.norm(layout.normals[live], axis=1), 1.0)
    for chip in range(N_CHIPS[kind]):
        assert set(np.flatnonzero(layout.chip_of_slot == chip) % 12) == set(TAXEL_OFFSETS)


# -- probes --------------------------------------------------------------------------------------
@pytest.mark.parametrize("part,chip", CHIPS)
def test_centre_probe_activates_the_chip_and_only_its_neighbourhood(rig, part, chip):
    scenes, probes, noise_free, world = rig
    slot = centre_slot(part, chip)
    sigma = scenes["pressure"].skin.config.spread_sigma
    p, n = probes["pressure"].taxel(part, slot)

    # --- pressure mode
    contacts = probes["pressure"].press(p, n)
    assert len(contacts) > 0 and (contacts.body_b == probes["pressure"].body).any()
    assert -contacts.distance.min() == pytest.approx(DEPTH, abs=3e-4)
    touched = noise_free.chips_touched(contacts)
    assert touched[part][chip]
    for q in SKIN_PARTS:  # responders: chips with a taxel within ~3 sigma of the probe
        layout = probes["pressure"].layouts[q]
        near = np.linalg.norm(world[q] - p, axis=1) <= 3.5 * sigma
        allowed = set(layout.chip_of_slot[layout.taxel_slots][near].tolist())
        assert set(np.flatnonzero(touched[q]).tolist()) <= allowed, (q, allowed)
    reading = scenes["pressure"].skin.read(contacts)
    assert_dead_slots_zero(reading.ports)
    values = reading.ports[part]
    live = values[values > 0]
    assert np.array_equal(live, np.rint(live)) and live.min() >= 1 and live.max() <= 255
    assert values[slot] >= values.max() - 4  # the centre is the peak (up to sensor noise)
    clean = noise_free.read(contacts).ports[part]
    assert clean[slot] == clean.max()
    assert (values[chip_slots(part, chip)] > 0).sum() >= 5, "the footprint is not spread"
    for q in SKIN_PARTS:  # untouched chips read exactly zero
        for c in np.flatnonzero(~touched[q]):
            assert not reading.ports[q][chip_slots(q, c)].any()
    probes["pressure"].park()

    # --- icubsim mode: the same probe on the same pose
    contacts = probes["icubsim"].press(*probes["icubsim"].taxel(part, slot))
    reading = scenes["icubsim"].skin.read(contacts)
    assert_dead_slots_zero(reading.ports)
    assert reading.chips_touched[part][chip]
    for q in SKIN_PARTS:
        for c in range(N_CHIPS[part_kind(q)]):
            v = reading.ports[q][chip_slots(q, c)]
            expected = 255.0 if reading.chips_touched[q][c] else 0.0
            np.testing.assert_array_equal(v[list(TAXEL_OFFSETS)], expected)
            assert v[6] == 0 and v[10] == 0
        np.testing.assert_array_equal(reading.chips_touched[q], touched[q])
    probes["icubsim"].park()


@pytest.mark.parametrize("chip", range(32))
def test_mirrored_probes_activate_the_same_chip_on_the_other_side(rig, chip):
    scenes, probes, noise_free, _ = rig
    kind, index = ("hand", chip) if chip < 9 else ("forearm", chip - 9)
    probe = probes["pressure"]
    mirror = np.array([1.0, -1.0, 1.0])
    base = scenes["pressure"].backend.client.getBasePositionAndOrientation(
        scenes["pressure"].torso.body
    )[0]
    assert base[1] == 0.0  # the mirror plane is y = 0
    p, n = probe.taxel(f"left_{kind}", centre_slot(f"left_{kind}", index))
    left = noise_free.read(probe.press(p, n))
    probe.park()
    right = noise_free.read(probe.press(p * mirror, n * mirror))
    probe.park()
    assert left.chips_touched[f"left_{kind}"][index]
    assert right.chips_touched[f"right_{kind}"][index]
    for k in ("hand", "forearm"):
        np.testing.assert_array_equal(right.chips_touched[f"right_{k}"],
                                      left.chips_touched[f"left_{k}"])  # fmt: skip
        assert not left.chips_touched[f"right_{k}"].any()
        assert not right.chips_touched[f"left_{k}"].any()
        np.testing.assert_allclose(right.ports[f"right_{k}"], left.ports[f"left_{k}"], atol=1.0)


@pytest.mark.parametrize("part", SKIN_PARTS)
def test_no_taxel_is_blind(rig, part):
    scenes, probes, noise_free, _ = rig
    probe = probes["pressure"]
    blind = []
    for slot in probe.layouts[part].taxel_slots:
        contacts = probe.press(*probe.taxel(part, slot))
        probe.park()
        reading = noise_free.read(contacts)
        assert_dead_slots_zero(reading.ports)
        if not reading.ports[part][slot] > 0:
            blind.append(int(slot))
    assert not blind, f"{part}: blind taxels at slots {blind}"


@pytest.mark.parametrize("part", SKIN_PARTS)
@pytest.mark.parametrize("mode", ["pressure", "icubsim"])
def test_contact_deeper_than_thickness_is_felt(rig, part, mode):
    scenes, probes, _, _ = rig
    skin = scenes[mode].skin
    probe = probes[mode]
    layout = probe.layouts[part]
    for slot in layout.taxel_slots:
        contacts = probe.press(*probe.taxel(part, slot), depth=skin.config.thickness + 1e-4)
        probe.park()
        reading = skin.read(contacts)
        assert reading.chips_touched[part][layout.chip_of_slot[slot]], (part, slot)
        assert reading.ports[part][slot] > 0, (part, slot)


@pytest.mark.parametrize(
    "config",
    [SkinConfig(stiffness=1.0), SkinConfig(saturation_force=1000.0)],
    ids=["soft", "high_saturation"],
)
def test_contact_deeper_than_thickness_is_felt_for_any_valid_config(rig, config):
    scenes, probes, _, _ = rig
    probe = probes["pressure"]
    skin = Skin(scenes["pressure"].torso, config)
    slot = centre_slot("left_forearm", 0)
    contacts = probe.press(*probe.taxel("left_forearm", slot), depth=1.5 * config.thickness)
    probe.park()
    assert -contacts.distance.min() > config.thickness
    assert skin.chips_touched(contacts)["left_forearm"][0]


# -- nothing touching ----------------------------------------------------------------------------
def test_untouched_skin_reads_zero_and_returns_fresh_arrays(rig):
    scenes, probes, _, _ = rig
    scene, probe = scenes["pressure"], probes["pressure"]
    probe.park()
    first = scene.skin.read(scene.torso.contacts())
    second = scene.skin.read(scene.torso.contacts())
    for part in SKIN_PARTS:
        kind = part_kind(part)
        assert first.ports[part].shape == (PORT[kind],)
        assert not first.ports[part].any()
        assert not first.chips_touched[part].any()
        assert not np.shares_memory(first.ports[part], second.ports[part])
    assert first.touched_part_pairs == set()
    for part in SKIN_PARTS:  # scribbling on one reading must not leak into the next
        first.ports[part][:] = 7.0
        first.chips_touched[part][:] = True
    assert all(not second.ports[p].any() for p in SKIN_PARTS)
    third = scene.skin.read(scene.torso.contacts())
    assert all(not third.ports[p].any() and not third.chips_touched[p].any() for p in SKIN_PARTS)
    # the same after a reading with touch
    touching = scene.skin.read(probe.press(*probe.taxel("left_hand", centre_slot("left_hand", 5))))
    assert touching.ports["left_hand"].any()
    for part in SKIN_PARTS:
        touching.ports[part][:] = 9.0
    probe.park()
    fourth = scene.skin.read(scene.torso.contacts())
    assert all(not fourth.ports[p].any() for p in SKIN_PARTS)


def test_near_but_separated_contacts_are_not_felt():
    """With a large contact threshold PyBullet also reports pairs that are close but apart
    (distance > 0): they must read nothing. Pose: left hand 0.5-3 mm above the right forearm."""
    scene = SelfTouchScene(physics=PhysicsConfig(contact_breaking_threshold=0.08))
    try:
        q = scene.torso.rest_motors_deg.copy()
        q[3:7] = (-62.5, 0, 75, 80)
        q[19:23] = (-60, 30, 75, 60)
        scene.set_configuration(q)
        contacts = scene.contacts()
        assert len(contacts) > 0 and contacts.distance.min() > 0
        reading = scene.read_skin()
        assert all(not v.any() for v in reading.ports.values())
        assert reading.touched_part_pairs == set()
    finally:
        scene.close()


# -- physical probes -----------------------------------------------------------------------------
PHYSICAL = [("left_forearm", 0), ("left_forearm", 12), ("left_hand", 0), ("left_hand", 4),
            ("left_hand", 6), ("right_forearm", 20), ("right_hand", 7)]  # fmt: skip


@pytest.mark.parametrize("part,chip", PHYSICAL)
def test_sphere_pushed_by_a_constraint_is_felt_with_its_force(rig, part, chip):
    scenes, probes, _, world = rig
    scene, probe = scenes["pressure"], probes["pressure"]
    c = scene.backend.client
    scene.set_configuration(scene.torso.rest_motors_deg)
    scene.torso.hold_current()
    slot = centre_slot(part, chip)
    readings = []
    for push in (0.3, 0.9):  # N, constraint force limit
        p, n = probe.taxel(part, slot)
        start = p + n * (probe.radius + 0.001)
        c.resetBasePositionAndOrientation(probe.body, start.tolist(), (0, 0, 0, 1))
        c.resetBaseVelocity(probe.body, (0, 0, 0), (0, 0, 0))
        cid = c.createConstraint(probe.body, -1, -1, -1, pybullet.JOINT_FIXED, (0, 0, 0),
                                 (0, 0, 0), start.tolist())  # fmt: skip
        c.changeConstraint(cid, (p + n * (probe.radius - DEPTH)).tolist(), maxForce=push)
        scene.advance(20)  # 0.25 s
        contacts = scene.contacts()
        mine = contacts.body_b == probe.body
        total = float(contacts.force[mine].sum())
        reading = scene.read_skin()
        c.removeConstraint(cid)
        probe.park()
        scene.set_configuration(scene.torso.rest_motors_deg)
        scene.torso.hold_current()
        # the solver pushes back with about the constraint's force (its ERP-limited share of
        # maxForce once the probe rests on the surface, +- the probe's weight)
        assert mine.any() and 0.5 * push < total < 1.3 * push + 0.05
        assert np.abs(contacts.distance[mine]).max() < 5e-4  # resting on it, not sunk in
        sat = scene.skin.config.saturation_force
        expected = 255.0 * (1.0 - np.exp(-total / sat))
        values = reading.ports[part]
        assert values[slot] == pytest.approx(expected, rel=0.1, abs=4.0)
        assert values[slot] >= values.max() - 4
        assert reading.chips_touched[part][chip]
        sigma = scene.skin.config.spread_sigma
        for q in SKIN_PARTS:
            layout = probe.layouts[q]
            near = np.linalg.norm(world[q] - p, axis=1) <= 3.5 * sigma + 0.002
            allowed = set(layout.chip_of_slot[layout.taxel_slots][near].tolist())
            assert set(np.flatnonzero(reading.chips_touched[q]).tolist()) <= allowed
        assert_dead_slots_zero(reading.ports)
        readings.append(values[slot])
    assert readings[1] > readings[0] + 20  # pressing harder reads higher


# -- compiled kernels vs the numpy reference -----------------------------------------------------
def assert_same_readout(skin: Skin, contacts, monkeypatch) -> np.ndarray:
    """The compiled path (numba) and the numpy reference agree: forces to ~1e-12 relative (they
    differ only in how the 3-term dot products round), readings, chips and pairs exactly.
    Returns the forces."""
    import devrobot.sim.skin as skin_module

    forces = skin.taxel_forces(contacts)
    skin.rng = np.random.default_rng(3)
    reading = skin.read(contacts)
    chips = skin.chips_touched(contacts)
    with monkeypatch.context() as m:
        m.setattr(skin_module, "HAVE_NUMBA", False)
        reference = skin.taxel_forces(contacts)
        skin.rng = np.random.default_rng(3)
        expected = skin.read(contacts)
        expected_chips = skin.chips_touched(contacts)
    np.testing.assert_allclose(forces, reference, rtol=1e-12, atol=1e-12)
    assert np.array_equal(forces == 0, reference == 0)
    for part in SKIN_PARTS:
        np.testing.assert_array_equal(reading.ports[part], expected.ports[part])
        np.testing.assert_array_equal(reading.chips_touched[part], expected.chips_touched[part])
        np.testing.assert_array_equal(chips[part], expected_chips[part])
    assert reading.touched_part_pairs == expected.touched_part_pairs
    return forces


@pytest.mark.skipif(not skin_module_has_numba(), reason="numba not installed")
@pytest.mark.parametrize("mode", ["pressure", "icubsim"])
def test_compiled_readout_matches_the_numpy_reference_on_probes(rig, mode, monkeypatch):
    scenes, probes, _, _ = rig
    scene, probe = scenes[mode], probes[mode]
    for part, chip in [("left_hand", 4), ("left_forearm", 12), ("right_hand", 0),
                       ("right_forearm", 20)]:  # fmt: skip
        contacts = probe.press(*probe.taxel(part, centre_slot(part, chip)))
        forces = assert_same_readout(scene.skin, contacts, monkeypatch)
        assert forces.any()
        assert ("external", part) in scene.skin.touched_part_pairs(contacts)
        probe.park()


@pytest.mark.skipif(not skin_module_has_numba(), reason="numba not installed")
def test_compiled_readout_matches_the_numpy_reference_on_self_contact(monkeypatch):
    """Hands pressed together and forearms on the chest: skin links on both sides A and B."""
    scene = SelfTouchScene(skin=SkinConfig(mode="pressure"))
    try:
        target = scene.torso.rest_motors_deg.copy()
        target[3:7] = (0.0, 0.0, 80.0, 106.0)
        target[19:23] = (0.0, 10.0, 80.0, 106.0)
        scene.torso.set_position_targets(target, max_velocity_deg=60.0)
        seen_b_side = False
        for _ in range(12):
            scene.advance(20)
            contacts = scene.torso.contacts()
            seen_b_side |= bool(np.isin(contacts.link_b, list(scene.skin.link_taxels)).any())
            assert_same_readout(scene.skin, contacts, monkeypatch)
        assert seen_b_side and len(scene.skin.touched_part_pairs(contacts)) >= 3
        # arrays of other dtypes than PyBullet's go the numpy way, with the same result
        from devrobot.sim.torso import ContactArrays

        narrow = ContactArrays(
            *(a.astype(np.int32) for a in (contacts.body_a, contacts.body_b,
                                           contacts.link_a, contacts.link_b)),
            contacts.position_a, contacts.position_b, contacts.normal_on_b, contacts.distance,
            contacts.force,
        )  # fmt: skip
        forces = scene.skin.taxel_forces(contacts)
        np.testing.assert_allclose(scene.skin.taxel_forces(narrow), forces, rtol=1e-12, atol=1e-12)
        assert scene.skin.touched_part_pairs(narrow) == scene.skin.touched_part_pairs(contacts)
    finally:
        scene.close()
