"""A task: a seeded unit of work that writes its own output directory.

A `Task` names its function by import path (`"package.module:function"`), so that any worker
process (a local spawned process or a Ray worker on another machine) can run it from its
picklable description alone. The function is called as::

    fn(out=<Path of the task's own, still temporary, directory>, seed=<int>, **kwargs)

(and with `progress=<callable(str)>` too when it takes a `progress` parameter) and returns a
small JSON-ready value (a dict of numbers; a `"samples"` key is counted in the run's progress).
Everything larger goes into files under `out`. The runner (`devrobot.scale.runner`) then moves
the directory into place atomically.

Seeds: `spawn_seeds(run_seed, n)` gives the n tasks of a run their seeds from the run's
`numpy.random.SeedSequence` (child k = `SeedSequence(run_seed).spawn(n)[k]`), so a task's seed
depends only on the run seed and its index, never on scheduling order or worker count.
"""

from __future__ import annotations

import hashlib
import importlib
import inspect
import os
import re
import sys
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "Call",
    "Outcome",
    "Task",
    "execute",
    "pin_threads",
    "resolve",
    "spawn_seeds",
]

_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.=+-]*$")


@dataclass(frozen=True)
class Task:
    """One seeded unit of work.

    id: unique in its run, the name of its output directory (letters, digits, `_.=+-`);
    fn: `"module:function"`, importable by every worker; kwargs: picklable keyword arguments;
    seed: the task's seed (a non-negative int, usually from `spawn_seeds`); params: JSON-ready
    description written to the manifest (e.g. a sweep point), not passed to `fn`.
    """

    id: str
    fn: str
    kwargs: dict[str, Any] = field(default_factory=dict)
    seed: int = 0
    params: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.id, str) or not _ID.match(self.id) or self.id.endswith(".partial"):
            raise ValueError(
                f"task id {self.id!r}: expected a directory name of letters, digits and _.=+- "
                "(not starting with a dot)"
            )
        if ":" not in self.fn:
            raise ValueError(f"task {self.id}: fn {self.fn!r} must be 'module:function'")
        if not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"task {self.id}: seed must be a non-negative int, got {self.seed!r}")

    def fingerprint(self) -> str:
        """sha256 of what determines the task's output (fn, seed, kwargs): a directory made by
        another task under the same id is refused instead of being taken as done."""
        text = f"{self.fn}\n{int(self.seed)}\n{sorted(self.kwargs.items())!r}"
        return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Call:
    """What a worker receives: the task's function, arguments, seed and directory (str path)."""

    task_id: str
    fn: str
    kwargs: dict[str, Any]
    seed: int
    out: str


@dataclass(frozen=True)
class Outcome:
    """What came back from one attempt: `ok` with `result`, or `error` (a traceback's text);
    `died`: the worker process was lost (killed, crashed, its node gone); `transient`: an error
    worth retrying (OSError, MemoryError); `wall_s`: the attempt's duration in the worker."""

    ok: bool
    result: Any = None
    error: str = ""
    died: bool = False
    transient: bool = False
    wall_s: float = 0.0
    worker: str = ""


def spawn_seeds(run_seed: int, n: int) -> list[int]:
    """The seeds of the n tasks of a run: task k's is drawn from child k of
    `SeedSequence(run_seed)` (63 bits, so it fits every int64 field and TOML)."""
    if not isinstance(run_seed, (int, np.integer)) or run_seed < 0:
        raise ValueError(f"run seed must be a non-negative integer, got {run_seed!r}")
    children = np.random.SeedSequence(int(run_seed)).spawn(int(n))
    return [int(child.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1)) for child in children]


def resolve(name: str) -> Callable[..., Any]:
    """The function named `"module:function"` (ValueError naming what is missing)."""
    module_name, _, attr = name.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError(f"task function {name!r}: cannot import {module_name!r}: {exc}") from None
    fn = getattr(module, attr, None)
    if not callable(fn):
        raise ValueError(f"task function {name!r}: {module_name} has no function {attr!r}")
    return fn


PIN_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                 "TF_NUM_INTRAOP_THREADS", "TF_NUM_INTEROP_THREADS")  # fmt: skip


def pin_threads() -> None:
    """One thread for BLAS and TensorFlow in this process: a task's numbers then do not depend
    on how many tasks run beside it (call before numpy's BLAS or TensorFlow start threads; a
    value already set wins)."""
    for name in PIN_VARIABLES:
        os.environ.setdefault(name, "1")


def stderr_lines(task_id: str) -> Callable[[str], None]:
    """A worker's progress: lines on stderr, prefixed with the task id."""

    def write(line: str) -> None:
        print(f"{task_id}: {line}", file=sys.stderr, flush=True)

    return write


def execute(
    call: Call, progress: Callable[[str], None] | None = None, *, reraise: bool = False
) -> Outcome:
    """Run one attempt of a task in this process; every exception becomes a failed Outcome
    (`reraise`: the task's own exception propagates instead, as in a plain function call)."""
    started = time.perf_counter()
    worker = f"{os.uname().nodename}:{os.getpid()}"
    try:
        fn = resolve(call.fn)
        out = Path(call.out)
        out.mkdir(parents=True, exist_ok=True)
        kwargs = dict(call.kwargs)
        if "progress" in inspect.signature(fn).parameters and "progress" not in kwargs:
            kwargs["progress"] = progress or stderr_lines(call.task_id)
        result = fn(out=out, seed=call.seed, **kwargs)
    except Exception as exc:  # reported to the runner, which decides on a retry
        if reraise:
            raise
        return Outcome(
            ok=False,
            error="".join(traceback.format_exception(exc)).strip(),
            transient=isinstance(exc, (OSError, MemoryError)),
            wall_s=time.perf_counter() - started,
            worker=worker,
        )
    return Outcome(ok=True, result=result, wall_s=time.perf_counter() - started, worker=worker)
