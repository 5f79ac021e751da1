"""The grasp experiment: its config file, the per-trial cache, the numbers it aggregates."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from devrobot.config import ConfigError, EvolutionSettings, GraspExperimentConfig, load_config
from devrobot.pipeline import grasp_experiment as gx
from devrobot.pipeline.grasp import Trial

REPO = Path(__file__).resolve().parents[2]


def test_the_experiment_file_states_the_defaults():
    config = load_config(REPO / "experiments" / "grasp_ligand.toml", GraspExperimentConfig)
    assert config == GraspExperimentConfig()


def test_config_keeps_the_fitness_away_from_the_test_objects_and_seeds():
    with pytest.raises(ConfigError, match="unseen by the fitness"):
        GraspExperimentConfig(heldout_objects=("sphere-60",))
    with pytest.raises(ConfigError, match="fitness_seeds"):
        GraspExperimentConfig(fitness_seeds=(1,))
    with pytest.raises(ConfigError, match="kind"):
        GraspExperimentConfig(kind="selftouch")


def _fake_result(trial: Trial) -> dict:
    return {"object": trial.object_name, "seed": trial.seed, "success": float(trial.seed % 2),
            "hold_force": 1.0 + trial.seed, "records": []}  # fmt: skip


def test_a_stage_runs_only_the_trials_it_has_no_file_for(tmp_path, monkeypatch):
    calls = []

    def fake_map(trials, workers):
        calls.append([(t.object_name, t.seed) for t in trials])
        return [_fake_result(t) for t in trials]

    monkeypatch.setattr(gx, "map_trials", fake_map)
    trials = [Trial(obj, seed) for obj in ("sphere-60", "cylinder-50") for seed in (1, 2)]
    first = gx.run_stage(tmp_path, "after", trials[:2], 2, lambda line: None)
    again = gx.run_stage(tmp_path, "after", trials, 2, lambda line: None)
    assert calls == [[("sphere-60", 1), ("sphere-60", 2)], [("cylinder-50", 1), ("cylinder-50", 2)]]
    assert again[:2] == first and len(again) == 4
    assert (
        json.loads((tmp_path / "trials" / "after" / "cylinder-50-2.json").read_text())["hold_force"]
        == 3.0
    )


def test_metrics_are_over_seeds_of_means_over_objects():
    results = [
        {"object": "a", "seed": 1, "success": 1.0}, {"object": "b", "seed": 1, "success": 0.0},
        {"object": "a", "seed": 2, "success": 1.0}, {"object": "b", "seed": 2, "success": 1.0},
    ]  # fmt: skip
    m = gx._metric(results, "success")
    assert m["values"] == [0.5, 1.0] and m["mean"] == 0.75 and m["std"] == 0.25


def test_fitness_rewards_success_then_force():
    held = [{"success": 1.0, "hold_force": 0.5}] * 3
    firm = [{"success": 1.0, "hold_force": 5.0}] * 3
    dropped = [{"success": 0.0, "hold_force": 5.0}] * 3
    assert gx.fitness_of(firm) > gx.fitness_of(held) > gx.fitness_of(dropped)
    assert gx.fitness_of(firm) == 1.0 + gx.FITNESS_FORCE_WEIGHT  # force saturates


def test_cycles_to_grasp_is_the_first_enclosing_cycle():
    records = [{"cycle": k, "object_present": k >= 5, "fingers": min(k // 10, 5)}
               for k in range(60)]  # fmt: skip
    assert gx.cycles_to_grasp({"records": records}, 3) == 30.0
    assert math.isnan(gx.cycles_to_grasp({"records": records[:20]}, 3))  # never


@pytest.mark.slow
def test_a_small_experiment_runs_end_to_end_and_resumes(tmp_path):
    config = GraspExperimentConfig(
        objects=("sphere-60",), seeds=(1, 2), heldout_objects=("cylinder-60",),
        heldout_seeds=(201,), fitness_objects=("box-40x60x40",),
        evolution=EvolutionSettings(generations=2, population=4),
    )  # fmt: skip
    results = gx.run_grasp_experiment(config, tmp_path, figures=False, progress=lambda s: None)
    for key in ("success.before_learning", "success.after_learning", "success.evolved",
                "success.evolved_heldout", "firing.random_share_start",
                "evolution.best_fitness_last", "robustness.weak_motor.success"):  # fmt: skip
        assert key in results["metrics"], key
    assert results["split"]["heldout"]["objects"] == ["cylinder-60"]
    stamp = (tmp_path / "trials" / "after" / "sphere-60-1.json").stat().st_mtime_ns
    again = gx.run_grasp_experiment(config, tmp_path, figures=False, progress=lambda s: None)
    assert (tmp_path / "trials" / "after" / "sphere-60-1.json").stat().st_mtime_ns == stamp
    assert again["metrics"] == results["metrics"]
