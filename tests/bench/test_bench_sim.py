"""Smoke test of the simulator benchmark: tiny sizes, every key present, numbers finite and
positive, the table names every figure. Timing targets are never asserted here."""

from __future__ import annotations

import json
import math
import os

import pytest

from devrobot.bench.sim import format_bench, run_sim_bench

pytestmark = pytest.mark.physics


@pytest.fixture(scope="module")
def result():
    before = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None
    # the quick sizes (one run, short CLI babbles) shrunk further: a smoke test, not a measurement
    out = run_sim_bench(
        quick=True, sim_seconds=2.0, samples=50, skin_reads=50, cli_samples=(200, 600)
    )
    if before is not None:
        assert os.sched_getaffinity(0) == before, "run_sim_bench must restore the CPU affinity"
    return out


def positive(value) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value) and value > 0


def test_keys_and_numbers(result):
    for key in ("dynamic", "kinematic", "skin", "profile", "machine", "targets", "met"):
        assert key in result
    d, k, s = result["dynamic"], result["kinematic"], result["skin"]
    for value in (d["rtf"], d["steps_per_s"], d["sim_seconds"], k["configs_per_s"],
                  s["read_us_no_contact"], s["read_us_contacts"]):  # fmt: skip
        assert positive(value), value
    assert d["sim_seconds"] == pytest.approx(2.0, abs=0.02)
    assert isinstance(d["blowups"], int) and d["blowups"] >= 0
    assert k["samples"] == 50
    assert s["contact_points"] >= 1  # the contact pose really touches
    assert set(result["met"]) == set(result["targets"])
    assert all(isinstance(v, bool) for v in result["met"].values())
    json.dumps(result, allow_nan=False)  # JSON-ready


def test_profile_fractions(result):
    prof = result["profile"]
    fractions = prof["fractions"]
    for name in ("step_simulation", "skin_readout", "contact_queries", "ground_truth",
                 "dump_writing", "other"):  # fmt: skip
        assert name in fractions
    assert all(0.0 <= f <= 1.0 for f in fractions.values())
    assert fractions["step_simulation"] > 0
    assert sum(fractions.values()) == pytest.approx(1.0, abs=0.01)
    assert result["kinematic"]["profile"]["collision_checks_per_sample"] >= 1


def test_machine_records_the_core(result):
    m = result["machine"]
    for key in ("cpu_model", "python", "pybullet", "numpy", "one_core", "pinned_cpu"):
        assert key in m
    if hasattr(os, "sched_setaffinity"):
        assert m["one_core"] and m["pinned_cpu"] in m["cpus_before"]


def test_format_bench_names_every_figure(result):
    text = format_bench(result)
    for word in ("RTF", "steps/s", "configs/s", "skin read, no contact", "contact points",
                 "profile", "step_simulation", "pinned to CPU"):  # fmt: skip
        assert word in text, word
