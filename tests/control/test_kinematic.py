"""Kinematic sampling: swept random-step moves that stop at first contact.

Scene as in a kinematic session: `PhysicsConfig(contact_breaking_threshold=0.08)` and a query
threshold of 0.08 m. Ground truth for "would it interpenetrate" comes from sampling the
joint-space segment densely with teleport + collision query, independently of the sweep.
"""

from __future__ import annotations

import numpy as np
import pytest

from devrobot.config import KinematicConfig, PhysicsConfig, RandomStepConfig
from devrobot.control.kinematic import KinematicSampler
from devrobot.sim.scene import SelfTouchScene

pytestmark = pytest.mark.physics

THRESHOLD = 0.08
CONFIG = KinematicConfig()
LEFT, RIGHT = 3, 19


def make_scene() -> SelfTouchScene:
    return SelfTouchScene(physics=PhysicsConfig(contact_breaking_threshold=THRESHOLD))


@pytest.fixture(scope="module")
def scene():
    s = make_scene()
    yield s
    s.close()


def sampler(scene, seed: int = 0) -> KinematicSampler:
    return KinematicSampler(scene, CONFIG, RandomStepConfig(), np.random.default_rng(seed))


def pose(scene, left=(), right=()) -> np.ndarray:
    q = scene.torso.rest_motors_deg.copy()
    q[LEFT : LEFT + len(left)] = left
    q[RIGHT : RIGHT + len(right)] = right
    return q


def depth_at(scene, q) -> float:
    scene.set_configuration(q)
    return scene.max_penetration()


def penetrating_pairs(scene) -> set[tuple[int, int]]:
    ids, distance = scene.contact_distances()
    return {(int(a), int(b)) for a, b in ids[distance < 0][:, 2:]}


def dense_depths(scene, q0, q1, s_max: float = 1.0, n: int = 1001) -> tuple[np.ndarray, np.ndarray]:
    s = np.linspace(0.0, s_max, n)
    return s, np.array([depth_at(scene, q0 + x * (q1 - q0)) for x in s])


def check_stop(scene, q0, q1, result) -> None:
    """The sweep stopped at a new contact, within max_depth, and never went deeper before."""
    assert result.reason in ("contact", "depth")
    assert 0.0 < result.s < 1.0
    np.testing.assert_allclose(result.motors_deg, q0 + result.s * (q1 - q0), atol=1e-9)
    scene.set_configuration(q0)
    before = penetrating_pairs(scene)
    scene.set_configuration(result.motors_deg)
    assert 0.0 < scene.max_penetration() <= CONFIG.max_depth
    assert result.depth == pytest.approx(scene.max_penetration())
    assert penetrating_pairs(scene) - before, "no new pair in contact where it stopped"
    s, depth = dense_depths(scene, q0, q1, result.s)
    assert depth.max() <= CONFIG.max_depth + 1e-9, "went deeper than max_depth before stopping"


# -- the random walk -----------------------------------------------------------------------------
def test_walk_records_only_shallow_configurations_and_feels_its_stops(scene):
    ks = sampler(scene, seed=3)
    proposed = []
    walk_next = ks.walk.next_targets

    def spy(clip):
        proposed.append(walk_next(clip).copy())
        return proposed[-1]

    ks.walk.next_targets = spy
    ks.reset()
    stops = felt = 0
    for _ in range(300):
        q0 = ks.current.copy()
        redrawn = ks.redrawn
        result = ks.next_sample()
        q1 = proposed[-1]
        depth = scene.max_penetration()
        assert depth <= CONFIG.max_depth + 1e-12
        assert result.depth == pytest.approx(depth)
        # the scene is left at the recorded configuration
        np.testing.assert_allclose(scene.torso.motor_positions_deg(), result.motors_deg,
                                   atol=1e-9)  # fmt: skip
        np.testing.assert_array_equal(ks.current, result.motors_deg)
        if result.reason == "target":
            if ks.redrawn == redrawn:  # a redrawn restart pose replaces the proposal
                np.testing.assert_array_equal(result.motors_deg, q1)
            np.testing.assert_array_equal(result.motors_deg, ks.walk.targets)
            continue
        assert result.reason in ("contact", "depth")
        np.testing.assert_allclose(result.motors_deg, q0 + result.s * (q1 - q0), atol=1e-9)
        assert 0.0 <= result.s <= 1.0  # s = 1: the target itself is a (shallow) contact
        if result.reason == "contact":
            assert depth > 0.0
        stops += 1
        touched = scene.chips_touched()
        if any(v.any() for v in touched.values()):
            felt += 1
            assert scene.read_skin().touched_part_pairs
    assert stops >= 30, f"only {stops} of 300 moves stopped on contact"
    assert felt >= 0.5 * stops, f"only {felt} of {stops} contact stops read touch"


def test_same_seed_same_sequence(scene):
    def run(s, seed):
        ks = sampler(s, seed)
        ks.reset()
        out = []
        for _ in range(150):
            r = ks.next_sample()
            out.append((r.reason, r.s, r.depth, r.checks, r.motors_deg.copy()))
        return out

    other = make_scene()
    try:
        a, b, c = run(scene, 5), run(other, 5), run(scene, 6)
    finally:
        other.close()
    for x, y in zip(a, b, strict=True):
        assert x[:4] == y[:4]
        np.testing.assert_array_equal(x[4], y[4])
    assert any(x[0] != z[0] or not np.array_equal(x[4], z[4]) for x, z in zip(a, c))


# -- the stopping rule ---------------------------------------------------------------------------
def test_sweep_into_the_torso_stops_at_first_contact(scene):
    q0 = pose(scene, (0, 10, 0, 90))  # forearm forward
    q1 = pose(scene, (0, 10, 80, 90))  # forearm swung 6 cm deep into the chest
    assert depth_at(scene, q0) == 0.0
    assert depth_at(scene, q1) > 0.04
    result = sampler(scene).sweep(q0, q1)
    check_stop(scene, q0, q1, result)
    scene.set_configuration(result.motors_deg)
    assert ("left_forearm", "torso") in scene.read_skin().touched_part_pairs
    assert scene.chips_touched()["left_forearm"].any()


# The left hand, forearm swung inward, sweeps down past the right forearm held across the chest:
# start and end contact-free, 2.6 cm deep in the middle.
FOREARM_CROSSING = (((-90, 0, 75, 80), (-60, 30, 75, 60)), ((-25, 0, 75, 80), (-60, 30, 75, 60)))
# The same kind of move past the right hand: a thinner obstacle (1 cm deep, 9 % of the path).
HAND_CROSSING = (((-85, 20, 65, 60), (-50, 30, 75, 65)), ((-30, 20, 65, 60), (-50, 30, 75, 65)))


def crossing(scene, case) -> tuple[np.ndarray, np.ndarray]:
    (l0, r0), (l1, r1) = case
    return pose(scene, l0, r0), pose(scene, l1, r1)


@pytest.mark.parametrize("case", [FOREARM_CROSSING, HAND_CROSSING], ids=["forearm", "hand"])
def test_crossing_cases_are_thin_obstacles_between_free_ends(scene, case):
    q0, q1 = crossing(scene, case)
    for q in (q0, q1):
        scene.set_configuration(q)
        _, distance = scene.contact_distances()
        assert not (distance < 0).any()
    s, depth = dense_depths(scene, q0, q1, n=401)
    assert depth.max() > 0.005
    assert (depth > 0).mean() < 0.4  # contact only over a stretch in the middle
    scene.set_configuration(q0 + s[depth.argmax()] * (q1 - q0))
    pairs = scene.read_skin().touched_part_pairs
    assert pairs and all(a.startswith("left_") and b.startswith("right_") for a, b in pairs)


def test_sweep_does_not_tunnel_through_the_other_forearm(scene):
    q0, q1 = crossing(scene, FOREARM_CROSSING)
    result = sampler(scene).sweep(q0, q1)
    check_stop(scene, q0, q1, result)
    scene.set_configuration(result.motors_deg)
    assert ("left_hand", "right_forearm") in scene.read_skin().touched_part_pairs


def test_sweep_does_not_tunnel_through_the_other_hand(scene):
    q0, q1 = crossing(scene, HAND_CROSSING)
    result = sampler(scene).sweep(q0, q1)
    check_stop(scene, q0, q1, result)


def taxels_world(scene) -> np.ndarray:
    skin, torso = scene.skin, scene.torso
    links = sorted(skin.link_taxels)
    pos, rot = torso.link_world_poses(links)
    out = np.zeros_like(skin.taxel_position)
    for k, link in enumerate(links):
        sl = skin.link_taxels[link]
        out[sl] = skin.taxel_position[sl] @ rot[k].T + pos[k]
    return out


def test_sweep_steps_at_most_sweep_step_when_nothing_is_near(scene):
    ks = sampler(scene)
    checked = []
    probe = ks._probe

    def spy(joint_rad):
        checked.append(scene.torso.joint_rad_to_motor_deg(joint_rad))
        return probe(joint_rad)

    ks._probe = spy
    q0 = scene.torso.rest_motors_deg.copy()
    q1 = q0.copy()
    q1[LEFT] = -60.0  # left arm swings forward through free space
    s, depth = dense_depths(scene, q0, q1, n=101)
    assert not depth.any()
    assert ks.sweep(q0, q1).reason == "target"
    travel = []
    for a, b in zip(checked, checked[1:]):
        scene.set_configuration(a)
        pa = taxels_world(scene)
        scene.set_configuration(b)
        travel.append(float(np.linalg.norm(taxels_world(scene) - pa, axis=1).max()))
    assert max(travel) <= CONFIG.sweep_step * 1.05, f"taxels moved {max(travel):.3f} m"
