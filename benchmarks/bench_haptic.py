"""One haptic exploration of the Lucs hand on one core, side by side with its peer.

Run: ``python benchmarks/bench_haptic.py [--quick] [--cpu N]``
(or ``python -m devrobot.cli bench haptic [--json] [--quick]``).

`devrobot.bench.haptic.run_haptic_bench`, pinned to one core: one exploration of block-1 (9
grasps) recorded as `devrobot haptic explore` records it, the same exploration without the
recording (the driver alone), and the peer: the same scene stepped bare for as many physics
steps. RTF of each (wall and CPU time), the physics share of the time; written to
``benchmarks/results/haptic.json`` with the machine's load average.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "benchmarks" / "results" / "haptic.json"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="3 grasps, one run")
    parser.add_argument("--cpu", type=int, default=0, help="core to pin to (default 0)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    from devrobot.bench.haptic import format_haptic_bench, run_haptic_bench

    result = run_haptic_bench(quick=args.quick, cpu=args.cpu)
    result["load_average"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    result["command"] = "python benchmarks/bench_haptic.py" + (" --quick" if args.quick else "")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2, sort_keys=True) + "\n")
    print(format_haptic_bench(result))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
