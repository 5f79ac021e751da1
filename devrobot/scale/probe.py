"""Probe tasks: small task functions with known behaviour, for the executor tests, the fault
test and `benchmarks/bench_scale.py` (CPU-bound work of a set length, a worker that dies once,
a task that raises). Each is a normal task function (`devrobot.scale.tasks`)."""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

from devrobot.io.atomic import atomic_save_npz


def work(out: Path, seed: int, seconds: float = 0.0, n: int = 1000, pid_dir: str = "") -> dict:
    """n seeded normal draws written to `out/values.npz`, then `seconds` of CPU spinning
    (numpy work, one thread). `pid_dir`: write `<pid_dir>/<pid>` first (the fault test kills
    a worker found there). Returns {"samples": n, "sum": the draws' sum}."""
    if pid_dir:
        Path(pid_dir).mkdir(parents=True, exist_ok=True)
        (Path(pid_dir) / str(os.getpid())).write_text(out.name)
    values = np.random.default_rng(seed).normal(size=n)
    atomic_save_npz(out / "values.npz", values=values)
    stop = time.perf_counter() + float(seconds)
    block = np.random.default_rng(0).normal(size=(64, 64))
    while time.perf_counter() < stop:
        block = np.tanh(block @ block.T / 64.0)
    return {"samples": int(n), "sum": float(values.sum())}


def crash_once(out: Path, seed: int) -> dict:
    """The first attempt kills its own process (as a segfault or the OOM killer would); the
    second (its `.partial` directory kept the marker) succeeds."""
    marker = out / "attempted"
    if not marker.exists():
        marker.write_text("1")
        os._exit(3)
    return {"samples": 1, "seed": int(seed)}


def fail(out: Path, seed: int) -> dict:
    """Always raises (a bug: not retried)."""
    raise KeyError(f"probe failure of seed {seed}")
