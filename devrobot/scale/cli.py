"""The command-line side of `devrobot.scale`: the `--workers` / `--ray` / `--retries` options
the scaled commands share, and `devrobot babble --sessions N`."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterator
from contextlib import contextmanager

from devrobot.config import ConfigError

__all__ = ["add_executor_options", "babble_many", "executor_for"]

RAY_HELP = ("run the tasks on Ray: auto (the running cluster, else a local Ray), local, "
            "HOST:6379 or ray://HOST:10001 (needs pip install 'devrobot[ray]')")  # fmt: skip


def add_executor_options(
    parser: argparse.ArgumentParser,
    *,
    workers: bool = True,
    retries: bool = True,
    workers_default: str = "1, this process",
) -> None:
    """Add --workers N, --ray ADDRESS and --retries N to a command's parser."""
    if workers:
        parser.add_argument(
            "--workers",
            type=int,
            help=f"local processes running the tasks (default: {workers_default})",
        )
    parser.add_argument("--ray", metavar="ADDRESS", help=RAY_HELP)
    if retries:
        parser.add_argument("--retries", type=int, default=2,
                            help="times a task whose worker died is run again")  # fmt: skip


def _say(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def progress_of(args: argparse.Namespace):
    return (lambda line: None) if getattr(args, "no_progress", False) else _say


@contextmanager
def executor_for(args: argparse.Namespace, workers: int | None = None) -> Iterator:
    """The executor `--ray` / `--workers` ask for (closed at the end of the block)."""
    from devrobot.scale import make_executor

    workers = getattr(args, "workers", None) if workers is None else workers
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    if getattr(args, "retries", 0) is not None and getattr(args, "retries", 0) < 0:
        raise ConfigError(f"--retries must be >= 0, got {args.retries}")
    executor = make_executor(workers or 1, getattr(args, "ray", None), progress=progress_of(args))
    try:
        yield executor
    finally:
        executor.close()


def babble_many(args: argparse.Namespace, config) -> int:
    """`devrobot babble --sessions N --out DIR [--workers N | --ray ADDRESS]`."""
    from devrobot.scale.jobs import babble_sessions

    if args.resume:
        raise ConfigError("--sessions runs are resumed by running the same command again, "
                          "not with --resume")  # fmt: skip
    if args.out is None:
        raise ConfigError("babble --sessions N needs --out DIR")
    if args.gui:
        raise ConfigError("--gui shows one session: leave out --sessions")
    with executor_for(args) as executor:
        run = babble_sessions(config, args.sessions, config.seed, args.out, executor,
                              retries=args.retries, progress=progress_of(args))  # fmt: skip
    print(run.line())
    if run.failed:
        from devrobot.scale import TaskFailed

        try:
            run.raise_failures()
        except TaskFailed as exc:
            print(f"devrobot: error: {exc}", file=sys.stderr)
            return 1
    return 0
