"""The ECS experiment of seed 003 (`devrobot experiment run experiments/ecs.toml`, issue 11).

Stages (each cached in `out`, so a killed run resumes):

    record     `gestures` recordings of the GTac hand holding the bar, the 9 stimulus classes,
               `samples_per_class` frames each (gtac's `devrobot.pipeline.ecs_record.record`)
    dataset    Algorithm 1 + SWF, the labelled frames (`devrobot.data.ecs_dataset`)
    compare    the CNN with SWF, without, SWF only, and QDA (w/o SWF) under the shuffled
               (paper) and trial-grouped 5-fold CV, on the same folds, with the majority-class
               and 1-NN baselines of each fold and one-way ANOVA p-values across folds
               (`devrobot.models.ecs_cv.compare`)
    final      the CNN with SWF fitted on every frame: models/cnn.keras + cnn.npz
    live       `handover_trials` handovers of the egg and `ballhit_trials` x `hits_per_trial`
               ball hits with the final CNN in the loop (ecs-live's
               `devrobot.pipeline.ecs_live.run_handover` / `run_ballhit`); skipped with the
               reason in results.json and the report when that code is not installed, never a
               made-up number

Layout: <out>/config.json, record/gesture-<g>/, dataset/, stages/{compare,live}.json,
models/ (cnn.keras, cnn.keras.json, cnn.npz), results.json, report.md, figures/.

results.json: the keys of issue 11 at the top level (`cnn.swf.acc_shuffled`, ...,
`ballhit.accuracy`, `handover.success`, `wall_s`, `software`), then `baselines` (majority and
1-NN beside each accuracy), `anova` (p-values), `frames_per_class`, `paper`, `targets`, and
the full comparison under `comparison`.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from devrobot.config import ECSExperimentConfig
from devrobot.io.atomic import atomic_write_json
from devrobot.pipeline.experiment import (
    Progress,
    claim_experiment_dir,
    print_progress,
    software_versions,
)

RESULT_KEYS = (
    "cnn.swf.acc_shuffled", "cnn.swf.acc_grouped", "cnn.noswf.acc_shuffled",
    "cnn.noswf.acc_grouped", "qda.acc_shuffled", "qda.acc_grouped", "cnn.swf.params",
    "cnn.noswf.params", "swf.error_reduction", "ballhit.accuracy", "handover.success",
)  # fmt: skip
"""The keys of issue 11's results.json (with `wall_s` and `software`)."""

PAPER = {  # seed 003 (Fig. 8, Fig. 10, section IV), shuffled 5-fold CV
    "cnn.swf.acc_shuffled": 0.996,
    "swf.error_reduction": 0.30,
    "qda.acc_shuffled": 0.82,
    "cnn.swf_only.acc_shuffled": 0.688,
    "cnn.swf.params": 2985,
    "cnn.noswf.params": 2121,
    "ballhit.accuracy": 0.967,
    "cnn_vs_qda.p_accuracy_shuffled": 1.3e-23,
    "swf_vs_noswf.p_accuracy_shuffled": 9.5e-4,
}
TARGETS = {  # issue 11
    "cnn.swf.acc_shuffled": (">=", 0.996),
    "swf.error_reduction": (">=", 0.30),
    "cnn.swf.acc_grouped": (">=", 0.95),
    "ballhit.accuracy": (">=", 0.967),
    "handover.success": (">=", 0.95),
}
ACCURACY_KEYS = ("cnn.swf", "cnn.noswf", "qda", "cnn.swf_only")


@dataclass
class Backend:
    """The simulation side: the GTac recorder and the live tasks. Tests pass a synthetic
    recorder and stand-in tasks; a task given as None is skipped and reported as not run."""

    record: Callable | None
    run_handover: Callable | None
    run_ballhit: Callable | None

    @classmethod
    def simulation(cls) -> Backend:
        from devrobot.pipeline.ecs_live import run_ballhit, run_handover
        from devrobot.pipeline.ecs_record import record

        return cls(record, run_handover, run_ballhit)


def _cached(path: Path, compute):
    if path.exists():
        return json.loads(path.read_text())
    value = compute()
    atomic_write_json(path, value)
    return value


def record_stage(config: ECSExperimentConfig, out: Path, backend: Backend,
                 progress: Progress) -> Path:  # fmt: skip
    """The recordings and their dataset (a dataset directory that exists is reused)."""
    from devrobot.data.ecs_dataset import build_ecs_dataset

    dataset = out / "dataset"
    if dataset.exists():
        return dataset
    if backend.record is None:
        raise RuntimeError(
            "ecs experiment: recording is not available: this backend has no recorder and "
            "there is no dataset to reuse"
        )
    started = time.perf_counter()
    progress(f"ecs: record {config.gestures} gestures x 9 classes x "
             f"{config.samples_per_class} frames ...")  # fmt: skip
    runs = backend.record(out / "record", gestures=config.gestures,
                          samples_per_class=config.samples_per_class, seed=config.record_seed,
                          workers=config.workers, progress=False)  # fmt: skip
    progress(f"ecs: recorded {len(runs)} recordings in {time.perf_counter() - started:.0f} s")
    result = build_ecs_dataset(list(runs), dataset, t1=config.t1, t2=config.t2,
                               seed=config.seed)  # fmt: skip
    progress(result.line())
    return dataset


def compare_stage(config: ECSExperimentConfig, dataset: Path, progress: Progress) -> dict:
    """Every model configuration under every scheme (ecs_cv.compare), JSON-ready."""
    import numpy as np

    from devrobot.data.ecs_dataset import read_ecs_dataset
    from devrobot.models.ecs_cv import compare, to_jsonable

    data = read_ecs_dataset(dataset)
    last = [time.perf_counter()]

    def step(done: int, total: int) -> None:
        now = time.perf_counter()
        if done and (now - last[0] > 20 or done == total):
            progress(f"ecs: compare, {done}/{total} fold fits")
            last[0] = now

    started = time.perf_counter()
    result = compare(np.asarray(data.frames, dtype=np.float64), data.labels, data.trials,
                     data.recordings, schemes=config.schemes, folds=config.folds,
                     seed=config.seed, epochs=config.epochs, batch_size=config.batch_size,
                     progress=step)  # fmt: skip
    result["seconds"] = time.perf_counter() - started
    return to_jsonable(result)


def final_stage(config: ECSExperimentConfig, dataset: Path, models: Path,
                progress: Progress) -> Path:  # fmt: skip
    """The CNN with SWF on every frame, saved where the live loop finds it (cnn.npz)."""
    import numpy as np

    from devrobot.data.ecs_dataset import read_ecs_dataset
    from devrobot.pipeline.ecs_training import fit_final, model_config

    path = models / "cnn.keras"
    if path.exists() and path.with_suffix(".npz").exists():
        return path
    data = read_ecs_dataset(dataset)
    started = time.perf_counter()
    model = fit_final(model_config("cnn", True), np.asarray(data.frames, dtype=np.float64),
                      data.labels, seed=config.seed, epochs=config.epochs,
                      batch_size=config.batch_size)  # fmt: skip
    model.save(path, metadata={"dataset": str(dataset), "seed": config.seed, "inputs": "swf"})
    progress(f"ecs: final CNN on {len(data.labels):,} frames in "
             f"{time.perf_counter() - started:.0f} s -> {path}")  # fmt: skip
    return path


def live_stage(config: ECSExperimentConfig, models: Path, backend: Backend,
               progress: Progress) -> dict:  # fmt: skip
    """Handover and ball-hit with the final CNN, or why they were not run."""
    out: dict[str, Any] = {}
    missing = "not available: this backend has no such live task"
    tasks = {
        "handover": (backend.run_handover, config.handover_trials,
                     lambda f: f(models, trials=config.handover_trials, seed=config.live_seed,
                                 workers=config.workers, progress=False), "success"),
        "ballhit": (backend.run_ballhit, config.ballhit_trials,
                    lambda f: f(models, trials=config.ballhit_trials,
                                hits_per_trial=config.hits_per_trial, seed=config.live_seed,
                                workers=config.workers, progress=False), "accuracy"),
    }  # fmt: skip
    for name, (function, trials, call, key) in tasks.items():
        if function is None:
            out[name] = {"available": False, "reason": missing}
            continue
        if trials == 0:
            out[name] = {"available": False, "reason": "0 trials configured"}
            continue
        started = time.perf_counter()
        progress(f"ecs: {name}, {trials} trials ...")
        result = dict(call(function))
        result.update(available=True, seconds=time.perf_counter() - started, key=key)
        out[name] = json.loads(json.dumps(result, default=str))
        progress(f"ecs: {name} {key} {result.get(key)}")
    return out


def run_ecs_experiment(config: ECSExperimentConfig, out, *, figures: bool = True,
                       progress: Progress = print_progress,
                       backend: Backend | None = None) -> dict:  # fmt: skip
    """Every stage (resuming), results.json and the report; returns the results."""
    from devrobot.models.ecs_cv import flat_results

    out = Path(out)
    saved = claim_experiment_dir(out, config)
    backend = backend or Backend.simulation()
    started = time.perf_counter()
    stages = out / "stages"
    models = out / "models"
    stages.mkdir(exist_ok=True)
    models.mkdir(exist_ok=True)
    dataset = record_stage(config, out, backend, progress)
    comparison = _cached(stages / "compare.json",
                         lambda: compare_stage(config, dataset, progress))  # fmt: skip
    final_stage(config, dataset, models, progress)
    live = _cached(stages / "live.json", lambda: live_stage(config, models, backend, progress))
    flat = flat_results(comparison)
    results: dict[str, Any] = {key: flat.get(key) for key in RESULT_KEYS}
    for task, key in (("ballhit", "accuracy"), ("handover", "success")):
        block = live.get(task, {})
        results[f"{task}.{key}"] = block.get(key) if block.get("available") else None
    results["cnn.swf_only.acc_shuffled"] = flat.get("cnn.swf_only.acc_shuffled")
    results["cnn.swf_only.acc_grouped"] = flat.get("cnn.swf_only.acc_grouped")
    results["swf.error_reduction_grouped"] = flat.get("swf.error_reduction_grouped")
    card = json.loads((dataset / "card.json").read_text())
    results.update(
        name=config.name,
        config=saved["config"],
        baselines={k: v for k, v in flat.items() if "majority" in k or "nearest" in k},
        anova={k: v for k, v in flat.items() if ".p_accuracy_" in k},
        frames_per_class=card["frames_per_class"],
        trials_per_class=card["trials_per_class"],
        dataset={
            "path": str(dataset),
            "frames": card["samples"],
            "trials": card["trials"],
            "recordings": card["recordings"],
            "unlabelled": card["unlabelled"],
        },  # fmt: skip
        live={  # the per-trial records and traces stay in stages/live.json
            task: {k: v for k, v in block.items() if not isinstance(v, (list, dict))}
            for task, block in live.items()
        },
        paper=PAPER,
        targets=_targets(results),
        comparison_seconds=comparison.get("seconds"),
        comparison=comparison,
        software=software_versions(),
        wall_s=time.perf_counter() - started,
    )
    atomic_write_json(out / "results.json", results)
    if figures:
        from devrobot.pipeline.ecs_report import write_ecs_report

        write_ecs_report(config, out, results)
    return results


def _targets(results: dict) -> dict:
    out = {}
    for key, (comparison, target) in TARGETS.items():
        value = results.get(key)
        if value is not None:
            met = value >= target if comparison == ">=" else value <= target
            out[key] = {"value": value, "target": f"{comparison} {target:g}", "met": bool(met)}
        else:
            out[key] = {"value": None, "target": f"{comparison} {target:g}", "met": None}
    return out


def summary_line(results: dict, out: Path, wall_s: float) -> str:
    def pct(key: str) -> str:
        value = results.get(key)
        return "n/a" if value is None else f"{value:.1%}"

    return (
        f"experiment {results['name']}: CNN w/ SWF {pct('cnn.swf.acc_shuffled')} shuffled / "
        f"{pct('cnn.swf.acc_grouped')} grouped (w/o SWF {pct('cnn.noswf.acc_shuffled')} / "
        f"{pct('cnn.noswf.acc_grouped')}; QDA {pct('qda.acc_shuffled')} / "
        f"{pct('qda.acc_grouped')}); SWF error reduction {pct('swf.error_reduction')}; "
        f"ball-hit {pct('ballhit.accuracy')}, handover {pct('handover.success')}; "
        f"{wall_s:.0f} s -> {out / 'results.json'}"
    )
