"""Recorded Cog trials: yarpdatadumper dumps of the hand's ports plus a ground-truth sidecar.

Output folder (the layout of every recording, `devrobot.recording`):
    <out>/config.json                    the CogSessionConfig (seed included), software version
    <out>/cogHand_pot_o/{data,info}.log      4 potentiometers (counts 0..255, thumb index
    <out>/cogHand_current_o/...              middle ring), 4 motor currents (counts), 15 FSRs
    <out>/cogHand_fsr_o/...                  (counts, `cog.FSR_NAMES`), 4 palm strips
    <out>/cogHand_strip_o/...                (position counts, 0 = no contact)
    <out>/groundtruth/meta.json          kind "cog", sample period, slip threshold, columns
    <out>/groundtruth/samples.csv        one row per sample: trial, seq, time (s since the
                                         trial's start), object_disp_m, slip, grip_force_n
    <out>/groundtruth/trials.jsonl       one line per trial: id, kind, object, compliance,
                                         finger, action, seed, start (s of session time),
                                         samples, stable, crushed, what the trial did
    <out>/checkpoint.json                trials done, dump and sidecar sizes (resume)
    <out>/summary.json                   counts and timings of the finished run

All four ports are sampled together every 0.14 s (the 6811 reads its A/D channels in one
sweep), so sample i of every port and row i of samples.csv are the same instant; stamps are
the session's sim time (trials one after another, `gap_s` apart) plus `epoch_offset`.

The unit of work is the trial (each runs from its own seed in a fresh scene, `devrobot.
cog_trials`): after every trial the dumps and the sidecar are flushed and checkpoint.json is
written atomically; a killed run resumes after its last whole trial (files truncated to the
checkpoint's sizes), and writes the same bytes as one that never stopped. `workers` > 1 runs
trials in processes; they are written in trial order.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from devrobot.config import CogSessionConfig, from_dict, to_dict
from devrobot.io.atomic import atomic_write_json
from devrobot.io.dump_writer import DumpSet
from devrobot.recording import CHECKPOINT_FILE, CONFIG_FILE, SUMMARY_FILE, start_run_folder
from devrobot.sim.hands import cog

GROUNDTRUTH_DIR = "groundtruth"
COG_KIND = "cog"
SAMPLES_FILE = "samples.csv"
TRIALS_FILE = "trials.jsonl"
META_FILE = "meta.json"
SAMPLE_HEADER = "trial,seq,time,object_disp_m,slip,grip_force_n\n"


@dataclass(frozen=True)
class TrialPlan:
    """One trial of a session: id (0..), kind, object, seed, finger, action."""

    trial: int
    kind: str
    object: str
    seed: int
    finger: str = "middle"
    action: int = 0


def trial_seed(run_seed: int, trial: int) -> int:
    """The seed of trial `trial` of a run (independent streams per trial)."""
    return int(np.random.SeedSequence([int(run_seed), int(trial)]).generate_state(1)[0])


def plan(config: CogSessionConfig) -> list[TrialPlan]:
    """The trials of a session: every object `trials` times, objects in order."""
    out = []
    for obj in config.objects:
        for _ in range(config.trials):
            k = len(out)
            out.append(TrialPlan(k, config.kind, obj, trial_seed(config.seed, k),
                                 config.finger, config.action))  # fmt: skip
    return out


def check_objects(names) -> None:
    """ValueError naming the first unknown object (before anything is written)."""
    from devrobot.sim.objects import object_spec

    for name in names:
        object_spec(name)


def _run_plan(p: TrialPlan):
    from devrobot.cog_trials import run_trial

    return run_trial(p.kind, p.object, p.seed, finger=p.finger, action=p.action)


@dataclass
class CogSummary:
    out_dir: str
    kind: str
    trials: int
    samples: int
    slip_samples: int
    stable: int
    crushed: int
    sim_time: float
    wall_time: float
    resumed: bool = False

    def line(self) -> str:
        rtf = self.sim_time / self.wall_time if self.wall_time > 0 else float("inf")
        extra = ""
        if self.kind == "slip":
            extra = f", {self.slip_samples:,} slip samples"
        if self.kind == "grasp":
            extra = f", {self.stable} stable, {self.crushed} crushed"
        resumed = " (resumed)" if self.resumed else ""
        return (
            f"cog {self.kind}{resumed}: {self.trials} trials, {self.samples:,} samples at 0.14 s "
            f"on 4 ports{extra}; {self.sim_time:.1f} s simulated, wall {self.wall_time:.1f} s "
            f"(RTF {rtf:.1f}) -> {self.out_dir}"
        )


class CogSession:
    """Record (or resume) the trials of `config` in `out_dir`."""

    def __init__(self, config: CogSessionConfig, out_dir: str | Path, *, workers: int = 1,
                 progress: bool = False) -> None:  # fmt: skip
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        check_objects(config.objects)
        self.config = config
        self.out_dir = Path(out_dir)
        self.workers = workers
        self.progress = progress
        self.plans = plan(config)
        self.resumed = (self.out_dir / CHECKPOINT_FILE).exists()
        if self.resumed:
            saved = json.loads((self.out_dir / CONFIG_FILE).read_text())
            old = from_dict(CogSessionConfig, saved["config"], str(self.out_dir / CONFIG_FILE))
            if to_dict(old) != to_dict(config):
                raise FileExistsError(
                    f"{self.out_dir} holds a cog session with another config "
                    f"({self.out_dir / CONFIG_FILE}); choose another --out"
                )

    # -- files ----------------------------------------------------------------------------------
    @property
    def gt_dir(self) -> Path:
        return self.out_dir / GROUNDTRUTH_DIR

    def _start(self) -> dict:
        start_run_folder(self.out_dir, self.config, "the same command")
        self.gt_dir.mkdir(exist_ok=True)
        from devrobot.cog_trials import (
            SAMPLE_PERIOD,
            SLIP_MOTION_M,
            SLIP_THRESHOLD_M,
            SLIP_WINDOW_S,
            sensor_columns,
        )  # fmt: skip

        atomic_write_json(self.gt_dir / META_FILE, {
            "kind": COG_KIND, "hand": "cog", "sample_period_s": SAMPLE_PERIOD,
            "slip_threshold_m": SLIP_THRESHOLD_M, "slip_window_s": SLIP_WINDOW_S,
            "slip_motion_m": SLIP_MOTION_M, "columns": sensor_columns(),
            "ports": self.ports, "motors": list(cog.MOTORS), "fsrs": list(cog.FSR_NAMES),
        })  # fmt: skip
        (self.gt_dir / SAMPLES_FILE).write_text(SAMPLE_HEADER)
        (self.gt_dir / TRIALS_FILE).write_text("")
        self.dumps = DumpSet(self.out_dir, stamp="tx", float_style=self.config.float_style)
        for port in self.ports.values():
            self.dumps.add(port)
        self.dumps.connect_all(self.config.epoch_offset)
        state = {"trials_done": 0, "time": 0.0, "seq": 0, "samples": 0, "slip_samples": 0,
                 "stable": 0, "crushed": 0, "sim_time": 0.0}  # fmt: skip
        self._checkpoint(state)
        return state

    @property
    def ports(self) -> dict[str, str]:
        from devrobot.cog_trials import port_names

        return port_names(self.out_port_prefix)

    out_port_prefix = "/cogHand"

    def _resume(self) -> dict:
        ck = json.loads((self.out_dir / CHECKPOINT_FILE).read_text())
        self.dumps = DumpSet.resume(self.out_dir, ck["dumps"], float_style=self.config.float_style)
        for name, size in ck["groundtruth"].items():
            path = self.gt_dir / name
            with open(path, "r+b") as fh:
                fh.truncate(int(size))
        self.dumps.connect_all(self.config.epoch_offset + float(ck["state"]["time"]))
        return ck["state"]

    def _checkpoint(self, state: dict) -> None:
        sizes = {}
        for name in (SAMPLES_FILE, TRIALS_FILE):
            path = self.gt_dir / name
            with open(path, "rb+") as fh:
                os.fsync(fh.fileno())
            sizes[name] = path.stat().st_size
        atomic_write_json(self.out_dir / CHECKPOINT_FILE,
                          {"state": state, "dumps": self.dumps.checkpoint(),
                           "groundtruth": sizes})  # fmt: skip

    def _write_trial(self, p: TrialPlan, trace, state: dict) -> None:
        from devrobot.cog_trials import PORT_SLICES

        start = float(state["time"])
        values = trace.values()
        epoch = self.config.epoch_offset
        seq = int(state["seq"])
        for i, t in enumerate(trace.time):
            stamp = epoch + start + float(t)
            for port_key, port in self.ports.items():
                self.dumps.write(port, seq + i, stamp, values[i, PORT_SLICES[port_key]])
        disp = trace.columns["object_disp_m"]
        grip = trace.grip_force if trace.grip_force is not None else np.zeros(len(disp))
        lines = [
            f"{p.trial},{seq + i},{float(t)!r},{float(disp[i])!r},{int(trace.slip[i])},"
            f"{float(grip[i])!r}\n"
            for i, t in enumerate(trace.time)
        ]
        with open(self.gt_dir / SAMPLES_FILE, "a") as fh:
            fh.write("".join(lines))
        finger = p.finger if p.kind == "hardness" else ""
        record = {"trial": p.trial, **trace.info, "finger": finger,
                  "action": p.action if p.kind == "grasp" else -1, "start": start,
                  "samples": len(trace.time), "stable": bool(trace.stable),
                  "crushed": bool(trace.crushed)}  # fmt: skip
        with open(self.gt_dir / TRIALS_FILE, "a") as fh:
            fh.write(json.dumps(record) + "\n")
        duration = float(trace.time[-1]) if len(trace.time) else 0.0
        state.update(
            trials_done=p.trial + 1, time=start + duration + self.config.gap_s,
            seq=seq + len(trace.time), samples=int(state["samples"]) + len(trace.time),
            slip_samples=int(state["slip_samples"]) + int(trace.slip.sum()),
            stable=int(state["stable"]) + int(trace.stable),
            crushed=int(state["crushed"]) + int(trace.crushed),
            sim_time=float(state["sim_time"]) + duration,
        )  # fmt: skip
        self._checkpoint(state)

    # -- running --------------------------------------------------------------------------------
    def run(self) -> CogSummary:
        started = time.perf_counter()
        if self.resumed and (self.out_dir / SUMMARY_FILE).exists():
            done = json.loads((self.out_dir / CHECKPOINT_FILE).read_text())["state"]
            if int(done["trials_done"]) == len(self.plans):  # finished: nothing to do
                return CogSummary(**{**json.loads((self.out_dir / SUMMARY_FILE).read_text()),
                                     "resumed": True})  # fmt: skip
        state = self._resume() if self.resumed else self._start()
        todo = self.plans[int(state["trials_done"]) :]
        from devrobot.recording import progress_bar

        bar = progress_bar(self.progress, float(len(self.plans)), float(state["trials_done"]),
                           "trials")  # fmt: skip
        try:
            if self.workers > 1 and len(todo) > 1:
                from devrobot.scale import make_executor
                from devrobot.scale.mapping import map_calls

                # chunks of a few trials per worker: each is written (and checkpointed) as soon
                # as its chunk is back, so a killed run loses at most one chunk
                chunk = 4 * self.workers
                executor = make_executor(min(self.workers, len(todo)))
                try:
                    for k in range(0, len(todo), chunk):
                        plans = todo[k : k + chunk]
                        for p, trace in zip(plans, map_calls(_run_plan, plans, executor=executor)):
                            self._write_trial(p, trace, state)
                            bar.update_to(p.trial + 1)
                finally:
                    executor.close()
            else:
                for p in todo:
                    self._write_trial(p, _run_plan(p), state)
                    bar.update_to(p.trial + 1)
        finally:
            bar.close()
        self.dumps.close_all(self.config.epoch_offset + float(state["time"]))
        summary = CogSummary(
            str(self.out_dir), self.config.kind, int(state["trials_done"]),
            int(state["samples"]), int(state["slip_samples"]), int(state["stable"]),
            int(state["crushed"]), float(state["sim_time"]), time.perf_counter() - started,
            self.resumed,
        )  # fmt: skip
        atomic_write_json(self.out_dir / SUMMARY_FILE, summary.__dict__)
        return summary


def read_session(run: str | Path) -> tuple[dict, dict, list[dict]]:
    """(config.json, groundtruth/meta.json, trials) of a cog recording; FileNotFoundError
    naming the folder when it is not one."""
    run = Path(run)
    meta_path = run / GROUNDTRUTH_DIR / META_FILE
    try:
        meta = json.loads(meta_path.read_text())
        config = json.loads((run / CONFIG_FILE).read_text())
    except FileNotFoundError:
        raise FileNotFoundError(
            f"{run}: not a cog recording (no {GROUNDTRUTH_DIR}/{META_FILE} or {CONFIG_FILE})"
        ) from None
    if meta.get("kind") != COG_KIND:
        raise FileNotFoundError(f"{meta_path}: kind {meta.get('kind')!r}, not a cog recording")
    trials = []
    with open(run / GROUNDTRUTH_DIR / TRIALS_FILE) as fh:
        for n, line in enumerate(fh, 1):
            if line.strip():
                try:
                    trials.append(json.loads(line))
                except json.JSONDecodeError as exc:
                    raise ValueError(f"{run / GROUNDTRUTH_DIR / TRIALS_FILE}:{n}: {exc}") from None
    return config, meta, trials
