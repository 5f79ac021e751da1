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
