"""Sensor streams with their own period, jitter and transport latency (SPEC 2.3).

Each stream samples at the first physics step at or after its scheduled time; the next time is
drawn as `t + U(period_min, period_max)`. A sample is stamped with the sim time at which it was
sensed plus the epoch offset (tx); the receive time rx = tx + U(latency_mean +- latency_jitter),
never earlier than the stream's previous rx (a port never reorders its messages). Values: arm
and torso states in degrees (16 / 3 motors, iCub order), skin ports as 192 / 384 values 0..255.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from devrobot.config import PortsConfig, StreamTiming
from devrobot.icub import SIDES, SKIN_PARTS, arm_port_name, skin_port_name, torso_port_name


class Sample(NamedTuple):
    """One message on one port: envelope count, tx and rx times (s, epoch), values."""

    port: str
    seq: int
    tx: float
    rx: float
    values: np.ndarray


@dataclass
class Stream:
    """One port's schedule. `source` says what it reads: 'torso', 'left_arm', 'skin:left_hand'."""

    port: str
    source: str
    timing: StreamTiming
    next_time: float  # s of sim time
    next_step: int
    seq: int = 0
    last_rx: float = -math.inf
    # What `source` reads, resolved once: the skin part ('' for joints) and the motor slice.
    skin_part: str = field(init=False, repr=False, compare=False)
    motors: slice | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        self.skin_part = self.source[5:] if self.source.startswith("skin:") else ""
        self.motors = None if self.skin_part else _MOTOR_SLICES[self.source]


class SensorStreams:
    """The seven ports of the self-touch scene: torso, two arms, four skin parts."""

    def __init__(self, ports: PortsConfig, physics_dt: float, rng: np.random.Generator) -> None:
        self.config = ports
        self.physics_dt = physics_dt
        self.rng = rng
        sources = [(torso_port_name(ports.prefix), "torso", ports.joints)]
        sources += [(arm_port_name(s, ports.prefix), f"{s}_arm", ports.joints) for s in SIDES]
        sources += [(skin_port_name(p, ports.prefix), f"skin:{p}", ports.skin) for p in SKIN_PARTS]
        self.streams: list[Stream] = []
        for port, source, timing in sources:
            first = float(rng.uniform(0.0, timing.period_max))  # random phase per stream
            self.streams.append(Stream(port, source, timing, first, self._step_at(first)))

    @property
    def ports(self) -> list[str]:
        return [s.port for s in self.streams]

    def _step_at(self, t: float) -> int:
        return math.ceil(t / self.physics_dt - 1e-9)

    def next_due_step(self) -> int:
        return min(s.next_step for s in self.streams)

    def sample_due(self, scene) -> list[Sample]:
        """Sample every stream due at the scene's current step and reschedule it."""
        step = scene.backend.step_count
        due = [s for s in self.streams if s.next_step <= step]
        if not due:
            return []
        t = scene.time
        tx = t + self.config.epoch_offset
        draw = self.rng.random  # U(a, b) = a + (b - a) U(0, 1): Generator.uniform's own formula
        motors = None
        skin = None
        out = []
        for s in due:
            if s.skin_part:
                if skin is None:
                    skin = scene.read_skin().ports
                values = skin[s.skin_part]
            else:
                if motors is None:
                    motors = scene.motor_state()[0]
                values = motors[s.motors].copy()
            timing = s.timing
            latency = timing.latency_mean + (-1.0 + 2.0 * draw()) * timing.latency_jitter
            rx = max(tx + latency, s.last_rx)
            out.append(Sample(s.port, s.seq, tx, rx, values))
            s.seq += 1
            s.last_rx = rx
            low = timing.period_min
            s.next_time += float(low + (timing.period_max - low) * draw())
            s.next_time = max(s.next_time, t + 1e-9)
            s.next_step = self._step_at(s.next_time)
        return out

    # -- checkpoints ----------------------------------------------------------------------------
    def state(self) -> list[dict]:
        return [
            {"port": s.port, "next_time": s.next_time, "next_step": s.next_step, "seq": s.seq,
             "last_rx": s.last_rx if math.isfinite(s.last_rx) else None}
            for s in self.streams
        ]  # fmt: skip

    def load_state(self, state: list[dict]) -> None:
        by_port = {entry["port"]: entry for entry in state}
        for s in self.streams:
            entry = by_port[s.port]
            s.next_time = float(entry["next_time"])
            s.next_step = int(entry["next_step"])
            s.seq = int(entry["seq"])
            s.last_rx = -math.inf if entry["last_rx"] is None else float(entry["last_rx"])


_MOTOR_SLICES = {"torso": slice(0, 3), "left_arm": slice(3, 19), "right_arm": slice(19, 35)}
