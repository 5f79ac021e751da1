"""The grasp scene's hand ports as sensor streams (devrobot.sim.sensors.hand_sources)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from devrobot.config import HandPortsConfig, PortsConfig
from devrobot.sim.sensors import SensorStreams, hand_sources

DT = 1.0 / 300.0


def test_hand_ports_share_one_reading_and_copy_their_values():
    class FakeHandScene:
        def __init__(self) -> None:
            self.backend = SimpleNamespace(step_count=7)
            self.reads = 0
            self.reading = SimpleNamespace(bend=np.arange(5.0), pressure=np.arange(15))
            self.hand = SimpleNamespace(servo_angles_deg=lambda: np.full(13, 2.5))

        @property
        def time(self) -> float:
            return self.backend.step_count / 300.0

        def read_sensors(self):
            self.reads += 1
            return self.reading

    names = {"bend": "/h/bend:o", "pressure": "/h/pressure:o", "motors": "/h/motors/state:o"}
    ports = HandPortsConfig()
    streams = SensorStreams(ports, 1 / 300, np.random.default_rng(0), hand_sources(names, ports))
    assert streams.ports == list(names.values())
    for s in streams.streams:
        s.next_step = 0
    scene = FakeHandScene()
    samples = {s.port: s for s in streams.sample_due(scene)}
    assert scene.reads == 1  # bend and pressure come from one reading (one noise draw)
    np.testing.assert_array_equal(samples["/h/bend:o"].values, np.arange(5.0))
    np.testing.assert_array_equal(samples["/h/pressure:o"].values, np.arange(15))
    np.testing.assert_array_equal(samples["/h/motors/state:o"].values, np.full(13, 2.5))
    assert samples["/h/bend:o"].values is not scene.reading.bend  # a copy, not the reading
    assert samples["/h/bend:o"].tx == pytest.approx(7 / 300 + ports.epoch_offset)


def test_two_sources_on_one_port_are_rejected():
    names = {"bend": "/h/x", "pressure": "/h/x", "motors": "/h/m"}
    with pytest.raises(ValueError, match="port twice"):
        SensorStreams(PortsConfig(), DT, np.random.default_rng(0),
                      hand_sources(names, HandPortsConfig()))  # fmt: skip
