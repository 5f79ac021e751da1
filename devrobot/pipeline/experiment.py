"""The self-touch experiment (`devrobot experiment run experiments/selftouch.toml`).

For every seed of a `SelfTouchConfig`: babble, build the dataset (one settled pose per move,
split by move), train every model, evaluate (`devrobot.pipeline.selftouch`), then aggregate
the numbers over the seeds into `results.json` and write the report with the tables (side by
side with the thesis' numbers, `devrobot.pipeline.reference`) and the figures. Layout of the
output directory::

    <out>/config.json                  the experiment config
    <out>/seed-<s>/babble/             the session's dumps (yarpdatadumper) + ground truth
    <out>/seed-<s>/dataset/            its dataset
    <out>/seed-<s>/check/, check-dataset/  the dynamic label check (with `check_duration`)
    <out>/seed-<s>/models/             every model file
    <out>/seed-<s>/metrics.json        that seed's numbers (flat keys, see `evaluate_models`)
    <out>/results.json                 mean / std / values per key over the seeds
    <out>/report.md, <out>/figures/    the report

Seeds are tasks of `devrobot.scale` (`run_tasks`: `<out>/manifest.json` lists them), run in
`config.workers` local processes or on any executor passed in (`--workers` / `--ray`); each
seed's numbers depend only on the config and the seed (every library is pinned to one thread in
a seed's process), so the worker count does not change them. A seed's folder is written as
`<out>/.partial/seed-<s>` and renamed into place when the seed is done. A killed run resumes: a
finished seed is skipped, a babbling session without `summary.json` continues from its
checkpoint, a dataset directory that exists is reused (the dataset writer renames a complete
directory into place).
"""

from __future__ import annotations

import json
import math
import platform
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from devrobot import __version__
from devrobot.config import SelfTouchConfig, from_dict, replace, to_dict
from devrobot.io.atomic import atomic_write_json
from devrobot.io.dataset_files import read_dataset
from devrobot.pipeline.reference import BASELINES, TARGETS, THESIS
from devrobot.pipeline.selftouch import (
    evaluate_complete,
    evaluate_models,
    filter_accuracy,
    touch_data,
    train_models,
)
from devrobot.scale import Task, current, make_executor, pin_threads, run_tasks

__all__ = [
    "RESULT_KEYS",
    "THESIS",
    "ExperimentResult",
    "aggregate",
    "run_experiment",
    "run_seed",
]

RESULT_KEYS = (
    "som.<chain>.qe_train", "som.<chain>.qe_test", "som.<chain>.te_test",
    "bal.<part>.acc_train", "bal.<part>.acc_val", "bal.<part>.acc_test",
    "filter.acc_train", "filter.acc_test",
    "complete.success_strict", "complete.success_neighbors",
    "complete.touch.success_strict", "complete.touch.success_neighbors",
    "complete.counts.{correct,ghost,missed,other}",
    "baseline.no_touch.success", "baseline.nearest_neighbour.success_strict",
    "baseline.nearest_neighbour.touch.success_strict",
    "split.leak.median_nn_distance", "split.leak.random_split_median_nn_distance",
)  # fmt: skip
"""The stable keys of `results.json["metrics"]` (each {"mean", "std", "values"})."""

Progress = Callable[[str], None]


def print_progress(message: str) -> None:
    """Progress lines go to stderr, so that stdout holds only the summary lines."""
    print(message, file=sys.stderr, flush=True)


@dataclass
class ExperimentResult:
    """What `run_experiment` wrote: `results` (the results.json dict) and the paths."""

    out: Path
    results: dict
    report: Path | None
    wall_s: float

    def line(self) -> str:
        metrics = self.results["metrics"]

        n_seeds = len(self.results["seeds"])

        def show(key: str) -> str:
            value = metrics.get(key)
            if value is None:
                return "n/a"
            spread = f" ± {value['std']:.1%}" if n_seeds > 1 else ""
            return f"{value['mean']:.1%}{spread}"

        return (
            f"experiment {self.results['name']}: {n_seeds} seed{'s' * (n_seeds > 1)}, complete "
            f"model {show('complete.success_strict')} strict "
            f"({show('complete.touch.success_strict')} of touch rows; 1-NN baseline "
            f"{show('baseline.nearest_neighbour.success_strict')}, no touch "
            f"{show('baseline.no_touch.success')}), filter {show('filter.acc_test')}; "
            f"{self.wall_s:.0f} s -> {self.out / 'results.json'}"
            + (f", {self.report}" if self.report else "")
        )


def _babble(session_config, out: Path) -> str | None:
    """Record (or finish) one babbling session in `out`; its summary line, None if done."""
    from devrobot.session import BabbleSession

    if (out / "summary.json").exists():
        return None
    if (out / "checkpoint.json").exists():
        session = BabbleSession.resume(out, progress=False)
    else:
        session = BabbleSession(session_config, out, progress=False)
    return session.run().line()


def _dataset(run_dir: Path, dataset_dir: Path) -> str | None:
    from devrobot.pipeline.datasets import build_from_dumps

    if dataset_dir.exists():
        return None
    return build_from_dumps(run_dir, dataset_dir).line()


def _check_metrics(models, config: SelfTouchConfig, seed: int, seed_dir: Path, progress) -> dict:
    """The dynamic label check: `check_duration` s of random-step babbling with full physics,
    its settled poses scored by the models trained on the kinematic poses (every row)."""
    session = replace(config.session, mode="random", seed=seed, duration=config.check_duration)
    for line in (_babble(session, seed_dir / "check"),
                 _dataset(seed_dir / "check", seed_dir / "check-dataset")):  # fmt: skip
        if line:
            progress(f"seed {seed}: check: {line}")
    data = touch_data(read_dataset(seed_dir / "check-dataset"))
    metrics: dict[str, Any] = {"check.rows": int(len(data.split)),
                               "check.touch_rows": int(data.touched.sum())}  # fmt: skip
    if models.filter is not None:
        metrics["check.filter.acc"] = filter_accuracy(models, data, "all")
    if not models.missing() and len(data.split):
        result = evaluate_complete(models, data.joints, data.chips, config.bal.readout)
        metrics["check.complete.success_strict"] = result.success()
        metrics["check.complete.touch.success_strict"] = result.success(touch_only=True)
    return {k: None if isinstance(v, float) and not math.isfinite(v) else v
            for k, v in metrics.items()}  # fmt: skip


def run_seed(
    config: SelfTouchConfig, seed: int, seed_dir: Path, progress: Progress = print_progress
) -> dict:
    """One seed: babble, dataset, models, numbers. Resumes whatever a killed run left."""
    metrics_path = seed_dir / "metrics.json"
    if metrics_path.exists():
        progress(f"seed {seed}: done before, {metrics_path}")
        return json.loads(metrics_path.read_text())
    pin_threads()
    started = time.perf_counter()
    session = replace(config.session, seed=seed)
    for line in (_babble(session, seed_dir / "babble"),
                 _dataset(seed_dir / "babble", seed_dir / "dataset")):  # fmt: skip
        if line:
            progress(f"seed {seed}: {line}")
    data = touch_data(read_dataset(seed_dir / "dataset"), config.samples)
    n_touch = int(data.touched.sum())
    progress(f"seed {seed}: training on {len(data.rows('train')):,} of {len(data.split):,} rows "
             f"({n_touch:,} with touch)")  # fmt: skip
    models = train_models(
        data, seed, config.som, config.mrfsom, config.bal, config.filter,
        progress=lambda line: progress(f"seed {seed}:{line}"),
    )  # fmt: skip
    models.save(seed_dir / "models")
    metrics = evaluate_models(models, data, config.som, config.bal.readout)
    if config.check_duration > 0:
        metrics.update(_check_metrics(models, config, seed, seed_dir, progress))
    metrics["seconds.seed"] = time.perf_counter() - started
    atomic_write_json(metrics_path, metrics)
    if "complete.success_strict" in metrics:
        scored = (
            f"complete model {metrics['complete.success_strict']:.1%} strict "
            f"({metrics['complete.touch.success_strict'] or 0:.1%} of touch rows), 1-NN "
            f"{metrics['baseline.nearest_neighbour.success_strict']:.1%}, no touch "
            f"{metrics['baseline.no_touch.success']:.1%}"
        )
    else:
        scored = f"complete model not scored (missing {', '.join(models.missing())})"
    progress(f"seed {seed}: {scored} ({metrics['seconds.seed']:.0f} s) -> {metrics_path}")
    return metrics


def seed_task(out: Path, seed: int, config: SelfTouchConfig, progress: Progress) -> dict:
    """`run_seed` as a `devrobot.scale` task (its directory is the seed's folder)."""
    return run_seed(config, seed, out, progress)


def _run_seed_tasks(tasks, executor, out: Path, progress, name: str, close: bool = True):
    try:
        run = run_tasks(tasks, executor, out, progress=progress, name=f"experiment {name}")
    finally:
        if close:
            executor.close()
    run.raise_failures()
    return run


def software_versions() -> dict[str, str]:
    """The `software` record of an experiment's results.json."""
    return {"devrobot": __version__, "python": platform.python_version(),
            "numpy": np.__version__, "machine": platform.machine()}  # fmt: skip


def claim_experiment_dir(out: Path, config) -> dict:
    """Make `out` this experiment's folder: write `config.json` (the config and the devrobot
    version) or check that the one there holds the same config (the worker count aside: a
    resumed run may use other workers); ValueError otherwise. Returns the JSON record."""
    out.mkdir(parents=True, exist_ok=True)
    saved = out / "config.json"
    record = json.loads(json.dumps({"config": to_dict(config), "devrobot_version": __version__}))
    if saved.exists():
        old = from_dict(type(config), json.loads(saved.read_text())["config"], str(saved))
        if replace(old, workers=config.workers) != config:
            raise ValueError(f"{saved}: this directory holds another experiment; use another --out")
    else:
        atomic_write_json(saved, record)
    return record


def aggregate(per_seed: dict[int, dict]) -> dict[str, dict]:
    """key -> {"mean", "std" (population, ddof 0), "values"} over the seeds having the key."""
    keys = sorted({key for metrics in per_seed.values() for key in metrics})
    out = {}
    for key in keys:
        values = [metrics.get(key) for metrics in per_seed.values()]
        numbers = [float(v) for v in values if isinstance(v, (int, float)) and math.isfinite(v)]
        if not numbers:
            continue
        out[key] = {
            "mean": float(np.mean(numbers)),
            "std": float(np.std(numbers)),
            "values": values,
        }
    return out


def check_targets(metrics: dict[str, dict]) -> dict[str, dict]:
    """Each target key (patterns expanded) -> {"mean", "target", "met"}; and each complete-model
    key that must beat a baseline on every seed -> {"values", "baseline", "met"}."""
    out: dict[str, dict] = {}
    for pattern, (comparison, value) in TARGETS.items():
        head, star, tail = pattern.partition("*")
        keys = [k for k in metrics if star and k.startswith(head) and k.endswith(tail)]
        for key in keys if star else [pattern]:
            if key not in metrics or key.count(".") != pattern.count("."):
                continue
            mean = metrics[key]["mean"]
            met = mean >= value if comparison == ">=" else mean <= value
            out[key] = {"mean": mean, "target": f"{comparison} {value:g}", "met": bool(met)}
    for key, baseline in BASELINES:
        if key not in metrics or baseline not in metrics:
            continue
        ours, theirs = metrics[key]["values"], metrics[baseline]["values"]
        met = all(a is not None and b is not None and a > b for a, b in zip(ours, theirs))
        out[f"{key} > {baseline}"] = {
            "mean": metrics[key]["mean"], "baseline_mean": metrics[baseline]["mean"],
            "target": "above on every seed", "met": bool(met),
        }  # fmt: skip
    return out


def _split_summary(out: Path, seeds) -> dict[str, Any]:
    """`split.kind` and the leakage figures of each seed's dataset card."""
    kinds, leaks = set(), {}
    for seed in seeds:
        card = read_dataset(out / f"seed-{seed}" / "dataset").card.get("split", {})
        kinds.add(card.get("kind", "unknown"))
        leaks[str(seed)] = card.get("leak", {})
    return {"split.kind": "/".join(sorted(kinds)), "split.leak": leaks}


def run_experiment(
    config: SelfTouchConfig,
    out: str | Path,
    *,
    figures: bool = True,
    progress: Progress = print_progress,
    executor=None,
) -> ExperimentResult:
    """Run every seed (resuming; on `executor`, default: an enclosing `devrobot.scale.using`
    block's, else `config.workers` local processes),
    aggregate into `results.json`, write the report."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    saved = out / "config.json"
    # through JSON, so that tuples compare equal to the lists read back
    config_record = json.loads(
        json.dumps({"config": to_dict(config), "devrobot_version": __version__})
    )
    if saved.exists():
        # through the dataclass, so that a field added since (with its default) still matches;
        # the worker count does not change the numbers
        record = json.loads(saved.read_text()).get("config", {})
        if replace(from_dict(SelfTouchConfig, record, str(saved)), workers=config.workers) != (
            config
        ):
            raise ValueError(
                f"{saved}: this directory holds an experiment with another config; "
                "choose another --out or delete it"
            )
    else:
        atomic_write_json(saved, config_record)
    started = time.perf_counter()
    # the seeds as tasks of devrobot.scale: each seed's folder appears complete (renamed from
    # .partial/seed-<s>, where a killed run's babbling and dataset are resumed)
    same = replace(config, workers=1)  # the worker count does not change a seed's numbers
    tasks = [Task(f"seed-{seed}", "devrobot.pipeline.experiment:seed_task", {"config": same},
                  seed) for seed in config.seeds]  # fmt: skip
    executor = current(executor)
    if executor is None:
        workers = min(config.workers, len(tasks))
        run = _run_seed_tasks(tasks, make_executor(workers, progress=progress), out, progress,
                              config.name)  # fmt: skip
    else:
        run = _run_seed_tasks(tasks, executor, out, progress, config.name, close=False)
    per_seed = {seed: run.results[f"seed-{seed}"] for seed in config.seeds}
    metrics = aggregate(per_seed)
    results = {
        "name": config.name,
        "seeds": list(config.seeds),
        "config": config_record["config"],
        **_split_summary(out, config.seeds),
        "metrics": metrics,
        "targets": check_targets(metrics),
        "thesis": THESIS,
        "software": software_versions(),
        # the seeds' own wall times (also those computed by an earlier, resumed invocation)
        "seconds_seeds": float(sum(m.get("seconds.seed", 0.0) for m in per_seed.values())),
        "wall_s": time.perf_counter() - started,  # this invocation, before the report
    }
    atomic_write_json(out / "results.json", results)
    report = None
    if figures:
        from devrobot.pipeline.selftouch_report import write_experiment_report

        report = write_experiment_report(config, out, results, progress=progress)
    return ExperimentResult(out, results, report, time.perf_counter() - started)
