"""The task functions of the scaled commands, and the many-session babbling run.

`babble_sessions(config, n, seed, out, executor)` is `devrobot babble --sessions N`: N
independent babbling sessions, session k seeded with `spawn_seeds(seed, N)[k]`, each a task
writing `<out>/session-<kkk>` (a complete yarpdatadumper run folder, as `devrobot babble
--out` writes). A session killed mid-way resumes from its checkpoint when the command is run
again (its `.partial` folder is kept); finished sessions are skipped. `<out>/run.json` records
the run (session config, run seed, count) so that a re-run with other settings is refused.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from devrobot.config import SessionConfig, from_dict, replace, to_dict
from devrobot.io.atomic import atomic_write_json
from devrobot.scale.runner import PARTIAL_DIR, RunResult, run_tasks
from devrobot.scale.tasks import Task, spawn_seeds

__all__ = ["RUN_FILE", "SESSION_PREFIX", "babble_session", "babble_sessions", "session_dirs"]

RUN_FILE = "run.json"
SESSION_PREFIX = "session-"


def _final_dir(out: Path) -> Path:
    """Where the runner renames a task's `.partial/<id>` folder to."""
    return out.parent.parent / out.name if out.parent.name == PARTIAL_DIR else out


def babble_session(out: Path, seed: int, config: SessionConfig) -> dict:
    """One babbling session (`config` with `seed`) recorded in `out`, resumed from its
    checkpoint if an earlier attempt left one; returns its counts (`samples`: the most samples
    any port recorded; `cpu_s`: this attempt's CPU time, s)."""
    from devrobot.session import BabbleSession

    cpu_started = time.process_time()
    summary_file = out / "summary.json"
    if not summary_file.exists():
        if (out / "checkpoint.json").exists():
            session = BabbleSession.resume(out, progress=False)
        else:
            session = BabbleSession(replace(config, seed=int(seed)), out, progress=False)
        session.run()
    summary = json.loads(summary_file.read_text())
    if summary.get("out_dir") != str(_final_dir(out)):  # the folder it will be found in
        summary["out_dir"] = str(_final_dir(out))
        atomic_write_json(summary_file, summary)
    per_port = summary.get("samples_per_port", {})
    return {
        "samples": int(max(per_port.values(), default=0)),
        "sim_time": float(summary.get("sim_time", 0.0)),
        "moves": int(summary.get("moves", 0)),
        "blowups": int(summary.get("blowups", 0)),
        "cpu_s": round(time.process_time() - cpu_started, 3),  # this attempt's CPU time
    }


def session_dirs(out: str | Path) -> list[Path]:
    """The finished session folders of a many-session run, in order."""
    return sorted(p for p in Path(out).glob(f"{SESSION_PREFIX}*") if p.is_dir())


def babble_sessions(
    config: SessionConfig,
    n: int,
    seed: int,
    out: str | Path,
    executor,
    *,
    retries: int = 2,
    progress=None,
) -> RunResult:
    """`n` seeded babbling sessions under `out` on `executor` (module docstring)."""
    if n < 1:
        raise ValueError(f"--sessions must be >= 1, got {n}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    record = json.loads(json.dumps({"kind": "babble-sessions", "seed": int(seed),
                                    "sessions": int(n), "config": to_dict(config)}))  # fmt: skip
    run_file = out / RUN_FILE
    if run_file.exists():
        saved = json.loads(run_file.read_text())
        same_config = from_dict(SessionConfig, saved.get("config", {}), str(run_file)) == config
        if not same_config or saved.get("seed") != record["seed"]:
            raise ValueError(
                f"{run_file}: this folder holds sessions of another config or seed; choose "
                "another --out or delete it"
            )
    atomic_write_json(run_file, record)  # (the count may grow: more sessions, same seeds)
    width = max(3, len(str(n - 1)))
    tasks = [
        Task(f"{SESSION_PREFIX}{k:0{width}d}", "devrobot.scale.jobs:babble_session",
             {"config": config}, s, params={"session": k})
        for k, s in enumerate(spawn_seeds(seed, n))
    ]  # fmt: skip
    return run_tasks(tasks, executor, out, retries=retries, progress=progress,
                     name=f"babble {n} session{'s' * (n > 1)}")  # fmt: skip
