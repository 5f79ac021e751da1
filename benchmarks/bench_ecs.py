"""ECS CNN speed: single-frame inference numpy vs Keras, and 5-fold training time.

Run: ``python benchmarks/bench_ecs.py [--quick] [--full] [--out PATH]``

1. Inference (one live 15 x 33 frame at a time, every thread of the process pinned to one
   core): the trained weights in numpy (``NumpyCNN.predict_proba``), one eager Keras call
   (``model(x, training=False)``, what a naive live loop does), the same call compiled once
   with ``tf.function`` (graph, no per-call Python tracing), and batched Keras (4096 frames per
   call, the per-frame share). Median of many calls; ratios against numpy; the largest
   probability difference of each path from numpy on the same frames.
2. Training: the seed-003 protocol (15 epochs, batch 12, Adam 0.001) on synthetic frames from
   ``tests/models/ecs_synthetic.py`` (Algorithm 1 + SWF of synthetic recordings). Default: one
   fold of 5-fold CV on 10,000 frames, timed, then extrapolated to 5 folds on 50,000 frames by
   the optimizer steps (training time is linear in steps; the per-fold set-up is added once per
   fold), and said so in the result (``training.extrapolated``). ``--full`` runs the real 5
   folds on 50,000 frames instead. Both processes' cores are used (no pinning), as a user's
   ``devrobot train ecs`` would.

Results go to ``benchmarks/results/ecs.json``. Targets (issue 11): single-frame inference
<= 1 ms; 5-fold training on 50,000 frames <= 10 min on 2 cores. Reported, not asserted.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "models"))
DEFAULT_OUT = ROOT / "benchmarks" / "results" / "ecs.json"
TARGET_INFERENCE_MS = 1.0
TARGET_TRAINING_S = 600.0
EPOCHS, BATCH = 15, 12


def _median_us(call, frames: np.ndarray, n: int) -> tuple[float, list[float]]:
    for k in range(min(20, n)):  # warm-up
        call(frames[k % len(frames)])
    times = []
    for k in range(n):
        frame = frames[k % len(frames)]
        start = time.perf_counter()
        call(frame)
        times.append(time.perf_counter() - start)
    times_us = np.array(times) * 1e6
    return float(np.median(times_us)), [float(np.percentile(times_us, q)) for q in (10, 90)]


def synthetic_frames(n_frames: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    from ecs_synthetic import synthetic_dataset

    per_recording = 9 * 8 * 60  # about 4,300 frames per recording (8 trials per class)
    recordings = max(1, math.ceil(n_frames / per_recording))
    frames, labels, _, _ = synthetic_dataset(seed=seed, recordings=recordings,
                                             trials_per_class=8)  # fmt: skip
    return frames[:n_frames], labels[:n_frames]


def bench_inference(model, frames: np.ndarray, calls: int, cpu: int | None) -> dict:
    import tensorflow as tf

    from devrobot.bench.sim import pinned_to_cpu

    fast = model.numpy_model()
    keras_model = model.model_
    prepared = model._inputs(frames[:256])  # standardized float32 (n, 15, 33, 1)
    compiled = tf.function(lambda x: keras_model(x, training=False), reduce_retracing=True)
    out: dict = {}
    with pinned_to_cpu(cpu) as pin:
        out["pinning"] = pin
        numpy_us, numpy_spread = _median_us(fast.predict_proba, frames[:256], calls)
        eager_us, eager_spread = _median_us(
            lambda x: keras_model(x[None], training=False).numpy(), prepared, max(50, calls // 20)
        )
        compiled_us, compiled_spread = _median_us(
            lambda x: compiled(x[None]).numpy(), prepared, max(200, calls // 5)
        )
        batch = model._inputs(np.resize(frames, (4096, *frames.shape[1:])))
        keras_model(batch, training=False)
        start = time.perf_counter()
        for _ in range(5):
            keras_model(batch, training=False).numpy()
        batched_us = (time.perf_counter() - start) / 5 / batch.shape[0] * 1e6
    reference = fast.predict_proba(frames[:256])
    eager = np.asarray(keras_model(prepared, training=False))
    graph = np.asarray(compiled(prepared))
    out.update(
        numpy_us=numpy_us, numpy_us_p10_p90=numpy_spread,
        eager_keras_us=eager_us, eager_keras_us_p10_p90=eager_spread,
        compiled_keras_us=compiled_us, compiled_keras_us_p10_p90=compiled_spread,
        batched_keras_us_per_frame=batched_us,
        ratio_eager_over_numpy=eager_us / numpy_us,
        ratio_compiled_over_numpy=compiled_us / numpy_us,
        ratio_batched_over_numpy=batched_us / numpy_us,
        max_abs_diff_eager=float(np.abs(eager - reference).max()),
        max_abs_diff_compiled=float(np.abs(graph - reference).max()),
        inference_ms=numpy_us / 1000.0,
        target_ms=TARGET_INFERENCE_MS,
        met=numpy_us / 1000.0 <= TARGET_INFERENCE_MS,
    )  # fmt: skip
    return out


def bench_training(n_frames: int, full: bool, seed: int) -> tuple[dict, object, np.ndarray]:
    from sklearn.model_selection import KFold

    from devrobot.models.ecs import ECSCNN

    frames, labels = synthetic_frames(n_frames, seed)
    splits = list(KFold(5, shuffle=True, random_state=seed).split(frames))
    runs = splits if full else splits[:1]
    fold_times, cpu_times, accuracies, model = [], [], [], None
    epoch_ends: list[float] = []

    def epoch_done(done: int, total: int) -> None:
        epoch_ends.append(time.perf_counter())

    for train, test in runs:
        start, cpu = time.perf_counter(), time.process_time()
        epoch_ends[:] = [start]
        model = ECSCNN(epochs=EPOCHS, batch_size=BATCH, random_state=seed)
        model.fit(frames[train], labels[train], progress=epoch_done)
        fold_times.append(time.perf_counter() - start)
        cpu_times.append(time.process_time() - cpu)
        accuracies.append(float((model.predict(frames[test]) == labels[test]).mean()))
    steps_fold = EPOCHS * math.ceil(len(runs[0][0]) / BATCH)
    epochs = np.diff(epoch_ends)  # of the last fold run; the first epoch includes the tracing
    steady_epoch = float(np.median(epochs[1:])) if epochs.size > 1 else float(epochs[0])
    setup = float(fold_times[-1] - steady_epoch * EPOCHS)
    steps_epoch = math.ceil(len(runs[-1][0]) / BATCH)
    result = {
        "frames": int(n_frames), "folds_run": len(runs), "epochs": EPOCHS, "batch_size": BATCH,
        "fold_seconds": fold_times, "fold_cpu_seconds": cpu_times,
        "fold_accuracy_shuffled": accuracies,
        "ms_per_step": 1000.0 * steady_epoch / steps_epoch,
        "cpu_ms_per_step_with_setup": 1000.0 * float(np.mean(cpu_times)) / steps_fold,
        "epoch_seconds": epochs.tolist(), "fold_setup_seconds": setup,
        "steps_per_execution": model.steps_per_execution,
    }  # fmt: skip
    if full:
        result["five_fold_seconds"] = float(sum(fold_times))
        result["extrapolated"] = False
    else:  # the same protocol on 50,000 frames: 40,000 training frames per fold
        steps_50k = EPOCHS * math.ceil(40000 / BATCH)
        per_fold = max(setup, 0.0) + steps_50k * result["ms_per_step"] / 1000.0
        result["five_fold_seconds"] = 5 * per_fold
        result["extrapolated"] = True
        result["extrapolation"] = (
            f"1 fold on {n_frames} frames measured ({steps_fold} steps): per fold its set-up "
            f"(first-epoch tracing) + {steps_50k} steps at the median steady-epoch ms/step; x 5"
        )
    result["target_seconds"] = TARGET_TRAINING_S
    result["met"] = result["five_fold_seconds"] <= TARGET_TRAINING_S
    return result, model, frames


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="2,000 frames, fewer calls")
    parser.add_argument("--full", action="store_true", help="really run 5 folds on 50,000")
    parser.add_argument("--cpu", type=int, default=0, help="core for the inference timing")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)
    os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "2")
    from devrobot.bench.sim import _jsonable, machine_info

    n_frames = 50000 if args.full else (2000 if args.quick else 10000)
    load_before = os.getloadavg()
    training, model, frames = bench_training(n_frames, args.full, args.seed)
    inference = bench_inference(model, frames, 500 if args.quick else 5000, args.cpu)
    import keras
    import tensorflow as tf

    result = {
        "inference": inference,
        "training": training,
        "inference_ms": inference["inference_ms"],
        "train_5fold_50k_seconds": training["five_fold_seconds"],
        "machine": machine_info() | {"tensorflow": tf.__version__, "keras": keras.__version__},
        "load_average_before": list(load_before),
        "load_average_after": list(os.getloadavg()),
        "quick": args.quick,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(_jsonable(result), indent=2, sort_keys=True) + "\n")
    i, t = inference, training
    print(f"inference per frame: numpy {i['numpy_us']:.0f} us, eager Keras "
          f"{i['eager_keras_us']:.0f} us ({i['ratio_eager_over_numpy']:.0f}x), compiled Keras "
          f"{i['compiled_keras_us']:.0f} us ({i['ratio_compiled_over_numpy']:.1f}x), batched "
          f"Keras {i['batched_keras_us_per_frame']:.1f} us/frame")  # fmt: skip
    print(f"training: {t['ms_per_step']:.2f} ms/step, 5 folds x 50,000 frames "
          f"{'~' if t['extrapolated'] else ''}{t['five_fold_seconds']:.0f} s "
          f"(target {TARGET_TRAINING_S:.0f} s, {'met' if t['met'] else 'NOT met'}); "
          f"load {load_before[0]:.1f} -> {os.getloadavg()[0]:.1f}; wrote {args.out}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
