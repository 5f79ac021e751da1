"""The GTac-Hand's closed-loop grasp (seed 003 section III-C, eq. 6) and its 4 grasp gestures.

Every control step (one 150 Hz frame) the controller feeds the raw skin frame to a
`devrobot.data.ecs_features.LiveFeatures` (Algorithm 1: baseline, subtraction, moving average
of 6, contact gate) and computes for every finger f, on the filtered values,

    g_f = (1/3) sum over its 3 sections of sqrt(dBx^2 + dBy^2 + (a dBz + (1 - a) SR)^2)   (eq. 6)

with a = 0.3 and SR the summed FA-I taxels of the section. A closing finger's motor target
advances by `step_deg` = 1.5 deg per control step until g_f > T_g = 100 (then the motor holds
that target: the grasp is gentle, force-closed) or until the motor's range ends (the finger met
nothing). The fingers of a gesture close group by group (`Gesture.groups`, e.g. index and
middle first), the thumb's flexion after all of them. The first `BASELINE_SAMPLES` frames (2 s
of the open, untouched hand) only initialize the filter; the thumb's abduction is set to the
gesture's angle when the grasp starts and the fingers start once it is there.

Gestures (`GESTURES`; seed 003 Fig. 7 shows four gestures without describing them: this is a
documented choice of four ways to hold the bar that differ in which fingers close, in what
order, and where the thumb opposes them):
  0 "power":        all four fingers together, thumb abducted 90 deg (opposing, over the bar)
  1 "index-middle": index + middle first, then ring + little (the paper's Gesture-2 example,
                    "the index finger m_i and middle finger m_m"), thumb at 80 deg
  2 "tripod":       index + middle only (ring and little stay open), thumb at 90 deg
  3 "three-finger": index + middle + ring (the little finger stays open), thumb at 75 deg
                    (it meets the bar lower on its side; at 60 deg the thumb no longer
                    opposes the fingers and the bar falls out once the fixture lets go)

Usable outside a recording (the live loops): `EcsGrasp(gesture).update(raw_frame)` returns the
motor targets (deg) to command this step (or {} when nothing changes); `done` once the thumb
has stopped; `state()` / `load_state` for checkpoints. `run_grasp(scene, gesture)` runs the
rest + grasp on an `EcsScene` and returns the controller.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devrobot.data.ecs_features import BASELINE_SAMPLES, N_TAXELS, LiveFeatures
from devrobot.sim.hands.gtac import FINGERS, MOTOR_RANGE_DEG

A_WEIGHT = 0.3  # a of eq. 6
T_G = 100.0  # T_g of eq. 6 (counts)
STEP_DEG = 1.5  # motor increment per control step
ABDUCTION_TOLERANCE_DEG = 3.0  # the fingers start once the thumb is this close to its angle
ABDUCTION_WAIT_STEPS = 90  # ... or after 0.6 s at 150 Hz
FINGER_MOTORS = {"thumb": "thumb_flexion", "index": "index", "middle": "middle",
                 "ring": "ring", "little": "little"}  # fmt: skip


@dataclass(frozen=True)
class Gesture:
    """A grasp gesture: `groups` of long fingers closed one group after the other (the thumb
    always last), the thumb's abduction (deg)."""

    name: str
    groups: tuple[tuple[str, ...], ...]
    thumb_abduction_deg: float


GESTURES: tuple[Gesture, ...] = (
    Gesture("power", (("index", "middle", "ring", "little"),), 90.0),
    Gesture("index-middle", (("index", "middle"), ("ring", "little")), 80.0),
    Gesture("tripod", (("index", "middle"),), 90.0),
    Gesture("three-finger", (("index", "middle", "ring"),), 75.0),
)


def grasp_signal(filtered: np.ndarray, a: float = A_WEIGHT) -> np.ndarray:
    """(5,) g_f of eq. 6 from filtered signals (15, 19) (rows k = 3 f + s, counts)."""
    g = np.asarray(filtered, dtype=np.float64).reshape(len(FINGERS), 3, N_TAXELS + 3)
    sr = g[..., :N_TAXELS].sum(axis=-1)
    db = g[..., N_TAXELS:]
    # eq. 6: mean_s sqrt(dBx^2 + dBy^2 + (a dBz + (1 - a) SR)^2)
    per_section = np.sqrt(db[..., 0] ** 2 + db[..., 1] ** 2 + (a * db[..., 2] + (1 - a) * sr) ** 2)
    return per_section.mean(axis=1)


class EcsGrasp:
    """The closed-loop grasp of one gesture (index into `GESTURES` or a `Gesture`)."""

    def __init__(
        self,
        gesture: int | Gesture = 0,
        *,
        t_g: float = T_G,
        a: float = A_WEIGHT,
        step_deg: float = STEP_DEG,
        live: LiveFeatures | None = None,
    ) -> None:
        self.gesture = GESTURES[gesture] if isinstance(gesture, int) else gesture
        self.t_g, self.a, self.step_deg = float(t_g), float(a), float(step_deg)
        self.live = live or LiveFeatures(swf=False)
        self.max_deg = MOTOR_RANGE_DEG[1]
        self.targets = {name: 0.0 for name in FINGER_MOTORS.values()}
        self.stopped: dict[str, str] = {}  # finger -> "touch" or "limit", in stopping order
        self.stop_g: dict[str, float] = {}  # finger -> its g_f when it stopped
        self.stage = 0  # 0 abduction, 1..len(groups) the groups, then the thumb, then done
        self.wait = 0
        self.g = np.zeros(len(FINGERS))
        self.steps = 0  # grasp steps (after the baseline)

    @property
    def done(self) -> bool:
        return "thumb" in self.stopped

    @property
    def stages(self) -> list[tuple[str, ...]]:
        return [*self.gesture.groups, ("thumb",)]

    def closing(self) -> tuple[str, ...]:
        """The fingers closing now."""
        if self.stage == 0 or self.done:
            return ()
        return tuple(f for f in self.stages[self.stage - 1] if f not in self.stopped)

    def update(self, raw, thumb_abduction_deg: float | None = None) -> dict[str, float]:
        """Feed one raw frame (285,); returns the servo targets (deg) to command now.
        `thumb_abduction_deg`: the thumb's measured abduction (the fingers wait for it; None:
        wait `ABDUCTION_WAIT_STEPS`)."""
        if self.live.feed(raw) is None or self.done:  # still initializing the baseline
            return {}
        self.g = grasp_signal(self.live.filtered, self.a)
        self.steps += 1
        if self.stage == 0:
            self.wait += 1
            there = thumb_abduction_deg is not None and (
                abs(thumb_abduction_deg - self.gesture.thumb_abduction_deg)
                <= ABDUCTION_TOLERANCE_DEG
            )
            if there or self.wait >= ABDUCTION_WAIT_STEPS:
                self.stage = 1
            return {"thumb_abduction": self.gesture.thumb_abduction_deg}
        out = {}
        for finger in self.closing():
            motor = FINGER_MOTORS[finger]
            f = FINGERS.index(finger)
            if self.g[f] > self.t_g or self.targets[motor] >= self.max_deg:
                # eq. 6: stop at g_f > T_g (or where the motor's range ends: nothing met)
                self.stopped[finger] = "touch" if self.g[f] > self.t_g else "limit"
                self.stop_g[finger] = float(self.g[f])
                continue
            self.targets[motor] = min(self.targets[motor] + self.step_deg, self.max_deg)
            out[motor] = self.targets[motor]
        if not self.closing():
            self.stage += 1
        return out

    # -- checkpoints ----------------------------------------------------------------------------
    def state(self) -> dict:
        return {
            "targets": dict(self.targets), "stopped": dict(self.stopped),
            "stop_g": dict(self.stop_g), "stage": self.stage,
            "wait": self.wait, "g": self.g.tolist(), "steps": self.steps,
            "live": self.live.state(),
        }  # fmt: skip

    def load_state(self, state: dict) -> None:
        self.targets = {k: float(v) for k, v in state["targets"].items()}
        self.stopped = dict(state["stopped"])
        self.stop_g = {k: float(v) for k, v in state["stop_g"].items()}
        self.stage = int(state["stage"])
        self.wait = int(state["wait"])
        self.g = np.asarray(state["g"], dtype=np.float64)
        self.steps = int(state["steps"])
        self.live.load_state(state["live"])


def run_grasp(scene, gesture: int | Gesture = 0, *, max_steps: int = 1500,
              rest_frames: int = BASELINE_SAMPLES) -> EcsGrasp:  # fmt: skip
    """On an `EcsScene` with the object already placed (in its fixture): `rest_frames` control
    steps of the untouched hand (the baseline), then the closed-loop grasp until the thumb
    stops (at most `max_steps` steps). Returns the controller (its `g`, `stopped`)."""
    grasp = EcsGrasp(gesture)
    abduction = scene.hand.servo_names.index("thumb_abduction")
    for _ in range(rest_frames + max_steps):
        targets = grasp.update(scene.skin_frame(), float(scene.hand.servo_angles_deg()[abduction]))
        if targets:
            scene.hand.set_servo_targets(targets)
        if grasp.done:
            break
        scene.advance(1)
    return grasp
