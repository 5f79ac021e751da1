"""Offscreen renders of robot configurations with PyBullet's software renderer.

The one module of `devrobot.viz` that needs pybullet (through `devrobot.sim`): import it lazily
where pybullet may be missing. `render_configuration` poses a `SelfTouchScene` (teleport, no
dynamics) and returns the RGB image; `render_configurations` builds a scene from a session config
for a batch of poses; `plot_render_grid` lays images out with titles.

World frame: z up, x forward, y to the robot's left; the base stands at z = 0.6 m, the chest
spans z 0.7-0.9 m and the arms work in front of it (x 0.1-0.35 m).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from devrobot.sim.backend import Camera
from devrobot.viz import new_figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from devrobot.config import SessionConfig
    from devrobot.sim.scene import SelfTouchScene

__all__ = [
    "DEFAULT_CAMERA",
    "Camera",
    "plot_render_grid",
    "render_configuration",
    "render_configurations",
    "render_scene",
]


DEFAULT_CAMERA = Camera()
"""From the front, a little to the robot's left and above: chest, both arms and hands in view
(the robot's left arm is on the image's right), 320x320."""


def render_scene(scene: SelfTouchScene, camera: Camera = DEFAULT_CAMERA) -> np.ndarray:
    """The scene as it is now: (height, width, 3) uint8 RGB, ER_TINY_RENDERER (no GPU/GUI)."""
    return scene.backend.render(camera)


def render_configuration(
    scene: SelfTouchScene, motors_deg: np.ndarray, camera: Camera = DEFAULT_CAMERA
) -> np.ndarray:
    """Teleport `scene` to `motors_deg` ((35,) degrees: torso, left arm, right arm) and render.

    Returns (height, width, 3) uint8 RGB. The scene keeps the new configuration.
    """
    motors = np.asarray(motors_deg, dtype=float)
    if motors.shape != (scene.n_motors,):
        raise ValueError(f"expected ({scene.n_motors},) motor angles, got {motors.shape}")
    scene.set_configuration(motors)
    return render_scene(scene, camera)


def render_configurations(
    config: SessionConfig,
    motors_deg: Sequence[np.ndarray],
    camera: Camera = DEFAULT_CAMERA,
) -> list[np.ndarray]:
    """Render each (35,) configuration in one fresh scene built like the session's robot."""
    from devrobot.sim.scene import SelfTouchScene

    scene = SelfTouchScene(config.physics, config.torso, config.skin, config.control_dt)
    try:
        return [render_configuration(scene, motors, camera) for motors in motors_deg]
    finally:
        scene.close()


def plot_render_grid(
    images: Sequence[np.ndarray],
    titles: Sequence[str],
    *,
    title: str = "Robot in touch configurations",
    columns: int = 3,
) -> Figure:
    """Images in a grid of `columns`, each with its title."""
    if len(images) != len(titles):
        raise ValueError(f"{len(images)} images but {len(titles)} titles")
    n = max(len(images), 1)
    columns = max(1, min(columns, n))
    rows = -(-n // columns)
    fig = new_figure(figsize=(3.6 * columns, 3.9 * rows + 0.6), layout="constrained")
    axes = fig.subplots(rows, columns, squeeze=False)
    for k, ax in enumerate(axes.flat):
        ax.set_axis_off()
        if k < len(images):
            ax.imshow(images[k], interpolation="antialiased")
            ax.set_title(titles[k], fontsize=8)
    fig.suptitle(title, fontsize=11)
    return fig
