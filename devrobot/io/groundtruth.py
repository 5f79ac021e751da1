"""The ground-truth sidecar of a recording: the exact state per control step.

`<run>/groundtruth/meta.json` names the columns; `<run>/groundtruth/chunk_NNNNNN.npz` holds the
rows written at each flush (atomic, so a killed run keeps every chunk before its last flush).
Arrays per chunk (n rows = control steps):

- `step` (int64) physics step count, `time` (float64) sim seconds (no epoch offset);
- `motors_deg` (n, 35) exact motor angles, torso then left arm then right arm;
- `chips_touched` (n, 64) bool: chips active in the noise-free skin model, parts in SKIN_PARTS
  order (left_hand 9, left_forearm 23, right_hand 9, right_forearm 23);
- `part_pairs` (n, n_pairs) bool: which body parts touch each other (pairs in meta.json);
- `settled` (n,) bool: the controller counts this instant as a sample; `move` (n,) int64.

No pybullet here: the offline pipeline reads it.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from devrobot.icub import CHIP_SLOTS, SKIN_PARTS, part_kind
from devrobot.io.atomic import atomic_save_npz, atomic_write_json

GROUNDTRUTH_DIR = "groundtruth"
BODY_PARTS: tuple[str, ...] = (
    "torso",
    "head",
    "left_upper_arm",
    "left_forearm",
    "left_hand",
    "right_upper_arm",
    "right_forearm",
    "right_hand",
    "external",
)
PART_PAIRS: tuple[tuple[str, str], ...] = tuple(
    (min(a, b), max(a, b)) for i, a in enumerate(BODY_PARTS) for b in BODY_PARTS[i:]
)
_PAIR_INDEX = {pair: k for k, pair in enumerate(PART_PAIRS)}
CHIP_COLUMNS: tuple[str, ...] = tuple(
    f"{part}:{k}" for part in SKIN_PARTS for k in range(len(CHIP_SLOTS[part_kind(part)]))
)
_CHUNK = re.compile(r"^chunk_(\d{6})\.npz$")


def pair_vector(pairs: set[tuple[str, str]]) -> np.ndarray:
    """Bool vector over PART_PAIRS for a set of touching (sorted) part-name pairs."""
    out = np.zeros(len(PART_PAIRS), dtype=bool)
    for pair in pairs:
        index = _PAIR_INDEX.get(pair) if type(pair) is tuple else None  # sorted already
        if index is None:
            index = _PAIR_INDEX.get((min(pair), max(pair)))
            if index is None:
                raise ValueError(f"unknown body-part pair {pair}; parts are {BODY_PARTS}")
        out[index] = True
    return out


@dataclass
class GroundTruthWriter:
    """Collects rows in memory; `flush()` writes them as the next chunk."""

    run_dir: Path
    n_chunks: int = 0
    rows: list[tuple] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.run_dir = Path(self.run_dir)
        folder = self.run_dir / GROUNDTRUTH_DIR
        folder.mkdir(parents=True, exist_ok=True)
        meta = {
            "body_parts": list(BODY_PARTS),
            "part_pairs": [list(p) for p in PART_PAIRS],
            "chip_columns": list(CHIP_COLUMNS),
            "skin_parts": list(SKIN_PARTS),
            "format_version": 1,
        }
        atomic_write_json(folder / "meta.json", meta)
        # A resumed run drops chunks written after its checkpoint.
        for path in folder.iterdir():
            m = _CHUNK.match(path.name)
            if m and int(m.group(1)) >= self.n_chunks:
                path.unlink()

    def add(self, step: int, time: float, motors_deg, chips_touched, pairs, settled, move):
        self.rows.append((step, time, motors_deg, chips_touched, pairs, settled, move))

    def flush(self) -> int:
        """Write the pending rows as a chunk; returns the number of chunks on disk."""
        if not self.rows:
            return self.n_chunks
        step, time, motors, chips, pairs, settled, move = zip(*self.rows)
        path = self.run_dir / GROUNDTRUTH_DIR / f"chunk_{self.n_chunks:06d}.npz"
        atomic_save_npz(
            path,
            step=np.asarray(step, dtype=np.int64),
            time=np.asarray(time, dtype=np.float64),
            motors_deg=np.asarray(motors, dtype=np.float64),
            chips_touched=np.asarray(chips, dtype=bool),
            part_pairs=np.asarray(pairs, dtype=bool),
            settled=np.asarray(settled, dtype=bool),
            move=np.asarray(move, dtype=np.int64),
        )
        self.rows.clear()
        self.n_chunks += 1
        return self.n_chunks


def read_groundtruth(run_dir: str | Path) -> dict[str, np.ndarray]:
    """All chunks of a run's sidecar concatenated, plus 'meta' (the parsed meta.json)."""
    folder = Path(run_dir) / GROUNDTRUTH_DIR
    if not folder.is_dir():
        raise FileNotFoundError(f"{folder}: no ground-truth sidecar in this run")
    meta = json.loads((folder / "meta.json").read_text())
    chunks = sorted(p for p in folder.iterdir() if _CHUNK.match(p.name))
    arrays: dict[str, list[np.ndarray]] = {}
    for path in chunks:
        with np.load(path, allow_pickle=False) as data:
            for key in data.files:
                arrays.setdefault(key, []).append(data[key])
    out: dict = {key: np.concatenate(parts) for key, parts in arrays.items()}
    out["meta"] = meta
    return out
