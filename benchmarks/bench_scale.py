"""Scale-out throughput: the local executor's 2-worker speed-up and the Ray executor's overhead.

Run: ``python benchmarks/bench_scale.py [--quick] [--no-ray]`` from the repository root.

1. ``babble``: 8 kinematic babbling sessions (`devrobot.scale.jobs.babble_sessions`, the code
   path of ``devrobot babble --sessions 8``), once on ``LocalExecutor(1)`` and once on
   ``LocalExecutor(2)``, side by side in this run (alternating, ``--rounds``); throughput =
   recorded configurations / wall s, and the ratio 2 workers / 1 worker (target >= 1.8 on a
   2-core machine). Both sides start their worker processes inside the timed region (as the
   command does). The dumps of both sides are compared byte for byte.
2. ``ray``: CPU-bound probe tasks of ``--task-s`` s (`devrobot.scale.probe.work`, 2 tasks on
   2 slots) on ``LocalExecutor(2)`` and on a local Ray instance (``RayExecutor("local")``, 2
   CPUs): the overhead (Ray wall - local wall) / local wall (target <= 10 % for tasks >= 30 s),
   with the Ray start-up (``ray.init``) timed apart; and the per-task dispatch cost of both
   (20 empty tasks: wall / task).
3. The peer, before and after (1): the same fixed pure-Python work twice, serially and on a
   plain `multiprocessing` pool of 2 (no devrobot): what a second process can get from the
   machine right now (~2 on 2 free cores); `babble.efficiency_vs_peer` = our ratio / the peer's.
   Load average and CPU count before / after go with the figures (this machine is shared:
   absolute numbers move). Results: ``benchmarks/results/scale.json``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from devrobot.config import SessionConfig  # noqa: E402
from devrobot.scale import LocalExecutor, Task, run_tasks, spawn_seeds  # noqa: E402
from devrobot.scale.jobs import babble_sessions  # noqa: E402

DEFAULT_OUT = ROOT / "benchmarks" / "results" / "scale.json"


def _digest(folder: Path) -> str:
    h = hashlib.sha256()
    for path in sorted(folder.rglob("data.log")):
        h.update(path.relative_to(folder).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def bench_babble(sessions: int, samples: int, rounds: int) -> dict:
    """8 sessions on 1 and 2 local workers, alternating; configurations / wall s."""
    config = SessionConfig(mode="kinematic", samples=samples, seed=1)
    walls: dict[int, list[float]] = {1: [], 2: []}
    digests: dict[int, str] = {}
    per_task: dict[int, list[float]] = {1: [], 2: []}
    cpu: dict[int, list[float]] = {1: [], 2: []}  # CPU s per session: contention shows as
    # a wall time above it
    for _ in range(rounds):
        for workers in (1, 2):
            out = Path(tempfile.mkdtemp(prefix=f"bench-scale-{workers}-"))
            started = time.perf_counter()
            executor = LocalExecutor(workers)
            try:
                run = babble_sessions(config, sessions, 1, out, executor)
            finally:
                executor.close()
            walls[workers].append(time.perf_counter() - started)
            per_task[workers] += [r["duration_s"] for r in run.records]
            cpu[workers] += [run.results[r["id"]]["cpu_s"] for r in run.records]
            digests[workers] = _digest(out)
            shutil.rmtree(out, ignore_errors=True)
    configs = sessions * samples
    best = {w: min(v) for w, v in walls.items()}
    return {
        "sessions": sessions,
        "samples_per_session": samples,
        "wall_s": {str(w): [round(x, 3) for x in v] for w, v in walls.items()},
        "configs_per_s": {str(w): round(configs / best[w], 1) for w in best},
        "ratio_2_over_1": round(best[1] / best[2], 3),
        "task_s_median": {str(w): round(sorted(v)[len(v) // 2], 3) for w, v in per_task.items()},
        "task_cpu_s_median": {str(w): round(sorted(v)[len(v) // 2], 3) for w, v in cpu.items()},
        "dumps_identical": digests[1] == digests[2],
        "target_ratio": 1.8,
    }


def _spin(n: int) -> int:
    """Fixed pure-Python CPU work (no I/O, no library threads)."""
    x = 0
    for i in range(n):
        x += i * i % 7
    return x


def bench_machine(n: int = 15_000_000, rounds: int = 2) -> dict:
    """The peer: what 2 processes get out of this machine right now. The same fixed work twice,
    serially in this process and on a plain `multiprocessing` spawn pool of 2 (no devrobot):
    serial wall / parallel wall. On 2 free cores ~2; on a machine other jobs saturate, ~1."""
    import multiprocessing

    ratios = []
    context = multiprocessing.get_context("spawn")
    with context.Pool(2) as pool:
        pool.map(_spin, [1, 1])  # started before the clock
        for _ in range(rounds):
            started = time.perf_counter()
            _spin(n), _spin(n)
            serial = time.perf_counter() - started
            started = time.perf_counter()
            pool.map(_spin, [n, n])
            ratios.append(serial / (time.perf_counter() - started))
    return {"ratio_2_over_1": round(max(ratios), 3), "ratios": [round(r, 3) for r in ratios]}


def _probe_tasks(n: int, seconds: float) -> list[Task]:
    return [Task(f"t-{k:02d}", "devrobot.scale.probe:work", {"seconds": seconds}, s)
            for k, s in enumerate(spawn_seeds(11, n))]  # fmt: skip


def _timed(tasks, executor) -> tuple[float, dict]:
    started = time.perf_counter()
    run = run_tasks(tasks, executor, None)
    run.raise_failures()
    return time.perf_counter() - started, run.results


def bench_ray(task_s: float) -> dict:
    """Ray (local instance, 2 CPUs) against LocalExecutor(2) on the same probe tasks."""
    from devrobot.scale import RayExecutor

    local = LocalExecutor(2)
    try:
        _timed(_probe_tasks(2, 0.0), local)  # the workers start (as Ray's are, below)
        local_wall, local_results = _timed(_probe_tasks(2, task_s), local)
        local_empty, _ = _timed(_probe_tasks(20, 0.0), local)
    finally:
        local.close()
    started = time.perf_counter()
    ray_executor = RayExecutor("local", slots=2)
    init_s = time.perf_counter() - started
    try:
        _timed(_probe_tasks(2, 0.0), ray_executor)  # Ray's workers start
        ray_wall, ray_results = _timed(_probe_tasks(2, task_s), ray_executor)
        ray_empty, _ = _timed(_probe_tasks(20, 0.0), ray_executor)
    finally:
        ray_executor.close()
        import ray

        ray.shutdown()
    return {
        "tasks": 2,
        "slots": 2,
        "task_s": task_s,
        "local_wall_s": round(local_wall, 3),
        "ray_wall_s": round(ray_wall, 3),
        "overhead": round((ray_wall - local_wall) / local_wall, 4),
        "ray_init_s": round(init_s, 2),
        "same_results": local_results == ray_results,
        "dispatch_ms_per_task": {
            "local": round(1000 * local_empty / 20, 1),
            "ray": round(1000 * ray_empty / 20, 1),
        },  # fmt: skip
        "target_overhead": 0.10,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--quick",
        action="store_true",
        help="3,000 configurations per session, one round, 30 s Ray tasks",
    )
    parser.add_argument("--sessions", type=int, default=8)
    parser.add_argument("--samples", type=int, help="configurations per session "
                        "(default 10,000, the experiment's; --quick 3,000)")  # fmt: skip
    parser.add_argument("--rounds", type=int, help="alternating rounds (default 2; --quick 1)")
    parser.add_argument("--task-s", type=float, default=30.0, help="Ray probe task length, s")
    parser.add_argument("--no-ray", action="store_true", help="skip the Ray comparison")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)
    samples = args.samples or (3000 if args.quick else 10000)
    rounds = args.rounds or (1 if args.quick else 2)
    result: dict = {
        "machine": {
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
            "load_before": [round(x, 2) for x in os.getloadavg()],
        },  # fmt: skip
        "command": " ".join(["python benchmarks/bench_scale.py", *(argv or sys.argv[1:])]),
    }
    result["machine"]["two_process_peer_before"] = bench_machine()
    result["babble"] = bench_babble(args.sessions, samples, rounds)
    result["machine"]["two_process_peer_after"] = bench_machine()
    peer = max(result["machine"]["two_process_peer_before"]["ratio_2_over_1"],
               result["machine"]["two_process_peer_after"]["ratio_2_over_1"])  # fmt: skip
    # ours against what 2 processes can get from the machine at all (1.0: all of it)
    result["babble"]["efficiency_vs_peer"] = round(result["babble"]["ratio_2_over_1"] / peer, 3)
    print(json.dumps(result["babble"], indent=1), flush=True)
    if not args.no_ray:
        try:
            import ray  # noqa: F401
        except ImportError:
            result["ray"] = {"skipped": "ray is not installed (pip install 'devrobot[ray]')"}
        else:
            result["ray"] = bench_ray(args.task_s)
        print(json.dumps(result["ray"], indent=1), flush=True)
    result["machine"]["load_after"] = [round(x, 2) for x in os.getloadavg()]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2, sort_keys=True) + "\n")
    b = result["babble"]
    print(f"babble: {b['sessions']} sessions x {b['samples_per_session']:,} configurations: "
          f"{b['configs_per_s']['1']:,} /s on 1 worker, {b['configs_per_s']['2']:,} /s on 2 -> "
          f"x{b['ratio_2_over_1']} (target >= 1.8; plain 2-process peer x{peer}, ours / peer "
          f"{b['efficiency_vs_peer']}); load {result['machine']['load_before']} -> "
          f"{result['machine']['load_after']} -> {args.out}")  # fmt: skip
    if "overhead" in result.get("ray", {}):
        r = result["ray"]
        print(f"ray: {r['tasks']} x {r['task_s']:g} s tasks: local {r['local_wall_s']} s, Ray "
              f"{r['ray_wall_s']} s -> overhead {r['overhead']:.1%} (target <= 10%); init "
              f"{r['ray_init_s']} s; dispatch {r['dispatch_ms_per_task']} ms/task")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
