"""Cog's hand's real-time factor on one core, side by side with its peer.

Run: ``python benchmarks/bench_cog.py [--quick]`` (or ``python -m devrobot.cli bench cog
[--json] [--quick]``).

`devrobot.bench.cog.run_cog_bench`, pinned to one core: Cog's hand in a `CogScene` (4 cables
through the tendon model, the DC motor law every physics step, the PID loop every 0.01 s, all
27 sensors read every 0.14 s, a compliant object held in front of the palm, all fingers
closing and opening on it), and the peer: the same scene with PyBullet's own POSITION_CONTROL
motors on the 7 joints in place of cables, motors and PID. RTF of both and their ratio.
Results go to ``benchmarks/results/cog.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
DEFAULT_OUT = ROOT / "benchmarks" / "results" / "cog.json"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="4 s simulated, one repeat")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args()
    from devrobot.bench.cog import format_cog_bench, run_cog_bench

    result = run_cog_bench(quick=args.quick)
    result["command"] = "python benchmarks/bench_cog.py" + (" --quick" if args.quick else "")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2, sort_keys=True) + "\n")
    print(format_cog_bench(result))
    print(f"-> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
