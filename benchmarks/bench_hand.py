"""The tendon hand's real-time factor on one core, side by side with its peer.

Run: ``python benchmarks/bench_hand.py [--quick] [--base CHECKOUT]``
(or ``python -m devrobot.cli bench hand [--json] [--quick]``).

1. `devrobot.bench.hand.run_hand_bench`, pinned to one core: the tendon13 hand in a
   `GraspScene` (13 tendons, 20 sensors read every control step, sphere-60 on the palm, the
   fingers closing and opening), and the peer: the same scene stepped with PyBullet's own
   POSITION_CONTROL motors in place of the tendon model. RTF of both and their ratio, the
   per-physics-step time and where it goes.
2. With ``--base CHECKOUT`` (e.g. ``git worktree add /tmp/wt-base <commit>``) the same bench
   runs in that checkout too, in a fresh interpreter pinned to the same core, alternating
   with ours for ``--rounds`` rounds: before / after, and whether both recorded the same
   readings (a digest of every bend and pressure reading of the run, same seed).
3. Everything goes to ``benchmarks/results/hand.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "benchmarks" / "results" / "hand.json"
MARK = "HAND_JSON "
CHILD = (
    "import json, sys\n"
    "from devrobot.bench.hand import run_hand_bench\n"
    "a = json.loads(sys.argv[1])\n"
    "r = run_hand_bench(quick=a['quick'], cpu=a['cpu'], profile=a['profile'])\n"
    "print('HAND_JSON ' + json.dumps(r), flush=True)\n"
)


def run_in(checkout: Path, quick: bool, cpu: int, profile: bool) -> dict:
    """`run_hand_bench` in a fresh interpreter importing `checkout`'s devrobot."""
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    args = json.dumps({"quick": quick, "cpu": cpu, "profile": profile})
    proc = subprocess.run([sys.executable, "-c", CHILD, args], cwd=checkout, env=env,
                          capture_output=True, text=True, timeout=1800)  # fmt: skip
    for line in proc.stdout.splitlines():
        if line.startswith(MARK):
            return json.loads(line[len(MARK) :])
    raise RuntimeError(f"bench in {checkout} failed ({proc.returncode}):\n{proc.stderr[-2000:]}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="4 s simulated, one run")
    parser.add_argument("--cpu", type=int, default=0, help="core to pin to (default 0)")
    parser.add_argument("--base", type=Path, default=None, metavar="CHECKOUT",
                        help="measure this checkout too (before / after)")  # fmt: skip
    parser.add_argument("--rounds", type=int, default=2, help="alternating rounds with --base")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)

    from devrobot.bench.hand import format_hand_bench

    if args.base is None:
        from devrobot.bench.hand import run_hand_bench

        ours = run_hand_bench(quick=args.quick, cpu=args.cpu)
        result = dict(ours)
    else:
        ours_runs, base_runs = [], []
        for k in range(max(1, args.rounds)):
            last = k == args.rounds - 1
            base_runs.append(run_in(args.base.resolve(), args.quick, args.cpu, last))
            ours_runs.append(run_in(ROOT, args.quick, args.cpu, last))
        # the fastest run's figures, the last run's profile (only the last round profiles)
        profiled = {"profile": ours_runs[-1]["profile"], "shares": ours_runs[-1]["shares"]}
        ours = max(ours_runs, key=lambda r: r["rtf"]) | profiled
        base = max(base_runs, key=lambda r: r["rtf"]) | {"profile": base_runs[-1]["profile"]}
        same = {r["tendon"]["readings_sha256"] for r in ours_runs + base_runs}
        result = dict(ours)
        commit = subprocess.run(["git", "-C", str(args.base), "rev-parse", "HEAD"],
                                capture_output=True, text=True).stdout.strip()  # fmt: skip
        result["before_after"] = {
            "base": str(args.base),
            "base_commit": commit or None,
            "rounds": args.rounds,
            "base_rtf": base["rtf"],
            "base_rtf_cpu": base["rtf_cpu"],
            "base_us_per_physics_step": base["us_per_physics_step"],
            "base_shares": base_runs[-1]["shares"],
            "base_profile_us_per_physics_step": base["profile"]["us_per_physics_step"],
            "ours_rtf": ours["rtf"],
            "ours_rtf_cpu": ours["rtf_cpu"],
            "speedup": ours["rtf"] / base["rtf"],
            "speedup_cpu": ours["rtf_cpu"] / base["rtf_cpu"],
            "rtf_runs_base": [r["rtf"] for r in base_runs],
            "rtf_runs_ours": [r["rtf"] for r in ours_runs],
            "same_readings": len(same) == 1,
            "readings_sha256": sorted(same),
        }
    print(format_hand_bench(result))
    ba = result.get("before_after")
    if ba:
        print(
            f"\nbefore / after ({ba['base']}): RTF {ba['base_rtf']:.1f} -> {ba['ours_rtf']:.1f} "
            f"({ba['speedup']:.2f} x; CPU time {ba['base_rtf_cpu']:.1f} -> "
            f"{ba['ours_rtf_cpu']:.1f}, {ba['speedup_cpu']:.2f} x); same readings: "
            f"{'yes' if ba['same_readings'] else 'NO'}"
        )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2, sort_keys=True) + "\n")
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
