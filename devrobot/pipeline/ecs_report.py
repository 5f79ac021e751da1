"""The ECS experiment's report.md and figures (seed 003 Figs. 8a, 8b, 10) from results.json."""

from __future__ import annotations

from pathlib import Path

from devrobot.config import ECSExperimentConfig
from devrobot.io.atomic import atomic_write_text

__all__ = ["write_ecs_report"]

MODEL_NAMES = {"cnn.swf": "CNN w/ SWF (15x33)", "cnn.noswf": "CNN w/o SWF (15x19)",
               "qda": "QDA w/o SWF (15x19)", "cnn.swf_only": "CNN, SWF only (15x14)"}  # fmt: skip


def _pct(value) -> str:
    return "n/a" if value is None else f"{100 * value:.2f} %"


def _p(value) -> str:
    return "n/a" if value is None else f"{value:.2g}"


def write_figures(results: dict, figures: Path) -> dict[str, str]:
    """Fig. 10 (per scheme: the CNN w/ SWF's first-fold confusion, as the paper), Fig. 8a,
    Fig. 8b; returns name -> file name."""
    from devrobot.viz import save_figure
    from devrobot.viz.ecs_plots import (
        plot_ecs_confusion,
        plot_model_comparison,
        plot_swf_comparison,
    )

    figures.mkdir(parents=True, exist_ok=True)
    comparison = results["comparison"]
    written = {}
    for scheme, block in comparison["schemes"].items():
        model = block["models"].get("cnn.swf")
        if model is None:
            continue
        name = f"fig10-confusion-{scheme}.png"
        n = sum(map(sum, model["confusion_first_fold"]))
        fig = plot_ecs_confusion(model["confusion_first_fold"],
                                 title=f"CNN w/ SWF, {scheme} CV, first fold ({n:,} frames, "
                                 f"{100 * model['folds'][0]['accuracy']:.1f} %)")  # fmt: skip
        save_figure(fig, figures / name)
        written[f"fig10_{scheme}"] = name
    save_figure(plot_model_comparison(comparison), figures / "fig8a-cnn-vs-qda.png")
    written["fig8a"] = "fig8a-cnn-vs-qda.png"
    save_figure(plot_swf_comparison(comparison), figures / "fig8b-swf.png")
    written["fig8b"] = "fig8b-swf.png"
    return written


def write_ecs_report(config: ECSExperimentConfig, out: Path, results: dict) -> Path:
    """report.md beside results.json, with every figure and the paper's numbers."""
    figures = write_figures(results, out / "figures")
    comparison = results["comparison"]
    schemes = list(comparison["schemes"])
    paper = results["paper"]
    lines = [
        f"# ECS experiment `{results['name']}` (seed 003: GTac hand, 9 extrinsic contact states)",
        "",
        f"{results['dataset']['frames']:,} labelled 150 Hz frames of "
        f"{results['dataset']['trials']} stimulus trials in {results['dataset']['recordings']} "
        f"recordings ({config.gestures} gestures x 9 classes x {config.samples_per_class} "
        f"frames per class requested); {config.folds}-fold cross-validation, CNN {config.epochs} "
        f"epochs, batch {config.batch_size}, Adam 0.001; seed {config.seed}. Wall time "
        f"{results['wall_s']:.0f} s (comparison {results.get('comparison_seconds') or 0:.0f} s).",
        "",
        "Two cross-validations on the same frames: **shuffled** (five equal pieces after "
        "randomization, the paper's protocol: frames 6.7 ms apart from one trial land in train "
        "and test) and **grouped** (five folds grouped by stimulus trial: no trial in both; the "
        "number a user can trust). Beside each accuracy the majority-class and 1-NN baselines of "
        "the same folds.",
        "",
        "## Accuracy (mean over folds)",
        "",
        "| model | " + " | ".join(f"{s} | majority | 1-NN" for s in schemes) + " | paper |",
        "| --- | " + " | ".join("--- | --- | ---" for _ in schemes) + " | --- |",
    ]
    for key, label in MODEL_NAMES.items():
        cells = []
        for s in schemes:
            model = comparison["schemes"][s]["models"].get(key)
            if model is None:
                cells.append("n/a | n/a | n/a")
                continue
            cells.append(f"{_pct(model['accuracy_mean'])} ± {100 * model['accuracy_std']:.2f} | "
                         f"{_pct(model.get('majority_mean'))} | "
                         f"{_pct(model.get('nearest_neighbour_mean'))}")  # fmt: skip
        lines.append(f"| {label} | " + " | ".join(cells) +
                     f" | {_pct(paper.get(key + '.acc_shuffled'))} |")  # fmt: skip
    lines += [
        "",
        "## SWF and CNN vs QDA (Fig. 8)",
        "",
        "| quantity | " + " | ".join(schemes) + " | paper (shuffled) |",
        "| --- | " + " | ".join("---" for _ in schemes) + " | --- |",
    ]
    rows = [
        ("SWF error reduction 1 - E_swf / E_noswf",
         lambda b: _pct(b["comparisons"].get("swf_error_reduction")),
         _pct(paper["swf.error_reduction"])),
        ("ANOVA p, accuracy, w/ vs w/o SWF",
         lambda b: _p(b["comparisons"].get("swf_vs_noswf", {}).get("accuracy", {}).get("p")),
         _p(paper["swf_vs_noswf.p_accuracy_shuffled"])),
        ("ANOVA p, loss, w/ vs w/o SWF",
         lambda b: _p(b["comparisons"].get("swf_vs_noswf", {}).get("loss", {}).get("p")),
         "1.7e-04"),
        ("ANOVA p, accuracy, CNN vs QDA (w/o SWF)",
         lambda b: _p(b["comparisons"].get("cnn_vs_qda", {}).get("accuracy", {}).get("p")),
         _p(paper["cnn_vs_qda.p_accuracy_shuffled"])),
        ("ANOVA p, precision, CNN vs QDA",
         lambda b: _p(b["comparisons"].get("cnn_vs_qda", {}).get("precision_macro", {}).get("p")),
         "7.6e-12"),
    ]  # fmt: skip
    for label, cell, theirs in rows:
        values = [cell(comparison["schemes"][s]) for s in schemes]
        lines.append(f"| {label} | " + " | ".join(values) + f" | {theirs} |")
    params = (results.get("cnn.swf.params"), results.get("cnn.noswf.params"))
    lines += [
        "",
        f"Trainable parameters: {params[0]} with SWF, {params[1]} without (paper 2985 / 2121).",
        "",
        f"![Fig. 8a]({'figures/' + figures['fig8a']})",
        "",
        f"![Fig. 8b]({'figures/' + figures['fig8b']})",
        "",
        "## Per class (CNN w/ SWF, mean over folds)",
        "",
        "| class | frames | trials | " + " | ".join(f"{s} precision | {s} recall" for s in schemes)
        + " |",
        "| --- | --- | --- | " + " | ".join("--- | ---" for _ in schemes) + " |",
    ]  # fmt: skip
    classes = comparison["classes"]
    for k, name in enumerate(classes):
        cells = []
        for s in schemes:
            model = comparison["schemes"][s]["models"].get("cnn.swf", {})
            p = (model.get("precision_per_class") or [None] * 9)[k]
            r = (model.get("recall_per_class") or [None] * 9)[k]
            cells.append(f"{_pct(p)} | {_pct(r)}")
        counts = f"{results['frames_per_class'][name]:,} | {results['trials_per_class'][name]}"
        lines.append(f"| {name} | {counts} | " + " | ".join(cells) + " |")
    lines += ["", "## Confusion matrices (Fig. 10: CNN w/ SWF, first fold)", ""]
    for s in schemes:
        if f"fig10_{s}" in figures:
            lines += [f"![Fig. 10, {s}](figures/{figures[f'fig10_{s}']})", ""]
    lines += ["## Live tasks with the final CNN (trained on every frame)", ""]
    for task, key, label, target in (("handover", "success", "handover of the egg", "≥ 95 %"),
                                     ("ballhit", "accuracy", "ball-hit recognition",
                                      "96.7 % over 60 hits")):  # fmt: skip
        block = results["live"].get(task, {})
        if block.get("available"):
            lines.append(f"- {label}: {key} **{_pct(block.get(key))}** (target / paper {target})")
        else:
            lines.append(f"- {label}: **not run** — {block.get('reason', 'not available')}; "
                         f"target / paper {target}")  # fmt: skip
    lines += ["", "## Targets (issue 11)", "", "| key | value | target | met |",
              "| --- | --- | --- | --- |"]  # fmt: skip
    for key, t in results["targets"].items():
        met = "n/a" if t["met"] is None else ("yes" if t["met"] else "no")
        lines.append(f"| `{key}` | {_pct(t['value'])} | {t['target']} | {met} |")
    lines += [
        "",
        "## Size and how to run the paper's",
        "",
        "This run's size is the default of `experiments/ecs.toml`, chosen to finish in about 15 "
        "minutes on 2 cores. The paper recorded 6500 frames per class and gesture (4 gestures, "
        "234,000 frames): `samples_per_class = 6500` in a copy of `experiments/ecs.toml`, then "
        "`devrobot experiment run that.toml --out runs/ecs-paper` (the CNN folds train side by "
        "side in one TensorFlow graph; see benchmarks/README.md for the training speed).",
        "",
    ]
    return atomic_write_text(out / "report.md", "\n".join(lines))
