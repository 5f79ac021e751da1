"""`devrobot train ecs DATASET --model cnn|qda`: cross-validate one ECS classifier, then fit it
on every frame and save it (seed 003, SPEC 6.7).

`train_ecs(dataset, out, model=..., swf=..., folds=5, scheme="both")`:

1. reads the ECS dataset (`devrobot dataset build --kind ecs`; `devrobot.data.ecs_dataset`);
2. cross-validates the model under the chosen scheme(s) (`devrobot.models.ecs_cv`: five
   shuffled folds as the paper, five folds grouped by trial as a user can trust), the CNN's
   folds trained side by side (`devrobot.models.ecs_stack`), with the majority-class and
   1-NN baselines of the same folds;
3. fits the final model on all frames with the same protocol and seed and writes it to `out`:
   the CNN as `cnn.keras` (+ `cnn.keras.json` sidecar) and the numpy weights `cnn.npz` the
   live loop loads (`NumpyCNN.load`); QDA as `qda.npz` (`devrobot.models.persist`, no pickle);
4. writes `metrics.json` (per scheme: accuracy, per-class precision / recall, confusion,
   loss, baselines, per fold; the flat keys of issue 11; frames per class) and the confusion
   matrix of each scheme (`confusion-<scheme>.png`, the paper's Fig. 10, all folds summed).

Inputs: the CNN with SWF takes the 15 x 33 frames, without SWF their channels 0-18 (15 x 19);
QDA takes the 15 x 19 frames by default (the paper's Fig. 8a), `swf=True` the 15 x 33.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from devrobot.io.atomic import atomic_write_json
from devrobot.models.ecs_cv import (
    INPUTS,
    SCHEMES,
    ModelConfig,
    cross_validate,
    flat_results,
    fold_indices,
    to_jsonable,
    trial_groups,
)

__all__ = ["MODEL_FILES", "TrainResult", "fit_final", "model_config", "train_ecs"]

MODEL_FILES = {"cnn": "cnn.keras", "qda": "qda.npz"}
Lines = Callable[[str], None]


def model_config(model: str, swf: bool | None) -> ModelConfig:
    """The comparison line of `model` ("cnn" | "qda") on SWF or plain frames (None: the
    model's default, CNN with SWF, QDA without)."""
    if model not in MODEL_FILES:
        raise ValueError(f"--model must be one of {tuple(MODEL_FILES)}, got {model!r}")
    if swf is None:
        swf = model == "cnn"
    inputs = "swf" if swf else "noswf"
    name = f"{model}.{inputs}" if model == "cnn" or swf else "qda"
    return ModelConfig(name, model, inputs)


def _schemes(scheme: str) -> tuple[str, ...]:
    if scheme == "both":
        return SCHEMES
    if scheme not in SCHEMES:
        raise ValueError(f"--scheme must be one of {(*SCHEMES, 'both')}, got {scheme!r}")
    return (scheme,)


def fit_final(config: ModelConfig, frames: np.ndarray, labels: np.ndarray, *, seed: int,
              epochs: int = 15, batch_size: int = 12,
              epoch_progress: Callable[[int, int], None] | None = None):  # fmt: skip
    """The model of `config` fitted on every frame (15 x 33 `frames`; the input slice taken
    here): an `ECSCNN` (trained by `train_stack`, the protocol of the folds) or an `ECSQDA`."""
    from devrobot.models.ecs import ECSQDA

    x = frames[:, :, INPUTS[config.inputs]]
    if config.model == "qda":
        return ECSQDA().fit(x, labels)
    from devrobot.models.ecs_stack import train_stack

    result = train_stack(x, labels, [np.arange(x.shape[0])], [int(seed)], epochs=epochs,
                         batch_size=batch_size, progress=epoch_progress)  # fmt: skip
    return _ecscnn(result.weights[0], result.history[0], epochs=epochs, batch_size=batch_size,
                   seed=seed)  # fmt: skip


def _ecscnn(weights: dict, history: dict, *, epochs: int, batch_size: int, seed: int):
    """An `ECSCNN` holding trained weights (a Keras model built by `build_cnn`)."""
    from devrobot.models.ecs import _WEIGHT_NAMES, ECSCNN, N_CLASSES, N_SECTIONS, build_cnn
    from devrobot.models.touch_filter import _quiet_tensorflow

    width = int(weights["mean"].shape[1])
    estimator = ECSCNN(epochs=epochs, batch_size=batch_size, random_state=int(seed))
    with _quiet_tensorflow():
        model = build_cnn(width)
        model.set_weights([np.asarray(weights[n], dtype=np.float32) for n in _WEIGHT_NAMES])
        model.optimizer.build(model.trainable_variables)  # saved with its slots, as after fit
    estimator.model_ = model
    estimator.mean_ = np.asarray(weights["mean"], dtype=np.float64)
    estimator.scale_ = np.asarray(weights["scale"], dtype=np.float64)
    estimator.history_ = {k: [float(v) for v in vals] for k, vals in history.items()}
    estimator.classes_ = np.arange(N_CLASSES)
    estimator.width_ = width
    estimator.n_features_in_ = N_SECTIONS * width
    return estimator


@dataclass
class TrainResult:
    """What `train_ecs` wrote: the model folder, its metrics and the main model file."""

    out: Path
    metrics: dict
    model_file: Path
    wall_s: float

    def line(self) -> str:
        m = self.metrics
        parts = []
        for scheme, block in m["schemes"].items():
            r = block["models"][m["config"]]
            parts.append(
                f"{scheme} {m['folds']}-fold {r['accuracy_mean']:.1%} ± {r['accuracy_std']:.1%} "
                f"(1-NN {r['nearest_neighbour_mean']:.1%}, majority {r['majority_mean']:.1%})"
            )
        params = f", {m['params']} parameters" if m.get("params") else ""
        return (
            f"train ecs: {m['model'].upper()} {'w/' if m['swf'] else 'w/o'} SWF "
            f"(15x{m['input_shape'][1]}{params}) on {m['n_frames']:,} frames of "
            f"{m['n_trials']} trials: {'; '.join(parts)}; final model on all frames -> "
            f"{self.model_file} ({self.wall_s:.0f} s)"
        )


def train_ecs(
    dataset: str | Path,
    out: str | Path,
    *,
    model: str = "cnn",
    swf: bool | None = None,
    folds: int = 5,
    scheme: str = "both",
    seed: int = 1,
    epochs: int = 15,
    batch_size: int = 12,
    figures: bool = True,
    lines: Lines | None = None,
) -> TrainResult:
    """Cross-validate, fit on all frames, save (see the module docstring); `lines` receives
    progress lines (per epoch of the stacked folds, per fold, the final fit)."""
    from devrobot.data.ecs_dataset import read_ecs_dataset
    from devrobot.data.ecs_features import ECS_CLASSES

    say = lines or (lambda line: None)
    config = model_config(model, swf)
    schemes = _schemes(scheme)
    if folds < 2:
        raise ValueError(f"--folds must be >= 2, got {folds}")
    started = time.perf_counter()
    data = read_ecs_dataset(dataset)
    frames, labels = np.asarray(data.frames, dtype=np.float64), data.labels
    groups = trial_groups(data.trials, data.recordings)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    result: dict[str, Any] = {"schemes": {}}
    for name in schemes:
        splits = fold_indices(labels, groups, name, folds=folds, seed=seed)

        def fold_done(k: int, total: int, name: str = name) -> None:
            say(f"train ecs: {name} fold {k}/{total} evaluated")

        def epoch_done(k: int, total: int, name: str = name) -> None:
            say(f"train ecs: {name} folds, epoch {k}/{total}")

        res = cross_validate(frames, labels, splits, config, seed=seed, epochs=epochs,
                             batch_size=batch_size, progress=fold_done,
                             epoch_progress=epoch_done)  # fmt: skip
        say(f"train ecs: {name} {folds}-fold accuracy {res['accuracy_mean']:.2%}")
        result["schemes"][name] = {"test_sizes": [int(te.size) for _, te in splits],
                                   "models": {config.name: res}, "comparisons": {}}  # fmt: skip
    say(f"train ecs: final {model} on all {frames.shape[0]:,} frames")
    fit_start = time.perf_counter()
    final = fit_final(
        config, frames, labels, seed=seed, epochs=epochs, batch_size=batch_size,
        epoch_progress=lambda k, n: say(f"train ecs: final, epoch {k}/{n}"),
    )  # fmt: skip
    fit_seconds = time.perf_counter() - fit_start
    metadata = {"dataset": str(dataset), "seed": seed, "inputs": config.inputs,
                "classes": list(ECS_CLASSES)}  # fmt: skip
    model_file = out / MODEL_FILES[model]
    if model == "cnn":
        final.save(model_file, metadata=metadata)
    else:
        from devrobot.models.persist import save_model

        save_model(model_file, final, metadata=metadata)
    first = result["schemes"][schemes[0]]["models"][config.name]
    from devrobot.pipeline.experiment import software_versions

    metrics = {
        "model": model,
        "config": config.name,
        "swf": config.inputs == "swf",
        "input_shape": first["input_shape"],
        "params": first.get("params"),
        "qda_settings": getattr(final, "settings_", None),
        "folds": folds,
        "seed": seed,
        "epochs": epochs if model == "cnn" else None,
        "batch_size": batch_size if model == "cnn" else None,
        "dataset": str(dataset),
        "n_frames": int(frames.shape[0]),
        "n_trials": int(np.unique(groups).size),
        "frames_per_class": dict(zip(ECS_CLASSES, np.bincount(labels, minlength=9).tolist())),
        "flat": flat_results(result),
        "schemes": result["schemes"],
        "final": {
            "file": str(model_file),
            "train_seconds": fit_seconds,
            "history": getattr(final, "history_", None),
        },  # fmt: skip
        "software": software_versions(),
        "wall_s": time.perf_counter() - started,
    }
    metrics = to_jsonable(metrics)
    atomic_write_json(out / "metrics.json", metrics)
    if figures:
        from devrobot.viz import save_figure
        from devrobot.viz.ecs_plots import plot_ecs_confusion

        for name, block in metrics["schemes"].items():
            fig = plot_ecs_confusion(
                block["models"][config.name]["confusion_total"],
                title=f"{config.name}: {name} {folds}-fold CV, all folds",
            )
            save_figure(fig, out / f"confusion-{name}.png")
    return TrainResult(out, metrics, model_file, time.perf_counter() - started)
