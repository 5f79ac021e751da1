"""The 4-phase control loop of seed 003 (SPEC 6.7, the paper's Fig. 11a) as a pure state machine.

One call of ``ControlLoop.step`` per 150 Hz control cycle. The loop does not touch the
simulator: the caller runs the grasp controller, the live filter and the CNN, and tells the
loop what they said; the loop says which phase it is in and what the task conditioner decided.

Phases (``PHASES``):

1. ``"grasp"``: the closed-loop grasp (eq. 6) runs; the caller reports ``grasp_done=True`` on
   the cycle it finishes (every finger past T_g, the thumb last).
2. ``"pre_ecs"``: the grasp settles for ``settle_cycles``, then the pre-ECS baseline: the
   caller re-baselines its live filter (Algorithm 1's initialization, X̄ from the last third of
   ``baseline_cycles`` frames) on the held object, so that the grasp's own forces are
   subtracted from what the classifier sees.
3. ``"identify"``: every cycle one filtered 15 x 33 frame goes through the CNN; the class it
   gives is passed to ``step(ecs=...)`` and
4. the task conditioner (``HandoverConditioner`` or ``BallHitConditioner``) turns the stream
   of classes into a decision in the same cycle (the paper runs phases 3 and 4 together).

Task conditioners (pure, fed one class per cycle, classes as names of ``ECS_CLASSES`` or
their indices):

- Handover: "If the ECS output was switched from 'none' to interested ECS and remained at T
  cycles (T = 10), then the handover decision would be triggered" (seed 003, §III-C-1), the
  interested ECS being pull and push. Here the conditioner is *armed* by a cycle of "none"
  (the egg held quietly); a run of ``persist`` consecutive cycles of one interested class
  while armed releases. Any other class ends the run (a flicker shorter than T never
  releases) but does not disarm: transitional frames between "none" and the pull (the
  person's hand closing on the egg may read as a push or a shear first) only restart the
  count. Once released the conditioner stays released.
- Ball hit: "The recognition results were determined by the identified ECS that appeared
  first after the switch from 'none'" (§III-C-2): twist clockwise -> left hit, twist
  counterclockwise -> right hit; any other first class is a recognized hit of class
  ``"other"`` (a misrecognition). After a hit the classes of the next ``refractory_cycles``
  (1 s = 150 cycles) are ignored, as the racket recovers from its shaking; then a new hit
  needs "none" again before the next switch.

Sign convention of the twists (``TWIST_SIDE``): the bar axis points from the hand to the top
of the held object (the racket's head), twist_cw is a negative torque about it (clockwise
seen from the top, looking down the bar axis at the hand). The shuttle flies at the face of
the head from the front: a hit on the left half of the face (left as seen by the person who
releases the shuttle, facing the head) pushes that half away and turns the head clockwise
seen from the top, i.e. twist_cw, which the paper maps to "left hit"; the right half turns it
counterclockwise -> "right hit". ``devrobot.sim.ecs_tasks`` places the pendulums that way.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from devrobot.data.ecs_features import ECS_CLASSES, FRAME_RATE_HZ

__all__ = [
    "HANDOVER_PERSIST",
    "HANDOVER_TRIGGERS",
    "PHASES",
    "REFRACTORY_S",
    "TWIST_SIDE",
    "BallHitConditioner",
    "ControlLoop",
    "Hit",
    "HandoverConditioner",
    "class_name",
]

PHASES: tuple[str, ...] = ("grasp", "pre_ecs", "identify")
"""The loop's phases in order; phase 4 (the conditioner) runs inside "identify"."""
HANDOVER_PERSIST = 10  # T (cycles) of seed 003's handover conditioner
HANDOVER_TRIGGERS: tuple[str, ...] = ("pull", "push")
REFRACTORY_S = 1.0  # s after a hit whose classes are ignored (seed 003)
TWIST_SIDE: dict[str, str] = {"twist_cw": "left", "twist_ccw": "right"}
"""The paper's ball-hit mapping: first ECS after "none" -> the half of the racket hit."""
NONE = "none"


def class_name(ecs) -> str:
    """The ECS class name of `ecs` (a name of ``ECS_CLASSES`` or its index)."""
    if isinstance(ecs, str):
        if ecs not in ECS_CLASSES:
            raise ValueError(f"unknown ECS class {ecs!r}; expected one of {ECS_CLASSES}")
        return ecs
    k = int(ecs)
    if not 0 <= k < len(ECS_CLASSES):
        raise ValueError(f"ECS class index {k} is outside 0..{len(ECS_CLASSES) - 1}")
    return ECS_CLASSES[k]


class HandoverConditioner:
    """Release when pull or push persists `persist` cycles after "none" (seed 003, T = 10).

    ``update(ecs)`` -> True on the cycle the release is decided (once); ``released`` stays
    True afterwards, ``release_cycle`` is the index (0-based, counting ``update`` calls) of
    that cycle. ``run`` is the length of the current run of one interested class.
    """

    def __init__(self, persist: int = HANDOVER_PERSIST,
                 triggers: tuple[str, ...] = HANDOVER_TRIGGERS) -> None:  # fmt: skip
        if int(persist) < 1:
            raise ValueError(f"persist must be >= 1 cycle, got {persist}")
        self.persist = int(persist)
        self.triggers = tuple(class_name(t) for t in triggers)
        if NONE in self.triggers:
            raise ValueError("'none' cannot trigger a handover")
        self.armed = False
        self.run = 0
        self._run_class = ""
        self.released = False
        self.release_cycle: int | None = None
        self.cycle = -1

    def update(self, ecs) -> bool:
        self.cycle += 1
        name = class_name(ecs)
        if self.released:
            return False
        if name == NONE:
            self.armed = True
            self.run = 0
            self._run_class = ""
            return False
        if not self.armed or name not in self.triggers:
            self.run = 0  # another class ends the run; it does not disarm
            self._run_class = ""
            return False
        self.run = self.run + 1 if name == self._run_class else 1
        self._run_class = name
        if self.run >= self.persist:
            self.released = True
            self.release_cycle = self.cycle
            return True
        return False


@dataclass(frozen=True)
class Hit:
    """One recognized ball hit: the cycle of the switch from "none", the class the CNN gave
    first, and the side it means ("left", "right", or "other" for a non-twist class)."""

    cycle: int
    ecs: str
    side: str


@dataclass
class BallHitConditioner:
    """The first ECS after "none" names the hit; the next `refractory_cycles` are ignored.

    ``update(ecs)`` -> a ``Hit`` on the cycle a hit is recognized, else None; ``hits`` lists
    them. ``refractory_cycles`` defaults to 1 s at 150 Hz.
    """

    refractory_cycles: int = int(round(REFRACTORY_S * FRAME_RATE_HZ))
    sides: dict[str, str] = field(default_factory=lambda: dict(TWIST_SIDE))
    hits: list[Hit] = field(default_factory=list)
    cycle: int = -1
    _quiet_until: int = -1
    _previous: str = ""

    def __post_init__(self) -> None:
        if int(self.refractory_cycles) < 0:
            raise ValueError(f"refractory_cycles must be >= 0, got {self.refractory_cycles}")
        for name in self.sides:
            class_name(name)

    @property
    def refractory(self) -> bool:
        """True while the classes are being ignored after a hit."""
        return self.cycle <= self._quiet_until

    def update(self, ecs) -> Hit | None:
        self.cycle += 1
        name = class_name(ecs)
        if self.cycle <= self._quiet_until:
            # ignored: and the switch that counts next must come from a "none" seen after it
            self._previous = ""
            return None
        previous, self._previous = self._previous, name
        if previous != NONE or name == NONE:
            return None
        hit = Hit(self.cycle, name, self.sides.get(name, "other"))
        self.hits.append(hit)
        self._quiet_until = self.cycle + int(self.refractory_cycles)
        return hit


class ControlLoop:
    """The phases of the 4-phase loop, advanced one control cycle per ``step``.

    `settle_cycles`: cycles after the grasp before the pre-ECS baseline starts (the fingers
    and the object come to rest); `baseline_cycles`: frames of the pre-ECS baseline (Algorithm
    1's L1 = 300, 2 s at 150 Hz). `conditioner`: a ``HandoverConditioner`` or a
    ``BallHitConditioner`` fed the classes of the "identify" phase.

    ``step(grasp_done=..., ecs=...)`` returns the phase the cycle ran in and advances:
    "grasp" until ``grasp_done``; "pre_ecs" for settle + baseline cycles (``baselining`` says
    when the caller should be feeding its live filter's baseline: the last `baseline_cycles`
    of the phase); "identify" from then on, where `ecs` (the CNN's class) must be given and
    goes to the conditioner, whose decision is in ``decision`` (True / a Hit / None).
    ``trace`` keeps (phase index, class index or -1) per cycle for the figures.
    """

    def __init__(self, conditioner, *, settle_cycles: int = 75,
                 baseline_cycles: int = 300) -> None:  # fmt: skip
        if int(settle_cycles) < 0 or int(baseline_cycles) < 3:
            raise ValueError(
                f"settle_cycles must be >= 0 and baseline_cycles >= 3, got {settle_cycles}, "
                f"{baseline_cycles}"
            )
        self.conditioner = conditioner
        self.settle_cycles = int(settle_cycles)
        self.baseline_cycles = int(baseline_cycles)
        self.phase = PHASES[0]
        self.cycle = -1
        self.phase_start: dict[str, int] = {PHASES[0]: 0}
        self._pre_ecs_cycles = 0
        self.decision = None
        self._phase_trace: list[int] = []
        self._class_trace: list[int] = []

    @property
    def baselining(self) -> bool:
        """True in the cycles whose frames form the pre-ECS baseline."""
        return self.phase == "pre_ecs" and self._pre_ecs_cycles >= self.settle_cycles

    def step(self, *, grasp_done: bool = False, ecs=None) -> str:
        self.cycle += 1
        ran = self.phase
        self.decision = None
        k = -1
        if ran == "grasp":
            if grasp_done:
                self._enter("pre_ecs")
        elif ran == "pre_ecs":
            self._pre_ecs_cycles += 1
            if self._pre_ecs_cycles >= self.settle_cycles + self.baseline_cycles:
                self._enter("identify")
        else:
            if ecs is None:
                raise ValueError(f"cycle {self.cycle}: the identify phase needs the CNN's class")
            name = class_name(ecs)
            k = ECS_CLASSES.index(name)
            self.decision = self.conditioner.update(name)
        self._phase_trace.append(PHASES.index(ran))
        self._class_trace.append(k)
        return ran

    def _enter(self, phase: str) -> None:
        self.phase = phase
        self.phase_start[phase] = self.cycle + 1

    @property
    def trace(self) -> tuple[np.ndarray, np.ndarray]:
        """(phase index per cycle, class index per cycle or -1 outside "identify")."""
        return np.asarray(self._phase_trace, dtype=np.int64), np.asarray(
            self._class_trace, dtype=np.int64
        )
