"""Plots and robot renders of babbling sessions.

- `skin_map`: per-chip touch counts drawn on 2-D skin layouts (skinGui style), no pybullet;
- `session_plots`: joint trajectories and touch timelines from dumps and ground truth, no
  pybullet;
- `render`: PyBullet offscreen renders of robot configurations (the only module here that
  imports pybullet; import it lazily).
- `model_plots`: SOM planes, MRF-SOM touch maps, BAL curves, result tables, no pybullet;
- `model_renders`: SOM neurons and BAL backward predictions as robot renders (pybullet, lazily).

Figures are built on `matplotlib.figure.Figure` with an explicit Agg canvas (`new_figure`), so
nothing here touches pyplot or the process-wide matplotlib backend; `save_figure` writes a PNG
atomically.
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from devrobot.io.atomic import atomic_write_bytes

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["FIGURE_DPI", "new_figure", "save_figure"]

FIGURE_DPI = 110


def new_figure(**kwargs: Any) -> Figure:
    """A matplotlib Figure drawn by its own Agg canvas (no pyplot, no global backend switch)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, path: str | os.PathLike[str], *, dpi: int = FIGURE_DPI) -> Path:
    """Render `fig` as PNG and write it atomically to `path`; returns the path."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    return atomic_write_bytes(path, buffer.getvalue())
