"""A small bar-trained CNN for the live loops' tests and development (issue 11, item 4).

The experiment's model comes from the recorded pipeline (`devrobot ecs record` -> `dataset
build --kind ecs` -> `train ecs`). This module makes a small one directly, in memory, with the
same parts: an ``EcsScene`` holding the bar (SPEC 2.5) in gesture g's closed-loop grasp
(``ecs_grasp.EcsGrasp``), then gtac's stimulus schedule (``ecs_stimuli.schedule`` /
``StimulusPlayer``: the 9 classes as wrenches at the bar's top, randomized, rests between
trials), the skin frames of every 150 Hz cycle, Algorithm 1 + SWF (``recording_features``),
``ECSCNN`` (the paper's CNN, Keras) trained on the trial frames, saved with ``ECSCNN.save``
(``<out>/cnn.keras``, its sidecar and ``<out>/cnn.npz``, the file the live loop loads).

Baseline ("held", the live loop's pre-ECS phase): after the grasp, `settle_s` of the held bar,
then ``BASELINE_SAMPLES`` (300) frames of it untouched initialize Algorithm 1: the features are
relative to the settled grasp, exactly as ``devrobot.pipeline.ecs_live`` computes them live.
("open": relative to the open hand before the grasp, as the recordings' dataset does; the live
loop's ``LiveOptions.baseline`` must match the model's.)
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from devrobot.data.ecs_features import BASELINE_SAMPLES, ECS_CLASSES, recording_features

__all__ = ["HeldRecording", "record_held", "train_live_cnn"]


@dataclass
class HeldRecording:
    """Features of one in-memory recording: frames (n, 15, W), labels (n,) class indices,
    trials (n,) trial ids (unique within the recording), gesture."""

    frames: np.ndarray
    labels: np.ndarray
    trials: np.ndarray
    gesture: int


def record_held(gesture: int, samples_per_class: int, seed: int, *, settle_s: float = 0.5,
                quiet_s: float = 2.0, baseline: str = "held",
                swf: bool = True) -> HeldRecording:  # fmt: skip
    """Grasp the bar with `gesture`, hold it untouched `quiet_s` (a "none" trial of its own:
    the state the live loop starts identifying in, right after its baseline, which the
    schedule's "none" trials, coming after other stimuli, do not show), then play a schedule
    of `samples_per_class` frames per class; returns the trial frames' features (see the
    module docstring for `baseline`)."""
    from devrobot.control.ecs_grasp import EcsGrasp
    from devrobot.control.ecs_stimuli import StimulusPlayer, schedule
    from devrobot.rng import make_rngs
    from devrobot.sim.ecs_scene import EcsScene

    if baseline not in ("held", "open"):
        raise ValueError(f"baseline must be 'held' or 'open', got {baseline!r}")
    rngs = make_rngs(seed)
    scene = EcsScene(sensor_rng=rngs["skin_noise"])
    try:
        scene.place_object()
        grasp = EcsGrasp(gesture)
        abduction = scene.hand.servo_names.index("thumb_abduction")
        raws: list[np.ndarray] = []
        for _ in range(BASELINE_SAMPLES + 1500):
            scene.advance(1)
            raws.append(scene.skin_frame().copy())
            targets = grasp.update(raws[-1], float(scene.hand.servo_angles_deg()[abduction]))
            if targets:
                scene.hand.set_servo_targets(targets)
            if grasp.done:
                break
        else:
            raise RuntimeError(f"gesture {gesture}: the grasp of the bar did not finish")
        scene.release_fixture()
        for _ in range(int(round(settle_s / scene.control_dt))):
            scene.advance(1)
            raws.append(scene.skin_frame().copy())
        start = 0 if baseline == "open" else len(raws)
        if baseline == "held":
            for _ in range(BASELINE_SAMPLES):
                scene.advance(1)
                raws.append(scene.skin_frame().copy())
        labels = [-1] * len(raws)
        trials = [-1] * len(raws)
        planned = schedule(samples_per_class, rngs["controller"])
        for _ in range(int(round(quiet_s / scene.control_dt))):
            scene.advance(1)
            raws.append(scene.skin_frame().copy())
            labels.append(ECS_CLASSES.index("none"))
            trials.append(len(planned))  # its own trial id
        player = StimulusPlayer(planned)
        while not player.done:
            trial, name, force, torque = player.next()
            scene.apply_stimulus(force, torque)
            scene.advance(1)
            raws.append(scene.skin_frame().copy())
            labels.append(ECS_CLASSES.index(name) if name else -1)
            trials.append(trial)
            health = scene.is_healthy()
            if health:
                raise RuntimeError(f"gesture {gesture}: physics blew up ({health})")
    finally:
        scene.close()
    feats = recording_features(np.asarray(raws[start:]), swf=swf)
    labels_ = np.asarray(labels[start:])[feats.first_frame :]
    trials_ = np.asarray(trials[start:])[feats.first_frame :]
    keep = trials_ >= 0
    return HeldRecording(feats.frames[keep], labels_[keep].astype(np.int64), trials_[keep],
                         int(gesture))  # fmt: skip


def train_live_cnn(out, *, gestures=(0, 1, 2, 3), samples_per_class: int = 300, seed: int = 1,
                   epochs: int = 15, baseline: str = "held", swf: bool = True,
                   settle_s: float = 1.0) -> Path:  # fmt: skip
    """Record each gesture (seed + gesture), train ``ECSCNN`` on all trial frames, save it
    under `out` (cnn.keras / cnn.keras.json / cnn.npz, plus training.json); returns the .npz."""
    from devrobot.models.ecs import ECSCNN

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    recordings = [record_held(g, samples_per_class, seed * 101 + g, baseline=baseline, swf=swf,
                              settle_s=settle_s) for g in gestures]  # fmt: skip
    X = np.concatenate([r.frames for r in recordings])
    y = np.concatenate([r.labels for r in recordings])
    model = ECSCNN(epochs=epochs, random_state=seed).fit(X, y)
    train_acc = float((model.numpy_model().predict(X) == y).mean())
    meta = {"gestures": list(gestures), "samples_per_class": samples_per_class, "seed": seed,
            "baseline": baseline, "swf": swf, "settle_s": settle_s, "frames": int(len(y)),
            "frames_per_class": np.bincount(y, minlength=len(ECS_CLASSES)).tolist(),
            "train_accuracy": train_acc}  # fmt: skip
    model.save(out / "cnn.keras", metadata=meta)
    (out / "training.json").write_text(json.dumps(meta, indent=2) + "\n")
    return out / "cnn.npz"
