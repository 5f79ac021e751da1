"""Cog's trials (seed 002, ch. 4) in simulation: hardness curls, slips, grasp actions.

One trial runs in a fresh `CogScene` from its own seed (so a trial's numbers do not depend on
which trials ran before it) and returns a `CogTrace`: one sample every `SAMPLE_PERIOD` = 0.14 s
(the 6811's recording rate, section 4.2.1), the columns the cog dataset has (`sensor_columns`),
the ground-truth slip label and the object's displacement relative to the hand.

- hardness (section 4.2.1): the object is held in front of the palm (the experimenter's hand:
  a fixed support); one finger (default the middle one) folds in 3 s (its PID target ramps
  0 -> 255), holds 2 s and straightens in 3 s; the other motors stay open.
- slip (section 4.2.2): the paper cup is held, the hand grasps it (all fingers and the thumb
  at a duty limit drawn per trial), the support lets go and the grip settles (a non-slip
  stretch), then the trial loosens the grip (duty limit ramps down) or loads the cup (water
  poured in: its mass grows) until it slips; the hand then grips hard, and once the cup has
  stopped the grip has settled again (a new non-slip stretch, if the cup was caught). In a
  third of the trials (`MISSED_CATCH_SHARE`) the hand misses the slip: the perturbation goes on
  and the cup slides out of the hand, as it does from a too-light grasp; the trial records until
  the cup has touched nothing for 0.28 s. A drop is a slip (the object moves in the hand while
  its readings fall to 0): without these trials the slip network never saw one.
- grasp (section 4.2.3): one of `GRASP_ACTIONS` closes on the object while it is held, the
  support lets go (the hold test: the grip alone holds it for `HOLD_S` s); `stable` = the
  object moved less than `HOLD_TOLERANCE_M` from where the grip settled and still touches the
  hand; `crushed` = the grip force exceeded the object's crush force.

Slip ground truth (the "visual" label, section 4.2.2): the object moving in the hand NOW. A
sample is `slip` when, after the grip first settled, the object's centre in the palm frame has
moved more than `SLIP_MOTION_M` (1.5 mm, about 5 mm/s) over the last `SLIP_WINDOW_S` = 0.28 s
(the slip network's two time steps). `object_disp_m` keeps the displacement since the grip
last settled (`SLIP_THRESHOLD_M`, 3 mm, is what the slip trial's hand reacts to and what a
grasp's hold test measures against). The grip settles when the support lets go (slip, grasp)
and again, in slip trials, once the object has moved less than 1 mm over 0.28 s after a slip.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from devrobot.control.cog_control import PIDGains
from devrobot.sim.cog_scene import CogScene, compliance_class, crush_force
from devrobot.sim.hands import cog

SAMPLE_PERIOD = 0.14  # s: the 6811 records every 0.14 s (section 4.2.1)
SLIP_THRESHOLD_M = 0.003  # m of object displacement since the grip settled: the hand reacts
SLIP_WINDOW_S = 0.28  # s: the slip label looks back over the slip network's two time steps
SLIP_MOTION_M = 0.0015  # m moved within SLIP_WINDOW_S that is a slip (5 mm/s; the settled grip
# of a soft object creeps well under it, a slipping cup moves centimetres per second)
RELEASE_S = 1.5  # s: the support lets go (slip, grasp trials)
SETTLE_S = 0.5  # s after that the grip has settled (a soft object sinks into its grip first)
HOLD_S = 2.0  # s of the grasp trial's hold test
HOLD_TOLERANCE_M = 0.010  # m: a grasp that let the object move more failed
FOLD_S, HOLD_FOLD_S, STRAIGHTEN_S = 3.0, 2.0, 3.0  # the hardness curl (section 4.2.1)
HARDNESS_DUTY = 1.0  # PWM duty limit of the curling finger: it folds at the motor's full
# strength (stall: 20 N of cable, about 2 N per phalanx), slowly (the PID loop below): at half
# strength the finger sank under 1 mm into every object but the sponge, and Δt and the max
# force hardly told the classes apart
# the hardness program's soft PID loop: the finger gives way to what it presses (a stiff loop
# drives through a compliant object at the ramp's pace and hides its compliance)
HARDNESS_GAINS = PIDGains(gain=0.005, integral_time=1.0, derivative_time=0.01, integral_limit=0.15)
HARDNESS_XYZ = (0.095, 0.0, 0.042)  # m, palm frame: the object held near the knuckle, where
# the proximal phalanx presses into it near the joint (most pot travel per mm of squash)
GRASP_XYZ = (0.075, 0.0, 0.040)  # m, palm frame: between the fingers and the thumb
CUP_XYZ = (0.070, 0.0, 0.047)
TRIAL_KINDS = ("hardness", "slip", "grasp")
MISSED_CATCH_SHARE = 1.0 / 3.0  # slip trials where the hand misses the slip and the cup falls
# out (the drop a too-light grasp makes in its hold test: the slip network must see it as slip)
SLIP_STEP_SAMPLES = 2  # samples between the slip network's two time steps (0.28 s)


@dataclass(frozen=True)
class GraspAction:
    """A candidate grasp: which motors close (thumb, index, middle, ring) and the PWM duty
    limit they close with (the grip strength: stall tension x duty)."""

    name: str
    motors: tuple[bool, bool, bool, bool]
    duty: float


GRASP_ACTIONS: tuple[GraspAction, ...] = (
    GraspAction("pinch-medium", (True, True, False, False), 0.45),
    GraspAction("pinch-firm", (True, True, False, False), 0.70),
    GraspAction("tripod-light", (True, True, True, False), 0.25),
    GraspAction("tripod-firm", (True, True, True, False), 0.70),
    GraspAction("power-light", (True, True, True, True), 0.20),
    GraspAction("power-medium", (True, True, True, True), 0.45),
    GraspAction("power-firm", (True, True, True, True), 0.95),
    GraspAction("hook", (False, True, True, True), 0.95),
)
"""The 8 candidate grasp actions of the reinforced probability net (index = action): pinch =
thumb + index, tripod = thumb + index + middle, power = thumb + all three fingers, hook = the
three fingers without the thumb; the duty limit sets the grip force (stall torque x duty).
Success = stable and not crushed. Measured (seed 0): the softest class (cog-1) holds only with
the medium pinch (firmer grips crush it, light ones let it slip out), middle classes with
several (pinch, tripod-light, power-medium), the hard one (cog-8, the heaviest) only with the
firm grips (pinch-firm, tripod-firm, power-medium/-firm, hook); power-light always slips."""


def sensor_columns() -> list[str]:
    """The per-sample value columns in port order: pot:<motor>, current:<motor>,
    fsr:<sensor>, strip:<k>."""
    cols = [f"pot:{m}" for m in cog.MOTORS] + [f"current:{m}" for m in cog.MOTORS]
    cols += [f"fsr:{n}" for n in cog.FSR_NAMES] + [f"strip:{k}" for k in range(cog.STRIPS)]
    return cols


PORT_SLICES = {
    "pot": slice(0, 4), "current": slice(4, 8), "fsr": slice(8, 23), "strip": slice(23, 27),
}  # fmt: skip
"""Where each port's values sit in a sample row of `sensor_columns()`."""


def port_names(prefix: str = "/cogHand") -> dict[str, str]:
    return {name: f"{prefix}/{name}:o" for name in PORT_SLICES}


@dataclass
class CogTrace:
    """One trial: `time` (T,) s since its start; `columns` name -> (T,) arrays (the dataset's
    names: pot:*, current:*, fsr:*, strip:* int64 counts, `object_disp_m` float64 m, `slip`
    bool); `slip` (T,) bool ground truth; `stable`, `crushed` (grasp trials; False else);
    `info`: kind, object, finger, action, seed, grip force, what the trial did."""

    time: np.ndarray
    columns: dict[str, np.ndarray]
    slip: np.ndarray
    stable: bool = False
    crushed: bool = False
    info: dict = field(default_factory=dict)
    grip_force: np.ndarray | None = None  # (T,) N between hand and object (ground truth)

    def values(self) -> np.ndarray:
        """(T, 27) int64 sensor values in `sensor_columns()` order."""
        return np.stack([self.columns[c] for c in sensor_columns()], axis=1)


class _Sampler:
    """Samples the scene every SAMPLE_PERIOD and tracks the object relative to the hand."""

    def __init__(self, scene: CogScene, rng: np.random.Generator) -> None:
        self.scene = scene
        self.rng = rng
        self.rows: list[np.ndarray] = []
        self.times: list[float] = []
        self.disp: list[float] = []
        self.grip: list[float] = []
        self.settled = False  # the grip has settled once (slip is measured from then on)
        self.settled_at: list[bool] = []
        self.epoch = 0  # how many times the grip has settled
        self.epochs: list[int] = []
        self.ref: np.ndarray | None = scene.object_in_palm()
        self.where: list[np.ndarray] = []  # the object in the palm frame at each sample (m)
        self.max_grip = 0.0

    def settle(self) -> None:
        """The grip settled now: displacement is measured from here."""
        self.ref = self.scene.object_in_palm()
        self.settled = True
        self.epoch += 1

    def displacement(self) -> float:
        here = self.scene.object_in_palm()
        if here is None or self.ref is None:
            return 0.0
        return float(np.linalg.norm(here - self.ref))

    def sample(self) -> None:
        r = self.scene.read(self.rng)
        self.rows.append(np.concatenate([r.pot, r.current, r.fsr, r.strip]).astype(np.int64))
        self.times.append(self.scene.time)
        self.disp.append(self.displacement())
        here = self.scene.object_in_palm()
        self.where.append(np.full(3, np.nan) if here is None else np.asarray(here, float))
        self.grip.append(self.scene.grip_force())
        self.settled_at.append(self.settled)
        self.epochs.append(self.epoch)
        self.max_grip = max(self.max_grip, self.grip[-1])

    def trace(self, **kw) -> CogTrace:
        values = np.array(self.rows, dtype=np.int64).reshape(-1, 27)
        disp = np.array(self.disp)
        slip = slip_label(np.array(self.where).reshape(-1, 3), np.array(self.epochs))
        columns = {c: values[:, k] for k, c in enumerate(sensor_columns())}
        columns["object_disp_m"] = disp
        columns["slip"] = slip
        return CogTrace(np.array(self.times), columns, slip, grip_force=np.array(self.grip), **kw)


def slip_label(where: np.ndarray, epochs: np.ndarray) -> np.ndarray:
    """(T,) bool: the object moved more than SLIP_MOTION_M (m) over the last SLIP_WINDOW_S
    (in samples of SAMPLE_PERIOD) within one settled grip. `where`: (T, 3) the object's centre
    in the palm frame (m), NaN without an object; `epochs`: (T,) how many times the grip had
    settled at each sample (0 = not yet: the support holds it, or it is still sinking into the
    grip; a window across a new settling -- the catch -- does not count)."""
    epochs = np.asarray(epochs)
    lag = int(round(SLIP_WINDOW_S / SAMPLE_PERIOD))
    out = np.zeros(len(where), dtype=bool)
    if len(where) > lag:
        step = np.nan_to_num(np.linalg.norm(where[lag:] - where[:-lag], axis=1), nan=0.0)
        same = (epochs[lag:] == epochs[:-lag]) & (epochs[lag:] > 0)
        out[lag:] = (step > SLIP_MOTION_M) & same
    return out


def _run(scene: CogScene, sampler: _Sampler, seconds: float, policy) -> None:
    """`seconds` of sim time: `policy(scene, t)` every control step, a sample every 0.14 s,
    the largest grip force tracked. Raises RuntimeError on a physics blow-up."""
    per_sample = int(round(SAMPLE_PERIOD / scene.control_dt))
    n = int(round(seconds / scene.control_dt))
    for k in range(n):
        policy(scene, scene.time)
        scene.control()
        scene.step_physics(scene.control_steps)
        if (k + 1) % per_sample == 0:
            sampler.sample()
            why = scene.is_healthy()
            if why:
                raise RuntimeError(f"physics blew up at t = {scene.time:.2f} s ({why})")


def _jitter(rng: np.random.Generator, xyz, mm: float = 1.0) -> tuple[float, float, float]:
    d = rng.uniform(-mm, mm, 3) / 1000.0
    return (xyz[0] + d[0], xyz[1] + d[1] * 0.0, xyz[2] + d[2])


def hardness_trial(
    object: str, seed: int, finger: str = "middle", duty: float | None = None
) -> CogTrace:
    """Curl `finger` around `object` (3 s fold, 2 s hold, 3 s straighten), object held; the
    motor's duty cycle limited to `duty` (default `HARDNESS_DUTY`)."""
    if finger not in cog.FINGERS:
        raise ValueError(f"finger must be one of {cog.FINGERS}, got {finger!r}")
    rng = np.random.default_rng(np.random.SeedSequence([seed, 14_001]))
    motor = cog.MOTORS.index(finger)
    with CogScene(gains=HARDNESS_GAINS) as scene:
        scene.place_object(object, _jitter(rng, HARDNESS_XYZ), support=True)
        scene.pid.duty_limit = np.full(4, HARDNESS_DUTY if duty is None else float(duty))
        sampler = _Sampler(scene, rng)
        sampler.sample()  # t = 0: the open hand

        def curl(sc: CogScene, t: float) -> None:
            if t < FOLD_S:
                level = t / FOLD_S
            elif t < FOLD_S + HOLD_FOLD_S:
                level = 1.0
            else:
                level = max(0.0, 1.0 - (t - FOLD_S - HOLD_FOLD_S) / STRAIGHTEN_S)
            targets = np.zeros(4)
            targets[motor] = 255.0 * level
            sc.set_targets(targets)

        _run(scene, sampler, FOLD_S + HOLD_FOLD_S + STRAIGHTEN_S, curl)
        info = _info("hardness", object, seed, finger=finger, max_grip_n=sampler.max_grip)
        return sampler.trace(info=info)


def slip_trial(object: str = "paper-cup", seed: int = 0) -> CogTrace:
    """Grasp `object` (the paper cup), let the grip settle, then loosen or load until it
    slips, grip hard and let it settle again (see the module docstring)."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 14_002]))
    duty = float(rng.uniform(0.30, 0.45))
    mode = "loosen" if rng.random() < 0.5 else "load"
    rate = float(rng.uniform(0.06, 0.15)) if mode == "loosen" else float(rng.uniform(0.03, 0.08))
    hold_s = float(rng.uniform(0.8, 1.6))  # the first non-slip stretch after the support lets go
    missed = bool(rng.random() < MISSED_CATCH_SHARE)  # the hand misses this slip: it goes on
    # loosening (or the cup filling) until the cup has slid out of the hand -- a drop
    with CogScene() as scene:
        scene.place_object(object, _jitter(rng, CUP_XYZ), support=True)
        scene.pid.duty_limit = np.full(4, duty)
        sampler = _Sampler(scene, rng)
        sampler.sample()
        state = {"phase": "grasp", "t0": 0.0, "slipped_at": None, "track": []}
        window = int(round(0.28 / scene.control_dt))

        def policy(sc: CogScene, t: float) -> None:
            sc.set_targets(np.full(4, 255.0))
            phase = state["phase"]
            if phase == "grasp" and t >= RELEASE_S:
                sc.release_support()
                state.update(phase="settling", t0=t)
            elif phase == "settling" and t >= state["t0"] + SETTLE_S:
                sampler.settle()
                state.update(phase="hold", t0=t)
            elif phase == "hold" and t >= state["t0"] + hold_s:
                state.update(phase="perturb", t0=t)
            elif phase == "perturb":
                if mode == "loosen":
                    sc.pid.duty_limit = np.maximum(0.02, sc.pid.duty_limit - rate * sc.control_dt)
                else:
                    sc.add_mass(rate * sc.control_dt)
                if state["slipped_at"] is None and sampler.displacement() > SLIP_THRESHOLD_M:
                    state["slipped_at"] = t
                    if not missed:
                        sc.pid.duty_limit = np.full(4, 0.95)  # the hand grips hard
                        state.update(phase="catch", t0=t)
            elif phase == "catch":
                track = state["track"]
                track.append(sc.object_in_palm())
                if len(track) > window and t >= state["t0"] + 0.28:
                    moved = float(np.linalg.norm(track[-1] - track[-1 - window]))
                    if moved < 1e-3 and sc.object_contacts() > 0:
                        sampler.settle()  # caught: the grip has settled again
                        state.update(phase="after", t0=t)
                    del track[: len(track) - window - 1]

        limit = 9.0
        lost = 0  # samples in a row without any contact between the hand and the cup
        while scene.time < limit - 1e-9:
            _run(scene, sampler, SAMPLE_PERIOD, policy)
            if state["phase"] == "after" and scene.time >= state["t0"] + 1.0:
                break
            lost = (
                lost + 1 if state["slipped_at"] is not None and not scene.object_contacts() else 0
            )
            if lost >= SLIP_STEP_SAMPLES:
                break  # dropped: the cup has left the hand (its fall's last rows are recorded)
        info = _info("slip", object, seed, mode=mode, duty=duty, rate=rate,
                     slipped_at=state["slipped_at"], caught=state["phase"] == "after",
                     missed=missed, dropped=lost >= SLIP_STEP_SAMPLES,
                     max_grip_n=sampler.max_grip)  # fmt: skip
        return sampler.trace(info=info)


def grasp_trial(object: str, action: int, seed: int) -> CogTrace:
    """Grasp action `action` (index into GRASP_ACTIONS) on `object`, then the hold test."""
    if not 0 <= int(action) < len(GRASP_ACTIONS):
        raise ValueError(f"action must be 0..{len(GRASP_ACTIONS) - 1}, got {action!r}")
    act = GRASP_ACTIONS[int(action)]
    rng = np.random.default_rng(np.random.SeedSequence([seed, 14_003, int(action)]))
    with CogScene() as scene:
        scene.place_object(object, _jitter(rng, GRASP_XYZ), support=True)
        scene.pid.duty_limit = np.full(4, act.duty)
        used = np.array(act.motors, bool)
        sampler = _Sampler(scene, rng)
        sampler.sample()
        state = {"released": False, "settled": False}

        def policy(sc: CogScene, t: float) -> None:
            sc.set_targets(np.where(used, 255.0, 0.0))
            if not state["released"] and t >= RELEASE_S:
                sc.release_support()
                state["released"] = True
            if not state["settled"] and t >= RELEASE_S + SETTLE_S:
                sampler.settle()
                state["settled"] = True

        _run(scene, sampler, RELEASE_S + SETTLE_S + HOLD_S, policy)
        held = sampler.displacement() < HOLD_TOLERANCE_M and scene.object_contacts() > 0
        crushed = sampler.max_grip > crush_force(object)
        info = _info("grasp", object, seed, action=int(action), action_name=act.name,
                     max_grip_n=sampler.max_grip, hold_from_s=RELEASE_S)  # fmt: skip
        return sampler.trace(stable=bool(held), crushed=bool(crushed), info=info)


def _info(kind: str, object: str, seed: int, **extra) -> dict:
    out = {"kind": kind, "object": object, "seed": int(seed), "finger": "", "action": -1,
           "compliance": compliance_class(object)}  # fmt: skip
    out.update(extra)
    if isinstance(out.get("max_grip_n"), float) and not math.isfinite(out["max_grip_n"]):
        out["max_grip_n"] = None
    return out


def run_trial(kind: str, object: str, seed: int, *, finger: str = "middle",
              action: int = 0) -> CogTrace:  # fmt: skip
    """Dispatch one trial by kind."""
    if kind == "hardness":
        return hardness_trial(object, seed, finger)
    if kind == "slip":
        return slip_trial(object, seed)
    if kind == "grasp":
        return grasp_trial(object, action, seed)
    raise ValueError(f"trial kind must be one of {TRIAL_KINDS}, got {kind!r}")


def curl_features(trace: CogTrace, finger: str = "middle") -> tuple[int, int]:
    """The two numbers of a hardness curl (section 4.2.1) from an in-memory trace: Δt in units
    of 0.14 s and the finger's largest FSR reading as 7 bits, by the learners' own rule
    (`devrobot.models.cog_features.curl_features`)."""
    from devrobot.models.cog_features import curl_features as features

    fsr = np.stack([trace.columns[c] for c in trace.columns
                    if c.startswith(f"fsr:{finger}_")], axis=1)  # fmt: skip
    return features(trace.columns[f"pot:{finger}"], fsr)
