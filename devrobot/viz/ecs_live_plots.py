"""Figures of the live ECS loops (seed 003 Figs. 11b and 12b) from one trial's trace.

A trace is the dict a live trial returns under "trace" (``devrobot.pipeline.ecs_live``):
``dt`` (s per control cycle), ``phase`` (per cycle, an index into
``devrobot.control.ecs_conditioner.PHASES``), ``ecs`` (per cycle, the CNN's class index, -1
outside the identification phase), ``events`` (per cycle, the number of tactile events in
the live frame: SWF channels 29-32 non-zero, summed over the 15 sections), and markers:
handover ``contact_s`` / ``pull_s`` / ``release_s`` (s, or None); ball hit ``impacts`` and
``hits`` (lists of [time s, side]).

- `plot_handover_trace`: the phases as bands, the identified ECS over time, when the person
  touched the egg, began to pull and when the hand let go; the tactile events below.
- `plot_ballhit_trace`: the identified ECS over one trial, each shuttle impact with its true
  side and each recognized hit with the side it was read as (Fig. 12b); events below.
- `plot_ballhit_confusion`: true left / right against recognized left / right / other /
  missed over all hits (Fig. 12c as a matrix).

No pybullet, no pyplot (``devrobot.viz.new_figure``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from devrobot.control.ecs_conditioner import PHASES
from devrobot.data.ecs_features import ECS_CLASSES
from devrobot.viz import new_figure
from devrobot.viz.ecs_plots import CLASS_LABELS

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["plot_ballhit_confusion", "plot_ballhit_trace", "plot_handover_trace"]

PHASE_LABELS = {"grasp": "closed-loop grasp", "pre_ecs": "pre-ECS baseline",
                "identify": "ECS identification + conditioner"}  # fmt: skip
PHASE_COLOURS = {"grasp": "#f2d7b6", "pre_ecs": "#d6e4f0", "identify": "#e3f1dc"}
SIDE_COLOURS = {"left": "tab:blue", "right": "tab:red", "other": "tab:gray", "missed": "black"}
RECOGNIZED = ("left", "right", "other", "missed")


def _check(trace: Mapping[str, Any]) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    for key in ("dt", "phase", "ecs", "events"):
        if key not in trace:
            raise ValueError(f"trace lacks {key!r}; expected keys dt, phase, ecs, events")
    phase = np.asarray(trace["phase"], dtype=np.int64)
    ecs = np.asarray(trace["ecs"], dtype=np.int64)
    events = np.asarray(trace["events"], dtype=np.float64)
    if not (phase.shape == ecs.shape == events.shape) or phase.ndim != 1:
        raise ValueError(
            f"trace arrays differ in shape: phase {phase.shape}, ecs {ecs.shape}, "
            f"events {events.shape}"
        )
    return float(trace["dt"]), phase, ecs, events


def _axes(trace: Mapping[str, Any], title: str) -> tuple[Figure, Axes, Axes, np.ndarray]:
    dt, phase, ecs, events = _check(trace)
    t = np.arange(phase.size) * dt
    fig = new_figure(figsize=(9.0, 5.2), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(3, 1))
    for k, name in enumerate(PHASES):
        cycles = np.flatnonzero(phase == k)
        if cycles.size:
            top.axvspan(t[cycles[0]], t[cycles[-1]] + dt, color=PHASE_COLOURS[name],
                        label=PHASE_LABELS[name], lw=0)  # fmt: skip
    shown = np.where(ecs >= 0, ecs.astype(float), np.nan)
    top.step(t, shown, where="post", color="k", lw=1.2, label="identified ECS")
    top.set_yticks(range(len(ECS_CLASSES)), CLASS_LABELS)
    top.set_ylim(-0.6, len(ECS_CLASSES) - 0.4)
    top.set_title(title)
    bottom.step(t, events, where="post", color="tab:purple", lw=1.0)
    bottom.set_ylabel("tactile events")
    bottom.set_xlabel("time (s)")
    return fig, top, bottom, t


def plot_handover_trace(trace: Mapping[str, Any], *, title: str | None = None) -> Figure:
    """Fig. 11b: one handover's phases, identified ECS and the release decision."""
    fig, top, bottom, _ = _axes(trace, title or "Handover of an egg: the 4-phase control loop")
    marks = (("contact_s", "person touches the egg", "tab:orange", ":"),
             ("pull_s", "person starts to pull", "tab:red", "--"),
             ("release_s", "hand releases", "tab:green", "-"))  # fmt: skip
    for key, label, colour, style in marks:
        value = trace.get(key)
        if value is not None:
            for ax in (top, bottom):
                ax.axvline(float(value), color=colour, ls=style, lw=1.5,
                           label=label if ax is top else None)  # fmt: skip
    top.legend(loc="upper left", fontsize=7, ncol=2)
    return fig


def plot_ballhit_trace(trace: Mapping[str, Any], *, title: str | None = None) -> Figure:
    """Fig. 12b: one ball-hit trial: impacts (true side), recognized hits and the ECS."""
    fig, top, bottom, _ = _axes(trace, title or "Ball-hit recognition: one trial")
    y_true, y_seen = len(ECS_CLASSES) - 0.45, len(ECS_CLASSES) - 0.75
    for when, side in trace.get("impacts", []):
        top.axvline(float(when), color=SIDE_COLOURS.get(side, "k"), lw=0.8, alpha=0.6)
        top.annotate(f"{side[0].upper()}", (float(when), y_true), ha="center", fontsize=8,
                     color=SIDE_COLOURS.get(side, "k"), annotation_clip=False)  # fmt: skip
    for when, side in trace.get("hits", []):
        top.plot([float(when)], [y_seen], marker="v", color=SIDE_COLOURS.get(side, "k"), ms=6)
    top.set_title(f"{top.get_title()}\nlines / letters: shuttle impacts (true side); triangles: "
                  "recognized hits (blue left, red right, grey other)", fontsize=9)  # fmt: skip
    top.legend(loc="lower right", fontsize=7, ncol=3)  # the hits show above it
    return fig


def plot_ballhit_confusion(
    confusion: Mapping[str, Mapping[str, int]] | Sequence,
    *,
    title: str = "Ball-hit recognition over all hits",
) -> Figure:
    """True side (rows left, right) x recognized (left, right, other, missed), counts."""
    if isinstance(confusion, Mapping):
        matrix = np.array([[int(confusion[t].get(r, 0)) for r in RECOGNIZED]
                           for t in ("left", "right")])  # fmt: skip
    else:
        matrix = np.asarray(confusion, dtype=np.int64)
    if matrix.shape != (2, len(RECOGNIZED)):
        raise ValueError(f"ball-hit confusion must be 2x4 (left/right x {RECOGNIZED}), "
                         f"got {matrix.shape}")  # fmt: skip
    fig = new_figure(figsize=(5.2, 3.0), layout="constrained")
    ax = fig.subplots()
    ax.imshow(matrix, cmap="Blues", vmin=0)
    for (i, j), n in np.ndenumerate(matrix):
        ax.text(j, i, str(n), ha="center", va="center",
                color="white" if n > matrix.max() / 2 else "black")  # fmt: skip
    ax.set_xticks(range(len(RECOGNIZED)), RECOGNIZED)
    ax.set_yticks(range(2), ("left hit", "right hit"))
    ax.set_xlabel("recognized")
    ax.set_ylabel("true")
    total = int(matrix.sum())
    correct = int(matrix[0, 0] + matrix[1, 1])
    ax.set_title(f"{title}: {correct}/{total} = {100 * correct / max(total, 1):.1f} %")
    return fig
