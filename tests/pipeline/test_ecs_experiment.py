"""The ECS experiment end to end on a tiny config with the synthetic contract recorder:
results.json has exactly the issue's keys, the report every figure, a live task the backend
does not give is reported as not run (never a number); experiments/ecs.toml = the defaults."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "models"))
from ecs_recording import write_session  # noqa: E402

from devrobot.config import ConfigError, ECSExperimentConfig, load_config  # noqa: E402
from devrobot.pipeline import ecs_experiment as ex  # noqa: E402

REPO = Path(__file__).resolve().parents[2]


def test_the_experiment_file_states_the_defaults():
    assert load_config(REPO / "experiments" / "ecs.toml", ECSExperimentConfig) == (
        ECSExperimentConfig()
    )
    with pytest.raises(ConfigError, match="schemes"):
        ECSExperimentConfig(schemes=("shuffled", "random"))
    with pytest.raises(ConfigError, match="folds"):
        ECSExperimentConfig(folds=1)


def test_without_a_recorder_the_experiment_says_so(tmp_path):
    with pytest.raises(RuntimeError, match="recording is not available"):
        ex.run_ecs_experiment(ECSExperimentConfig(), tmp_path / "x", progress=lambda m: None,
                              backend=ex.Backend(None, None, None))  # fmt: skip


@pytest.mark.slow
def test_experiment_results_keys_report_and_figures(tmp_path):
    def recorder(out, *, gestures, samples_per_class, seed, workers=1, progress=False):
        return write_session(out, gestures=gestures, seed=seed, trials_per_class=3,
                             trial_frames=(15, 25))  # fmt: skip

    def handover(model_dir, *, trials, seed, workers=1, progress=False):
        assert (Path(model_dir) / "cnn.npz").is_file()  # the live loop's weights are there
        return {"success": 0.9, "trials": [{"ok": True}] * trials}

    config = ECSExperimentConfig(gestures=2, samples_per_class=100, folds=3, epochs=2,
                                 handover_trials=2, ballhit_trials=1, hits_per_trial=2,
                                 workers=1)  # fmt: skip
    out = tmp_path / "ecs"
    backend = ex.Backend(recorder, handover, None)
    results = ex.run_ecs_experiment(config, out, progress=lambda m: None, backend=backend)
    saved = json.loads((out / "results.json").read_text())
    for key in (*ex.RESULT_KEYS, "wall_s", "software"):
        assert key in saved, key
    assert saved["cnn.swf.params"] == 2985 and saved["cnn.noswf.params"] == 2121
    for key in ("cnn.swf.acc_shuffled", "cnn.swf.acc_grouped", "qda.acc_grouped"):
        assert 0.0 <= saved[key] <= 1.0
    assert saved["handover.success"] == 0.9
    assert (
        saved["ballhit.accuracy"] is None and "not available" in saved["live"]["ballhit"]["reason"]
    )
    assert "cnn.swf.nearest_neighbour_grouped" in saved["baselines"]
    assert "swf_vs_noswf.p_accuracy_shuffled" in saved["anova"]
    assert sum(saved["frames_per_class"].values()) == saved["dataset"]["frames"]
    report = (out / "report.md").read_text()
    for figure in ("fig8a-cnn-vs-qda.png", "fig8b-swf.png", "fig10-confusion-shuffled.png",
                   "fig10-confusion-grouped.png"):  # fmt: skip
        assert (out / "figures" / figure).stat().st_size > 0 and figure in report
    assert "ball-hit recognition: **not run**" in report and "99.60 %" in report
    assert ex.summary_line(results, out, 1.0).startswith("experiment ecs: CNN w/ SWF")
    # resumed: every stage is cached, the same numbers come back
    again = ex.run_ecs_experiment(config, out, progress=lambda m: None, backend=backend,
                                  figures=False)  # fmt: skip
    assert again["cnn.swf.acc_grouped"] == results["cnn.swf.acc_grouped"]
