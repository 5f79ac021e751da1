"""The ground-truth sidecar of a recording: the exact state per control step.

`<run>/groundtruth/meta.json` names the columns; `<run>/groundtruth/chunk_NNNNNN.npz` holds the
rows written at each flush (atomic, so a killed run keeps every chunk before its last flush).
Both kinds of recording share that layout (`SidecarChunks`) and `read_groundtruth`.

Self-touch (`GroundTruthWriter`; meta.json without `kind`), arrays per chunk (n rows = control
steps):

- `step` (int64) physics step count, `time` (float64) sim seconds (no epoch offset);
- `motors_deg` (n, 35) exact motor angles, torso then left arm then right arm;
- `chips_touched` (n, 64) bool: chips active in the noise-free skin model, parts in SKIN_PARTS
  order (left_hand 9, left_forearm 23, right_hand 9, right_forearm 23);
- `part_pairs` (n, n_pairs) bool: which body parts touch each other (pairs in meta.json);
- `settled` (n,) bool: the controller counts this instant as a sample; `move` (n,) int64.

Grasp (`GraspGroundTruthWriter`; meta.json `kind: "grasp"` with the hand's port, bend sensor,
pad, tendon and servo names):

- `step` (int64), `time` (float64) as above; `object` (str) the object on the hand ('' none);
- `object_pose` (n, 7): its centre (m) and orientation quaternion (x, y, z, w) in the palm frame,
  NaN without an object; `contacts` (int64) hand links touching the object;
- `pad_force` (n, n_pads) N, exact (no noise, no broken pads); `tendon_tension` (n, n_tendons)
  N; `servo_deg` (n, n_servos) servo angles, degrees;
- `record.<key>`: the driver's per-cycle record, one array per key (scalars (n,), numbers,
  bools or strings; 1-D sequences (n, k)); every row must carry the same keys and shapes.

No pybullet here: the offline pipeline reads it.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Sequence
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


class SidecarChunks:
    """A sidecar folder: `meta.json` written at construction, one `chunk_NNNNNN.npz` per
    `flush` of the pending `rows`. A resumed run (`n_chunks` from its checkpoint) drops the
    chunks written after its checkpoint."""

    def __init__(self, run_dir: str | Path, meta: dict, n_chunks: int = 0) -> None:
        self.folder = Path(run_dir) / GROUNDTRUTH_DIR
        self.folder.mkdir(parents=True, exist_ok=True)
        self.n_chunks = n_chunks
        self.rows: list = []
        atomic_write_json(self.folder / "meta.json", meta)
        for path in self.folder.iterdir():
            m = _CHUNK.match(path.name)
            if m and int(m.group(1)) >= self.n_chunks:
                path.unlink()

    def flush(self, arrays_of: Callable[[list], dict[str, np.ndarray]]) -> int:
        """Write `arrays_of(rows)` as the next chunk and clear the rows (nothing when there are
        none); returns the number of chunks on disk."""
        if not self.rows:
            return self.n_chunks
        path = self.folder / f"chunk_{self.n_chunks:06d}.npz"
        atomic_save_npz(path, **arrays_of(self.rows))
        self.rows.clear()
        self.n_chunks += 1
        return self.n_chunks


@dataclass
class GroundTruthWriter:
    """The self-touch sidecar: collects rows in memory; `flush()` writes them as the next
    chunk."""

    run_dir: Path
    n_chunks: int = 0
    rows: list[tuple] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.run_dir = Path(self.run_dir)
        meta = {
            "body_parts": list(BODY_PARTS),
            "part_pairs": [list(p) for p in PART_PAIRS],
            "chip_columns": list(CHIP_COLUMNS),
            "skin_parts": list(SKIN_PARTS),
            "format_version": 1,
        }
        self._chunks = SidecarChunks(self.run_dir, meta, self.n_chunks)
        self._chunks.rows = self.rows

    def add(self, step: int, time: float, motors_deg, chips_touched, pairs, settled, move):
        self.rows.append((step, time, motors_deg, chips_touched, pairs, settled, move))

    def flush(self) -> int:
        """Write the pending rows as a chunk; returns the number of chunks on disk."""
        self.n_chunks = self._chunks.flush(_selftouch_arrays)
        return self.n_chunks


def _selftouch_arrays(rows: list[tuple]) -> dict[str, np.ndarray]:
    step, time, motors, chips, pairs, settled, move = zip(*rows)
    return {
        "step": np.asarray(step, dtype=np.int64),
        "time": np.asarray(time, dtype=np.float64),
        "motors_deg": np.asarray(motors, dtype=np.float64),
        "chips_touched": np.asarray(chips, dtype=bool),
        "part_pairs": np.asarray(pairs, dtype=bool),
        "settled": np.asarray(settled, dtype=bool),
        "move": np.asarray(move, dtype=np.int64),
    }


GRASP_KIND = "grasp"
OBJECT_POSE_COLUMNS: tuple[str, ...] = ("x", "y", "z", "qx", "qy", "qz", "qw")
"""The 7 values of `object_pose`: centre (m) and quaternion, palm frame."""
RECORD_PREFIX = "record."
_NO_POSE = np.full(len(OBJECT_POSE_COLUMNS), np.nan)


class GraspGroundTruthWriter:
    """The grasp sidecar: one row per control step (see the module docstring); `flush()`
    writes the pending rows as the next chunk. `pads`, `tendons`, `servos`: the hand's names,
    in the order of the `pad_force`, `tendon_tension` and `servo_deg` columns; `bends` (the
    bend sensors) and `ports` (stream -> port name: bend, pressure, motors) describe the dumps
    beside it, so the offline pipeline reads them without the hand model."""

    def __init__(
        self,
        run_dir: str | Path,
        *,
        hand: str,
        pads: list[str],
        tendons: list[str],
        servos: list[str],
        bends: Sequence[str] = (),
        ports: dict[str, str] | None = None,
        n_chunks: int = 0,
    ) -> None:
        self.run_dir = Path(run_dir)
        meta = {
            "kind": GRASP_KIND,
            "hand": hand,
            "ports": dict(ports or {}),
            "bends": list(bends),
            "pads": list(pads),
            "tendons": list(tendons),
            "servos": list(servos),
            "object_pose": list(OBJECT_POSE_COLUMNS),
            "object_pose_frame": "palm",
            "format_version": 1,
        }
        self._widths = (len(pads), len(tendons), len(servos))
        self._chunks = SidecarChunks(self.run_dir, meta, n_chunks)
        self._record_layout: dict[str, tuple] | None = None  # key -> shape, from the first row

    @property
    def n_chunks(self) -> int:
        return self._chunks.n_chunks

    @property
    def rows(self) -> list[tuple]:
        return self._chunks.rows

    def add(
        self,
        step: int,
        time: float,
        object_name: str | None,
        object_pose: np.ndarray | None,
        contacts: int,
        pad_force: np.ndarray,
        tendon_tension: np.ndarray,
        servo_deg: np.ndarray,
        record: dict | None = None,
    ) -> None:
        """One control step: `object_pose` 7 values (palm frame) or None without an object;
        forces N, angles deg; `record` the driver's per-cycle dict (scalars or 1-D sequences)."""
        columns = (pad_force, tendon_tension, servo_deg)
        for name, values, width in zip(("pad_force", "tendon_tension", "servo_deg"), columns,
                                       self._widths):  # fmt: skip
            if np.shape(values) != (width,):
                raise ValueError(
                    f"ground truth at step {step}: {name} has shape {np.shape(values)}, "
                    f"expected ({width},)"
                )
        pose = _NO_POSE if object_pose is None else np.asarray(object_pose, dtype=np.float64)
        if pose.shape != _NO_POSE.shape:
            raise ValueError(f"ground truth at step {step}: object_pose needs 7 values (x y z "
                             f"qx qy qz qw), got shape {pose.shape}")  # fmt: skip
        values = self._record_values(step, record or {})
        self.rows.append((step, time, object_name or "", pose, contacts, *columns, values))

    def _record_values(self, step: int, record: dict) -> dict[str, np.ndarray]:
        values = {}
        for key, value in record.items():
            array = np.asarray(value)
            if array.ndim > 1 or array.dtype.kind not in "biufU" or value is None:
                raise ValueError(
                    f"driver record at step {step}: {key!r} must be a number, bool, string or "
                    f"1-D sequence of them, got {value!r}"
                )
            values[str(key)] = array
        layout = {key: a.shape for key, a in values.items()}
        if self._record_layout is None:
            self._record_layout = layout
        elif layout != self._record_layout:
            raise ValueError(
                f"driver record at step {step}: keys/shapes {layout} differ from the first "
                f"row's {self._record_layout}; a driver's record has the same fields every cycle"
            )
        return values

    def flush(self) -> int:
        """Write the pending rows as a chunk; returns the number of chunks on disk."""
        return self._chunks.flush(_grasp_arrays)


def _grasp_arrays(rows: list[tuple]) -> dict[str, np.ndarray]:
    step, time, name, pose, contacts, pads, tendons, servos, records = zip(*rows)
    arrays = {
        "step": np.asarray(step, dtype=np.int64),
        "time": np.asarray(time, dtype=np.float64),
        "object": np.asarray(name, dtype=np.str_),
        "object_pose": np.asarray(pose, dtype=np.float64),
        "contacts": np.asarray(contacts, dtype=np.int64),
        "pad_force": np.asarray(pads, dtype=np.float64),
        "tendon_tension": np.asarray(tendons, dtype=np.float64),
        "servo_deg": np.asarray(servos, dtype=np.float64),
    }
    for key in records[0]:
        arrays[RECORD_PREFIX + key] = np.stack([r[key] for r in records])
    return arrays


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
