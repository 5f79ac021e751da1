"""Synthetic ECS stimulus recordings for tests and benchmarks only (no physics).

A recording follows the frame contract of ``devrobot.data.ecs_features``: 300 frames of a
steady grasp (the baseline), then stimulus trials one after another. Every trial has one class;
its frames carry the class's fixed pattern of taxel and SA-II changes on the 12 sections of the
first four fingers (the little finger's three sections are never in contact: their SA-II only
drifts with a pose-like offset, below T2, that Algorithm 1 must zero), scaled by a trapezoid
envelope of random amplitude, onset ramp and duration, plus a trial-specific offset pattern
(``trial_offset`` times the class pattern's scale: a different grip or push of that trial), plus
per-frame sensor noise. "none" trials have no class pattern, only their offset and the noise.

With a large ``trial_offset`` the frames of a trial cluster together far from other trials of
the same class: a classifier tested on other frames of the same trials (shuffled CV) scores
higher than one tested on unseen trials (grouped CV).
"""

from __future__ import annotations

import numpy as np

from devrobot.data.ecs_features import (
    BASELINE_SAMPLES,
    ECS_CLASSES,
    N_RAW,
    N_SECTIONS,
    N_TAXELS,
    recording_features,
)

CONTACT_SECTIONS = 12  # thumb..ring touch the bar; the little finger does not
PATTERN_SEED = 20240311
PATTERN_COUNTS = 30.0  # typical per-signal change of a stimulus, counts


def class_patterns() -> np.ndarray:
    """(9, 15, 19) per-class changes at full amplitude (counts); fixed, the same everywhere."""
    rng = np.random.default_rng(PATTERN_SEED)
    patterns = PATTERN_COUNTS * rng.normal(size=(len(ECS_CLASSES), N_SECTIONS, N_RAW))
    patterns[:, CONTACT_SECTIONS:] = 0.0
    patterns[ECS_CLASSES.index("none")] = 0.0
    return patterns


def synthetic_recording(
    rng: np.random.Generator,
    *,
    trials_per_class: int = 3,
    trial_frames: tuple[int, int] = (40, 80),
    trial_offset: float = 0.3,
    noise: float = 2.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(raw (n, 285) counts, labels (n,) class indices, trials (n,) ids) of one recording.

    The first 300 frames (baseline, grasp only) have label "none" and trial -1.
    """
    patterns = class_patterns()
    classes = np.repeat(np.arange(len(ECS_CLASSES)), trials_per_class)
    rng.shuffle(classes)
    lengths = rng.integers(trial_frames[0], trial_frames[1] + 1, size=classes.size)
    n = BASELINE_SAMPLES + int(lengths.sum())
    sensor_base = 500.0 + rng.uniform(-50, 50, size=(N_SECTIONS, N_RAW))
    grasp = np.zeros((N_SECTIONS, N_RAW))
    grasp[:CONTACT_SECTIONS, :N_TAXELS] = rng.uniform(20, 60, size=(CONTACT_SECTIONS, N_TAXELS))
    grasp[:CONTACT_SECTIONS, N_TAXELS:] = rng.uniform(-40, 40, size=(CONTACT_SECTIONS, 3))
    signal = np.broadcast_to(sensor_base + grasp, (n, N_SECTIONS, N_RAW)).copy()
    labels = np.full(n, ECS_CLASSES.index("none"), dtype=np.int64)
    trials = np.full(n, -1, dtype=np.int64)
    start = BASELINE_SAMPLES
    for trial, (cls, length) in enumerate(zip(classes, lengths)):
        t = np.arange(length)
        ramp = rng.integers(4, 12)
        envelope = np.clip(np.minimum(t + 1, length - t) / ramp, 0.0, 1.0)
        amplitude = rng.uniform(0.6, 1.4)
        offset = trial_offset * PATTERN_COUNTS * rng.normal(size=(N_SECTIONS, N_RAW))
        offset[CONTACT_SECTIONS:] = 0.0
        change = amplitude * patterns[cls] + offset
        signal[start : start + length] += envelope[:, None, None] * change
        labels[start : start + length] = cls
        trials[start : start + length] = trial
        start += length
    # the little finger's SA-II drifts with the pose (|change| < T2 = 25): Algorithm 1 zeroes it
    drift = 4.0 * np.sin(np.arange(n) / 150.0)[:, None]
    signal[:, CONTACT_SECTIONS:, N_TAXELS:] += drift[:, :, None]
    signal += noise * rng.normal(size=signal.shape)
    return signal.reshape(n, -1), labels, trials


def synthetic_dataset(
    seed: int = 0, recordings: int = 2, **kwargs
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(frames (n, 15, 33), labels, trials, recording ids) after Algorithm 1 + SWF per recording."""
    rng = np.random.default_rng(seed)
    parts = []
    for rec in range(recordings):
        raw, labels, trials = synthetic_recording(rng, **kwargs)
        features = recording_features(raw)
        first = features.first_frame
        parts.append((features.frames, labels[first:], trials[first:],
                      np.full(labels.size - first, rec)))  # fmt: skip
    return tuple(np.concatenate(p) for p in zip(*parts))  # type: ignore[return-value]
