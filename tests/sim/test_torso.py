"""The iCub-like torso in PyBullet: URDF, motor order and limits, couplings, frozen joints,
position control, rest pose, naming and the poses of merged links.

The iCub numbers below are typed in from SPEC 2.1 on purpose: comparing the module with its own
table would not catch a wrong table.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from devrobot.config import TorsoConfig
from devrobot.sim import body_model as bm
from devrobot.sim.scene import SelfTouchScene

pytestmark = pytest.mark.physics

REPO = Path(__file__).resolve().parents[2]

# SPEC 2.1, iCub_SIM limits in degrees.
SPEC_TORSO = {"torso_yaw": (-50, 50), "torso_roll": (-30, 30), "torso_pitch": (-10, 70)}
SPEC_ARM_ORDER = (
    "shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_prosup", "wrist_pitch",
    "wrist_yaw", "hand_finger", "thumb_oppose", "thumb_proximal", "thumb_distal",
    "index_proximal", "index_distal", "middle_proximal", "middle_distal", "pinky",
)  # fmt: skip
SPEC_ARM_MIN = (-95, 0, -37, 15.5, -90, -90, -20, 0, 10, 0, 0, 0, 0, 0, 0, 0)
SPEC_ARM_MAX = (10, 160.8, 80, 106, 90, 0, 40, 60, 90, 90, 180, 90, 180, 90, 180, 270)

ALL = TorsoConfig(hand_joints="all", torso_locked=False)
SPREAD = TorsoConfig(hand_joints="spread", torso_locked=True)
NONE = TorsoConfig(hand_joints="none", torso_locked=True)
FINGERTIPS = ("index_3", "middle_3", "ring_3", "little_3", "thumb_3")


def spec_limits() -> np.ndarray:
    rows = [SPEC_TORSO[m] for m in ("torso_yaw", "torso_roll", "torso_pitch")]
    rows += list(zip(SPEC_ARM_MIN, SPEC_ARM_MAX)) * 2
    return np.array(rows, dtype=float)


@pytest.fixture(scope="module")
def scenes():
    built = {
        "all": SelfTouchScene(torso=ALL),
        "spread": SelfTouchScene(torso=SPREAD),
        "none": SelfTouchScene(torso=NONE),
    }
    yield built
    for scene in built.values():
        scene.close()


def to_rest(scene: SelfTouchScene) -> None:
    scene.set_configuration(scene.torso.rest_motors_deg)
    scene.torso.hold_current()


def world_frame(scene: SelfTouchScene, model_link: str) -> np.ndarray:
    """4x4 world pose of a body-model link frame, through `mount` (merged or not)."""
    torso = scene.torso
    index, local = torso.mount(model_link)
    pos, rot = torso.link_world_poses([index])
    frame = np.eye(4)
    frame[:3, :3], frame[:3, 3] = rot[0], pos[0]
    return frame @ local


# -- URDF and names ------------------------------------------------------------------------------
def test_committed_urdf_is_generated_from_the_body_model():
    committed = (REPO / "urdf" / "icub_torso.urdf").read_text()
    assert committed == bm.to_urdf(bm.build_body_model()), (
        "urdf/icub_torso.urdf is stale: run `python -m devrobot.sim.body_model`"
    )


@pytest.mark.parametrize("mode", ["all", "spread", "none"])
def test_motor_names_in_icub_port_order(scenes, mode):
    names = scenes[mode].torso.motor_names
    expected = ["torso_yaw", "torso_roll", "torso_pitch"]
    expected += [f"left_{m}" for m in SPEC_ARM_ORDER] + [f"right_{m}" for m in SPEC_ARM_ORDER]
    assert names == expected
    assert len(names) == 35


@pytest.mark.parametrize("mode", ["all", "spread", "none"])
def test_motor_limits_are_the_icubsim_table(scenes, mode):
    torso = scenes[mode].torso
    np.testing.assert_array_equal(torso.motor_limits_deg, spec_limits())
    # clipping really uses them; frozen motors always read their frozen angle
    low = torso.clip_motors(np.full(35, -1e3))
    high = torso.clip_motors(np.full(35, 1e3))
    free = ~torso.locked_motor_mask
    np.testing.assert_array_equal(low[free], spec_limits()[free, 0])
    np.testing.assert_array_equal(high[free], spec_limits()[free, 1])
    frozen = torso.locked_motor_mask
    np.testing.assert_array_equal(low[frozen], torso.rest_motors_deg[frozen])
    np.testing.assert_array_equal(high[frozen], torso.rest_motors_deg[frozen])


@pytest.mark.parametrize("mode", ["all", "spread", "none"])
def test_every_link_and_joint_is_named_and_unique(scenes, mode):
    scene = scenes[mode]
    torso, c = scene.torso, scene.backend.client
    model_links = {link.name for link in torso.model.links}
    model_joints = {j.name for j in torso.model.joints}
    link_names, joint_names = [], []
    for i in range(c.getNumJoints(torso.body)):
        info = c.getJointInfo(torso.body, i)
        joint_names.append(info[1].decode())
        link_names.append(info[12].decode())
    assert all(link_names) and all(joint_names)
    assert len(set(link_names)) == len(link_names)
    assert len(set(joint_names)) == len(joint_names)
    assert set(link_names) <= model_links
    assert set(joint_names) <= model_joints
    assert torso.base_name == "base_link"
    # every body-model link is carried by some simulated link
    for name in model_links:
        index, pose = torso.mount(name)
        assert index == -1 or link_names[index]
        assert pose.shape == (4, 4)
    # every revolute joint of the model is articulated when nothing is frozen
    if mode == "all":
        revolute = {j.name for j in torso.model.joints if j.limits_deg != (0.0, 0.0)}
        assert set(torso.joint_names) == revolute


# -- couplings -----------------------------------------------------------------------------------
def test_link_joint_limits_match_motor_limits_through_the_coupling(scenes):
    torso = scenes["all"].torso
    c = scenes["all"].backend.client
    limits = spec_limits()
    assert len(torso.joint_names) == 55
    for k, jid in enumerate(torso.joint_ids):
        info = c.getJointInfo(torso.body, int(jid))
        urdf_lo, urdf_hi = np.degrees([info[8], info[9]])
        motors = np.flatnonzero(torso.coupling[k])
        assert len(motors) == 1, f"{torso.joint_names[k]} driven by {len(motors)} motors"
        m = motors[0]
        gain = torso.coupling[k, m]
        lo, hi = sorted(gain * limits[m])
        assert urdf_lo == pytest.approx(lo, abs=1e-6), torso.joint_names[k]
        assert urdf_hi == pytest.approx(hi, abs=1e-6), torso.joint_names[k]


def test_distal_and_pinky_couplings_span_their_phalanges(scenes):
    torso = scenes["all"].torso
    c = scenes["all"].backend.client
    col = {name: k for k, name in enumerate(torso.joint_names)}
    motor = {name: m for m, name in enumerate(torso.motor_names)}

    def urdf_limits(joint):
        info = c.getJointInfo(torso.body, int(torso.joint_ids[col[joint]]))
        return tuple(np.round(np.degrees([info[8], info[9]]), 6))

    for side in ("left", "right"):
        for finger in ("thumb", "index", "middle"):
            driven = np.flatnonzero(torso.coupling[:, motor[f"{side}_{finger}_distal"]])
            assert sorted(torso.joint_names[k] for k in driven) == [
                f"{side}_{finger}_flex_2", f"{side}_{finger}_flex_3"
            ]  # fmt: skip
            for k in driven:
                assert urdf_limits(torso.joint_names[k]) == (0.0, 90.0)
        pinky = np.flatnonzero(torso.coupling[:, motor[f"{side}_pinky"]])
        assert sorted(torso.joint_names[k] for k in pinky) == sorted(
            f"{side}_{f}_flex_{i}" for f in ("ring", "little") for i in (1, 2, 3)
        )
        for k in pinky:
            assert urdf_limits(torso.joint_names[k]) == (0.0, 90.0)
        # full motor range -> every phalanx at its own limit, and the encoder reads it back
        q = torso.rest_motors_deg.copy()
        q[motor[f"{side}_index_distal"]] = 180.0
        q[motor[f"{side}_pinky"]] = 270.0
        joints = np.degrees(torso.motor_to_joint_rad(q))
        for k in np.flatnonzero(torso.coupling[:, motor[f"{side}_index_distal"]]):
            assert joints[k] == pytest.approx(90.0)
        for k in pinky:
            assert joints[k] == pytest.approx(90.0)


def test_motor_joint_motor_round_trip_is_identity(scenes):
    scene = scenes["all"]
    torso = scene.torso
    np.testing.assert_allclose(torso.decoding @ torso.coupling, np.eye(35), atol=1e-12)
    rng = np.random.default_rng(11)
    limits = spec_limits()
    for _ in range(5):
        q = rng.uniform(limits[:, 0], limits[:, 1])
        back = torso.joint_rad_to_motor_deg(torso.motor_to_joint_rad(q))
        np.testing.assert_allclose(back, q, atol=1e-9)
        # ... and through the physics engine's joint state
        torso.reset_motors(q)
        np.testing.assert_allclose(torso.motor_positions_deg(), q, atol=1e-9)
    to_rest(scene)


# -- frozen joints -------------------------------------------------------------------------------
@pytest.mark.parametrize("mode", ["spread", "none"])
def test_frozen_motors_read_rest_and_ignore_commands(scenes, mode):
    scene = scenes[mode]
    torso = scene.torso
    to_rest(scene)
    rest = torso.rest_motors_deg
    locked = torso.locked_motor_mask
    frozen = {"torso_yaw", "torso_roll", "torso_pitch"}
    hand = list(SPEC_ARM_ORDER[7:] if mode == "none" else SPEC_ARM_ORDER[8:])
    frozen |= {f"{s}_{m}" for s in ("left", "right") for m in hand}
    assert {torso.motor_names[i] for i in np.flatnonzero(locked)} == frozen
    np.testing.assert_array_equal(torso.motor_positions_deg()[locked], rest[locked])

    tips_before = {f"{s}_{t}": world_frame(scene, f"{s}_{t}") for s in ("left", "right")
                   for t in FINGERTIPS}  # fmt: skip
    hand_before = {s: world_frame(scene, f"{s}_hand") for s in ("left", "right")}
    # Command every frozen motor to the other end of its range (arm motors stay put).
    target = rest.copy()
    limits = spec_limits()
    far = np.where(np.abs(rest - limits[:, 0]) > np.abs(rest - limits[:, 1]), 0, 1)
    target[locked] = limits[locked, far[locked]]
    torso.set_position_targets(target)
    scene.advance(40)  # 0.5 s
    np.testing.assert_array_equal(torso.motor_positions_deg()[locked], rest[locked])
    torso.reset_motors(target)  # teleporting them does nothing either
    np.testing.assert_array_equal(torso.motor_positions_deg()[locked], rest[locked])
    for side in ("left", "right"):
        hand_after = world_frame(scene, f"{side}_hand")
        for tip in FINGERTIPS:
            name = f"{side}_{tip}"
            rel_before = np.linalg.inv(hand_before[side]) @ tips_before[name]
            rel_after = np.linalg.inv(hand_after) @ world_frame(scene, name)
            np.testing.assert_allclose(rel_after, rel_before, atol=1e-6, err_msg=name)
    to_rest(scene)


def test_spread_motor_still_moves_the_fingers(scenes):
    scene = scenes["spread"]
    torso = scene.torso
    to_rest(scene)
    m = torso.motor_names.index("left_hand_finger")
    assert not torso.locked_motor_mask[m]
    target = torso.rest_motors_deg.copy()
    target[m] = 10.0
    torso.set_position_targets(target)
    scene.advance(160)  # 2 s
    assert torso.motor_positions_deg()[m] == pytest.approx(10.0, abs=1.0)
    to_rest(scene)


# -- control and rest pose -----------------------------------------------------------------------
ARM_TARGETS = [
    ((-30, 30, 20, 60, 20, -20, 10, 30), (-30, 30, 20, 60, 20, -20, 10, 30)),
    ((-60, 15, 45, 90, -45, -45, 25, 55), (-10, 50, -20, 40, 60, -70, 10, 5)),
    ((-80, 60, -30, 100, -80, -5, 35, 10), (-50, 20, 70, 30, 0, -30, 0, 40)),
]


@pytest.mark.parametrize("left,right", ARM_TARGETS)
def test_position_control_reaches_targets(scenes, left, right):
    scene = scenes["spread"]
    torso = scene.torso
    target = torso.rest_motors_deg.copy()
    target[3 : 3 + len(left)] = left
    target[19 : 19 + len(right)] = right
    scene.set_configuration(target)
    assert len(scene.contacts()) == 0, "test target must be collision-free"
    to_rest(scene)
    torso.set_position_targets(target)
    scene.advance(160)  # 2 s at 80 Hz control
    reached, velocity = torso.motor_state_deg()
    arm = np.r_[3:19, 19:35]
    np.testing.assert_allclose(reached[arm], target[arm], atol=1.0)
    assert np.abs(velocity).max() < 1.0  # settled, not passing through
    to_rest(scene)


BIG_MOVE = (-90, 10, 0, 100, 80)  # left shoulder, elbow, wrist: large, ordinary, collision-free


def peak_joint_speeds(scene, target, max_velocity_deg=None, seconds=1.0):
    """Move from rest toward `target`: peak |velocity| (rad/s) per link joint, final motors."""
    torso = scene.torso
    to_rest(scene)
    torso.set_position_targets(target, max_velocity_deg=max_velocity_deg)
    peak = np.zeros(len(torso.joint_ids))
    for _ in range(int(round(seconds / scene.backend.physics_dt))):
        scene.backend.step()
        peak = np.maximum(peak, np.abs(torso.joint_states()[1]))
    reached = torso.motor_positions_deg()
    to_rest(scene)
    return peak, reached


@pytest.fixture
def fresh_scene():
    """A scene no earlier command has touched (motor settings persist inside PyBullet)."""
    scene = SelfTouchScene(torso=SPREAD)
    yield scene
    scene.close()


def big_move_target(scene) -> np.ndarray:
    target = scene.torso.rest_motors_deg.copy()
    target[3:8] = BIG_MOVE
    scene.set_configuration(target)
    assert len(scene.contacts()) == 0
    return target


def test_capped_position_control_respects_the_cap(fresh_scene):
    target = big_move_target(fresh_scene)
    peak, reached = peak_joint_speeds(fresh_scene, target, max_velocity_deg=30.0)
    arm = [fresh_scene.torso.joint_names.index(f"left_{m}") for m in SPEC_ARM_ORDER[:5]]
    assert np.degrees(peak[arm]).max() <= 33.0
    # and it moves at that speed: 1 s at 30 deg/s takes each joint 30 deg toward its target
    start = fresh_scene.torso.rest_motors_deg
    travelled = np.abs(reached[3:8] - start[3:8])
    assert travelled == pytest.approx(np.minimum(30.0, np.abs(target[3:8] - start[3:8])), abs=2.0)


def test_position_control_respects_joint_velocity_limits(fresh_scene):
    """SPEC 2.1: realistic velocity limits. (Found failing while these tests were written:
    the uncapped path reached 5730 deg/s, PyBullet's 100 rad/s clamp.)"""
    target = big_move_target(fresh_scene)
    peak, _ = peak_joint_speeds(fresh_scene, target)
    torso = fresh_scene.torso
    limit = torso.joint_max_velocity  # rad/s from the body model (100-200 deg/s)
    worst = int(np.argmax(peak / limit))
    assert peak[worst] <= 1.1 * limit[worst], (
        f"{torso.joint_names[worst]} at {np.degrees(peak[worst]):.0f} deg/s, "
        f"limit {np.degrees(limit[worst]):.0f} deg/s"
    )


def test_velocity_cap_does_not_leak_into_later_commands(fresh_scene):
    """PyBullet keeps a joint's maxVelocity between commands: every command must set it.
    (Found failing: after one capped move, later uncapped ones kept the 30 deg/s cap.)"""
    target = big_move_target(fresh_scene)
    peak_joint_speeds(fresh_scene, target, max_velocity_deg=30.0)  # one capped move
    peak, _ = peak_joint_speeds(fresh_scene, target)  # then an ordinary one
    elbow = fresh_scene.torso.joint_names.index("left_elbow")
    # uncapped, the elbow may run at its own limit (100 deg/s), not at the old 30 deg/s cap
    assert np.degrees(peak[elbow]) > 60.0


@pytest.mark.parametrize("mode", ["all", "spread", "none"])
def test_rest_pose_has_no_contacts(scenes, mode):
    scene = scenes[mode]
    to_rest(scene)
    scene.backend.detect_collisions()
    assert len(scene.torso.contacts()) == 0
    scene.advance(40)  # and it stays that way under gravity and position control
    assert len(scene.torso.contacts()) == 0
    reading = scene.read_skin()
    assert all(not v.any() for v in reading.ports.values())
    to_rest(scene)


# -- merged links --------------------------------------------------------------------------------
POSES = [
    (),  # the rest pose
    ((3, -40.0), (4, 30.0), (5, 20.0), (6, 80.0), (7, 40.0), (8, -30.0), (9, 20.0),
     (19, -70.0), (20, 10.0), (21, 60.0), (22, 50.0), (23, -60.0), (24, -60.0), (25, -10.0)),
]  # fmt: skip


@pytest.mark.parametrize("other", ["spread", "none"])
@pytest.mark.parametrize("pose", POSES, ids=["rest", "arms_moved"])
def test_merged_fingertips_have_the_unmerged_world_pose(scenes, other, pose):
    q = scenes["all"].torso.rest_motors_deg.copy()
    for index, value in pose:
        q[index] = value
    frames = {}
    for mode in ("all", other):
        scene = scenes[mode]
        scene.set_configuration(q)
        frames[mode] = {
            f"{s}_{t}": world_frame(scene, f"{s}_{t}")
            for s in ("left", "right")
            for t in FINGERTIPS
        }
    # the fingertips are real links in "all" and merged into their parents otherwise
    assert all(n in scenes["all"].torso.link_index for n in frames["all"])
    assert not any(n in scenes[other].torso.link_index for n in frames[other])
    for name in frames["all"]:
        a, b = frames["all"][name], frames[other][name]
        np.testing.assert_allclose(b[:3, 3], a[:3, 3], atol=1e-6, err_msg=name)
        np.testing.assert_allclose(b[:3, :3], a[:3, :3], atol=1e-6, err_msg=name)
    for mode in ("all", other):
        to_rest(scenes[mode])


@pytest.mark.parametrize(
    "mode",
    ["spread", "all"],
)
def test_base_frame_is_the_urdf_link_frame(scenes, mode):
    """The base pose must compose with `mount` like any link: shoulder = base @ joint origin."""
    scene = scenes[mode]
    to_rest(scene)
    torso = scene.torso
    joint = next(j for j in torso.model.joints if j.name == "left_shoulder_pitch")
    chest = world_frame(scene, "chest")  # via the base when the torso is frozen
    base = world_frame(scene, "base_link")
    np.testing.assert_allclose(base[:3, 3], (0.0, 0.0, 0.6), atol=1e-6)  # Torso base_position
    shoulder = world_frame(scene, "left_shoulder_1")
    np.testing.assert_allclose(shoulder[:3, 3], chest[:3, :3] @ joint.xyz + chest[:3, 3],
                               atol=1e-6)  # fmt: skip
