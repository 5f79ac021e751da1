"""Per-chip touch counts on 2-D skin layouts, in the style of the iCub skinGui maps.

Layouts come from `devrobot.sim.skin_layout.part_layout` (taxel positions in link frames) and
are flattened into map coordinates as if one looked at the skin from outside its surface with
the distal end (wrist, fingertips) up, so the left and right parts come out as mirror images:

- forearm: the cylinder unrolled, horizontal = -atan2(y, x) in degrees (0 deg = link +x,
  the outside view turns +y to the left), vertical = -z in mm (distance from the elbow along the
  forearm axis, wrist up); a chip across the +-180 deg seam is drawn on both edges;
- hand: the palm seen from the palmar side, horizontal = -x mm on the left hand and +x mm on
  the right (the thumb side is lateral on both), vertical = -z mm (fingers up); each
  fingertip's chip is drawn from its (x, -z) phalanx-frame taxels, placed above the palm at
  its finger (index, middle, ring, little) and beside it for the thumb.

Each chip is the convex hull of its 10 taxels. No pybullet here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from devrobot.icub import FINGERTIP_ORDER, part_kind
from devrobot.sim import body_model as bm
from devrobot.sim.skin_layout import chip_touch_counts, part_layout
from devrobot.viz import new_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "ChipShape",
    "chip_touch_counts",
    "convex_hull",
    "forearm_map",
    "hand_map",
    "part_map",
    "plot_skin_touch_map",
]

# Fingertip chips sit above the palm at their finger's base x, spread by this factor so that
# neighbouring chips (11.5 mm wide, fingers 12.3 mm apart) do not touch.
_FINGER_SPREAD = 1.35
_FINGERTIP_GAP_MM = 14.0  # from the palm's finger edge to a fingertip chip's centre
_THUMB_OFFSET_MM = (16.0, 22.0)  # thumb chip centre: beyond the palm's radial edge, height


@dataclass(frozen=True)
class ChipShape:
    """One chip on a 2-D map.

    `polygons`: one or more (k, 2) hulls in map coordinates (two when an unrolled chip crosses
    the seam); `taxels`: (10, 2) taxel points; `centre`: (2,) where its label goes;
    `name`: e.g. 'index' for a fingertip, '' elsewhere.
    """

    chip: int
    polygons: tuple[np.ndarray, ...]
    taxels: np.ndarray
    centre: np.ndarray
    name: str = ""


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull of (n, 2) points, counter-clockwise, without repeating the first vertex."""
    pts = np.unique(np.asarray(points, dtype=float), axis=0)  # sorted by x, then y
    if len(pts) <= 2:
        return pts

    def half(sequence: np.ndarray) -> list[np.ndarray]:
        chain: list[np.ndarray] = []
        for p in sequence:
            while len(chain) >= 2:
                a, b = chain[-2], chain[-1]
                cross = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
                if cross > 0:
                    break
                chain.pop()
            chain.append(p)
        return chain

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _wrap_deg(angle: np.ndarray) -> np.ndarray:
    """Angles in degrees mapped into [-180, 180)."""
    return (np.asarray(angle) + 180.0) % 360.0 - 180.0


def forearm_map(part: str) -> list[ChipShape]:
    """Unrolled forearm: (angle deg, mm from the elbow) per chip, outside view, wrist up."""
    layout = part_layout(part)
    if part_kind(part) != "forearm":
        raise ValueError(f"{part} is not a forearm")
    shapes = []
    for chip in range(layout.n_chips):
        xyz = layout.positions[layout.chip_of_slot == chip]
        around = -np.degrees(np.arctan2(xyz[:, 1], xyz[:, 0]))
        # Unwrap around the chip's circular mean so a chip on the seam stays in one piece.
        mean = np.degrees(np.angle(np.exp(1j * np.radians(around)).mean()))
        around = mean + _wrap_deg(around - mean)
        taxels = np.stack([around, -xyz[:, 2] * 1000.0], axis=1)
        hull = convex_hull(taxels)
        polygons = [hull]
        if hull[:, 0].max() > 180.0:
            polygons.append(hull - [360.0, 0.0])
        if hull[:, 0].min() < -180.0:
            polygons.append(hull + [360.0, 0.0])
        centre = np.array([_wrap_deg(mean), taxels[:, 1].mean()])
        shapes.append(ChipShape(chip, tuple(polygons), taxels, centre))
    return shapes


def hand_map(part: str) -> list[ChipShape]:
    """Palm seen from the palmar side (mm, fingers up) with the five fingertip chips around it."""
    layout = part_layout(part)
    if part_kind(part) != "hand":
        raise ValueError(f"{part} is not a hand")
    mirror = -1.0 if part.startswith("left") else 1.0  # lateral thumb side on both maps
    palm_top_mm = -(bm.PALM_CENTRE_Z - bm.PALM_HALF_EXTENTS[2]) * 1000.0
    finger_x_mm = {name: base_x * 1000.0 for name, base_x, _ in bm.FINGERS}
    anchors = {
        name: np.array([mirror * x * _FINGER_SPREAD, palm_top_mm + _FINGERTIP_GAP_MM])
        for name, x in finger_x_mm.items()
    }
    anchors["thumb"] = np.array(
        [mirror * (bm.PALM_HALF_EXTENTS[0] * 1000.0 + _THUMB_OFFSET_MM[0]), _THUMB_OFFSET_MM[1]]
    )
    shapes = []
    for chip in range(layout.n_chips):
        xyz = layout.positions[layout.chip_of_slot == chip] * 1000.0
        local = np.stack([mirror * xyz[:, 0], -xyz[:, 2]], axis=1)
        if chip < len(FINGERTIP_ORDER):
            name = FINGERTIP_ORDER[chip]
            taxels = local - local.mean(axis=0) + anchors[name]
        else:
            name, taxels = "", local
        shapes.append(ChipShape(chip, (convex_hull(taxels),), taxels, taxels.mean(axis=0), name))
    return shapes


def part_map(part: str) -> list[ChipShape]:
    """`forearm_map` or `hand_map` by the part's kind."""
    return forearm_map(part) if part_kind(part) == "forearm" else hand_map(part)


def _label_positions(shape: ChipShape, unrolled: bool) -> list[tuple[float, float]]:
    """Where the chip index goes: the centre, or the middle of each visible piece of a chip cut
    by the +-180 deg seam of an unrolled map."""
    if not unrolled or len(shape.polygons) == 1:
        return [(float(shape.centre[0]), float(shape.centre[1]))]
    spots = []
    for poly in shape.polygons:
        lo, hi = max(poly[:, 0].min(), -180.0), min(poly[:, 0].max(), 180.0)
        if hi - lo > 12.0:  # degrees: wide enough to hold a label
            spots.append(((lo + hi) / 2, float(shape.centre[1])))
    return spots


def _draw_part(ax: Axes, part: str, counts: np.ndarray, norm, cmap) -> None:
    from matplotlib.patches import Polygon, Rectangle

    never = "#e6e6e6"
    for shape in part_map(part):
        count = int(counts[shape.chip])
        face = cmap(norm(count)) if count > 0 else never
        for poly in shape.polygons:
            ax.add_patch(Polygon(poly, closed=True, facecolor=face, edgecolor="0.25", lw=0.8))
        ax.plot(shape.taxels[:, 0], shape.taxels[:, 1], ".", ms=1.5, color="0.35")
        luminance = np.dot(np.asarray(face if count > 0 else (0.9, 0.9, 0.9, 1))[:3],
                           (0.299, 0.587, 0.114))  # fmt: skip
        text_colour = "black" if luminance > 0.5 else "white"
        for x, y in _label_positions(shape, part_kind(part) == "forearm"):
            ax.text(x, y, f"{shape.chip}", ha="center", va="center", fontsize=7,
                    color=text_colour, fontweight="bold")  # fmt: skip
        if shape.name:
            top = shape.taxels[:, 1].max()
            ax.text(shape.centre[0], top + 2.0, shape.name, ha="center", va="bottom", fontsize=7)
    if part_kind(part) == "forearm":
        ax.set_xlim(-180, 180)
        ax.set_xticks(np.arange(-180, 181, 60))
        zs = -np.array(bm.FOREARM_CYLINDER) * 1000.0
        ax.set_ylim(zs.min() - 6, zs.max() + 6)
        ax.set_xlabel("angle around the forearm axis, -atan2(y, x) (deg; 0 = link +x)")
        ax.set_ylabel("along the axis from the elbow (mm)")
    else:
        hx_mm = bm.PALM_HALF_EXTENTS[0] * 1000.0
        palm_top_mm = -(bm.PALM_CENTRE_Z - bm.PALM_HALF_EXTENTS[2]) * 1000.0
        palm_height_mm = 2 * bm.PALM_HALF_EXTENTS[2] * 1000.0
        ax.add_patch(Rectangle((-hx_mm, palm_top_mm - palm_height_mm), 2 * hx_mm, palm_height_mm,
                               fill=False, ls="--", lw=0.8, ec="0.55", zorder=0))  # fmt: skip
        ax.text(0, palm_top_mm - palm_height_mm - 1.5, "palm", ha="center", va="top",
                fontsize=7, color="0.4")  # fmt: skip
        side = "left" if part.startswith("left") else "right"
        ax.set_xlim(-hx_mm - 30, hx_mm + 30)
        ax.set_ylim(0, 100)
        ax.set_aspect("equal")
        ax.set_xlabel(f"across the palm, {'-x' if side == 'left' else '+x'} (mm)")
        ax.set_ylabel("along the hand, -z (mm; fingers up)")


def plot_skin_touch_map(
    counts: Mapping[str, np.ndarray],
    messages: Mapping[str, int] | None = None,
    *,
    title: str = "Skin touch map: skin messages with any non-zero taxel, per chip",
) -> Figure:
    """Touch counts per chip of the four skin parts, left side left, right side right.

    `counts`: part -> (n_chips,) counts (see `chip_touch_counts`), missing parts drawn empty;
    `messages`: part -> number of skin messages read (shown in the panel titles). One shared
    colour scale; chips never touched are light grey.
    """
    import matplotlib
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    fig = new_figure(figsize=(13.0, 9.5), layout="constrained")
    grid = fig.add_gridspec(2, 3, width_ratios=(1, 1, 0.04), height_ratios=(1, 1.15))
    peak = max([int(np.max(c)) for c in counts.values() if len(c)] + [1])
    norm = Normalize(vmin=0, vmax=peak)
    cmap = matplotlib.colormaps["YlOrRd"]
    for col, side in enumerate(("left", "right")):
        for row, kind in enumerate(("forearm", "hand")):
            part = f"{side}_{kind}"
            ax = fig.add_subplot(grid[row, col])
            part_counts = np.asarray(counts.get(part, np.zeros(0)), dtype=np.int64)
            n_chips = len(part_map(part))
            if part_counts.size != n_chips:
                part_counts = np.zeros(n_chips, dtype=np.int64)
                status = "no skin data"
            else:
                touched = int((part_counts > 0).sum())
                n_msg = "" if messages is None else f"{messages.get(part, 0):,} messages, "
                status = f"{n_msg}{touched}/{n_chips} chips touched"
            view = "outside view, unrolled" if kind == "forearm" else "palm side"
            ax.set_title(f"{part.replace('_', ' ')} ({view})\n{status}", fontsize=10)
            _draw_part(ax, part, part_counts, norm, cmap)
    cax = fig.add_subplot(grid[:, 2])
    bar = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), cax=cax)
    bar.set_label("skin messages in which the chip had a non-zero taxel (count)")
    fig.suptitle(title + "\n(grey: never touched; labels: chip index)", fontsize=12)
    return fig
