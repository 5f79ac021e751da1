"""Synthetic haptic explorations in the haptic dataset's contract (no physics): for the T-MPSOM
tests, the benchmark and development before recorded explorations exist.

One row per grasp, the columns of a haptic dataset (`devrobot.pipeline.haptic`):
`exploration` int64, `session` int64, `seed` int64, `object`, `shape`, `grasp` int64 (0-based),
`height` int64, `lift_m` float64, `wrist_deg` float64, `joint:<finger>_<segment>` float64 (6,
deg), `pressure:<finger>_<segment>:<k>` float64 (45 = 7 + 8 per finger, counts), `split`.

The generator is a crude geometric caricature of the Lucs Haptic Hand II closing on the six
objects of Table 1: three fingers at 0, 120, 240 deg around the wrist axis close until they
meet the object's cross-section in their direction (a block's depends on the wrist angle and
its yaw, a sphere's on the grasp height); the joint angles follow the contact distance, the
pressure pattern on a segment's plate is a bump whose width follows the surface's curvature
(sphere narrow, cylinder medium, block flat) and whose amplitude follows the material. Noise:
joint angles +-1.5 deg, counts +-4, per-exploration pose jitter (centre offset, block yaw).
It is not the hand: it makes shape and size separable so the model's behaviour is measurable.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

__all__ = [
    "FINGERS",
    "OBJECTS",
    "SEGMENTS",
    "SENSORS_PER_SEGMENT",
    "synthetic_frame",
    "write_synthetic_dataset",
]

# name -> (shape, diameter or length mm, width mm, material amplitude in counts)
OBJECTS: dict[str, tuple[str, float, float, float]] = {
    "boccia": ("sphere", 72.0, 72.0, 120.0),
    "boule": ("sphere", 82.0, 82.0, 190.0),
    "cylinder": ("cylinder", 62.0, 62.0, 140.0),
    "metal-cylinder": ("cylinder", 75.0, 75.0, 190.0),
    "block-1": ("block", 50.0, 50.0, 150.0),
    "block-2": ("block", 58.0, 50.0, 150.0),
}
FINGERS = ("f1", "f2", "f3")
SEGMENTS = ("proximal", "distal")
SENSORS_PER_SEGMENT = {"proximal": 7, "distal": 8}  # 3 x (7 + 8) = 45
WRIST_ANGLES = (-40.0, -20.0, 0.0, 20.0, 40.0)  # deg
LIFTS = (0.0, 0.03)  # m
CURVATURE_WIDTH = {"sphere": 0.9, "cylinder": 1.6, "block": 3.0}  # bump width, sensor spacings


def _contact_radius(shape: str, length: float, width: float, height: int, direction: float,
                    yaw: float) -> float:  # fmt: skip
    """mm from the wrist axis to the object's surface in `direction` (rad)."""
    if shape == "sphere":
        r = length / 2.0
        z = 12.0 * height  # mm above the equator at the upper grasp height
        return float(np.sqrt(max(r * r - z * z, 1.0)))
    if shape == "cylinder":
        return length / 2.0
    angle = direction - yaw  # a rectangle's support distance in that direction
    return float(1.0 / max(abs(np.cos(angle)) / (length / 2.0), abs(np.sin(angle)) / (width / 2.0)))


def synthetic_frame(
    objects=tuple(OBJECTS), explorations: int = 5, seed: int = 0, grasps: int = 9
) -> pd.DataFrame:
    """The rows (one per grasp) of `explorations` explorations of each object; `seed` draws
    the poses and the noise (another seed: new explorations of the same objects)."""
    rng = np.random.default_rng(seed)
    rows = []
    for index, name in enumerate([o for o in objects for _ in range(explorations)]):
        shape, length, width, amplitude = OBJECTS[name]
        yaw = rng.uniform(-0.3, 0.3)
        offset = rng.normal(0.0, 1.5, size=2)  # mm, the object's centre off the wrist axis
        for g in range(grasps):
            height = (g // len(WRIST_ANGLES)) % len(LIFTS)
            wrist = WRIST_ANGLES[g % len(WRIST_ANGLES)]
            row: dict = {
                "exploration": index, "session": 0, "seed": seed, "object": name,
                "shape": shape, "grasp": g, "height": height,
                "lift_m": LIFTS[height] + rng.normal(0.0, 0.0005),
                "wrist_deg": wrist + rng.normal(0.0, 0.5),
            }  # fmt: skip
            for f, finger in enumerate(FINGERS):
                direction = np.deg2rad(wrist) + f * 2.0 * np.pi / 3.0
                shift = offset @ np.array([np.cos(direction), np.sin(direction)])
                r = _contact_radius(shape, length, width, height, direction, yaw) + shift
                closure = float(np.clip((60.0 - r) / 40.0, 0.0, 1.0))  # 0 open .. 1 closed
                wrap = {"sphere": 1.0, "cylinder": 0.7, "block": 0.35}[shape]
                row[f"joint:{finger}_proximal"] = 20.0 + 60.0 * closure + rng.normal(0, 1.5)
                row[f"joint:{finger}_distal"] = 10.0 + 70.0 * wrap * (1.0 - 0.5 * closure) + (
                    rng.normal(0, 1.5))  # fmt: skip
                for segment in SEGMENTS:
                    n = SENSORS_PER_SEGMENT[segment]
                    centre = (n - 1) * (0.25 + 0.5 * closure if segment == "proximal"
                                        else 0.6 - 0.3 * closure)  # fmt: skip
                    k = np.arange(n)
                    bump = np.exp(-((k - centre) ** 2) / (2.0 * CURVATURE_WIDTH[shape] ** 2))
                    counts = amplitude * (1.0 if segment == "proximal" else 0.7) * bump
                    counts = np.clip(counts + rng.normal(0.0, 4.0, size=n), 0.0, None)
                    for s in range(n):
                        row[f"pressure:{finger}_{segment}:{s}"] = float(counts[s])
            row["split"] = "train"
            rows.append(row)
    frame = pd.DataFrame(rows)
    for column in ("exploration", "session", "seed", "grasp", "height"):
        frame[column] = frame[column].astype(np.int64)
    return frame


def write_synthetic_dataset(out, frame: pd.DataFrame) -> Path:
    """A haptic dataset directory holding `frame` (`write_dataset`, kind "haptic")."""
    from devrobot.io.dataset_files import write_dataset

    card = {"kind": "haptic", "samples": len(frame), "synthetic": True,
            "explorations": int(frame.groupby(["session", "exploration"]).ngroups)}  # fmt: skip
    build = {"kind": "haptic", "source": "devrobot.pipeline.haptic_synthetic"}
    return write_dataset(Path(out), frame, card=card, build=build, kind="haptic",
                         card_markdown="# Synthetic haptic dataset\n")  # fmt: skip
