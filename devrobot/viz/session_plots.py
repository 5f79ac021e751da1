"""Session plots: arm joint trajectories with touch shading, and a per-chip touch timeline.

Inputs are arrays (times in simulated seconds, angles in degrees); the callers read the files
(the session report, `devrobot report`). No pybullet here.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from devrobot.icub import ARM_MOTORS, SKIN_PARTS, chip_names
from devrobot.viz import new_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "chip_names",
    "plot_joint_trajectories",
    "plot_touch_timeline",
    "touch_spans",
]

ARM_JOINTS_SHOWN = 7  # joints 0-6: shoulder (3), elbow, wrist (3)
_SIDE_COLOURS = {"left": "tab:blue", "right": "tab:green"}
_PART_COLOURS = {
    "left_hand": "tab:blue",
    "left_forearm": "tab:cyan",
    "right_hand": "tab:green",
    "right_forearm": "tab:olive",
}
_TOUCH_SHADE = dict(facecolor="tab:red", alpha=0.18, edgecolor="none")


def touch_spans(time: np.ndarray, touched: np.ndarray, step: float | None = None) -> np.ndarray:
    """Merge touched control steps into (k, 2) spans (start s, width s).

    `time`: (n,) increasing end times of the control steps (s); `touched`: (n,) bool. Step i
    covers (time[i] - step, time[i]]; `step` defaults to the median time difference.
    """
    time = np.asarray(time, dtype=float)
    touched = np.asarray(touched, dtype=bool)
    if time.shape != touched.shape or time.ndim != 1:
        raise ValueError(f"time {time.shape} and touched {touched.shape} must be equal 1-D shapes")
    if not touched.any():
        return np.zeros((0, 2))
    if step is None:
        step = float(np.median(np.diff(time))) if time.size > 1 else 0.0
    edges = np.diff(np.concatenate([[0], touched.astype(np.int8), [0]]))
    first, last = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    start = time[first] - step
    return np.stack([start, time[last] - start], axis=1)


def _shade(ax: Axes, spans: np.ndarray) -> None:
    if len(spans):
        ax.broken_barh(spans, (0.0, 1.0), transform=ax.get_xaxis_transform(), **_TOUCH_SHADE)


def plot_joint_trajectories(
    arms: Mapping[str, tuple[np.ndarray, np.ndarray]],
    touch_time: np.ndarray | None = None,
    touch_any: np.ndarray | None = None,
    *,
    port_names: Mapping[str, str] | None = None,
    title: str = "Arm joints 0-6 from the arm state dumps",
) -> Figure:
    """One panel per joint 0-6 (rows) and arm (columns), degrees over simulated seconds.

    `arms`: side ('left'/'right') -> (t (n,) s, angles (n, >= 7) deg); missing sides are left
    empty. `touch_time`, `touch_any`: ground-truth control step times (s) and whether any chip
    was touched then; those instants are shaded. `port_names`: side -> port, for the titles.
    """
    from matplotlib.patches import Patch

    fig = new_figure(figsize=(13.0, 13.0), layout="constrained")
    axes = fig.subplots(ARM_JOINTS_SHOWN, 2, sharex=True, squeeze=False)
    spans = np.zeros((0, 2))
    if touch_time is not None and touch_any is not None and len(touch_time):
        spans = touch_spans(touch_time, touch_any)
    for col, side in enumerate(("left", "right")):
        series = arms.get(side)
        for joint in range(ARM_JOINTS_SHOWN):
            ax = axes[joint, col]
            _shade(ax, spans)
            if series is not None and len(series[0]) and series[1].shape[1] > joint:
                t, angles = series
                ax.plot(t, angles[:, joint], lw=0.8, color=_SIDE_COLOURS[side])
            else:
                ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", va="center")
            ax.set_ylabel(f"{joint} {ARM_MOTORS[joint]}\n(deg)", fontsize=9)
            ax.grid(True, lw=0.3, alpha=0.6)
            ax.tick_params(labelsize=8)
        port = (port_names or {}).get(side)
        axes[0, col].set_title(f"{side} arm" + (f"  ({port})" if port else ""))
        axes[-1, col].set_xlabel("simulated time (s)")
    handles = [Patch(label="any chip touched (ground truth)", **_TOUCH_SHADE)]
    fig.legend(handles=handles, loc="outside lower center", fontsize=9)
    fig.suptitle(title, fontsize=12)
    return fig


def plot_touch_timeline(
    time: np.ndarray,
    chips_touched: Mapping[str, np.ndarray],
    *,
    title: str = "Chips touched over time (ground truth, noise-free skin model)",
) -> Figure:
    """A raster per skin part: chip index (rows) against simulated time (s).

    `time`: (n,) control step end times (s); `chips_touched`: part -> (n, n_chips) bool.
    """
    parts = [p for p in SKIN_PARTS if p in chips_touched]
    heights = [max(chips_touched[p].shape[1], 1) for p in parts] or [1]
    fig = new_figure(figsize=(13.0, 11.0), layout="constrained")
    axes = fig.subplots(len(heights), 1, sharex=True, squeeze=False,
                        gridspec_kw={"height_ratios": heights})[:, 0]  # fmt: skip
    if not parts:
        axes[0].text(0.5, 0.5, "no ground truth", transform=axes[0].transAxes, ha="center")
    time = np.asarray(time, dtype=float)
    step = float(np.median(np.diff(time))) if time.size > 1 else 0.0
    for ax, part in zip(axes, parts):
        touched = np.asarray(chips_touched[part], dtype=bool)
        n_chips = touched.shape[1]
        for chip in range(n_chips):
            spans = touch_spans(time, touched[:, chip], step)
            if len(spans):
                ax.broken_barh(spans, (chip - 0.4, 0.8), facecolor=_PART_COLOURS[part])
        steps_touched = int(touched.any(axis=1).sum())
        ax.set_ylim(n_chips - 0.5, -0.5)
        ax.set_yticks(range(n_chips), chip_names(part, n_chips),
                      fontsize=7 if n_chips > 12 else 8)  # fmt: skip
        ax.set_ylabel(f"{part}\nchip", fontsize=9)
        ax.set_title(f"{part}: {steps_touched:,} of {len(time):,} control steps with touch",
                     fontsize=9, loc="left")  # fmt: skip
        ax.grid(True, axis="x", lw=0.3, alpha=0.6)
    if len(time):
        axes[-1].set_xlim(time[0] - step, time[-1])
    axes[-1].set_xlabel("simulated time (s)")
    fig.suptitle(title, fontsize=12)
    return fig
