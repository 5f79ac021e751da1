"""ECS CNN speed: single-frame inference numpy vs Keras, and 5-fold training time.

Run: ``python benchmarks/bench_ecs.py [--quick] [--full] [--out PATH]``

1. Inference (one live 15 x 33 frame at a time, every thread of the process pinned to one
   core): the trained weights in numpy (``NumpyCNN.predict_proba``), one eager Keras call
   (``model(x, training=False)``, what a naive live loop does), the same call compiled once
   with ``tf.function`` (graph, no per-call Python tracing), and batched Keras (4096 frames per
   call, the per-frame share). Median of many calls; ratios against numpy; the largest
   probability difference of each path from numpy on the same frames.
2. Training: the seed-003 protocol (15 epochs, batch 12, Adam 0.001) on synthetic frames from
   ``tests/models/ecs_synthetic.py`` (Algorithm 1 + SWF of synthetic recordings), two paths on
   the same frames and folds in the same run: the old one (a Keras ``ECSCNN.fit`` per fold, 64
   steps per compiled call; one fold timed) and the stacked one (``devrobot.models.ecs_stack``:
   the 5 folds' CNNs in one graph, what ``devrobot train ecs`` and the experiment run; all 5
   folds run). Default: 10,000 frames, both extrapolated to 5 folds on 50,000 frames by the
   optimizer steps (time is linear in steps; the set-up is added once), said so in the result
   (``training.extrapolated``); ``--full`` runs the stacked 5 folds on 50,000 frames for real.
   ``ratio_old_over_stacked`` is the speed-up. Both cores are used (no pinning), as a user's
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
    """The old path (one Keras ``ECSCNN.fit`` per fold, 64 steps per compiled call: 1 fold
    timed, extrapolated) beside the stacked path (``train_stack``: the 5 folds' CNNs in one
    graph, the 5 folds really run) on the same frames and folds, in the same process."""
    from sklearn.model_selection import KFold

    from devrobot.models.ecs import ECSCNN, NumpyCNN
    from devrobot.models.ecs_stack import train_stack

    frames, labels = synthetic_frames(n_frames, seed)
    splits = list(KFold(5, shuffle=True, random_state=seed).split(frames))
    steps_50k = EPOCHS * math.ceil(40000 / BATCH)  # per fold: 40,000 training frames
    # -- old path: one fold (of the first 10,000 frames with --full: it is extrapolated anyway)
    train, test = splits[0]
    if full:
        train, test = next(iter(KFold(5, shuffle=True, random_state=seed).split(frames[:10000])))
    epoch_ends: list[float] = []
    start, cpu = time.perf_counter(), time.process_time()
    epoch_ends[:] = [start]
    model = ECSCNN(epochs=EPOCHS, batch_size=BATCH, random_state=seed)
    model.fit(frames[train], labels[train],
              progress=lambda done, total: epoch_ends.append(time.perf_counter()))  # fmt: skip
    fold_time, fold_cpu = time.perf_counter() - start, time.process_time() - cpu
    old_acc = float((model.predict(frames[test]) == labels[test]).mean())
    epochs = np.diff(epoch_ends)  # the first epoch includes the tracing
    steps_epoch = math.ceil(len(train) / BATCH)
    steady = float(np.median(epochs[1:]))
    setup = max(float(fold_time - steady * EPOCHS), 0.0)
    old = {
        "fold_seconds": fold_time, "fold_cpu_seconds": fold_cpu,
        "ms_per_step": 1000.0 * steady / steps_epoch, "epoch_seconds": epochs.tolist(),
        "fold_setup_seconds": setup, "steps_per_execution": model.steps_per_execution,
        "fold0_accuracy_shuffled": old_acc,
        "five_fold_seconds": 5 * (setup + steps_50k * steady / steps_epoch),
        "extrapolation": f"1 fold on {min(n_frames, 10000)} frames timed; per fold its set-up "
                         f"+ {steps_50k} steps at the median steady-epoch ms/step; x 5",
    }  # fmt: skip
    # -- stacked path: the 5 folds at once
    ends: list[float] = []
    start, cpu = time.perf_counter(), time.process_time()
    ends[:] = [start]
    result = train_stack(frames, labels, [tr for tr, _ in splits], list(range(seed, seed + 5)),
                         epochs=EPOCHS, batch_size=BATCH,
                         progress=lambda done, total: ends.append(time.perf_counter()))  # fmt: skip
    stack_time, stack_cpu = time.perf_counter() - start, time.process_time() - cpu
    accuracies = [float((NumpyCNN(w).predict(frames[te]) == labels[te]).mean())
                  for w, (_, te) in zip(result.weights, splits)]  # fmt: skip
    epochs = np.diff(ends)
    stack_steps = math.ceil(max(len(tr) for tr, _ in splits) / BATCH)  # graph steps per epoch
    steady = float(np.median(epochs[1:]))
    setup = max(float(stack_time - steady * EPOCHS), 0.0)
    stacked = {
        "five_fold_seconds_measured": stack_time, "cpu_seconds": stack_cpu,
        "ms_per_step_5_folds": 1000.0 * steady / stack_steps,
        "ms_per_fold_step": 1000.0 * steady / stack_steps / 5,
        "epoch_seconds": epochs.tolist(), "setup_seconds": setup,
        "fold_accuracy_shuffled": accuracies,
    }  # fmt: skip
    if full:
        stacked["five_fold_seconds"] = stack_time
        stacked["extrapolated"] = False
    else:
        stacked["five_fold_seconds"] = setup + steps_50k * steady / stack_steps
        stacked["extrapolated"] = True
        stacked["extrapolation"] = (
            f"5 folds on {n_frames} frames run together; set-up + {steps_50k} graph steps "
            "(each one step of all 5 folds) at the median steady-epoch time per step"
        )
    result_json = {
        "frames": int(n_frames), "epochs": EPOCHS, "batch_size": BATCH,
        "old_keras_per_fold": old, "stacked": stacked,
        "ratio_old_over_stacked": old["five_fold_seconds"] / stacked["five_fold_seconds"],
        "five_fold_seconds": stacked["five_fold_seconds"],
        "extrapolated": stacked["extrapolated"],
        "target_seconds": TARGET_TRAINING_S,
        "met": stacked["five_fold_seconds"] <= TARGET_TRAINING_S,
    }  # fmt: skip
    return result_json, model, frames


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
    o, st = t["old_keras_per_fold"], t["stacked"]
    print(f"training, 5 folds x 50,000 frames: stacked {st['ms_per_fold_step']:.2f} ms per "
          f"fold-step, {'~' if t['extrapolated'] else ''}{t['five_fold_seconds']:.0f} s "
          f"(target {TARGET_TRAINING_S:.0f} s, {'met' if t['met'] else 'NOT met'}); old Keras "
          f"path {o['ms_per_step']:.2f} ms/step, ~{o['five_fold_seconds']:.0f} s "
          f"({t['ratio_old_over_stacked']:.1f}x); load {load_before[0]:.1f} -> "
          f"{os.getloadavg()[0]:.1f}; wrote {args.out}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
