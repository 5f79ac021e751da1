"""Dynamic babbling of two checkouts side by side: speed ratio and identical output.

Run: ``python benchmarks/bench_dynamic_ab.py --base /tmp/wt-base [--ours .] [--quick]``
where ``--base`` is another checkout of devrobot (e.g. ``git worktree add /tmp/wt-base
<commit>``). Each measurement is a fresh interpreter whose working directory and PYTHONPATH are
that checkout, pinned to one core (``--cpu``, default 0): it runs a 2 s warm-up session
(imports, compiled-kernel cache, file system), then the timed one, the figure config of
``devrobot bench sim`` (random-step babbling, skin and self-collision on, 240 Hz, dumps +
ground truth + checkpoints; seed 0), then the skin-readout figure of ``bench sim`` (median
``Skin.read(Torso.contacts())`` on the contact pose and at rest). Base and ours alternate for
``--rounds`` rounds; each figure is the best run of each side (slower runs only add other
processes' noise), the session as wall time (RTF) and as CPU time of the process (less
sensitive to a loaded machine). The timed sessions of the last round are then compared file
by file (every dump and checkpoint byte for byte, ground-truth arrays exactly; summary.json
without its wall time): ``same_output``.

Results go to ``benchmarks/results/dynamic_ab.json`` (``--out``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "benchmarks" / "results" / "dynamic_ab.json"
MARK = "AB_JSON "

# Runs in the checkout under test: only the stable session API (SessionConfig, BabbleSession).
CHILD = r"""
import json, os, sys, time
from pathlib import Path

args = json.loads(sys.argv[1])
if args["cpu"] is not None:
    os.sched_setaffinity(0, {args["cpu"]})
from devrobot.config import SessionConfig
from devrobot.session import BabbleSession


def session(seconds, out):
    config = SessionConfig(mode="random", seed=args["seed"], duration=seconds)
    s = BabbleSession(config, Path(out), progress=False)
    wall, cpu = time.perf_counter(), time.process_time()
    summary = s.run()
    return (time.perf_counter() - wall, time.process_time() - cpu, summary.sim_time,
            s.scene.backend.step_count, s.blowups)


session(2.0, Path(args["out"]).with_name("warmup"))
wall, cpu, sim, steps, blowups = session(args["seconds"], args["out"])
from devrobot.bench.sim import bench_skin

skin = bench_skin(args["skin_reads"])
import devrobot
print("AB_JSON " + json.dumps({"wall_s": wall, "cpu_s": cpu, "sim_s": sim, "steps": steps,
                               "blowups": blowups, "devrobot": devrobot.__file__,
                               "skin_read_us_contacts": skin["read_us_contacts"],
                               "skin_read_us_no_contact": skin["read_us_no_contact"],
                               "skin_contact_points": skin["contact_points"]}), flush=True)
"""


def run_checkout(
    checkout: Path, seconds: float, seed: int, cpu: int | None, out: Path, skin_reads: int = 2000
) -> dict:
    """One timed session of `checkout` in a fresh interpreter (+ its skin-readout figure);
    raises with its stderr tail."""
    args = {"seconds": seconds, "seed": seed, "cpu": cpu, "out": str(out), "skin_reads": skin_reads}
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    proc = subprocess.run(
        [sys.executable, "-c", CHILD, json.dumps(args)],
        cwd=checkout, env=env, capture_output=True, text=True, timeout=3600,
    )  # fmt: skip
    lines = [line for line in proc.stdout.splitlines() if line.startswith(MARK)]
    if proc.returncode != 0 or not lines:
        raise RuntimeError(f"{checkout}: session failed (rc {proc.returncode}):\n"
                           f"{proc.stderr[-3000:]}")  # fmt: skip
    result = json.loads(lines[-1][len(MARK) :])
    if not Path(result["devrobot"]).resolve().is_relative_to(checkout.resolve()):
        raise RuntimeError(f"{checkout}: imported devrobot from {result['devrobot']} instead")
    return result


def compare_runs(a: Path, b: Path) -> list[str]:
    """Differences between two session folders (empty: the same output). Every file byte for
    byte, except ground-truth chunks (arrays compared exactly) and summary.json (wall time)."""
    files_a = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    files_b = sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file())
    problems = [f"only in one run: {sorted(set(files_a) ^ set(files_b))}"] * (files_a != files_b)
    for rel in sorted(set(files_a) & set(files_b)):
        if rel.name == "summary.json":
            sa, sb = (json.loads((root / rel).read_text()) for root in (a, b))
            drop = ("wall_time", "out_dir")
            same = {k: v for k, v in sa.items() if k not in drop} == {
                k: v for k, v in sb.items() if k not in drop
            }
        elif rel.suffix == ".npz":
            with np.load(a / rel) as da, np.load(b / rel) as db:
                same = sorted(da.files) == sorted(db.files) and all(
                    da[k].dtype == db[k].dtype and np.array_equal(da[k], db[k]) for k in da.files
                )
        else:
            same = (a / rel).read_bytes() == (b / rel).read_bytes()
        if not same:
            problems.append(f"differs: {rel}")
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--base", type=Path, required=True, help="baseline checkout")
    parser.add_argument("--ours", type=Path, default=ROOT, help="checkout under test")
    parser.add_argument("--sim-seconds", type=float, default=60.0)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--cpu", type=int, default=0, help="core to pin to (-1: no pinning)")
    parser.add_argument("--quick", action="store_true", help="20 s simulated, 2 rounds")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)
    seconds, rounds = (20.0, 2) if args.quick else (args.sim_seconds, args.rounds)
    cpu = None if args.cpu < 0 else args.cpu
    sides = {"base": args.base.resolve(), "ours": args.ours.resolve()}
    load_before = os.getloadavg()
    runs: dict[str, list[dict]] = {name: [] for name in sides}
    with tempfile.TemporaryDirectory(prefix="devrobot-ab-") as tmp:
        for r in range(rounds):
            for name, checkout in sides.items():
                out = Path(tmp) / f"{name}-{r}" / "run"
                out.parent.mkdir()
                res = run_checkout(checkout, seconds, args.seed, cpu, out)
                runs[name].append(res)
                print(f"round {r} {name}: RTF {res['sim_s'] / res['wall_s']:.2f} (CPU time: "
                      f"{res['sim_s'] / res['cpu_s']:.2f})", flush=True)  # fmt: skip
        problems = compare_runs(Path(tmp) / f"base-{rounds - 1}" / "run",
                                Path(tmp) / f"ours-{rounds - 1}" / "run")  # fmt: skip
    load_after = os.getloadavg()
    keys = ("wall_s", "cpu_s", "skin_read_us_contacts", "skin_read_us_no_contact")
    best = {name: {k: min(x[k] for x in rs) for k in keys} for name, rs in runs.items()}
    result = {
        "sim_seconds": seconds,
        "seed": args.seed,
        "rounds": rounds,
        "pinned_cpu": cpu,
        "checkouts": {name: str(path) for name, path in sides.items()},
        "best_wall_s": {n: b["wall_s"] for n, b in best.items()},
        "best_cpu_s": {n: b["cpu_s"] for n, b in best.items()},
        "rtf": {n: seconds / b["wall_s"] for n, b in best.items()},
        "rtf_cpu_time": {n: seconds / b["cpu_s"] for n, b in best.items()},
        "speedup_wall": best["base"]["wall_s"] / best["ours"]["wall_s"],
        "speedup_cpu": best["base"]["cpu_s"] / best["ours"]["cpu_s"],
        "skin_read_us_contacts": {n: b["skin_read_us_contacts"] for n, b in best.items()},
        "skin_read_us_no_contact": {n: b["skin_read_us_no_contact"] for n, b in best.items()},
        "runs": runs,
        "same_output": not problems,
        "differences": problems,
        "load_average_before": list(load_before),
        "load_average_after": list(load_after),
        "cpu_count": os.cpu_count(),
    }
    print(f"best RTF base {result['rtf']['base']:.2f}, ours {result['rtf']['ours']:.2f}: "
          f"x {result['speedup_wall']:.2f} (CPU time: {result['rtf_cpu_time']['base']:.2f} -> "
          f"{result['rtf_cpu_time']['ours']:.2f}, x {result['speedup_cpu']:.2f}); skin read with "
          f"contacts {best['base']['skin_read_us_contacts']:.0f} -> "
          f"{best['ours']['skin_read_us_contacts']:.0f} us; same output: "
          f"{'yes' if not problems else 'NO ' + '; '.join(problems)}; load average "
          f"{load_before[0]:.1f} -> {load_after[0]:.1f}")  # fmt: skip
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {args.out}")
    return 0 if not problems else 1


if __name__ == "__main__":
    raise SystemExit(main())
