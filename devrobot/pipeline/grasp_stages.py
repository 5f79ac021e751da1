"""The `devrobot grasp` commands: one learning run, and an evolution of the specification.

Settings come from a `GraspExperimentConfig` (`--config`, default the built-in one that
experiments/grasp_ligand.toml equals): its schedule and actuation for a learning run, its
fitness objects / seeds / schedule and evolution settings for an evolution, so that a command
run by hand reproduces the experiment's own stages.
"""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

from devrobot.config import ConfigError, GraspExperimentConfig, load_config
from devrobot.control.genome import NetworkSpec, spec_from_dict, spec_to_dict
from devrobot.pipeline.experiment import Progress, print_progress


def experiment_config(path: str | None) -> GraspExperimentConfig:
    return GraspExperimentConfig() if path is None else load_config(path, GraspExperimentConfig)


def read_genome(path: str | Path) -> NetworkSpec:
    """A specification from an evolution's best.json ({"spec": ...}) or a bare spec JSON."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: genome file not found") from None
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{path}: not JSON ({exc})") from None
    try:
        return spec_from_dict(data.get("spec", data))
    except (KeyError, TypeError, ValueError) as exc:
        raise ConfigError(f"{path}: not a network specification ({exc})") from None


def evolve_stage(
    config: GraspExperimentConfig, out: str | Path, progress: Progress = print_progress
) -> str:
    """Evolve (or resume) in `out`; returns the one-line summary."""
    from devrobot.pipeline.grasp_experiment import run_evolution

    out = Path(out)
    started = time.perf_counter()
    evolution = run_evolution(config, out, progress)
    curve = [g.best for g in evolution.generations]
    return (
        f"evolution: {len(curve)} generations x {config.evolution.population}, best fitness "
        f"{curve[0]:.3f} -> {max(curve):.3f} ({time.perf_counter() - started:.0f} s) -> "
        f"{out / 'best.json'}"
    )


def with_cycles(config: GraspExperimentConfig, cycles: int | None) -> GraspExperimentConfig:
    """The config with a learning run of `cycles` cycles (events that no longer fit dropped:
    no removal after the end, no holding test that would run past it)."""
    if cycles is None:
        return config
    s = config.schedule
    changes = {"cycles": cycles}
    if s.remove_cycle >= cycles:
        changes["remove_cycle"] = cycles
    if s.tilt_cycle and s.tilt_end > min(changes.get("remove_cycle", s.remove_cycle), cycles):
        changes["tilt_cycle"] = 0
    return replace(config, schedule=replace(s, **changes))


def learning_driver(config: GraspExperimentConfig, object_name: str, seed: int,
                    spec: NetworkSpec | None, learning: bool = True):  # fmt: skip
    """The driver of one learning run, built exactly as the experiment's trial of that object
    and seed builds it (same specification, same network seed)."""
    from devrobot.control.grasp_learning import GraspLearningRun
    from devrobot.control.ligand import LigandReceptorNetwork
    from devrobot.pipeline.grasp import Trial, trial_spec
    from devrobot.rng import make_rngs

    trial = Trial(object_name, seed, None if spec is None else spec_to_dict(spec),
                  config.schedule, config.actuation, learning, hand=config.hand)  # fmt: skip

    def build() -> GraspLearningRun:
        rngs = make_rngs(seed)
        network = LigandReceptorNetwork(trial_spec(trial, rngs["world"]), rngs["controller"])
        return GraspLearningRun(network, object_name, config.schedule, config.actuation)

    return trial, build


def learn_stage(
    config: GraspExperimentConfig,
    object_name: str,
    seed: int,
    out: str | Path,
    *,
    spec: NetworkSpec | None = None,
    learning: bool = True,
    gui: bool = False,
    progress: bool = True,
) -> str:
    """One learning run recorded as a grasp session in `out` (dumps, ground truth, checkpoints;
    a killed run resumes when the command is run again), then `learning.json` (the trial's
    numbers, per-cycle records, weight snapshots) and its figures; returns the summary line."""
    from devrobot.config import GraspSessionConfig
    from devrobot.grasp_session import GraspSession
    from devrobot.io.atomic import atomic_write_json
    from devrobot.pipeline.grasp import trial_metrics
    from devrobot.sim.objects import object_spec

    object_spec(object_name)  # an unknown object is an error before anything is written
    out = Path(out)
    trial, build = learning_driver(config, object_name, seed, spec, learning)
    trial = replace(trial, keep_records=True, keep_weights=True)
    if (out / "summary.json").exists():
        raise FileExistsError(f"{out} holds a finished run; choose another --out")
    if (out / "checkpoint.json").exists():
        session = GraspSession.resume(out, build, progress=progress, gui=gui)
    else:
        session_config = GraspSessionConfig(hand=config.hand, seed=seed)
        # the driver ends the run; the session's own time limit must not come first
        duration = config.schedule.cycles * session_config.control_dt + 1.0
        session_config = replace(session_config, max_duration=duration)
        session = GraspSession(session_config, out, build(), progress=progress, gui=gui)
    summary = session.run()
    metrics = trial_metrics(trial, session.driver)
    metrics["spec"] = trial.spec
    atomic_write_json(out / "learning.json", metrics)
    figures = write_run_figures(metrics, config.schedule, out / "figures")

    def share(key: str) -> str:
        value = metrics[key]
        return "n/a" if value != value else f"{value:.0%}"  # nan: no such window in the run

    held = (
        f"held {bool(metrics['success'])} (hold force {metrics['hold_force']:.2f} N)"
        if config.schedule.tilt_cycle
        else "no holding test in this run"
    )
    return (
        f"{summary.line()}; learning: {held}, random firing "
        f"{share('firing.random_share_start')} -> {share('firing.random_share_before_removal')}"
        f" -> {share('firing.random_share_after_removal')} -> {out / 'learning.json'}, "
        f"{len(figures)} figures in {out / 'figures'}"
    )


def write_run_figures(result: dict, schedule, figures: Path) -> list[Path]:
    """Fig. 8 (neurons firing randomly / by themselves per cycle) and Fig. 10 (weights at the
    snapshot cycles) of one learning run's `learning.json` dict."""
    import numpy as np

    from devrobot.viz import save_figure
    from devrobot.viz.grasp_plots import (
        firing_counts,
        plot_firing_per_cycle,
        plot_weight_snapshots,
    )  # fmt: skip

    figures.mkdir(parents=True, exist_ok=True)
    label = f"{result['object']}, seed {result['seed']}"
    written = [save_figure(plot_firing_per_cycle([(label, *firing_counts([result]))], schedule),
                           figures / "firing_per_cycle.png")]  # fmt: skip
    snapshots = {int(k): np.asarray(v) for k, v in result.get("weights_hidden_motor", {}).items()}
    if snapshots:
        written.append(save_figure(plot_weight_snapshots(snapshots), figures / "weights.png"))
    return written
