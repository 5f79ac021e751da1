"""Robot renders of grasp-learning trials (seed 004 Figs. 4 and 11), replayed in physics.

A trial is a pure function of its `Trial` (seeded streams, one process), so replaying it in a
fresh scene reproduces the stored run cycle for cycle: `replay_frames` runs the trial's learning
run up to the last cycle asked for, renders the scene after each asked cycle with PyBullet's
tiny renderer, and checks the replayed records against the stored ones (a mismatch is reported,
never hidden). Needs pybullet (imported through `devrobot.pipeline.grasp.build_scene` and
`devrobot.viz.render` only when called).

Frames: world z up; the hand's palm faces up with the fingers along +x; the camera looks at
the hand's palm centre (where objects are placed, `HandModel.palm_centre`) from the
fingertips' side, a little to the thumb's, and above.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from devrobot.config import GraspSchedule
    from devrobot.pipeline.grasp import Trial
    from devrobot.sim.backend import Camera

__all__ = ["RENDER_SIZE", "Replay", "hand_camera", "hold_frames", "plot_frames", "replay_frames"]

RENDER_SIZE = 200  # pixels, square: the tiny renderer draws one in about 0.02 s
VIEW_DISTANCE_M = 0.30
VIEW_YAW_DEG = 210.0  # from the fingertips' side, a little to the thumb's
VIEW_PITCH_DEG = -32.0
TARGET_ABOVE_PALM_M = 0.01  # camera target: this far above the hand's palm centre
MATCH_FIELDS = ("fired_random", "fired_self", "fingers", "finger_force", "palm_force")


@dataclass
class Replay:
    """Images of one replayed trial: frame label -> (cycle, (h, w, 3) uint8 RGB); `diverged`:
    the first cycle whose replayed record differs from the stored one (None: identical, or
    nothing stored to compare)."""

    images: dict[str, tuple[int, np.ndarray]]
    records: list[dict]
    diverged: int | None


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


def _first_difference(replayed: Sequence[dict], stored: Sequence[dict]) -> int | None:
    for new, old in zip(replayed, stored):
        if any(new[f] != old.get(f) for f in MATCH_FIELDS):
            return int(new["cycle"])
    return None


def replay_frames(
    trial: Trial,
    frames: Mapping[str, int],
    stored_records: Sequence[dict] | None = None,
    size: int = RENDER_SIZE,
) -> Replay:
    """Replay `trial` from its start through the last of `frames` (label -> cycle) and render
    the scene after each of those cycles; compare with `stored_records` if given."""
    from devrobot.control.grasp_learning import GraspLearningRun
    from devrobot.control.ligand import LigandReceptorNetwork
    from devrobot.pipeline.grasp import build_scene, trial_spec
    from devrobot.rng import make_rngs

    if not frames:
        raise ValueError("no frames to render")
    last = max(frames.values())
    if not 0 <= last < trial.schedule.cycles:
        raise ValueError(f"frame cycle {last} outside the run's {trial.schedule.cycles} cycles")
    wanted: dict[int, list[str]] = {}
    for label, cycle in frames.items():
        wanted.setdefault(int(cycle), []).append(label)
    rngs = make_rngs(trial.seed)  # the streams of `devrobot.pipeline.grasp.run_trial`
    network = LigandReceptorNetwork(trial_spec(trial, rngs["world"]), rngs["controller"])
    scene = build_scene(trial, rngs["hand_noise"])
    images: dict[str, tuple[int, np.ndarray]] = {}
    try:
        run = GraspLearningRun(network, trial.object_name, trial.schedule, trial.actuation)
        run.reset(scene)
        while run.cycle_index <= last:
            cycle = run.cycle_index
            run.cycle(scene)
            if cycle in wanted:
                image = scene.backend.render(hand_camera(scene, size))
                for label in wanted[cycle]:
                    images[label] = (cycle, image)
    finally:
        scene.close()
    records = [r.to_dict() for r in run.records]
    diverged = _first_difference(records, stored_records) if stored_records else None
    return Replay({label: images[label] for label in frames}, records, diverged)


def plot_frames(
    images: Sequence[np.ndarray], titles: Sequence[str], *, title: str, columns: int | None = None
) -> Figure:
    """A row (or grid of `columns`) of renders with their titles."""
    from devrobot.viz.render import plot_render_grid

    return plot_render_grid(images, titles, title=title, columns=columns or len(images))
