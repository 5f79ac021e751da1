"""Grasp-learning trials: one learning run of a network specification on one object and seed.

A trial builds the grasp scene and the ligand-receptor network, runs the schedule of
`devrobot.control.grasp_learning` (place, explore, grasp, the tilted holding test, removal,
re-opening) and returns flat numbers: whether the object was held, the holding force, and the
Fig. 8 shares of randomly firing motor neurons. Trials are independent and picklable, so the
evolution and the experiment run them as `devrobot.scale` tasks (`map_trials`).

Morphology changes (the paper's future work): `disabled_pads` read zero, `weak_servo` is
scaled to `weak_factor` of its stall torque, `friction` is the covering of the hand's links.
With `learning=False` the network never changes its weights (learning rate 0): the
"before learning" baseline of exploration alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from devrobot.config import ActuationSettings, GraspSchedule, Morphology
from devrobot.control.grasp_learning import GraspLearningRun
from devrobot.control.ligand import (
    LigandReceptorNetwork,
    NetworkSpec,
    default_spec,
    spec_from_dict,
)
from devrobot.rng import make_rngs

SHARE_WINDOW = 10  # cycles averaged for each Fig. 8 share


@dataclass(frozen=True)
class Trial:
    """One learning run: specification (None: the hand-designed default), object, seed."""

    object_name: str
    seed: int
    spec: dict | None = None
    schedule: GraspSchedule = field(default_factory=GraspSchedule)
    actuation: ActuationSettings = field(default_factory=ActuationSettings)
    learning: bool = True
    morphology: Morphology = field(default_factory=Morphology)
    keep_records: bool = False  # per-cycle records (Fig. 8)
    keep_weights: bool = False  # hidden->motor weights at the schedule's snapshot cycles (Fig. 10)
    hand: str = "tendon13"


def trial_spec(trial: Trial, rng: np.random.Generator) -> NetworkSpec:
    spec = default_spec(rng) if trial.spec is None else spec_from_dict(trial.spec)
    return spec if trial.learning else replace(spec, learning_rate=0.0)


def start_trial(trial: Trial):
    """The learning run and the scene of a trial, reset and ready for its first cycle (the
    seeded streams make a trial a pure function of its `Trial`); the caller closes the scene."""
    from devrobot.sim.grasp_scene import build_scene  # the pipeline imports pybullet only here

    rngs = make_rngs(trial.seed)
    network = LigandReceptorNetwork(trial_spec(trial, rngs["world"]), rngs["controller"])
    scene = build_scene(trial.hand, trial.morphology, sensor_rng=rngs["hand_noise"])
    run = GraspLearningRun(network, trial.object_name, trial.schedule, trial.actuation)
    run.reset(scene)
    return run, scene


def run_trial(trial: Trial) -> dict:
    """Run one trial; returns flat metrics (and the per-cycle records if `keep_records`)."""
    run, scene = start_trial(trial)
    try:
        while not run.done:
            run.cycle(scene)
    finally:
        scene.close()
    return trial_metrics(trial, run)


def trial_metrics(trial: Trial, run: GraspLearningRun) -> dict:
    """Flat numbers of a finished run (Fig. 8 shares are of all motor neurons)."""
    s = trial.schedule
    random_share = np.array([r.fired_random / max(r.n_motor, 1) for r in run.records])
    self_share = np.array([r.fired_self / max(r.n_motor, 1) for r in run.records])

    def window(share: np.ndarray, start: int, stop: int) -> float:
        part = share[max(start, 0) : max(stop, 0)]
        return float(part.mean()) if len(part) else float("nan")

    removal = min(s.remove_cycle, s.cycles)
    before = (removal - SHARE_WINDOW, removal)
    out = {
        "object": trial.object_name,
        "seed": trial.seed,
        "success": float(bool(run.hold_success)),
        "hold_force": float(run.hold_force or 0.0),
        "firing.random_share_start": window(random_share, s.place_cycle,
                                            s.place_cycle + SHARE_WINDOW),
        "firing.random_share_before_removal": window(random_share, *before),
        "firing.random_share_after_removal": window(random_share, removal + SHARE_WINDOW,
                                                    removal + 3 * SHARE_WINDOW),
        "firing.self_share_before_removal": window(self_share, *before),
    }  # fmt: skip
    if trial.keep_records:
        out["records"] = [r.to_dict() for r in run.records]
    if trial.keep_weights:
        out["weights_hidden_motor"] = run.weight_snapshots
    return out


def map_trials(trials: list[Trial], workers: int = 1, executor=None) -> list[dict]:
    """Run trials, results in order, through `devrobot.scale.map_calls` (this process,
    `workers` spawned processes, or an enclosing `devrobot.scale.using` block's executor);
    the numbers do not depend on which."""
    from devrobot.scale.mapping import map_calls

    return map_calls(run_trial, trials, workers=workers, executor=executor)
