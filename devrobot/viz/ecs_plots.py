"""Figures of the ECS comparison (seed 003) from ``devrobot.models.ecs_cv.compare`` results.

- `plot_ecs_confusion`: Fig. 10, the confusion matrix of one model's validation frames (true
  rows, predicted columns, counts with each row's share), e.g. the first fold of the CNN with
  SWF as the paper shows, or all folds summed;
- `plot_model_comparison`: Fig. 8a, precision / recall / accuracy of the CNN vs QDA (both
  without SWF), mean over the folds with 95 % CI whiskers and the one-way ANOVA stars, one panel
  per CV scheme (shuffled as the paper, trial-grouped), the majority-class and 1-NN baselines
  of the same folds marked on the accuracy bars;
- `plot_swf_comparison`: Fig. 8b, the error rates (100 % - value) of precision / recall /
  accuracy and the categorical cross-entropy, CNN with vs without SWF, same layout.

Stars as in the paper: * p < 0.1, ** p < 0.01, *** p < 0.001 ("n.s." otherwise, "n/a" when
the test is undefined). No pybullet, no pyplot (``devrobot.viz.new_figure``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from devrobot.data.ecs_features import ECS_CLASSES
from devrobot.viz import new_figure
from devrobot.viz.model_plots import plot_confusion_matrix

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["plot_ecs_confusion", "plot_model_comparison", "plot_swf_comparison", "stars"]

CLASS_LABELS = ("forward", "backward", "left", "right", "none", "pull", "push", "twist CW",
                "twist CCW")  # fmt: skip
METRICS = (("precision_macro", "precision"), ("recall_macro", "recall"), ("accuracy", "accuracy"))
SCHEME_TITLES = {"shuffled": "shuffled 5-fold CV (paper)", "grouped": "trial-grouped 5-fold CV"}


def stars(p: float | None) -> str:
    """The paper's significance marks for an ANOVA p-value."""
    if p is None or not math.isfinite(p):
        return "n/a"
    if p < 0.001:
        return "***"
    if p < 0.01:
        return "**"
    if p < 0.1:
        return "*"
    return "n.s."


def plot_ecs_confusion(matrix, *, title: str = "ECS confusion matrix (CNN w/ SWF)") -> Figure:
    """Fig. 10: a (9, 9) confusion matrix of counts, true rows x predicted columns."""
    matrix = np.asarray(matrix)
    if matrix.shape != (len(ECS_CLASSES), len(ECS_CLASSES)):
        raise ValueError(f"ECS confusion matrix must be 9x9, got {matrix.shape}")
    return plot_confusion_matrix(matrix, CLASS_LABELS, title=title)


def _fold_values(model: Mapping[str, Any], key: str, error: bool) -> np.ndarray:
    values = np.array([fold[key] for fold in model["folds"]], dtype=float)
    if error:
        values = 1.0 - values
    return values * (100.0 if key != "loss" else 1.0)


def _mean_ci(values: np.ndarray) -> tuple[float, float]:
    from scipy import stats

    if values.size < 2:
        return float(values.mean()), 0.0
    half = stats.t.ppf(0.975, values.size - 1) * values.std(ddof=1) / math.sqrt(values.size)
    return float(values.mean()), float(half)


def _bars(
    ax: Axes,
    models: Sequence[tuple[str, Mapping[str, Any]]],
    metrics: Sequence[tuple[str, str]],
    tests: Mapping[str, Any],
    *,
    error: bool,
) -> None:
    """Grouped bars, one group per metric and one bar per model, with CI whiskers and stars."""
    width = 0.8 / len(models)
    x = np.arange(len(metrics))
    tops = np.zeros(len(metrics))
    for k, (label, model) in enumerate(models):
        stats = [_mean_ci(_fold_values(model, key, error)) for key, _ in metrics]
        means = np.array([m for m, _ in stats])
        halves = np.array([h for _, h in stats])
        offset = (k - (len(models) - 1) / 2) * width
        ax.bar(x + offset, means, width, yerr=halves, capsize=3, label=label)
        tops = np.maximum(tops, means + halves)
    span = max(float(tops.max()), 1e-9)
    for j, (key, _) in enumerate(metrics):
        p = tests.get(key, {}).get("p")
        ax.text(x[j], tops[j] + 0.03 * span, stars(p), ha="center", va="bottom", fontsize=9)
    ax.set_xticks(x, [name for _, name in metrics])
    ax.set_ylim(0, span * 1.2)


def _baseline_marks(ax: Axes, model: Mapping[str, Any], x: float, error: bool) -> None:
    for key, style, label in (("majority_mean", "k--", "majority class"),
                              ("nearest_neighbour_mean", "k:", "1-NN")):  # fmt: skip
        if key in model:
            value = 100.0 * ((1.0 - model[key]) if error else model[key])
            ax.plot([x - 0.45, x + 0.45], [value, value], style, lw=1.2, label=label)


def _schemes(result: Mapping[str, Any]) -> list[str]:
    schemes = list(result.get("schemes", {}))
    if not schemes:
        raise ValueError("the comparison result holds no CV scheme")
    return schemes


def _need(block: Mapping[str, Any], names: Sequence[str], scheme: str) -> None:
    missing = [n for n in names if n not in block["models"]]
    if missing:
        raise ValueError(f"{scheme} results lack {missing} (run compare with those configs)")


def plot_model_comparison(result: Mapping[str, Any]) -> Figure:
    """Fig. 8a: CNN vs QDA (inputs without SWF) per CV scheme."""
    schemes = _schemes(result)
    fig = new_figure(figsize=(4.6 * len(schemes), 4.0), layout="constrained")
    axes = fig.subplots(1, len(schemes), squeeze=False)[0]
    for ax, scheme in zip(axes, schemes):
        block = result["schemes"][scheme]
        _need(block, ("cnn.noswf", "qda"), scheme)
        models = [("CNN", block["models"]["cnn.noswf"]), ("QDA", block["models"]["qda"])]
        tests = block["comparisons"].get("cnn_vs_qda", {})
        _bars(ax, models, METRICS, tests, error=False)
        _baseline_marks(ax, block["models"]["cnn.noswf"], 2.0, error=False)
        ax.set_ylim(0, 112)
        ax.set_ylabel("%")
        ax.set_title(SCHEME_TITLES.get(scheme, scheme), fontsize=10)
        ax.legend(fontsize=8, loc="lower left")
    fig.suptitle("CNN vs QDA, inputs w/o SWF (mean over folds, 95 % CI)", fontsize=11)
    return fig


def plot_swf_comparison(result: Mapping[str, Any]) -> Figure:
    """Fig. 8b: error rates and cross-entropy of the CNN with vs without SWF per CV scheme."""
    schemes = _schemes(result)
    fig = new_figure(figsize=(4.8 * len(schemes), 6.4), layout="constrained")
    axes = fig.subplots(2, len(schemes), squeeze=False, height_ratios=(2, 1))
    for col, scheme in enumerate(schemes):
        block = result["schemes"][scheme]
        _need(block, ("cnn.swf", "cnn.noswf"), scheme)
        models = [("w/ SWF", block["models"]["cnn.swf"]),
                  ("w/o SWF", block["models"]["cnn.noswf"])]  # fmt: skip
        tests = block["comparisons"].get("swf_vs_noswf", {})
        top, bottom = axes[0, col], axes[1, col]
        _bars(top, models, METRICS, tests, error=True)
        reduction = block["comparisons"].get("swf_error_reduction")
        text = (
            "n/a"
            if reduction is None or not math.isfinite(reduction)
            else f"{100 * reduction:.0f} %"
        )
        top.set_ylabel("error rate (%)")
        top.set_title(f"{SCHEME_TITLES.get(scheme, scheme)}\nerror reduction {text}", fontsize=10)
        top.legend(fontsize=8)
        _bars(bottom, models, (("loss", "categorical cross-entropy"),), tests, error=False)
        bottom.set_ylabel("loss")
    fig.suptitle("CNN w/ vs w/o SWF (mean over folds, 95 % CI)", fontsize=11)
    return fig
