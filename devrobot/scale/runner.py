"""`run_tasks`: the one path by which many seeded tasks run, whichever executor runs them.

Layout of a run folder `out`::

    <out>/manifest.json          every task: id, fn, seed, params, status, attempts, duration
    <out>/<task id>/             a finished task's directory (appears complete or not at all)
    <out>/<task id>/task.json    its record: result, seed, fingerprint, attempts, duration
    <out>/.partial/<task id>/    a task's directory while it runs (kept between attempts and
                                 runs, so a task that checkpoints resumes from it)

A task's attempt writes into `.partial/<id>`; when it returns, the runner writes `task.json`
there and renames the directory to `<id>` (one `rename`, atomic on a POSIX file system). A
task whose `<id>/task.json` exists is done and skipped by a later run (with the same
fingerprint: another task under the same id is refused). An attempt whose worker died (or that
raised OSError / MemoryError) is retried up to `retries` more times in one invocation; an
attempt that raised any other exception is a bug that a retry would repeat, so the task fails
at once; failed tasks are listed at the end (`RunResult.raise_failures`). `manifest.json` is
rewritten atomically as the run goes (at most once a second, and at the end).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from devrobot.io.atomic import atomic_write_json, fsync_dir
from devrobot.scale.tasks import Call, Outcome, Task

__all__ = ["MANIFEST_FILE", "PARTIAL_DIR", "TASK_FILE", "RunResult", "TaskFailed", "run_tasks"]

MANIFEST_FILE = "manifest.json"
TASK_FILE = "task.json"
PARTIAL_DIR = ".partial"
SCRATCH_ENV = "DEVROBOT_SCRATCH"  # where `out=None` runs put their temporary folder
MANIFEST_EVERY_S = 1.0  # the manifest is rewritten at most this often while tasks finish


class TaskFailed(RuntimeError):
    """Some tasks failed after their retries; `failed` lists their records."""

    def __init__(self, message: str, failed: list[dict]) -> None:
        super().__init__(message)
        self.failed = failed


@dataclass
class RunResult:
    """What `run_tasks` did: `records` (the manifest's task entries, in task order),
    `results` (task id -> the function's return value, for done tasks), `wall_s`."""

    out: Path | None
    records: list[dict]
    results: dict[str, Any]
    wall_s: float
    executor: str
    failed: list[dict] = field(default_factory=list)

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for record in self.records:
            out[record["status"]] = out.get(record["status"], 0) + 1
        return out

    def samples(self) -> int:
        return sum(int(r.get("samples") or 0) for r in self.records if r["status"] == "done")

    def line(self) -> str:
        counts = self.counts()
        skipped = sum(1 for r in self.records if r.get("skipped"))
        retried = sum(max(int(r["attempts"]) - 1, 0) for r in self.records)
        where = f" -> {self.out / MANIFEST_FILE}" if self.out else ""
        return (
            f"tasks: {counts.get('done', 0)} done ({skipped} earlier), "
            f"{counts.get('failed', 0)} failed, {retried} retried, "
            f"{self.samples():,} samples on {self.executor} in {self.wall_s:.1f} s{where}"
        )

    def table(self) -> str:
        """The summary table: one line per task."""
        head = f"{'task':<24} {'seed':>20} {'status':<7} {'tries':>5} {'s':>8} {'samples':>10}"
        lines = [head, "-" * len(head)]
        for r in self.records:
            duration = "" if r.get("duration_s") is None else f"{r['duration_s']:.1f}"
            samples = "" if r.get("samples") is None else f"{r['samples']:,}"
            status = r["status"] + ("*" if r.get("skipped") else "")
            lines.append(f"{r['id']:<24} {r['seed']:>20} {status:<7} {r['attempts']:>5} "
                         f"{duration:>8} {samples:>10}")  # fmt: skip
        if any(r.get("skipped") for r in self.records):
            lines.append("(* done by an earlier run)")
        return "\n".join(lines)

    def raise_failures(self) -> None:
        if not self.failed:
            return
        first = self.failed[0]
        error = (first.get("error") or "").strip().splitlines()
        raise TaskFailed(
            f"{len(self.failed)} of {len(self.records)} task(s) failed "
            f"({', '.join(r['id'] for r in self.failed[:5])}{'...' * (len(self.failed) > 5)}); "
            f"{first['id']} after {first['attempts']} attempt(s): "
            f"{error[-1] if error else 'no error text'}"
            + (f" (manifest: {self.out / MANIFEST_FILE})" if self.out else ""),
            self.failed,
        )


def _samples_of(result: Any) -> int | None:
    if isinstance(result, dict) and isinstance(result.get("samples"), (int, float)):
        return int(result["samples"])
    return None


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return str(obj)


def _jsonable(value: Any) -> Any:
    """`value` as it reads back from JSON (numpy values converted, other objects as text)."""
    return json.loads(json.dumps(value, default=_json_default))


def _read_task_file(path: Path) -> dict | None:
    try:
        record = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) else None


def run_tasks(
    tasks: Sequence[Task],
    executor,
    out: str | Path | None = None,
    *,
    retries: int = 2,
    progress: Callable[[str], None] | None = None,
    name: str = "run",
    poll_s: float = 0.5,
) -> RunResult:
    """Run `tasks` on `executor`, each into `<out>/<id>` (module docstring); return what ran.

    `out=None`: a temporary folder (under $DEVROBOT_SCRATCH if set) removed at the end (the
    results are only returned: no manifest, nothing skipped). `progress(line)`: one line per
    finished attempt (done / running / failed counts, samples so far) and the summary table
    at the end. The caller closes the executor. Failed tasks do not raise: call
    `RunResult.raise_failures()`.
    """
    say = progress or (lambda line: None)
    ids = [t.id for t in tasks]
    if len(set(ids)) != len(ids):
        dup = sorted({i for i in ids if ids.count(i) > 1})
        raise ValueError(f"task ids must be unique in a run; repeated: {dup[:5]}")
    if retries < 0:
        raise ValueError(f"retries must be >= 0, got {retries}")
    started = time.perf_counter()
    scratch = None
    if out is None:
        # on a cluster, a folder every node sees (the workers write their task folders there)
        scratch = tempfile.mkdtemp(prefix="devrobot-tasks-", dir=os.environ.get(SCRATCH_ENV))
        root = Path(scratch)
    else:
        root = Path(out)
        root.mkdir(parents=True, exist_ok=True)
    partial_root = root / PARTIAL_DIR
    manifest_path = None if scratch else root / MANIFEST_FILE
    earlier = {}
    if manifest_path is not None and manifest_path.is_file():
        try:
            earlier = {r["id"]: r for r in json.loads(manifest_path.read_text())["tasks"]}
        except (OSError, ValueError, KeyError, TypeError):
            earlier = {}
    records: list[dict] = []
    results: dict[str, Any] = {}
    pending: list[int] = []
    for k, task in enumerate(tasks):
        record = {"id": task.id, "fn": task.fn, "seed": int(task.seed),
                  "params": _jsonable(task.params), "fingerprint": task.fingerprint(),
                  "status": "pending", "attempts": int(earlier.get(task.id, {}).get("attempts", 0)),
                  "duration_s": None, "samples": None, "error": None}  # fmt: skip
        records.append(record)
        final = root / task.id
        done = _read_task_file(final / TASK_FILE) if not scratch else None
        if done is not None:
            if done.get("fingerprint") != record["fingerprint"]:
                raise ValueError(
                    f"{final}: made by another task under the id {task.id!r} (fingerprint "
                    f"{done.get('fingerprint')}, this run's {record['fingerprint']}: other "
                    "arguments or seed); choose another output folder or delete it"
                )
            record.update(status="done", skipped=True, attempts=int(done.get("attempts", 1)),
                          duration_s=done.get("duration_s"), samples=_samples_of(done["result"]),
                          worker=done.get("worker"))  # fmt: skip
            results[task.id] = done.get("result")
            continue
        if final.exists():  # an unfinished directory (an older layout): continue it
            partial = partial_root / task.id
            if partial.exists():
                raise ValueError(f"{final} is unfinished (no {TASK_FILE}) and {partial} exists "
                                 "too; delete one of them")  # fmt: skip
            partial_root.mkdir(exist_ok=True)
            final.rename(partial)
        pending.append(k)

    state = {"written": 0.0}

    def write_manifest(force: bool = False) -> None:
        if manifest_path is None:
            return
        now = time.monotonic()
        if not force and now - state["written"] < MANIFEST_EVERY_S:
            return
        state["written"] = now
        atomic_write_json(manifest_path, {
            "name": name, "executor": executor.describe(), "retries": retries,
            "counts": _counts(records), "updated": time.strftime("%Y-%m-%dT%H:%M:%SZ",
                                                                 time.gmtime()),
            "tasks": records,
        })  # fmt: skip

    def status_line() -> str:
        c = _counts(records)
        samples = sum(r["samples"] or 0 for r in records if r["status"] == "done")
        return (f"[{c.get('done', 0)}/{len(records)} done, {c.get('running', 0)} running, "
                f"{c.get('failed', 0)} failed, {samples:,} samples]")  # fmt: skip

    n_skipped = len(records) - len(pending)
    say(f"{name}: {len(records)} task(s) on {executor.describe()}"
        + (f", {n_skipped} done before" if n_skipped else "")
        + (f" -> {root}" if not scratch else ""))  # fmt: skip
    write_manifest(force=True)
    running: dict[int, float] = {}
    lost: dict[int, int] = {}

    def submit(k: int) -> None:
        task, record = tasks[k], records[k]
        record["attempts"] += 1
        record["status"] = "running"
        partial = partial_root / task.id
        partial.parent.mkdir(parents=True, exist_ok=True)
        running[k] = time.perf_counter()
        executor.submit(k, Call(task.id, task.fn, dict(task.kwargs), int(task.seed),
                                os.fspath(partial)))  # fmt: skip

    def finish(k: int, outcome: Outcome) -> None:
        task, record = tasks[k], records[k]
        running.pop(k, None)
        record["duration_s"] = round(float(outcome.wall_s), 3)
        record["worker"] = outcome.worker
        if outcome.ok:
            partial, final = partial_root / task.id, root / task.id
            try:
                atomic_write_json(partial / TASK_FILE, {
                    "id": task.id, "fn": task.fn, "seed": int(task.seed),
                    "params": record["params"], "fingerprint": record["fingerprint"],
                    "attempts": record["attempts"], "duration_s": record["duration_s"],
                    "worker": outcome.worker, "result": _jsonable(outcome.result),
                })  # fmt: skip
                partial.rename(final)
                fsync_dir(root)
            except (OSError, TypeError, ValueError) as exc:
                outcome = Outcome(ok=False, error=f"writing {final}: {exc}", transient=True)
            else:
                record.update(status="done", samples=_samples_of(outcome.result), error=None)
                results[task.id] = outcome.result
                say(
                    f"{status_line()} {task.id} done in {outcome.wall_s:.1f} s"
                    + (f" (attempt {record['attempts']})" if record["attempts"] > 1 else "")
                )
                return
        record["error"] = outcome.error
        lost[k] = lost.get(k, 0) + 1  # this invocation's lost attempts (earlier runs' aside)
        retry = (outcome.died or outcome.transient) and lost[k] <= retries
        why = (outcome.error.strip().splitlines() or ["?"])[-1]
        if retry:
            record["status"] = "pending"
            record.setdefault("lost", []).append(why)  # the manifest keeps why each was lost
            say(f"{status_line()} {task.id} attempt {record['attempts']} lost ({why}); retrying")
            submit(k)
        else:
            record["status"] = "failed"
            say(f"{status_line()} {task.id} FAILED after {record['attempts']} attempt(s): {why}")

    try:
        queue = list(pending)
        while queue or running:
            if queue and len(running) < executor.slots:
                while queue and len(running) < executor.slots:
                    submit(queue.pop(0))
                write_manifest()
            for k, outcome in executor.poll(poll_s):
                finish(k, outcome)
                write_manifest()
    except BaseException as exc:
        for k in running:  # an inline task's own exception, or Ctrl-C / the run's end
            failed = isinstance(exc, Exception)
            records[k]["status"] = "failed" if failed else "interrupted"
            records[k]["error"] = f"{type(exc).__name__}: {exc}" if failed else None
        write_manifest(force=True)
        if scratch:
            shutil.rmtree(scratch, ignore_errors=True)
        raise
    wall = time.perf_counter() - started
    write_manifest(force=True)
    if scratch:
        shutil.rmtree(scratch, ignore_errors=True)
    elif partial_root.is_dir() and not any(partial_root.iterdir()):
        partial_root.rmdir()
    result = RunResult(None if scratch else root, records, results, wall, executor.describe(),
                       [r for r in records if r["status"] == "failed"])  # fmt: skip
    if len(records) > 1:
        say(result.table())
    return result


def _counts(records: list[dict]) -> dict[str, int]:
    out: dict[str, int] = {}
    for r in records:
        out[r["status"]] = out.get(r["status"], 0) + 1
    return out
