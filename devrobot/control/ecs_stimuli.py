"""The 9 ECS stimuli of seed 003 as wrenches at the top of the held bar, and a seeded schedule.

Pure numpy (no pybullet). The paper's experimenter "manually applied the external stimulus at
the top of the held object in an intuitive way" (section III-B); here a trial is a wrench at
the bar's top, in the hand frame of `devrobot.sim.ecs_scene`:
    x  along the fingers (wrist -> knuckles), y  the bar's axis (towards the thumb, world up),
    z  the palm normal (out of the palm, towards the held bar).
Classes (`ECS_CLASSES` order) and their wrench directions (documented choice):
    forward  +x force        backward  -x force     (the top pushed along the fingers / back)
    left     +z force        right     -z force     (the top pulled off the palm / pushed onto it)
    none     no wrench (the hand holds the bar, nobody touches it)
    pull     +y force (along the axis, out of the hand)   push  -y force (into the hand)
    twist_cw -y torque (clockwise seen from the top)      twist_ccw  +y torque

A trial is shaped like a person's push: a raised-cosine onset ramp (`ONSET_S`), a hold
(`HOLD_S`) with a slow tremor of the magnitude (`TREMOR`, 1-3 Hz), a raised-cosine release
(`RELEASE_S`), a magnitude drawn per trial (`FORCE_N`, `AXIAL_N`, `TORQUE_NM`) and an
off-axis share (`OFF_AXIS`: a person never pushes exactly along an axis). Trials are separated
by rests (`REST_S`, no wrench, trial -1: not dataset frames).

`schedule(samples_per_class, rng)` plans the trials of one recording: every class gets exactly
`samples_per_class` trial frames (onset, hold and release included), split into trials of
`TRIAL_S` on average, all classes' trials in random order; trial ids 0.. in time order.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from devrobot.data.ecs_features import ECS_CLASSES, FRAME_RATE_HZ

FORCE_N = (0.4, 1.2)  # N: lateral pushes at the top (forward, backward, left, right)
AXIAL_N = (0.5, 1.5)  # N: pull, push
TORQUE_NM = (0.015, 0.05)  # N m: twists
ONSET_S = (0.15, 0.40)
RELEASE_S = (0.10, 0.30)
TRIAL_S = 1.6  # s: mean trial length (onset + hold + release)
MIN_TRIAL_S = 0.6
REST_S = (0.3, 0.7)
TREMOR = 0.10  # share of the magnitude
TREMOR_HZ = (1.0, 3.0)
OFF_AXIS = 0.15  # the largest off-axis share of a trial's direction

_DIRECTIONS = {  # class -> (force direction, torque direction), hand frame
    "forward": ((1, 0, 0), (0, 0, 0)),
    "backward": ((-1, 0, 0), (0, 0, 0)),
    "left": ((0, 0, 1), (0, 0, 0)),
    "right": ((0, 0, -1), (0, 0, 0)),
    "none": ((0, 0, 0), (0, 0, 0)),
    "pull": ((0, 1, 0), (0, 0, 0)),
    "push": ((0, -1, 0), (0, 0, 0)),
    "twist_cw": ((0, 0, 0), (0, -1, 0)),
    "twist_ccw": ((0, 0, 0), (0, 1, 0)),
}


def class_direction(name: str) -> tuple[np.ndarray, np.ndarray]:
    """(force (3,), torque (3,)) unit directions of class `name` (zeros for "none")."""
    if name not in _DIRECTIONS:
        raise ValueError(f"unknown ECS class {name!r}; expected one of {ECS_CLASSES}")
    force, torque = _DIRECTIONS[name]
    return np.array(force, dtype=float), np.array(torque, dtype=float)


@dataclass(frozen=True)
class Trial:
    """One stimulus trial: frames of `rest` before it (no wrench), then `onset`, `hold`,
    `release` frames of the wrench `magnitude` x (`force_dir`, `torque_dir`) (N, N m), its
    tremor (`tremor_hz`, `tremor_phase` rad)."""

    trial: int
    ecs_class: str
    rest: int
    onset: int
    hold: int
    release: int
    magnitude: float
    force_dir: tuple[float, float, float]
    torque_dir: tuple[float, float, float]
    tremor_hz: float
    tremor_phase: float

    @property
    def frames(self) -> int:
        """Labelled frames of the trial (onset + hold + release)."""
        return self.onset + self.hold + self.release

    def envelope(self, k: np.ndarray | int) -> np.ndarray:
        """Share (0..1) of the magnitude at trial frame(s) `k` (0 = the first onset frame)."""
        k = np.asarray(k, dtype=float)
        up = 0.5 - 0.5 * np.cos(np.pi * (k + 1) / (self.onset + 1))
        down_k = k - (self.onset + self.hold)
        down = 0.5 + 0.5 * np.cos(np.pi * (down_k + 1) / (self.release + 1))
        tremor = 1.0 + TREMOR * np.sin(
            2 * np.pi * self.tremor_hz * k / FRAME_RATE_HZ + self.tremor_phase
        )
        shape = np.where(k < self.onset, up, np.where(down_k >= 0, down, 1.0))
        return np.clip(shape * tremor, 0.0, None) * ((k >= 0) & (k < self.frames))

    def wrench(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """(force (3,) N, torque (3,) N m) in the hand frame at trial frame `k`."""
        share = float(self.envelope(k)) * self.magnitude
        return share * np.asarray(self.force_dir), share * np.asarray(self.torque_dir)


def _draw_direction(base: np.ndarray, rng: np.random.Generator) -> tuple[float, ...]:
    if not base.any():
        return (0.0, 0.0, 0.0)
    off = rng.normal(size=3)
    off -= off @ base * base  # perpendicular to the class's axis
    norm = np.linalg.norm(off)
    off = off / norm * rng.uniform(0.0, OFF_AXIS) if norm > 0 else off
    v = base + off
    return tuple(float(x) for x in v / np.linalg.norm(v))


def _magnitude(name: str, rng: np.random.Generator) -> float:
    if name == "none":
        return 0.0
    low, high = (
        TORQUE_NM if name.startswith("twist") else AXIAL_N if name in ("pull", "push") else FORCE_N
    )
    return float(rng.uniform(low, high))


def _split(total: int, rng: np.random.Generator) -> list[int]:
    """`total` frames as trials of about `TRIAL_S` each (none shorter than `MIN_TRIAL_S`
    unless `total` itself is)."""
    mean = TRIAL_S * FRAME_RATE_HZ
    n = max(1, int(round(total / mean)))
    shortest = int(MIN_TRIAL_S * FRAME_RATE_HZ)
    n = max(1, min(n, total // max(shortest, 1)))
    weights = rng.uniform(0.6, 1.4, size=n)
    sizes = np.floor(total * weights / weights.sum()).astype(int)
    sizes[: total - sizes.sum()] += 1
    return [int(s) for s in sizes]


def schedule(samples_per_class: int, rng: np.random.Generator) -> list[Trial]:
    """The trials of one recording (see the module docstring), in time order."""
    if samples_per_class < 3:
        raise ValueError(f"samples_per_class must be >= 3 frames, got {samples_per_class}")
    planned = []
    for name in ECS_CLASSES:
        force_base, torque_base = class_direction(name)
        for size in _split(samples_per_class, rng):
            onset = min(int(round(rng.uniform(*ONSET_S) * FRAME_RATE_HZ)), size // 3)
            release = min(int(round(rng.uniform(*RELEASE_S) * FRAME_RATE_HZ)), size // 3)
            planned.append(dict(
                ecs_class=name, onset=onset, hold=size - onset - release, release=release,
                magnitude=_magnitude(name, rng), force_dir=_draw_direction(force_base, rng),
                torque_dir=_draw_direction(torque_base, rng),
                tremor_hz=float(rng.uniform(*TREMOR_HZ)),
                tremor_phase=float(rng.uniform(0.0, 2 * math.pi)),
            ))  # fmt: skip
    order = rng.permutation(len(planned))
    trials = []
    for k, index in enumerate(order):
        rest = int(round(rng.uniform(*REST_S) * FRAME_RATE_HZ))
        trials.append(Trial(trial=k, rest=rest, **planned[int(index)]))
    return trials


def schedule_frames(trials: list[Trial]) -> int:
    """Frames the stimulus phase of `trials` lasts (rests included)."""
    return sum(t.rest + t.frames for t in trials)


class StimulusPlayer:
    """Plays a schedule frame by frame: `next()` -> (trial id or -1, class or "", force (3,),
    torque (3,)) for the coming frame; `done` after the last trial. `position` (frames played)
    is its whole state: a player built on the same schedule and given it continues exactly."""

    def __init__(self, trials: list[Trial]) -> None:
        self.trials = trials
        starts = np.cumsum([0] + [t.rest + t.frames for t in trials])
        self._starts = starts  # frame at which each trial's rest begins
        self.total = int(starts[-1])
        self.position = 0

    @property
    def done(self) -> bool:
        return self.position >= self.total

    def at(self, frame: int) -> tuple[int, str, np.ndarray, np.ndarray]:
        """What stimulus frame `frame` (0-based within the stimulus phase) carries."""
        if not 0 <= frame < self.total:
            raise IndexError(f"stimulus frame {frame} outside 0..{self.total - 1}")
        i = int(np.searchsorted(self._starts, frame, side="right") - 1)
        trial = self.trials[i]
        k = frame - int(self._starts[i]) - trial.rest
        if k < 0:
            return -1, "", np.zeros(3), np.zeros(3)
        force, torque = trial.wrench(k)
        return trial.trial, trial.ecs_class, force, torque

    def next(self) -> tuple[int, str, np.ndarray, np.ndarray]:
        out = self.at(self.position)
        self.position += 1
        return out


def trials_table(trials: list[Trial]) -> list[dict]:
    """JSON-ready rows of a schedule (for a recording's summary)."""
    return [asdict(t) for t in trials]
