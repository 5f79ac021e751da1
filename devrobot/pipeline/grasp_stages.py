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
from devrobot.control.genome import NetworkSpec, spec_from_dict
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
