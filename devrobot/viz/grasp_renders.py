"""Robot renders of the grasp scene (seed 004 Figs. 4 and 11).

- `hand_camera` / `render_hand`: the hand and its object through PyBullet's tiny renderer,
  from a camera that follows the palm (and its tilt in the holding test);
- `hold_frames`: the moments of a learning run worth showing (Fig. 4);
- `plot_frames`: a row of renders with titles.

The scene is passed in (the replay of a trial that produces it is the report's,
`devrobot.pipeline.grasp_report.replay_frames`). Needs pybullet only through the scene and
`devrobot.viz.render`, imported when called.

Frames: world z up; the hand's palm faces up with the fingers along +x; the camera looks at
the hand's palm centre (where objects are placed, `HandModel.palm_centre`) from the
fingertips' side, a little to the thumb's, and above.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from devrobot.config import GraspSchedule
    from devrobot.sim.backend import Camera

__all__ = ["RENDER_SIZE", "hand_camera", "hold_frames", "plot_frames", "render_hand"]

RENDER_SIZE = 200  # pixels, square: the tiny renderer draws one in about 0.02 s
VIEW_DISTANCE_M = 0.30
VIEW_YAW_DEG = 210.0  # from the fingertips' side, a little to the thumb's
VIEW_PITCH_DEG = -32.0
TARGET_ABOVE_PALM_M = 0.01  # camera target: this far above the hand's palm centre


def hand_camera(scene, size: int = RENDER_SIZE) -> Camera:
    """A camera on the palm as it is now (it follows the tilt of the holding test)."""
    from devrobot.sim.backend import Camera

    palm_xyz, rot = scene.hand.palm_pose()
    target = palm_xyz + rot @ (np.asarray(scene.model.palm_centre) + [0, 0, TARGET_ABOVE_PALM_M])
    return Camera(target=tuple(float(v) for v in target), distance=VIEW_DISTANCE_M,
                  yaw=VIEW_YAW_DEG, pitch=VIEW_PITCH_DEG, width=size, height=size)  # fmt: skip


def hold_frames(schedule: GraspSchedule) -> dict[str, int]:
    """Fig. 4's moments of a run, label -> cycle after which to render: fingers extended, the
    object just placed, the grasp before the holding test, and the end of the tilted hold (the
    moment the hold is judged; without a test, the last cycle before removal)."""
    s = schedule
    last = (s.hold_end if s.tilt_cycle else min(s.remove_cycle, s.cycles)) - 1
    grasp = (s.tilt_cycle if s.tilt_cycle else last + 1) - 1
    frames = {
        "fingers extended": max(s.place_cycle - 1, 0),
        "object placed": min(s.place_cycle + 3, grasp),
        "explored, before the test": grasp,
        "end of the holding test" if s.tilt_cycle else "before removal": last,
    }
    return dict(sorted(frames.items(), key=lambda item: item[1]))


def render_hand(scene, size: int = RENDER_SIZE) -> np.ndarray:
    """The grasp scene as it is now through `hand_camera`: (size, size, 3) uint8 RGB."""
    return scene.backend.render(hand_camera(scene, size))


def plot_frames(
    images: Sequence[np.ndarray], titles: Sequence[str], *, title: str, columns: int | None = None
) -> Figure:
    """A row (or grid of `columns`) of renders with their titles."""
    from devrobot.viz.render import plot_render_grid

    return plot_render_grid(images, titles, title=title, columns=columns or len(images))
