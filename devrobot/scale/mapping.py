"""`map_calls`: a function applied to a list of arguments through `devrobot.scale`, results in
order -- the one way a pipeline stage runs its independent jobs (grasp trials, explorations,
model fits, RPN classes) in parallel.

Each call becomes a `Task` (`call_task` below, which only calls the function: nothing is
written to the task's directory, the return value is the result), so the calls run in this
process (`workers` <= 1), in spawned local processes (one BLAS / TensorFlow thread each), or on
the executor of an enclosing `devrobot.scale.using` block (`--ray`). The function must be
importable by name (defined at module level) and its arguments picklable; it draws its
randomness from its own arguments, so the results never depend on which executor ran it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from devrobot.scale.executors import current, make_executor
from devrobot.scale.runner import run_tasks
from devrobot.scale.tasks import Task, resolve

__all__ = ["call_task", "function_name", "map_calls"]


def function_name(fn: Callable[..., Any]) -> str:
    """`"module:function"` of a module-level function (ValueError for a lambda / closure)."""
    name = f"{fn.__module__}:{fn.__qualname__}"
    if "<" in fn.__qualname__ or "." in fn.__qualname__:
        raise ValueError(f"{name}: only a module-level function can run as a task")
    return name


def call_task(out: Path, seed: int, function: str, args: tuple) -> Any:
    """A task that calls `function(*args)` and returns its value (`out`, `seed` unused: the
    arguments carry their own seeds)."""
    return resolve(function)(*args)


def map_calls(
    fn: Callable[..., Any],
    items: Sequence[Any],
    *,
    workers: int = 1,
    executor=None,
    star: bool = False,
    progress: Callable[[str], None] | None = None,
) -> list[Any]:
    """`[fn(item) for item in items]` (`fn(*item)` with `star`), run through `devrobot.scale`:
    in this process when `workers` <= 1 and no executor is given or active, else on `executor`
    (default: an enclosing `using` block's, else `workers` local processes). A failed call
    raises `TaskFailed` naming it, after the others have finished. `progress(line)`: a line per
    finished call when they run as tasks (`run_tasks`)."""
    items = list(items)
    executor = current(executor)
    if executor is None and (workers <= 1 or len(items) <= 1):
        return [fn(*item) if star else fn(item) for item in items]
    name = function_name(fn)
    tasks = [Task(f"call-{k}", "devrobot.scale.mapping:call_task",
                  {"function": name, "args": tuple(item) if star else (item,)})
             for k, item in enumerate(items)]  # fmt: skip
    own = executor is None
    executor = executor or make_executor(min(workers, len(items)))
    try:
        run = run_tasks(tasks, executor, None, progress=progress)
    finally:
        if own:
            executor.close()
    run.raise_failures()
    return [run.results[task.id] for task in tasks]
