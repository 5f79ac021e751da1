"""Throughput of ``parse_data_log`` on one core; target >= 50 MB/s of data.log text.

Run: ``python benchmarks/bench_parse.py [--json] [--lines N] [--width W] [--repeat R]``.
A thin wrapper: the measurement is `devrobot.bench.parse.run_parse_bench` (the same figure
as ``devrobot bench parse``); the table is `format_parse_bench`.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

try:
    from devrobot.bench.parse import format_parse_bench, run_parse_bench
except ImportError:  # run from a checkout without installing the package
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from devrobot.bench.parse import format_parse_bench, run_parse_bench


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--lines", type=int, default=20000, help="skin log messages")
    parser.add_argument("--width", type=int, default=384, help="taxels per skin message")
    parser.add_argument("--repeat", type=int, default=3, help="parses per case (best counts)")
    parser.add_argument("--cpu", type=int, default=0, help="core to pin to (-1: do not pin)")
    args = parser.parse_args(argv)
    result = run_parse_bench(
        args.lines, args.width, args.repeat, cpu=None if args.cpu < 0 else args.cpu
    )
    print(json.dumps(result, indent=2, sort_keys=True) if args.json else format_parse_bench(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
