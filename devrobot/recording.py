"""What every recording session shares: a run folder, dumps + sidecar, healthy snapshots,
flushes + checkpoints, resume (the babbling session `devrobot.session` and the grasp session
`devrobot.grasp_session` are both `RecordingSession`s).

Output folder:
    <out>/config.json                 the session's config (seed included) and software version
    <out>/<port>/{data,info}.log      one yarpdatadumper folder per port
    <out>/groundtruth/                exact state per control step (devrobot.io.groundtruth)
    <out>/checkpoint.json (+ .bullet) what `resume` needs: flushed sizes, RNGs, controller state
    <out>/summary.json                counts and timings of the finished run

The recording loop (`_record`): every control step the controller acts and the physics
advances while the sensor streams sample; nothing is recorded from a broken physics state:
samples and ground-truth rows wait in pending lists and are committed only at the next healthy
snapshot (every `snapshot_interval` simulated seconds); a blow-up restores the last snapshot
(physics, controller, RNGs, streams), is counted, and the subclass recovers (`_recover`: the
babbler babbles a new move, a grasp driver releases). Every `flush_interval` simulated seconds
the dumps are fsync'ed and a checkpoint is written; the uninterrupted run continues from its own
checkpoint exactly as `resume` does, so a killed-and-resumed run writes the same bytes as one
that never stopped.

A subclass sets in its constructor `scene`, `streams` (`devrobot.sim.sensors.SensorStreams`),
`rngs` with `rng_names` (the Generators a checkpoint carries), `ports` (stamp, float style,
epoch offset of the dumps), `samples_per_port`, and defines the hooks named `_control_step`,
`_health`, `_ground_truth_row`, `_recover`, `_finished`, `_start`, `_groundtruth_writer`,
`_controller_state` / `_load_controller`, `_save_physics` / `_load_physics`, `_counters` /
`_load_counters`, and optionally `_count_sample`, `_count_row`, `_pace`, `_after_checkpoint`.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

from devrobot import __version__
from devrobot.config import to_dict
from devrobot.io.atomic import atomic_write_json
from devrobot.io.dump_writer import DumpSet
from devrobot.rng import generator_state, set_generator_state
from devrobot.sim.sensors import Sample

MAX_CONSECUTIVE_BLOWUPS = 50  # blow-ups from the same snapshot that mean a broken config
CONFIG_FILE = "config.json"
CHECKPOINT_FILE = "checkpoint.json"
SUMMARY_FILE = "summary.json"


def start_run_folder(out_dir: Path, config: Any, resume_hint: str) -> None:
    """Create `out_dir` and write its config.json ({"config", "seed", "devrobot_version"});
    a folder that already holds a session is an error naming `resume_hint` (how to continue)."""
    if (out_dir / CHECKPOINT_FILE).exists():
        raise FileExistsError(
            f"{out_dir} already holds a session; use {resume_hint} to continue it or choose "
            f"another --out"
        )
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_json(
        out_dir / CONFIG_FILE,
        {"config": to_dict(config), "seed": config.seed, "devrobot_version": __version__},
    )


def read_run_folder(out_dir: Path) -> tuple[dict, dict]:
    """(config.json, checkpoint.json) of a session folder, parsed; FileNotFoundError naming the
    folder and the missing file when it is not a resumable session."""
    try:
        saved = json.loads((out_dir / CONFIG_FILE).read_text())
        checkpoint = json.loads((out_dir / CHECKPOINT_FILE).read_text())
    except FileNotFoundError as exc:
        raise FileNotFoundError(f"{out_dir}: not a resumable session ({exc.filename})") from None
    return saved, checkpoint


def check_same_session(run: Path, config: Any, what: str) -> None:
    """A folder that already holds a session (its config.json) must hold this `config`;
    FileExistsError naming the folder and `what` it holds otherwise (another seed, object or
    settings: the caller chooses another --out)."""
    saved = run / CONFIG_FILE
    if not saved.exists():
        return
    theirs = json.loads(saved.read_text()).get("config")
    if theirs != json.loads(json.dumps(to_dict(config))):
        raise FileExistsError(
            f"{run} holds another {what} (its config.json differs from this call's: "
            "other seed or settings); choose another --out"
        )


def run_or_resume(session_class: Any, config: Any, run: Path, **kwargs: Any) -> dict[str, Any]:
    """Record one session of `session_class` in `run`: a finished one is kept (its
    summary.json returned), a killed one resumed from its checkpoint, else a new one run;
    the summary as a dict. `kwargs` go to the constructor / `resume` (e.g. progress)."""
    if (run / SUMMARY_FILE).exists():
        return json.loads((run / SUMMARY_FILE).read_text())
    if (run / CHECKPOINT_FILE).exists():
        session = session_class.resume(run, **kwargs)
    else:
        session = session_class(config, run, **kwargs)
    return session.run().__dict__


def next_multiple(now: float, interval: float) -> float:
    """The first whole multiple of `interval` (s) after `now` (s), with 1e-9 s of slack: the
    time the next snapshot or checkpoint is due."""
    return (math.floor(now / interval + 1e-9) + 1) * interval


class RecordingSession:
    """The shared machinery; see the module docstring for what a subclass provides."""

    resume_hint = "resume"  # how a user continues a session (named in the FileExistsError)
    snapshot_interval: float
    flush_interval: float

    def __init__(self, config: Any, out_dir: str | Path, *, progress: bool, resume: bool) -> None:
        self.config = config
        self.out_dir = Path(out_dir)
        self.progress = progress
        self.resumed = resume
        if not resume:
            start_run_folder(self.out_dir, config, self.resume_hint.format(out=self.out_dir))
        self.blowups = 0
        self.snapshot_interval = config.snapshot_interval
        self.flush_interval = config.flush_interval

    # -- writers --------------------------------------------------------------------------------
    def _open_dumps(self) -> None:
        cfg = self.ports
        self.dumps = DumpSet(self.out_dir, stamp=cfg.stamp, float_style=cfg.float_style)
        for port in self.streams.ports:
            self.dumps.add(port)
        self.dumps.connect_all(cfg.epoch_offset)
        self.groundtruth = self._groundtruth_writer(0)

    def _commit(self, samples: list[Sample], rows: list[tuple]) -> None:
        """Move healthy pending samples and ground-truth rows to the writers."""
        tx_rx = self.ports.stamp == "tx+rx"
        stamp_rx = self.ports.stamp == "rx"
        for s in samples:
            if tx_rx:
                self.dumps.write(s.port, s.seq, s.tx, s.values, rx=s.rx)
            else:
                self.dumps.write(s.port, s.seq, s.rx if stamp_rx else s.tx, s.values)
            self.samples_per_port[s.port] += 1
            self._count_sample(s)
        for row in rows:
            self.groundtruth.add(*row)
            self._count_row(row)
        samples.clear()
        rows.clear()

    def _count_sample(self, sample: Sample) -> None:
        """Per-sample counters of a subclass (committed samples only)."""

    def _count_row(self, row: tuple) -> None:
        """Per-row counters of a subclass (committed ground-truth rows only)."""

    def _pace(self) -> None:
        """Called after every healthy control step (the babbling GUI paces at real time)."""

    # -- the loop -------------------------------------------------------------------------------
    def _record(self, progress_total: float | None) -> None:
        """Record until `_finished()`; see the module docstring."""
        if not self.resumed:
            self._open_dumps()
            self._start()
            self._checkpoint()
        pending: list[Sample] = []
        rows: list[tuple] = []

        def collect(scene) -> None:
            pending.extend(self.streams.sample_due(scene))

        snapshot = self._snapshot()
        consecutive = 0
        # On the grid of whole intervals of sim time, so that a resumed run takes its snapshots
        # and checkpoints when the uninterrupted one does.
        next_snapshot = next_multiple(self.scene.time, self.snapshot_interval)
        next_flush = next_multiple(self.scene.time, self.flush_interval)
        bar = progress_bar(self.progress, progress_total, self.scene.time, "s sim")
        try:
            while not self._finished():
                self._control_step(collect)
                reason = self._health()
                if reason:
                    self.blowups += 1
                    consecutive += 1
                    if consecutive > MAX_CONSECUTIVE_BLOWUPS:
                        raise RuntimeError(
                            f"physics blew up {consecutive} times in a row at t = "
                            f"{self.scene.time:.3f} s ({reason}); check the config "
                            f"(physics_dt, solver_iterations, targets) in {self.out_dir}"
                        )
                    pending.clear()
                    rows.clear()
                    self._restore_snapshot(snapshot)
                    snapshot = self._recover(consecutive, snapshot)
                    continue
                rows.append(self._ground_truth_row())
                now = self.scene.time
                snapshot_due = now >= next_snapshot - 1e-9
                flush_due = now >= next_flush - 1e-9
                if snapshot_due or flush_due:
                    self._commit(pending, rows)
                    self._drop_snapshot(snapshot)
                    if flush_due:  # the snapshot is then taken of the state reloaded from file
                        self._checkpoint()
                    snapshot = self._snapshot()
                    consecutive = 0  # blow-ups count per snapshot: restores of the same state
                    if snapshot_due:
                        next_snapshot = next_multiple(now, self.snapshot_interval)
                    if flush_due:
                        next_flush = next_multiple(now, self.flush_interval)
                        bar.update_to(now)
                self._pace()
            self._commit(pending, rows)
            self._checkpoint()
            bar.update_to(self.scene.time)
        finally:
            bar.close()
        self.dumps.close_all(self.ports.epoch_offset + self.scene.time)

    # -- snapshots (blow-up recovery) and checkpoints (resume) ----------------------------------
    def _snapshot(self) -> dict:
        return {
            "state": self.scene.save_state(to_file=True),  # cheap to take, rarely restored
            "controller": self._controller_state(),
            "rngs": {n: generator_state(self.rngs[n]) for n in self.rng_names},
            "streams": self.streams.state(),
        }

    def _restore_snapshot(self, snapshot: dict) -> None:
        self.scene.restore_state(snapshot["state"])
        for name, state in snapshot["rngs"].items():
            set_generator_state(self.rngs[name], state)
        self.streams.load_state(snapshot["streams"])
        self._load_controller(snapshot["controller"])

    def _drop_snapshot(self, snapshot: dict) -> None:
        """Free a snapshot's saved world (`save_state` returns its state id first)."""
        self.scene.backend.remove_state(snapshot["state"][0])

    def _write_bullet(self) -> str:
        """Save the world to `<out>/checkpoint-<step>.bullet` (atomically); returns the name."""
        backend = self.scene.backend
        name = f"checkpoint-{backend.step_count:012d}.bullet"
        tmp = self.out_dir / f".{name}.tmp-{os.getpid()}"
        backend.save_state_file(tmp)
        os.replace(tmp, self.out_dir / name)
        return name

    def _checkpoint(self) -> None:
        """Flush everything and write checkpoint.json (+ the physics state of `_save_physics`)."""
        dumps_state = self.dumps.checkpoint()
        n_chunks = self.groundtruth.flush()
        physics = self._save_physics()  # {"bullet": file name or None, ...}
        state = {
            "step_count": self.scene.backend.step_count,
            **physics,
            "dumps": dumps_state,
            "groundtruth_chunks": n_chunks,
            "controller": self._controller_state(),
            "rngs": {n: generator_state(self.rngs[n]) for n in self.rng_names},
            "streams": self.streams.state(),
            "counters": self._counters(),
        }
        atomic_write_json(self.out_dir / CHECKPOINT_FILE, state)
        for old in self.out_dir.glob("checkpoint-*.bullet"):
            if old.name != physics["bullet"]:
                old.unlink()
        self._after_checkpoint(self.out_dir / CHECKPOINT_FILE)

    def _after_checkpoint(self, checkpoint_file: Path) -> None:
        """Called once a checkpoint is on disk (a subclass may continue from the file, as
        `resume` would)."""

    def _load_checkpoint(self, ck: dict) -> None:
        cfg = self.ports
        self.dumps = DumpSet.resume(self.out_dir, ck["dumps"], float_style=cfg.float_style)
        self.groundtruth = self._groundtruth_writer(int(ck["groundtruth_chunks"]))
        for name, state in ck["rngs"].items():
            set_generator_state(self.rngs[name], state)
        self.streams.load_state(ck["streams"])
        self._load_counters(ck["counters"])
        self._load_physics(ck)
        self._load_controller(ck["controller"])
        self.dumps.connect_all(cfg.epoch_offset + self.scene.backend.time)

    def _write_summary_file(self, summary: Any) -> Any:
        atomic_write_json(self.out_dir / SUMMARY_FILE, summary.__dict__)
        return summary


class _Progress:
    """A tqdm bar over simulated seconds or samples (silent when disabled; `total` None: no
    known end)."""

    def __init__(self, enabled: bool, total: float | None, start: float, unit: str) -> None:
        self.bar = None
        if enabled:
            from tqdm import tqdm

            of_total = "" if total is None else "/{total:.1f}"
            left = "" if total is None else "<{remaining}"
            self.bar = tqdm(total=total, initial=start, unit=unit, dynamic_ncols=True,
                            bar_format="{l_bar}{bar}| {n:.1f}" + of_total + " {unit} "
                            "[{elapsed}" + left + "]")  # fmt: skip
        self.value = start

    def update_to(self, value: float) -> None:
        if self.bar is not None:
            self.bar.update(value - self.value)
        self.value = value

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def progress_bar(enabled: bool, total: float | None, start: float, unit: str) -> _Progress:
    """A progress bar (`update_to`, `close`) from `start` to `total` (None: open-ended)."""
    return _Progress(enabled, total, start, unit)


__all__ = [
    "MAX_CONSECUTIVE_BLOWUPS",
    "RecordingSession",
    "progress_bar",
    "read_run_folder",
    "start_run_folder",
]
