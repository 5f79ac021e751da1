"""Report of Cog's hand learners (seed 002 ch. 4): figures and report.md with Tables 4.1-4.3.

Figures (PNG in <out>/figures/, drawn with `devrobot.viz.new_figure`, no pyplot):
fig4-7 hardness inputs per object; fig4-8 the neurons over the input map as they train;
fig4-9 a too-short training (confused neurons); fig4-10 the trained net with the held-out
curls; fig4-11..4-13 slip-net error per epoch for four learning rates, one figure per second
hidden layer (2, 6, 15); fig4-17 RPN weights over a short run for the (ξ, η) grid; fig4-18
the long runs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from devrobot.io.atomic import atomic_write_text
from devrobot.viz import new_figure, save_figure

THESIS_TABLE_4_1 = {2: 1.58, 6: 1.01, 15: 0.65}  # optimal learning rate per second hidden layer
THESIS_TABLE_4_2 = {5: 0.9863, 4: 0.9863, 3: 0.9867, 2: 0.9905, 1: 0.9903, 0: 0.0007,
                    -1: 0.0002, -2: 0.0003, -3: 0.0003, -4: 0.0003, -5: 0.0003}  # fmt: skip
_SWEEP_FIGURES = {"fig4-11": 2, "fig4-12": 6, "fig4-13": 15}


def _scatter_inputs(ax, data: dict, marker: str = "+", label_by: str = "object") -> None:
    names = data[label_by]
    for name in sorted(set(names), key=str):
        sel = [k for k, v in enumerate(names) if v == name]
        ax.scatter(np.asarray(data["dt"])[sel], np.asarray(data["force"])[sel], marker=marker,
                   label=str(name), s=30)  # fmt: skip
    ax.set_xlabel("Δt (samples of 0.14 s)")
    ax.set_ylabel("maximum force (7 bit)")


def _neurons(ax, prototypes, classes=None) -> None:
    p = np.asarray(prototypes)
    ax.plot(p[:, 0], p[:, 1], "o", mfc="none", mec="k", ms=11, mew=2, label="neurons")
    if classes is not None:
        for (x, y), c in zip(p, classes):
            ax.annotate(str(c), (x, y), textcoords="offset points", xytext=(7, 7))


def write_figures(hardness: dict, slip: dict, grasp: dict, directory: Path) -> dict[str, str]:
    """Every figure; returns name -> caption."""
    directory.mkdir(parents=True, exist_ok=True)
    captions = {}

    fig = new_figure(figsize=(6, 4.5))
    ax = fig.add_subplot()
    _scatter_inputs(ax, hardness["train"])
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("Fig. 4-7: competitive learning inputs")
    save_figure(fig, directory / "fig4-7.png")
    captions["fig4-7"] = "Fig. 4-7: the training curls' (Δt, maximum force), per object."

    history = hardness["history"]
    fig = new_figure(figsize=(3.2 * len(history), 3.2))
    for k, (epoch, protos) in enumerate(sorted(history.items(), key=lambda kv: int(kv[0]))):
        ax = fig.add_subplot(1, len(history), k + 1)
        _scatter_inputs(ax, hardness["train"])
        _neurons(ax, protos)
        ax.set_title(f"epoch {epoch}")
    fig.tight_layout()
    save_figure(fig, directory / "fig4-8.png")
    captions["fig4-8"] = "Fig. 4-8: the neurons (o) over the inputs (+) as they train."

    fig = new_figure(figsize=(6, 4.5))
    ax = fig.add_subplot()
    _scatter_inputs(ax, hardness["train"])
    _neurons(ax, hardness["confused_prototypes"], hardness["confused_neuron_class"])
    ax.set_title("Fig. 4-9: a too-short training")
    save_figure(fig, directory / "fig4-9.png")
    captions["fig4-9"] = ("Fig. 4-9: the same inputs after a few epochs from uniform random "
                          "weights: neurons can share a cluster (confused).")  # fmt: skip

    fig = new_figure(figsize=(6, 4.5))
    ax = fig.add_subplot()
    _scatter_inputs(ax, hardness["test"], marker="x")
    _neurons(ax, hardness["prototypes"], hardness["neuron_class"])
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("Fig. 4-10: trained network, held-out curls")
    save_figure(fig, directory / "fig4-10.png")
    captions["fig4-10"] = ("Fig. 4-10: the trained neurons (their compliance class beside "
                           "them) and the held-out curls (x).")  # fmt: skip

    for name, second in _SWEEP_FIGURES.items():
        entries = [e for e in slip["sweep"] if e["second_hidden"] == second]
        if not entries:
            continue
        picks = entries if len(entries) <= 4 else [
            entries[int(round(k))] for k in np.linspace(0, len(entries) - 1, 4)]  # fmt: skip
        fig = new_figure(figsize=(8, 6))
        for k, e in enumerate(picks):
            ax = fig.add_subplot(2, 2, k + 1)
            ax.semilogy(np.arange(1, len(e["history"]) + 1), e["history"])
            ax.axhline(0.006, color="r", lw=0.8, ls="--")
            ax.set_title(f"η = {e['learning_rate']:g}: {e['epochs']} epochs")
            ax.set_xlabel("epoch")
            ax.set_ylabel("sum-squared error")
        fig.suptitle(f"{second} neuron second hidden layer")
        fig.tight_layout()
        save_figure(fig, directory / f"{name}.png")
        captions[name] = (f"{name.replace('fig', 'Fig. ')}: training error of the "
                          f"6-6-{second}-1 slip network for four learning rates (target 0.006 "
                          "dashed).")  # fmt: skip

    for name, runs, title in (("fig4-17", grasp["grid"], "short runs"),
                              ("fig4-18", grasp["long_runs"], "long runs")):  # fmt: skip
        cols = 2
        rows = int(np.ceil(len(runs) / cols))
        fig = new_figure(figsize=(8, 3.2 * rows))
        for k, run in enumerate(runs):
            ax = fig.add_subplot(rows, cols, k + 1)
            w = np.asarray(run["weights"])
            for a in range(w.shape[1]):
                ax.plot(w[:, a], label=f"a{a + 1}")
            ax.set_title(f"ξ = {run['damping']:g}, η = {run['learning_rate']:g}")
            ax.set_xlabel("grasp")
            ax.set_ylabel("synaptic weight")
        fig.axes[0].legend(fontsize=6, ncol=2)
        fig.tight_layout()
        save_figure(fig, directory / f"{name}.png")
        captions[name] = (f"{name.replace('fig', 'Fig. ')}: RPN weights of class "
                          f"{grasp['figure_class'] + 1} over {title} (recorded grasps "
                          "replayed).")  # fmt: skip
    return captions


def _fmt(value, spec: str = ".3f") -> str:
    return "n/a" if value is None else format(value, spec)


def write_cog_report(config, out, results: dict, hardness: dict, slip: dict, grasp: dict,
                     *, progress=lambda line: None) -> Path:  # fmt: skip
    out = Path(out)
    progress(f"report: figures -> {out / 'figures'}")
    captions = write_figures(hardness, slip, grasp, out / "figures")
    h, s, g = results["hardness"], results["slip"], results["grasp"]
    lines = [
        f"# {config.name}: Cog's hand learners (seed 002 ch. 4)", "",
        f"Wall time {results['wall_s']:.0f} s. Targets (issue 14):", "",
        "| key | value | target | met |", "| --- | --- | --- | --- |",
        *[f"| {k} | {_fmt(v['value'])} | {v['target']} | {'yes' if v['met'] else 'no'} |"
          for k, v in results["targets"].items()],
        "", "## Hardness (competitive learning, eq. 4.5)", "",
        "| accuracy | network | 1-NN | majority class |", "| --- | --- | --- | --- |",
        f"| held-out (all) | {_fmt(h['heldout_accuracy'], '.1%')} | "
        f"{_fmt(h['baseline']['nearest_neighbour_accuracy'], '.1%')} | "
        f"{_fmt(h['baseline']['majority_accuracy'], '.1%')} |",
        f"| held-out objects | {_fmt(h['heldout_objects_accuracy'], '.1%')} | | |",
        f"| training objects, other seed | {_fmt(h['heldout_seeds_accuracy'], '.1%')} | | |",
        f"| training curls | {_fmt(h['train_accuracy'], '.1%')} | | |", "",
        f"Neurons used: {hardness['neurons_used']} of {config.competitive.n_neurons}; neuron "
        f"classes {hardness['neuron_class']}; object classes {hardness['object_class']}.", "",
        "## Slip (back-propagation with momentum, eqs. 4.7-4.12)", "",
        f"Trials split whole: {len(slip['trials']['train'])} train, "
        f"{len(slip['trials']['val'])} validation, {len(slip['trials']['test'])} test "
        f"({slip['rows']['train']} / {slip['rows']['val']} / {slip['rows']['test']} input rows); "
        f"{slip['train_patterns']} distinct training patterns "
        f"({slip['conflicting_patterns']} seen with both labels).", "",
        "Table 4.1: learning rate per network, chosen on validation (thesis: fastest "
        "convergence).", "",
        "| second hidden layer | η (here) | validation error | epochs | converged | η (thesis) |",
        "| --- | --- | --- | --- | --- | --- |",
        *[f"| {r['second_hidden']} | {r['learning_rate']:g} | {r['val_error']:.5f} | "
          f"{r['epochs']} | {r['converged']} | {THESIS_TABLE_4_1.get(r['second_hidden'], '')} |"
          for r in slip["table_4_1"]],
        "", f"Detector: 6-6-{slip['chosen']['second_hidden']}-1 at η "
        f"{slip['chosen']['learning_rate']:g}.", "",
        "Table 4.2: outputs on the test trials per input difference.", "",
        "| input difference | rows | slipped? (share) | output | thesis (its sign convention) |",
        "| --- | --- | --- | --- | --- |",
        *[f"| {r['input_difference']} | {r['rows']} | {'yes' if r['slipped'] else 'no'} "
          f"({r['slipped_share']:.2f}) | {r['output']:.4f} | "
          f"{THESIS_TABLE_4_2.get(r['input_difference'], '')} |" for r in slip["table_4_2"]],
        "", f"Test accuracy {_fmt(s['test_accuracy'], '.1%')} (1-NN "
        f"{_fmt(s['baseline']['nearest_neighbour_accuracy'], '.1%')}, majority "
        f"{_fmt(s['baseline']['majority_accuracy'], '.1%')}).", "",
        "## Grasp (classified RPN, Fig. 4-15)", "",
        f"η = {config.grasp.learning_rate:g}, ξ = {config.grasp.damping:g}, "
        f"{config.grasp.learning_trials} learning grasps per class with the simulator in the "
        f"loop, then {config.grasp.test_trials} test grasps on new seeds.", "",
        "Table 4.3: successful grasps after learning (stable through the hold test, not "
        "crushed).", "",
        "| H(x) | a(n) | successful / trials | crushed |", "| --- | --- | --- | --- |",
        *[f"| {r['class'] + 1} | {r['action'] + 1} | {r['successful']}/{r['trials']} | "
          f"{r.get('crushed', 0)} |"
          for r in grasp["table_4_3"]],
        "", f"Success after learning {g['success_after_learning']['mean']:.1%} ± "
        f"{g['success_after_learning']['std']:.1%} over classes "
        f"(random action {g['baseline']['random_action_success']:.1%}). The reward's "
        "S(x) on failed minus successful learning grasps: "
        f"{_fmt(g.get('slip_output_failed_minus_successful'))} (must be > 0 for the RPN to "
        "learn the stable actions).", "",
        "## Figures", "",
        *[f"![{name}](figures/{name}.png)\n\n{caption}\n" for name, caption in captions.items()],
    ]  # fmt: skip
    return atomic_write_text(out / "report.md", "\n".join(lines) + "\n")


def plot_rpn_curves(runs: list[dict], path: Path) -> Path:
    """RPN weights per grasp, one panel per hardness class (`cog grasp-learn`)."""
    cols = min(3, len(runs))
    rows = int(np.ceil(len(runs) / cols))
    fig = new_figure(figsize=(4 * cols, 3 * rows))
    for k, run in enumerate(runs):
        ax = fig.add_subplot(rows, cols, k + 1)
        w = np.asarray(run["weights"])
        for a in range(w.shape[1]):
            ax.plot(w[:, a], label=f"a{a + 1}")
        ax.set_title(f"H(x) = {run['class'] + 1}: success {run['success']:.0%}")
        ax.set_xlabel("grasp")
        ax.set_ylabel("synaptic weight")
    fig.axes[0].legend(fontsize=6, ncol=2)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    return save_figure(fig, path)
