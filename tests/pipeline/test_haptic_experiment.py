"""`devrobot train tmpsom` and the haptic_tmpsom experiment on tiny synthetic datasets in the
haptic dataset contract (no physics)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from devrobot.cli import main
from devrobot.config import (
    ConfigError,
    HapticExperimentConfig,
    TMPSOMChainSettings,
    load_config,
)
from devrobot.pipeline import haptic_experiment as hx
from devrobot.pipeline.haptic_synthetic import synthetic_frame, write_synthetic_dataset

REPO = Path(__file__).resolve().parents[2]
SMALL = replace(TMPSOMChainSettings(), iterations=150, map3=(12, 6), som_grid=(6, 6),
                som_samples=60, som_epochs=3, som_sigma_start=3.0)  # fmt: skip


@pytest.fixture(scope="module")
def datasets(tmp_path_factory):
    root = tmp_path_factory.mktemp("haptic")
    objects = ("boccia", "cylinder", "block-1")
    train = synthetic_frame(objects, explorations=3, seed=1)
    train.loc[train["exploration"] % 3 == 2, "split"] = "test"
    return (
        write_synthetic_dataset(root / "train", train),
        write_synthetic_dataset(root / "heldout", synthetic_frame(objects, 1, seed=9)),
    )


def test_the_experiment_file_states_the_defaults():
    config = load_config(REPO / "experiments" / "haptic_tmpsom.toml", HapticExperimentConfig)
    assert config == HapticExperimentConfig()
    assert config.chain.iterations == 5000 and config.chain.som_samples == 1000


def test_config_checks():
    with pytest.raises(ConfigError, match="heldout_seed must differ"):
        HapticExperimentConfig(heldout_seed=1)
    with pytest.raises(ConfigError, match="variants"):
        HapticExperimentConfig(variants=("max",))
    with pytest.raises(ConfigError, match="variant must be"):
        TMPSOMChainSettings(variant="max")


def test_train_tmpsom_cli_writes_the_model_directory(datasets, tmp_path, capsys):
    out = tmp_path / "tmpsom-add"
    code = main(
        [
            "train",
            "tmpsom",
            str(datasets[0]),
            "--variant",
            "additive",
            "--out",
            str(out),
            "--iterations",
            "120",
            "--seed",
            "3",
            "--split",
            "train",
            "--no-progress",
        ]
    )
    line = capsys.readouterr().out.strip()
    assert code == 0
    assert line.startswith("tmpsom additive: 6 explorations (54 grasps), 25/90/1058 T-MPSOM + "
                           "225 SOM neurons, 120 iterations")  # fmt: skip
    assert "shapes" in line and "held-out" in line and str(out) in line
    for name in ("chain.json", "map1.npz", "map2.npz", "map3.npz", "som.npz", "metrics.json",
                 "fig5.png"):  # fmt: skip
        assert (out / name).is_file(), name
    metrics = json.loads((out / "metrics.json").read_text())
    assert len(metrics["heldout_objects"]) == 3  # the 'test' explorations held out
    assert 0 <= metrics["shapes_separated"] <= 3
    header = json.loads((out / "chain.json").read_text())
    assert header["settings"]["variant"] == "additive" and header["seed"] == 3


def test_train_tmpsom_cli_errors_are_one_line(tmp_path, capsys):
    code = main(["train", "tmpsom", str(tmp_path / "none"), "--out", str(tmp_path / "m")])
    assert code == 2
    assert "error:" in capsys.readouterr().err


def test_experiment_writes_results_report_and_figures(datasets, tmp_path):
    config = HapticExperimentConfig(
        objects=("boccia", "cylinder", "block-1"), seeds=(1, 2), chain=SMALL,
        sweep_scales=(0.5, 1.0), sweep_seeds=(1,), workers=1,
    )  # fmt: skip
    results = hx.run_haptic_experiment(config, tmp_path / "x", datasets=datasets,
                                       progress=lambda line: None)  # fmt: skip
    metrics = results["metrics"]
    for variant in ("multiplicative", "additive"):
        for key in ("shapes_separated", "objects_separated", "separation_score",
                    "heldout_accuracy"):  # fmt: skip
            value = metrics[f"{variant}.{key}"]
            assert set(value) == {"mean", "std", "values"} and len(value["values"]) == 2
    assert "sweep.additive.x0.5.objects_separated" in metrics
    assert results["sweep"][0]["neurons"][2] == 18  # 12 x 6 halved: 6 x 3
    assert results["wall_s"] > 0
    saved = json.loads((tmp_path / "x" / "results.json").read_text())
    assert saved["metrics"] == json.loads(json.dumps(metrics))
    report = (tmp_path / "x" / "report.md").read_text()
    assert "## Fig. 5" in report and "| multiplicative |" in report
    for figure in ("fig5_centres.png", "heldout_centres.png", "additive_sweep.png"):
        assert (tmp_path / "x" / "figures" / figure).is_file()
    # a second run resumes from the model directories (same numbers) and refuses a new config
    again = hx.run_haptic_experiment(config, tmp_path / "x", datasets=datasets, figures=False,
                                     progress=lambda line: None)  # fmt: skip
    assert again["metrics"] == metrics
    with pytest.raises(ValueError, match="another experiment"):
        hx.run_haptic_experiment(replace(config, seeds=(3,)), tmp_path / "x", datasets=datasets)


def test_experiment_run_dispatches_on_kind(tmp_path, monkeypatch, capsys):
    seen = {}

    def fake(config, out, figures=True):
        seen["config"], seen["out"] = config, out
        return {"name": config.name, "config": {"variants": list(config.variants)},
                "metrics": {"additive.shapes_separated": {"mean": 3.0, "std": 0.0,
                                                          "values": [3]}}}  # fmt: skip

    monkeypatch.setattr(hx, "run_haptic_experiment", fake)
    code = main(
        [
            "experiment",
            "run",
            str(REPO / "experiments" / "haptic_tmpsom.toml"),
            "--out",
            str(tmp_path / "o"),
            "--seeds",
            "4,5",
            "--no-figures",
        ]
    )
    assert code == 0 and seen["config"].seeds == (4, 5)
    assert capsys.readouterr().out.startswith(
        "experiment haptic_tmpsom: multiplicative: shapes n/a"
    )


@pytest.mark.slow
@pytest.mark.physics
def test_train_tmpsom_on_recorded_explorations(tmp_path, capsys):
    from devrobot.pipeline.haptic import explore

    explore(["boccia", "block-1"], 2, 1, tmp_path / "runs", workers=1)
    out = tmp_path / "model"
    code = main(["train", "tmpsom", str(tmp_path / "runs"), "--out", str(out), "--iterations",
                 "100", "--no-progress"])  # fmt: skip
    assert code == 0
    assert capsys.readouterr().out.startswith("tmpsom multiplicative: 4 explorations (36 grasps)")
    assert (out / "dataset" / "data.parquet").is_file() and (out / "fig5.png").is_file()
