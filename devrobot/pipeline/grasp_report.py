"""Figures and the Markdown report of the grasp-learning experiment (seed 004), written by
`devrobot.pipeline.grasp_experiment.run_grasp_experiment` at its end.

Everything is drawn from the experiment's own files: `results.json` (passed in), the trial
files under `<out>/trials/<stage>/` and `<out>/evolution/curve.json`. Nothing in the text is
written ahead of the numbers: every sentence about an outcome is chosen by comparing them.

Figures (`<out>/figures/`, seed 004's layout where the paper has one):

    firing_per_cycle    Fig. 8: motor neurons firing randomly / by themselves per cycle
    weights_initial     Fig. 7: initial hiddenField -> motorField weights
    weights_over_time   Fig. 10: the same weights at the snapshot cycles of one trial
    object_bars         grasp success and holding force per object and stage
    evolution_curve     best and mean fitness per generation
    robustness          the evolved specification on the intact vs the changed hands
    typical_run         Fig. 4: one trial replayed, rendered at its moments (pybullet)
    grasped_objects     Fig. 11: each object's first trial at the end of its holding test

The renders replay the trial in physics (a few seconds per object); `renders=False` leaves them
out, and the rest needs no pybullet.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from devrobot.config import GraspExperimentConfig
from devrobot.io.atomic import atomic_write_text
from devrobot.viz import save_figure
from devrobot.viz.grasp_renders import RENDER_SIZE

if TYPE_CHECKING:
    from devrobot.pipeline.grasp import Trial

__all__ = [
    "STAGE_LABELS",
    "Replay",
    "expected_metric_keys",
    "format_metrics_table",
    "limiting_factors",
    "load_figure_trials",
    "load_stage",
    "replay_frames",
    "trial_diagnostics",
    "write_grasp_figures",
    "write_grasp_report",
]

Progress = Callable[[str], None]
STAGE_LABELS = {
    "before": "before learning",
    "after": "after learning",
    "evolved": "evolved",
    "evolved_heldout": "evolved, held-out",
}
"""The stages of the per-object bars, in order (the robustness stages have their own figure)."""
FIGURE_STAGES = ("before", "after", "evolved")  # the trials whose records the figures read
CHANGE_LABELS = {
    "pads_disabled": "pads dead",
    "weak_motor": "weak motor",
    "friction_covering": "friction covering",
}


def _noop(_: str) -> None:
    return None


# --- inputs ------------------------------------------------------------------------------------
def load_stage(out: Path, stage: str, objects: Sequence[str], seeds: Sequence[int]) -> list[dict]:
    """The stage's trial results present under `out/trials/<stage>/`, objects x seeds order."""
    found = []
    for name in objects:
        for seed in seeds:
            path = Path(out) / "trials" / stage / f"{name}-{seed}.json"
            if path.exists():
                found.append(json.loads(path.read_text()))
    return found


def load_figure_trials(config: GraspExperimentConfig, out: Path) -> dict[str, list[dict]]:
    """The trials of `FIGURE_STAGES` (the scoring objects x seeds) found under `out`."""
    return {stage: load_stage(out, stage, config.objects, config.seeds) for stage in FIGURE_STAGES}


def _change_names(metrics: dict) -> list[str]:
    """The morphology changes of the results (`robustness.<change>.success`)."""
    return [
        k.split(".")[1] for k in metrics if k.startswith("robustness.") and k.endswith(".success")
    ]


def _change_label(config: GraspExperimentConfig, name: str) -> str:
    rb = config.robustness
    detail = {
        "pads_disabled": ", ".join(rb.disabled_pads),
        "weak_motor": f"{rb.weak_servo} at {rb.weak_factor:.0%}",
        "friction_covering": f"friction {rb.friction:g}",
    }.get(name)
    label = CHANGE_LABELS.get(name, name.replace("_", " "))
    return f"{label}\n({detail})" if detail else label


# --- numbers from the trials -------------------------------------------------------------------
def trial_diagnostics(trials: Sequence[dict], config: GraspExperimentConfig) -> dict | None:
    """Why holds fail, from the per-cycle records of `trials` (None: no records).

    Returns counts over the trials: `trials`, `held` (success), `enclosed` (>= min_fingers
    fingers on the object at the cycle the hold is judged), `enclosed_not_held` (enclosed, yet
    the object moved more than hold_tolerance), `ever_enclosed` (min_fingers reached at any
    cycle with the object present), and `max_fingers` (list: the most fingers on the object in
    each trial), `judged_at` (the judging cycle, None without a holding test)."""
    s = config.schedule
    with_records = [t for t in trials if t.get("records")]
    if not with_records:
        return None
    judged_at = s.hold_end - 1 if s.tilt_cycle else None
    out = {
        "trials": len(with_records),
        "held": 0,
        "enclosed": 0,
        "enclosed_not_held": 0,
        "ever_enclosed": 0,
        "max_fingers": [],
        "judged_at": judged_at,
    }
    for t in with_records:
        records = t["records"]
        present = [r["fingers"] for r in records if r["object_present"]]
        out["max_fingers"].append(int(max(present, default=0)))
        out["ever_enclosed"] += int(any(f >= s.min_fingers for f in present))
        held = bool(t["success"])
        out["held"] += int(held)
        if judged_at is not None and judged_at < len(records):
            enclosed = records[judged_at]["fingers"] >= s.min_fingers
            out["enclosed"] += int(enclosed)
            out["enclosed_not_held"] += int(enclosed and not held)
    return out


# --- formatting --------------------------------------------------------------------------------
def _is_share(key: str) -> bool:
    return key.startswith(("success.", "firing.", "evolved.firing.")) or key.endswith(".success")


def _unit(key: str) -> str:
    if _is_share(key):
        return "share"
    if key.startswith("hold_force."):
        return "N"
    if "cycles_to_grasp" in key:
        return "cycles"
    if key.endswith("wall_s"):
        return "s"
    return ""


def _number(key: str, value: float) -> str:
    if value is None or not math.isfinite(value):
        return "–"
    if _is_share(key):
        return f"{value:.1%}"
    if key.startswith("hold_force."):
        return f"{value:.3f}"
    if "cycles_to_grasp" in key or key.endswith("wall_s"):
        return f"{value:.1f}"
    return f"{value:.4f}"


def _finite(values: Sequence) -> list[float]:
    return [float(v) for v in values if isinstance(v, (int, float)) and math.isfinite(v)]


def _mean_std(metrics: dict, key: str) -> str:
    m = metrics.get(key)
    if not m:
        return "–"
    if len(_finite(m.get("values", []))) <= 1:
        return _number(key, m["mean"])
    return f"{_number(key, m['mean'])} ± {_number(key, m['std'])}"


def _mean(metrics: dict, key: str) -> float | None:
    m = metrics.get(key)
    return float(m["mean"]) if m else None


def _n(metric: dict) -> str:
    values = metric.get("values", [])
    return f"{len(_finite(values))}/{len(values)}"


def expected_metric_keys(metrics: dict) -> list[str]:
    """`grasp_experiment.RESULT_KEYS` with `<change>` expanded over the results' changes."""
    from devrobot.pipeline.grasp_experiment import RESULT_KEYS

    changes = _change_names(metrics)
    keys = []
    for key in RESULT_KEYS:
        keys += [key.replace("<change>", c) for c in changes] if "<change>" in key else [key]
    return keys


def format_metrics_table(metrics: dict) -> str:
    """Every key of `results["metrics"]`: mean ± std over seeds (population std), the seeds with
    a finite value / all seeds, the per-seed values; then the stable keys with no value."""
    lines = ["| key | mean ± std | unit | n | per seed |", "|---|---|---|---|---|"]
    for key in sorted(metrics):
        m = metrics[key]
        values = ", ".join(
            _number(key, v) if isinstance(v, (int, float)) else "–" for v in m.get("values", [])
        )
        lines.append(f"| `{key}` | {_mean_std(metrics, key)} | {_unit(key)} | {_n(m)} | {values} |")
    missing = [k for k in expected_metric_keys(metrics) if k not in metrics]
    if missing:
        lines += [
            "",
            "Stable keys with no value (no finite value in any seed, e.g. never "
            "grasped): " + ", ".join(f"`{k}`" for k in missing) + ".",
        ]
    return "\n".join(lines) + "\n"


def _targets_section(targets: dict) -> str:
    lines = ["## Targets", "", "| key | mean | target | met |", "|---|---|---|---|"]
    for key, row in targets.items():
        lines.append(
            f"| `{key}` | {_number(key, row['mean'])} | {row['target']} | "
            f"{'yes' if row['met'] else 'NO'} |"
        )
    met = sum(bool(r["met"]) for r in targets.values())
    lines += ["", f"{met} of {len(targets)} targets met."]
    return "\n".join(lines) + "\n"


def _header(config: GraspExperimentConfig, results: dict) -> str:
    s, e, f = config.schedule, config.evolution, config.fitness_schedule
    test = (
        (
            f"palm tilted {s.tilt_deg:g}° at cycle {s.tilt_cycle} for {s.tilt_cycles} + "
            f"{s.hold_cycles} cycles (object within {s.hold_tolerance * 1000:g} mm and on "
            f">= {s.min_fingers} fingers to count as held)"
        )
        if s.tilt_cycle
        else "no holding test"
    )
    removal = f"removed at cycle {s.remove_cycle}" if s.remove_cycle < s.cycles else "never removed"
    rb = config.robustness
    return "\n".join(
        [
            f"# Grasp-learning experiment `{results.get('name', config.name)}`",
            "",
            f"- hand `{config.hand}`; objects {', '.join(config.objects)} x seeds "
            f"{list(config.seeds)} ({len(config.objects) * len(config.seeds)} trials per stage)",
            f"- schedule: {s.cycles} learning cycles of 0.08 s; object placed at cycle "
            f"{s.place_cycle}; {test}; {removal}",
            f"- evolution: CMA-ES, {e.generations} generations x {e.population} specifications "
            f"({e.generations * e.population} evaluations, genes `{e.genes}`, "
            f"sigma0 {e.sigma0:g}); fitness on {', '.join(config.fitness_objects)} x seeds "
            f"{list(config.fitness_seeds)}, "
            f"{f.cycles}-cycle schedule",
            f"- held out from the fitness: objects {', '.join(config.heldout_objects)} x seeds "
            f"{list(config.heldout_seeds)}",
            f"- robustness (evolved specification, learning from scratch): pads "
            f"{', '.join(rb.disabled_pads)} dead; {rb.weak_servo} at {rb.weak_factor:.0%} torque; "
            f"link friction {rb.friction:g}",
            f"- wall time {results.get('wall_s', float('nan')):.0f} s (this invocation); devrobot "
            f"{results.get('software', {}).get('devrobot', '?')}",
            "",
            "Numbers are mean ± std (population) over seeds, a seed's value being its mean over "
            "the stage's objects; n = seeds with a finite value / seeds.",
            "",
        ]
    )


def _split_section(config: GraspExperimentConfig, results: dict) -> str:
    split = results.get("split", {})
    fit = split.get("fitness", {})
    held = split.get("heldout", {})
    seen_objects = sorted(set(config.objects) & set(fit.get("objects", [])))
    unseen_objects = sorted(set(config.objects) - set(fit.get("objects", [])))
    scoring = (
        f"The hand-designed and the evolved specification are scored on objects "
        f"{', '.join(config.objects)} x seeds {list(config.seeds)}: seeds the fitness "
        f"never ran"
    )
    if seen_objects:
        scoring += f", on objects it did see ({', '.join(seen_objects)})"
    if unseen_objects:
        scoring += f" and objects it did not ({', '.join(unseen_objects)})"
    return "\n".join(
        [
            f"## Split ({split.get('kind', 'object x seed')})",
            "",
            f"The evolution's fitness saw only objects {', '.join(fit.get('objects', []))} x seeds "
            f"{fit.get('seeds', [])} ({config.fitness_schedule.cycles}-cycle runs). "
            f"`success.evolved_training` is the evolved specification on exactly those objects and "
            f"seeds (full schedule): its training score. {scoring}. `success.evolved_heldout`: "
            f"objects {', '.join(held.get('objects', []))} x seeds {held.get('seeds', [])}, "
            "neither ever seen by the fitness.",
            "",
        ]
    )


def _stage_order(per_object: dict) -> list[str]:
    """The stages of `per_object`: those of `STAGE_LABELS` first, in its order."""
    return [s for s in STAGE_LABELS if s in per_object] + [
        s for s in per_object if s not in STAGE_LABELS
    ]


def _per_object_section(config: GraspExperimentConfig, per_object: dict) -> str:
    stages = _stage_order(per_object)
    objects = [*config.objects, *config.heldout_objects]
    for stage in stages:
        objects += [o for o in per_object[stage] if o not in objects]
    head = "| object | " + " | ".join(STAGE_LABELS.get(s, s.replace("_", " ")) for s in stages)
    lines = [
        "## Per object",
        "",
        "Grasp success / mean finger force during the hold (N) / trials, per stage; the "
        "robustness stages are the evolved specification on the changed hands.",
        "",
        head + " |",
        "|---" * (len(stages) + 1) + "|",
    ]
    for name in objects:
        cells = []
        for stage in stages:
            row = per_object[stage].get(name)
            cells.append(
                ""
                if row is None
                else f"{row['success']:.0%} / {row['hold_force']:.2f} / {row['trials']}"
            )
        held = " (held out)" if name in config.heldout_objects else ""
        lines.append(f"| {name}{held} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


# --- what holds the numbers down ----------------------------------------------------------------
def _share(x: float | None) -> str:
    return "–" if x is None or not math.isfinite(x) else f"{x:.0%}"


def limiting_factors(
    config: GraspExperimentConfig,
    results: dict,
    diagnostics: dict[str, dict | None],
) -> list[str]:
    """Sentences on what limits the results, each chosen by comparing the numbers.

    `diagnostics`: stage -> `trial_diagnostics` of its trials (None: no records)."""
    from devrobot.pipeline.grasp_experiment import FITNESS_FORCE_WEIGHT, FULL_FORCE, TARGETS

    metrics = results["metrics"]
    s = config.schedule
    n_trials = len(config.objects) * len(config.seeds)
    one_trial = 1.0 / n_trials  # the weight of one trial in a stage's mean success
    out = []
    after, before = (
        _mean(metrics, "success.after_learning"),
        _mean(metrics, "success.before_learning"),
    )
    target = TARGETS.get("success.after_learning", (">=", 0.9))[1]
    if after is not None:
        verdict = "meets" if after >= target else "misses"
        out.append(
            f"After learning the hand holds {_share(after)} of its objects through the "
            f"holding test, which {verdict} the {target:.0%} target."
        )
    if after is not None and before is not None:
        spread = max(
            metrics["success.after_learning"]["std"], metrics["success.before_learning"]["std"]
        )
        gap = after - before
        if abs(gap) < one_trial - 1e-12:
            out.append(
                f"Learning adds nothing measurable to exploration alone: with learning "
                f"off the hand holds {_share(before)}, the same within one trial of "
                f"{n_trials}."
            )
        elif abs(gap) <= spread:
            out.append(
                f"Learning changes success from {_share(before)} (learning off) to "
                f"{_share(after)}, inside the spread over seeds (std up to "
                f"{_share(spread)})."
            )
        else:
            word = "raises" if gap > 0 else "lowers"
            out.append(
                f"Learning {word} success from {_share(before)} (learning off) to {_share(after)}."
            )
    f_before, f_after = (
        _mean(metrics, "hold_force.before_learning"),
        _mean(metrics, "hold_force.after_learning"),
    )
    if f_after is not None:
        text = (
            f"The fingers press the object with {f_after:.2f} N on average during the hold "
            f"({f_after / FULL_FORCE:.0%} of the {FULL_FORCE:g} N counted as a firm hold)"
        )
        if f_before is not None:
            text += f", {f_before:.2f} N with learning off"
        out.append(text + ".")
    d = diagnostics.get("after")
    if d and d["judged_at"] is not None:
        median = float(np.median(d["max_fingers"]))
        text = (
            f"Enclosure: when the hold is judged (cycle {d['judged_at']}) {d['enclosed']} of "
            f"{d['trials']} learning trials have >= {s.min_fingers} fingers on the object; "
            f"{d['ever_enclosed']} reach that at any cycle, and the median trial never has "
            f"more than {median:g} finger(s) on it"
        )
        failures, open_failures = d["trials"] - d["held"], d["trials"] - d["enclosed"]
        if failures and open_failures > failures / 2:
            text += (
                f", so {open_failures} of the {failures} failures are grasps that do not "
                "close around the object"
            )
        out.append(text + ".")
        if d["enclosed_not_held"]:
            out.append(
                f"{d['enclosed_not_held']} trial(s) enclosed the object yet failed: it "
                f"moved more than {s.hold_tolerance * 1000:g} mm in the palm while "
                "tilted."
            )
    start = _mean(metrics, "firing.random_share_start")
    late = _mean(metrics, "firing.random_share_before_removal")
    self_late = _mean(metrics, "firing.self_share_before_removal")
    if start is not None and late is not None:
        limit = TARGETS.get("firing.random_share_before_removal", ("<=", 0.1))[1]
        text = (
            f"Exploration: {_share(start)} of the motor neurons fire randomly just after "
            f"placing and {_share(late)} just before removal (target <= {limit:.0%})"
        )
        if late > limit:
            drop = 1.0 - late / start if start > 0 else 0.0
            if drop <= 0.0:
                text += "; random firing did not fall at all, the network never exploits"
            elif drop < 0.5:
                text += (
                    f"; random firing fell by only {drop:.0%} of its start, so the network "
                    "still explores when it should exploit"
                )
            else:
                text += f"; it fell by {drop:.0%} but not to the target"
        if self_late is not None:
            text += f"; {_share(self_late)} fire by themselves before removal"
        out.append(text + ".")
    first = _mean(metrics, "evolution.best_fitness_first")
    last = _mean(metrics, "evolution.best_fitness_last")
    evolved = _mean(metrics, "success.evolved")
    e = config.evolution
    if first is not None and last is not None:
        text = (
            f"Evolution: best fitness {first:.3f} in generation 1, {last:.3f} at best (a "
            f"perfect score is {1.0 + FITNESS_FORCE_WEIGHT:g}), over "
            f"{e.generations * e.population} evaluations on {len(config.fitness_objects)} "
            f"object(s) x {len(config.fitness_seeds)} seed(s)"
        )
        if evolved is not None and after is not None:
            if evolved < after - 1e-12:
                text += (
                    f"; the evolved specification holds {_share(evolved)}, less than the "
                    f"hand-designed one ({_share(after)})"
                )
            elif abs(evolved - after) < one_trial - 1e-12:
                text += (
                    f"; the evolved specification holds {_share(evolved)}, no better "
                    "than the hand-designed one"
                )
            else:
                text += f"; the evolved specification holds {_share(evolved)}"
        f_evolved = _mean(metrics, "hold_force.evolved")
        if f_evolved is not None and f_after is not None and f_evolved < f_after:
            text += f", with less finger force ({f_evolved:.2f} N vs {f_after:.2f} N)"
        out.append(text + ".")
    training = _mean(metrics, "success.evolved_training")
    heldout = _mean(metrics, "success.evolved_heldout")
    if training is not None and heldout is not None:
        if training > heldout:
            out.append(
                f"The evolved specification holds {_share(training)} on its fitness's "
                f"own objects and seeds but {_share(heldout)} on held-out ones: part of "
                "what evolution found does not carry over."
            )
        else:
            out.append(
                f"On its fitness's own objects and seeds the evolved specification holds "
                f"{_share(training)}, on held-out ones {_share(heldout)}."
            )
    changes = _change_names(metrics)
    if changes and evolved is not None:
        if evolved < one_trial - 1e-12:
            out.append(
                "Robustness: the intact hand with the evolved specification holds "
                "nothing, so the morphology changes cannot show a loss."
            )
        else:
            losses = [
                f"{c.replace('_', ' ')} {_share(_mean(metrics, f'robustness.{c}.success'))}"
                for c in changes
            ]
            out.append(
                f"Robustness: intact (evolved) {_share(evolved)}; " + ", ".join(losses) + "."
            )
    out.append(
        f"Sample: {len(config.objects)} object(s) x {len(config.seeds)} seed(s) per stage, "
        f"so one trial moves a stage's success by {one_trial:.0%}."
    )
    return out


# --- physics replays -------------------------------------------------------------------------
MATCH_FIELDS = ("fired_random", "fired_self", "fingers", "finger_force", "palm_force")


@dataclass
class Replay:
    """Images of one replayed trial: frame label -> (cycle, (h, w, 3) uint8 RGB); `diverged`:
    the first cycle whose replayed record differs from the stored one (None: identical, or
    nothing stored to compare)."""

    images: dict[str, tuple[int, np.ndarray]]
    records: list[dict]
    diverged: int | None


def _first_difference(replayed: Sequence[dict], stored: Sequence[dict]) -> int | None:
    for new, old in zip(replayed, stored):
        if any(new[f] != old.get(f) for f in MATCH_FIELDS):
            return int(new["cycle"])
    return None


def replay_frames(
    trial: Trial,
    frames: Mapping[str, int],
    stored_records: Sequence[dict] | None = None,
    size: int = RENDER_SIZE,
) -> Replay:
    """Replay `trial` from its start through the last of `frames` (label -> cycle) and render
    the scene after each of those cycles (`size` px square); compare with `stored_records`.

    A trial is a pure function of its `Trial` (seeded streams, one process), so the replay in
    a fresh scene reproduces the stored run cycle for cycle; a mismatch is reported in
    `Replay.diverged`, never hidden. Needs pybullet."""
    from devrobot.pipeline.grasp import start_trial
    from devrobot.viz.grasp_renders import render_hand  # pybullet through the scene only

    if not frames:
        raise ValueError("no frames to render")
    last = max(frames.values())
    if not 0 <= last < trial.schedule.cycles:
        raise ValueError(f"frame cycle {last} outside the run's {trial.schedule.cycles} cycles")
    wanted: dict[int, list[str]] = {}
    for label, cycle in frames.items():
        wanted.setdefault(int(cycle), []).append(label)
    run, scene = start_trial(trial)
    images: dict[str, tuple[int, np.ndarray]] = {}
    try:
        while run.cycle_index <= last:
            cycle = run.cycle_index
            run.cycle(scene)
            if cycle in wanted:
                image = render_hand(scene, size)
                for label in wanted[cycle]:
                    images[label] = (cycle, image)
    finally:
        scene.close()
    records = [r.to_dict() for r in run.records]
    diverged = _first_difference(records, stored_records) if stored_records else None
    return Replay({label: images[label] for label in frames}, records, diverged)


# --- figures -----------------------------------------------------------------------------------
def write_grasp_figures(
    config: GraspExperimentConfig,
    out: str | Path,
    results: dict,
    *,
    renders: bool = True,
    trials: dict[str, list[dict]] | None = None,
    progress: Progress = _noop,
) -> tuple[dict[str, Path], dict[str, str]]:
    """Every figure into `out/figures/`; returns (figure name -> path, name -> caption).
    `trials`: stage -> its trial results for `FIGURE_STAGES` (default: read from `out`)."""
    from devrobot.pipeline.grasp_experiment import FULL_FORCE, TARGETS
    from devrobot.viz.grasp_plots import (
        firing_counts,
        plot_evolution_curve,
        plot_firing_per_cycle,
        plot_initial_weights,
        plot_object_bars,
        plot_robustness,
        plot_weight_snapshots,
        schedule_phase,
    )

    out = Path(out)
    directory = out / "figures"
    directory.mkdir(parents=True, exist_ok=True)
    metrics = results["metrics"]
    s = config.schedule
    trials = trials if trials is not None else load_figure_trials(config, out)
    written: dict[str, Path] = {}
    captions: dict[str, str] = {}

    def save(name: str, fig, caption: str) -> None:
        written[name] = save_figure(fig, directory / f"{name}.png")
        captions[name] = caption

    panels = [
        (label, *firing_counts(trials[stage]))
        for stage, label in (
            ("before", "hand-designed, learning off"),
            ("after", "hand-designed, learning on"),
            ("evolved", "evolved specification, learning on"),
        )
        if any(t.get("records") for t in trials[stage])
    ]
    if panels:
        save(
            "firing_per_cycle",
            plot_firing_per_cycle(panels, s),
            "Motor neurons firing randomly (solid) and by themselves (dashed) per learning "
            "cycle, mean ± std over all objects and seeds; dotted: object placed, grey: the "
            "tilted holding test, dash-dot: removal (seed 004 Fig. 8)",
        )

    kept = next((t for t in trials["after"] if t.get("weights_hidden_motor")), None)
    if kept is not None:
        snapshots = {int(k): np.asarray(v) for k, v in kept["weights_hidden_motor"].items()}
        who = f"{kept['object']}, seed {kept['seed']}"
        if 0 in snapshots:
            save(
                "weights_initial",
                plot_initial_weights(
                    snapshots[0], title=f"Initial hiddenField -> motorField weights ({who})"
                ),
                "Initial hiddenField -> motorField weights on their own scale, and their "
                "histogram (seed 004 Fig. 7)",
            )
        phases = {c: f"{c * 0.08:.1f} s, {schedule_phase(s, c)}" for c in snapshots}
        save(
            "weights_over_time",
            plot_weight_snapshots(
                snapshots,
                captions=phases,
                title=f"hiddenField -> motorField weights over one learning run ({who})",
            ),
            "The same weights at the snapshot cycles of that run, on the [-1, 1] scale "
            "(seed 004 Fig. 10)",
        )

    bar_stages = [(k, v) for k, v in STAGE_LABELS.items() if k in results.get("per_object", {})]
    if bar_stages:
        save(
            "object_bars",
            plot_object_bars(
                results["per_object"],
                bar_stages,
                target=TARGETS.get("success.after_learning", (">=", None))[1],
                force_reference=FULL_FORCE,
                order=[*config.objects, *config.heldout_objects],
                tick_labels={o: f"{o}\n(held out)" for o in config.heldout_objects},
            ),
            "Grasp success and mean finger force during the hold per object: hand-designed "
            "specification before / after learning, evolved, evolved on held-out objects and "
            "seeds; dashed: the success target",
        )

    curve_path = out / "evolution" / "curve.json"
    if curve_path.exists():
        curve = json.loads(curve_path.read_text())
        save(
            "evolution_curve",
            plot_evolution_curve(
                curve["best"], curve["mean"], population=config.evolution.population
            ),
            "Best and mean fitness per generation of the evolution, and the best so far",
        )

    changes = _change_names(metrics)
    if changes:
        rows = [
            {
                "label": "intact\n(evolved)",
                "success": metrics.get("success.evolved"),
                "cycles": metrics.get("cycles_to_grasp.evolved")
                or _nan_metric(metrics, "success.evolved"),
            }
        ]
        for c in changes:
            rows.append(
                {
                    "label": _change_label(config, c),
                    "success": metrics.get(f"robustness.{c}.success"),
                    "cycles": metrics.get(f"robustness.{c}.cycles_to_grasp")
                    or _nan_metric(metrics, f"robustness.{c}.success"),
                }
            )
        save(
            "robustness",
            plot_robustness(rows, max_cycles=s.cycles),
            "Evolved specification learning from scratch on the intact and on each changed "
            "hand: grasp success (dots: seeds) and cycles to the first grasp with "
            f">= {s.min_fingers} fingers on the object",
        )

    if renders:
        rendered, render_captions = _render_figures(config, trials["after"], directory, progress)
        written.update(rendered)
        captions.update(render_captions)
    return written, captions


def _nan_metric(metrics: dict, like: str) -> dict | None:
    """An all-nan metric over the seeds of `like` (a key dropped for having no finite value)."""
    m = metrics.get(like)
    return (
        {"mean": float("nan"), "std": 0.0, "values": [float("nan")] * len(m["values"])}
        if m
        else None
    )


def _render_figures(config, after: list[dict], directory: Path, progress: Progress):
    """Fig. 4 (one trial's moments) and Fig. 11 (each object at the end of its hold), replaying
    the first "after" trial of each object; a replay that diverges is said in the caption."""
    from devrobot.pipeline.grasp_experiment import _trials  # the experiment's own trials
    from devrobot.viz.grasp_renders import hold_frames, plot_frames

    seed = config.seeds[0]
    stored = {t["object"]: t for t in after if int(t["seed"]) == seed}
    trials = [
        t
        for t in _trials(config, None, config.objects, [seed], config.schedule)
        if t.object_name in stored
    ]
    written, captions = {}, {}
    if not trials:
        return written, captions
    directory.mkdir(parents=True, exist_ok=True)
    frames = hold_frames(config.schedule)
    hold_label = list(frames)[-1]
    progress(f"report: replaying {len(trials)} trial(s) of seed {seed} for the renders")
    holds, titles, notes = [], [], []
    for k, trial in enumerate(trials):
        result = stored[trial.object_name]
        replay = replay_frames(
            trial, frames if k == 0 else {hold_label: frames[hold_label]}, result.get("records")
        )
        if replay.diverged is not None:
            notes.append(
                f"{trial.object_name}: replay differs from the stored trial from "
                f"cycle {replay.diverged}"
            )
        if k == 0:
            labels = list(replay.images)
            images = [replay.images[label][1] for label in labels]
            moment = [f"{label} (cycle {replay.images[label][0]})" for label in labels]
            written["typical_run"] = save_figure(
                plot_frames(
                    images, moment, title=f"A learning run: {trial.object_name}, seed {seed}"
                ),
                directory / "typical_run.png",
            )
            captions["typical_run"] = (
                "One learning run replayed in physics at its moments (seed 004 Fig. 4)"
            )
        cycle, image = replay.images[hold_label]
        fingers = replay.records[cycle]["fingers"]
        holds.append(image)
        titles.append(
            f"{trial.object_name}: {'held' if result['success'] else 'not held'}\n"
            f"{fingers} finger(s) on it, {result['hold_force']:.2f} N"
        )
    written["grasped_objects"] = save_figure(
        plot_frames(
            holds, titles, title=f"Each object at the {hold_label} (seed {seed}, after learning)"
        ),
        directory / "grasped_objects.png",
    )
    captions["grasped_objects"] = (
        f"Each object's first learning trial at the {hold_label}, "
        "replayed in physics (seed 004 Fig. 11)"
    )
    if notes:
        for name in written:
            captions[name] += " — " + "; ".join(notes)
    else:
        for name in written:
            captions[name] += "; the replays match the stored trials cycle for cycle"
    return written, captions


def _figure_section(figures: dict[str, Path], captions: dict[str, str], base: Path) -> str:
    lines = ["## Figures", ""]
    for name, path in figures.items():
        lines += [f"**{captions.get(name, name)}**", "", f"![{name}]({path.relative_to(base)})", ""]
    return "\n".join(lines)


def write_grasp_report(
    config: GraspExperimentConfig,
    out: str | Path,
    results: dict,
    *,
    renders: bool = True,
    progress: Progress = _noop,
) -> Path:
    """`out/report.md` and `out/figures/` of a finished experiment in `out`."""
    out = Path(out)
    progress(f"report: figures -> {out / 'figures'}")
    trials = load_figure_trials(config, out)
    figures, captions = write_grasp_figures(
        config, out, results, renders=renders, trials=trials, progress=progress
    )
    metrics = results["metrics"]
    diagnostics = {"after": trial_diagnostics(trials["after"], config)}
    factors = limiting_factors(config, results, diagnostics)
    text = "\n".join(
        [
            _header(config, results),
            _targets_section(results.get("targets", {})),
            "## What holds the numbers down",
            "",
            " ".join(factors),
            "",
            "## Results",
            "",
            format_metrics_table(metrics),
            _per_object_section(config, results.get("per_object", {})),
            _split_section(config, results),
            _figure_section(figures, captions, out),
        ]
    )
    return atomic_write_text(out / "report.md", text)
