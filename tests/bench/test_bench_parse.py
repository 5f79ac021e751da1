"""Smoke test of the parse benchmark: tiny sizes, every key present, numbers finite and
positive, affinity restored, the table names both cases. Timing targets are never asserted."""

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
    format_parse_bench,
    make_joint_log,
    make_skin_log,
    run_parse_bench,
)
from devrobot.io.dump_reader import parse_data_log

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def result():
    before = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None
    out = run_parse_bench(n_lines=200, width=24, repeat=2)
    if before is not None:
        assert os.sched_getaffinity(0) == before, "run_parse_bench must restore the CPU affinity"
    return out


def positive(value) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value) and value > 0


def test_keys_and_numbers(result):
    for key in ("mb_per_s", "target_mb_per_s", "met", "met_by_case", "cases", "machine", "sizes"):
        assert key in result
    assert result["target_mb_per_s"] == TARGET_MB_PER_S == 50.0
    assert set(result["cases"]) == {"skin", "joints"}
    skin = result["cases"]["skin"]
    assert skin["n_lines"] == 200 and skin["width"] == 24 and skin["checked"]
    assert result["mb_per_s"] == skin["mb_per_s"]
    for case in result["cases"].values():
        for key in ("megabytes", "seconds", "mb_per_s", "lines_per_s"):
            assert positive(case[key]), (key, case[key])
        assert len(case["seconds_runs"]) == len(case["mb_per_s_runs"]) == 2
        assert case["seconds"] == min(case["seconds_runs"])
    assert isinstance(result["met"], bool)
    assert result["met"] == all(result["met_by_case"].values())
    m = result["machine"]
    for key in ("cpu_model", "python", "numpy", "one_core", "pinned_cpu"):
        assert key in m
    if hasattr(os, "sched_setaffinity"):
        assert m["one_core"] and m["pinned_cpu"] in os.sched_getaffinity(0)
    json.dumps(result)


def test_table_names_cases_and_target(result):
    table = format_parse_bench(result)
    assert "skin (200 lines x 24 values)" in table
    assert "joints (" in table and ">= 50" in table and "pinned to CPU" in table


def test_generated_logs_parse_cleanly():
    for blob, shape in ((make_skin_log(30, 8), (30, 8)), (make_joint_log(30), (30, 16))):
        d = parse_data_log(blob, stamp="tx")
        assert d.problems.ok and d.values.shape == shape


def test_arguments_are_checked():
    with pytest.raises(ValueError, match="repeat"):
        run_parse_bench(n_lines=10, width=4, repeat=0)


def test_wrapper_script_runs():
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
        ],  # fmt: skip
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    )
    out = json.loads(proc.stdout)
    assert out["cases"]["skin"]["n_lines"] == 50 and positive(out["mb_per_s"])
