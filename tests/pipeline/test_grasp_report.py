"""`devrobot.pipeline.grasp_report` on a whole grasp experiment run without physics.

`run_grasp_experiment` runs for real (stages, trial files, the CMA-ES evolution, results.json)
with `map_trials` replaced by a scripted hand: each trial's per-cycle records are written by
rule (how many fingers close on the object, how many motor neurons fire), then turned into the
trial's numbers by the real `trial_metrics`. The report is checked against results.json: every
metrics key in the table with its value, every target line, and the sentences of "what holds
the numbers down" against the scripted outcome.
"""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib import image as mpimg

from devrobot.config import EvolutionSettings, GraspExperimentConfig, GraspSchedule
from devrobot.control.grasp_learning import CycleRecord
from devrobot.pipeline import grasp_experiment
from devrobot.pipeline.grasp import trial_metrics
from devrobot.pipeline.grasp_report import (
    limiting_factors,
    load_stage,
    trial_diagnostics,
    write_grasp_report,
)

SCHEDULE = GraspSchedule(cycles=60, place_cycle=3, tilt_cycle=25, tilt_cycles=3, hold_cycles=6,
                         remove_cycle=40, snapshot_cycles=(0, 20, 39, 59))  # fmt: skip
FITNESS_SCHEDULE = GraspSchedule(cycles=40, place_cycle=3, tilt_cycle=20, tilt_cycles=3,
                                 hold_cycles=6, remove_cycle=40, snapshot_cycles=())  # fmt: skip
CONFIG = GraspExperimentConfig(
    objects=("sphere-60", "box-40x60x40"), seeds=(1, 2), fitness_objects=("sphere-60",),
    fitness_seeds=(101,), heldout_objects=("cylinder-60",), heldout_seeds=(201,),
    schedule=SCHEDULE, fitness_schedule=FITNESS_SCHEDULE,
    evolution=EvolutionSettings(generations=2, population=2), workers=1,
)  # fmt: skip
N_MOTOR = 16


def scripted_trial(trial, learning_helps: bool) -> dict:
    """One trial's result by rule. With `learning_helps`, the hand-designed network learning
    closes 3 fingers on every object from cycle 12 (held); the evolved one only on the sphere;
    a changed hand never. Otherwise every trial touches the object with one finger (dropped)."""
    s = trial.schedule
    rng = np.random.default_rng(trial.seed)
    learns = trial.learning and learning_helps
    closes = learns and (
        trial.spec is None or trial.object_name.startswith("sphere")
    ) and trial.morphology == grasp_experiment.Morphology()  # fmt: skip
    records = []
    for k in range(s.cycles):
        present = s.place_cycle <= k < s.remove_cycle
        fingers = (3 if closes and k >= 12 else 1 if k >= 8 else 0) if present else 0
        self_fired = min(k // 3, 8) if learns and present else 0
        random_fired = int(rng.integers(6, 9)) - self_fired // 2
        records.append(CycleRecord(
            cycle=k, time=0.08 * (k + 1), object_present=present, tilt_deg=s.tilt_at(k),
            fired_random=random_fired, fired_self=self_fired, n_motor=N_MOTOR,
            commands=[0] * 5, finger_force=0.5 * fingers, palm_force=0.3 * present,
            contacts=fingers, fingers=fingers,
        ))  # fmt: skip
    snapshots = {str(c): (rng.uniform(-1, 1, (N_MOTOR, 12)) * (c / s.cycles)).tolist()
                 for c in s.snapshot_cycles}  # fmt: skip
    run = SimpleNamespace(records=records, hold_success=closes, weight_snapshots=snapshots,
                          hold_force=1.5 if closes else 0.5)  # fmt: skip
    return trial_metrics(trial, run)


def run_scripted(tmp_path: Path, monkeypatch, learning_helps: bool) -> tuple[Path, dict]:
    def fake_map(trials, workers=1):
        return [scripted_trial(t, learning_helps) for t in trials]

    monkeypatch.setattr(grasp_experiment, "map_trials", fake_map)
    out = tmp_path / ("helps" if learning_helps else "flat")
    grasp_experiment.run_grasp_experiment(CONFIG, out, figures=False, progress=lambda _: None)
    return out, json.loads((out / "results.json").read_text())


@pytest.fixture(scope="module")
def learned(tmp_path_factory) -> tuple[Path, dict, Path]:
    with pytest.MonkeyPatch.context() as mp:
        out, results = run_scripted(tmp_path_factory.mktemp("grasp"), mp, learning_helps=True)
    report = write_grasp_report(CONFIG, out, results, renders=False)
    return out, results, report


def section(markdown: str, title: str) -> str:
    return markdown.split(f"## {title}\n")[1].split("\n## ")[0]


def table_cells(markdown: str, first_cell: str) -> list[str]:
    for line in markdown.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and cells[0] == first_cell:
            return cells
    raise AssertionError(f"no table row {first_cell!r}")


def test_figures_are_written(learned):
    out, _, _ = learned
    names = {"firing_per_cycle", "weights_initial", "weights_over_time", "object_bars",
             "evolution_curve", "robustness"}  # fmt: skip
    written = {p.stem for p in (out / "figures").glob("*.png")}
    assert names <= written
    for name in names:
        image = mpimg.imread(out / "figures" / f"{name}.png")
        assert image.shape[0] > 200 and image.shape[1] > 200
        assert image[..., :3].std() > 0.01, f"{name} is blank"


def test_report_lists_every_metric_with_its_value(learned):
    _, results, report = learned
    text = section(report.read_text(), "Results")
    metrics = results["metrics"]
    assert len(metrics) > 20
    for key, m in metrics.items():
        cells = table_cells(text, f"`{key}`")
        mean = cells[1].split(" ± ")[0]
        if key.startswith(("success.", "firing.", "evolved.firing.")) or key.endswith(".success"):
            assert mean == f"{m['mean']:.1%}", key
        else:
            assert float(mean) == pytest.approx(m["mean"], rel=1e-3, abs=0.06), key
        finite = [v for v in m["values"] if isinstance(v, float) and np.isfinite(v)]
        assert cells[3] == f"{len(finite)}/{len(m['values'])}", key
    # a changed hand never grasps: its cycles_to_grasp has no value and is said to have none
    assert "robustness.pads_disabled.cycles_to_grasp" not in metrics
    assert "`robustness.pads_disabled.cycles_to_grasp`" in text.split("Stable keys with no")[1]


def test_report_targets_and_sections(learned):
    _, results, report = learned
    text = report.read_text()
    assert results["targets"]
    for key, row in results["targets"].items():
        cells = table_cells(section(text, "Targets"), f"`{key}`")
        assert cells[2] == row["target"]
        assert cells[3] == ("yes" if row["met"] else "NO")
    assert results["targets"]["success.after_learning"]["met"]
    for title in ("## Targets", "## What holds the numbers down", "## Results",
                  "## Per object", "## Split", "## Figures"):  # fmt: skip
        assert title in text
    split = section(text, "Split (object x seed)")
    assert "sphere-60 x seeds [101]" in split and "cylinder-60 x seeds [201]" in split
    assert "| cylinder-60 (held out) |" in text
    for link in [line for line in text.splitlines() if line.startswith("![")]:
        assert (report.parent / link.split("(")[1].rstrip(")")).exists(), link


def test_the_numbers_choose_the_sentences(learned, tmp_path, monkeypatch):
    _, _, report = learned
    helped = section(report.read_text(), "What holds the numbers down")
    assert "holds 100% of its objects" in helped and "meets the 90% target" in helped
    assert "Learning raises success from 0% (learning off) to 100%" in helped
    assert "4 of 4 learning trials have >= 3 fingers" in helped

    out, results = run_scripted(tmp_path, monkeypatch, learning_helps=False)
    trials = load_stage(out, "after", CONFIG.objects, CONFIG.seeds)
    diagnostics = trial_diagnostics(trials, CONFIG)
    assert diagnostics["enclosed"] == 0 and diagnostics["max_fingers"] == [1, 1, 1, 1]
    text = " ".join(limiting_factors(CONFIG, results, {"after": diagnostics}))
    assert "misses the 90% target" in text
    assert "Learning adds nothing measurable to exploration alone" in text
    assert "0 of 4 learning trials" in text and "4 of the 4 failures" in text
    assert "holds nothing, so the morphology changes cannot show a loss" in text
    assert "one trial moves a stage's success by 25%" in text


@pytest.mark.physics
def test_renders_replay_the_stored_trials(tmp_path):
    pytest.importorskip("pybullet")
    from devrobot.pipeline.grasp_report import _render_figures

    schedule = GraspSchedule(cycles=24, place_cycle=2, tilt_cycle=10, tilt_cycles=2,
                             hold_cycles=4, remove_cycle=24, snapshot_cycles=())  # fmt: skip
    config = GraspExperimentConfig(objects=("sphere-60", "box-40x60x40"), seeds=(4,),
                                   schedule=schedule, workers=1)  # fmt: skip
    trials = grasp_experiment._trials(config, None, config.objects, config.seeds, schedule)
    after = grasp_experiment.run_stage(tmp_path, "after", trials, 1, lambda _: None)
    written, captions = _render_figures(config, after, tmp_path / "figures", lambda _: None)
    assert set(written) == {"typical_run", "grasped_objects"}
    for name, path in written.items():
        assert mpimg.imread(path)[..., :3].std() > 0.01
        assert "the replays match the stored trials cycle for cycle" in captions[name]
