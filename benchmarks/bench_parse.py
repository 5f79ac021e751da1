"""Throughput of ``parse_data_log`` on one core, side by side with pandas' C engine.

Run: ``python benchmarks/bench_parse.py [--json] [--lines N] [--width W] [--repeat R]
[--real-log PATH | --no-real] [--out FILE]``. A thin wrapper: the measurement is
`devrobot.bench.parse.run_parse_bench` (the same figures as ``devrobot bench parse``); the
table is `format_parse_bench`. Targets: ours / pandas >= 0.9 on every case, >= 50 MB/s.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

# The checkout this script lives in is what gets measured (not another installed copy).
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from devrobot.bench.parse import format_parse_bench, run_parse_bench  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--lines", type=int, default=20000, help="skin log messages")
    parser.add_argument("--width", type=int, default=384, help="taxels per skin message")
    parser.add_argument("--repeat", type=int, default=5, help="parses per case (best counts)")
    parser.add_argument("--cpu", type=int, default=0, help="core to pin to (-1: do not pin)")
    real = parser.add_mutually_exclusive_group()
    real.add_argument("--real-log", help="data.log for the real_skin case (default: record one)")
    real.add_argument("--no-real", action="store_true", help="leave the real_skin case out")
    parser.add_argument("--out", help="also write the JSON result to this file")
    args = parser.parse_args(argv)
    result = run_parse_bench(
        args.lines,
        args.width,
        args.repeat,
        cpu=None if args.cpu < 0 else args.cpu,
        real_log=False if args.no_real else (args.real_log or True),
    )
    text = json.dumps(result, indent=2, sort_keys=True)
    if args.out:
        Path(args.out).write_text(text + "\n")
    print(text if args.json else format_parse_bench(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
