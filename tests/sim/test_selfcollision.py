"""Self-collision on real physics: the arms stop at the torso and at each other.

Each test first checks kinematically (teleport + collision query) that its target pose would
interpenetrate deeply without collision handling, then drives the arm there with position
control and checks what the physics made of it.
"""

from __future__ import annotations

import numpy as np
import pytest

from devrobot.sim.scene import SelfTouchScene

pytestmark = pytest.mark.physics

LEFT, RIGHT = 3, 19  # offsets of the arms in the (35,) motor vector
MAX_DEPTH = 0.003  # m: "a few mm" of interpenetration allowed (skin compliance, solver slop)
MAX_DEPTH_IMPACT = 0.005  # m: at full joint speed, about one physics step of travel more


@pytest.fixture(scope="module")
def scene():
    s = SelfTouchScene()
    yield s
    s.close()


@pytest.fixture
def fresh_scene():
    """A scene no earlier command has touched, for moves at the default speed (PyBullet keeps
    per-joint motor settings between commands)."""
    s = SelfTouchScene()
    yield s
    s.close()


def pose(scene, left=(), right=()) -> np.ndarray:
    q = scene.torso.rest_motors_deg.copy()
    q[LEFT : LEFT + len(left)] = left
    q[RIGHT : RIGHT + len(right)] = right
    return q


def start_at(scene, q) -> None:
    scene.set_configuration(q)
    scene.torso.hold_current()


def kinematic_check(scene, q) -> tuple[float, set]:
    scene.set_configuration(q)
    return scene.max_penetration(), scene.read_skin().touched_part_pairs


def drive(scene, target, seconds: float, max_velocity_deg=None) -> tuple[float, set]:
    """Position-control toward `target`, checking contacts after every physics step.

    Returns the deepest penetration seen at any step and every pair of body parts in contact.
    """
    scene.torso.set_position_targets(target, max_velocity_deg=max_velocity_deg)
    deepest, pairs = 0.0, set()
    for _ in range(int(round(seconds / scene.backend.physics_dt))):
        scene.backend.step()
        deepest = max(deepest, scene.max_penetration())
        pairs |= scene.read_skin().touched_part_pairs
    return deepest, pairs


# The left forearm swung across the chest (shoulder yaw in, elbow flexed): 6-7 cm deep in the
# torso and the right upper arm if nothing stopped it.
INTO_TORSO = (0, 0, 80, 106)


def test_left_arm_driven_into_the_torso_stops_on_it(fresh_scene):
    scene = fresh_scene
    target = pose(scene, INTO_TORSO)
    depth, pairs = kinematic_check(scene, target)
    assert depth > 0.04 and ("left_forearm", "torso") in pairs
    start_at(scene, scene.torso.rest_motors_deg)
    _, seen = drive(scene, target, 2.0)
    motors, velocity = scene.torso.motor_state_deg()
    assert np.abs(velocity).max() < 5.0, "the arm did not settle"
    assert scene.max_penetration() < MAX_DEPTH
    reading = scene.read_skin()
    assert reading.touched_part_pairs & {("left_forearm", "torso"), ("left_hand", "torso")}
    assert all(a.startswith("left_") and b == "torso" for a, b in reading.touched_part_pairs)
    assert seen <= {("left_forearm", "torso"), ("left_hand", "torso")}
    # the skin of the arm feels the self-touch
    assert reading.chips_touched["left_forearm"].any() or reading.chips_touched["left_hand"].any()
    # blocked: the torso pushed the arm off its target (it yields in roll/pitch)
    assert np.abs(motors[LEFT : LEFT + 7] - target[LEFT : LEFT + 7]).max() > 10.0


def test_arm_pushing_into_the_torso_never_sinks_in_during_the_move(scene):
    target = pose(scene, INTO_TORSO)
    start_at(scene, scene.torso.rest_motors_deg)
    deepest, _ = drive(scene, target, 2.0, max_velocity_deg=60.0)
    assert deepest < MAX_DEPTH
    start_at(scene, scene.torso.rest_motors_deg)


# The right arm holds its forearm across the front of the chest; the left arm, forearm swung
# inward, sweeps down by shoulder pitch from above it to below it. Start and end are
# contact-free, the straight path would run the left hand 2.6 cm deep through the right forearm.
RIGHT_BAR = (-60, 30, 75, 60)
LEFT_ABOVE = (-90, 0, 75, 80)
LEFT_BELOW = (-25, 0, 75, 80)


def crossing_move(scene) -> tuple[np.ndarray, np.ndarray]:
    q0 = pose(scene, LEFT_ABOVE, RIGHT_BAR)
    q1 = pose(scene, LEFT_BELOW, RIGHT_BAR)
    assert kinematic_check(scene, q0)[0] == 0.0 and len(scene.contacts()) == 0
    assert kinematic_check(scene, q1)[0] == 0.0 and len(scene.contacts()) == 0
    path = [kinematic_check(scene, q0 + s * (q1 - q0)) for s in np.linspace(0, 1, 41)]
    assert max(d for d, _ in path) > 0.02
    assert set().union(*(p for _, p in path)) == {("left_hand", "right_forearm")}
    return q0, q1


def test_arms_cannot_pass_through_each_other(scene):
    """At 60 deg/s no point of the arm moves more than ~1.5 mm per physics step, far less than
    the forearm's 25 mm radius: checking every step, passing through would have to show up as a
    deep penetration. The hand may slide around the forearm (the wrist yields), not through."""
    q0, q1 = crossing_move(scene)
    start_at(scene, q0)
    scene.advance(8)
    deepest, pairs = drive(scene, q1, 2.0, max_velocity_deg=60.0)
    assert ("left_hand", "right_forearm") in pairs, "the arms never met"
    assert deepest < MAX_DEPTH
    start_at(scene, scene.torso.rest_motors_deg)


def test_arms_cannot_pass_through_each_other_at_full_speed(fresh_scene):
    """Default position control: the joints run at their own limits (shoulder 100 deg/s), the
    hand up to ~2.6 mm per physics step. The solver lets it sink in by about one step's travel
    on impact, still a tenth of the forearm's radius. (Before the joints' velocity limits were
    applied, the hand hit at ~1000 deg/s, was found 16 mm deep and came out the other side.)"""
    scene = fresh_scene
    q0, q1 = crossing_move(scene)
    start_at(scene, q0)
    scene.advance(8)
    deepest, pairs = drive(scene, q1, 1.0)
    assert ("left_hand", "right_forearm") in pairs
    assert deepest < MAX_DEPTH_IMPACT


def test_both_arms_folded_into_each_other_stay_apart(scene):
    """Both forearms swung across the chest at the same height: without collision they would
    overlap by 5 cm. With it they settle touching, not inside each other or the torso."""
    target = pose(scene, (-45, 0, 80, 106), (-45, 0, 80, 106))
    depth, pairs = kinematic_check(scene, target)
    assert depth > 0.04
    assert any(a.startswith("left_") and b.startswith("right_") for a, b in pairs)
    start_at(scene, scene.torso.rest_motors_deg)
    deepest, seen = drive(scene, target, 2.0, max_velocity_deg=60.0)
    assert deepest < MAX_DEPTH
    assert scene.max_penetration() < MAX_DEPTH
    assert any(a.startswith("left_") and b.startswith("right_") for a, b in seen)
    start_at(scene, scene.torso.rest_motors_deg)
