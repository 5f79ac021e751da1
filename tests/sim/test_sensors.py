"""Sensor streams (SPEC 2.3): schedule, stamps and values against a direct reference."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from devrobot.config import PortsConfig
from devrobot.icub import SKIN_PARTS
from devrobot.sim.sensors import SensorStreams

DT = 1.0 / 240.0


class FakeScene:
    """What `SensorStreams.sample_due` reads: the step clock, motors and skin ports."""

    def __init__(self) -> None:
        self.backend = SimpleNamespace(step_count=0)
        self.reads = 0

    @property
    def time(self) -> float:
        return self.backend.step_count * DT

    def motor_state(self):
        k = self.backend.step_count
        return np.arange(35.0) + k, np.zeros(35)

    def read_skin(self):
        self.reads += 1
        k = float(self.backend.step_count % 256)
        return SimpleNamespace(ports={p: np.full(192, k) for p in SKIN_PARTS})


def reference_schedule(ports: PortsConfig, seed: int, n_steps: int) -> list[tuple]:
    """The stream rules written out with Generator.uniform: first time U(0, period_max); next
    time t + U(period_min, period_max), sampled at the first step at or after it; rx = tx +
    latency_mean + U(-1, 1) latency_jitter, never before the stream's previous rx."""
    rng = np.random.default_rng(seed)
    timings = [ports.joints] * 3 + [ports.skin] * 4
    next_time = [float(rng.uniform(0.0, t.period_max)) for t in timings]
    last_rx = [-math.inf] * 7
    seq = [0] * 7
    out = []
    for step in range(1, n_steps + 1):
        t = step * DT
        for k, timing in enumerate(timings):
            if math.ceil(next_time[k] / DT - 1e-9) > step:
                continue
            tx = t + ports.epoch_offset
            latency = timing.latency_mean + rng.uniform(-1.0, 1.0) * timing.latency_jitter
            rx = max(tx + latency, last_rx[k])
            out.append((k, seq[k], tx, rx))
            seq[k] += 1
            last_rx[k] = rx
            next_time[k] = max(next_time[k] + rng.uniform(timing.period_min, timing.period_max),
                               t + 1e-9)  # fmt: skip
    return out


def test_streams_follow_the_reference_schedule_bit_for_bit():
    ports = PortsConfig()
    streams = SensorStreams(ports, DT, np.random.default_rng(11))
    scene = FakeScene()
    index = {s.port: k for k, s in enumerate(streams.streams)}
    got = []
    for step in range(1, 2401):  # 10 s
        scene.backend.step_count = step
        for sample in streams.sample_due(scene):
            got.append((index[sample.port], sample.seq, sample.tx, sample.rx))
            k = index[sample.port]
            if k < 3:  # torso, left arm, right arm: their motor slices, copied
                expected = (np.arange(35.0) + step)[[slice(0, 3), slice(3, 19), slice(19, 35)][k]]
                np.testing.assert_array_equal(sample.values, expected)
            else:
                assert (sample.values == step % 256).all()
    assert got == reference_schedule(ports, 11, 2400)
    assert len(got) > 2000


def test_one_skin_read_serves_every_skin_port_due_at_a_step():
    streams = SensorStreams(PortsConfig(), DT, np.random.default_rng(0))
    scene = FakeScene()
    for s in streams.streams:
        s.next_step = 0  # all seven due now
    samples = streams.sample_due(scene)
    assert len(samples) == 7 and scene.reads == 1
    assert [s.seq for s in samples] == [0] * 7
