"""ECS recording speed (GTac hand, seed 003) against the bare scene, and live CNN inference.

Run: ``python benchmarks/bench_ecs_record.py [--quick] [--out PATH]``

`devrobot.bench.ecs.run_ecs_bench` (also ``devrobot bench ecs --json``), pinned to one core:
one `EcsSession` as ``devrobot ecs record`` records it (rest, eq. 6 grasp, settle, the 9
stimuli; 285 skin counts + 6 motors dumped at 150 Hz, ground truth, snapshots, checkpoints),
the same driver without the recording, and the peer: the same scene with the bar grasped,
stepped with no skin model. ``record_rtf`` = simulated s / CPU s of the recording;
``inference_ms`` = the numpy CNN's single-frame median. Target: record_rtf >= 3.
Results go to ``benchmarks/results/ecs_record.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
DEFAULT_OUT = ROOT / "benchmarks" / "results" / "ecs_record.json"


def main(argv: list[str] | None = None) -> int:
    from devrobot.bench.ecs import format_ecs_bench, run_ecs_bench

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one short run (smoke test)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="result JSON")
    args = parser.parse_args(argv)
    result = run_ecs_bench(quick=args.quick)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2, sort_keys=True) + "\n")
    print(format_ecs_bench(result))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
