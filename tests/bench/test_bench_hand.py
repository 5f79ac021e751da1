"""Smoke test of the tendon hand benchmark: tiny sizes, every key present, numbers finite and
positive, the shares add up, the same seed gives the same readings, the CLI prints JSON.
Timing targets are never asserted here."""

from __future__ import annotations

import json
import math
import os

import pytest

from devrobot.bench.hand import PROFILE_CATEGORIES, TARGET_RTF, format_hand_bench, run_hand_bench

pytestmark = pytest.mark.physics


@pytest.fixture(scope="module")
def result():
    before = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None
    out = run_hand_bench(sim_seconds=0.8, repeats=2)
    if before is not None:
        assert os.sched_getaffinity(0) == before, "run_hand_bench must restore the CPU affinity"
    return out


def positive(value) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value) and value > 0


def test_keys_and_numbers(result):
    for key in ("rtf", "rtf_cpu", "rtf_position", "rtf_position_cpu", "ratio", "ratio_cpu",
                "us_per_physics_step"):  # fmt: skip
        assert positive(result[key]), key
    assert result["target_rtf"] == TARGET_RTF == 20.0
    assert result["met"] == (result["rtf"] >= 20.0)
    assert math.isclose(result["ratio"], result["rtf"] / result["rtf_position"], rel_tol=1e-5)
    for mode in ("tendon", "position"):
        run = result[mode]
        assert run["mode"] == mode and run["physics_steps"] == 240 and run["control_steps"] == 10
        assert len(run["rtf_runs"]) == 2 and run["same_readings_every_run"]
        assert run["object_on_hand_at_end"] and run["healthy_at_end"]
        assert run["mean_palm_counts"] > 50  # the ball presses the palm pad
    assert result["tendon"]["readings_sha256"] != result["position"]["readings_sha256"]
    shares = result["shares"]
    assert set(shares) == {*PROFILE_CATEGORIES, "other"}
    assert math.isclose(sum(shares.values()), 1.0, abs_tol=2e-3)
    assert all(shares[c] > 0 for c in PROFILE_CATEGORIES)
    per_step = result["profile"]["us_per_physics_step"]
    assert all(positive(per_step[c]) for c in (*PROFILE_CATEGORIES, "total"))
    m = result["machine"]
    if hasattr(os, "sched_setaffinity"):
        assert m["one_core"] and m["pinned_cpu"] in os.sched_getaffinity(0)
    json.dumps(result)


def test_table_names_both_and_the_target(result):
    table = format_hand_bench(result)
    assert "tendon model (13 tendons)" in table and "POSITION_CONTROL" in table
    assert "ratio tendon / position" in table and "target >= 20" in table
    for name in PROFILE_CATEGORIES:
        assert name in table


def test_bad_sizes_are_refused():
    with pytest.raises(ValueError, match="sim_seconds must be > 0"):
        run_hand_bench(sim_seconds=0.0)


def test_cli_prints_json(capsys, monkeypatch):
    import devrobot.bench.hand as bench
    from devrobot.cli import main

    monkeypatch.setitem(bench.QUICK, "sim_seconds", 0.4)
    assert main(["bench", "hand", "--quick", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert positive(out["rtf"]) and positive(out["ratio"]) and out["sizes"]["quick"]
