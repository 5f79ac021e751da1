"""Blow-up detection (`SelfTouchScene.check_health`) and exact save/restore of the world state."""

from __future__ import annotations

import numpy as np
import pytest

from devrobot.config import SessionConfig, TorsoConfig
from devrobot.sim.scene import SelfTouchScene

pytestmark = pytest.mark.physics

SESSION = SessionConfig()
MAX_V = SESSION.max_joint_velocity  # deg/s
TOL = SESSION.limit_tolerance  # deg


@pytest.fixture(scope="module")
def scene():
    s = SelfTouchScene()
    yield s
    s.close()


@pytest.fixture
def healthy(scene):
    """The module scene at rest, held there, and checked healthy; restored after the test."""
    scene.set_configuration(scene.torso.rest_motors_deg)
    scene.torso.hold_current()
    assert scene.check_health(MAX_V, TOL)
    yield scene
    scene.set_configuration(scene.torso.rest_motors_deg)
    scene.torso.hold_current()
    assert scene.check_health(MAX_V, TOL)


def joint(scene, name: str) -> tuple[int, int]:
    """(column in the joint arrays, PyBullet joint index) of a link joint."""
    k = scene.torso.joint_names.index(name)
    return k, int(scene.torso.joint_ids[k])


def test_healthy_scene_passes_at_rest_and_while_moving(healthy):
    scene = healthy
    assert scene.check_health(MAX_V, TOL).reason == ""
    target = scene.torso.rest_motors_deg.copy()
    target[3:10] = (-40, 30, 20, 70, 30, -20, 10)
    target[19:26] = (-40, 30, 20, 70, 30, -20, 10)
    scene.torso.set_position_targets(target, max_velocity_deg=60.0)
    for _ in range(40):
        scene.advance(1)
        assert scene.check_health(MAX_V, TOL), scene.check_health(MAX_V, TOL).reason


@pytest.mark.parametrize("mode", ["all", "none"])
def test_healthy_scene_passes_in_other_hand_modes(mode):
    scene = SelfTouchScene(torso=TorsoConfig(hand_joints=mode, torso_locked=mode == "none"))
    try:
        assert scene.check_health(MAX_V, TOL)
        scene.advance(20)
        assert scene.check_health(MAX_V, TOL)
    finally:
        scene.close()


@pytest.mark.parametrize("name", ["left_elbow", "right_wrist_yaw", "left_wrist_pitch"])
def test_nan_position_is_a_blowup(healthy, name):
    scene = healthy
    _, jid = joint(scene, name)
    scene.backend.client.resetJointState(scene.torso.body, jid, float("nan"))
    health = scene.check_health(MAX_V, TOL)
    assert not health
    assert "non-finite" in health.reason


def test_infinite_velocity_is_a_blowup(healthy):
    scene = healthy
    k, jid = joint(scene, "left_shoulder_roll")
    q = scene.torso.joint_states()[0][k]
    scene.backend.client.resetJointState(scene.torso.body, jid, q, targetVelocity=float("inf"))
    assert not scene.check_health(MAX_V, TOL)


def test_crazy_velocity_is_a_blowup(healthy):
    scene = healthy
    k, jid = joint(scene, "right_elbow")
    q = scene.torso.joint_states()[0][k]
    scene.backend.client.resetJointState(scene.torso.body, jid, q, targetVelocity=1e4)  # rad/s
    health = scene.check_health(MAX_V, TOL)
    assert not health and "velocity" in health.reason


@pytest.mark.parametrize("sign", [-1.0, 1.0])
def test_velocity_threshold_is_in_degrees_per_second(healthy, sign):
    scene = healthy
    k, jid = joint(scene, "left_elbow")
    q = scene.torso.joint_states()[0][k]
    c = scene.backend.client
    c.resetJointState(scene.torso.body, jid, q, targetVelocity=sign * np.radians(0.9 * MAX_V))
    assert scene.check_health(MAX_V, TOL)
    c.resetJointState(scene.torso.body, jid, q, targetVelocity=sign * np.radians(1.1 * MAX_V))
    assert not scene.check_health(MAX_V, TOL)


@pytest.mark.parametrize("side", [0, 1])
def test_joint_far_outside_its_limits_is_a_blowup(healthy, side):
    scene = healthy
    k, jid = joint(scene, "left_shoulder_yaw")
    limit = scene.torso.joint_limits[k, side]
    outward = 1.0 if side == 1 else -1.0
    c = scene.backend.client
    c.resetJointState(scene.torso.body, jid, limit + outward * np.radians(0.5 * TOL))
    assert scene.check_health(MAX_V, TOL), "a joint slightly past its limit is not a blow-up"
    c.resetJointState(scene.torso.body, jid, limit + outward * np.radians(3 * TOL))
    health = scene.check_health(MAX_V, TOL)
    assert not health and "limits" in health.reason


def test_save_restore_brings_back_the_exact_joint_state(healthy):
    scene = healthy
    torso = scene.torso
    target = torso.rest_motors_deg.copy()
    target[3:10] = (-50, 40, 30, 90, -30, -40, 20)
    torso.set_position_targets(target)
    scene.advance(3)  # mid-move: non-zero velocities
    q0, dq0 = torso.joint_states()
    assert np.abs(dq0).max() > 0.1
    step0 = scene.backend.step_count
    snapshot = scene.save_state()
    scene.advance(40)
    assert not np.array_equal(torso.joint_states()[0], q0)
    scene.restore_state(snapshot)
    q1, dq1 = torso.joint_states()
    np.testing.assert_array_equal(q1, q0)
    np.testing.assert_array_equal(dq1, dq0)
    assert scene.backend.step_count == step0
    assert scene.time == step0 * scene.backend.physics_dt
    # replaying from the snapshot is deterministic
    scene.advance(20)
    first = torso.joint_states()
    scene.restore_state(snapshot)
    scene.advance(20)
    second = torso.joint_states()
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])
    scene.backend.remove_state(snapshot[0])


def test_restore_recovers_from_a_blowup(healthy):
    scene = healthy
    snapshot = scene.save_state()
    q0, dq0 = scene.torso.joint_states()
    _, jid = joint(scene, "left_elbow")
    scene.backend.client.resetJointState(scene.torso.body, jid, float("nan"))
    assert not scene.check_health(MAX_V, TOL)
    scene.restore_state(snapshot)
    assert scene.check_health(MAX_V, TOL)
    q1, dq1 = scene.torso.joint_states()
    np.testing.assert_array_equal(q1, q0)
    np.testing.assert_array_equal(dq1, dq0)
    # contacts are not served from before the restore
    assert len(scene.contacts()) == 0
    scene.backend.remove_state(snapshot[0])


def test_file_snapshot_restores_the_same_world_as_an_in_memory_one(healthy):
    """`save_state(to_file=True)` (what sessions take for blow-up recovery) and the in-memory
    snapshot restore the same state: the replays after them agree bit for bit, contacts too."""
    scene = healthy
    torso = scene.torso
    target = torso.rest_motors_deg.copy()
    target[3:7] = (0.0, 0.0, 80.0, 106.0)  # forearms swung onto the chest, hands together
    target[19:23] = (0.0, 10.0, 80.0, 106.0)
    torso.set_position_targets(target, max_velocity_deg=80.0)
    for _ in range(400):
        scene.advance(1)
        if len(scene.contacts()) >= 2:
            break
    step0 = scene.backend.step_count
    memory = scene.save_state()
    on_file = scene.save_state(to_file=True)
    assert on_file[0] < 0 <= memory[0] and on_file[1] == memory[1] == step0

    def replay(snapshot):
        scene.restore_state(snapshot)
        torso.set_position_targets(target, max_velocity_deg=80.0)
        assert scene.backend.step_count == step0
        states = []
        for _ in range(30):
            scene.advance(1)
            contacts = scene.contacts()
            states.append((*torso.joint_states(), contacts.packed_ids, contacts.packed_values))
        return states

    first, second, third = replay(memory), replay(on_file), replay(on_file)
    assert any(len(s[2]) for s in first), "the replay should include contacts"
    for a, b, c in zip(first, second, third):
        for x, y, z in zip(a, b, c):
            np.testing.assert_array_equal(x, y)
            np.testing.assert_array_equal(y, z)
    path = scene.backend._file_states[on_file[0]]
    assert path.exists()
    scene.backend.remove_state(on_file[0])
    scene.backend.remove_state(memory[0])
    assert not path.exists()


@pytest.mark.parametrize("seed", range(3))
def test_compiled_health_verdicts_match_the_numpy_check(scene, seed):
    from devrobot.sim import scene as scene_module

    if not scene_module.HAVE_NUMBA:
        pytest.skip("numba not installed")
    rng = np.random.default_rng(seed)
    lo, hi = scene.torso.joint_limits[:, 0], scene.torso.joint_limits[:, 1]
    tol = float(np.radians(TOL))
    specials = [np.nan, np.inf, -np.inf, 0.0, -0.0]
    seen = set()
    for _ in range(2000):
        q = rng.uniform(lo - 2 * tol, hi + 2 * tol)
        dq = rng.normal(0.0, np.radians(MAX_V) * rng.choice([0.1, 0.5, 1.2]), size=len(q))
        if rng.random() < 0.2:
            (q if rng.random() < 0.5 else dq)[rng.integers(len(q))] = rng.choice(specials)
        verdict = scene_module._health_verdict(q, dq, lo, hi, tol, float(MAX_V))
        assert verdict == scene_module._health_verdict_numpy(q, dq, lo, hi, tol, float(MAX_V))
        seen.add(verdict)
    assert seen == {0, 1, 2, 3}


@pytest.mark.parametrize("hand_joints", ["none", "all"])
def test_motor_state_decodes_as_the_torso_does(hand_joints):
    """The scene's compiled encoder reading (one joint per motor) gives the torso's bits."""
    scene = SelfTouchScene(torso=TorsoConfig(hand_joints=hand_joints))
    try:
        torso = scene.torso
        target = torso.rest_motors_deg.copy()
        target[3:10] = (-40, 30, 20, 70, 30, -20, 10)
        torso.set_position_targets(target, max_velocity_deg=60.0)
        for _ in range(5):
            scene.advance(2)
            motors, velocities = scene.motor_state()
            q, dq = torso.joint_states()
            np.testing.assert_array_equal(motors, torso.joint_rad_to_motor_deg(q))
            np.testing.assert_array_equal(velocities, torso.joint_vel_to_motor_deg_s(dq))
        assert np.abs(velocities).max() > 1.0
    finally:
        scene.close()
