"""The live ECS loops of seed 003: handover of an egg and ball-hit on a held racket, with the
trained CNN in the loop (SPEC 6.7; the paper's Figs. 11-12).

Every trial runs the 4-phase loop (``devrobot.control.ecs_conditioner.ControlLoop``) at the
hand's 150 Hz control cycle (2 physics steps of 1/300 s) in an ``EcsScene``:

1. rest (the open, untouched hand: the grasp filter's Algorithm-1 baseline, 300 frames) and
   the closed-loop grasp of eq. 6 (``devrobot.control.ecs_grasp``) on the object the
   fixture holds in the open hand; the fixture lets go when the grasp is done;
2. pre-ECS: the grasp settles (``settle_s``), then a fresh live filter (Algorithm 1 + SWF,
   ``ecs_features.LiveFeatures``) takes its 300-frame baseline on the held object (baseline
   "held"; with a model trained on a recording's dataset, baseline "open", the filter keeps
   the open hand's baseline as the dataset's features do: ``model_baseline``);
3. ECS identification: each cycle the live 15 x 33 frame goes through the trained CNN in numpy
   (``NumpyCNN``, one forward pass per cycle, no Keras in the loop), and
4. the task conditioner turns the classes into the decision: handover (pull / push held 10
   cycles after "none" -> open the hand) or ball hit (first ECS after "none": twist CW ->
   left, twist CCW -> right; 1 s ignored after each).

Handover (``run_handover``): the egg (``devrobot.sim.ecs_tasks.EGG``) in the hand; a
``Holder`` (the person) takes it, pulling along the stimuli's pull axis (hand +y, the object's
top) within a cone, at a random delay and speed. A trial succeeds when the hand released, the
egg ends in the holder, never fell (``DROP_BELOW_M``) and the peak grasp force stayed under
``EGG_CRUSH_N``. Per trial: release delay after the pull started (s; negative: released on
the holder's touch before its pull), dropped, crushed, peak force (N), why it failed.

Ball hit (``run_ballhit``): the racket in the hand, 10 shuttle releases per trial (balanced,
shuffled sides, timing jitter, hit points spread over each half). A recognized hit belongs
to the first impact before it within ``MATCH_S``; an impact with none is "missed"; a
recognized hit with no impact is spurious (counted apart). Accuracy = correct / all hits.

Model file: the live loop reads the CNN's numpy weights, the ``.npz`` that
``ECSCNN.save(<name>.keras)`` writes beside the Keras file (``NumpyCNN.load``; no Keras, no
pickle). ``find_cnn_file(model_dir)``: the path itself if it is a file; in a folder
``cnn.npz``, then ``model.npz``, else the one ``*.npz`` of the ECS-CNN numpy format there
(several: an error naming them).

Trials are independent jobs through ``devrobot.scale.map_calls``; trial k's seed is
``SeedSequence([seed, crc32(task), k])``, so a result does not depend on `workers`.
"""

from __future__ import annotations

import json
import math
import time
import zlib
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from devrobot.control.ecs_conditioner import (
    PHASES,
    BallHitConditioner,
    ControlLoop,
    HandoverConditioner,
)
from devrobot.data.ecs_features import BASELINE_SAMPLES, ECS_CLASSES, FRAME_RATE_HZ
from devrobot.models.ecs import NUMPY_FORMAT, NumpyCNN
from devrobot.models.persist import ModelFileError

__all__ = [
    "BallhitOptions",
    "HandoverOptions",
    "ballhit_summary",
    "ballhit_trial",
    "find_cnn_file",
    "handover_summary",
    "handover_trial",
    "load_cnn",
    "model_baseline",
    "run_ballhit",
    "run_handover",
    "trial_seed",
    "write_live_result",
]

CYCLE_S = 1.0 / FRAME_RATE_HZ
MATCH_S = 0.5  # s after an impact within which a recognized hit belongs to it
EVENTS = slice(29, 33)  # the 4 tactile-event channels of a 15 x 33 frame
CNN_FILES = ("cnn.npz", "model.npz")


# --------------------------------------------------------------------------------- the model
def find_cnn_file(model_dir) -> Path:
    """The NumpyCNN weights file of `model_dir` (see the module docstring)."""
    path = Path(model_dir)
    if path.is_file():
        return path
    if not path.is_dir():
        raise ModelFileError(f"{path}: no such model file or folder (train one with "
                             "`devrobot train ecs DATASET --model cnn --out DIR`)")  # fmt: skip
    for name in CNN_FILES:
        if (path / name).is_file():
            return path / name
    found = []
    for candidate in sorted(path.glob("*.npz")):
        try:
            with np.load(candidate, allow_pickle=False) as archive:
                header = json.loads(bytes(archive["__header__"]).decode("utf-8"))
        except (OSError, ValueError, KeyError, UnicodeDecodeError):
            continue
        if header.get("format") == NUMPY_FORMAT:
            found.append(candidate)
    if len(found) == 1:
        return found[0]
    if not found:
        raise ModelFileError(
            f"{path}: no ECS CNN weights here (expected cnn.npz, model.npz or one .npz written "
            "by ECSCNN.save / NumpyCNN.save)"
        )
    names = ", ".join(f.name for f in found)
    raise ModelFileError(
        f"{path}: several ECS CNN weight files ({names}); name one with --model DIR/FILE.npz"
    )


def model_baseline(model_file) -> str:
    """The Algorithm-1 baseline the model's features were computed with: the ``baseline``
    entry of the weights file's metadata ("held": re-initialized on the settled grasp, as
    ``ecs_live_train`` does), else "open" (a recording's dataset: the open hand's first 300
    frames, the ECS recording contract)."""
    try:
        with np.load(model_file, allow_pickle=False) as archive:
            header = json.loads(bytes(archive["__header__"]).decode("utf-8"))
    except (OSError, ValueError, KeyError, UnicodeDecodeError) as exc:
        raise ModelFileError(f"{model_file}: cannot read the ECS CNN header: {exc}") from exc
    baseline = (header.get("metadata") or {}).get("baseline", "open")
    if baseline not in ("held", "open"):
        raise ModelFileError(f"{model_file}: metadata baseline {baseline!r} is not held / open")
    return baseline


def load_cnn(model_dir) -> NumpyCNN:
    """The CNN of `model_dir` for the live loop (numpy forward pass)."""
    return NumpyCNN.load(find_cnn_file(model_dir))


def trial_seed(seed: int, task: str, k: int) -> int:
    """The seed of trial `k` of `task` ("handover" / "ballhit") in a run seeded `seed`."""
    sequence = np.random.SeedSequence([int(seed), zlib.crc32(task.encode()), int(k)])
    return int(sequence.generate_state(1, np.uint32)[0])


# --------------------------------------------------------------------------------- options
@dataclass(frozen=True)
class LiveOptions:
    """What both tasks share: the grasp `gesture` (index into ``ecs_grasp.GESTURES``; None: the
    task's own), `grasp_timeout_s` (after the 2 s rest), `settle_s` after the grasp,
    `skin_seed` (the skin's calibration: the recordings' hand), `baseline`: "held" (SPEC 6.7's
    pre-ECS phase: Algorithm 1 re-initialized on the settled grasp) or "open" (the open hand's
    first 300 frames, as a recording's dataset computes them): it must be the model's; None
    (default): the model file's own (``model_baseline``)."""

    gesture: int | None = None
    baseline: str | None = None
    grasp_timeout_s: float = 6.0
    settle_s: float = 1.0
    skin_seed: int = 0

    def __post_init__(self) -> None:
        if self.baseline not in (None, "held", "open"):
            raise ValueError(f"baseline must be 'held', 'open' or None, got {self.baseline!r}")


@dataclass(frozen=True)
class HandoverOptions(LiveOptions):
    """Handover: the holder's delay after the identification phase starts (s, range), the
    cone of its directions (deg), how long the trial goes on after the pull starts (s) and
    after the release (s: the egg must stay in the holder)."""

    object: str = "egg"
    holder_delay_s: tuple[float, float] = (1.0, 2.5)
    cone_deg: float = 10.0
    timeout_after_pull_s: float = 2.5
    after_release_s: float = 1.0


@dataclass(frozen=True)
class BallhitOptions(LiveOptions):
    """Ball hit: hits per trial, their spacing (s) and release jitter (s)."""

    hits: int = 10
    interval_s: float = 2.5
    jitter_s: float = 0.3
    first_release_s: float = 0.8


# --------------------------------------------------------------------------------- the rig
class _LiveClassifier:
    """Algorithm 1 + SWF one frame at a time, then the CNN: the loop's phases 2 and 3."""

    def __init__(self, cnn: NumpyCNN) -> None:
        from devrobot.data.ecs_features import LiveFeatures

        self.cnn = cnn
        self.swf = cnn.width == 33
        self.live = LiveFeatures(swf=self.swf)

    def feed(self, raw: np.ndarray) -> tuple[int, int] | None:
        """The frame's (class index, tactile events) once the baseline is in, else None."""
        frame = self.live.feed(raw)
        if frame is None:
            return None
        events = int(np.count_nonzero(frame[:, EVENTS])) if self.swf else 0
        return int(self.cnn.predict(frame)), events


class _Rig:
    """An EcsScene with an object in the fixture, the grasp controller and the hand's opening."""

    def __init__(self, seed: int, options: LiveOptions, default_gesture: int) -> None:
        from devrobot.control import ecs_grasp
        from devrobot.rng import make_rngs
        from devrobot.sim.ecs_scene import EcsScene

        self.rngs = make_rngs(seed)
        self.scene = EcsScene(sensor_rng=self.rngs["skin_noise"], skin_seed=options.skin_seed)
        self.client = self.scene.backend.client
        self.gesture = default_gesture if options.gesture is None else int(options.gesture)
        if not 0 <= self.gesture < len(ecs_grasp.GESTURES):
            raise ValueError(f"gesture must be in 0..{len(ecs_grasp.GESTURES) - 1}, "
                             f"got {self.gesture}")  # fmt: skip
        self._grasp_module = ecs_grasp
        self.grasp = None
        self.per_physics: list[Callable[[float], None]] = []
        self.t0 = 0.0

    def start_grasp(self) -> None:
        self.grasp = self._grasp_module.EcsGrasp(self.gesture)
        self._abduction = self.scene.hand.servo_names.index("thumb_abduction")

    def grasp_step(self, raw: np.ndarray) -> bool:
        """One cycle of the closed-loop grasp on this frame; True once it is done."""
        angle = float(self.scene.hand.servo_angles_deg()[self._abduction])
        targets = self.grasp.update(raw, angle)
        if targets:
            self.scene.hand.set_servo_targets(targets)
        return bool(self.grasp.done)

    def cycle(self) -> np.ndarray:
        """One control cycle (2 physics steps, the task callbacks before each): the frame."""
        scene = self.scene
        for _ in range(scene.control_steps):
            t = scene.time
            for callback in self.per_physics:
                callback(t)
            scene.step_physics(1)
        return scene.skin_frame()

    def open_hand(self) -> None:
        """The release: every flexion motor back to the open hand's angle."""
        hand = self.scene.hand
        opened = {name: hand.model.open_servo_deg.get(name, 0.0)
                  for name in hand.servo_names if name != "thumb_abduction"}  # fmt: skip
        hand.set_servo_targets(opened)

    def close(self) -> None:
        self.scene.close()


def _grasp_phase(rig: _Rig, loop: ControlLoop, options: LiveOptions, trace: dict,
                 classifier: _LiveClassifier) -> int:  # fmt: skip
    """Rest (the grasp filter's 300-frame baseline of the open hand), then the closed-loop
    grasp until the thumb stops (or the timeout); returns the cycles."""
    limit = BASELINE_SAMPLES + int(round(options.grasp_timeout_s * FRAME_RATE_HZ))
    rig.start_grasp()
    for cycle in range(limit):
        raw = rig.cycle()
        if options.baseline == "open":
            classifier.feed(raw)  # its baseline: the open hand's first 300 frames
        done = rig.grasp_step(raw)
        loop.step(grasp_done=done)
        trace["events"].append(0)
        if done:
            rig.scene.release_fixture()
            return cycle + 1
    raise _TrialFailed("grasp did not finish")


class _TrialFailed(Exception):
    pass


def _pre_ecs(rig: _Rig, loop: ControlLoop, classifier: _LiveClassifier, trace: dict,
            options: LiveOptions) -> None:  # fmt: skip
    while loop.phase == "pre_ecs":
        raw = rig.cycle()
        if options.baseline == "open":
            classifier.feed(raw)  # keeps its moving average and SWF history current
        elif loop.baselining:
            if classifier.feed(raw) is not None:
                raise RuntimeError("the live filter left its baseline before the loop did")
        loop.step()
        trace["events"].append(0)


def _identify(rig: _Rig, loop: ControlLoop, classifier: _LiveClassifier, trace: dict):
    raw = rig.cycle()
    out = classifier.feed(raw)
    if out is None:
        raise RuntimeError("the live filter has no baseline in the identification phase")
    ecs, events = out
    loop.step(ecs=ecs)
    trace["events"].append(events)
    return loop.decision


def _new_trace() -> dict:
    return {"dt": CYCLE_S, "events": []}


def _finish_trace(trace: dict, loop: ControlLoop) -> dict:
    phase, ecs = loop.trace
    trace["phase"] = phase.tolist()
    trace["ecs"] = ecs.tolist()
    trace["phases"] = list(PHASES)
    trace["classes"] = list(ECS_CLASSES)
    trace["phase_start_s"] = {k: v * CYCLE_S for k, v in loop.phase_start.items()}
    return trace


# --------------------------------------------------------------------------------- handover
def _start_trial(job: tuple, task: str, conditioner) -> tuple:
    """What every live trial starts with, from its job (model file, trial index, trial seed,
    options): (the CNN, the options with the model's baseline, the rig, the trial's record,
    an empty trace, the control loop around `conditioner`, the start time)."""
    model_file, k, seed, options = job
    cnn = NumpyCNN.load(model_file)
    if options.baseline is None:
        options = replace(options, baseline=model_baseline(model_file))
    started = time.perf_counter()
    rig = _Rig(seed, options, default_gesture=_default_gesture(task))
    record: dict[str, Any] = {"trial": k, "seed": seed, "gesture": rig.gesture}
    loop = ControlLoop(conditioner, settle_cycles=int(round(options.settle_s * FRAME_RATE_HZ)),
                       baseline_cycles=BASELINE_SAMPLES)  # fmt: skip
    return cnn, options, rig, record, _new_trace(), loop, started


def handover_trial(job: tuple[str, int, int, HandoverOptions]) -> dict[str, Any]:
    """One handover: (model file, trial index, trial seed, options) -> its record and trace."""
    from devrobot.sim import ecs_tasks

    cnn, options, rig, record, trace, loop, started = _start_trial(
        job, "handover", HandoverConditioner()
    )
    try:
        scene = rig.scene
        spec = ecs_tasks.EGG if options.object == "egg" else options.object
        scene.place_object(spec, xyz=EGG_PLACE, fixture=True)
        egg = scene.object.body
        monitor = ecs_tasks.EggMonitor(rig.client, egg, scene.hand.body)
        person: list = []  # the holder once it is there
        rig.per_physics.append(lambda t: monitor.sample(person[0] if person else None))
        classifier = _LiveClassifier(cnn)
        try:
            record["grasp_s"] = _grasp_phase(rig, loop, options, trace, classifier) * CYCLE_S
        except _TrialFailed as exc:
            return _handover_failed(record, str(exc), monitor, trace, loop, started)
        monitor.start_z = float(rig.client.getBasePositionAndOrientation(egg)[0][2])
        _pre_ecs(rig, loop, classifier, trace, options)
        # phase 3 + 4, with the person coming for the egg
        origin, rot = scene.hand_frame()
        plan = ecs_tasks.draw_holder_plan(rig.rngs["world"], rot @ _PULL_AXIS_HAND,
                                          delay_s=options.holder_delay_s,
                                          cone_deg=options.cone_deg)  # fmt: skip
        record["plan"] = asdict(plan)
        t_identify = scene.time
        holder = ecs_tasks.Holder(rig.client, egg, plan)
        person.append(holder)
        rig.per_physics.append(lambda t: holder.update(t - t_identify))
        released_at = None
        end = None
        while True:
            decision = _identify(rig, loop, classifier, trace)
            now = scene.time - t_identify
            if decision and released_at is None:
                released_at = now
                rig.open_hand()
                end = now + options.after_release_s
            if end is None and holder.pull_started is not None:
                end = holder.pull_started + options.timeout_after_pull_s
            if end is None and holder.stage == "hold" and not holder.attached:
                end = now + 0.5  # the person missed the egg
            if end is not None and now >= end:
                break
            if now > 30.0:
                break
        record.update(_handover_outcome(holder, monitor, released_at))
        trace.update({
            "contact_s": _shift(holder.contact_t, t_identify),
            "pull_s": _shift(holder.pull_started, t_identify),
            "release_s": _shift(released_at, t_identify),
        })  # fmt: skip
    finally:
        rig.close()
    record["wall_s"] = time.perf_counter() - started
    record["trace"] = _finish_trace(trace, loop)
    return record


_PULL_AXIS_HAND = np.array([0.0, 1.0, 0.0])
"""The person's pull: along the held object's axis out of the hand (hand +y, the stimuli's
"pull"), upwards: the person comes down onto the egg's top, past the thumb's tip, takes it and
lifts it out of the hand."""
EGG_PLACE = (0.090, 0.022, 0.012 + 0.0225 + 0.001)
"""The egg's centre in the open hand (hand frame, m): where the bar's axis is, 18 mm towards
the thumb (so that the thumb, at y = 36 mm, closes on it), 1 mm off the palm."""


def _default_gesture(task: str) -> int:
    """The task's grasp: the egg between thumb, index and middle ("tripod": the paper's egg
    grasp closes the index, then the thumb), the racket in the whole hand ("power")."""
    from devrobot.control import ecs_grasp

    names = [g.name for g in ecs_grasp.GESTURES]
    return names.index("tripod" if task == "handover" else "power")


def _shift(value: float | None, origin: float) -> float | None:
    """A time of the identification phase's clock (s) on the trial's clock (s since start)."""
    return None if value is None else float(value) + origin


def _handover_outcome(holder, monitor, released_at: float | None) -> dict[str, Any]:
    released = released_at is not None
    in_holder = bool(holder.holds_egg())
    pull = holder.pull_started
    delay = None
    if released and pull is not None:
        delay = float(released_at - pull)
    elif released and holder.contact_t is not None:
        delay = float(released_at - (holder.contact_t + holder.plan.grip_s))
    early = released and (holder.contact_t is None or released_at < holder.contact_t)
    reasons = []
    if not released:
        reasons.append("not released")
    if early:
        reasons.append("released before the person touched the egg")
    if monitor.dropped:
        reasons.append("dropped")
    if monitor.crushed:
        reasons.append("crushed")
    if released and not in_holder and not monitor.dropped:
        reasons.append("not in the holder")
    return {
        "released": released,
        "release_delay_s": delay,
        "released_early": bool(early),
        "dropped": bool(monitor.dropped),
        "crushed": bool(monitor.crushed),
        "peak_force_n": float(monitor.peak_force),
        "in_holder": in_holder,
        "success": not reasons,
        "reason": "; ".join(reasons) or "ok",
    }


def _handover_failed(record, reason, monitor, trace, loop, started) -> dict[str, Any]:
    record.update({"released": False, "release_delay_s": None, "released_early": False,
                   "dropped": bool(monitor.dropped), "crushed": bool(monitor.crushed),
                   "peak_force_n": float(monitor.peak_force), "in_holder": False,
                   "success": False, "reason": reason})  # fmt: skip
    record["wall_s"] = time.perf_counter() - started
    record["trace"] = _finish_trace(trace, loop)
    return record


def run_handover(
    model_dir,
    *,
    trials: int = 20,
    seed: int = 1,
    workers: int = 1,
    progress: bool = False,
    options: HandoverOptions | None = None,
) -> dict:
    """`trials` live handovers with the CNN of `model_dir`; "success" is the fraction that
    succeeded (see the module docstring), "records" one dict per trial, "trace" the first
    trial's class / phase trace (the figure's)."""
    if trials < 1:
        raise ValueError(f"trials must be >= 1, got {trials}")
    options = options or HandoverOptions()
    model_file = str(find_cnn_file(model_dir))
    NumpyCNN.load(model_file)  # a bad file fails here, not in every worker
    if options.baseline is None:
        options = replace(options, baseline=model_baseline(model_file))
    jobs = [(model_file, k, trial_seed(seed, "handover", k), options) for k in range(trials)]
    started = time.perf_counter()
    records = _map(handover_trial, jobs, workers, progress, "handover", _handover_line)
    traces = [r.pop("trace") for r in records]
    ok = [r for r in records if r["success"]]
    delays = [r["release_delay_s"] for r in records if r["release_delay_s"] is not None]
    forces = [r["peak_force_n"] for r in records]
    return {
        "task": "handover",
        "object": options.object,
        "model": model_file,
        "seed": int(seed),
        "trials": trials,
        "success": len(ok) / trials,
        "successes": len(ok),
        "released": sum(r["released"] for r in records),
        "dropped": sum(r["dropped"] for r in records),
        "crushed": sum(r["crushed"] for r in records),
        "release_delay_s": _stats(delays),
        "peak_force_n": _stats(forces),
        "crush_limit_n": _crush_limit(),
        "options": _options_dict(options),
        "records": records,
        "trace": traces[0],
        "wall_s": time.perf_counter() - started,
    }


def _crush_limit() -> float:
    from devrobot.sim.ecs_tasks import EGG_CRUSH_N

    return EGG_CRUSH_N


def _handover_line(record: dict) -> str:
    delay = record["release_delay_s"]
    shown = "-" if delay is None else f"{delay:+.2f} s"
    return (f"handover trial {record['trial']}: {'ok' if record['success'] else 'FAILED'} "
            f"({record['reason']}), release {shown} after the pull, peak force "
            f"{record['peak_force_n']:.1f} N")  # fmt: skip


def handover_summary(result: dict) -> str:
    """One line on a `run_handover` result."""
    delay = result["release_delay_s"]
    return (
        f"ecs handover: {result['successes']}/{result['trials']} succeeded "
        f"({100 * result['success']:.1f} %; target >= 95 %), {result['dropped']} dropped, "
        f"{result['crushed']} crushed, release {delay['median']:.2f} s after the pull "
        f"(median), peak grasp force {result['peak_force_n']['max']:.1f} N (max; limit "
        f"{result['crush_limit_n']:.0f} N), wall {result['wall_s']:.1f} s"
        if delay["n"] else
        f"ecs handover: {result['successes']}/{result['trials']} succeeded "
        f"({100 * result['success']:.1f} %; target >= 95 %), {result['dropped']} dropped, "
        f"no release, wall {result['wall_s']:.1f} s"
    )  # fmt: skip


# --------------------------------------------------------------------------------- ball hit
def ballhit_trial(job: tuple[str, int, int, BallhitOptions]) -> dict[str, Any]:
    """One ball-hit trial: (model file, trial index, trial seed, options) -> its hits."""
    from devrobot.sim import ecs_tasks

    conditioner = BallHitConditioner()
    cnn, options, rig, record, trace, loop, started = _start_trial(job, "ballhit", conditioner)
    plan = ecs_tasks.hit_schedule(rig.rngs["world"], options.hits,
                                  start_s=options.first_release_s,
                                  interval_s=options.interval_s,
                                  jitter_s=options.jitter_s)  # fmt: skip
    hits: list[dict[str, Any]] = [
        {"trial": record["trial"], "hit": i, "side": h.side, "release_s": h.release_s,
         "impact_s": None, "impact_speed": None, "recognized": "missed", "ecs": None,
         "latency_s": None}
        for i, h in enumerate(plan)
    ]  # fmt: skip
    try:
        scene = rig.scene
        racket = _place_racket(scene)
        classifier = _LiveClassifier(cnn)
        try:
            record["grasp_s"] = _grasp_phase(rig, loop, options, trace, classifier) * CYCLE_S
        except _TrialFailed as exc:
            record.update({"hits": hits, "spurious": 0, "reason": str(exc)})
            record["wall_s"] = time.perf_counter() - started
            record["trace"] = _finish_trace(trace, loop)
            return record
        _pre_ecs(rig, loop, classifier, trace, options)
        t_identify = scene.time
        for hit in hits:  # on the trial's clock, as the impacts
            hit["release_s"] += t_identify
        shuttles: list[tuple[int, Any]] = []
        pending = list(enumerate(plan))
        last = plan[-1].release_s + 1.5
        while True:
            now = scene.time - t_identify  # the plan's clock: s since identification began
            while pending and pending[0][1].release_s <= now:
                i, h = pending.pop(0)
                origin, rot = ecs_tasks.racket_frame(rig.client, racket)
                target = origin + rot @ ecs_tasks.hit_point(h.side, h.spread, h.height)
                shuttles.append((i, ecs_tasks.Shuttlecock(rig.client, target, rot[:, 1], racket)))
            # the shuttles note their impact on the trial's clock (the scene's time)
            rig.per_physics[:] = [s.update for _, s in shuttles if not s.removed]
            _identify(rig, loop, classifier, trace)
            now = scene.time - t_identify
            for i, s in shuttles:
                if s.removed:
                    continue
                done = s.impact_t is not None and scene.time - s.impact_t > 0.15
                if done or now - plan[i].release_s > 1.2:  # caught after the bounce / a miss
                    if s.impact_t is not None:
                        hits[i]["impact_s"] = s.impact_t
                        hits[i]["impact_speed"] = s.impact_speed
                    s.remove()
            if now >= last and all(s.removed for _, s in shuttles) and not pending:
                break
        rig.per_physics.clear()
        spurious = _match_hits(hits, conditioner.hits, t_identify, loop.phase_start["identify"])
        record.update({"hits": hits, "spurious": spurious, "reason": "ok"})
        trace["impacts"] = [[h["impact_s"], h["side"]] for h in hits if h["impact_s"] is not None]
        trace["hits"] = [[(loop.phase_start["identify"] + hit.cycle) * CYCLE_S, hit.side]
                         for hit in conditioner.hits]  # fmt: skip
    finally:
        rig.close()
    record["wall_s"] = time.perf_counter() - started
    record["trace"] = _finish_trace(trace, loop)
    return record


def _place_racket(scene, geometry=None, face: str = "x") -> int:
    """The racket in the fixture where the bar goes (its 43 mm handle 3 mm further out of
    the palm than the 40 mm bar), head up; registered as the scene's object. `face`: the hand
    axis the shuttles fly along ("x": from the wrist side towards the fingertips' side, "z":
    from the palm's side outwards; the face normal, the object frame's y)."""
    from devrobot.sim import ecs_tasks
    from devrobot.sim._bullet import pybullet
    from devrobot.sim.grasp_scene import PlacedObject
    from devrobot.sim.hands import gtac
    from devrobot.sim.objects import ObjectSpec

    g = geometry or ecs_tasks.RACKET
    x, y, z = gtac.BAR_CENTRE
    xyz = np.array([x, y, z + g.bar_radius - 0.040])
    origin, rot = scene.hand_frame()
    # object frame: z = hand +y (up, the head), y = the face normal the shuttle flies along,
    # x = y cross z (a right-handed frame)
    z_axis = rot[:, 1]
    y_axis = rot[:, {"x": 0, "z": 2}[face]]
    x_axis = np.cross(y_axis, z_axis)
    frame = np.column_stack([x_axis, y_axis, z_axis])
    centre = origin + rot @ xyz
    client = scene.backend.client
    body = ecs_tasks.spawn_racket(client, centre, frame, g)
    spec = ObjectSpec("racket", "cylinder", (2 * g.bar_radius, g.bar_length), g.mass, "plastic",
                      hollow=True)  # fmt: skip
    scene.object = PlacedObject(spec, body, scene.time)
    com, orn = client.getBasePositionAndOrientation(body)
    scene.fixture = client.createConstraint(
        body,
        -1,
        -1,
        -1,
        pybullet.JOINT_FIXED,
        [0, 0, 0],
        [0, 0, 0],
        list(com),
        childFrameOrientation=orn,
    )
    client.changeConstraint(scene.fixture, maxForce=50.0)
    return body


def _match_hits(hits: list[dict], recognized, t_identify: float, identify_cycle: int) -> int:
    """Give each impact the first recognized hit within MATCH_S after it (one hit per impact);
    returns the recognized hits that belong to no impact (spurious)."""
    times = [(identify_cycle + h.cycle) * CYCLE_S for h in recognized]
    used = [False] * len(recognized)
    for hit in sorted(hits, key=lambda h: h["impact_s"] or math.inf):
        if hit["impact_s"] is None:
            continue
        for j, when in enumerate(times):
            if used[j] or when < hit["impact_s"] - CYCLE_S:
                continue
            if when <= hit["impact_s"] + MATCH_S:
                used[j] = True
                hit["recognized"] = recognized[j].side
                hit["ecs"] = recognized[j].ecs
                hit["latency_s"] = when - hit["impact_s"]
            break
    return used.count(False)


def run_ballhit(model_dir, *, trials: int = 6, hits_per_trial: int = 10, seed: int = 1,
                workers: int = 1, progress: bool = False,
                options: BallhitOptions | None = None) -> dict:  # fmt: skip
    """`trials` x `hits_per_trial` live ball hits with the CNN of `model_dir`: "accuracy" over
    all hits, "confusion" true side -> recognized (left / right / other / missed), "records"
    one dict per hit, "spurious" recognized hits without an impact, "trace" the first trial."""
    if trials < 1 or hits_per_trial < 1:
        raise ValueError(f"trials and hits must be >= 1, got {trials}, {hits_per_trial}")
    options = replace(options or BallhitOptions(), hits=int(hits_per_trial))
    model_file = str(find_cnn_file(model_dir))
    NumpyCNN.load(model_file)
    if options.baseline is None:
        options = replace(options, baseline=model_baseline(model_file))
    jobs = [(model_file, k, trial_seed(seed, "ballhit", k), options) for k in range(trials)]
    started = time.perf_counter()
    trial_records = _map(ballhit_trial, jobs, workers, progress, "ballhit", _ballhit_line)
    traces = [r.pop("trace") for r in trial_records]
    hits = [h for r in trial_records for h in r["hits"]]
    confusion = {side: {r: 0 for r in ("left", "right", "other", "missed")}
                 for side in ("left", "right")}  # fmt: skip
    for h in hits:
        confusion[h["side"]][h["recognized"]] += 1
    correct = sum(h["recognized"] == h["side"] for h in hits)
    return {
        "task": "ballhit",
        "model": model_file,
        "seed": int(seed),
        "trials": trials,
        "hits_per_trial": int(hits_per_trial),
        "hits": len(hits),
        "correct": correct,
        "accuracy": correct / len(hits),
        "confusion": confusion,
        "missed": sum(h["recognized"] == "missed" for h in hits),
        "no_impact": sum(h["impact_s"] is None for h in hits),
        "spurious": sum(r["spurious"] for r in trial_records),
        "latency_s": _stats([h["latency_s"] for h in hits if h["latency_s"] is not None]),
        "per_trial_accuracy": [
            sum(h["recognized"] == h["side"] for h in r["hits"]) / len(r["hits"])
            for r in trial_records
        ],
        "options": _options_dict(options),
        "records": hits,
        "trials_info": [{k: v for k, v in r.items() if k != "hits"} for r in trial_records],
        "trace": traces[0],
        "wall_s": time.perf_counter() - started,
    }


def _ballhit_line(record: dict) -> str:
    hits = record["hits"]
    correct = sum(h["recognized"] == h["side"] for h in hits)
    return (f"ballhit trial {record['trial']}: {correct}/{len(hits)} recognized, "
            f"{record['spurious']} spurious ({record['reason']})")  # fmt: skip


def ballhit_summary(result: dict) -> str:
    """One line on a `run_ballhit` result."""
    c = result["confusion"]
    return (
        f"ecs ballhit: {result['correct']}/{result['hits']} hits recognized "
        f"({100 * result['accuracy']:.1f} %; paper 96.7 %), left {c['left']['left']}/"
        f"{sum(c['left'].values())}, right {c['right']['right']}/{sum(c['right'].values())}, "
        f"{result['missed']} missed, {result['spurious']} spurious, wall {result['wall_s']:.1f} s"
    )


# --------------------------------------------------------------------------------- shared
def _stats(values) -> dict[str, Any]:
    values = [float(v) for v in values]
    if not values:
        return {"n": 0, "median": None, "min": None, "max": None}
    return {"n": len(values), "median": float(np.median(values)), "min": min(values),
            "max": max(values)}  # fmt: skip


def _options_dict(options) -> dict:
    return json.loads(json.dumps(asdict(options)))


def _map(fn, jobs, workers: int, progress: bool, task: str, line) -> list[dict]:
    from devrobot.scale.mapping import map_calls

    say = (
        (lambda text: print(text, file=__import__("sys").stderr, flush=True)) if progress else None
    )
    if workers <= 1:  # in this process: a line per trial as it finishes
        out = []
        for job in jobs:
            out.append(fn(job))
            if say:
                say(line(out[-1]))
        return out
    records = map_calls(fn, jobs, workers=workers, progress=say)
    if say:
        for record in records:
            say(line(record))
    return records


def write_live_result(result: dict, out) -> Path:
    """`out`/<task>.json (the result, atomically) and `out`/figures/<task>-trace.png (+ the
    ball-hit confusion); returns the JSON path."""
    from devrobot.io.atomic import atomic_write_json
    from devrobot.viz import ecs_live_plots as plots
    from devrobot.viz import save_figure

    out = Path(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    task = result["task"]
    path = atomic_write_json(out / f"{task}.json", result)
    if task == "handover":
        save_figure(
            plots.plot_handover_trace(result["trace"]), out / "figures" / "handover-trace.png"
        )
    else:
        save_figure(
            plots.plot_ballhit_trace(result["trace"]), out / "figures" / "ballhit-trace.png"
        )
        save_figure(plots.plot_ballhit_confusion(result["confusion"]),
                    out / "figures" / "ballhit-confusion.png")  # fmt: skip
    return path
