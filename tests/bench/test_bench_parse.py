"""Smoke test of the parse benchmark: tiny sizes, every key present, numbers finite and
positive, affinity restored, the table names every case and the peer. Timing targets are never
asserted."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from devrobot.bench.parse import (
    TARGET_MB_PER_S,
    TARGET_RATIO,
    format_parse_bench,
    make_joint_log,
    make_skin_log,
    run_parse_bench,
)
from devrobot.io.dump_reader import parse_data_log

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    real = tmp_path_factory.mktemp("real") / "data.log"
    real.write_bytes(make_skin_log(150, 40, seed=3))
    before = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None
    out = run_parse_bench(n_lines=200, width=24, repeat=2, real_log=real)
    if before is not None:
        assert os.sched_getaffinity(0) == before, "run_parse_bench must restore the CPU affinity"
    return out


def positive(value) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value) and value > 0


def test_keys_and_numbers(result):
    keys = ("mb_per_s", "ratio", "target_mb_per_s", "target_ratio", "met", "met_ratio",
            "met_by_case", "met_ratio_by_case", "cases", "machine", "sizes", "peer")  # fmt: skip
    for key in keys:
        assert key in result
    assert result["target_mb_per_s"] == TARGET_MB_PER_S == 50.0
    assert result["target_ratio"] == TARGET_RATIO == 0.9
    assert set(result["cases"]) == {"skin", "joints", "real_skin"}
    skin = result["cases"]["skin"]
    assert skin["n_lines"] == 200 and skin["width"] == 24 and skin["checked"]
    assert result["cases"]["real_skin"]["n_lines"] == 150
    assert result["mb_per_s"] == skin["mb_per_s"] and result["ratio"] == skin["ratio"]
    for case in result["cases"].values():
        for key in ("megabytes", "seconds", "mb_per_s", "lines_per_s", "pandas_mb_per_s",
                    "pandas_seconds", "ratio", "ratio_wall", "cpu_seconds", "careful_mb_per_s",
                    "speedup_vs_careful"):  # fmt: skip
            assert positive(case[key]), (key, case[key])
        assert len(case["seconds_runs"]) == len(case["pandas_seconds_runs"]) == 2
        assert case["seconds"] == min(case["seconds_runs"])
        assert math.isclose(case["ratio_wall"], case["mb_per_s"] / case["pandas_mb_per_s"])
        assert math.isclose(case["ratio"], case["pandas_cpu_seconds"] / case["cpu_seconds"])
        assert case["engine"] in ("c", "careful")
    assert result["met"] == all(result["met_by_case"].values())
    assert result["met_ratio"] == all(result["met_ratio_by_case"].values())
    m = result["machine"]
    for key in ("cpu_model", "python", "numpy", "pandas", "one_core", "pinned_cpu"):
        assert key in m
    if hasattr(os, "sched_setaffinity"):
        assert m["one_core"] and m["pinned_cpu"] in os.sched_getaffinity(0)
    json.dumps(result)


def test_table_names_cases_peer_and_targets(result):
    table = format_parse_bench(result)
    assert "skin (200 lines x 24 values)" in table and "real_skin (150 lines" in table
    assert "joints (" in table and ">= 50" in table and ">= 0.9" in table
    assert "pinned to CPU" in table and "pandas.read_csv" in table


def test_generated_logs_parse_cleanly():
    for blob, shape in ((make_skin_log(30, 8), (30, 8)), (make_joint_log(30), (30, 16))):
        for engine in ("c", "careful"):
            d = parse_data_log(blob, stamp="tx", engine=engine)
            assert d.problems.ok and d.values.shape == shape


def test_arguments_are_checked():
    with pytest.raises(ValueError, match="repeat"):
        run_parse_bench(n_lines=10, width=4, repeat=0, real_log=None)


def test_wrapper_script_runs(tmp_path):
    out = tmp_path / "parse.json"
    proc = subprocess.run(
        [
            sys.executable,
            str(ROOT / "benchmarks" / "bench_parse.py"),
            "--json",
            "--lines",
            "50",
            "--width",
            "8",
            "--repeat",
            "1",
            "--no-real",
            "--out",
            str(out),
        ],  # fmt: skip
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    )
    printed = json.loads(proc.stdout)
    assert printed["cases"]["skin"]["n_lines"] == 50 and positive(printed["mb_per_s"])
    assert "real_skin" not in printed["cases"] and json.loads(out.read_text()) == printed
