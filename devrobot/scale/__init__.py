"""Scale out: many seeded tasks on local processes or a Ray cluster, one code path.

`Task` (`devrobot.scale.tasks`) is a seeded unit of work writing its own output directory;
`run_tasks` (`devrobot.scale.runner`) runs a list of them on an executor
(`devrobot.scale.executors`: this process, `LocalExecutor(workers)`, `RayExecutor(address)`)
with atomic outputs, retries, a manifest and progress; `devrobot.scale.jobs` holds the task
functions of the commands (babbling sessions); `devrobot.scale.sweep` the parameter sweeps.
"""

from devrobot.scale.executors import (
    InlineExecutor,
    LocalExecutor,
    RayExecutor,
    current,
    make_executor,
    using,
)
from devrobot.scale.runner import MANIFEST_FILE, TASK_FILE, RunResult, TaskFailed, run_tasks
from devrobot.scale.tasks import Task, pin_threads, spawn_seeds

__all__ = [
    "MANIFEST_FILE",
    "TASK_FILE",
    "InlineExecutor",
    "LocalExecutor",
    "RayExecutor",
    "RunResult",
    "Task",
    "TaskFailed",
    "current",
    "make_executor",
    "pin_threads",
    "run_tasks",
    "spawn_seeds",
    "using",
]
