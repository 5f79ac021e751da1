"""Figures of the grasp-learning experiment (seed 004), from trial records and results arrays.

- `firing_counts`: (trials, cycles) arrays of randomly and self-fired motor neurons (Fig. 8);
- `plot_firing_per_cycle`: seed 004 Fig. 8, per learning cycle the motor neurons firing randomly
  (solid) and by themselves (dashed), mean over trials with a +-1 std band, one panel per
  specification, the schedule's events marked;
- `plot_weight_snapshots`: Fig. 10, hidden->motor weights at the snapshot cycles on one
  [-1, 1] colour scale, a row of panels;
- `plot_initial_weights`: Fig. 7, the initial hidden->motor weights on their own scale and
  their histogram;
- `plot_object_bars`: grasp success and holding force per object and stage, grouped bars;
- `plot_evolution_curve`: best and mean fitness per generation;
- `plot_robustness`: success and cycles to grasp, intact hand vs each morphology change.

No pybullet here (the robot renders are `devrobot.viz.grasp_renders`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from devrobot.viz import new_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from devrobot.config import GraspSchedule

__all__ = [
    "firing_counts",
    "plot_evolution_curve",
    "plot_firing_per_cycle",
    "plot_initial_weights",
    "plot_object_bars",
    "plot_robustness",
    "plot_weight_snapshots",
    "schedule_phase",
]

RANDOM_COLOUR = "tab:blue"
SELF_COLOUR = "tab:red"


def firing_counts(trials: Sequence[Mapping]) -> tuple[np.ndarray, np.ndarray, int]:
    """Per trial and cycle, motor neurons fired randomly and by themselves (eq. 5 of seed 004).

    `trials`: trial results holding "records" (`CycleRecord` dicts). Returns two (n_trials,
    n_cycles) float arrays (counts) and the motor field size; trials shorter than the longest
    are padded with nan. Raises ValueError when no trial has records or the fields differ.
    """
    with_records = [t for t in trials if t.get("records")]
    if not with_records:
        raise ValueError("no trial holds per-cycle records (run the trials with keep_records)")
    sizes = {int(r["n_motor"]) for t in with_records for r in t["records"]}
    if len(sizes) != 1:
        raise ValueError(f"trials have different motor fields: {sorted(sizes)} neurons")
    n_cycles = max(int(r["cycle"]) for t in with_records for r in t["records"]) + 1
    fired_random = np.full((len(with_records), n_cycles), np.nan)
    fired_self = np.full((len(with_records), n_cycles), np.nan)
    for k, trial in enumerate(with_records):
        for r in trial["records"]:
            fired_random[k, int(r["cycle"])] = r["fired_random"]
            fired_self[k, int(r["cycle"])] = r["fired_self"]
    return fired_random, fired_self, sizes.pop()


def schedule_phase(schedule: GraspSchedule, cycle: int) -> str:
    """What the schedule does at `cycle`: 'open', 'exploring', 'holding test', 'removed'."""
    if cycle < schedule.place_cycle:
        return "open, no object"
    if cycle >= schedule.remove_cycle:
        return "object removed"
    if schedule.tilt_cycle and schedule.tilt_cycle <= cycle < schedule.tilt_end:
        return "holding test"
    return "object on palm"


def _mark_schedule(ax: Axes, schedule: GraspSchedule, labels: bool) -> None:
    """Placing and removal as vertical lines, the tilted holding test as a shaded span."""
    ax.axvline(schedule.place_cycle, color="0.3", lw=0.9, ls=":")
    if schedule.tilt_cycle:
        ax.axvspan(schedule.tilt_cycle, schedule.tilt_end, color="0.85", zorder=0)
    if schedule.remove_cycle < schedule.cycles:
        ax.axvline(schedule.remove_cycle, color="0.3", lw=0.9, ls="-.")
    if labels:
        top = ax.get_ylim()[1]
        events = [(schedule.place_cycle, "placed")]
        if schedule.tilt_cycle:
            events.append((schedule.tilt_cycle, f"tilt test {schedule.tilt_deg:g}°"))
        if schedule.remove_cycle < schedule.cycles:
            events.append((schedule.remove_cycle, "removed"))
        for x, text in events:
            ax.text(x + 1, top, text, fontsize=7, va="top", ha="left", color="0.25")


def plot_firing_per_cycle(
    panels: Sequence[tuple[str, np.ndarray, np.ndarray, int]],
    schedule: GraspSchedule,
    *,
    title: str = "Motor neurons firing randomly and by themselves per learning cycle",
) -> Figure:
    """Seed 004 Fig. 8, one panel per (label, fired_random, fired_self, n_motor) of
    `firing_counts` (the motor field may differ between specifications).

    Solid: neurons that fired randomly; dashed: neurons activated by themselves (learned);
    lines are the mean over trials, bands +-1 std (population). Dotted line: the object is
    placed; grey span: the tilted holding test (tilt, hold, level); dash-dot: removal.
    """
    if not panels:
        raise ValueError("no firing panels to draw")
    fig = new_figure(figsize=(8.0, 2.6 * len(panels) + 0.6), layout="constrained")
    axes = fig.subplots(len(panels), 1, squeeze=False, sharex=True)[:, 0]
    for ax, (label, fired_random, fired_self, n_motor) in zip(axes, panels):
        cycles = np.arange(fired_random.shape[1])
        for counts, colour, style, name in (
            (fired_random, RANDOM_COLOUR, "-", "fired randomly"),
            (fired_self, SELF_COLOUR, "--", "activated by themselves"),
        ):
            mean = np.nanmean(counts, axis=0)
            std = np.nanstd(counts, axis=0)
            ax.plot(cycles, mean, color=colour, ls=style, lw=1.2, label=name)
            if len(counts) > 1:
                ax.fill_between(cycles, mean - std, mean + std, color=colour, alpha=0.18, lw=0)
        peak = np.nanmax([np.nanmax(fired_random, initial=0), np.nanmax(fired_self, initial=0)])
        ax.set_ylim(0, min(n_motor, 1.3 * peak + 2))  # room for the event labels
        ax.set_ylabel(f"motor neurons (of {n_motor})", fontsize=8)
        ax.set_title(f"{label}: mean ± std over {len(fired_random)} trials", fontsize=9)
        ax.tick_params(labelsize=7)
        _mark_schedule(ax, schedule, labels=ax is axes[0])
    axes[0].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel(f"learning cycle ({schedule.cycles} cycles of 0.08 s)", fontsize=8)
    axes[-1].set_xlim(0, schedule.cycles - 1)
    fig.suptitle(title, fontsize=11)
    return fig


def _weight_axes(ax: Axes, shape: tuple[int, int]) -> None:
    ax.set_xlabel(f"hiddenField neuron (of {shape[1]})", fontsize=7)
    ax.set_ylabel(f"motorField neuron (of {shape[0]})", fontsize=7)
    ax.tick_params(labelsize=6)


def plot_weight_snapshots(
    snapshots: Mapping[int, np.ndarray],
    *,
    captions: Mapping[int, str] | None = None,
    title: str = "hiddenField -> motorField weights over a grasping run",
) -> Figure:
    """Seed 004 Fig. 10: the (n_motor, n_hidden) weights at each snapshot cycle, left to right
    in cycle order, on one [-1, 1] colour scale (the paper keeps every weight in [-1, 1]);
    white where there is no connection or the weight is 0. `captions`: an extra line per cycle.
    """
    from matplotlib.colors import Normalize

    if not snapshots:
        raise ValueError("no weight snapshots to draw")
    cycles = sorted(snapshots)
    n = len(cycles)
    fig = new_figure(figsize=(2.3 * n + 0.9, 3.1), layout="constrained")
    axes = fig.subplots(1, n, squeeze=False)[0]
    norm = Normalize(-1.0, 1.0)
    image = None
    for ax, cycle in zip(axes, cycles):
        weights = np.asarray(snapshots[cycle], dtype=float)
        if weights.ndim != 2:
            raise ValueError(f"cycle {cycle}: weights must be 2-D, got shape {weights.shape}")
        image = ax.imshow(weights, cmap="RdBu_r", norm=norm, interpolation="nearest")
        extra = (captions or {}).get(cycle, "")
        ax.set_title(f"cycle {cycle}" + (f"\n{extra}" if extra else ""), fontsize=8)
        _weight_axes(ax, weights.shape)
    bar = fig.colorbar(image, ax=list(axes), shrink=0.8)
    bar.set_label("weight", fontsize=7)
    bar.ax.tick_params(labelsize=6)
    fig.suptitle(title, fontsize=10)
    return fig


def plot_initial_weights(
    weights: np.ndarray, *, title: str = "Initial hiddenField -> motorField weights"
) -> Figure:
    """Seed 004 Fig. 7: the initial (n_motor, n_hidden) weights on a symmetric scale of their
    own (they start near 0, invisible on [-1, 1]) and the histogram of the connected ones
    (non-zero entries: pairs whose receptors matched)."""
    from matplotlib.colors import Normalize

    weights = np.asarray(weights, dtype=float)
    connected = weights[weights != 0.0]
    span = float(np.abs(connected).max()) if len(connected) else 1.0
    fig = new_figure(figsize=(8.0, 3.4), layout="constrained")
    heat, hist = fig.subplots(1, 2, width_ratios=[1.0, 1.2])
    image = heat.imshow(
        weights, cmap="RdBu_r", norm=Normalize(-span, span), interpolation="nearest"
    )
    _weight_axes(heat, weights.shape)
    bar = fig.colorbar(image, ax=heat, shrink=0.85)
    bar.set_label("weight", fontsize=7)
    bar.ax.tick_params(labelsize=6)
    heat.set_title(f"{len(connected)} of {weights.size} pairs connected", fontsize=8)
    if len(connected):
        hist.hist(connected, bins=40, color="0.45")
        hist.set_title(
            f"connected weights: mean {connected.mean():.2g}, std {connected.std():.2g}",
            fontsize=8,
        )
    hist.set_xlabel("weight", fontsize=8)
    hist.set_ylabel("connections", fontsize=8)
    hist.tick_params(labelsize=7)
    fig.suptitle(title, fontsize=10)
    return fig


def plot_object_bars(
    per_object: Mapping[str, Mapping[str, Mapping[str, float]]],
    stages: Sequence[tuple[str, str]],
    *,
    target: float | None = None,
    force_reference: float | None = None,
    order: Sequence[str] | None = None,
    tick_labels: Mapping[str, str] | None = None,
    title: str = "Grasp success and holding force per object",
) -> Figure:
    """Grouped bars: per object (groups), one bar per stage (stage key, label) of
    `per_object[stage][object] = {"success" (share 0-1), "hold_force" (N), "trials"}`; an
    object a stage did not run has no bar there. `target`: success line (e.g. 0.9);
    `force_reference`: the force (N) counted as a firm hold; `order`: objects first in this
    order; `tick_labels`: object -> its label under the bars (default: its name)."""
    stages = [(key, label) for key, label in stages if per_object.get(key)]
    if not stages:
        raise ValueError("no stage of per_object to draw")
    objects: list[str] = list(order or [])
    for key, _ in stages:
        objects += [name for name in per_object[key] if name not in objects]
    objects = [name for name in objects if any(name in per_object[k] for k, _ in stages)]
    fig = new_figure(figsize=(max(6.0, 1.3 * len(objects) + 2.5), 6.2), layout="constrained")
    success_ax, force_ax = fig.subplots(2, 1, sharex=True)
    width = 0.8 / len(stages)
    x = np.arange(len(objects))
    for s, (key, label) in enumerate(stages):
        rows = per_object[key]
        where = [k for k, name in enumerate(objects) if name in rows]
        offset = x[where] - 0.4 + width * (s + 0.5)
        for ax, field in ((success_ax, "success"), (force_ax, "hold_force")):
            values = [rows[objects[k]][field] for k in where]
            ax.bar(offset, values, width * 0.92, label=label, color=f"C{s}")
        for xo, k in zip(offset, where):
            row = rows[objects[k]]
            n = f"\nn={row['trials']}" if "trials" in row else ""
            success_ax.text(xo, row["success"] + 0.01, f"{row['success']:.0%}{n}", fontsize=6,
                            ha="center", va="bottom")  # fmt: skip
    if target is not None:
        success_ax.axhline(target, color="k", ls="--", lw=1.0, label=f"target {target:.0%}")
    if force_reference is not None:
        force_ax.axhline(force_reference, color="0.4", ls=":", lw=1.0,
                         label=f"firm hold {force_reference:g} N")  # fmt: skip
    success_ax.set_ylim(0, 1.15)
    success_ax.set_ylabel("grasp success (share of trials)", fontsize=8)
    force_ax.set_ylabel("finger force during the hold (N)", fontsize=8)
    labels = [(tick_labels or {}).get(name, name) for name in objects]
    force_ax.set_xticks(x, labels, fontsize=8, rotation=20)
    success_ax.legend(fontsize=7, ncols=3, loc="upper left")
    force_ax.legend(fontsize=7, loc="upper left")
    for ax in (success_ax, force_ax):
        ax.tick_params(labelsize=7)
    fig.suptitle(title, fontsize=11)
    return fig


def plot_evolution_curve(
    best: Sequence[float],
    mean: Sequence[float],
    *,
    population: int | None = None,
    title: str = "Evolution of the network specification",
) -> Figure:
    """Best and mean fitness of each generation (1-based), and the best so far."""
    best = np.asarray(best, dtype=float)
    mean = np.asarray(mean, dtype=float)
    if best.shape != mean.shape or best.ndim != 1 or not len(best):
        raise ValueError(f"best {best.shape} and mean {mean.shape} must be equal 1-D curves")
    generations = np.arange(1, len(best) + 1)
    fig = new_figure(figsize=(6.4, 3.6), layout="constrained")
    ax = fig.subplots()
    ax.plot(generations, best, "o-", color="tab:green", lw=1.2, ms=3, label="best of generation")
    ax.plot(generations, mean, "s--", color="tab:gray", lw=1.0, ms=3, label="mean of generation")
    ax.plot(generations, np.maximum.accumulate(best), ":", color="k", lw=1.0, label="best so far")
    ax.set_xlabel("generation", fontsize=8)
    ax.set_ylabel("fitness (success share + force bonus)", fontsize=8)
    if len(generations) < 12:
        ax.set_xticks(generations)
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=7)
    size = f", population {population}" if population else ""
    ax.set_title(f"{len(best)} generations{size}", fontsize=9)
    fig.suptitle(title, fontsize=11)
    return fig


def plot_robustness(
    rows: Sequence[Mapping],
    *,
    max_cycles: int | None = None,
    title: str = "Evolved specification: intact hand vs morphology changes",
) -> Figure:
    """Two panels over `rows` (label, "success" and "cycles" as {"mean", "std", "values"} or
    None): grasp success (bars: mean over seeds, whiskers: std, dots: seeds) and cycles to the
    first enclosing grasp (over the seeds that reached one; 'never' where none did).
    `max_cycles`: the run's length, the top of the cycles axis."""
    if not rows:
        raise ValueError("no robustness rows to draw")
    fig = new_figure(figsize=(max(6.5, 1.6 * len(rows) + 2.0), 3.8), layout="constrained")
    success_ax, cycles_ax = fig.subplots(1, 2)
    x = np.arange(len(rows))
    colours = ["tab:green"] + ["tab:purple"] * (len(rows) - 1)
    for ax, field in ((success_ax, "success"), (cycles_ax, "cycles")):
        for k, row in enumerate(rows):
            metric = row.get(field)
            values = np.asarray(metric["values"] if metric else [], dtype=float)
            finite = values[np.isfinite(values)]
            if not len(finite):
                ax.text(k, 0.02, "never" if field == "cycles" else "no value", ha="center",
                        va="bottom", fontsize=7, transform=ax.get_xaxis_transform())  # fmt: skip
                continue
            mean = float(finite.mean())
            ax.bar(k, mean, 0.6, yerr=finite.std() if len(finite) > 1 else None,
                   color=colours[k], alpha=0.8, capsize=3)  # fmt: skip
            ax.plot(np.full(len(finite), k), finite, "k.", ms=4)
            text = f"{mean:.0%}" if field == "success" else f"{mean:.0f}"
            if len(finite) < len(values):
                text += f"\n{len(finite)}/{len(values)} seeds"
            ax.text(k, mean, text, ha="center", va="bottom", fontsize=6)
        ax.set_xticks(x, [row["label"] for row in rows], fontsize=7, rotation=15)
        ax.set_xlim(-0.6, len(rows) - 0.4)
        ax.tick_params(labelsize=7)
    success_ax.set_ylim(0, 1.1)
    if max_cycles:
        cycles_ax.set_ylim(0, max_cycles)
    success_ax.set_ylabel("grasp success (share of trials)", fontsize=8)
    cycles_ax.set_ylabel("cycles to the first enclosing grasp", fontsize=8)
    fig.suptitle(title, fontsize=11)
    return fig
