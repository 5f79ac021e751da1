"""Robot renders of what the models learned (seed 001 Figs 5.1 and 5.9).

- `som_neuron_motors`: a proprioceptive SOM's neurons as full 35-motor configurations;
- `plot_som_neuron_renders`: thesis Fig 5.1, each neuron's configuration rendered offscreen and
  laid out on the map grid;
- `plot_backward_predictions`: thesis Fig 5.9, original configurations above the ones BAL
  predicted backward from touch.

A proprioceptive SOM learns one chain of one arm from normalized joints (16 per arm, in
`devrobot.icub.ARM_MOTORS` order, left arm then right): the forearm chain is arm joints 0-4
(shoulder pitch, roll, yaw, elbow, wrist pronosupination), the hand chain joints 5-15 (wrist
pitch, yaw and the 9 hand motors). A scene configuration is 35 motors in degrees: torso 3, left
arm 16, right arm 16. Rendering needs pybullet (through `devrobot.viz.render`, imported when a
render is asked for); `som_neuron_motors` does not.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np

from devrobot.data.preprocess import denormalize_joints
from devrobot.icub import ARM_MOTORS, CHAIN_JOINTS, SIDES, TORSO_MOTORS
from devrobot.viz import new_figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from devrobot.config import SessionConfig
    from devrobot.sim.backend import Camera

__all__ = [
    "N_SCENE_MOTORS",
    "chain_motor_names",
    "chain_motor_slots",
    "plot_backward_predictions",
    "plot_som_neuron_renders",
    "som_neuron_motors",
]

N_SCENE_MOTORS = len(TORSO_MOTORS) + len(SIDES) * len(ARM_MOTORS)
"""35: torso, left arm, right arm (the `SelfTouchScene` motor vector)."""

NEURON_RENDER_SIZE = 160  # pixels, square: 60 neurons of a 9 x 12 map render in a few seconds
PREDICTION_RENDER_SIZE = 240
NEURON_VIEW_DISTANCE_M = 0.62  # default neuron view: closer than the render default (0.72 m),
NEURON_VIEW_SHIFT_M = 0.05  # its target moved this far towards the chain's arm and forward,
NEURON_VIEW_DROP_M = 0.02  # and this far down: both arms fill the image


def _split_chain(chain: str) -> tuple[str, str]:
    side, _, kind = chain.partition("_")
    if side not in SIDES or kind not in CHAIN_JOINTS:
        names = [f"{s}_{k}" for s in SIDES for k in CHAIN_JOINTS]
        raise ValueError(f"unknown chain {chain!r}; expected one of {names}")
    return side, kind


def chain_motor_slots(chain: str) -> np.ndarray:
    """Indices into the 35-motor scene vector of the chain's joints, e.g. 3..7 for
    'left_forearm' and 24..34 for 'right_hand'."""
    side, kind = _split_chain(chain)
    arm_start = len(TORSO_MOTORS) + SIDES.index(side) * len(ARM_MOTORS)
    return arm_start + np.asarray(CHAIN_JOINTS[kind], dtype=np.int64)


def chain_motor_names(chain: str) -> list[str]:
    """Scene motor names of the chain, e.g. 'left_elbow' (also good SOM feature names)."""
    side, kind = _split_chain(chain)
    return [f"{side}_{ARM_MOTORS[k]}" for k in CHAIN_JOINTS[kind]]


def som_neuron_motors(
    weights: np.ndarray,
    chain: str,
    base_motors_deg: np.ndarray,
    ranges: str | np.ndarray = "thesis",
) -> np.ndarray:
    """(n_units, 35) scene configurations in degrees, one per SOM neuron.

    `weights`: (n_units, n_chain) normalized joint values of the chain's joints (5 for a
    forearm chain, 11 for a hand chain), as in ``SOM.weights_``; `chain`: 'left_forearm',
    'left_hand', 'right_forearm' or 'right_hand'; `base_motors_deg`: (35,) degrees for every
    motor the chain does not hold (torso, the other joints of the arm, the other arm);
    `ranges`: the 16-joint min/max table of `devrobot.data.preprocess.denormalize_joints`
    ("thesis", "icubsim" or a (16, 2) array).
    """
    _, kind = _split_chain(chain)
    joints = np.asarray(CHAIN_JOINTS[kind])
    values = np.asarray(weights, dtype=float)
    if values.ndim != 2 or values.shape[1] != joints.size:
        raise ValueError(
            f"{chain}: expected (n_units, {joints.size}) normalized weights of arm joints "
            f"{joints[0]}-{joints[-1]}, got shape {values.shape}"
        )
    base = np.asarray(base_motors_deg, dtype=float)
    if base.shape != (N_SCENE_MOTORS,):
        raise ValueError(
            f"base_motors_deg must be ({N_SCENE_MOTORS},) degrees (torso, left arm, right "
            f"arm), got shape {base.shape}"
        )
    if not np.isfinite(values).all() or not np.isfinite(base).all():
        raise ValueError("weights and base configuration must be finite")
    arm_normalized = np.zeros((len(values), len(ARM_MOTORS)))
    arm_normalized[:, joints] = values
    degrees = denormalize_joints(arm_normalized, ranges)[:, joints]
    motors = np.tile(base, (len(values), 1))
    motors[:, chain_motor_slots(chain)] = degrees
    return motors


def _camera(camera: Camera | None, size: int, chain: str | None = None) -> Camera:
    """`camera`, or the render module's default view at size x size pixels; for a `chain`,
    closer and centred between the hands, a little towards the chain's arm."""
    from devrobot.viz.render import DEFAULT_CAMERA

    if camera is not None:
        return camera
    view = replace(DEFAULT_CAMERA, width=size, height=size)
    if chain is None:
        return view
    side, _ = _split_chain(chain)
    x, y, z = view.target
    towards_arm = NEURON_VIEW_SHIFT_M if side == "left" else -NEURON_VIEW_SHIFT_M  # +y: left
    target = (x + NEURON_VIEW_SHIFT_M, y + towards_arm, z - NEURON_VIEW_DROP_M)
    return replace(view, target=target, distance=NEURON_VIEW_DISTANCE_M)


def _shown_units(rows: int, cols: int, step: int, max_units: int | None):
    """Row and column indices shown: every `step`-th, stepped up until <= `max_units`."""
    if step < 1:
        raise ValueError(f"step must be >= 1, got {step}")
    if max_units is not None and max_units < 1:
        raise ValueError(f"max_units must be >= 1, got {max_units}")
    while True:
        shown_rows, shown_cols = np.arange(0, rows, step), np.arange(0, cols, step)
        if max_units is None or shown_rows.size * shown_cols.size <= max_units:
            return shown_rows, shown_cols
        step += 1


def plot_som_neuron_renders(
    config: SessionConfig,
    som: Any,
    chain: str,
    base_motors_deg: np.ndarray,
    ranges: str | np.ndarray = "thesis",
    camera: Camera | None = None,
    *,
    step: int = 1,
    max_units: int | None = None,
    title: str | None = None,
) -> Figure:
    """Thesis Fig 5.1: every neuron's configuration rendered, laid out on the SOM grid.

    `som`: a fitted SOM on the chain's normalized joints (``weights_``, ``grid``); `chain`,
    `base_motors_deg`, `ranges`: as in `som_neuron_motors`; `camera`: default the render
    module's view at 120 x 120 pixels, 1 m away and shifted 8 cm towards the chain's arm.
    `step`: show every step-th row and column (the thesis showed every second neuron of its
    9 x 12 maps); `max_units`: raise the step until at most this many neurons are shown. Row
    and column map indices are on the edges.
    """
    from devrobot.viz.render import render_configurations

    rows, cols = (int(g) for g in som.grid)
    weights = np.asarray(som.weights_, dtype=float)
    if weights.shape[0] != rows * cols:
        raise ValueError(f"{weights.shape[0]} weight vectors for a {rows} x {cols} map")
    shown_rows, shown_cols = _shown_units(rows, cols, step, max_units)
    units = (shown_rows[:, None] * cols + shown_cols[None, :]).ravel()
    motors = som_neuron_motors(weights[units], chain, base_motors_deg, ranges)
    images = render_configurations(config, list(motors), _camera(camera, NEURON_RENDER_SIZE, chain))

    n_rows, n_cols = shown_rows.size, shown_cols.size
    cell = 1.25
    fig = new_figure(figsize=(cell * n_cols + 0.6, cell * n_rows + 0.9))
    grid = fig.add_gridspec(
        n_rows, n_cols, left=0.45 / (cell * n_cols + 0.6), right=0.99, bottom=0.02,
        top=1 - 0.75 / (cell * n_rows + 0.9), wspace=0.03, hspace=0.03,
    )  # fmt: skip
    for k, (image, unit) in enumerate(zip(images, units)):
        r, c = divmod(k, n_cols)
        ax = fig.add_subplot(grid[r, c], label=f"unit {unit}")
        ax.imshow(image, interpolation="antialiased")
        ax.set_xticks([])
        ax.set_yticks([])
        for spine in ax.spines.values():
            spine.set_visible(False)
        if r == 0:
            ax.set_title(str(shown_cols[c]), fontsize=7, pad=2)
        if c == 0:
            ax.set_ylabel(str(shown_rows[r]), fontsize=7, rotation=0, ha="right", va="center")
    sub = "every neuron" if n_rows * n_cols == rows * cols else f"{n_rows} x {n_cols} neurons"
    heading = title or f"SOM of the {chain.replace('_', ' ')}: neuron configurations"
    fig.suptitle(
        f"{heading}\n{rows} x {cols} map, {sub} shown (column index on top, row index left)",
        fontsize=10,
    )
    return fig


def plot_backward_predictions(
    config: SessionConfig,
    pairs: Sequence[tuple[np.ndarray, np.ndarray]],
    titles: Sequence[str] | None = None,
    camera: Camera | None = None,
    *,
    title: str = "Backward prediction: configurations predicted from touch",
) -> Figure:
    """Thesis Fig 5.9: per column the original configuration (top) and the one predicted from
    its touch (bottom).

    `pairs`: (original, predicted) (35,) motor vectors in degrees; `titles`: one per column
    (default "sample k"); `camera`: default the render module's view at 240 x 240 pixels.
    Under each predicted image: the mean absolute difference over the 32 arm motors.
    """
    from devrobot.viz.render import render_configurations

    if len(pairs) == 0:
        raise ValueError("no (original, predicted) pairs to render")
    configurations = []
    for k, pair in enumerate(pairs):
        if len(pair) != 2:
            raise ValueError(f"pair {k} must be (original, predicted), got {len(pair)} items")
        for given in pair:
            motors = np.asarray(given, dtype=float)
            if motors.shape != (N_SCENE_MOTORS,):
                raise ValueError(f"pair {k}: expected ({N_SCENE_MOTORS},) degrees, got "
                                 f"{motors.shape}")  # fmt: skip
            configurations.append(motors)
    columns = [f"sample {k}" for k in range(len(pairs))] if titles is None else list(titles)
    if len(columns) != len(pairs):
        raise ValueError(f"{len(columns)} titles for {len(pairs)} pairs")
    images = render_configurations(config, configurations, _camera(camera, PREDICTION_RENDER_SIZE))
    n = len(pairs)
    fig = new_figure(figsize=(2.6 * n + 0.8, 5.9), layout="constrained")
    axes = fig.subplots(2, n, squeeze=False)
    arm = slice(len(TORSO_MOTORS), N_SCENE_MOTORS)
    for k in range(n):
        original, predicted = configurations[2 * k], configurations[2 * k + 1]
        for row in range(2):
            ax = axes[row, k]
            ax.imshow(images[2 * k + row], interpolation="antialiased")
            ax.set_xticks([])
            ax.set_yticks([])
        axes[0, k].set_title(columns[k], fontsize=9)
        difference = float(np.mean(np.abs(predicted[arm] - original[arm])))
        axes[1, k].set_xlabel(f"mean |difference| over arm motors {difference:.1f} deg",
                              fontsize=7)  # fmt: skip
    axes[0, 0].set_ylabel("original", fontsize=10)
    axes[1, 0].set_ylabel("predicted from touch", fontsize=10)
    fig.suptitle(title, fontsize=11)
    return fig
