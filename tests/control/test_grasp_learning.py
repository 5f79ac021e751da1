"""The learning run's schedule, its sensor field, and one short run on the real hand."""

from __future__ import annotations

import numpy as np
import pytest

from devrobot.config import ConfigError, GraspSchedule
from devrobot.control.grasp_learning import sensor_field
from devrobot.control.ligand import SENSOR_NAMES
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
