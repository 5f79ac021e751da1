"""Throughput of the yarpdatadumper reader (`devrobot.io.yarpdump.parse_data_log`) on one core.

`run_parse_bench()` generates data.log text in memory and times `parse_data_log` on it, pinned
to one CPU (every thread of the process, restored after; `devrobot.bench.sim.pinned_to_cpu`):

- `skin` (the headline figure, `mb_per_s`): `n_lines` messages of `width` taxels, integers
  0..255 with ~90 % zeros, shortest-repr style (``12.0``), ``<seq> <tx> <payload>`` lines as a
  skin port dump. 20,000 x 384 taxels is ~32 MB.
- `joints`: about the same number of bytes as arm ``state:o`` messages, 16 full-precision
  floats per line (``-12.345678901234567``), the float-heavy case.

MB are 10**6 bytes of data.log text (the bytes object given to the parser, decoding included);
each figure is the fastest of `repeat` parses (all are reported). Every parse is checked (all
lines accepted, right shape) so a broken parser cannot post a good figure. The target is
>= 50 MB/s for every case; it is reported (`met`), never asserted here.
"""

from __future__ import annotations

import gc
import os
import time
from typing import Any

import numpy as np

from devrobot.bench.sim import machine_info, pinned_to_cpu

TARGET_MB_PER_S = 50.0
JOINT_WIDTH = 16


def make_skin_log(n_lines: int = 20000, width: int = 384, seed: int = 0) -> bytes:
    """A skin port's data.log: ``n_lines`` messages of ``width`` taxels 0..255, ~90 % zeros."""
    from devrobot.io.dump_writer import format_floats

    rng = np.random.default_rng(seed)
    active = rng.random((n_lines, width)) < 0.1
    values = np.where(active, rng.integers(1, 256, size=(n_lines, width)), 0).astype(np.float64)
    stamps = 1000.0 + 0.01 * np.arange(n_lines)
    lines = [f"{i} {stamps[i]:.6f} {format_floats(values[i], 'repr')}\n" for i in range(n_lines)]
    return "".join(lines).encode("ascii")


def make_joint_log(n_lines: int = 100000, width: int = JOINT_WIDTH, seed: int = 0) -> bytes:
    """An arm ``state:o`` data.log: ``width`` full-precision joint angles (deg) per message."""
    from devrobot.io.dump_writer import format_floats

    rng = np.random.default_rng(seed)
    values = rng.uniform(-90.0, 90.0, size=(n_lines, width))
    stamps = 1000.0 + 0.01 * np.arange(n_lines)
    lines = [f"{i} {stamps[i]:.6f} {format_floats(values[i], 'repr')}\n" for i in range(n_lines)]
    return "".join(lines).encode("ascii")


def _time_parse(blob: bytes, n_lines: int, width: int, repeat: int) -> dict[str, Any]:
    """Parse ``blob`` ``repeat`` times; the fastest run gives the figure."""
    from devrobot.io.dump_reader import parse_data_log

    runs: list[float] = []
    for _ in range(repeat):
        gc.collect()
        t0 = time.perf_counter()
        parsed = parse_data_log(blob, stamp="tx", source="bench")
        runs.append(time.perf_counter() - t0)
        if parsed.values.shape != (n_lines, width) or not parsed.problems.ok:
            raise RuntimeError(
                f"parse check failed: shape {parsed.values.shape}, expected {(n_lines, width)}; "
                f"{parsed.problems.summary()}"
            )
    best = min(runs)
    mb = len(blob) / 1e6
    return {
        "n_lines": n_lines,
        "width": width,
        "megabytes": mb,
        "seconds": best,
        "seconds_runs": runs,
        "mb_per_s": mb / best,
        "mb_per_s_runs": [mb / t for t in runs],
        "lines_per_s": n_lines / best,
        "checked": True,
    }


def run_parse_bench(
    n_lines: int = 20000, width: int = 384, repeat: int = 3, *, cpu: int | None = 0
) -> dict:
    """Measure the reader's MB/s on one core; a JSON-ready dict (see the module doc).

    ``n_lines`` x ``width`` sizes the skin log; the joint log gets about as many bytes.
    ``cpu``: the core to pin to (None: do not pin); the affinity is restored afterwards.
    """
    for key, value in (("n_lines", n_lines), ("width", width), ("repeat", repeat)):
        if int(value) <= 0:
            raise ValueError(f"{key} must be > 0, got {value}")
    started = time.perf_counter()
    skin_blob = make_skin_log(n_lines, width)
    # Same order of bytes: a joint line is about a fifth of a 384-taxel skin line.
    joint_lines = max(1, round(len(skin_blob) / 330))
    joint_blob = make_joint_log(joint_lines)
    with pinned_to_cpu(cpu) as pin:
        load = os.getloadavg() if hasattr(os, "getloadavg") else None
        skin = _time_parse(skin_blob, n_lines, width, repeat)
        joints = _time_parse(joint_blob, joint_lines, JOINT_WIDTH, repeat)
    cases = {"skin": skin, "joints": joints}
    met = {name: case["mb_per_s"] >= TARGET_MB_PER_S for name, case in cases.items()}
    return {
        "mb_per_s": skin["mb_per_s"],
        "target_mb_per_s": TARGET_MB_PER_S,
        "met": all(met.values()),
        "met_by_case": met,
        "cases": cases,
        "sizes": {"n_lines": n_lines, "width": width, "repeat": repeat},
        "machine": {
            **machine_info(),
            **pin,
            "one_core": pin["pinned_cpu"] is not None,
            "load_average_at_start": list(load) if load else None,
        },
        "bench_wall_s": time.perf_counter() - started,
    }


def format_parse_bench(result: dict) -> str:
    """A readable table: case, size, MB/s (best and all runs), target, met; then the machine."""
    target = result["target_mb_per_s"]
    rows = []
    for name, case in result["cases"].items():
        what = f"{name} ({case['n_lines']:,} lines x {case['width']} values)"
        runs = " / ".join(f"{v:.1f}" for v in case["mb_per_s_runs"])
        ok = "yes" if result["met_by_case"][name] else "NO"
        rows.append((what, f"{case['megabytes']:.1f}", f"{case['mb_per_s']:.1f}", runs, ok))
    w = max(len(r[0]) for r in rows)
    lines = [
        f"{'data.log parse':<{w}}  {'MB':>6}  {'MB/s':>7}  target  met  runs (MB/s)",
        "-" * (w + 48),
    ]
    lines += [f"{a:<{w}}  {b:>6}  {c:>7}  >= {target:g}  {e:<3}  {d}" for a, b, c, d, e in rows]
    m = result["machine"]
    pin = f"pinned to CPU {m['pinned_cpu']}" if m.get("one_core") else "NOT pinned"
    note = f" ({m['note']})" if m.get("note") else ""
    load = m.get("load_average_at_start")
    machine = (
        f"{m.get('cpu_model', '?')}, {pin}{note}; Python {m.get('python', '?')}, "
        f"numpy {m.get('numpy', '?')}"
    )
    if load:
        machine += f"; load average {load[0]:.2f}"
    lines += ["", machine]
    lines.append(f"target >= {target:g} MB/s on one core: {'met' if result['met'] else 'NOT met'}")
    return "\n".join(lines)
