"""The grasp-learning experiment of seed 004 (`devrobot experiment run
experiments/grasp_ligand.toml`).

Stages, each a list of independent trials (`devrobot.pipeline.grasp.Trial`) cached one file per
trial, so a killed run resumes where it stopped:

    before      hand-designed specification, learning off (exploration alone), objects x seeds
    after       the same with learning on (Fig. 4 / Fig. 8 runs); both also on heldout_objects
                x heldout_seeds (`*_heldout`): the actuation was tuned on objects x seeds
    evolution   CMA-ES over specifications; fitness = grasp success and hold force on
                fitness_objects x fitness_seeds only (devrobot.control.evolution)
    evolved     the best specification on objects x seeds (beside "after"), on the fitness's
                own objects and seeds (its training score), and on heldout_objects x
                heldout_seeds that the fitness never saw
    robustness  the evolved specification on a changed hand (2 pads dead, a weak motor, a
                high-friction covering), learning from scratch, objects x seeds

Numbers: every key is {"mean", "std", "values"} over seeds, a seed's value being its mean over
the stage's objects. Layout::

    <out>/config.json  <out>/trials/<stage>/<object>-<seed>.json  <out>/evolution/
    <out>/results.json  <out>/report.md  <out>/figures/
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from devrobot.config import GraspExperimentConfig, Morphology
from devrobot.control.evolution import evolve
from devrobot.control.genome import default_spec, spec_to_dict
from devrobot.io.atomic import atomic_write_json
from devrobot.pipeline.experiment import (
    Progress,
    aggregate,
    claim_experiment_dir,
    print_progress,
    software_versions,
)
from devrobot.pipeline.grasp import Trial, map_trials

FIRING_KEYS = (
    "firing.random_share_start", "firing.random_share_before_removal",
    "firing.random_share_after_removal", "firing.self_share_before_removal",
)  # fmt: skip
FITNESS_FORCE_WEIGHT = 0.25  # fitness = success share + this x mean hold force / FULL_FORCE
FULL_FORCE = 2.0  # N of summed finger-pad force that counts as a firm hold

RESULT_KEYS = (
    "success.before_learning", "success.after_learning", "success.evolved",
    "success.evolved_training", "success.evolved_heldout", "success.before_learning_heldout",
    "success.after_learning_heldout", "hold_force.after_learning",
    "hold_force.evolved", "firing.random_share_start", "firing.random_share_before_removal",
    "firing.random_share_after_removal", "evolution.best_fitness_first",
    "evolution.best_fitness_last", "evolution.wall_s",
    "robustness.<change>.success", "robustness.<change>.cycles_to_grasp",
    "cycles_to_grasp.evolved",
)  # fmt: skip
"""The stable keys of `results.json["metrics"]` (each {"mean", "std", "values"})."""


def _trial_file(out: Path, stage: str, trial: Trial) -> Path:
    return out / "trials" / stage / f"{trial.object_name}-{trial.seed}.json"


SLIM_FIELDS = ("cycle", "object_present", "fingers")  # what cycles_to_grasp reads


def run_stage(
    out: Path, stage: str, trials: list[Trial], workers: int, progress, slim: bool = False
) -> list[dict]:
    """Run the trials of a stage that have no result file yet; return all their results.
    `slim`: keep only `SLIM_FIELDS` of the per-cycle records (stages no figure plots)."""
    missing = [t for t in trials if not _trial_file(out, stage, t).exists()]
    if missing:
        progress(f"{stage}: {len(missing)} of {len(trials)} trials on {workers} worker(s)")
        started = time.perf_counter()
        (out / "trials" / stage).mkdir(parents=True, exist_ok=True)
        for trial, result in zip(missing, map_trials(missing, workers)):
            if slim and "records" in result:
                result["records"] = [{k: r[k] for k in SLIM_FIELDS} for r in result["records"]]
            atomic_write_json(_trial_file(out, stage, trial), result, indent=None)
        progress(f"{stage}: done in {time.perf_counter() - started:.0f} s")
    return [json.loads(_trial_file(out, stage, t).read_text()) for t in trials]


def cycles_to_grasp(result: dict, min_fingers: int) -> float:
    """First cycle after placing at which `min_fingers` fingers touch the object (nan: never)."""
    for r in result.get("records", []):
        if r["object_present"] and r["fingers"] >= min_fingers:
            return float(r["cycle"])
    return float("nan")


def _metric(results: list[dict], key: str) -> dict:
    """{"mean", "std", "values"} over seeds of `key`, a seed's value being its mean over the
    stage's objects (trials where `key` is nan, e.g. never grasped, left out of that mean)."""
    by_seed: dict[int, list[float]] = {}
    for r in results:
        by_seed.setdefault(int(r["seed"]), []).append(float(r[key]))
    per_seed = {
        seed: {key: float(np.nanmean(v)) if np.isfinite(v).any() else float("nan")}
        for seed, v in by_seed.items()
    }
    return aggregate(per_seed).get(key, {})


def _trials(config, spec, objects, seeds, schedule, learning=True, morphology=None, records=True,
            weights=False):  # fmt: skip
    """objects x seeds trials; with `weights` the first seed's trials keep weight snapshots."""
    return [
        Trial(obj, seed, spec, schedule, config.actuation, learning,
              morphology or Morphology(), keep_records=records,
              keep_weights=weights and seed == seeds[0], hand=config.hand)
        for obj in objects for seed in seeds
    ]  # fmt: skip


def fitness_of(results: list[dict]) -> float:
    """Grasp success and stability: share of held objects + a bonus for the hold force."""
    success = float(np.mean([r["success"] for r in results]))
    force = float(np.mean([min(r["hold_force"], FULL_FORCE) / FULL_FORCE for r in results]))
    return success + FITNESS_FORCE_WEIGHT * force


def evolution_fitness(config: GraspExperimentConfig):
    """The fitness of a generation: each specification's learning runs on the fitness objects
    and seeds only (`config.workers` processes), scored by `fitness_of`."""

    def fitness(specs, generation: int) -> list[float]:
        trials = [
            t for spec in specs
            for t in _trials(config, spec_to_dict(spec), config.fitness_objects,
                             config.fitness_seeds, config.fitness_schedule, records=False)
        ]  # fmt: skip
        results = map_trials(trials, config.workers)
        n = len(config.fitness_objects) * len(config.fitness_seeds)
        return [fitness_of(results[k * n : (k + 1) * n]) for k in range(len(specs))]

    return fitness


def run_evolution(config: GraspExperimentConfig, out: Path, progress: Progress = print_progress):
    """Evolve (or resume evolving) the specification in `out` from the hand-designed one."""
    started = time.perf_counter()
    evolution = evolve(config.evolution, default_spec(None), evolution_fitness(config), out,
                       progress)  # fmt: skip
    progress(
        f"evolution: best fitness {evolution.best_fitness:.3f} "
        f"({time.perf_counter() - started:.0f} s this invocation) -> {out / 'best.json'}"
    )
    return evolution


def run_grasp_experiment(
    config: GraspExperimentConfig,
    out: str | Path,
    *,
    figures: bool = True,
    progress: Progress = print_progress,
) -> dict:
    """Every stage (resuming), then results.json and the report; returns the results."""
    out = Path(out)
    record = claim_experiment_dir(out, config)
    started = time.perf_counter()
    w = config.workers
    s = config.schedule
    progress(f"experiment {config.name}: {len(config.objects)} objects x {len(config.seeds)} "
             f"seeds, evolution {config.evolution.generations} x {config.evolution.population} "
             f"-> {out}")  # fmt: skip
    before = run_stage(out, "before", _trials(config, None, config.objects, config.seeds, s,
                                              learning=False), w, progress)  # fmt: skip
    after = run_stage(out, "after", _trials(config, None, config.objects, config.seeds, s,
                                            weights=True), w, progress)  # fmt: skip

    # the hand-designed specification on the held-out objects and seeds too: its actuation
    # settings were chosen on `objects` x `seeds`, so this is its test
    before_heldout = run_stage(out, "before_heldout", _trials(
        config, None, config.heldout_objects, config.heldout_seeds, s, learning=False), w,
        progress, slim=True)  # fmt: skip
    after_heldout = run_stage(out, "after_heldout", _trials(
        config, None, config.heldout_objects, config.heldout_seeds, s), w, progress,
        slim=True)  # fmt: skip

    evo_dir = out / "evolution"
    evolution = run_evolution(config, evo_dir, progress)
    evo_wall = sum(g.wall_s for g in evolution.generations)
    best = json.loads((evo_dir / "best.json").read_text())["spec"]
    evolved = run_stage(out, "evolved", _trials(config, best, config.objects, config.seeds, s,
                                                weights=True), w, progress)  # fmt: skip
    training = run_stage(out, "evolved_training", _trials(
        config, best, config.fitness_objects, config.fitness_seeds, s), w, progress,
        slim=True)  # fmt: skip
    heldout = run_stage(out, "evolved_heldout", _trials(
        config, best, config.heldout_objects, config.heldout_seeds, s), w, progress,
        slim=True)  # fmt: skip
    rb = config.robustness
    changes = {
        "pads_disabled": Morphology(disabled_pads=rb.disabled_pads),
        "weak_motor": Morphology(weak_servo=rb.weak_servo, weak_factor=rb.weak_factor),
        "friction_covering": Morphology(friction=rb.friction),
    }
    robust = {
        name: run_stage(out, f"robustness_{name}", _trials(
            config, best, config.objects, config.seeds, s, morphology=m), w, progress, slim=True)
        for name, m in changes.items()
    }  # fmt: skip

    for results in (after, evolved, *robust.values()):
        for r in results:
            r["cycles_to_grasp"] = cycles_to_grasp(r, s.min_fingers)
    metrics = {
        "success.before_learning": _metric(before, "success"),
        "success.after_learning": _metric(after, "success"),
        "success.evolved": _metric(evolved, "success"),
        "success.evolved_training": _metric(training, "success"),
        "success.evolved_heldout": _metric(heldout, "success"),
        "success.before_learning_heldout": _metric(before_heldout, "success"),
        "success.after_learning_heldout": _metric(after_heldout, "success"),
        "hold_force.before_learning": _metric(before, "hold_force"),
        "hold_force.after_learning": _metric(after, "hold_force"),
        "hold_force.evolved": _metric(evolved, "hold_force"),
        "cycles_to_grasp.after_learning": _metric(after, "cycles_to_grasp"),
        "cycles_to_grasp.evolved": _metric(evolved, "cycles_to_grasp"),
    }
    for key in FIRING_KEYS:
        metrics[key] = _metric(after, key)
        metrics[f"evolved.{key}"] = _metric(evolved, key)
    for name, results in robust.items():
        metrics[f"robustness.{name}.success"] = _metric(results, "success")
        metrics[f"robustness.{name}.cycles_to_grasp"] = _metric(results, "cycles_to_grasp")
    curve = [g.best for g in evolution.generations]
    one = lambda v: {"mean": float(v), "std": 0.0, "values": [float(v)]}  # noqa: E731
    metrics["evolution.best_fitness_first"] = one(curve[0])
    metrics["evolution.best_fitness_last"] = one(max(curve))
    metrics["evolution.wall_s"] = one(evo_wall)
    per_object = {
        stage: _per_object(results)
        for stage, results in (("before", before), ("after", after), ("evolved", evolved),
                               ("evolved_heldout", heldout), ("before_heldout", before_heldout),
                               ("after_heldout", after_heldout), *robust.items())
    }  # fmt: skip
    results = {
        "name": config.name,
        "config": record["config"],
        "metrics": {k: v for k, v in metrics.items() if v},
        "per_object": per_object,
        "split": {
            "kind": "object x seed",
            "fitness": {
                "objects": list(config.fitness_objects),
                "seeds": list(config.fitness_seeds),
            },
            "heldout": {
                "objects": list(config.heldout_objects),
                "seeds": list(config.heldout_seeds),
            },
        },
        "targets": _targets(metrics),
        "software": software_versions(),
        "wall_s": time.perf_counter() - started,
    }
    atomic_write_json(out / "results.json", results)
    if figures:
        from devrobot.pipeline.grasp_report import write_grasp_report

        write_grasp_report(config, out, results, progress=progress)
    return results


def summary_line(results: dict, out: Path, wall_s: float) -> str:
    """The one-line summary `devrobot experiment run` prints."""
    m = results["metrics"]

    def show(key: str) -> str:
        v = m.get(key)
        return "n/a" if not v else f"{v['mean']:.0%}"

    return (
        f"experiment {results['name']}: success before learning {show('success.before_learning')}"
        f", after {show('success.after_learning')}, evolved {show('success.evolved')} (held-out "
        f"objects {show('success.evolved_heldout')}); random firing "
        f"{show('firing.random_share_start')} -> {show('firing.random_share_before_removal')} "
        f"-> {show('firing.random_share_after_removal')}; {wall_s:.0f} s -> "
        f"{out / 'results.json'}"
    )


def _per_object(results: list[dict]) -> dict[str, dict]:
    """object -> success share and mean hold force over its seeds."""
    out: dict[str, dict] = {}
    for r in results:
        entry = out.setdefault(r["object"], {"success": [], "hold_force": []})
        entry["success"].append(r["success"])
        entry["hold_force"].append(r["hold_force"])
    return {
        name: {"success": float(np.mean(v["success"])), "trials": len(v["success"]),
               "hold_force": float(np.mean(v["hold_force"]))}
        for name, v in out.items()
    }  # fmt: skip


TARGETS = {  # key -> (comparison, value): issue "Hands, part 1"
    "success.after_learning": (">=", 0.9),
    "firing.random_share_before_removal": ("<=", 0.10),
}


def _targets(metrics: dict) -> dict:
    out = {}
    for key, (comparison, value) in TARGETS.items():
        if metrics.get(key):
            mean = metrics[key]["mean"]
            met = mean >= value if comparison == ">=" else mean <= value
            out[key] = {"mean": mean, "target": f"{comparison} {value:g}", "met": bool(met)}
    start = metrics.get("firing.random_share_start")
    after = metrics.get("firing.random_share_after_removal")
    before = metrics.get("firing.random_share_before_removal")
    if start and after and before:
        out["firing.rises_after_removal"] = {
            "mean": after["mean"], "target": f"> {before['mean']:.3f} (before removal)",
            "met": bool(after["mean"] > before["mean"]),
        }  # fmt: skip
    return out
