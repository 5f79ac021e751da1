"""The GTac-like hand (seed 003): its description and URDF, its 15 GTac units on real physics
(a press lights the taxels under it, shear only with tangential load and with the push's
sign), the coupled middle/distal sequence, and the closed-loop grasp of eq. 6 holding the bar
once the fixture lets go."""

from __future__ import annotations

import numpy as np
import pytest

from devrobot.control.ecs_grasp import GESTURES, T_G, run_grasp
from devrobot.data.ecs_features import N_RAW, RAW_PER_FRAME
from devrobot.sim._bullet import pybullet
from devrobot.sim.ecs_scene import EcsScene
from devrobot.sim.gtac_skin import taxel_positions
from devrobot.sim.hands import gtac
from devrobot.sim.hands.builder import HANDS, hand_model, hand_urdf, urdf_file


@pytest.fixture(scope="module")
def model():
    return hand_model("gtac")


def test_the_hand_has_10_joints_6_motors_15_units(model):
    assert "gtac" in HANDS
    revolute = [j for j in model.body.joints if j.limits_deg[0] < j.limits_deg[1]]
    assert len(revolute) == 10
    assert model.servo_names == list(gtac.MOTORS)
    assert model.pad_names == gtac.unit_names()
    assert model.pad_names[:3] == ["thumb_distal", "thumb_middle", "thumb_proximal"]
    assert len(model.pads) * N_RAW == RAW_PER_FRAME
    assert gtac.coupling_margin(model) > 0.5  # N: proximal first, then middle + distal
    assert urdf_file("gtac").read_text() == hand_urdf(model), "run the hands builder"


def test_taxel_grid_is_row_major_at_2_5_mm():
    xy = taxel_positions()
    assert xy.shape == (16, 2)
    np.testing.assert_allclose(xy[1] - xy[0], [0.0025, 0.0])  # next column: +x
    np.testing.assert_allclose(xy[4] - xy[0], [0.0, 0.0025])  # next row: +y
    np.testing.assert_allclose(xy.mean(axis=0), [0.0, 0.0], atol=1e-12)


@pytest.fixture()
def scene():
    with EcsScene(sensor_rng=np.random.default_rng(0)) as s:
        s.advance(3)
        yield s


def _press(scene: EcsScene, unit: int, where_mm, push_n=1.0, slide_mm=(0.0, 0.0), steps=40):
    """A 4 mm sphere pressed onto unit `unit` at `where_mm` (x, y in the unit frame) by a
    constraint of at most `push_n` N aimed 2 mm inside the face, its target slid by
    `slide_mm` along the face; returns the skin reading at the end."""
    origin, rot = scene.skin.unit_poses()
    o, r = origin[unit], rot[unit]
    c = scene.backend.client
    shape = c.createCollisionShape(pybullet.GEOM_SPHERE, radius=0.004)
    start = o + r @ np.array([where_mm[0] / 1000, where_mm[1] / 1000, 0.0045])
    body = c.createMultiBody(0.002, shape, -1, start.tolist())
    c.changeDynamics(body, -1, lateralFriction=1.0)
    target = o + r @ np.array(
        [(where_mm[0] + slide_mm[0]) / 1000, (where_mm[1] + slide_mm[1]) / 1000, 0.002]
    )
    cid = c.createConstraint(body, -1, -1, -1, pybullet.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                             target.tolist())  # fmt: skip
    c.changeConstraint(cid, target.tolist(), maxForce=push_n)
    scene.advance(steps // 2)
    return scene.skin_reading()


INDEX_PROXIMAL = gtac.unit_names().index("index_proximal")


@pytest.mark.parametrize("corner", [(-1, -1), (1, 1), (1, -1)])
def test_a_press_lights_the_taxels_under_it(scene, corner):
    where = (corner[0] * 3.75, corner[1] * 3.75)  # mm: over a corner taxel of the grid
    reading = _press(scene, INDEX_PROXIMAL, where)
    taxels = reading.taxel_force[INDEX_PROXIMAL].reshape(4, 4)  # [row (y), column (x)]
    row = 0 if corner[1] < 0 else 3
    col = 0 if corner[0] < 0 else 3
    assert np.unravel_index(np.argmax(taxels), taxels.shape) == (row, col)
    far = taxels[3 - row, 3 - col]
    assert taxels[row, col] > 5 * far
    assert taxels.sum() == pytest.approx(reading.unit_force[INDEX_PROXIMAL, 2], rel=1e-9)
    assert 0.5 < taxels.sum() < 1.5  # N: the press's ~1 N, conserved over the grid
    others = np.delete(reading.taxel_force.sum(axis=1), INDEX_PROXIMAL)
    assert others.max() < 1e-6
    # the counts say the same above their baselines
    counts = reading.counts.reshape(15, 19)[INDEX_PROXIMAL, :16].reshape(4, 4)
    lit = counts - scene.skin.fa_baseline[INDEX_PROXIMAL].reshape(4, 4)
    assert np.unravel_index(np.argmax(lit), lit.shape) == (row, col)


def test_shear_only_with_tangential_load_and_its_sign_follows_the_push(scene):
    still = _press(scene, INDEX_PROXIMAL, (0.0, 0.0)).unit_force[INDEX_PROXIMAL]
    assert still[2] > 0.5
    assert np.hypot(still[0], still[1]) < 0.1 * still[2]
    for axis, sign in ((0, 1.0), (0, -1.0), (1, 1.0)):
        with EcsScene(sensor_rng=np.random.default_rng(0)) as s:
            s.advance(3)
            slide = [0.0, 0.0]
            slide[axis] = sign * 3.0  # mm: the target dragged along the face
            force = _press(s, INDEX_PROXIMAL, (0.0, 0.0), slide_mm=tuple(slide))
            f = force.unit_force[INDEX_PROXIMAL]
            assert np.sign(f[axis]) == sign, f
            assert abs(f[axis]) > 0.2 * f[2]
            assert abs(f[1 - axis]) < abs(f[axis])


def test_the_finger_closes_proximal_first_then_middle_and_distal(scene):
    scene.hand.set_servo_targets({"index": 60.0})
    scene.advance(45)
    mcp, pip = np.degrees(scene.hand.joint_angles(["index_mcp", "index_pip"]))
    assert mcp > 40.0 and pip < 3.0  # the cable took up the proximal joint only (60 x 8 / 11)
    scene.hand.set_servo_targets({"index": 180.0})
    scene.advance(90)
    mcp, pip = np.degrees(scene.hand.joint_angles(["index_mcp", "index_pip"]))
    assert mcp > 85.0 and pip > 60.0  # at its stop the proximal passes the cable on


def test_sa_offsets_drift_with_the_finger_orientation_not_above_the_gate(scene):
    before = scene.skin_reading().offset.copy()
    scene.hand.set_servo_targets({m: 150.0 for m in ("index", "middle", "ring", "little")})
    scene.advance(90)
    after = scene.skin_reading()
    change = np.abs(after.offset - before)
    fingers = [k for k, n in enumerate(gtac.unit_names()) if not n.startswith("thumb")]
    assert change[fingers].max() > 2.0  # counts: the stray field turns with the phalanges
    assert np.linalg.norm(after.offset - before, axis=1).max() < 25.0  # below T2
    assert np.abs(after.unit_force).max() < 1e-9  # no contact at all
    assert after.counts.dtype == np.int64 and after.counts.shape == (RAW_PER_FRAME,)


@pytest.mark.parametrize("gesture", [0, 2])
def test_the_closed_loop_grasp_holds_the_bar(gesture):
    with EcsScene(sensor_rng=np.random.default_rng(1)) as s:
        s.place_object("gtac-bar")
        grasp = run_grasp(s, gesture)
        assert grasp.done
        closing = [f for group in GESTURES[gesture].groups for f in group]
        assert list(grasp.stopped)[-1] == "thumb"  # the thumb after the others
        assert set(grasp.stopped) == {*closing, "thumb"}
        for finger in grasp.stopped:
            assert grasp.stopped[finger] == "touch"
            assert grasp.stop_g[finger] > T_G
        targets = dict(grasp.targets)
        s.advance(30)
        held = s.object_in_hand()[:3]
        s.release_fixture()
        s.advance(300)  # 2 s on the grasp alone
        assert np.linalg.norm(s.object_in_hand()[:3] - held) < 0.02
        assert s.fingers_on_object() >= 3
        assert s.hand.servo_targets_deg()["index"] == targets["index"]


def test_the_compiled_skin_equals_the_numpy_reference():
    with EcsScene(sensor_rng=np.random.default_rng(2)) as s:
        s.place_object("gtac-bar")
        run_grasp(s, 0)
        s.advance(5)
        fast = s.skin.physical()
        slow = s.skin.physical_numpy()
        assert fast[0].sum() > 1.0  # the grasp presses the units
        for a, b in zip(fast, slow):
            np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6)  # float32-ish quaternions


def test_any_object_goes_in_at_a_pose_in_the_hand_frame():
    with EcsScene() as s:
        s.place_object("egg", xyz=(0.07, 0.01, 0.040), fixture=True)
        pose = s.object_in_hand()
        np.testing.assert_allclose(pose[:3], (0.07, 0.01, 0.040), atol=1e-6)
        s.advance(30)  # the fixture holds it against gravity
        np.testing.assert_allclose(s.object_in_hand()[:3], (0.07, 0.01, 0.040), atol=1e-3)
        s.place_object("gtac-bar")  # replaces it; a cylinder's axis along hand y (the bar up)
        top = s.object_top()
        origin, rot = s.hand_frame()
        top_in_hand = rot.T @ (top - origin)
        np.testing.assert_allclose(top_in_hand, np.add(gtac.BAR_CENTRE, (0, 0.051, 0)), atol=1e-6)
        assert rot[2, 1] > 0.99  # hand y is world up
