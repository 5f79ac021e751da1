"""Throughput of the yarpdatadumper reader (`devrobot.io.dump_reader.parse_data_log`) on one
core, side by side with pandas' C CSV engine on the same bytes.

`run_parse_bench()` times, pinned to one CPU (every thread of the process, restored after;
`devrobot.bench.sim.pinned_to_cpu`), on each case:

- ours: ``parse_data_log(blob, stamp="tx")`` (the C route: pandas for the clean lines, every
  problem counted; checked: all lines accepted, right shape);
- the peer: ``pandas.read_csv(io.BytesIO(blob), sep=" ", header=None, engine="c")`` (the
  DataFrame only, no problem report), and for context ``pyarrow.csv.read_csv`` (space
  delimiter, one thread), the other C parser among our dependencies, and our careful path
  alone (``engine="careful"``, the reader before the C route: ``speedup_vs_careful``);

interleaved (ours, pandas, pyarrow, careful, ours, ...), each figure the fastest of `repeat`
runs.
``ratio`` is pandas' time / ours measured as the parsing thread's CPU time
(``time.thread_time``): what each needs of the one core, undisturbed by other processes
taking the core away (on a quiet machine it equals the wall-clock ratio, ``ratio_wall``).
1.0 is as fast as pandas; the target is >= 0.9 on every case. MB/s figures are wall clock
(MB / fastest wall time), as in the first version of this bench, whose absolute target
(>= 50 MB/s of ours) is still reported.

Cases (MB are 10**6 bytes of data.log text, the bytes given to each parser):

- `skin` (the headline, `mb_per_s`): `n_lines` generated messages of `width` taxels,
  integers 0..255 with ~90 % zeros, shortest-repr style (``12.0``). 20,000 x 384 is ~32 MB.
- `joints`: about as many bytes of arm ``state:o`` messages, 16 full-precision floats per
  line (``-12.345678901234567``), the float-heavy case.
- `real_skin`: a real recording of ours, ``icubSim_skin_left_forearm_comp/data.log`` of a
  kinematic babbling run (3000 samples, seed 1: ``python -m devrobot.cli babble --mode
  kinematic --samples 3000 --seed 1``; made in a temporary folder unless a file is given),
  ~4.7 MB, mostly zeros with the touches of a real session.
"""

from __future__ import annotations

import gc
import io
import os
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from devrobot.bench.sim import machine_info, pinned_to_cpu

TARGET_MB_PER_S = 50.0
TARGET_RATIO = 0.9
JOINT_WIDTH = 16
REAL_SKIN_PORT_FOLDER = "icubSim_skin_left_forearm_comp"
REAL_SAMPLES = 3000
REAL_SEED = 1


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


def make_real_skin_log(samples: int = REAL_SAMPLES, seed: int = REAL_SEED) -> bytes:
    """The left forearm skin data.log of a kinematic babbling run (made in a temp folder)."""
    from devrobot.config import SessionConfig, replace
    from devrobot.session import BabbleSession

    config = replace(SessionConfig(), mode="kinematic", samples=samples, seed=seed)
    with tempfile.TemporaryDirectory(prefix="devrobot-parse-bench-") as tmp:
        BabbleSession(config, Path(tmp) / "run", progress=False).run()
        return (Path(tmp) / "run" / REAL_SKIN_PORT_FOLDER / "data.log").read_bytes()


def _shape_of(blob: bytes) -> tuple[int, int]:
    """(lines, payload values per line) of a clean generated/recorded log (2 header fields)."""
    first = blob[: blob.index(b"\n")]
    return blob.count(b"\n"), len(first.split()) - 2


def _ours(blob: bytes, n_lines: int, width: int) -> Callable[[], Any]:
    from devrobot.io.dump_reader import parse_data_log

    def run() -> Any:
        parsed = parse_data_log(blob, stamp="tx", source="bench")
        if parsed.values.shape != (n_lines, width) or not parsed.problems.ok:
            raise RuntimeError(
                f"parse check failed: shape {parsed.values.shape}, expected {(n_lines, width)}; "
                f"{parsed.problems.summary()}"
            )
        return parsed

    return run


def _careful(blob: bytes, n_lines: int, width: int) -> Callable[[], Any]:
    from devrobot.io.dump_reader import parse_data_log

    def run() -> Any:
        parsed = parse_data_log(blob, stamp="tx", source="bench", engine="careful")
        if parsed.values.shape != (n_lines, width) or not parsed.problems.ok:
            raise RuntimeError(f"careful parse check failed: {parsed.problems.summary()}")
        return parsed

    return run


def _pandas(blob: bytes, n_lines: int, width: int) -> Callable[[], Any]:
    import pandas as pd

    def run() -> Any:
        frame = pd.read_csv(io.BytesIO(blob), sep=" ", header=None, engine="c")
        if frame.shape != (n_lines, width + 2):
            raise RuntimeError(f"pandas check failed: shape {frame.shape}")
        return frame

    return run


def _pyarrow(blob: bytes, n_lines: int, width: int) -> Callable[[], Any] | None:
    try:
        import pyarrow.csv as pacsv
    except ImportError:
        return None
    read = pacsv.ReadOptions(autogenerate_column_names=True, use_threads=False)
    parse = pacsv.ParseOptions(delimiter=" ")

    def run() -> Any:
        table = pacsv.read_csv(io.BytesIO(blob), read_options=read, parse_options=parse)
        if (table.num_rows, table.num_columns) != (n_lines, width + 2):
            raise RuntimeError(f"pyarrow check failed: shape {table.shape}")
        return table

    return run


def _time_case(blob: bytes, repeat: int) -> dict[str, Any]:
    """Ours, pandas and pyarrow on ``blob``, interleaved ``repeat`` times; fastest counts."""
    n_lines, width = _shape_of(blob)
    runners = {"ours": _ours(blob, n_lines, width), "pandas": _pandas(blob, n_lines, width)}
    arrow = _pyarrow(blob, n_lines, width)
    if arrow is not None:
        runners["pyarrow"] = arrow
    runners["careful"] = _careful(blob, n_lines, width)
    wall: dict[str, list[float]] = {name: [] for name in runners}
    cpu: dict[str, list[float]] = {name: [] for name in runners}
    engine = careful_lines = None
    for _ in range(repeat):
        for name, run in runners.items():
            gc.collect()
            c0, t0 = time.thread_time(), time.perf_counter()
            out = run()
            wall[name].append(time.perf_counter() - t0)
            cpu[name].append(time.thread_time() - c0)
            if name == "ours":
                engine, careful_lines = out.engine, out.careful_lines
            del out
    mb = len(blob) / 1e6
    case: dict[str, Any] = {
        "n_lines": n_lines,
        "width": width,
        "megabytes": mb,
        "engine": engine,
        "careful_lines": careful_lines,
        "checked": True,
    }
    for name in runners:
        best, best_cpu = min(wall[name]), min(cpu[name])
        prefix = "" if name == "ours" else f"{name}_"
        case[f"{prefix}seconds"] = best
        case[f"{prefix}seconds_runs"] = wall[name]
        case[f"{prefix}cpu_seconds"] = best_cpu
        case[f"{prefix}mb_per_s"] = mb / best
        case[f"{prefix}mb_per_s_runs"] = [mb / t for t in wall[name]]
    case["lines_per_s"] = n_lines / case["seconds"]
    case["ratio"] = case["pandas_cpu_seconds"] / case["cpu_seconds"]
    case["ratio_wall"] = case["mb_per_s"] / case["pandas_mb_per_s"]
    if "pyarrow_mb_per_s" in case:
        case["pyarrow_vs_pandas"] = case["pyarrow_mb_per_s"] / case["pandas_mb_per_s"]
    case["speedup_vs_careful"] = case["careful_cpu_seconds"] / case["cpu_seconds"]
    return case


def run_parse_bench(
    n_lines: int = 20000,
    width: int = 384,
    repeat: int = 5,
    *,
    cpu: int | None = 0,
    real_log: str | os.PathLike[str] | bool | None = True,
) -> dict:
    """Measure the reader's MB/s and its ratio to pandas on one core (see the module doc).

    ``n_lines`` x ``width`` sizes the skin log; the joint log gets about as many bytes.
    ``real_log``: a data.log path for the `real_skin` case, True to record one (a kinematic
    babbling run, a few seconds), False/None to leave the case out.
    ``cpu``: the core to pin to (None: do not pin); the affinity is restored afterwards.
    """
    for key, value in (("n_lines", n_lines), ("width", width), ("repeat", repeat)):
        if int(value) <= 0:
            raise ValueError(f"{key} must be > 0, got {value}")
    started = time.perf_counter()
    skin_blob = make_skin_log(n_lines, width)
    # Same order of bytes: a joint line is about a fifth of a 384-taxel skin line.
    joint_lines = max(1, round(len(skin_blob) / 330))
    blobs = {"skin": skin_blob, "joints": make_joint_log(joint_lines)}
    real_source = None
    if real_log is True:
        blobs["real_skin"] = make_real_skin_log()
        real_source = (
            f"kinematic babbling, {REAL_SAMPLES} samples, seed {REAL_SEED}: "
            f"{REAL_SKIN_PORT_FOLDER}/data.log"
        )
    elif real_log:
        blobs["real_skin"] = Path(real_log).read_bytes()
        real_source = str(real_log)
    with pinned_to_cpu(cpu) as pin:
        load = os.getloadavg() if hasattr(os, "getloadavg") else None
        cases = {name: _time_case(blob, repeat) for name, blob in blobs.items()}
    met = {name: case["mb_per_s"] >= TARGET_MB_PER_S for name, case in cases.items()}
    met_ratio = {name: case["ratio"] >= TARGET_RATIO for name, case in cases.items()}
    return {
        "mb_per_s": cases["skin"]["mb_per_s"],
        "ratio": cases["skin"]["ratio"],
        "target_mb_per_s": TARGET_MB_PER_S,
        "target_ratio": TARGET_RATIO,
        "met": all(met.values()),
        "met_by_case": met,
        "met_ratio": all(met_ratio.values()),
        "met_ratio_by_case": met_ratio,
        "cases": cases,
        "peer": 'pandas.read_csv(io.BytesIO(blob), sep=" ", header=None, engine="c")',
        "real_log": real_source,
        "sizes": {"n_lines": n_lines, "width": width, "repeat": repeat},
        "machine": {
            **machine_info(),
            **pin,
            "one_core": pin["pinned_cpu"] is not None,
            "load_average_at_start": list(load) if load else None,
            "pandas": _version("pandas"),
            "pyarrow": _version("pyarrow"),
        },
        "bench_wall_s": time.perf_counter() - started,
    }


def _version(module: str) -> str | None:
    try:
        return __import__(module).__version__
    except ImportError:
        return None


def format_parse_bench(result: dict) -> str:
    """A readable table: case, size, MB/s of ours / pandas / pyarrow / careful, ratio, met."""
    target, target_ratio = result["target_mb_per_s"], result["target_ratio"]
    rows = []
    for name, case in result["cases"].items():
        what = f"{name} ({case['n_lines']:,} lines x {case['width']} values)"
        arrow = f"{case['pyarrow_mb_per_s']:.1f}" if "pyarrow_mb_per_s" in case else "-"
        rows.append(
            (
                what,
                f"{case['megabytes']:.1f}",
                f"{case['mb_per_s']:.1f}",
                f"{case['pandas_mb_per_s']:.1f}",
                arrow,
                f"{case['careful_mb_per_s']:.1f}",
                f"{case['ratio']:.2f} (wall {case['ratio_wall']:.2f})",
                "yes" if result["met_ratio_by_case"][name] else "NO",
            )
        )
    w = max(len(r[0]) for r in rows)
    lines = [
        f"{'data.log parse':<{w}}  {'MB':>6}  {'ours':>7}  {'pandas':>7}  {'pyarrow':>7}  "
        f"{'careful':>7}  ours/pandas (cpu)   >= {target_ratio:g}",
        f"{'':<{w}}  {'':>6}  {'MB/s':>7}  {'MB/s':>7}  {'MB/s':>7}  {'MB/s':>7}",
        "-" * (w + 81),
    ]
    lines += [
        f"{r[0]:<{w}}  {r[1]:>6}  {r[2]:>7}  {r[3]:>7}  {r[4]:>7}  {r[5]:>7}  {r[6]:<18}  {r[7]}"
        for r in rows
    ]
    m = result["machine"]
    pin = f"pinned to CPU {m['pinned_cpu']}" if m.get("one_core") else "NOT pinned"
    note = f" ({m['note']})" if m.get("note") else ""
    load = m.get("load_average_at_start")
    machine = (
        f"{m.get('cpu_model', '?')}, {pin}{note}; Python {m.get('python', '?')}, "
        f"numpy {m.get('numpy', '?')}, pandas {m.get('pandas', '?')}, pyarrow "
        f"{m.get('pyarrow', '?')}"
    )
    if load:
        machine += f"; load average {load[0]:.2f}"
    lines += ["", machine, f"peer: {result['peer']}"]
    if result.get("real_log"):
        lines.append(f"real_skin: {result['real_log']}")
    lines.append(
        f"target ours/pandas >= {target_ratio:g} on every case: "
        f"{'met' if result['met_ratio'] else 'NOT met'}; "
        f">= {target:g} MB/s on one core: {'met' if result['met'] else 'NOT met'}"
    )
    return "\n".join(lines)
