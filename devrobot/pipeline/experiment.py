"""The self-touch experiment (`devrobot experiment run experiments/selftouch.toml`).

For every seed of a `SelfTouchConfig`: babble, build the dataset, train every model, evaluate
(`devrobot.pipeline.selftouch`), then aggregate the numbers over the seeds into `results.json`
and write the report with the tables (side by side with the thesis' numbers, SPEC 7) and the
figures. Layout of the output directory::

    <out>/config.json                  the experiment config
    <out>/seed-<s>/babble/             the session's dumps (yarpdatadumper) + ground truth
    <out>/seed-<s>/dataset/            its dataset
    <out>/seed-<s>/models/             every model file
    <out>/seed-<s>/metrics.json        that seed's numbers (flat keys, see `evaluate_models`)
    <out>/results.json                 mean / std / values per key over the seeds
    <out>/report.md, <out>/figures/    the report

A killed run resumes: a seed with `metrics.json` is done and skipped, a babbling session
without `summary.json` continues from its checkpoint, a dataset directory that exists is
reused (the dataset writer renames a complete directory into place, so it is never partial).
Same config -> same dumps, datasets, models and numbers.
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
from devrobot.pipeline.selftouch import evaluate_models, touch_data, train_models

__all__ = [
    "RESULT_KEYS",
    "THESIS",
    "ExperimentResult",
    "aggregate",
    "run_experiment",
    "run_seed",
]

THESIS: dict[str, Any] = {
    # seed 001 Table 5.1: SOM quantization error train / test
    "som.left_hand.qe_train": 0.0068, "som.left_hand.qe_test": 0.0112,
    "som.left_forearm.qe_train": 0.02156, "som.left_forearm.qe_test": 0.02177,
    "som.right_hand.qe_train": 0.00683, "som.right_hand.qe_test": 0.01128,
    "som.right_forearm.qe_train": 0.02174, "som.right_forearm.qe_test": 0.02130,
    # Table 5.2: BAL accuracy train / test
    "bal.left_hand.acc_train": 0.8642, "bal.left_hand.acc_test": 0.8028,
    "bal.left_forearm.acc_train": 0.7627, "bal.left_forearm.acc_test": 0.8031,
    "bal.right_forearm.acc_train": 0.7717, "bal.right_forearm.acc_test": 0.8049,
    "bal.right_hand.acc_train": 0.8412, "bal.right_hand.acc_test": 0.8154,
    # section 6.2: filter; Tables 6.1 / 6.2 (T0-dumped.data): complete model
    "filter.acc_train": 0.985, "filter.acc_test": 0.90,
    "complete.success_strict": 0.80, "complete.success_neighbors": 0.83,
}  # fmt: skip
"""The thesis' numbers (SPEC 7) under the keys of `results.json`."""

TARGETS: dict[str, tuple[str, float]] = {
    "bal.*.acc_test": (">=", 0.90),
    "filter.acc_test": (">=", 0.95),
    "complete.success_strict": (">=", 0.90),
    "complete.success_neighbors": (">=", 0.93),
}
"""Issue 4's targets: key pattern -> (comparison, value), checked on the mean over seeds."""

RESULT_KEYS = (
    "som.<chain>.qe_train", "som.<chain>.qe_test", "som.<chain>.te_test",
    "bal.<part>.acc_train", "bal.<part>.acc_test", "filter.acc_train", "filter.acc_test",
    "complete.success_strict", "complete.success_neighbors",
    "complete.counts.{correct,ghost,missed,other}",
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
            f"model {show('complete.success_strict')} strict, "
            f"{show('complete.success_neighbors')} with neighbours, filter "
            f"{show('filter.acc_test')}; {self.wall_s:.0f} s -> {self.out / 'results.json'}"
            + (f", {self.report}" if self.report else "")
        )


def run_seed(
    config: SelfTouchConfig, seed: int, seed_dir: Path, progress: Progress = print_progress
) -> dict:
    """One seed: babble, dataset, models, numbers. Resumes whatever a killed run left."""
    from devrobot.pipeline.datasets import build_from_dumps
    from devrobot.session import BabbleSession

    metrics_path = seed_dir / "metrics.json"
    if metrics_path.exists():
        progress(f"seed {seed}: done before, {metrics_path}")
        return json.loads(metrics_path.read_text())
    started = time.perf_counter()
    babble_dir = seed_dir / "babble"
    if not (babble_dir / "summary.json").exists():
        if (babble_dir / "checkpoint.json").exists():
            session = BabbleSession.resume(babble_dir, progress=False)
        else:
            session_config = replace(config.session, seed=seed, duration=config.duration)
            session = BabbleSession(session_config, babble_dir, progress=False)
        progress(f"seed {seed}: {session.run().line()}")
    dataset_dir = seed_dir / "dataset"
    if not dataset_dir.exists():
        progress(f"seed {seed}: {build_from_dumps(babble_dir, dataset_dir).line()}")
    data = touch_data(read_dataset(dataset_dir), config.samples)
    n_touch = int(data.touched.sum())
    progress(f"seed {seed}: training on {len(data.split):,} rows ({n_touch:,} with touch)")
    models = train_models(
        data, seed, config.som, config.mrfsom, config.bal, config.filter,
        progress=lambda line: progress(f"seed {seed}:{line}"),
    )  # fmt: skip
    models.save(seed_dir / "models")
    metrics = evaluate_models(models, data, config.som, config.bal.readout)
    metrics["seconds.seed"] = time.perf_counter() - started
    atomic_write_json(metrics_path, metrics)
    if "complete.success_strict" in metrics:
        scored = (
            f"complete model {metrics['complete.success_strict']:.1%} strict, "
            f"{metrics['complete.success_neighbors']:.1%} with neighbours"
        )
    else:
        scored = f"complete model not scored (missing {', '.join(models.missing())})"
    progress(f"seed {seed}: {scored} ({metrics['seconds.seed']:.0f} s) -> {metrics_path}")
    return metrics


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
    """Each target key (patterns expanded) -> {"mean", "target", "met"}."""
    out = {}
    for pattern, (comparison, value) in TARGETS.items():
        head, star, tail = pattern.partition("*")
        keys = [k for k in metrics if star and k.startswith(head) and k.endswith(tail)]
        for key in keys if star else [pattern]:
            if key not in metrics or key.count(".") != pattern.count("."):
                continue
            mean = metrics[key]["mean"]
            met = mean >= value if comparison == ">=" else mean <= value
            out[key] = {"mean": mean, "target": f"{comparison} {value:g}", "met": bool(met)}
    return out


def run_experiment(
    config: SelfTouchConfig,
    out: str | Path,
    *,
    figures: bool = True,
    progress: Progress = print_progress,
) -> ExperimentResult:
    """Run every seed (resuming), aggregate into `results.json`, write the report."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    saved = out / "config.json"
    # through JSON, so that tuples compare equal to the lists read back
    config_record = json.loads(
        json.dumps({"config": to_dict(config), "devrobot_version": __version__})
    )
    if saved.exists():
        # through the dataclass, so that a field added since (with its default) still matches
        record = json.loads(saved.read_text()).get("config", {})
        if from_dict(SelfTouchConfig, record, str(saved)) != config:
            raise ValueError(
                f"{saved}: this directory holds an experiment with another config; "
                "choose another --out or delete it"
            )
    else:
        atomic_write_json(saved, config_record)
    started = time.perf_counter()
    per_seed = {}
    for k, seed in enumerate(config.seeds):
        progress(f"[{k + 1}/{len(config.seeds)}] seed {seed}")
        per_seed[seed] = run_seed(config, seed, out / f"seed-{seed}", progress)
    metrics = aggregate(per_seed)
    results = {
        "name": config.name,
        "seeds": list(config.seeds),
        "config": config_record["config"],
        "metrics": metrics,
        "targets": check_targets(metrics),
        "thesis": THESIS,
        "software": {
            "devrobot": __version__,
            "python": platform.python_version(),
            "numpy": np.__version__,
            "machine": platform.machine(),
        },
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
