"""The cog experiment end to end on a synthetic backend in the cog dataset's contract."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from devrobot.config import (
    CogHandConfig,
    CompetitiveSettings,
    ConfigError,
    RPNSettings,
    SlipNetSettings,
    load_config,
)
from devrobot.pipeline import cog_experiment as cx
from devrobot.pipeline import cog_learning as cl

REPO = Path(__file__).resolve().parents[2]
FINGERS = ("index", "middle", "ring")
FSRS = [f"{f}_{s}_{p}" for f in FINGERS for s in ("proximal", "distal") for p in "ab"]
CLASS = {"cog-1": 0, "cog-2": 0, "cog-3": 1, "cog-4": 2, "cog-5": 3, "cog-6": 3, "cog-7": 4,
         "cog-8": 5, "cog-test-a": 1, "cog-test-b": 2, "cog-test-c": 4, "cog-test-d": 5,
         "paper-cup": -1}  # fmt: skip
GOOD_ACTION = {0: 4, 1: 5, 2: 5, 3: 6, 4: 6, 5: 3}


def _columns(T: int) -> dict[str, np.ndarray]:
    cols = {f"pot:{m}": np.zeros(T, np.int64) for m in ("thumb", *FINGERS)}
    cols |= {f"fsr:{n}": np.zeros(T, np.int64) for n in [*FSRS, "thumb_a", "thumb_b", "palm"]}
    return cols


def _curl(obj: str, rng) -> dict:
    c = CLASS[obj]
    free = int(rng.integers(8, 11))
    yielding = 3 * (6 - c) + int(rng.integers(-1, 2)) if c < 5 else 0
    diffs = [10] * free + list(np.linspace(8, 2, max(yielding, 0)).round()) + [0] * 10
    diffs += [-10] * 10
    pot = np.clip(20 + np.concatenate([[0], np.cumsum(diffs)]), 0, 255).astype(np.int64)
    cols = _columns(len(pot))
    cols["pot:middle"] = pot
    force = np.zeros(len(pot))
    force[free:] = 2 * (30 + 15 * c + rng.normal(0, 3))
    cols["fsr:middle_distal_a"] = np.clip(force, 0, 255).astype(np.int64)
    return cols


def _grip(T: int, slip_at: list[int], rng) -> tuple[dict, np.ndarray]:
    cols = _columns(T)
    level = np.full(T, 150.0)
    slip = np.zeros(T, bool)
    for s in slip_at:
        level[s:] -= 70  # the grip loosens as the object slips, then grips again
        slip[s] = True
        level[s + 6 :] += 70
    for f in FINGERS:
        cols[f"fsr:{f}_distal_a"] = np.clip(level + rng.normal(0, 4, T), 0, 255).astype(np.int64)
    return cols, slip


def _rows(kind: str, obj: str, trial: int, seed: int, cols: dict, slip) -> pd.DataFrame:
    T = len(next(iter(cols.values())))
    frame = pd.DataFrame(cols)
    frame.insert(0, "trial", trial)
    frame["session"], frame["seed"], frame["kind"], frame["object"] = 0, seed, kind, obj
    frame["compliance"] = CLASS[obj]
    frame["time"] = 0.14 * np.arange(T)
    frame["finger"] = "middle"
    frame["slip"] = np.asarray(slip if slip is not None else np.zeros(T, bool))
    frame["object_disp_m"] = 0.0
    frame["split"] = "train"
    return frame


@dataclass
class Trace:
    time: np.ndarray
    columns: dict
    slip: np.ndarray
    stable: bool = False
    crushed: bool = False
    info: dict = field(default_factory=dict)


def fake_grasp_trial(obj: str, action: int, seed: int) -> Trace:
    rng = np.random.default_rng(seed)
    stable = action == GOOD_ACTION[CLASS[obj]] and rng.random() < 0.95
    cols, slip = _grip(24, [] if stable else [13], rng)  # slips in the hold test (from 1.5 s)
    return Trace(0.14 * np.arange(24), cols, slip, stable=bool(stable))


def _record(kind):
    def record(objects, count, seed, out, *, workers=1, progress=False):
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        objects = [objects] if isinstance(objects, str) else list(objects)
        path = out / "run.json"
        path.write_text(json.dumps({"kind": kind, "objects": objects, "n": count, "seed": seed}))
        return [path]

    return record


def fake_build(runs, out, *, seed=0):
    frames, trial = [], 0
    for run in runs:
        spec = json.loads(Path(run).read_text())
        rng = np.random.default_rng(spec["seed"])
        for obj in spec["objects"]:
            for _ in range(spec["n"]):
                if spec["kind"] == "hardness":
                    frames.append(
                        _rows("hardness", obj, trial, spec["seed"], _curl(obj, rng), None)
                    )
                else:
                    cols, slip = _grip(
                        40, [int(rng.integers(8, 15)), int(rng.integers(25, 32))], rng
                    )
                    frames.append(_rows("slip", obj, trial, spec["seed"], cols, slip))
                trial += 1
    Path(out).mkdir(parents=True)
    pd.concat(frames, ignore_index=True).to_parquet(Path(out) / "data.parquet")
    return Path(out)


def fake_backend() -> cx.Backend:
    return cx.Backend(_record("hardness"), _record("slip"), fake_build, fake_grasp_trial, 8,
                      lambda path: pd.read_parquet(Path(path) / "data.parquet"))  # fmt: skip


def test_the_experiment_file_states_the_defaults():
    config = load_config(REPO / "experiments" / "cog_hand.toml", CogHandConfig)
    assert config == CogHandConfig()


def test_config_keeps_held_out_objects_and_seeds_apart():
    with pytest.raises(ConfigError, match="training objects"):
        CogHandConfig(heldout_objects=("cog-1",))
    with pytest.raises(ConfigError, match="must differ"):
        CogHandConfig(heldout_seed=1)
    with pytest.raises(ConfigError, match="kind"):
        CogHandConfig(kind="grasp_ligand")


def test_slip_labels_and_whole_trial_split():
    labels = cl.slip_labels(np.array([0, 0, 0, 1, 0, 0], bool))
    assert labels.tolist() == [False, True, True, False]  # rows (k, k+2) with a slip in k+1..k+2
    train, val, test = cl.split_trials(range(10), 0.2, 0.2, np.random.default_rng(0))
    assert len(test) == 2 and len(val) == 2 and len(train) == 6
    assert not set(train) & set(test) and not set(val) & set(test)
    X, y, conflicting = cl.unique_patterns(np.array([[1, 2], [1, 2], [1, 2], [0, 0]]),
                                           np.array([1.0, 1.0, 0.0, 0.0]))  # fmt: skip
    assert X.tolist() == [[0, 0], [1, 2]] and y.tolist() == [0, 1] and conflicting == 1


def _small_config(**changes) -> CogHandConfig:
    return CogHandConfig(
        hardness_trials=6, heldout_trials=2, slips=12, workers=1,
        competitive=CompetitiveSettings(epochs=60),
        slip=SlipNetSettings(second_hidden=(2, 6), learning_rates=(0.5, 1.5), epochs=150),
        grasp=RPNSettings(learning_trials=40, test_trials=15, table_trials=1, grid_steps=20,
                          long_steps=60),
        **changes,
    )  # fmt: skip


def test_experiment_on_a_synthetic_backend(tmp_path):
    config = _small_config()
    results = cx.run_cog_experiment(config, tmp_path, figures=False, progress=lambda line: None,
                                    backend=fake_backend())  # fmt: skip
    h, s, g = results["hardness"], results["slip"], results["grasp"]
    assert h["heldout_accuracy"] >= 0.9 and h["baseline"]["majority_accuracy"] < 0.5
    assert s["heldout_slip_output_min"] > 0.5 > s["heldout_noslip_output_max"]
    assert g["success_after_learning"]["mean"] >= 0.8
    assert len(g["success_after_learning"]["values"]) == 6
    assert g["slip_output_failed_minus_successful"] > 0.5  # the reward tells failures apart
    assert results["metrics"]["hardness.heldout_accuracy"] == h["heldout_accuracy"]
    stages = json.loads((tmp_path / "stages" / "slip.json").read_text())
    assert not set(stages["trials"]["train"]) & set(stages["trials"]["test"])
    for model in ("hardness.npz", "slip.npz", "object_classes.json", "rpn.json"):
        assert (tmp_path / "models" / model).exists()
    # a second run reuses every stage; another config in the same folder is refused
    again = cx.run_cog_experiment(config, tmp_path, figures=False, progress=lambda line: None,
                                  backend=fake_backend())  # fmt: skip
    assert again["grasp"] == results["grasp"]
    with pytest.raises(ValueError, match="another experiment"):
        cx.run_cog_experiment(_small_config(seed=5), tmp_path, backend=fake_backend())


def test_grasp_learn_on_its_own(tmp_path):
    from devrobot.config import RPNSettings

    line = cx.grasp_learn(
        1, tmp_path, objects=("cog-1", "cog-4", "cog-8"),
        settings=RPNSettings(learning_trials=40, test_trials=6), backend=fake_backend(),
        classes_of=CLASS.get,
    )  # fmt: skip
    assert "3 classes" in line and "ground-truth slip" in line
    rpn = json.loads((tmp_path / "rpn.json").read_text())
    assert set(rpn["classes"]) == {"0", "2", "5"}
    for h, entry in rpn["classes"].items():
        probabilities = entry["probabilities"]
        assert int(np.argmax(probabilities)) == GOOD_ACTION[int(h)]
    assert (tmp_path / "figures" / "rpn-curves.png").exists()
    with pytest.raises(FileNotFoundError, match="models folder"):
        cx.grasp_learn(1, tmp_path / "x", models=tmp_path / "none", backend=fake_backend())


def test_experiment_command_dispatches_on_the_kind(tmp_path, monkeypatch):
    from devrobot import cli

    seen = {}

    def fake_run(config, out, figures=True):
        seen["config"] = config
        return {"name": "cog_hand", "hardness": {"heldout_accuracy": 1.0, "baseline": {
            "nearest_neighbour_accuracy": 0.5}}, "slip": {"heldout_slip_output_min": 0.99,
            "heldout_noslip_output_max": 0.001}, "grasp": {"success_after_learning": {
            "mean": 1.0}, "baseline": {"random_action_success": 0.1}}}  # fmt: skip

    monkeypatch.setattr(cx, "run_cog_experiment", fake_run)
    code = cli.main(["experiment", "run", str(REPO / "experiments" / "cog_hand.toml"),
                     "--out", str(tmp_path)])  # fmt: skip
    assert code == 0 and seen["config"] == CogHandConfig()


@pytest.mark.slow
def test_report_writes_every_figure_and_table(tmp_path):
    from devrobot.pipeline.cog_report import write_cog_report

    config = _small_config()
    results = cx.run_cog_experiment(config, tmp_path, figures=False, progress=lambda line: None,
                                    backend=fake_backend())  # fmt: skip
    stages = {n: json.loads((tmp_path / "stages" / f"{n}.json").read_text())
              for n in ("hardness", "slip", "grasp")}  # fmt: skip
    write_cog_report(config, tmp_path, results, stages["hardness"], stages["slip"],
                     stages["grasp"])  # fmt: skip
    for name in ("fig4-7", "fig4-8", "fig4-9", "fig4-10", "fig4-11", "fig4-12", "fig4-17",
                 "fig4-18"):  # fmt: skip
        assert (tmp_path / "figures" / f"{name}.png").stat().st_size > 1000
    report = (tmp_path / "report.md").read_text()
    assert "Table 4.3" in report and "Table 4.1" in report and "Table 4.2" in report
