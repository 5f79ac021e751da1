"""The 13-servo tendon-driven hand (seed 004): its description and URDF, then real physics in a
`GraspScene` (marked `physics`): the underactuated fingers curl proximal-first and wrap past a
blocked phalanx, tendons only pull, a closed grasp holds an object for 10 s and through the
experiment's tilt test while an open hand drops it, pads feel what presses them, joint stops
hold, and a seed gives the same readings.

Frames: palm face up, fingers along +x, flexion turns a fingertip towards +z (`tendon13`).
Sizes are kept small (a few simulated seconds in all) so that the file runs in seconds."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from devrobot.sim._bullet import pybullet
from devrobot.sim.grasp_scene import MOUNT_XYZ, GraspScene, hand_reach
from devrobot.sim.hands.builder import hand_model, hand_urdf, urdf_file

FINGERS = ("thumb", "index", "middle", "ring", "little")
EXTENSOR_SHARE = -0.45  # extensor target per flexor degree: it pays out as the finger closes
HOLD_TOLERANCE = 0.02  # m: the learning experiment's holding test (GraspSchedule.hold_tolerance)
TILT_DEG = 30.0  # the holding test's tilt, reached in 10 control steps and held for 25 (2 s)


@pytest.fixture(scope="module")
def model():
    return hand_model("tendon13")


def finger_targets(angle: float, fingers=FINGERS) -> dict[str, float]:
    """Flexors at `angle` deg, extensors paying out at EXTENSOR_SHARE x angle."""
    out = {f"{f}_flexor": angle for f in fingers}
    out.update({f"{f}_extensor": EXTENSOR_SHARE * angle for f in fingers})
    return out


def close_hand(scene: GraspScene, top: float = 160.0, step: float = 10.0) -> None:
    """Ramp every flexor by `step` deg per control step (0.08 s) up to `top`."""
    angle = 0.0
    while angle < top:
        angle = min(top, angle + step)
        scene.hand.set_servo_targets(finger_targets(angle))
        scene.advance(1)


def tilt_test(scene: GraspScene) -> np.ndarray:
    """The experiment's holding test: tilt the palm +30 deg (fingertips down) in 10 control
    steps, hold 25 (2 s); returns the object's palm-frame position (m) at the end."""
    for k in range(10):
        scene.hand.set_tilt(TILT_DEG * (k + 1) / 10)
        scene.advance(1)
    scene.advance(25)
    return scene.object_in_palm_frame()


def joint_states(scene: GraspScene) -> tuple[np.ndarray, np.ndarray]:
    """(angles rad, speeds rad/s) of the tendon-driven joints, in the drive's order."""
    states = scene.backend.client.getJointStates(scene.hand.body, scene.hand.tendon_joint_ids)
    return np.array([s[0] for s in states]), np.array([s[1] for s in states])


# -- the description and its URDF -----------------------------------------------------------------
def test_committed_urdf_is_the_generated_one(model):
    path = urdf_file("tendon13")
    assert path.read_text() == hand_urdf(model), (
        f"{path} differs from the description: run `python -m devrobot.sim.hands.builder`"
    )


def test_every_link_and_joint_is_named_once(model):
    text = hand_urdf(model)
    links = re.findall(r'<link name="([^"]*)"', text)
    joints = re.findall(r'<joint name="([^"]*)"', text)
    assert all(links) and all(joints)
    assert len(set(links)) == len(links) and len(set(joints)) == len(joints)
    assert set(links) == {link.name for link in model.body.links}
    assert set(joints) == {j.name for j in model.body.joints}
    assert links[0] == "mount" and "rig_tilt" in joints


def test_thirteen_servos_thirteen_tendons_twenty_sensors(model):
    assert len(model.servos) == 13 and all(s.kind == "tendon" for s in model.servos)
    assert len(model.tendons) == 13
    assert sorted(t.servo for t in model.tendons) == sorted(model.servo_names)  # one each
    assert len(model.pads) == 15 and len(model.bends) == 5
    assert len(model.pads) + len(model.bends) == 20  # Table I
    pads = model.pad_names
    assert pads.count("palm") == 1
    assert sorted(p for p in pads if p.endswith("_tip")) == sorted(f"{f}_tip" for f in FINGERS)
    assert sum(p.startswith("back_") for p in pads) == 5
    middles = sorted(p for p in pads if p.endswith("_middle") and not p.startswith("back_"))
    assert middles == sorted(f"{f}_middle" for f in FINGERS if f != "thumb")
    assert [b.name for b in model.bends] == [f"{f}_bend" for f in FINGERS]
    assert all(b.range_deg == (0.0, 90.0) for b in model.bends)
    assert len(model.fingers) == 5 and len(model.tendon_joints) == 17  # underactuated


def test_port_names(model):
    assert model.ports() == {
        "bend": "/tendonHand/bend:o",
        "pressure": "/tendonHand/pressure:o",
        "motors": "/tendonHand/motors/state:o",
    }


# -- real physics ---------------------------------------------------------------------------------
@pytest.fixture
def scene():
    s = GraspScene()
    s.step_physics(30)  # 0.1 s: the open hand settles on its stops
    yield s
    s.close()


@pytest.mark.physics
def test_free_finger_curls_proximal_first(scene):
    """Pull every flexor (extensors released): in each finger the proximal joint passes 10 deg
    first and the distal one last (the distal springs' preload is the larger)."""
    hand = scene.hand
    chains = {f: [f"{f}_mcp", f"{f}_pip", f"{f}_dip"] for f in FINGERS[1:]}
    chains["thumb"] = ["thumb_mcp", "thumb_ip"]
    names = [j for chain in chains.values() for j in chain]
    hand.set_servo_targets(finger_targets(160.0))
    first: dict[str, int] = {}
    for step in range(150):  # 0.5 s
        scene.step_physics(1)
        angles = np.degrees(hand.joint_angles(names))
        for name, deg in zip(names, angles):
            if deg > 10.0 and name not in first:
                first[name] = step
    for finger, chain in chains.items():
        assert all(j in first for j in chain), (finger, first)
        order = [first[j] for j in chain]
        assert order == sorted(order) and order[0] < order[-1], (finger, dict(zip(chain, order)))


@pytest.mark.physics
def test_blocked_proximal_phalanx_lets_the_distal_ones_wrap(scene):
    """A fixed box over the index's proximal phalanx: its MCP stays small while the PIP and DIP
    flex far on (underactuation); the free middle finger, pulled alike, closes at the MCP."""
    c = scene.backend.client
    palm_xyz, rot = scene.hand.palm_pose()
    # palm frame: the proximal phalanx spans x 0.090-0.134 m at y 0.027, top face z 0.008
    centre, half = np.array([0.111, 0.027, 0.020]), [0.017, 0.009, 0.010]
    shape = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
    c.createMultiBody(0.0, shape, basePosition=(palm_xyz + rot @ centre).tolist())
    scene.hand.set_servo_targets(finger_targets(200.0, ("index", "middle")))
    scene.advance(8)  # 0.64 s
    index = np.degrees(scene.hand.joint_angles(["index_mcp", "index_pip", "index_dip"]))
    middle = np.degrees(scene.hand.joint_angles(["middle_mcp", "middle_pip", "middle_dip"]))
    assert index[0] < 6.0, index
    assert index[1] > 50.0 and index[2] > 25.0, index
    assert middle[0] > 60.0, middle
    assert scene.is_healthy() == ""


@pytest.mark.physics
def test_close_open_cycle_tendons_only_pull_and_torques_stay_finite(scene, model):
    """Every servo (flexors, extensors, spreads, opposition) through a close / open cycle,
    checked every physics step: tensions >= 0 and <= the stall tension, torques finite and
    within what the tendons, springs and dampers can make, the physics healthy."""
    hand = scene.hand
    a = hand.drive.arrays
    bound = np.abs(a.max_arm()).T @ a.stall_tension + a.spring * np.pi + a.damping * 200.0
    taut_seen = np.zeros(a.n_tendons, dtype=bool)
    peak = np.zeros(a.n_tendons)
    plan = [finger_targets(200.0) | {"index_spread": 120.0, "little_spread": 120.0,
                                     "thumb_opposition": 120.0}]  # fmt: skip
    plan.append(dict(model.open_servo_deg))
    for targets in plan:
        hand.set_servo_targets(targets)
        for _ in range(10):  # 0.8 s each way
            for _ in range(scene.control_steps):
                scene.step_physics(1)
                tension, torque = hand.drive.tension, hand.drive.torque
                assert (tension >= 0.0).all() and (tension <= a.stall_tension + 1e-9).all()
                assert np.isfinite(torque).all() and (np.abs(torque) <= bound).all()
                taut_seen |= tension > 0.3
                peak = np.maximum(peak, tension)
            assert scene.is_healthy() == ""
    assert taut_seen.all(), str(dict(zip([t.name for t in model.tendons], peak.round(2).tolist())))
    flexors = [t.name.endswith("_flexor") for t in model.tendons]
    assert (hand.drive.tension[flexors] < 0.1).all()  # open again: the flexors hang loose


@pytest.fixture(scope="module")
def held():
    """sphere-60 on the palm, every finger closed on it (10 deg per control step up to 160 deg,
    extensors at -0.45 x), 10 s of holding, then the holding test; what happened, as figures."""
    s = GraspScene(sensor_rng=np.random.default_rng(0))
    try:
        s.step_physics(30)
        s.place_object("sphere-60")
        s.advance(12)
        close_hand(s)
        s.advance(6)
        out = {"start": s.object_in_palm_frame(), "contacts_closed": s.object_contacts()}
        s.advance(round(10.0 / s.control_dt) - 13)  # to 10 s of holding in all
        q_before, _ = joint_states(s)
        s.advance(12)  # the last second, sampled every physics step
        speeds = []
        for _ in range(s.control_steps):
            s.step_physics(1)
            speeds.append(joint_states(s)[1])
        q_end, _ = joint_states(s)
        out.update(
            held_s=s.time, end=s.object_in_palm_frame(), health=s.is_healthy(),
            drift_deg=np.degrees(np.abs(q_end - q_before)), speeds=np.abs(np.array(speeds)),
            reading=s.read_sensors(),
        )  # fmt: skip
        out["tilted"] = tilt_test(s)
        out["contacts_tilted"] = s.object_contacts()
        out["health_tilted"] = s.is_healthy()
        yield out
    finally:
        s.close()


@pytest.mark.physics
def test_ten_second_hold_is_stable(held):
    assert held["contacts_closed"] >= 4  # palm and several fingers touch the ball
    moved = np.linalg.norm(held["end"] - held["start"])
    assert moved < 0.005, f"the held object moved {moved * 1000:.1f} mm in 10 s"
    assert held["health"] == ""
    # at the end the fingers are still: no joint moved 1 deg over the last second, and the
    # mean speed of each joint over the last control step is small (what remains is contact
    # jitter of a few tenths of a degree, not motion)
    assert held["drift_deg"].max() < 1.0, held["drift_deg"].round(2)
    assert held["speeds"].mean(axis=0).max() < 0.5
    assert held["speeds"].max() < 5.0
    assert held["reading"].pressure[0] > 100  # the ball still presses the palm


@pytest.mark.physics
def test_tilt_keeps_the_closed_grasp_but_drops_from_the_open_hand(held):
    """The success test of the learning experiment must discriminate: +30 deg of tilt
    (fingertips down) moves the grasped ball less than the tolerance; from the open hand the
    same ball rolls away."""
    kept = np.linalg.norm(held["tilted"] - held["start"])
    assert kept < HOLD_TOLERANCE, f"closed grasp: the ball moved {kept * 1000:.1f} mm"
    assert held["contacts_tilted"] >= 3 and held["health_tilted"] == ""
    with GraspScene() as s:
        s.step_physics(30)
        s.place_object("sphere-60")
        s.advance(12)
        start = s.object_in_palm_frame()
        end = tilt_test(s)
        assert np.linalg.norm(end - start) > 5 * HOLD_TOLERANCE, end - start
        assert s.object_contacts() == 0  # it left the hand


@pytest.mark.physics
def test_pad_lights_when_pressed(model):
    """A ball on the palm: the palm pad reads its weight (force within 2 % of m g) and counts
    far above the noise (2 counts); the back-of-hand pads read noise only; a heavier ball reads
    more. Counts are integers in [0, 1023], bend readings in [0, 90] deg."""
    names = model.pad_names
    back = [k for k, n in enumerate(names) if n.startswith("back_")]
    palm = names.index("palm")
    seen = {}
    for ball in ("sphere-60", "sphere-60-rubber"):
        with GraspScene(sensor_rng=np.random.default_rng(1)) as s:
            s.step_physics(30)
            placed = s.place_object(ball)
            s.advance(6)
            readings = []
            for _ in range(20):
                s.advance(1)
                readings.append(s.read_sensors())
            weight = placed.spec.mass * 9.81
            assert readings[-1].pad_force[palm] == pytest.approx(weight, rel=0.02)
            counts = np.array([r.pressure for r in readings])
            bends = np.array([r.bend for r in readings])
            assert counts.dtype.kind == "i" and counts.min() >= 0 and counts.max() <= 1023
            assert counts.shape == (20, 15) and bends.shape == (20, 5)
            assert bends.min() >= 0.0 and bends.max() <= 90.0
            assert counts[:, palm].min() > 100  # 50 x the noise
            assert np.median(counts[:, back]) <= 2 and counts[:, back].max() <= 10
            seen[ball] = counts[:, palm].mean()
    assert seen["sphere-60-rubber"] > seen["sphere-60"] + 100


@pytest.mark.physics
def test_same_seed_same_readings():
    """Two scenes, one seed, the same commands: the readings are the same bytes at every
    control step; another seed gives other noise."""

    def run(seed: int) -> list[bytes]:
        out = []
        with GraspScene(sensor_rng=np.random.default_rng(seed)) as s:
            s.place_object("sphere-50")
            for k in range(15):
                s.hand.set_servo_targets(finger_targets(12.0 * k))
                s.advance(1)
                r = s.read_sensors()
                out.append(r.bend.tobytes() + r.pressure.tobytes() + r.pad_force.tobytes())
        return out

    first = run(4)
    assert run(4) == first
    assert run(5) != first


@pytest.mark.physics
def test_joint_stops_hold(scene):
    """Extensors at full pull (flexors slack) press every finger joint on its open stop against
    the springs' preload: every physics step of the last half second, each flexion joint is
    within 1 deg of its stop. Flexors at full pull (no object) then curl the fingers into a
    fist: no joint goes more than 1 deg beyond its closed stop."""
    hand = scene.hand
    joints = [j for j in hand.drive.arrays.joints if not j.endswith(("spread", "opposition"))]
    lower, upper = np.array([scene.model.joint(j).limits_deg for j in joints]).T
    hand.set_servo_targets({f"{f}_extensor": 40.0 for f in FINGERS})
    scene.advance(6)
    worst_open, worst_closed = 0.0, 0.0
    for _ in range(150):
        scene.step_physics(1)
        worst_open = max(worst_open, np.abs(np.degrees(hand.joint_angles(joints)) - lower).max())
    hand.set_servo_targets(finger_targets(240.0) | {f"{f}_extensor": -100.0 for f in FINGERS})
    scene.advance(6)
    at_stop = np.zeros(len(joints), dtype=bool)
    for _ in range(150):
        scene.step_physics(1)
        angles = np.degrees(hand.joint_angles(joints))
        worst_closed = max(worst_closed, (angles - upper).max())
        at_stop |= angles > upper - 1.0
    assert worst_open < 1.0, f"a joint was {worst_open:.2f} deg off its open stop"
    assert worst_closed < 1.0, f"a joint went {worst_closed:.2f} deg beyond its closed stop"
    assert at_stop.sum() >= 8  # the fist really presses most proximal and middle joints home
    assert scene.is_healthy() == ""


@pytest.mark.physics
@pytest.mark.parametrize("tilt", [-45.0, 45.0])
def test_rig_tilt_never_brings_the_hand_to_the_ground(scene, tilt):
    """The rig's full tilt (its joint limits), open hand and fist: no hand link comes within
    5 cm of the ground (which is there to catch dropped objects, not to touch the hand)."""
    c = scene.backend.client
    for targets in (None, finger_targets(240.0)):
        if targets:
            scene.hand.set_servo_targets(targets)
        scene.hand.set_tilt(tilt)
        scene.advance(8)
        assert abs(np.degrees(scene.hand.joint_angles(["rig_tilt"]))[0] - tilt) < 1.0
        assert c.getClosestPoints(scene.hand.body, scene.ground, 0.05) == ()


# -- the fast paths give the same bytes -----------------------------------------------------------
def reference_pad_forces(hand, points) -> np.ndarray:
    """`Hand.pad_forces` as first written (one getLinkState per link, pads found per call)."""
    forces = np.zeros(len(hand.model.pads))
    if not points:
        return forces
    links = np.array([p[0] for p in points])
    where = np.array([p[1] for p in points])
    normal = np.array([p[2] for p in points])
    c = hand.backend.client
    for link in set(links.tolist()) & set(hand._pad_links):
        if link < 0:
            pos, orn = c.getBasePositionAndOrientation(hand.body)
        else:
            state = c.getLinkState(hand.body, link)
            pos, orn = state[4], state[5]
        rot = np.asarray(c.getMatrixFromQuaternion(orn)).reshape(3, 3)
        mine = links == link
        local = (where[mine] - np.asarray(pos)) @ rot
        for k in np.flatnonzero(hand._pad_link == link):
            inside = (np.abs(local - hand._pad_centre[k]) <= hand._pad_half[k]).all(axis=1)
            forces[k] += normal[mine][inside].sum()
    return forces


def reference_bend_deg(hand) -> np.ndarray:
    """`Hand.bend_deg` (no noise) as first written."""
    c = hand.backend.client
    states = c.getJointStates(hand.body, hand._bend_joints)
    angle = {k: s[0] for k, s in zip(hand._bend_joints, states)}
    out = np.array([math.degrees(np.mean([angle[k] for k in cols])) for cols in hand._bend_cols])
    lo = np.array([b.range_deg[0] for b in hand.model.bends])
    hi = np.array([b.range_deg[1] for b in hand.model.bends])
    return np.clip(out, lo, hi)


@pytest.mark.physics
def test_sensing_fast_paths_equal_the_reference(scene):
    """Pad forces and bend readings of a closing grasp on a ball equal, byte for byte, those of
    the code they replaced, at every control step (a few contact points to a dozen)."""
    hand = scene.hand
    scene.place_object("sphere-60")
    scene.advance(4)
    seen = 0
    for k in range(18):
        hand.set_servo_targets(finger_targets(10.0 * k))
        scene.advance(1)
        points = hand.contact_points()
        seen = max(seen, len(points))
        assert hand.pad_forces(points).tobytes() == reference_pad_forces(hand, points).tobytes()
        assert hand.bend_deg(None).tobytes() == reference_bend_deg(hand).tobytes()
    assert seen >= 6


@pytest.mark.physics
def test_ground_left_out_of_the_hands_collisions_changes_no_reading():
    """The scene leaves out the hand-ground pairs (they can never touch); with them put back,
    a grasp on a ball gives the same readings, byte for byte."""

    def run(ground_pairs: bool) -> list[bytes]:
        out = []
        with GraspScene(sensor_rng=np.random.default_rng(2)) as s:
            if ground_pairs:
                for link in s.hand.link_index.values():
                    s.backend.client.setCollisionFilterPair(s.hand.body, s.ground, link, -1, 1)
            s.place_object("sphere-60")
            for k in range(16):
                s.hand.set_servo_targets(finger_targets(10.0 * k))
                s.advance(1)
                r = s.read_sensors()
                out.append(r.bend.tobytes() + r.pressure.tobytes() + r.pad_force.tobytes())
        return out

    assert run(False) == run(True)


@pytest.mark.physics
def test_hand_reach_bounds_every_pose(scene, model):
    """`hand_reach` (which decides that the ground may be left out) bounds the distance from
    the mount of every corner of every link's boxes, in random poses of all joints."""
    reach = hand_reach(model)
    assert MOUNT_XYZ[2] - reach > 0.05
    c, hand = scene.backend.client, scene.hand
    rng = np.random.default_rng(0)
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    farthest = 0.0
    for _ in range(30):
        for joint in model.body.joints:
            lo, hi = np.radians(joint.limits_deg)
            c.resetJointState(hand.body, hand.joint_index[joint.name], rng.uniform(lo, hi))
        for link in model.body.links:
            k = hand.link_index[link.name]
            if k < 0:
                pos, orn = c.getBasePositionAndOrientation(hand.body)
            else:
                pos, orn = c.getLinkState(hand.body, k, computeForwardKinematics=1)[4:6]
            rot = np.asarray(c.getMatrixFromQuaternion(orn)).reshape(3, 3)
            for shape in link.shapes:
                local = np.asarray(shape.xyz) + corners * np.asarray(shape.size)
                world = np.asarray(pos) + local @ rot.T
                farthest = max(farthest, np.linalg.norm(world - MOUNT_XYZ, axis=1).max())
    assert 0.15 < farthest <= reach
