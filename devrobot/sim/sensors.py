"""Sensor streams with their own period, jitter and transport latency (SPEC 2.3).

A scene declares what it publishes as `StreamSource`s: a port name, a `StreamTiming`, and a
function of the scene that reads the values (`read`, optionally narrowed by `pick`: ports that
share one reading, such as the four skin parts or the three motor groups, name the same `read`
and each picks its part, so the reading is taken once per physics step however many ports are
due). `selftouch_sources` are the seven ports of the self-touch scene, `hand_sources` the three
ports of a hand in the grasp scene.

Each stream samples at the first physics step at or after its scheduled time; the next time is
drawn as `t + U(period_min, period_max)`. A sample is stamped with the sim time at which it was
sensed plus the epoch offset (tx); the receive time rx = tx + U(latency_mean +- latency_jitter),
never earlier than the stream's previous rx (a port never reorders its messages). Values:
self-touch arm and torso states in degrees (16 / 3 motors, iCub order), skin ports as 192 / 384
values 0..255; hand bend sensors in degrees, pressure pads in ADC counts, servo angles in
degrees (`devrobot.sim.grasp_scene`).
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from devrobot.config import HandPortsConfig, PortsConfig, StreamTiming
from devrobot.icub import SIDES, SKIN_PARTS, arm_port_name, skin_port_name, torso_port_name


class Sample(NamedTuple):
    """One message on one port: envelope count, tx and rx times (s, epoch), values."""

    port: str
    seq: int
    tx: float
    rx: float
    values: np.ndarray


@dataclass(frozen=True)
class StreamSource:
    """What one port publishes. `read(scene)` takes a reading of the scene now; `pick(reading)`
    gives this port's 1-D values from it (None: the reading is the values). Sources with the
    same `read` share one reading per physics step. `name` says what it reads ('torso',
    'left_arm', 'skin:left_hand', 'bend', ...)."""

    port: str
    name: str
    timing: StreamTiming
    read: Callable[[Any], Any]
    pick: Callable[[Any], np.ndarray] | None = None


@dataclass
class Stream:
    """One port's schedule: next sampling time (s of sim time) and step, envelope count, last
    rx. `source` is the name of what it reads (`StreamSource.name`)."""

    port: str
    source: str
    timing: StreamTiming
    next_time: float  # s of sim time
    next_step: int
    seq: int = 0
    last_rx: float = -math.inf
    read: Callable[[Any], Any] | None = None
    pick: Callable[[Any], np.ndarray] | None = None


class SensorStreams:
    """The streams of a scene's ports, scheduled on the one sim clock.

    `ports`: the ports config whose `epoch_offset` (s) stamps the samples; `sources`: the
    scene's ports (default: the seven ports of the self-touch scene, `selftouch_sources(ports)`).
    Each stream's first sampling time is drawn from `rng` in source order."""

    def __init__(
        self,
        ports: PortsConfig | HandPortsConfig,
        physics_dt: float,
        rng: np.random.Generator,
        sources: Sequence[StreamSource] | None = None,
    ) -> None:
        self.config = ports
        self.physics_dt = physics_dt
        self.rng = rng
        if sources is None:
            sources = selftouch_sources(ports)
        names = [s.port for s in sources]
        if len(set(names)) != len(names):
            raise ValueError(f"sensor sources name a port twice: {names}")
        self.streams: list[Stream] = []
        for src in sources:
            first = float(rng.uniform(0.0, src.timing.period_max))  # random phase per stream
            self.streams.append(
                Stream(src.port, src.name, src.timing, first, self._step_at(first),
                       read=src.read, pick=src.pick)
            )  # fmt: skip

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
        readings: dict[Callable, Any] = {}  # one reading per read function at this step
        out = []
        for s in due:
            reading = readings.get(s.read)
            if reading is None:
                reading = readings[s.read] = s.read(scene)
            values = reading if s.pick is None else s.pick(reading)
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


# -- the self-touch scene's ports ----------------------------------------------------------------
MOTOR_SLICES = {"torso": slice(0, 3), "left_arm": slice(3, 19), "right_arm": slice(19, 35)}
"""Where each joint port's motors sit in `SelfTouchScene.motor_state()` (35 motors, degrees)."""


def _motor_degrees(scene) -> np.ndarray:
    return scene.motor_state()[0]


def _skin_ports(scene) -> dict[str, np.ndarray]:
    return scene.read_skin().ports


class _MotorSlice:
    """A copy of one port's motors out of the 35 motor angles."""

    def __init__(self, motors: slice) -> None:
        self.motors = motors

    def __call__(self, degrees: np.ndarray) -> np.ndarray:
        return degrees[self.motors].copy()


def selftouch_sources(ports: PortsConfig) -> list[StreamSource]:
    """Torso, left arm, right arm (joint timing), then the four skin parts (skin timing)."""
    joints = [("torso", torso_port_name(ports.prefix))]
    joints += [(f"{s}_arm", arm_port_name(s, ports.prefix)) for s in SIDES]
    sources = [
        StreamSource(port, name, ports.joints, _motor_degrees, _MotorSlice(MOTOR_SLICES[name]))
        for name, port in joints
    ]
    sources += [
        StreamSource(skin_port_name(p, ports.prefix), f"skin:{p}", ports.skin, _skin_ports,
                     operator.itemgetter(p))
        for p in SKIN_PARTS
    ]  # fmt: skip
    return sources


# -- a hand's ports (the grasp scene) ------------------------------------------------------------
def _hand_reading(scene):
    return scene.read_sensors()


def _bend_values(reading) -> np.ndarray:
    return reading.bend.copy()


def _pressure_values(reading) -> np.ndarray:
    return reading.pressure.copy()


def _servo_degrees(scene) -> np.ndarray:
    return scene.hand.servo_angles_deg()


def hand_sources(port_names: dict[str, str], ports: HandPortsConfig) -> list[StreamSource]:
    """The three ports of a hand (`HandModel.ports()`): bend sensors (deg), pressure pads
    (counts), servo angles (deg), with the timings of `ports` (a `HandPortsConfig`)."""
    return [
        StreamSource(port_names["bend"], "bend", ports.bend, _hand_reading, _bend_values),
        StreamSource(port_names["pressure"], "pressure", ports.pressure, _hand_reading,
                     _pressure_values),
        StreamSource(port_names["motors"], "motors", ports.motors, _servo_degrees),
    ]  # fmt: skip
