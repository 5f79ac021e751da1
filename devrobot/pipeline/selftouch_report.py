"""Figures and the Markdown report of self-touch runs (`devrobot evaluate selftouch`,
`devrobot experiment run`), in the layout of the thesis' figures and tables (seed 001 ch. 5-6).

`write_run_figures` draws one run's models (SOM planes and neuron renders, MRF-SOM maps, BAL
curves and hidden layers, backward predictions, filter confusion, complete-model table);
`write_experiment_report` adds the tables over all seeds next to the thesis' numbers.
The renders need pybullet (`devrobot.viz.model_renders`); everything else is numpy/matplotlib.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from devrobot.config import SelfTouchConfig, SessionConfig
from devrobot.data.preprocess import denormalize_joints
from devrobot.icub import SKIN_PARTS, TORSO_MOTORS
from devrobot.io.atomic import atomic_write_text
from devrobot.io.dataset_files import read_dataset
from devrobot.pipeline.reference import THESIS
from devrobot.pipeline.selftouch import (
    CHAINS,
    OUTCOMES,
    SelfTouchModels,
    TouchData,
    bal_targets,
    encode_proprioception,
    load_models,
    touch_data,
)
from devrobot.viz import save_figure

__all__ = [
    "backward_prediction_pairs",
    "format_metrics_tables",
    "write_evaluation_report",
    "write_experiment_report",
    "write_run_figures",
]

Progress = Callable[[str], None]
RENDER_CHAIN = "left_forearm"  # thesis Fig. 5.1 shows the left forearm map
HIDDEN_PART = "left_forearm"  # thesis Figs. 5.7 / 5.8 show the left forearm associator


def _noop(_: str) -> None:
    return None


def _with_torso(arms_deg: np.ndarray) -> np.ndarray:
    """(n, 35) scene motor vectors from (n, 32) arm joints in degrees: torso at 0 (locked)."""
    arms = np.atleast_2d(arms_deg)
    return np.hstack([np.zeros((len(arms), len(TORSO_MOTORS))), arms])


def _base_motors(data: TouchData) -> np.ndarray:
    """(35,) degrees: torso at 0 (locked at rest), arms at the median touch configuration."""
    rows = data.rows("all", touch_only=True)
    return _with_torso(np.median(data.motors[rows] if len(rows) else data.motors, axis=0))[0]


def backward_prediction_pairs(
    models: SelfTouchModels, data: TouchData, part: str = "right_forearm", n: int = 3
) -> tuple[list[tuple[np.ndarray, np.ndarray]], list[str]]:
    """Thesis §5.8: test rows touching `part` (left hand on it first) -> the BAL's backward
    pass from the touch code -> the SOM winners of its reconstruction -> a configuration.

    Returns (original, predicted) (35,) degree pairs and their titles.
    """
    rows = data.rows("test", touch_only=True)
    rows = rows[data.chips[part][rows].any(axis=1)]
    preferred = rows[data.chips["left_hand"][rows].any(axis=1)]
    rows = preferred if len(preferred) else rows
    rows = rows[np.linspace(0, len(rows) - 1, min(n, len(rows))).astype(int)] if len(rows) else rows
    if not len(rows):
        return [], []
    chips = {p: c[rows] for p, c in data.chips.items()}
    code = bal_targets(models.mrfsoms, part, chips, models.bal_encoding)
    reconstruction = models.bals[part].inverse_transform(code)
    predicted = np.zeros((len(rows), 32))
    start = 0
    for chain, columns in CHAINS.items():
        som = models.soms[chain]
        units = som.weights_.shape[0]
        winners = np.argmax(reconstruction[:, start : start + units], axis=1)
        predicted[:, list(columns)] = som.weights_[winners]
        start += units
    originals = _with_torso(data.motors[rows])
    pairs = list(zip(originals, _with_torso(denormalize_joints(predicted, data.ranges))))
    titles = [f"test row {int(r)}: {part.replace('_', ' ')} touched" for r in rows]
    return pairs, titles


def write_run_figures(
    models: SelfTouchModels,
    data: TouchData,
    session: SessionConfig,
    directory: str | Path,
    *,
    renders: bool = True,
    progress: Progress = _noop,
) -> dict[str, Path]:
    """Every figure of one run into `directory`; returns figure name -> path."""
    from devrobot.viz.model_plots import (
        plot_bal_training_curves,
        plot_confusion_matrix,
        plot_hidden_heatmap,
        plot_hidden_variation,
        plot_mrf_som_touch_maps,
        plot_som_weight_planes,
    )
    from devrobot.viz.model_renders import chain_motor_names

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written: dict[str, Path] = {}

    def save(name: str, fig) -> None:
        written[name] = save_figure(fig, directory / f"{name}.png")

    for chain, som in models.soms.items():
        save(f"som_planes_{chain}", plot_som_weight_planes(
            som, chain_motor_names(chain),
            title=f"SOM {chain.replace('_', ' ')}: component planes and U-matrix",
        ))  # fmt: skip
    for kind, mrf in models.mrfsoms.items():
        save(f"mrfsom_{kind}", plot_mrf_som_touch_maps(mrf, f"left_{kind}"))
    for part, bal in models.bals.items():
        save(f"bal_curves_{part}", plot_bal_training_curves(
            bal.history_, planned_epochs=bal.epochs,
            title=f"BAL {part.replace('_', ' ')}: MSE and classification error per epoch",
        ))  # fmt: skip
    rows = data.rows("test", part=HIDDEN_PART)
    if len(rows) and HIDDEN_PART in models.bals:
        code = encode_proprioception(models.soms, data.joints[rows])
        chips = {p: c[rows] for p, c in data.chips.items()}
        target = bal_targets(models.mrfsoms, HIDDEN_PART, chips, models.bal_encoding)
        bal = models.bals[HIDDEN_PART]
        forward, backward = bal.hidden_forward(code), bal.hidden_backward(target)
        label = HIDDEN_PART.replace("_", " ")
        save(
            "bal_hidden_heatmap",
            plot_hidden_heatmap(
                forward, backward, title=f"BAL {label}: hidden activations of 70 test samples"
            ),
        )
        save(
            "bal_hidden_variation",
            plot_hidden_variation(
                forward, backward, title=f"BAL {label}: hidden neurons, least to most varying"
            ),
        )
    if models.filter is not None:
        test = data.rows("test")
        predicted = models.filter.predict(data.joints[test]).astype(bool)
        truth = data.touched[test]
        matrix = np.array([[np.sum(~truth & ~predicted), np.sum(~truth & predicted)],
                           [np.sum(truth & ~predicted), np.sum(truth & predicted)]])  # fmt: skip
        save(
            "filter_confusion",
            plot_confusion_matrix(
                matrix, ["no touch", "touch"], title="Touch filter on the test split"
            ),
        )
    if renders:
        from devrobot.viz.model_renders import plot_backward_predictions, plot_som_neuron_renders

        progress("  rendering SOM neurons and backward predictions (PyBullet offscreen)")
        save("som_neurons", plot_som_neuron_renders(
            session, models.soms[RENDER_CHAIN], RENDER_CHAIN, _base_motors(data), data.ranges,
            max_units=60,
        ))  # fmt: skip
        pairs, titles = backward_prediction_pairs(models, data)
        if pairs:
            save("backward_predictions", plot_backward_predictions(session, pairs, titles))
    return written


# --- tables ------------------------------------------------------------------------------------
def _cell(metrics: dict, key: str, percent: bool) -> str:
    """A number (one run) or mean ± std (over seeds; one seed prints no spread)."""
    value = metrics.get(key)
    if value is None:
        return "–"
    if isinstance(value, dict):
        mean, std, several = value["mean"], value["std"], len(value.get("values", [])) > 1
        if not several:
            return f"{mean:.1%}" if percent else f"{mean:.5f}"
        return f"{mean:.1%} ± {std:.1%}" if percent else f"{mean:.5f} ± {std:.5f}"
    return f"{value:.1%}" if percent else f"{value:.5f}"


def _count(metrics: dict, key: str) -> str:
    value = metrics.get(key)
    if isinstance(value, dict):
        several = len(value.get("values", [])) > 1
        return f"{value['mean']:.1f} ± {value['std']:.1f}" if several else f"{value['mean']:.0f}"
    return "–" if value is None else f"{value}"


def _thesis(key: str, percent: bool) -> str:
    value = THESIS.get(key)
    if value is None:
        return "–"
    return f"{value:.1%}" if percent else f"{value:g}"


def format_metrics_tables(metrics: dict) -> str:
    """The SOM, BAL, filter and complete-model tables in Markdown; `metrics` maps keys to a
    number (one run) or to {"mean", "std", ...} (over seeds)."""
    lines = [
        "### SOM quantization error (thesis Table 5.1)",
        "",
        "| map | QE train | QE test | TE test | thesis train | thesis test |",
        "|---|---|---|---|---|---|",
    ]
    for chain in CHAINS:
        k = f"som.{chain}"
        lines.append(
            f"| {chain.replace('_', ' ')} | {_cell(metrics, k + '.qe_train', False)} | "
            f"{_cell(metrics, k + '.qe_test', False)} | {_cell(metrics, k + '.te_test', False)} "
            f"| {_thesis(k + '.qe_train', False)} | {_thesis(k + '.qe_test', False)} |"
        )
    lines += [
        "",
        "### BAL associators, forward exact-match accuracy (thesis Table 5.2)",
        "",
        "On the rows where the associator's part is touched (the thesis' per-part sets); the "
        "prediction is right when every block it reads out (encoding `thesis`: the touching and "
        "the touched part's MRF-SOM winners; `part`: its own part's) equals the target.",
        "",
        "| associator | train | val | test | epochs | thesis train | thesis test |",
        "|---|---|---|---|---|---|---|",
    ]
    for part in SKIN_PARTS:
        k = f"bal.{part}"
        epochs = metrics.get(k + ".epochs")
        epochs = f"{epochs['mean']:.0f}" if isinstance(epochs, dict) else (epochs or "–")
        lines.append(
            f"| {part.replace('_', ' ')} | {_cell(metrics, k + '.acc_train', True)} | "
            f"{_cell(metrics, k + '.acc_val', True)} | {_cell(metrics, k + '.acc_test', True)} "
            f"| {epochs} | {_thesis(k + '.acc_train', True)} | {_thesis(k + '.acc_test', True)} |"
        )
    lines += [
        "",
        "### Touch filter (thesis §6.2)",
        "",
        "| | train | val | test |",
        "|---|---|---|---|",
        f"| ours | {_cell(metrics, 'filter.acc_train', True)} | "
        f"{_cell(metrics, 'filter.acc_val', True)} | {_cell(metrics, 'filter.acc_test', True)} |",
        "| thesis | 98–99% | | ≈ 90% |",
        "",
        "### Complete model on the test split (thesis Tables 6.1 / 6.2, T0-dumped.data)",
        "",
        "Ground truth: the real touched chips (an MRF-SOM winner whose mask does not hold the "
        "touch is an error). `touch rows` = success on the test rows with a real touch only. "
        'Baselines on the same rows: always answering "no touch", and a 1-nearest-neighbour '
        "lookup of the training rows in normalized joint space.",
        "",
        "| model, scoring | success | touch rows | correct | ghost | missed | other errors |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, prefix, counts in (
        ("complete, strict", "complete", "complete.counts"),
        ("complete, winner's neighbours", "complete", "complete.counts_neighbors"),
        ("1-NN baseline, strict", "baseline.nearest_neighbour",
         "baseline.nearest_neighbour.counts"),
    ):  # fmt: skip
        scoring = "neighbors" if counts.endswith("neighbors") else "strict"
        cells = [_count(metrics, f"{counts}.{name}") for name in OUTCOMES]
        lines.append(
            f"| {label} | {_cell(metrics, f'{prefix}.success_{scoring}', True)} | "
            f"{_cell(metrics, f'{prefix}.touch.success_{scoring}', True)} | "
            + " | ".join(cells)
            + " |"
        )
    lines += [
        f"| no-touch baseline | {_cell(metrics, 'baseline.no_touch.success', True)} | 0% | | | | |",
        "| thesis, strict | 80% | – | 4261 | 823 | 84 | 133 |",
        "| thesis, neighbours | 83% | – | 4383 | 823 | 84 | 11 |",
        "",
        "(The thesis does not say how many of its correct rows had a touch, so its touch-row "
        "success is unknown; its 823 ghosts mean at least 823 of its 5,301 rows had none.)",
    ]
    if "complete.val.success_strict" in metrics:
        lines += [
            "",
            f"Validation split (used to choose settings): complete model "
            f"{_cell(metrics, 'complete.val.success_strict', True)} strict, "
            f"{_cell(metrics, 'complete.val.touch.success_strict', True)} on touch rows.",
        ]
    if "check.complete.success_strict" in metrics:
        lines += [
            "",
            "### Dynamic label check",
            "",
            "The same models on the settled poses of a dynamic (full-physics) random-step "
            f"session of the same seed ({_count(metrics, 'check.rows')} rows, "
            f"{_count(metrics, 'check.touch_rows')} with touch): complete model "
            f"{_cell(metrics, 'check.complete.success_strict', True)} strict, "
            f"{_cell(metrics, 'check.complete.touch.success_strict', True)} on touch rows, "
            f"filter {_cell(metrics, 'check.filter.acc', True)}.",
        ]
    return "\n".join(lines) + "\n"


def _split_section(metrics: dict) -> str:
    """The leakage figures of the split next to those of a random row split."""
    if "split.leak.median_nn_distance" not in metrics:
        return ""
    return "\n".join([
        "### Train / test split",
        "",
        "Rows are split by babbling move (a move's mirror image and exact copies with it), "
        "never by row. Leakage figure: for each test row, its nearest train/val row in "
        "normalized 32-joint space; the same figure for a random row split of the same data "
        "shows what a row split would leak.",
        "",
        "| split | median NN distance | share within 0.005 | median time gap (s) |",
        "|---|---|---|---|",
        f"| by move (ours) | {_cell(metrics, 'split.leak.median_nn_distance', False)} | "
        f"{_cell(metrics, 'split.leak.share_within_0.005', True)} | "
        f"{_cell(metrics, 'split.leak.median_time_gap_s', False)} |",
        f"| random rows | {_cell(metrics, 'split.leak.random_split_median_nn_distance', False)} | "
        f"{_cell(metrics, 'split.leak.random_split_share_within_0.005', True)} | "
        f"{_cell(metrics, 'split.leak.random_split_median_time_gap_s', False)} |",
        "",
    ])  # fmt: skip


def _figure_section(figures: dict[str, Path], base: Path) -> str:
    captions = {
        "som_neurons": "Robot in each SOM neuron's configuration (left forearm map; thesis "
        "Fig. 5.1)",
        "mrfsom_forearm": "Forearm MRF-SOM: each neuron's weights on the skin layout (Fig. 5.2)",
        "mrfsom_hand": "Hand MRF-SOM (Fig. 5.3)",
        "bal_hidden_heatmap": "BAL hidden layer, left forearm (Fig. 5.7)",
        "bal_hidden_variation": "BAL hidden neurons sorted by variation (Fig. 5.8)",
        "backward_predictions": "Original vs configuration predicted from touch (Fig. 5.9)",
        "filter_confusion": "Touch filter confusion matrix",
        "complete_model": "Complete model outcomes per seed (Tables 6.1 / 6.2)",
    }
    lines = ["## Figures", ""]
    for name, path in figures.items():
        caption = captions.get(name)
        if caption is None and name.startswith("som_planes_"):
            caption = f"SOM {name[11:].replace('_', ' ')}: component planes and U-matrix"
        if caption is None and name.startswith("bal_curves_"):
            caption = f"BAL {name[11:].replace('_', ' ')}: training curves (Fig. 5.5)"
        lines += [f"**{caption or name}**", "", f"![{name}]({path.relative_to(base)})", ""]
    return "\n".join(lines)


def _targets_section(targets: dict[str, dict]) -> str:
    lines = ["## Targets (from the thesis' Tables 5.2 / 6.1 and §6.2), mean over seeds", "",
             "| key | mean | target | met |", "|---|---|---|---|"]  # fmt: skip
    for key, row in targets.items():
        target = row["target"]
        if "baseline_mean" in row:
            target = f"{target} (baseline mean {row['baseline_mean']:.1%})"
        lines.append(
            f"| `{key}` | {row['mean']:.1%} | {target} | {'yes' if row['met'] else 'NO'} |"
        )
    return "\n".join(lines) + "\n"


def _complete_model_figure(results: dict, figures_dir: Path) -> Path:
    """Tables 6.1 / 6.2 layout: one row per seed and the mean."""
    from devrobot.viz.model_plots import plot_complete_model_counts

    metrics = results["metrics"]
    rows = []
    for k, seed in enumerate(results["seeds"]):
        row = {"label": f"seed {seed}", "success_std": None}
        row["success"] = metrics["complete.success_strict"]["values"][k]
        for name in OUTCOMES:
            row[name] = metrics[f"complete.counts.{name}"]["values"][k]
        rows.append(row)
    mean_row = {"label": "mean", "success": metrics["complete.success_strict"]["mean"],
                "success_std": metrics["complete.success_strict"]["std"]}  # fmt: skip
    mean_row.update({n: metrics[f"complete.counts.{n}"]["mean"] for n in OUTCOMES})
    return save_figure(
        plot_complete_model_counts(rows + [mean_row], title="Complete model, strict, per seed"),
        figures_dir / "complete_model.png",
    )


def _babbling(config: SelfTouchConfig) -> str:
    session = config.session
    hand = {"none": "rigid hand", "spread": "finger spread articulated", "all": "all fingers"}
    if session.mode == "kinematic":
        what = f"{session.samples:,} kinematic random-step moves (one settled pose each)"
    else:
        what = f"{session.duration:g} s of {session.mode} babbling"
    return f"{what}, {hand[session.torso.hand_joints]}"


def write_experiment_report(
    config: SelfTouchConfig, out: Path, results: dict, *, progress: Progress = _noop
) -> Path:
    """`out/report.md` + `out/figures/`: the tables over seeds and the first seed's figures."""
    first = config.seeds[0]
    seed_dir = out / f"seed-{first}"
    data = touch_data(read_dataset(seed_dir / "dataset"), config.samples)
    models = load_models(seed_dir / "models")
    figures_dir = out / "figures"
    progress(f"report: figures of seed {first} -> {figures_dir}")
    figures = write_run_figures(models, data, config.session, figures_dir, progress=progress)
    metrics = results["metrics"]
    if "complete.success_strict" in metrics:
        figures["complete_model"] = _complete_model_figure(results, figures_dir)
    seconds = metrics.get("seconds.seed", {})
    text = "\n".join([
        f"# Self-touch experiment `{results['name']}`",
        "",
        f"Seeds {results['seeds']}; per seed {_babbling(config)}, "
        f"dataset {metrics.get('data.rows', {}).get('mean', 0):,.0f} rows on average "
        f"({metrics.get('data.touch_rows', {}).get('mean', 0):,.0f} with touch), all models "
        "trained from scratch; numbers are mean ± std over the seeds (population std). "
        f"Seeds took {results['seconds_seeds']:.0f} s of wall time in all (mean "
        f"{seconds.get('mean', 0):.0f} s per seed: babbling, dataset, training, evaluation).",
        "",
        "Complete model: filter → SOMs → BAL associators, scored against the real touched "
        "chips (an MRF-SOM winner whose mask does not hold the touch is an error), on test "
        "moves held out from training, next to two trivial baselines on the same rows (see "
        "`devrobot/pipeline/selftouch.py` for the exact reading of the thesis).",
        "",
        _targets_section(results["targets"]),
        "## Tables",
        "",
        _split_section(metrics),
        format_metrics_tables(metrics),
        "MRF-SOM coverage (share of real touches inside the winner's mask): forearm "
        f"{_cell(metrics, 'mrfsom.forearm.coverage', True)}, hand "
        f"{_cell(metrics, 'mrfsom.hand.coverage', True)}.",
        "",
        _figure_section(figures, out),
    ])  # fmt: skip
    return atomic_write_text(out / "report.md", text)


def write_evaluation_report(
    models: SelfTouchModels,
    data: TouchData,
    metrics: dict,
    out: str | Path,
    session: SessionConfig | None = None,
    *,
    renders: bool = True,
    progress: Progress = _noop,
) -> Path:
    """`devrobot evaluate selftouch`: one run's tables and figures into `out/report.md`."""
    out = Path(out)
    figures = write_run_figures(
        models, data, session or SessionConfig(), out / "figures", renders=renders,
        progress=progress,
    )  # fmt: skip
    text = "\n".join([
        "# Self-touch models: evaluation",
        "",
        f"{metrics['data.rows']:,} dataset rows ({metrics['data.touch_rows']:,} with touch), "
        f"{metrics['data.test_rows']:,} in the test split.",
        "",
        _split_section(metrics),
        format_metrics_tables(metrics),
        _figure_section(figures, out),
    ])  # fmt: skip
    return atomic_write_text(out / "report.md", text)
