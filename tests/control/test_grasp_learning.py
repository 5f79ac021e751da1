"""The learning run's schedule, its sensor field, and one short run on the real hand.

The real-hand runs (seed 004, Fig. 4 / Fig. 8): the hand-designed network with the default
actuation on one object and seed, learning on and off. With learning the random share starts at
~theta2, the fingers find the object, the hold survives the tilted test, the random share falls
below 10 % before removal and rises again once the object is gone, and the fingers re-open.
Without learning the same exploration keeps ~theta2 of the motor neurons firing randomly and
none fires by itself. (The table over objects x seeds: experiments/grasp_tuning.py.)
"""

from __future__ import annotations

import numpy as np
import pytest

from devrobot.config import ConfigError, GraspSchedule
from devrobot.control.genome import default_spec
from devrobot.control.grasp_learning import sensor_field
from devrobot.control.ligand import SENSOR_NAMES
from devrobot.pipeline.grasp import Trial, start_trial, trial_metrics
from devrobot.sim.hands.builder import hand_model


def test_schedule_tilts_up_holds_and_levels():
    s = GraspSchedule()
    tilts = [s.tilt_at(k) for k in range(s.cycles)]
    assert tilts[: s.tilt_cycle] == [0.0] * s.tilt_cycle
    assert tilts[s.tilt_cycle + s.tilt_cycles - 1] == s.tilt_deg
    assert set(tilts[s.tilt_cycle + s.tilt_cycles : s.hold_end]) == {s.tilt_deg}
    assert s.hold_end - (s.tilt_cycle + s.tilt_cycles) == s.hold_cycles
    assert tilts[s.tilt_end - 1] == 0.0 and tilts[s.tilt_end :] == [0.0] * (s.cycles - s.tilt_end)
    assert np.all(np.diff(tilts[s.tilt_cycle : s.tilt_cycle + s.tilt_cycles]) > 0)
    assert s.tilt_end <= s.remove_cycle


def test_schedule_refuses_a_test_after_removal():
    with pytest.raises(ConfigError, match="holding test"):
        GraspSchedule(tilt_cycle=150, remove_cycle=160)
    with pytest.raises(ConfigError, match="place_cycle"):
        GraspSchedule(cycles=10, place_cycle=10)
    assert GraspSchedule(tilt_cycle=0).tilt_at(120) == 0.0  # no test


def test_sensor_field_puts_each_reading_where_the_network_expects_it():
    model = hand_model("tendon13")
    pressure = np.zeros(len(model.pads))
    names = model.pad_names
    pressure[names.index("palm")] = 1023
    pressure[names.index("ring_tip")] = 511.5
    pressure[names.index("little_middle")] = 102.3
    for k, name in enumerate(names):
        if name.startswith("back_"):
            pressure[k] = 1023 * (k % 2)
    bend = np.array([0.0, 45.0, 90.0, 0.0, 9.0])  # thumb .. little
    field = sensor_field(model, pressure, bend)
    at = dict(zip(SENSOR_NAMES, field))
    assert at["palm"] == 1.0 and at["tip_ring"] == 0.5 and at["mid_little"] == pytest.approx(0.1)
    assert at["tip_thumb"] == 0.0 and at["mid_index"] == 0.0
    assert at["bend_index"] == 0.5 and at["bend_middle"] == 1.0 and at["bend_little"] == 0.1
    backs = [pressure[k] / 1023 for k, n in enumerate(names) if n.startswith("back_")]
    assert at["back_mean"] == pytest.approx(np.mean(backs))
    assert field.shape == (16,) and field.min() >= 0 and field.max() <= 1


# --- one short run on the real hand ----------------------------------------------------------
OBJECT, SEED = "cylinder-50", 2
SHORT = GraspSchedule(cycles=190, snapshot_cycles=())  # the test at 110, removal at 160


def real_run(learning: bool) -> dict:
    trial = Trial(OBJECT, SEED, schedule=SHORT, learning=learning)
    run, scene = start_trial(trial)
    try:
        weights_start = run.network.weights_hidden_motor
        while not run.done:
            run.cycle(scene)
        flexors = [f.flexors[0] for f in scene.model.fingers]
        targets = scene.hand.servo_targets_deg()
        return {
            "run": run,
            "metrics": trial_metrics(trial, run),
            "weights_start": weights_start,
            "flexor_end": [targets[name] for name in flexors],
            "flexor_open": [scene.model.open_servo_deg.get(name, 0.0) for name in flexors],
        }
    finally:
        scene.close()


def firing(run, start: int, stop: int) -> tuple[float, float]:
    """Mean shares of motor neurons firing randomly / by themselves over cycles [start, stop)."""
    part = run.records[start:stop]
    n = part[0].n_motor
    return (float(np.mean([r.fired_random / n for r in part])),
            float(np.mean([r.fired_self / n for r in part])))  # fmt: skip


@pytest.mark.physics
def test_real_hand_learns_to_hold_through_the_tilt_and_reopens():
    out = real_run(learning=True)
    run, s, theta2 = out["run"], SHORT, default_spec().theta2
    random_start, self_start = firing(run, s.place_cycle, s.place_cycle + 10)
    assert abs(random_start - theta2) < 0.12 and self_start < 0.05, (random_start, self_start)
    # exploration finds the object: 3+ fingers on it before the test, still on it at its end
    assert max(r.fingers for r in run.records[s.place_cycle : s.tilt_cycle]) >= 3
    assert run.records[s.hold_end - 1].fingers >= s.min_fingers
    assert run.hold_success and run.hold_force > 0.5, (run.hold_success, run.hold_force)
    # Fig. 8: random firing below 10 % before removal, the learned neurons fire by themselves
    random_before, self_before = firing(run, s.remove_cycle - 10, s.remove_cycle)
    assert random_before < 0.10 and self_before > 0.8, (random_before, self_before)
    assert out["metrics"]["firing.random_share_before_removal"] == pytest.approx(random_before)
    # the object is taken away: exploration restarts, nothing fires by itself, the hand opens
    random_after, self_after = firing(run, s.remove_cycle + 10, s.cycles)
    assert abs(random_after - theta2) < 0.12 and self_after == 0.0, (random_after, self_after)
    assert all(c <= 0 for r in run.records[s.remove_cycle :] for c in r.commands)
    np.testing.assert_allclose(out["flexor_end"], out["flexor_open"])


@pytest.mark.physics
def test_real_hand_without_learning_keeps_exploring():
    out = real_run(learning=False)
    run, s, theta2 = out["run"], SHORT, default_spec().theta2
    random_before, _ = firing(run, s.remove_cycle - 10, s.remove_cycle)
    assert abs(random_before - theta2) < 0.12, random_before
    assert all(r.fired_self == 0 for r in run.records)
    np.testing.assert_array_equal(run.network.weights_hidden_motor, out["weights_start"])
    assert not run.hold_success  # this seed's random walk alone lets the object go
