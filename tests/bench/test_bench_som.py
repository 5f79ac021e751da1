"""Smoke test of the SOM benchmark: tiny sizes, every key present, ours agrees with minisom,
somoclu side by side when its interpreter is there, missing peers fall back to the recorded
figures without failing. Timing targets are never asserted here."""

from __future__ import annotations

import importlib.util
import json
import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest

import devrobot.bench.som as som_bench
from devrobot.bench.som import format_som_bench, quantization_error, run_som_bench

ROOT = Path(__file__).resolve().parents[2]
TINY = {"n_samples": 200, "online_epochs": 2, "batch_epochs": 3, "repeats": 1, "mrf_samples": 300,
        "mrf_epochs": 2}  # fmt: skip


@pytest.fixture(scope="module")
def result():
    before = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None
    out = run_som_bench(**TINY)
    if before is not None:
        assert os.sched_getaffinity(0) == before, "run_som_bench must restore the CPU affinity"
    return out


@pytest.fixture
def no_peers(monkeypatch):
    """minisom fails to import, and no interpreter with somoclu is found."""
    monkeypatch.setitem(sys.modules, "minisom", None)  # `import minisom` raises ImportError
    monkeypatch.setattr(som_bench, "_somoclu_candidates", lambda explicit: [])


def positive(value) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value) and value > 0


def test_keys_and_numbers(result):
    for key in ("online", "batch", "met", "sizes", "machine"):
        assert key in result
    online, batch = result["online"], result["batch"]
    assert online["updates"] == TINY["n_samples"] * TINY["online_epochs"]
    assert batch["epochs"] == TINY["batch_epochs"]
    for key in ("ours_s", "minisom_s", "speedup", "ours_us_per_update", "qe_ours"):
        assert positive(online[key]), (key, online[key])
    for key in ("ours_s", "somoclu_s", "speedup", "qe_ours", "qe_initial"):
        assert positive(batch[key]), (key, batch[key])
    assert online["speedup"] == pytest.approx(online["minisom_s"] / online["ours_s"])
    assert batch["speedup"] == pytest.approx(batch["somoclu_s"] / batch["ours_s"])
    assert online["target_speedup"] == 20.0 and batch["target_speedup"] == 10.0
    assert isinstance(batch["somoclu_measured"], bool)
    assert isinstance(online["minisom_measured"], bool)
    for part in (online, batch):
        assert isinstance(part["met"], bool)
        assert len(part["ours_runs_s"]) == TINY["repeats"]
    assert result["met"] == (online["met"] and batch["met"])
    assert batch["radius"][0] == 6.0 and 1.0 < batch["radius"][1] < 6.0
    m = result["machine"]
    for key in ("cpu_model", "python", "numpy", "one_core", "pinned_cpu", "blas_threads"):
        assert key in m
    if hasattr(os, "sched_setaffinity"):
        assert m["one_core"] and m["pinned_cpu"] in m["cpus_before"]
    json.dumps(result, allow_nan=False)  # JSON-ready


def test_online_agrees_with_minisom(result):
    pytest.importorskip("minisom")
    online = result["online"]
    assert online["minisom_measured"] and online["minisom_source"] == "measured"
    assert online["max_abs_diff"] <= 1e-10
    assert online["same_result"] is True
    assert online["qe_minisom"] == pytest.approx(online["qe_ours"], abs=1e-9)


def test_somoclu_side_by_side(result):
    batch = result["batch"]
    if not batch["somoclu_measured"]:
        pytest.skip(f"somoclu not available: {batch['why_not_measured']}")
    assert batch["somoclu_source"] == "measured"
    assert positive(batch["qe_somoclu"]) and batch["same_quality"] is True
    assert batch["qe_somoclu"] == pytest.approx(batch["qe_ours"], rel=0.01)
    # 3 epochs: the same batch rule from the same codebook, float32 vs float64
    assert batch["max_abs_diff"] < 0.05
    assert batch["somoclu"]["omp_num_threads"] == "1"
    assert batch["somoclu"]["versions"]["somoclu"] == "1.7.6"
    assert result["machine"]["somoclu"] == "1.7.6"


def test_format_names_targets_and_verdicts(result):
    text = format_som_bench(result)
    for word in ("online", "batch", "minisom", "somoclu", ">= 20 x", ">= 10 x", "QE", "pinned"):
        assert word in text, word
    assert text.count("PASS") + text.count("MISS") == 3
    assert "reference loop" in text and "<= 10 s" in text


def test_missing_peers_use_recorded_figures(no_peers):
    out = run_som_bench(**TINY)
    online, batch = out["online"], out["batch"]
    assert online["minisom_measured"] is False and batch["somoclu_measured"] is False
    assert online["minisom_source"].startswith("recorded, not measured")
    assert batch["somoclu_source"].startswith("recorded, not measured")
    assert "minisom" in online["why_not_measured"] and "somoclu" in batch["why_not_measured"]
    # 54 us per update; 1.8 s for 5000 samples x 100 epochs, scaled to the size run
    assert online["minisom_s"] == pytest.approx(54e-6 * online["updates"])
    assert batch["somoclu_s"] == pytest.approx(1.8 * (200 * 3) / (5000 * 100))
    assert online["same_result"] is None and batch["qe_somoclu"] is None
    assert positive(online["speedup"]) and positive(batch["speedup"])
    text = format_som_bench(out)
    assert text.count("recorded, not measured") == 2
    json.dumps(out, allow_nan=False)


def test_peer_false_and_broken_interpreters(tmp_path):
    out = run_som_bench(peer=False, **TINY)
    assert not out["online"]["minisom_measured"] and not out["batch"]["somoclu_measured"]
    assert "peer=False" in out["batch"]["why_not_measured"]
    # an interpreter path that does not exist
    data = np.random.default_rng(0).random((20, 16))
    initial = data[np.arange(108) % 20]
    got, why = som_bench.run_somoclu(tmp_path / "nope", data, initial, 2, 6.0, 3.5, 1, None)
    assert got is None and "no interpreter" in why
    if importlib.util.find_spec("somoclu") is None:
        # this interpreter exists but has no somoclu: the child fails, the reason comes back
        got, why = som_bench.run_somoclu(Path(sys.executable), data, initial, 2, 6.0, 3.5, 1,
                                         None)  # fmt: skip
        assert got is None and "exit status" in why and "somoclu" in why


def test_quantization_error_matches_brute_force():
    rng = np.random.default_rng(3)
    data, codebook = rng.random((50, 4)), rng.random((7, 4))
    brute = np.mean([min(np.linalg.norm(x - w) for w in codebook) for x in data])
    assert quantization_error(data, codebook, chunk=16) == pytest.approx(brute, rel=1e-12)


def test_script_writes_json(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("bench_som", ROOT / "benchmarks/bench_som.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = tmp_path / "som.json"
    assert module.main(["--quick", "--no-peer", "--json", "--out", str(out)]) == 0
    written = json.loads(out.read_text())
    assert written["sizes"]["quick"] is True and written["sizes"]["n_samples"] == 1000
    assert written["mrf"]["updates"] == 5000 * 2 and written["mrf"]["same_result"] is True
    assert json.loads(capsys.readouterr().out)["online"]["updates"] == 10000


def test_mrf_compiled_against_the_reference_loop(result):
    mrf = result["mrf"]
    assert mrf["n_features"] == 400 and mrf["grid"] == [8, 8] and mrf["topology"] == "hexagonal"
    assert mrf["updates"] == 300 * 2 and mrf["reference_updates"] == 300
    assert mrf["same_result"] is True and mrf["max_abs_diff"] == 0.0  # bit for bit
    for key in ("ours_s", "reference_s", "ours_same_s", "speedup", "reference_full_s"):
        assert positive(mrf[key]), key
    assert mrf["reference_full_s"] == pytest.approx(mrf["reference_us_per_update"] * 600e-6)
    assert mrf["speedup"] == pytest.approx(
        mrf["reference_us_per_update"] / mrf["ours_same_us_per_update"]
    )
    assert mrf["target_s"] == 10.0 and mrf["met"] == (mrf["ours_s"] <= 10.0)
    assert result["met"] == (result["online"]["met"] and result["batch"]["met"] and mrf["met"])


def test_skin_problem_is_the_described_workload():
    problem = som_bench.make_skin_problem(500, seed=1)
    X = problem["X"]
    assert X.shape == (500, 400) and np.all(np.diff(X.indptr) == 9) and np.all(X.data == 1.0)
    rows, cols = np.divmod(X.indices.reshape(500, 9), 20)
    assert np.all(rows.max(1) - rows.min(1) == 2) and np.all(cols.max(1) - cols.min(1) == 2)
    assert sorted(np.concatenate(list(problem["regions"].values())).tolist()) == list(range(400))
    adjacency = problem["adjacency"]
    assert adjacency.sum(axis=1).max() == 8 and adjacency[0].sum() == 3  # a corner taxel
