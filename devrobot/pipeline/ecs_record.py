"""`devrobot ecs record`: ECS recordings of the GTac hand, one session per grasp gesture.

`record(out, gestures=G, samples_per_class=N, seed=S)` writes `OUT/gesture-<g>/` for g = 0..G-1,
each an `devrobot.ecs_session.EcsSession` (rest -> grasp of gesture g -> settle -> the 9
stimuli, N trial frames per class) seeded `session_seed(S, g)` (from `SeedSequence([S, g])`: a
recording does not depend on `workers` or on how many gestures the call records). The
sessions run through `devrobot.scale.map_calls` (`workers` processes). A folder that holds a
finished session is kept, a killed one is resumed, one holding another recording (other seed or
settings) is an error before anything runs. The dataset side (`dataset build --kind ecs`)
reads the folders; the frame contract is `devrobot.data.ecs_features`'.
"""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from devrobot.config import EcsSessionConfig
from devrobot.recording import check_same_session, run_or_resume

__all__ = ["record", "record_summary", "session_seed"]

N_GESTURES = 4


def session_seed(seed: int, gesture: int) -> int:
    """The seed of gesture `gesture`'s session in a recording seeded `seed`."""
    return int(np.random.SeedSequence([int(seed), int(gesture)]).generate_state(1, np.uint32)[0])


def _plan(out: Path, gestures: int, samples_per_class: int, seed: int,
          config: EcsSessionConfig) -> list[tuple[EcsSessionConfig, Path]]:  # fmt: skip
    return [
        (
            replace(
                config, gesture=g, samples_per_class=samples_per_class, seed=session_seed(seed, g)
            ),
            out / f"gesture-{g}",
        )  # fmt: skip
        for g in range(gestures)
    ]


def _record_one(job: tuple[EcsSessionConfig, Path], progress: bool = False) -> dict[str, Any]:
    """Record (or resume, or keep) one session; its summary as a dict (a module-level
    function: `map_calls` ships it to worker processes)."""
    from devrobot.ecs_session import EcsSession

    return run_or_resume(EcsSession, *job, progress=progress)


def record(
    out: str | Path,
    *,
    gestures: int = N_GESTURES,
    samples_per_class: int = 6500,
    seed: int = 1,
    workers: int = 1,
    progress: bool = False,
    config: EcsSessionConfig | None = None,
) -> list[Path]:
    """Record `gestures` sessions under `out` (see the module docstring); returns the session
    folders in gesture order. `config`: the session settings (default `EcsSessionConfig()`;
    its gesture, samples_per_class and seed are set per session)."""
    if not 1 <= gestures <= N_GESTURES:
        raise ValueError(f"gestures must be 1..{N_GESTURES}, got {gestures}")
    if samples_per_class < 3 or workers < 1 or seed < 0:
        raise ValueError(
            f"samples_per_class must be >= 3, workers >= 1, seed >= 0; got "
            f"{samples_per_class}, {workers}, {seed}"
        )
    out = Path(out)
    jobs = _plan(out, gestures, samples_per_class, seed, config or EcsSessionConfig())
    for job_config, run in jobs:
        check_same_session(run, job_config, "ECS recording")
    out.mkdir(parents=True, exist_ok=True)
    if workers == 1:  # in this process: each session's own bar (simulated seconds)
        for job in jobs:
            summary = _record_one(job, progress)
            if progress:
                print(_session_line(summary), flush=True)
    else:  # one progress line per finished session
        from devrobot.scale.executors import stderr_progress
        from devrobot.scale.mapping import map_calls

        map_calls(_record_one, jobs, workers=workers,
                  progress=stderr_progress if progress else None)  # fmt: skip
    return [run for _, run in jobs]


def _session_line(summary: dict) -> str:
    labelled = sum(summary["frames_per_class"].values())
    return (
        f"gesture {summary['gesture']}: {summary['cycles']:,} frames "
        f"({summary['sim_time']:.1f} s simulated), {labelled:,} labelled, "
        f"{summary['blowups']} blow-ups"
        + (
            ""
            if summary.get("dropped_at") is None
            else f", BAR DROPPED at {summary['dropped_at']:.1f} s (later trials not recorded)"
        )
        + f" -> {summary['out_dir']}"
    )


def record_summary(runs: list[Path], wall_s: float) -> str:
    """One line on recorded ECS sessions (from their summary.json files)."""
    summaries = [json.loads((run / "summary.json").read_text()) for run in runs]
    frames = sum(s["cycles"] for s in summaries)
    per_class: dict[str, int] = {}
    for s in summaries:
        for name, n in s["frames_per_class"].items():
            per_class[name] = per_class.get(name, 0) + n
    sim = sum(s["sim_time"] for s in summaries)
    busy = sum(s["wall_time"] for s in summaries)
    rtf = sim / busy if busy > 0 else float("inf")
    out = runs[0].parent if runs else Path(".")
    return (
        f"ecs record: {len(runs)} gesture session(s), {frames:,} frames at 150 Hz "
        f"({sim:.1f} s simulated), {sum(per_class.values()):,} labelled "
        f"({min(per_class.values(), default=0):,}-{max(per_class.values(), default=0):,} per "
        f"class), {sum(s['trials'] for s in summaries)} trials, "
        f"{sum(s['blowups'] for s in summaries)} blow-ups; {busy:.1f} s of recording "
        f"(RTF {rtf:.1f}), wall {wall_s:.1f} s -> {out}"
    )


def timed_record(out: str | Path, **kwargs) -> tuple[list[Path], str]:
    """`record` and its summary line."""
    started = time.perf_counter()
    runs = record(out, **kwargs)
    return runs, record_summary(runs, time.perf_counter() - started)
