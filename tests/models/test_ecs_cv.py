"""Shuffled vs trial-grouped cross-validation of the ECS classifiers: no trial in both parts of a
grouped fold, grouped CV harder than shuffled when trials carry their own offsets, the whole
comparison end to end on a small synthetic set, and its figures."""

from __future__ import annotations

import json

import numpy as np
import pytest
from ecs_synthetic import synthetic_dataset

from devrobot.models.ecs_cv import (
    CONFIGS,
    ModelConfig,
    check_no_leakage,
    compare,
    error_reduction,
    flat_results,
    fold_indices,
    to_jsonable,
    trial_groups,
)
from devrobot.viz.ecs_plots import (
    plot_ecs_confusion,
    plot_model_comparison,
    plot_swf_comparison,
    stars,
)

QDA_ONLY = (ModelConfig("qda", "qda", "noswf"),)


@pytest.fixture(scope="module")
def offset_data():
    """Trials with strong trial-specific offsets (a different grip per trial)."""
    return synthetic_dataset(seed=2, recordings=2, trials_per_class=3, trial_frames=(20, 30),
                             trial_offset=1.0)  # fmt: skip


def test_trial_groups_combine_recording_and_trial():
    groups = trial_groups([0, 0, 1, 0, 1], recordings=["a", "a", "a", "b", "b"])
    assert groups.tolist() == [0, 0, 1, 2, 3]  # trial 0 of "a" and of "b" are different trials
    with pytest.raises(ValueError, match="2 recording ids for 3 trial ids"):
        trial_groups([0, 1, 2], recordings=["a", "b"])


def test_grouped_folds_never_split_a_trial(offset_data):
    _, labels, trials, recordings = offset_data
    groups = trial_groups(trials, recordings)
    splits = fold_indices(labels, groups, "grouped", folds=5, seed=3)
    assert len(splits) == 5
    tested = np.concatenate([test for _, test in splits])
    assert np.array_equal(np.sort(tested), np.arange(labels.size))  # every frame tested once
    for k, (train, test) in enumerate(splits):
        straddling = set(groups[train].tolist()) & set(groups[test].tolist())
        assert not straddling, f"fold {k}: trials {sorted(straddling)[:5]} in train and test"
        assert np.intersect1d(train, test).size == 0
    # the shuffled protocol does split trials: that is what the grouped scheme is for
    shuffled = fold_indices(labels, groups, "shuffled", folds=5, seed=3)
    assert any(np.intersect1d(groups[tr], groups[te]).size for tr, te in shuffled)
    with pytest.raises(ValueError, match="has frames in both the training and the test part"):
        check_no_leakage(shuffled, groups)
    with pytest.raises(ValueError, match="too few for 5 trial-grouped folds"):
        fold_indices(labels[:10], np.zeros(10, dtype=int), "grouped")
    with pytest.raises(ValueError, match="scheme must be one of"):
        fold_indices(labels, groups, "random")


def test_grouped_cv_is_harder_than_shuffled_with_trial_offsets(offset_data):
    frames, labels, trials, recordings = offset_data
    result = compare(frames, labels, trials, recordings, configs=QDA_ONLY, folds=3, seed=1)
    shuffled = result["schemes"]["shuffled"]["models"]["qda"]
    grouped = result["schemes"]["grouped"]["models"]["qda"]
    # frames of a seen trial are easy; unseen trials with their own offsets are not
    assert shuffled["accuracy_mean"] > grouped["accuracy_mean"] + 0.2
    assert shuffled["nearest_neighbour_mean"] > grouped["nearest_neighbour_mean"] + 0.2
    assert shuffled["nearest_neighbour_mean"] > 0.9  # near-copies in the training part
    for block in (shuffled, grouped):
        assert 0.0 < block["majority_mean"] < 0.25  # 9 roughly balanced classes


@pytest.fixture(scope="module")
def comparison():
    frames, labels, trials, recordings = synthetic_dataset(
        seed=4, recordings=1, trials_per_class=3, trial_frames=(24, 32), trial_offset=0.2
    )
    configs = tuple(c for c in CONFIGS if c.name in ("cnn.swf", "cnn.noswf", "qda"))
    calls = []
    # one scheme and 2 folds keep it to 4 CNN fits (a few seconds each on a busy machine); the
    # slow test below runs both schemes, 5 folds, every configuration
    result = compare(frames, labels, trials, recordings, configs=configs, schemes=("grouped",),
                     folds=2, seed=0, epochs=1, batch_size=32,
                     progress=lambda d, t: calls.append((d, t)))  # fmt: skip
    shuffled_qda = compare(frames, labels, trials, recordings, configs=QDA_ONLY,
                           schemes=("shuffled",), folds=2, seed=0)  # fmt: skip
    result["schemes"]["shuffled"] = shuffled_qda["schemes"]["shuffled"]
    return result, labels, calls


def test_comparison_end_to_end(comparison):
    result, labels, calls = comparison
    assert calls[-1] == (6, 6) and [d for d, _ in calls] == list(range(1, 7))
    assert sum(result["frames_per_class"].values()) == result["n_frames"] == labels.size
    assert set(result["schemes"]) == {"shuffled", "grouped"}
    for scheme, block in result["schemes"].items():
        assert sum(block["test_sizes"]) == labels.size
        for res in block["models"].values():
            assert len(res["folds"]) == 2 and len(res["accuracy_per_fold"]) == 2
            total = np.array(res["confusion_total"])
            assert total.shape == (9, 9) and total.sum() == labels.size
            # the confusion rows are the true classes
            np.testing.assert_array_equal(total.sum(axis=1), np.bincount(labels, minlength=9))
            acc = np.trace(total) / total.sum()
            np.testing.assert_allclose(acc, np.average(res["accuracy_per_fold"],
                                                       weights=block["test_sizes"]))  # fmt: skip
            assert len(res["precision_per_class"]) == len(res["recall_per_class"]) == 9
            assert res["loss_mean"] > 0 and np.isfinite(res["accuracy_ci95"])
        assert block["models"]["qda"]["input_shape"] == [15, 19]
        if scheme == "shuffled":
            continue
        assert block["models"]["cnn.swf"]["params"] == 2985
        assert block["models"]["cnn.noswf"]["params"] == 2121
        assert block["models"]["cnn.swf"]["input_shape"] == [15, 33]
        comparisons = block["comparisons"]
        for test in ("cnn_vs_qda", "swf_vs_noswf"):
            p = comparisons[test]["accuracy"]["p"]
            assert p is None or np.isnan(p) or 0.0 <= p <= 1.0
        swf = block["models"]["cnn.swf"]["accuracy_mean"]
        noswf = block["models"]["cnn.noswf"]["accuracy_mean"]
        np.testing.assert_allclose(comparisons["swf_error_reduction"], error_reduction(swf, noswf))
    flat = flat_results(result)
    for key in ("cnn.swf.acc_grouped", "cnn.noswf.acc_grouped", "qda.acc_shuffled",
                "qda.acc_grouped", "swf.error_reduction_grouped", "qda.nearest_neighbour_grouped",
                "cnn.swf.majority_grouped", "swf_vs_noswf.p_accuracy_grouped"):  # fmt: skip
        assert key in flat, key
    assert flat["cnn.swf.params"] == 2985 and flat["cnn.noswf.params"] == 2121
    json.dumps(to_jsonable(result), allow_nan=False)  # results.json-ready


def test_error_reduction_and_stars():
    np.testing.assert_allclose(error_reduction(0.996, 0.994), 1 - 0.004 / 0.006)
    assert np.isnan(error_reduction(1.0, 1.0))
    assert [stars(p) for p in (1e-4, 5e-3, 0.05, 0.5, None)] == ["***", "**", "*", "n.s.", "n/a"]


def test_figures(comparison, tmp_path):
    from devrobot.viz import save_figure

    result, _, _ = comparison
    grouped = {"schemes": {"grouped": result["schemes"]["grouped"]}}
    block = grouped["schemes"]["grouped"]["models"]["cnn.swf"]
    figures = {
        "confusion": plot_ecs_confusion(block["confusion_first_fold"]),
        "fig8a": plot_model_comparison(grouped),
        "fig8b": plot_swf_comparison(grouped),
    }
    assert len(figures["fig8a"].axes) == 1 and len(figures["fig8b"].axes) == 2
    for name, fig in figures.items():
        assert save_figure(fig, tmp_path / f"{name}.png").stat().st_size > 5000
    with pytest.raises(ValueError, match="9x9"):
        plot_ecs_confusion(np.zeros((3, 3)))
    partial = {"schemes": {"grouped": {"models": {"qda": block}, "comparisons": {}}}}
    with pytest.raises(ValueError, match=r"lack \['cnn.noswf'\]"):
        plot_model_comparison(partial)


@pytest.mark.slow
def test_full_comparison_five_folds_every_config():
    frames, labels, trials, recordings = synthetic_dataset(seed=7, recordings=2,
                                                           trials_per_class=5)  # fmt: skip
    result = compare(frames, labels, trials, recordings, folds=5, seed=0, epochs=3)
    flat = flat_results(result)
    assert flat["cnn.swf_only.params"] == 1833  # the SWF-only input, 15 x 14
    assert flat["cnn.swf.params"] == 2985 and "swf.error_reduction" in flat
    for name in ("cnn.swf", "cnn.noswf", "qda"):
        assert f"{name}.acc_shuffled" in flat and f"{name}.acc_grouped" in flat
    figures = (plot_model_comparison(result), plot_swf_comparison(result))
    assert len(figures[0].axes) == 2 and len(figures[1].axes) == 4
    for scheme in ("shuffled", "grouped"):
        models = result["schemes"][scheme]["models"]
        assert set(models) == {c.name for c in CONFIGS}
        assert models["cnn.swf"]["accuracy_mean"] > models["cnn.swf"]["majority_mean"] + 0.3
