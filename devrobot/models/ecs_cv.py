"""Five-fold cross-validation of the ECS classifiers, two ways (seed 003, SPEC 6.7 and 9).

- ``shuffled``: the paper's protocol, five equal pieces of the frames after randomization
  (``KFold(shuffle=True)``). Frames 6.7 ms apart from the same stimulus trial land in train and
  test alike, so the score measures recall of near-copies as much as generalization.
- ``grouped``: five folds grouped by stimulus trial (``StratifiedGroupKFold``): no frame of a
  trial (of a recording) is in both the training and the test part of a fold, which
  ``check_no_leakage`` verifies before anything is trained. This is the number a user can
  trust (SPEC 9).

``compare`` runs every model configuration of ``CONFIGS`` on the same folds per scheme (paired
folds) and reports, for each: per-fold accuracy, per-class precision / recall, confusion
matrices (summed and of the first fold, the paper's Fig. 10), categorical cross-entropy, train
time, and beside each accuracy two baselines computed on the same fold: the majority class of
the training part and a 1-nearest-neighbour classifier on the same standardized inputs (its
training part subsampled to ``NN_MAX_TRAIN`` frames, seeded). Then per scheme: CNN vs QDA
(both without SWF, as in the paper's Fig. 8a) and with vs without SWF (Fig. 8b) as one-way
ANOVA p-values over the folds (scipy ``f_oneway``) and the error reduction
1 - E_swf / E_noswf with E = 1 - accuracy (the paper's 30 %), plus the SWF-only accuracy
(channels 19-32 alone; paper 68.8 ± 1.6 %).

All numbers are JSON values (nan becomes None in ``flat_results`` and ``to_jsonable``);
``flat_results`` gives the flat keys of issue 11's results.json.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from devrobot.data.ecs_features import ECS_CLASSES, N_RAW, N_SECTIONS, SWF_SLICE
from devrobot.models.ecs import ECSCNN, ECSQDA, check_frames
from devrobot.progress import Progress, current

__all__ = [
    "CONFIGS",
    "NN_MAX_TRAIN",
    "SCHEMES",
    "ModelConfig",
    "check_no_leakage",
    "compare",
    "cross_validate",
    "error_reduction",
    "evaluate_predictions",
    "flat_results",
    "fold_indices",
    "to_jsonable",
    "trial_groups",
]

SCHEMES = ("shuffled", "grouped")
NN_MAX_TRAIN = 20000
N_CLASSES = len(ECS_CLASSES)
INPUTS = {
    "swf": slice(0, N_RAW + 14),  # 15 x 33
    "noswf": slice(0, N_RAW),  # 15 x 19
    "swf_only": SWF_SLICE,  # 15 x 14, channels 19-32
}


@dataclass(frozen=True)
class ModelConfig:
    """One line of the comparison: a model ("cnn" | "qda") on one input ("swf" | "noswf" |
    "swf_only")."""

    name: str
    model: str
    inputs: str

    def __post_init__(self) -> None:
        if self.model not in ("cnn", "qda"):
            raise ValueError(f"model must be 'cnn' or 'qda', got {self.model!r}")
        if self.inputs not in INPUTS:
            raise ValueError(f"inputs must be one of {tuple(INPUTS)}, got {self.inputs!r}")


CONFIGS: tuple[ModelConfig, ...] = (
    ModelConfig("cnn.swf", "cnn", "swf"),
    ModelConfig("cnn.noswf", "cnn", "noswf"),
    ModelConfig("qda", "qda", "noswf"),
    ModelConfig("cnn.swf_only", "cnn", "swf_only"),
)


def trial_groups(trials, recordings=None) -> np.ndarray:
    """(n,) int64 group ids, one per distinct (recording, trial) pair: trial ids need only be
    unique within their recording."""
    trials = np.asarray(trials)
    if trials.ndim != 1:
        raise ValueError(f"trial ids have shape {trials.shape}; expected (n,)")
    _, trial_codes = np.unique(trials, return_inverse=True)
    if recordings is None:
        return trial_codes.astype(np.int64)
    recordings = np.asarray(recordings)
    if recordings.shape != trials.shape:
        raise ValueError(f"{recordings.shape[0]} recording ids for {trials.shape[0]} trial ids")
    _, rec_codes = np.unique(recordings, return_inverse=True)
    _, groups = np.unique(np.stack([rec_codes, trial_codes], axis=1), axis=0, return_inverse=True)
    return groups.reshape(-1).astype(np.int64)


def fold_indices(
    labels, groups, scheme: str, folds: int = 5, seed: int = 0
) -> list[tuple[np.ndarray, np.ndarray]]:
    """(train, test) index arrays of each fold; grouped folds are checked for leakage."""
    from sklearn.model_selection import KFold, StratifiedGroupKFold

    labels = np.asarray(labels)
    groups = np.asarray(groups)
    n = labels.shape[0]
    if groups.shape != (n,):
        raise ValueError(f"{groups.shape} group ids for {n} labels; expected one per frame")
    if scheme == "shuffled":
        if n < folds:
            raise ValueError(f"{n} frames are too few for {folds} folds")
        splitter = KFold(n_splits=folds, shuffle=True, random_state=seed)
        splits = list(splitter.split(np.zeros(n)))
    elif scheme == "grouped":
        n_groups = np.unique(groups).size
        if n_groups < folds:
            raise ValueError(
                f"{n_groups} trials are too few for {folds} trial-grouped folds (need >= {folds})"
            )
        splitter = StratifiedGroupKFold(n_splits=folds, shuffle=True, random_state=seed)
        splits = list(splitter.split(np.zeros(n), labels, groups))
        check_no_leakage(splits, groups)
    else:
        raise ValueError(f"scheme must be one of {SCHEMES}, got {scheme!r}")
    return [(np.sort(tr), np.sort(te)) for tr, te in splits]


def check_no_leakage(splits: Sequence[tuple[np.ndarray, np.ndarray]], groups) -> None:
    """Raise ValueError if a group (trial) has frames in both parts of a fold, or if the test
    parts do not cover every frame exactly once."""
    groups = np.asarray(groups)
    tested = np.zeros(groups.shape[0], dtype=np.int64)
    for k, (train, test) in enumerate(splits):
        shared = np.intersect1d(groups[train], groups[test])
        if shared.size:
            raise ValueError(
                f"fold {k}: trial group {int(shared[0])} (and {shared.size - 1} more) has frames "
                f"in both the training and the test part"
            )
        tested[test] += 1
    if not (tested == 1).all():
        bad = int(np.flatnonzero(tested != 1)[0])
        raise ValueError(f"frame {bad} is tested {int(tested[bad])} times over the folds, not once")


def evaluate_predictions(y_true, proba) -> dict[str, Any]:
    """Accuracy, per-class precision / recall (nan for a class never predicted / absent),
    their macro means over the classes present, the (9, 9) confusion counts (true rows,
    predicted columns) and the mean categorical cross-entropy of `proba` (n, 9)."""
    from sklearn.metrics import confusion_matrix

    y_true = np.asarray(y_true, dtype=np.int64)
    proba = np.asarray(proba, dtype=np.float64)
    y_pred = np.argmax(proba, axis=1)
    confusion = confusion_matrix(y_true, y_pred, labels=np.arange(N_CLASSES))
    true_counts, pred_counts = confusion.sum(axis=1), confusion.sum(axis=0)
    diagonal = np.diag(confusion).astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        precision = np.where(pred_counts > 0, diagonal / pred_counts, np.nan)
        recall = np.where(true_counts > 0, diagonal / true_counts, np.nan)
    present = true_counts > 0
    picked = np.clip(proba[np.arange(y_true.size), y_true], 1e-12, 1.0)
    return {
        "accuracy": float(diagonal.sum() / max(y_true.size, 1)),
        "precision": precision.tolist(),
        "recall": recall.tolist(),
        # a present class never predicted has precision 0 in the macro mean
        "precision_macro": float(np.nan_to_num(precision[present]).mean()),
        "recall_macro": float(np.nanmean(recall[present])),
        "loss": float(-np.log(picked).mean()),  # ℓ = -Σ y_i log ŷ_i, per frame
        "confusion": confusion.astype(int).tolist(),
        "n_test": int(y_true.size),
    }


def _baselines(x_train, y_train, x_test, y_test, rng: np.random.Generator) -> dict[str, float]:
    from sklearn.neighbors import KNeighborsClassifier

    majority = int(np.bincount(y_train, minlength=N_CLASSES).argmax())
    flat_train = x_train.reshape(x_train.shape[0], -1)
    flat_test = x_test.reshape(x_test.shape[0], -1)
    mean, scale = flat_train.mean(axis=0), flat_train.std(axis=0)
    scale = np.where(scale > 1e-12, scale, 1.0)
    if flat_train.shape[0] > NN_MAX_TRAIN:
        keep = np.sort(rng.choice(flat_train.shape[0], NN_MAX_TRAIN, replace=False))
        flat_train, y_nn = flat_train[keep], y_train[keep]
    else:
        y_nn = y_train
    nn = KNeighborsClassifier(n_neighbors=1).fit((flat_train - mean) / scale, y_nn)
    predicted = nn.predict((flat_test - mean) / scale)
    return {
        "majority_class": majority,
        "majority": float((y_test == majority).mean()),
        "nearest_neighbour": float((predicted == y_test).mean()),
    }


def _fit_predict(config: ModelConfig, x_train, y_train, x_test, *, seed, epochs, batch_size):
    if config.model == "qda":
        model = ECSQDA().fit(x_train, y_train)
        return model.predict_proba(x_test), {"qda_settings": model.settings_}
    model = ECSCNN(epochs=epochs, batch_size=batch_size, random_state=seed)
    model.fit(x_train, y_train, progress=lambda done, total: None)
    extra = {"params": model.n_parameters, "final_train_loss": model.history_["loss"][-1]}
    return model.predict_proba(x_test), extra


def _stacked_cnn(x, labels, splits, fold_seeds, *, epochs, batch_size, progress):
    """(proba, extra) per fold from CNNs trained together (``train_stack``)."""
    from devrobot.models.ecs import CNN_PARAMS, NumpyCNN, cnn_parameter_count
    from devrobot.models.ecs_stack import train_stack

    result = train_stack(x, labels, [tr for tr, _ in splits], [int(s) for s in fold_seeds],
                         epochs=epochs, batch_size=batch_size, progress=progress)  # fmt: skip
    width = int(x.shape[2])
    params = int(sum(result.weights[0][n].size for n in result.weights[0]
                     if n not in ("mean", "scale")))  # fmt: skip
    if params != cnn_parameter_count(width) or params != CNN_PARAMS.get(width, params):
        raise AssertionError(f"stacked CNN for 15x{width} has {params} parameters")
    out = []
    for weights, history, (_, test) in zip(result.weights, result.history, splits):
        proba = NumpyCNN(weights).predict_proba(x[test])
        out.append((proba, {"params": params, "final_train_loss": history["loss"][-1]}))
    return out


def _ci95(values: np.ndarray) -> float:
    """Half width of the 95 % confidence interval of the mean (Student t)."""
    from scipy import stats

    k = values.size
    if k < 2:
        return float("nan")
    return float(stats.t.ppf(0.975, k - 1) * values.std(ddof=1) / math.sqrt(k))


def _summarize(per_fold: list[dict[str, Any]]) -> dict[str, Any]:
    acc = np.array([f["accuracy"] for f in per_fold])
    out: dict[str, Any] = {"folds": per_fold}
    for key in ("accuracy", "precision_macro", "recall_macro", "loss"):
        values = np.array([f[key] for f in per_fold])
        out[f"{key}_mean"] = float(values.mean())
        out[f"{key}_std"] = float(values.std(ddof=1)) if values.size > 1 else 0.0
        out[f"{key}_ci95"] = _ci95(values)
    out["accuracy_per_fold"] = acc.tolist()
    for key in ("precision", "recall"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-nan class columns
            out[f"{key}_per_class"] = np.nanmean(
                np.array([f[key] for f in per_fold], dtype=float), axis=0
            ).tolist()
    out["confusion_total"] = np.sum([f["confusion"] for f in per_fold], axis=0).tolist()
    out["confusion_first_fold"] = per_fold[0]["confusion"]
    for key in ("majority", "nearest_neighbour"):
        if key in per_fold[0]:
            out[f"{key}_mean"] = float(np.mean([f[key] for f in per_fold]))
    out["train_seconds"] = float(sum(f["train_seconds"] for f in per_fold))
    return out


def cross_validate(
    frames,
    labels,
    splits: Sequence[tuple[np.ndarray, np.ndarray]],
    config: ModelConfig,
    *,
    seed: int = 0,
    epochs: int = 15,
    batch_size: int = 12,
    baselines: bool = True,
    stack: bool = True,
    progress: Progress | None = None,
    epoch_progress: Progress | None = None,
) -> dict[str, Any]:
    """One configuration over the given folds of 15 x 33 `frames` (the input slice is taken
    here); returns the per-fold results and their summary (see the module docstring).

    `stack`: train the folds' CNNs side by side in one graph (``devrobot.models.ecs_stack``:
    the same networks and protocol, several times faster on a CPU; each fold's
    ``train_seconds`` is then the shared time / folds); False: one Keras ``ECSCNN.fit`` per
    fold. ``progress(done, folds)`` after each fold's evaluation; ``epoch_progress(done,
    epochs)`` after each epoch of the stacked CNNs."""
    frames = check_frames(frames)
    if frames.shape[2] != N_RAW + 14:
        raise ValueError(
            f"frames are 15x{frames.shape[2]}; cross-validation takes the 15x33 frames"
        )
    labels = np.asarray(labels, dtype=np.int64)
    x = frames[:, :, INPUTS[config.inputs]]
    fold_seeds = np.random.SeedSequence(seed).generate_state(len(splits))
    rng = np.random.default_rng(np.random.SeedSequence([seed, 1]))
    stacked = None
    if stack and config.model == "cnn":  # every fold's CNN in one graph (models/ecs_stack.py)
        start = time.perf_counter()
        stacked = _stacked_cnn(x, labels, splits, fold_seeds, epochs=epochs,
                               batch_size=batch_size, progress=epoch_progress)  # fmt: skip
        stacked_seconds = (time.perf_counter() - start) / len(splits)
    per_fold = []
    for k, (train, test) in enumerate(splits):
        start = time.perf_counter()
        if stacked is not None:
            proba, extra = stacked[k]
        else:
            proba, extra = _fit_predict(config, x[train], labels[train], x[test],
                                        seed=int(fold_seeds[k]), epochs=epochs,
                                        batch_size=batch_size)  # fmt: skip
        elapsed = stacked_seconds if stacked is not None else time.perf_counter() - start
        result = evaluate_predictions(labels[test], proba) | extra
        result["fold"] = k
        result["train_seconds"] = elapsed
        if baselines:
            with threadpool_limits(limits=1, user_api="blas"):  # small products: see ECSQDA
                result |= _baselines(x[train], labels[train], x[test], labels[test], rng)
        per_fold.append(result)
        if progress is not None:
            progress(k + 1, len(splits))
    summary = _summarize(per_fold)
    summary.update(model=config.model, inputs=config.inputs,
                   input_shape=[N_SECTIONS, int(x.shape[2])])  # fmt: skip
    for key in ("params", "qda_settings"):
        if key in per_fold[0]:
            summary[key] = per_fold[0][key]
    return summary


def _anova(a: Sequence[float], b: Sequence[float]) -> dict[str, float]:
    """One-way ANOVA of two groups of fold values: {"F", "p"} (nan when undefined)."""
    from scipy import stats

    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.size < 2 or b.size < 2 or (np.ptp(a) == 0 and np.ptp(b) == 0):
        return {"F": float("nan"), "p": float("nan")}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = stats.f_oneway(a, b)
    return {"F": float(result.statistic), "p": float(result.pvalue)}


def error_reduction(acc_with: float, acc_without: float) -> float:
    """1 - E_with / E_without, E = 1 - accuracy (nan when the without-error is 0)."""
    e_with, e_without = 1.0 - acc_with, 1.0 - acc_without
    return float(1.0 - e_with / e_without) if e_without > 0 else float("nan")


def _paired(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    keys = ("accuracy", "precision_macro", "recall_macro", "loss")
    return {key: _anova([f[key] for f in a["folds"]], [f[key] for f in b["folds"]]) for key in keys}


def compare(
    frames,
    labels,
    trials,
    recordings=None,
    *,
    configs: Sequence[ModelConfig] = CONFIGS,
    schemes: Sequence[str] = SCHEMES,
    folds: int = 5,
    seed: int = 0,
    epochs: int = 15,
    batch_size: int = 12,
    baselines: bool = True,
    stack: bool = True,
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Every configuration under every scheme on the same folds; see the module docstring.

    frames: (n, 15, 33) from ``recording_features`` (concatenated recordings); labels: (n,)
    class indices or names; trials / recordings: (n,) ids (a trial id need only be unique in
    its recording). ``progress(done, total)`` counts fold fits.
    """
    from devrobot.data.ecs_features import class_indices

    frames = check_frames(frames)
    labels = class_indices(labels)
    if labels.shape[0] != frames.shape[0]:
        raise ValueError(f"{labels.shape[0]} labels for {frames.shape[0]} frames")
    groups = trial_groups(trials, recordings)
    if groups.shape[0] != frames.shape[0]:
        raise ValueError(f"{groups.shape[0]} trial ids for {frames.shape[0]} frames")
    progress = current(progress)
    total = len(schemes) * len(configs) * folds
    done = 0
    out: dict[str, Any] = {
        "n_frames": int(frames.shape[0]),
        "n_trials": int(np.unique(groups).size),
        "classes": list(ECS_CLASSES),
        "frames_per_class": dict(zip(ECS_CLASSES, np.bincount(labels, minlength=9).tolist())),
        "folds": folds, "seed": seed, "epochs": epochs, "batch_size": batch_size,
        "schemes": {},
    }  # fmt: skip
    for scheme in schemes:
        splits = fold_indices(labels, groups, scheme, folds=folds, seed=seed)
        results: dict[str, Any] = {}
        for config in configs:

            def step(k: int, _total: int, base: int = done) -> None:
                if progress is not None:
                    progress(base + k, total)

            results[config.name] = cross_validate(
                frames, labels, splits, config, seed=seed, epochs=epochs,
                batch_size=batch_size, baselines=baselines, stack=stack, progress=step,
            )  # fmt: skip
            done += folds
        comparisons: dict[str, Any] = {}
        if "cnn.noswf" in results and "qda" in results:
            comparisons["cnn_vs_qda"] = _paired(results["cnn.noswf"], results["qda"])
        if "cnn.swf" in results and "cnn.noswf" in results:
            comparisons["swf_vs_noswf"] = _paired(results["cnn.swf"], results["cnn.noswf"])
            comparisons["swf_error_reduction"] = error_reduction(
                results["cnn.swf"]["accuracy_mean"], results["cnn.noswf"]["accuracy_mean"]
            )
        out["schemes"][scheme] = {
            "test_sizes": [int(te.size) for _, te in splits],
            "models": results,
            "comparisons": comparisons,
        }
    return out


def _clean(value: float | None) -> float | None:
    return (
        None if value is None or (isinstance(value, float) and not math.isfinite(value)) else value
    )


def to_jsonable(value: Any) -> Any:
    """`value` with nan / inf floats as None and numpy scalars as Python numbers."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return _clean(value)
    return value


def flat_results(result: dict[str, Any]) -> dict[str, Any]:
    """The flat results.json keys of issue 11 that this comparison provides (shuffled and
    grouped accuracies, parameter counts, SWF error reduction on the shuffled folds as the
    paper's, with its grouped counterpart), plus the baselines beside each accuracy."""
    flat: dict[str, Any] = {}
    suffix = {"shuffled": "acc_shuffled", "grouped": "acc_grouped"}
    for scheme, block in result["schemes"].items():
        for name, res in block["models"].items():
            flat[f"{name}.{suffix[scheme]}"] = res["accuracy_mean"]
            for base in ("majority", "nearest_neighbour"):
                if f"{base}_mean" in res:
                    flat[f"{name}.{base}_{scheme}"] = res[f"{base}_mean"]
            if "params" in res:
                flat[f"{name}.params"] = res["params"]
        comparisons = block["comparisons"]
        if "swf_error_reduction" in comparisons:
            key = "swf.error_reduction" if scheme == "shuffled" else f"swf.error_reduction_{scheme}"
            flat[key] = comparisons["swf_error_reduction"]
        for name, tests in comparisons.items():
            if isinstance(tests, dict):
                flat[f"{name}.p_accuracy_{scheme}"] = tests["accuracy"]["p"]
    return {k: _clean(v) if isinstance(v, float) else v for k, v in sorted(flat.items())}
