"""The live ECS loops (issue 11): model files, hit matching, figures, one real trial each
through the CLI with a stand-in CNN, and (slow) handover and ball hit end to end with a
bar-trained CNN."""

import json

import numpy as np
import pytest

from devrobot.control.ecs_conditioner import Hit
from devrobot.data.ecs_features import ECS_CLASSES
from devrobot.models.ecs import NumpyCNN
from devrobot.models.persist import ModelFileError
from devrobot.pipeline import ecs_live

NONE = ECS_CLASSES.index("none")


def constant_cnn(label: int = NONE, width: int = 33) -> NumpyCNN:
    """A CNN whose every output is `label` (zero kernels, a dense bias for that class)."""
    bias = np.zeros(9)
    bias[label] = 5.0
    return NumpyCNN({
        "conv1_kernel": np.zeros((3, 3, 1, 8)), "conv1_bias": np.zeros(8),
        "conv2_kernel": np.zeros((3, 3, 8, 16)), "conv2_bias": np.zeros(16),
        "dense_kernel": np.zeros((192 if width == 33 else 96, 9)), "dense_bias": bias,
        "mean": np.zeros((15, width)), "scale": np.ones((15, width)),
    })  # fmt: skip


def test_find_cnn_file(tmp_path):
    with pytest.raises(ModelFileError, match="no such model"):
        ecs_live.find_cnn_file(tmp_path / "nothing")
    with pytest.raises(ModelFileError, match="no ECS CNN weights"):
        ecs_live.find_cnn_file(tmp_path)
    np.savez(tmp_path / "other.npz", a=np.zeros(3))  # not ours: ignored
    constant_cnn().save(tmp_path / "final.npz")
    assert ecs_live.find_cnn_file(tmp_path).name == "final.npz"
    constant_cnn().save(tmp_path / "second.npz")
    with pytest.raises(ModelFileError, match="several"):
        ecs_live.find_cnn_file(tmp_path)
    constant_cnn().save(tmp_path / "cnn.npz")
    assert ecs_live.find_cnn_file(tmp_path).name == "cnn.npz"
    assert ecs_live.find_cnn_file(tmp_path / "second.npz").name == "second.npz"
    assert ecs_live.load_cnn(tmp_path).predict(np.zeros((15, 33))) == NONE
    # the features' baseline comes with the model (a recording's dataset: the open hand)
    assert ecs_live.model_baseline(tmp_path / "cnn.npz") == "open"
    constant_cnn().save(tmp_path / "held.npz", metadata={"baseline": "held"})
    assert ecs_live.model_baseline(tmp_path / "held.npz") == "held"
    constant_cnn().save(tmp_path / "odd.npz", metadata={"baseline": "sometimes"})
    with pytest.raises(ModelFileError, match="held / open"):
        ecs_live.model_baseline(tmp_path / "odd.npz")


def test_trial_seeds_are_distinct_and_stable():
    seeds = [ecs_live.trial_seed(1, "handover", k) for k in range(20)]
    assert len(set(seeds)) == 20
    assert seeds[3] == ecs_live.trial_seed(1, "handover", 3)
    assert ecs_live.trial_seed(1, "ballhit", 3) != seeds[3]


def test_match_hits_one_recognition_per_impact():
    cycle = ecs_live.CYCLE_S
    hits = [{"impact_s": t, "side": s, "recognized": "missed", "ecs": None, "latency_s": None}
            for t, s in ((2.0, "left"), (4.0, "right"), (6.0, "left"), (8.0, None))]  # fmt: skip
    hits[3]["impact_s"] = None  # the shuttle never reached the racket
    identify = 100  # cycles before the identification phase

    def at(t, ecs, side):
        return Hit(int(round(t / cycle)) - identify, ecs, side)

    recognized = [
        at(1.0, "twist_cw", "left"),  # before any impact: spurious
        at(2.03, "twist_cw", "left"),  # impact 1, correct
        at(4.2, "forward", "other"),  # impact 2, wrong class
        at(6.8, "twist_cw", "left"),  # too late for impact 3: it is missed, this spurious
    ]
    spurious = ecs_live._match_hits(hits, recognized, 0.0, identify)
    assert [h["recognized"] for h in hits] == ["left", "other", "missed", "missed"]
    assert hits[0]["latency_s"] == pytest.approx(0.03, abs=cycle)
    assert spurious == 2


def test_live_figures(tmp_path):
    from devrobot.viz import ecs_live_plots as plots

    n = 600
    phase = np.repeat([0, 1, 2], [100, 200, 300])
    ecs = np.where(phase == 2, NONE, -1)
    ecs[450:470] = ECS_CLASSES.index("push")
    trace = {"dt": 1 / 150, "phase": phase.tolist(), "ecs": ecs.tolist(),
             "events": np.zeros(n).tolist(), "contact_s": 2.9, "pull_s": 3.0,
             "release_s": 3.13, "impacts": [[2.5, "left"]], "hits": [[2.53, "left"]]}  # fmt: skip
    confusion = {"left": {"left": 5}, "right": {"right": 4, "missed": 1}}
    figures = (plots.plot_handover_trace(trace), plots.plot_ballhit_trace(trace),
               plots.plot_ballhit_confusion(confusion))  # fmt: skip
    for fig in figures:
        assert fig.axes
    with pytest.raises(ValueError, match="lacks 'events'"):
        plots.plot_handover_trace({"dt": 1, "phase": [], "ecs": []})
    with pytest.raises(ValueError, match="2x4"):
        plots.plot_ballhit_confusion(np.zeros((3, 3)))


def test_handover_cli_one_trial_never_released_by_a_none_model(tmp_path, capsys):
    """Real physics, a CNN that always says 'none': the grasp holds the egg, the person
    comes and pulls, the hand never lets go: the trial fails as 'not released'."""
    from devrobot.cli import main

    (tmp_path / "model").mkdir()
    constant_cnn().save(tmp_path / "model" / "cnn.npz")
    out = tmp_path / "out"
    code = main(["ecs", "handover", "--model", str(tmp_path / "model"), "--trials", "1",
                 "--seed", "3", "--out", str(out), "--no-progress"])  # fmt: skip
    assert code == 0
    line = capsys.readouterr().out
    assert line.startswith("ecs handover: 0/1 succeeded")
    result = json.loads((out / "handover.json").read_text())
    (record,) = result["records"]
    assert record["reason"] == "not released" and not record["released"]
    assert not record["dropped"] and 0 < record["peak_force_n"] < 25
    assert record["plan"]["pull_force"] > 0
    trace = result["trace"]
    assert trace["contact_s"] is not None and trace["pull_s"] > trace["contact_s"]
    phases = np.asarray(trace["phase"])
    assert (np.diff(phases) >= 0).all() and set(phases.tolist()) == {0, 1, 2}
    assert set(np.asarray(trace["ecs"])[phases == 2].tolist()) == {NONE}
    assert (out / "figures" / "handover-trace.png").stat().st_size > 0


def test_ballhit_one_hit_reaches_the_racket(tmp_path):
    """Real physics: the racket is held and the shuttle hits it; a 'none' model misses it."""
    constant_cnn().save(tmp_path / "cnn.npz")
    result = ecs_live.run_ballhit(tmp_path, trials=1, hits_per_trial=1, seed=2)
    (hit,) = result["records"]
    assert hit["impact_s"] is not None and 1.2 < hit["impact_speed"] < 1.8
    assert hit["impact_s"] > hit["release_s"]
    assert hit["recognized"] == "missed" and result["accuracy"] == 0.0
    assert result["confusion"][hit["side"]]["missed"] == 1 and result["spurious"] == 0
    assert result["trials_info"][0]["reason"] == "ok"


# ------------------------------------------------------------------------------ end to end
# The targets (handover >= 95 % of 20 trials, ball hit >= 96.7 % of 60 hits) are
# measured and reported by `devrobot experiment run experiments/ecs.toml` (results.json,
# report.md), not asserted here: these tests check that the live loops run end to end with a
# real bar-trained CNN in the loop and that what must hold whatever the model says holds.
@pytest.fixture(scope="module")
def bar_model(tmp_path_factory):
    """A CNN trained on in-memory bar recordings of the live tasks' gestures (power and
    tripod, 600 frames per class each, the held baseline)."""
    from devrobot.pipeline.ecs_live_train import train_live_cnn

    return train_live_cnn(tmp_path_factory.mktemp("ecs-live-model"), gestures=(0, 2),
                          samples_per_class=600, seed=1)  # fmt: skip


@pytest.mark.slow
def test_handover_end_to_end_with_the_bar_trained_cnn(bar_model):
    result = ecs_live.run_handover(bar_model, trials=4, seed=1, workers=2)
    assert result["trials"] == 4 and len(result["records"]) == 4
    assert result["crushed"] == 0
    for record in result["records"]:
        assert record["success"] == (record["reason"] == "ok")
        assert record["released"] or not record["dropped"]  # the grasp itself holds the egg
        if record["released"] and not record["released_early"]:
            assert record["in_holder"], record["reason"]  # released into the holder's pinch
    assert 0.0 <= result["success"] <= 1.0


@pytest.mark.slow
def test_ballhit_end_to_end_with_the_bar_trained_cnn(bar_model):
    result = ecs_live.run_ballhit(bar_model, trials=1, hits_per_trial=10, seed=1, workers=1)
    assert result["hits"] == 10 and result["no_impact"] == 0  # every shuttle reaches the head
    recognized = sum(sum(row.values()) for row in result["confusion"].values())
    assert recognized == 10  # one outcome per hit (left, right, other or missed)
    assert 0.0 <= result["accuracy"] <= 1.0
