"""The Lucs Haptic Hand II (seed 000 §3): its description and URDF, the prismatic lift, and the
Grasping Module on real physics in the haptic scene (the object clamped under the hand):
proximal segments stop at contact (their summed reading over the threshold) or at their limit,
a finger's distal segment starts only after its proximal one stopped, the hand takes other
shapes on a sphere than on a block, and the 45 sensors light in a graded Fig. 3-like pattern.
One grasp per object (about 1.5 s simulated each), so the file runs in seconds."""

from __future__ import annotations

import numpy as np
import pytest

from devrobot.config import HapticCommanderConfig, HapticGraspConfig
from devrobot.control.haptic_grasp import (
    IDLE,
    MOVING,
    STOP_LIMIT,
    STOP_THRESHOLD,
    HapticExplorer,
)
from devrobot.sim.body_model import Joint
from devrobot.sim.hands.builder import hand_model, hand_urdf, urdf_file
from devrobot.sim.hands.lucs import segment_names, segment_pads
from devrobot.sim.haptic_scene import TOP_Z, HapticScene

ONE_GRASP = HapticCommanderConfig(grasps=1, lifts_m=(0.118,), wrist_deg=(0.0,))


@pytest.fixture(scope="module")
def model():
    return hand_model("lucs")


def test_committed_urdf_is_the_generated_one(model):
    assert urdf_file("lucs").read_text() == hand_urdf(model), (
        "urdf/lucs_hand.urdf is stale; run `python -m devrobot.sim.hands.builder`"
    )


def test_eight_position_servos_and_45_sensors(model):
    assert model.servo_names == ["lift", "wrist", *segment_names()]
    assert all(s.kind == "position" for s in model.servos)
    assert model.joint("lift").kind == "prismatic" and model.servos[0].pinion_radius > 0
    per_segment = {s: len(p) for s, p in segment_pads(model).items()}
    assert per_segment == {s: 8 if s.endswith("proximal") else 7 for s in segment_names()}
    assert len(model.pads) == 45
    assert model.ports()["pressure"] == "/lucsHand/pressure:o"
    text = hand_urdf(model)
    assert '<joint name="lift" type="prismatic">' in text
    assert 'lower="0.00000000" upper="0.17000000"' in text  # metres, not radians


def test_joint_kind_is_checked_and_prismatic_limits_stay_in_metres():
    with pytest.raises(ValueError, match="kind"):
        Joint("j", "a", "b", (0, 0, 0), (0, 0, 1), (0, 1), kind="ball")


def grasp(object_name: str, commander=ONE_GRASP, config: HapticGraspConfig | None = None):
    """One exploration of `commander`'s grasps; the records and the scene's final reading."""
    scene = HapticScene(sensor_rng=np.random.default_rng(0))
    driver = HapticExplorer(object_name, seed=5, commander=commander,
                            grasp=config or HapticGraspConfig())  # fmt: skip
    driver.reset(scene)
    records, ends = [], []
    while not driver.done:
        record = driver.cycle(scene, None, None)
        records.append(record)
        if record["grasp_end"]:
            reading = scene.read_sensors()
            ends.append((scene.joint_positions()[2:], reading.pressure.copy()))
    health = scene.is_healthy()
    object_xyz = scene.object_pose()[0]
    scene.close()
    return records, ends, health, object_xyz


@pytest.fixture(scope="module")
def block():
    return grasp("block-1")


@pytest.fixture(scope="module")
def sphere():
    return grasp("boccia")


def first_step(records, segment: int, states) -> int:
    return next(i for i, r in enumerate(records) if r["segments"][segment] in states)


@pytest.mark.physics
def test_proximal_stops_at_contact_then_distal_starts(block):
    records, ends, health, object_xyz = block
    assert health == "" and len(ends) == 1
    final = np.array(next(r["segments"] for r in records if r["grasp_end"]))
    assert (final[0::2] == STOP_THRESHOLD).all(), final  # the block stops every proximal
    assert np.isin(final[1::2], (STOP_THRESHOLD, STOP_LIMIT)).all(), final
    for finger in range(3):
        proximal, distal = 2 * finger, 2 * finger + 1
        stopped = first_step(records, proximal, (STOP_THRESHOLD, STOP_LIMIT, 4))
        started = first_step(records, distal, (MOVING,))
        assert started >= stopped, (finger, stopped, started)
        assert all(r["segments"][distal] == IDLE for r in records[:stopped]
                   if r["phase"] == "close")  # fmt: skip
    assert abs(object_xyz[0]) < 0.01 and abs(object_xyz[1]) < 0.01  # the clamp held it


@pytest.mark.physics
def test_free_segments_stop_at_their_limit():
    """With a threshold no contact reaches and nothing to grasp above the object, every
    segment closes to its maximal position."""
    high = HapticCommanderConfig(grasps=1, lifts_m=(0.0,), wrist_deg=(0.0,))
    records, ends, health, _ = grasp("boccia", high, HapticGraspConfig(threshold_counts=1e6))
    final = next(r["segments"] for r in records if r["grasp_end"])
    assert health == "" and final[0::2] == [STOP_LIMIT] * 3, final


@pytest.mark.physics
def test_the_hand_takes_the_shape_of_the_object(block, sphere):
    ((block_angles, _),) = block[1]
    ((sphere_angles, _),) = sphere[1]
    # on the block the distal segments stay splayed along its flat sides; on the sphere
    # they curl in under its equator
    assert sphere_angles[1::2].mean() - block_angles[1::2].mean() > 10.0, (
        sphere_angles,
        block_angles,
    )


@pytest.mark.physics
def test_sensors_light_in_a_graded_pattern(block, sphere, model):
    """Fig. 3: a grasp lights many of the 45 sensors with graded readings (the cover spreads
    each contact over neighbouring sensors, the full scale is the servos' squeeze), not 2-4
    saturated ones, and the sensors away from the contacts read their noise."""
    pads = segment_pads(model)
    for _, ends, _, _ in (block, sphere):
        ((_, pressure),) = ends
        assert pressure.shape == (45,)
        lit = pressure > 30  # 10 x the noise's sd
        assert 10 <= lit.sum() < 45, pressure  # a pattern, not everything (it was 2-4)
        assert pressure.max() < 0.9 * model.pressure_counts, pressure  # none saturated
        assert np.ptp(pressure[lit]) > 200, pressure  # graded, not all alike
        assert (pressure < 15).sum() >= 5, pressure  # far from the contacts: noise
    ((_, pressure),) = block[1]
    for segment, idx in pads.items():  # the block presses every segment's plate
        assert (pressure[idx] > 100).any(), segment


@pytest.mark.physics
def test_objects_stand_with_their_top_at_the_fixture_height():
    with HapticScene() as scene:
        for name, height in (("boccia", 0.072), ("cylinder", 0.121), ("block-2", 0.110)):
            scene.place_object(name, (0.002, -0.001), yaw_deg=30.0)
            xyz = scene.object_pose()[0]
            assert xyz[2] == pytest.approx(TOP_Z - height / 2, abs=1e-6)
            scene.advance(10)
            assert np.allclose(scene.object_pose()[0], xyz, atol=1e-4)  # clamped
