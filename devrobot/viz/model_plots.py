"""Figures of the learned models (seed 001 chapters 5 and 6), from fitted models or arrays.

- `plot_som_weight_planes`: a SOM's component planes (one map per input feature) and its
  U-matrix;
- `plot_mrf_som_touch_maps`: thesis Figs 5.2 / 5.3, every MRF-SOM neuron's weights drawn on the
  skin layout of its part, cells laid out like the map, borders coloured by mask region;
- `plot_bal_training_curves`: thesis Figs 5.5 / 5.6, BAL MSE and classification error per epoch;
- `plot_hidden_heatmap`, `plot_hidden_variation`: thesis Figs 5.7 / 5.8, BAL hidden activations;
- `plot_complete_model_counts`: thesis Tables 6.1 / 6.2 as a table and stacked share bars;
- `plot_confusion_matrix`: counts and row percentages, e.g. of the touch filter.

Map drawing convention: unit ``u = i * cols + j`` of a ``(rows, cols)`` grid is drawn at row i
(top to bottom) and column j (left to right). A hexagonal SOM's component planes are drawn as
hexagons at ``grid_positions_`` (minisom's offsets: column j, every other column shifted half a
unit down); the MRF-SOM cell grid is always rectangular. No pybullet here.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from devrobot.icub import part_kind
from devrobot.viz import new_figure
from devrobot.viz.skin_map import ChipShape, part_map

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.colors import Colormap, Normalize
    from matplotlib.figure import Figure

__all__ = [
    "COMPLETE_MODEL_OUTCOMES",
    "plot_bal_training_curves",
    "plot_complete_model_counts",
    "plot_confusion_matrix",
    "plot_hidden_heatmap",
    "plot_hidden_variation",
    "plot_mrf_som_touch_maps",
    "plot_som_weight_planes",
]

COMPLETE_MODEL_OUTCOMES: tuple[tuple[str, str, str], ...] = (
    ("correct", "Correct", "tab:green"),
    ("ghost", "Ghost", "tab:orange"),
    ("missed", "Missed", "tab:red"),
    ("other", "Other errors", "tab:purple"),
)
"""(row key, column name, bar colour) of the complete model's outcome counts (thesis §6.3)."""

_OUTSIDE_MASK = "#d0d0d0"  # chips outside a neuron's receptive field
_HEX_CIRCUMRADIUS = 1.0 / np.sqrt(3.0)  # flat-topped hexagon tiling unit-spaced neighbours


# ---------------------------------------------------------------------- SOM component planes
def _map_shape(model: Any) -> tuple[int, int]:
    """(rows, cols) of a fitted SOM-family model: its ``grid``, or (MRF-SOM with
    ``grid=None``) the distinct columns of ``grid_positions_``."""
    if getattr(model, "grid", None) is not None:
        rows, cols = (int(g) for g in model.grid)
        return rows, cols
    positions = np.asarray(model.grid_positions_, dtype=float)
    cols = len(np.unique(np.round(positions[:, 1], 6)))
    return len(positions) // cols, cols


def _unit_cells(positions: np.ndarray, topology: str) -> tuple[np.ndarray, np.ndarray]:
    """Polygons (n_units, k, 2) of the map units in drawing coordinates (x right, y down), and
    the (n_units, 2) drawing centres: column -> x, row -> y."""
    centres = np.column_stack([positions[:, 1], positions[:, 0]])
    if topology == "hexagonal":
        angles = np.radians(np.arange(0, 360, 60))
        corners = _HEX_CIRCUMRADIUS * np.column_stack([np.cos(angles), np.sin(angles)])
    else:
        corners = 0.5 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)
    return centres[:, None, :] + corners[None, :, :], centres


def _draw_unit_plane(
    ax: Axes, positions: np.ndarray, topology: str, values: np.ndarray, norm, cmap
) -> Any:
    """One value per unit as squares (rectangular) or hexagons; returns the collection."""
    from matplotlib.collections import PolyCollection

    cells, centres = _unit_cells(positions, topology)
    collection = PolyCollection(cells, array=np.asarray(values, float), cmap=cmap, norm=norm)
    collection.set_edgecolor("face")
    ax.add_collection(collection)
    lo, hi = cells.reshape(-1, 2).min(axis=0), cells.reshape(-1, 2).max(axis=0)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(hi[1], lo[1])  # row 0 on top
    ax.set_aspect("equal")
    columns = np.unique(np.round(centres[:, 0], 6))
    rows = np.arange(len(positions) // len(columns))  # hexagonal: odd columns sit half off
    ax.set_xticks(columns, [str(j) for j in range(len(columns))], fontsize=6)
    ax.set_yticks(rows, [str(i) for i in rows], fontsize=6)
    return collection


def plot_som_weight_planes(
    som: Any,
    feature_names: Sequence[str] | None = None,
    *,
    columns: int = 4,
    value_label: str = "weight (normalized joint value, 0-1)",
    title: str = "SOM component planes and U-matrix",
) -> Figure:
    """One panel per input feature: that weight of every unit on the map; then the U-matrix.

    `som`: a fitted `devrobot.models.som.SOM` (``weights_`` (n_units, n_features),
    ``grid_positions_``, ``grid``, ``topology``, ``umatrix()``); `feature_names`: one per feature
    (default "feature k"). Each plane has its own colour scale; the U-matrix panel (last) shows
    the mean weight distance from each unit to its map neighbours (dark = close, a cluster).
    """
    import matplotlib
    from matplotlib.colors import Normalize

    weights = np.asarray(som.weights_, dtype=float)
    n_features = weights.shape[1]
    names = [f"feature {k}" for k in range(n_features)] if feature_names is None else feature_names
    if len(names) != n_features:
        raise ValueError(f"{len(names)} feature names for {n_features} SOM features")
    topology = getattr(som, "topology", "rectangular")
    positions = np.asarray(som.grid_positions_, dtype=float)
    rows, cols = _map_shape(som)
    n_panels = n_features + 1
    columns = max(1, min(columns, n_panels))
    n_rows = -(-n_panels // columns)
    panel_w = 2.9
    map_w = panel_w - 0.95  # inches left after the colourbar and the row labels
    panel_h = map_w * (rows / cols) * (0.87 if topology == "hexagonal" else 1.0) + 0.75
    fig = new_figure(figsize=(panel_w * columns, panel_h * n_rows + 0.8), layout="constrained")
    axes = fig.subplots(n_rows, columns, squeeze=False)
    planes = [(names[k], weights[:, k], "viridis", value_label) for k in range(n_features)]
    umatrix = np.asarray(som.umatrix(), dtype=float).ravel()
    planes.append(("U-matrix", umatrix, "bone_r", "mean distance to map neighbours (weight units)"))
    for ax, (name, values, cmap_name, label) in zip(axes.flat, planes):
        span = (float(values.min()), float(values.max()))
        if span[1] <= span[0]:
            span = (span[0] - 0.5, span[0] + 0.5)
        collection = _draw_unit_plane(
            ax, positions, topology, values, Normalize(*span), matplotlib.colormaps[cmap_name]
        )
        ax.set_title(str(name), fontsize=9)
        ax.set_xlabel("map column", fontsize=7)
        ax.set_ylabel("map row", fontsize=7)
        bar = fig.colorbar(collection, ax=ax, shrink=0.85)
        bar.set_label(label, fontsize=6)
        bar.ax.tick_params(labelsize=6)
    for ax in axes.flat[n_panels:]:
        ax.set_axis_off()
    fig.suptitle(f"{title}\n{rows} x {cols} map, {topology} topology", fontsize=11)
    return fig


# ---------------------------------------------------------------------- MRF-SOM touch maps
def _chip_polygons(shapes: Sequence[ChipShape]) -> tuple[list[np.ndarray], np.ndarray]:
    """Every polygon of the chips (seam pieces included) and the chip index of each."""
    polygons = [poly for shape in shapes for poly in shape.polygons]
    owner = np.array([shape.chip for shape in shapes for _ in shape.polygons], dtype=np.int64)
    return polygons, owner


def _draw_chip_values(
    ax: Axes,
    part: str,
    polygons: list[np.ndarray],
    owner: np.ndarray,
    values: np.ndarray,
    inside: np.ndarray,
    norm: Normalize,
    cmap: Colormap,
) -> None:
    """`part_map` chips coloured by a float per chip (grey where `inside` is False)."""
    from matplotlib.collections import PolyCollection

    faces = [cmap(norm(values[c])) if inside[c] else _OUTSIDE_MASK for c in owner]
    ax.add_collection(PolyCollection(polygons, facecolors=faces, edgecolors="0.15", lw=0.25))
    points = np.concatenate(polygons)
    margin = 0.04 * (points.max(axis=0) - points.min(axis=0))
    lo, hi = points.min(axis=0) - margin, points.max(axis=0) + margin
    if part_kind(part) == "forearm":  # unrolled: chips across the seam show on both edges
        lo[0], hi[0] = -180.0, 180.0
    else:
        ax.set_aspect("equal")
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])


def plot_mrf_som_touch_maps(
    mrf: Any,
    part: str,
    *,
    per_neuron: bool = False,
    title: str | None = None,
) -> Figure:
    """Thesis Figs 5.2 / 5.3: every neuron's weights on the skin layout of `part`.

    `mrf`: a fitted `devrobot.models.mrf_som.MRFSOM` (``weights_`` (n_units, n_chips),
    ``masks_``, ``grid``, ``neuron_region_``, ``region_names_``); `part`: the skin part whose
    chips are the inputs ('left_forearm': 23 chips unrolled, outside view; 'right_hand': 9 chips,
    palm side), which picks the layout and its mirror side. Cell (i, j) shows unit
    ``u = i * cols + j``; bright chips carry a large weight (the touches the neuron stands for),
    dark ones none; chips outside the neuron's mask are grey. The cell border's colour is the
    neuron's mask region. `per_neuron`: scale each neuron by its largest weight instead of one
    scale for the map.
    """
    import matplotlib
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize
    from matplotlib.patches import Patch

    weights = np.asarray(mrf.weights_, dtype=float)
    masks = np.asarray(getattr(mrf, "masks_", weights > 0), dtype=bool)
    rows, cols = _map_shape(mrf)
    shapes = part_map(part)
    if weights.shape != (rows * cols, len(shapes)):
        raise ValueError(
            f"{part} has {len(shapes)} chips and the map {rows} x {cols} units; "
            f"weights are {weights.shape}"
        )
    polygons, owner = _chip_polygons(shapes)
    region = np.asarray(mrf.neuron_region_, dtype=np.int64)
    region_names = [str(name) for name in mrf.region_names_]
    region_colours = [matplotlib.colormaps["tab10"](r % 10) for r in range(len(region_names))]
    if per_neuron:
        peaks = np.maximum(weights.max(axis=1, keepdims=True), 1e-12)
        shown, scale_label = weights / peaks, "weight / the neuron's largest weight"
    else:
        shown, scale_label = weights, "neuron weight (unit-norm weight vector)"
    norm = Normalize(0.0, max(float(shown.max()), 1e-12))
    cmap = matplotlib.colormaps["viridis"]

    forearm = part_kind(part) == "forearm"
    cell_w, cell_h = (1.05, 0.78) if forearm else (0.85, 0.95)
    left, right, top, bottom = 0.45, 1.15, 0.95, 0.75  # inches around the cells
    width, height = cols * cell_w + left + right, rows * cell_h + top + bottom
    fig = new_figure(figsize=(width, height))
    grid = fig.add_gridspec(
        rows, cols, left=left / width, right=1 - right / width, top=1 - top / height,
        bottom=bottom / height, wspace=0.12, hspace=0.12,
    )  # fmt: skip
    for unit in range(rows * cols):
        i, j = divmod(unit, cols)
        ax = fig.add_subplot(grid[i, j], label=f"unit {unit}")
        _draw_chip_values(ax, part, polygons, owner, shown[unit], masks[unit], norm, cmap)
        ax.set_xticks([])
        ax.set_yticks([])
        for spine in ax.spines.values():
            spine.set_edgecolor(region_colours[region[unit]] if region[unit] >= 0 else "black")
            spine.set_linewidth(2.2)
        if i == 0:
            ax.set_title(str(j), fontsize=7, pad=2)
        if j == 0:
            ax.set_ylabel(str(i), fontsize=7, rotation=0, ha="right", va="center", labelpad=3)
    cax = fig.add_axes((1 - (right - 0.25) / width, 0.25, 0.18 / width, 0.5), label="colourbar")
    bar = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), cax=cax)
    bar.set_label(scale_label, fontsize=8)
    handles = [
        Patch(facecolor="white", edgecolor=colour, linewidth=2.2, label=name.replace("_", " "))
        for name, colour in zip(region_names, region_colours)
    ] + [Patch(facecolor=_OUTSIDE_MASK, edgecolor="0.15", label="chip outside the mask")]
    fig.legend(
        handles=handles, loc="lower center", ncol=len(handles), fontsize=8, frameon=False,
        title="cell border: mask region of the neuron", title_fontsize=8,
    )  # fmt: skip
    view = "forearm unrolled, outside view, wrist up" if forearm else "palm side, fingers up"
    heading = title or f"MRF-SOM touch representations: {part.replace('_', ' ')}"
    hexagonal = getattr(mrf, "topology", "rectangular") == "hexagonal"
    note = " (hexagonal map drawn as a rectangular grid)" if hexagonal else ""
    fig.suptitle(
        f"{heading}\n{rows} x {cols} neurons (column index on top, row index left), "
        f"{len(shapes)} chips per cell ({view}){note}",
        fontsize=10,
    )
    return fig


# ---------------------------------------------------------------------- BAL training
def plot_bal_training_curves(
    history: Mapping[str, Sequence[float]],
    *,
    planned_epochs: int | None = None,
    title: str = "BAL training: mean square error and classification error per epoch",
) -> Figure:
    """Thesis Figs 5.5 / 5.6: MSE (eq. 5.1) and exact-match error (%) per epoch.

    `history`: ``BAL.history_`` (lists per epoch of ``train_`` / ``validation_`` ``mse_forward``,
    ``error_forward``, ``mse_backward``, ``error_backward``; errors as fractions); missing keys
    are skipped. Forward (proprioception -> touch) solid, backward (touch -> proprioception)
    dashed; training blue, validation (test) orange. `planned_epochs`: when the history is
    shorter, the early-stopping epoch is marked.
    """
    fig = new_figure(figsize=(11.0, 4.4), layout="constrained")
    ax_mse, ax_err = fig.subplots(1, 2)
    styles = {"forward": "-", "backward": "--"}
    colours = {"train": "tab:blue", "validation": "tab:orange"}
    n_epochs = 0
    for split in ("train", "validation"):
        for direction in ("forward", "backward"):
            for ax, metric, factor in ((ax_mse, "mse", 1.0), (ax_err, "error", 100.0)):
                values = history.get(f"{split}_{metric}_{direction}")
                if values is None or len(values) == 0:
                    continue
                values = np.asarray(values, dtype=float) * factor
                epochs = np.arange(1, len(values) + 1)
                n_epochs = max(n_epochs, len(values))
                label = f"{'test' if split == 'validation' else 'train'} {direction}"
                ax.plot(epochs, values, styles[direction], color=colours[split], label=label,
                        lw=1.3)  # fmt: skip
    if n_epochs == 0:
        raise ValueError("history holds no per-epoch values")
    stopped = planned_epochs is not None and n_epochs < planned_epochs
    for ax in (ax_mse, ax_err):
        if stopped:
            ax.axvline(n_epochs, color="0.3", ls=":", lw=1.2,
                       label=f"early stop at epoch {n_epochs} of {planned_epochs}")  # fmt: skip
        ax.set_xlabel("epoch")
        ax.set_xlim(1, max(n_epochs, 2) if not stopped else planned_epochs)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    ax_mse.set_ylabel("mean square error (activation units$^2$, eq. 5.1)")
    ax_mse.set_title("Mean square error", fontsize=10)
    ax_err.set_ylabel("classification error (% of samples, exact match)")
    ax_err.set_ylim(0, 100)
    ax_err.set_title("Classification error", fontsize=10)
    fig.suptitle(title, fontsize=11)
    return fig


def _hidden_pair(hidden_forward, hidden_backward) -> tuple[np.ndarray, np.ndarray]:
    forward = np.asarray(hidden_forward, dtype=float)
    backward = np.asarray(hidden_backward, dtype=float)
    if forward.ndim != 2 or backward.ndim != 2 or forward.shape[1] != backward.shape[1]:
        raise ValueError(
            "hidden activations must be (n_samples, n_hidden) with the same n_hidden, got "
            f"{forward.shape} and {backward.shape}"
        )
    if len(forward) == 0 or len(backward) == 0:
        raise ValueError("hidden activations need at least one sample")
    return forward, backward


def plot_hidden_heatmap(
    hidden_forward: np.ndarray,
    hidden_backward: np.ndarray,
    *,
    n_samples: int = 70,
    random_state: int | None = 0,
    title: str = "BAL hidden-layer activations",
) -> Figure:
    """Thesis Fig 5.7: hidden activations of `n_samples` random samples (rows) per neuron.

    `hidden_forward`: (n, n_hidden) activations from the proprioceptive input (forward pass);
    `hidden_backward`: (m, n_hidden) from the touch input (backward pass). When n == m the same
    samples are drawn for both panels. Shared colour scale 0-1.
    """
    import matplotlib
    from matplotlib.colors import Normalize

    forward, backward = _hidden_pair(hidden_forward, hidden_backward)
    rng = np.random.default_rng(random_state)

    def draw(n_total: int) -> np.ndarray:
        return np.sort(rng.choice(n_total, size=min(n_samples, n_total), replace=False))

    rows_forward = draw(len(forward))
    rows_backward = rows_forward if len(backward) == len(forward) else draw(len(backward))
    fig = new_figure(figsize=(12.0, 5.0), layout="constrained")
    axes = fig.subplots(1, 2, sharey=len(rows_forward) == len(rows_backward))
    norm = Normalize(0.0, 1.0)
    cmap = matplotlib.colormaps["viridis"]
    panels = (
        ("proprioceptive input (forward pass)", forward[rows_forward]),
        ("touch input (backward pass)", backward[rows_backward]),
    )
    image = None
    for ax, (name, block) in zip(axes, panels):
        image = ax.imshow(block, aspect="auto", interpolation="nearest", norm=norm, cmap=cmap)
        ax.set_title(name, fontsize=10)
        ax.set_xlabel(f"hidden neuron (index of {block.shape[1]})")
    same = "same samples in both panels" if rows_forward is rows_backward else "drawn separately"
    axes[0].set_ylabel(f"data sample ({len(rows_forward)} drawn at random, {same})")
    bar = fig.colorbar(image, ax=list(axes), shrink=0.9)
    bar.set_label("activation (logistic unit, 0-1)")
    fig.suptitle(title, fontsize=11)
    return fig


def plot_hidden_variation(
    hidden_forward: np.ndarray,
    hidden_backward: np.ndarray,
    *,
    title: str = "BAL hidden neurons sorted from least to most varying",
) -> Figure:
    """Thesis Fig 5.8: per neuron the mean activation (point) and its min-max range (line).

    Top: proprioceptive input (forward pass), bottom: touch input (backward pass); each panel
    sorts its neurons by range (max - min), least varying left.
    """
    forward, backward = _hidden_pair(hidden_forward, hidden_backward)
    fig = new_figure(figsize=(11.0, 6.8), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    panels = (
        ("proprioceptive input (forward pass)", forward, "tab:blue"),
        ("touch input (backward pass)", backward, "tab:green"),
    )
    for ax, (name, block, colour) in zip(axes, panels):
        low, high, mean = block.min(axis=0), block.max(axis=0), block.mean(axis=0)
        order = np.argsort(high - low, kind="stable")
        rank = np.arange(len(order))
        ax.vlines(rank, low[order], high[order], color=colour, lw=0.8, alpha=0.7,
                  label="min-max over samples")  # fmt: skip
        ax.plot(rank, mean[order], ".", color="black", ms=3, label="mean")
        ax.set_ylim(-0.03, 1.03)
        ax.set_ylabel("activation (0-1)")
        ranges = high - low
        ax.set_title(f"{name}: {len(block)} samples, range median {np.median(ranges):.2f}, "
                     f"max {ranges.max():.2f}", fontsize=10)  # fmt: skip
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    axes[1].set_xlabel("hidden neuron, sorted by activation range (rank)")
    fig.suptitle(title, fontsize=11)
    return fig


# ---------------------------------------------------------------------- complete model
def _format_count(value: float) -> str:
    return f"{value:,.0f}" if float(value).is_integer() else f"{value:,.1f}"


def plot_complete_model_counts(
    table: Sequence[Mapping[str, Any]],
    *,
    title: str = "Complete model: results per test set",
) -> Figure:
    """Thesis Tables 6.1 / 6.2 as a table, and a stacked bar of outcome shares per row.

    `table`: rows ``{"label", "success" (0-1), "success_std" (0-1 or None), "correct",
    "ghost", "missed", "other"}``; counts may be means over seeds (then shown with a decimal).
    Ghost: a non-touch passed by the filter; missed: a touch filtered out; other: a wrong
    MRF-SOM or BAL prediction (thesis §6.3).
    """
    if len(table) == 0:
        raise ValueError("the table has no rows")
    keys = [key for key, _, _ in COMPLETE_MODEL_OUTCOMES]
    for row in table:
        missing = [k for k in ("label", "success", *keys) if k not in row]
        if missing:
            raise ValueError(f"row {row.get('label', '?')!r} lacks {missing}")
    counts = np.array([[float(row[k]) for k in keys] for row in table])
    if (counts < 0).any():
        raise ValueError("outcome counts must be non-negative")
    totals = counts.sum(axis=1)

    def success_text(row: Mapping[str, Any]) -> str:
        std = row.get("success_std")
        text = f"{100 * float(row['success']):.1f}"
        return f"{text} ± {100 * float(std):.1f} %" if std is not None else f"{text} %"

    cell_text = [
        [str(row["label"]), success_text(row), *(_format_count(v) for v in line),
         _format_count(total)]
        for row, line, total in zip(table, counts, totals)
    ]  # fmt: skip
    columns = ["Data set", "Success", *(name for _, name, _ in COMPLETE_MODEL_OUTCOMES), "Total"]
    n_rows = len(table)
    fig = new_figure(figsize=(11.0, 1.6 + 0.95 * n_rows), layout="constrained")
    ax_table, ax_bars = fig.subplots(2, 1, height_ratios=(0.5 + 0.3 * n_rows, 0.4 + 0.5 * n_rows))
    ax_table.set_axis_off()
    drawn = ax_table.table(cellText=cell_text, colLabels=columns, loc="center", cellLoc="center")
    drawn.auto_set_font_size(False)
    drawn.set_fontsize(9)
    drawn.scale(1.0, 1.35)
    for col in range(len(columns)):
        drawn[0, col].set_text_props(fontweight="bold")

    shares = 100.0 * counts / np.where(totals > 0, totals, 1.0)[:, None]
    positions = np.arange(n_rows)
    left = np.zeros(n_rows)
    for k, (_, name, colour) in enumerate(COMPLETE_MODEL_OUTCOMES):
        ax_bars.barh(positions, shares[:, k], left=left, color=colour, label=name, height=0.6)
        for y, (start, share) in enumerate(zip(left, shares[:, k])):
            if share >= 6.0:
                ax_bars.text(start + share / 2, y, f"{share:.0f}%", ha="center", va="center",
                             fontsize=8, color="white")  # fmt: skip
        left += shares[:, k]
    ax_bars.set_yticks(positions, [str(row["label"]) for row in table])
    ax_bars.invert_yaxis()
    ax_bars.set_xlim(0, 100)
    ax_bars.set_xlabel("share of the test samples (%)")
    ax_bars.legend(ncol=4, fontsize=8, loc="lower center", bbox_to_anchor=(0.5, 1.0),
                   frameon=False)  # fmt: skip
    fig.suptitle(title, fontsize=11)
    return fig


def plot_confusion_matrix(
    matrix: np.ndarray,
    labels: Sequence[str],
    *,
    title: str = "Confusion matrix",
) -> Figure:
    """Counts (true rows x predicted columns) with each cell's share of its row, coloured by it.

    `matrix`: (k, k) non-negative counts (may be means); `labels`: k class names, e.g.
    ``["no touch", "touch"]`` for the touch filter. A row with no samples shows "n/a".
    """
    import matplotlib
    from matplotlib.colors import Normalize

    counts = np.asarray(matrix, dtype=float)
    if counts.ndim != 2 or counts.shape[0] != counts.shape[1]:
        raise ValueError(f"confusion matrix must be square, got {counts.shape}")
    if len(labels) != counts.shape[0]:
        raise ValueError(f"{len(labels)} labels for a {counts.shape[0]}-class matrix")
    if (counts < 0).any():
        raise ValueError("confusion counts must be non-negative")
    row_totals = counts.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        row_share = np.where(row_totals[:, None] > 0, 100.0 * counts / row_totals[:, None], np.nan)
    size = 1.6 + 1.1 * len(labels)
    fig = new_figure(figsize=(size + 1.2, size), layout="constrained")
    ax = fig.add_subplot()
    cmap = matplotlib.colormaps["Blues"]
    image = ax.imshow(np.nan_to_num(row_share), cmap=cmap, norm=Normalize(0, 100))
    for (i, j), count in np.ndenumerate(counts):
        share = row_share[i, j]
        text = f"{_format_count(count)}\n" + ("n/a" if np.isnan(share) else f"{share:.1f} %")
        colour = "white" if not np.isnan(share) and share > 55 else "black"
        ax.text(j, i, text, ha="center", va="center", fontsize=9, color=colour)
    ax.set_xticks(range(len(labels)), labels)
    ax.set_yticks(range(len(labels)), labels)
    ax.set_xlabel("predicted class")
    ax.set_ylabel("true class")
    total = counts.sum()
    accuracy = np.trace(counts) / total if total > 0 else float("nan")
    ax.set_title(f"{_format_count(total)} samples, accuracy {100 * accuracy:.1f} %", fontsize=9)
    bar = fig.colorbar(image, ax=ax, shrink=0.85)
    bar.set_label("share of the true class's samples (%)")
    fig.suptitle(title, fontsize=11)
    return fig
