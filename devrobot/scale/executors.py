"""Where tasks run: in this process, in local spawned processes, or on a Ray cluster.

Every executor has the same small interface, which `devrobot.scale.runner.run_tasks` drives:
`slots` (how many attempts it runs at once), `submit(key, call)`, `poll(timeout)` (the attempts
that finished: `[(key, Outcome)]`), `close()` and `describe()`. Each runs the same
`devrobot.scale.tasks.execute`, so a task's output does not depend on the executor.

- `InlineExecutor`: one attempt at a time in the calling process (`--workers 1`): progress
  lines reach the caller; a crash of the task is a crash of the run.
- `LocalExecutor(workers)`: `workers` long-lived processes started with the *spawn* method
  (TensorFlow and fork do not mix), each pinned to one BLAS / TensorFlow thread. Each worker
  runs one attempt at a time, so a worker that dies (killed, segfault, out of memory) is known
  to have lost exactly that attempt; it is replaced and the runner retries the task.
- `RayExecutor(address)`: a Ray cluster (`devrobot[ray]`), one CPU per attempt, Ray's own
  retries off (`max_retries=0`) so that every retry is the runner's and lands in the manifest.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from multiprocessing.connection import wait
from pathlib import Path
from typing import Any

from devrobot.scale.tasks import (
    PIN_VARIABLES,
    Call,
    Outcome,
    execute,
    pin_threads,
    stderr_lines,
)

__all__ = [
    "InlineExecutor", "LocalExecutor", "RayExecutor", "current", "make_executor", "using",
]  # fmt: skip


class InlineExecutor:
    """Attempts run one by one in this process when polled (progress lines to `progress`); a
    task's exception propagates to the caller of `run_tasks` unchanged."""

    slots = 1

    def __init__(self, progress=None) -> None:
        self.progress = progress
        self._queue: list[tuple[int, Call]] = []

    def submit(self, key: int, call: Call) -> None:
        self._queue.append((key, call))

    def poll(self, timeout: float) -> list[tuple[int, Outcome]]:
        if not self._queue:
            return []
        key, call = self._queue.pop(0)
        progress = self.progress
        if progress is not None:
            task_id = call.task_id

            def progress(line: str, _p=self.progress) -> None:
                _p(f"{task_id}: {line}")

        return [(key, execute(call, progress, reraise=True))]

    def close(self) -> None:
        self._queue.clear()

    def describe(self) -> str:
        return "this process"


def _worker_main(conn) -> None:
    """A local worker: run the calls it receives until told to stop (None) or its pipe closes."""
    pin_threads()
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        key, call = message
        conn.send((key, execute(call, stderr_lines(call.task_id))))


class _Worker:
    def __init__(self, context) -> None:
        self.conn, child = context.Pipe()
        self.process = context.Process(target=_worker_main, args=(child,), daemon=True)
        # the child starts with one BLAS / TensorFlow thread (its interpreter imports numpy
        # before `_worker_main` runs); this process's own settings are left as they were
        saved = {name: os.environ.get(name) for name in PIN_VARIABLES}
        try:
            pin_threads()
            self.process.start()
        finally:
            for name, value in saved.items():
                if value is None:
                    os.environ.pop(name, None)
                else:
                    os.environ[name] = value
        child.close()
        self.key: int | None = None  # the attempt it runs (None: idle)


class LocalExecutor:
    """`workers` spawned processes on this machine (see the module docstring)."""

    def __init__(self, workers: int) -> None:
        if int(workers) < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.slots = int(workers)
        self._context = multiprocessing.get_context("spawn")
        self._workers: list[_Worker] = []
        self._queue: list[tuple[int, Call]] = []

    def _dispatch(self) -> None:
        while self._queue:
            idle = next((w for w in self._workers if w.key is None), None)
            if idle is None and len(self._workers) < self.slots:
                idle = _Worker(self._context)
                self._workers.append(idle)
            if idle is None:
                return
            key, call = self._queue.pop(0)
            try:
                idle.conn.send((key, call))
            except (BrokenPipeError, OSError):  # died while idle: replace it, keep the call
                self._queue.insert(0, (key, call))
                self._retire(idle)
                continue
            idle.key = key

    def submit(self, key: int, call: Call) -> None:
        self._queue.append((key, call))
        self._dispatch()

    def _retire(self, worker: _Worker) -> None:
        self._workers.remove(worker)
        worker.conn.close()
        if worker.process.is_alive():
            worker.process.kill()
        worker.process.join(timeout=5)

    def poll(self, timeout: float) -> list[tuple[int, Outcome]]:
        busy = [w for w in self._workers if w.key is not None]
        if not busy:
            self._dispatch()
            return []
        ready = set(wait([w.conn for w in busy] + [w.process.sentinel for w in busy], timeout))
        done: list[tuple[int, Outcome]] = []
        for worker in busy:
            if worker.conn in ready or worker.conn.poll():
                try:
                    key, outcome = worker.conn.recv()
                except (EOFError, OSError):
                    pass  # the pipe broke: the process died, handled below
                else:
                    worker.key = None
                    done.append((key, outcome))
                    continue
            if worker.process.sentinel in ready or not worker.process.is_alive():
                worker.process.join(timeout=5)
                code = worker.process.exitcode
                done.append((worker.key, Outcome(
                    ok=False, died=True, worker=f"local:{worker.process.pid}",
                    error=f"worker process {worker.process.pid} died (exit code {code})",
                )))  # fmt: skip
                self._retire(worker)
        self._dispatch()
        return done

    def close(self) -> None:
        for worker in list(self._workers):
            try:
                worker.conn.send(None)
            except (BrokenPipeError, OSError):
                pass
        for worker in list(self._workers):
            worker.process.join(timeout=2 if worker.key is None else 0)
            self._retire(worker)
        self._queue.clear()

    def describe(self) -> str:
        return f"{self.slots} local process{'es' * (self.slots > 1)}"


def _ray_execute(call: Call) -> Outcome:
    pin_threads()
    return execute(call, stderr_lines(call.task_id))


def _code_path() -> str:
    """The folder holding this `devrobot` package: Ray workers import the driver's code."""
    return str(Path(__file__).resolve().parents[2])


def _local_token() -> None:
    """A token for a Ray instance this process starts (Ray >= 2.5x refuses to start one
    without; a cluster's own token comes from RAY_AUTH_TOKEN / RAY_AUTH_TOKEN_PATH /
    ~/.ray/auth_token, which are left as they are)."""
    import secrets

    given = [os.environ.get(k) for k in ("RAY_AUTH_TOKEN", "RAY_AUTH_TOKEN_PATH")]
    if any(given) or (Path.home() / ".ray" / "auth_token").exists():
        return
    if os.environ.get("RAY_AUTH_MODE", "").lower() != "disabled":
        os.environ["RAY_AUTH_TOKEN"] = secrets.token_hex(32)


class RayExecutor:
    """Attempts as Ray tasks (one CPU each) on the cluster at `address`.

    `address`: "auto" (a running cluster this machine belongs to, else a new local Ray
    instance), "local" (always a new local instance) or a cluster address ("HOST:6379",
    "ray://HOST:10001"). Workers import the driver's devrobot checkout (its folder goes on
    their PYTHONPATH: on a cluster, a shared file system, like the output folder); `slots`
    defaults to the cluster's CPU count. Needs the optional extra `devrobot[ray]`.
    """

    def __init__(self, address: str = "auto", *, slots: int | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise ValueError(
                "--ray needs Ray: pip install 'devrobot[ray]' (or pip install 'ray[default]')"
            ) from None
        self._ray = ray
        path = os.pathsep.join(p for p in (_code_path(), os.environ.get("PYTHONPATH")) if p)
        pins = {name: os.environ.get(name, "1") for name in PIN_VARIABLES}
        env = {"env_vars": {"PYTHONPATH": path, **pins}}
        options: dict[str, Any] = {"runtime_env": env, "log_to_driver": True}
        if not ray.is_initialized():
            if address == "local":
                _local_token()
                ray.init(address="local", **options)
            elif address == "auto":
                try:
                    ray.init(address="auto", **options)
                except (ConnectionError, getattr(ray.exceptions, "AuthenticationError",
                                                 ConnectionError)) as exc:  # fmt: skip
                    print(f"ray: no cluster to join ({type(exc).__name__}); starting a local "
                          "Ray instance", file=sys.stderr, flush=True)  # fmt: skip
                    _local_token()
                    ray.init(address="local", **options)
            else:
                ray.init(address=address, **options)
        self.address = address
        cpus = int(ray.cluster_resources().get("CPU", 1))
        self.slots = int(slots) if slots else max(cpus, 1)
        self._remote = ray.remote(num_cpus=1, max_retries=0)(_ray_execute)
        self._pending: dict[Any, int] = {}

    def submit(self, key: int, call: Call) -> None:
        self._pending[self._remote.remote(call)] = key

    def poll(self, timeout: float) -> list[tuple[int, Outcome]]:
        if not self._pending:
            return []
        ray = self._ray
        ready, _ = ray.wait(list(self._pending), num_returns=1, timeout=timeout)
        if ready:
            ready, _ = ray.wait(list(self._pending), num_returns=len(self._pending), timeout=0)
        done = []
        for ref in ready:
            key = self._pending.pop(ref)
            try:
                outcome = ray.get(ref)
            except ray.exceptions.RayError as exc:  # worker / node lost: the attempt died
                first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
                outcome = Outcome(ok=False, died=True, error=f"{type(exc).__name__}: {first}",
                                  worker="ray")  # fmt: skip
            done.append((key, outcome))
        return done

    def close(self) -> None:
        for ref in self._pending:
            self._ray.cancel(ref, force=True)
        self._pending.clear()

    def describe(self) -> str:
        return f"Ray ({self.address}, {self.slots} slot{'s' * (self.slots > 1)})"


def make_executor(workers: int | None = 1, ray: str | None = None, progress=None):
    """The executor for `--workers N` / `--ray ADDRESS` (Ray wins; 1 worker: this process)."""
    if ray:
        return RayExecutor(ray)
    workers = 1 if workers is None else int(workers)
    if workers < 1:
        raise ValueError(f"--workers must be >= 1, got {workers}")
    return InlineExecutor(progress) if workers == 1 else LocalExecutor(workers)


def stderr_progress(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


_CURRENT: ContextVar[Any] = ContextVar("devrobot_executor", default=None)


@contextmanager
def using(executor) -> Iterator[Any]:
    """Run the task maps inside the block (`devrobot.pipeline.grasp.map_trials`, the
    experiment's seeds) on `executor` unless they are given one (None: their own default)."""
    token = _CURRENT.set(executor)
    try:
        yield executor
    finally:
        _CURRENT.reset(token)


def current(executor=None):
    """`executor` if given, else the one of the enclosing `using` block, else None."""
    return executor if executor is not None else _CURRENT.get()
