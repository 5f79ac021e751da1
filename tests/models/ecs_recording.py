"""Synthetic ECS recordings in exactly the layout of the recording contract (tests only).

`write_recording(run, gesture=g, seed=s)` writes `run/` as `devrobot ecs record` does for one
gesture: config.json (`config.ports.epoch_offset`), the yarpdatadumper folders of
`/gtacHand/skin:o` (285 raw counts per 150 Hz frame, real dumps via `devrobot.io.dump_writer`)
and `/gtacHand/motors_state:o` (6 angles), the grasp sidecar `groundtruth/` (real, via
`GraspGroundTruthWriter`, one row per frame with the driver's record keys), checkpoint.json and
summary.json. Frames: 300 of the untouched hand ("rest"), a grasp and a settle period (trial
-1), then the stimulus trials of `tests/models/ecs_synthetic.py` (every class, "none"
included), each followed by a pause between trials (trial -1). Frame i is physics step 2 i at
300 Hz: time i / 150 s, stamped epoch offset + that time.

`write_session(out, gestures=G, ...)` writes `out/gesture-<g>/` for g = 0..G-1; it has the
signature of the contract's `record` (returns the run folders), so an experiment test uses it
as its recorder.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from ecs_synthetic import synthetic_recording

from devrobot.data.ecs_dataset import MOTORS_PORT, SKIN_PORT
from devrobot.data.ecs_features import BASELINE_SAMPLES, ECS_CLASSES
from devrobot.io.dump_writer import DumpSet
from devrobot.io.groundtruth import GraspGroundTruthWriter

EPOCH_OFFSET = 1_790_000_000.0
GRASP_FRAMES, SETTLE_FRAMES, PAUSE_FRAMES = 30, 30, 12
MOTORS = ("thumb_abd", "thumb_flex", "index", "middle", "ring", "little")


def recording_arrays(rng: np.random.Generator, gesture: int, **kwargs):
    """(raw (n, 285), phases, trials, class names) of one recording with grasp, settle and
    pauses between the synthetic trials."""
    raw, labels, trials = synthetic_recording(rng, **kwargs)
    hold = raw[BASELINE_SAMPLES - 100 : BASELINE_SAMPLES]  # the steady grasp (with noise)
    parts = [(raw[:BASELINE_SAMPLES], "rest", -1, ""),
             (hold[rng.integers(0, 100, GRASP_FRAMES)], "grasp", -1, ""),
             (hold[rng.integers(0, 100, SETTLE_FRAMES)], "settle", -1, "")]  # fmt: skip
    body = slice(BASELINE_SAMPLES, None)
    t, y, x = trials[body], labels[body], raw[body]
    for trial in np.unique(t):
        rows = t == trial
        parts.append((x[rows], "stimulus", int(trial), ECS_CLASSES[int(y[rows][0])]))
        parts.append((hold[rng.integers(0, 100, PAUSE_FRAMES)], "stimulus", -1, ""))
    raw_out = np.concatenate([p[0] for p in parts])
    phases = np.concatenate([[p[1]] * len(p[0]) for p in parts])
    trial_out = np.concatenate([[p[2]] * len(p[0]) for p in parts]).astype(np.int64)
    names = np.concatenate([[p[3]] * len(p[0]) for p in parts])
    return np.round(raw_out), phases, trial_out, names


def write_recording(run: Path, *, gesture: int = 0, seed: int = 0, **kwargs) -> Path:
    """One gesture's recording at `run` (see the module docstring); returns `run`."""
    run = Path(run)
    run.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng([seed, gesture])
    raw, phases, trials, names = recording_arrays(rng, gesture, **kwargs)
    n = raw.shape[0]
    config = {"gesture": gesture, "seed": seed, "ports": {"epoch_offset": EPOCH_OFFSET,
              "stamp": "tx", "float_style": "repr"}, "control_dt": 1 / 150}  # fmt: skip
    (run / "config.json").write_text(json.dumps({"config": config, "seed": seed,
                                                 "devrobot_version": "test"}))  # fmt: skip
    dumps = DumpSet(run, stamp="tx")
    dumps.add(SKIN_PORT)
    dumps.add(MOTORS_PORT)
    dumps.connect_all(EPOCH_OFFSET)
    writer = GraspGroundTruthWriter(run, hand="gtac", pads=[], tendons=[], servos=list(MOTORS),
                                    ports={"skin": SKIN_PORT, "motors": MOTORS_PORT})  # fmt: skip
    angles = np.linspace(0, 60, n)[:, None] * np.ones(len(MOTORS))
    for i in range(n):
        step, time = 2 * i, i / 150.0
        dumps.write(SKIN_PORT, i, EPOCH_OFFSET + time, raw[i])
        dumps.write(MOTORS_PORT, i, EPOCH_OFFSET + time, angles[i])
        stimulus = trials[i] >= 0 and names[i] != "none"
        force = np.array([1.0, 0.0, 0.0]) if stimulus else np.zeros(3)
        writer.add(step, time, "bar", None, 0, np.zeros(0), np.zeros(0), angles[i], record={
            "phase": str(phases[i]), "gesture": gesture, "trial": int(trials[i]),
            "ecs_class": str(names[i]), "force_n": force, "torque_nm": np.zeros(3),
        })  # fmt: skip
        if i % 500 == 499:
            writer.flush()
    writer.flush()
    dumps.flush_all()
    (run / "checkpoint.json").write_text(json.dumps({"frames": n}))
    (run / "summary.json").write_text(json.dumps({"frames": n, "sim_time": n / 150.0}))
    return run


def write_session(out, *, gestures: int, samples_per_class: int = 0, seed: int = 0,
                  workers: int = 1, progress: bool = False, **kwargs) -> list[Path]:  # fmt: skip
    """`out/gesture-<g>/` for each gesture, the contract's `record` signature; a positive
    `samples_per_class` sets the trials per class (about 60 frames each)."""
    if samples_per_class:
        kwargs.setdefault("trials_per_class", max(1, round(samples_per_class / 60)))
    return [write_recording(Path(out) / f"gesture-{g}", gesture=g, seed=seed, **kwargs)
            for g in range(gestures)]  # fmt: skip
