"""Throughput of ``parse_data_log`` on a skin-like ``data.log``; target >= 50 MB/s on one core.

Run: ``python benchmarks/bench_parse.py``.
"""

from __future__ import annotations

import gc
import json
import sys
import time
from pathlib import Path

import numpy as np


def _import_parser() -> tuple:
    """Return ``(format_floats, parse_data_log)``, importing from the checkout if needed."""
    try:
        from devrobot.io.yarpdump import format_floats, parse_data_log
    except ImportError:  # run from a checkout without installing the package
        sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
        from devrobot.io.yarpdump import format_floats, parse_data_log
    return format_floats, parse_data_log


def make_skin_log(n_lines: int = 20000, width: int = 384, seed: int = 0) -> bytes:
    """A data.log of ``n_lines`` messages of ``width`` taxels 0..255, ~90 % zeros, repr style."""
    format_floats, _ = _import_parser()
    rng = np.random.default_rng(seed)
    active = rng.random((n_lines, width)) < 0.1
    values = np.where(active, rng.integers(1, 256, size=(n_lines, width)), 0).astype(np.float64)
    stamps = 1000.0 + 0.01 * np.arange(n_lines)
    lines = [f"{i} {stamps[i]:.6f} {format_floats(values[i], 'repr')}\n" for i in range(n_lines)]
    return "".join(lines).encode("ascii")


def bench_parse(n_lines: int = 20000, width: int = 384, repeat: int = 3) -> dict:
    """Parse a generated skin log ``repeat`` times; returns size (MB), best time (s) and MB/s."""
    _, parse_data_log = _import_parser()
    blob = make_skin_log(n_lines, width)
    best = float("inf")
    parsed = None
    for _ in range(repeat):
        gc.collect()
        t0 = time.perf_counter()
        parsed = parse_data_log(blob, stamp="tx", source="bench")
        best = min(best, time.perf_counter() - t0)
    assert parsed is not None and parsed.values.shape == (n_lines, width)
    assert parsed.problems.ok
    mb = len(blob) / 1e6
    return {
        "n_lines": n_lines,
        "width": width,
        "megabytes": round(mb, 3),
        "seconds": round(best, 4),
        "mb_per_s": round(mb / best, 1),
    }


if __name__ == "__main__":
    print(json.dumps(bench_parse(), indent=2))
