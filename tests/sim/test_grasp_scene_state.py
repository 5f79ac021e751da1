"""Grasp scene state: snapshots that put the object back or take it away, checkpoints that a
new scene continues from exactly as another new scene does."""

from __future__ import annotations

import json

import numpy as np
import pytest

from devrobot.sim.grasp_scene import GraspScene

pytestmark = pytest.mark.physics


def close_fingers(scene: GraspScene, deg: float) -> None:
    scene.hand.set_servo_targets({f"{f.name}_flexor": deg for f in scene.model.fingers})


def pose(scene: GraspScene) -> np.ndarray:
    return np.concatenate(scene.object_pose())


def test_snapshot_puts_the_object_back_and_takes_it_away():
    with GraspScene(sensor_rng=np.random.default_rng(0)) as scene:
        scene.place_object("sphere-60")
        scene.advance(3)
        with_object = scene.save_state()
        where, placed_at = pose(scene), scene.object.placed_at
        scene.remove_object()
        scene.advance(2)
        scene.restore_state(with_object)
        assert scene.object is not None and scene.object.spec.name == "sphere-60"
        np.testing.assert_array_equal(pose(scene), where)
        assert scene.object.placed_at == placed_at and scene.time == pytest.approx(0.24)
        scene.remove_object()
        without = scene.save_state()
        scene.place_object("box-50x50x80")
        scene.restore_state(without)
        assert scene.object is None
        scene.advance(1)  # the world steps on without the box
        assert scene.is_healthy() == ""


def test_object_pose_in_palm_frame_agrees_with_the_centre():
    with GraspScene() as scene:
        assert scene.object_pose_in_palm() is None
        scene.place_object("sphere-60")
        scene.hand.set_tilt(20.0)
        scene.advance(2)
        in_palm = scene.object_pose_in_palm()
        np.testing.assert_allclose(in_palm[:3], scene.object_in_palm_frame(), atol=1e-12)
        assert np.linalg.norm(in_palm[3:]) == pytest.approx(1.0)


def test_a_new_scene_continues_a_checkpoint_like_another_new_scene(tmp_path):
    rng = np.random.default_rng(3)
    with GraspScene(sensor_rng=rng) as scene:
        scene.place_object("sphere-60")
        close_fingers(scene, 80.0)
        scene.hand.set_tilt(10.0)
        scene.advance(5)
        scene.read_sensors()  # a reading of this step: its noise is drawn, it must be kept
        scene.backend.save_state_file(tmp_path / "ck.bullet")
        state = json.loads(json.dumps(scene.checkpoint_state()))
    rng_state = rng.bit_generator.state
    runs = []
    for _ in range(2):
        rng.bit_generator.state = rng_state
        with GraspScene(sensor_rng=rng) as fresh:
            fresh.restore_checkpoint(tmp_path / "ck.bullet", state)
            assert fresh.hand.tilt_deg == 10.0 and fresh.object.spec.name == "sphere-60"
            first = fresh.read_sensors()  # the saved reading, no new noise
            np.testing.assert_array_equal(first.pressure, state["reading"]["pressure"])
            fresh.advance(4)
            runs.append(
                np.concatenate(
                    [pose(fresh), fresh.hand.tendon_tensions, fresh.read_sensors().pressure]
                )  # fmt: skip
            )
    np.testing.assert_array_equal(runs[0], runs[1])
