"""Figures of the haptic T-MPSOM model (seed 000): Fig. 5 (centres of activity in the SOM for
every test exploration, labelled by object) and the additive variant's map-size sweep. No
pybullet; figures through `devrobot.viz.new_figure` / `save_figure`."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from devrobot.viz import new_figure, save_figure

__all__ = ["OBJECT_STYLE", "plot_centres", "write_centres_figure", "write_sweep_figure"]

SHAPE_MARKERS = {"sphere": "o", "block": "s", "cylinder": "^"}
OBJECT_STYLE = {  # Table 1's objects: a colour each, the marker of its shape
    "boccia": "#1f77b4", "boule": "#17becf", "cylinder": "#2ca02c",
    "metal-cylinder": "#98df8a", "block-1": "#d62728", "block-2": "#ff9896",
}  # fmt: skip


def _colour(name: str, k: int) -> str:
    if name in OBJECT_STYLE:
        return OBJECT_STYLE[name]
    return f"C{k % 10}"


def plot_centres(ax, positions: np.ndarray, objects: Sequence[str], shapes: Sequence[str],
                 grid: tuple[int, int], title: str) -> None:  # fmt: skip
    """One Fig. 5 panel: each exploration's winning SOM unit (row, col), marker = shape,
    colour = object; explorations on the same unit are spread around it so all stay visible."""
    positions = np.asarray(positions, dtype=float)
    shown = positions.copy()
    for unit in {tuple(p) for p in positions.tolist()}:
        same = np.flatnonzero(np.all(positions == unit, axis=1))
        if len(same) > 1:
            angle = 2 * np.pi * np.arange(len(same)) / len(same)
            shown[same] += 0.22 * np.column_stack([np.cos(angle), np.sin(angle)])
    names = list(dict.fromkeys(objects))
    for k, name in enumerate(names):
        mask = np.asarray(objects) == name
        shape = np.asarray(shapes)[mask][0]
        ax.scatter(shown[mask, 1], shown[mask, 0], s=46, marker=SHAPE_MARKERS.get(shape, "D"),
                   color=_colour(name, k), edgecolor="black", linewidth=0.5,
                   label=f"{name} ({shape})")  # fmt: skip
    ax.set_xlim(-0.7, grid[1] - 0.3)
    ax.set_ylim(grid[0] - 0.3, -0.7)
    ax.set_aspect("equal")
    ax.set_xticks(range(0, grid[1], 2))
    ax.set_yticks(range(0, grid[0], 2))
    ax.grid(True, linewidth=0.3, alpha=0.5)
    ax.set_xlabel("SOM column")
    ax.set_ylabel("SOM row")
    ax.set_title(title, fontsize=9)


def write_centres_figure(path, panels: Sequence[Mapping], grid: tuple[int, int],
                         suptitle: str = "") -> Path:  # fmt: skip
    """Panels side by side (Fig. 5 A, B ...): each a mapping with `positions`, `objects`,
    `shapes`, `title`; one shared legend."""
    fig = new_figure(figsize=(4.2 * len(panels) + 1.8, 4.4), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, panel in zip(axes, panels):
        plot_centres(ax, panel["positions"], panel["objects"], panel["shapes"], grid,
                     panel["title"])  # fmt: skip
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside right center", fontsize=8, frameon=False)
    if suptitle:
        fig.suptitle(suptitle, fontsize=10)
    return save_figure(fig, path)


def write_sweep_figure(path, scales: Sequence[float], neurons: Sequence[int],
                       series: Mapping[str, Sequence[tuple[float, float]]],
                       title: str) -> Path:  # fmt: skip
    """The map-size sweep: each series' (mean, std) over seeds against map3's neuron count."""
    fig = new_figure(figsize=(5.6, 3.6), layout="constrained")
    ax = fig.subplots()
    for name, values in series.items():
        values = np.asarray(values, dtype=float)
        ax.errorbar(neurons, values[:, 0], yerr=values[:, 1], marker="o", capsize=3, label=name)
    for n, s in zip(neurons, scales):
        ax.annotate(f"x{s:g}", (n, 0.02), fontsize=7, ha="center")
    ax.set_xscale("log")
    ax.set_xlabel("map3 neurons (all map sides scaled)")
    ax.set_ylabel("share")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=9)
    return save_figure(fig, path)
