"""Grasp recordings -> a dataset: one row per control step (SPEC 1, 5, 9; seed 004).

Pure functions on arrays (no pybullet, no file access: `devrobot.pipeline.datasets` reads the
dumps and the sidecar and writes the directory through `devrobot.io.dataset_files`):

1. `session_rows`: the three ports of one session (`PortStream`: bend deg, pressure counts,
   servo deg) synchronized to the sidecar's control steps. Each control step takes, from every
   port, the latest message stamped at or before it (the tx stamp when the dump has one: the
   instant the value was sensed; `tolerance` absorbs the stamps' microsecond rounding). A step
   for which some port has no message yet, or only one older than `max_sample_age`, is dropped
   and counted. Each row carries the ports' values, how old each value is (`age:<stream>`, s),
   the ground truth's object, whether it is present and how many hand links touch it, and the
   driver's per-cycle record (`record:<key>`; a 1-D field becomes `record:<key>:<i>`).
2. `assign_splits`: train / val / test by group (SPEC 9: grasp learning is split by the object
   and the seed): `split_by="session"` (default) keeps every row of a session on one side;
   `split_by="object"` makes each (trial object, session) its own group -- a trial's rows
   before the object is placed and after it is removed count with that object -- so one
   session may then feed several splits. Optionally the groups of each object are split
   separately (`stratify`).
3. `make_grasp_card` / `format_grasp_card`: the counts (per object, phase, session), the
   synchronization (dropped steps, sample ages), the rejected dump lines with their first line
   per kind, the split.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from devrobot.config import ConfigError
from devrobot.data.preprocess import train_val_test_split
from devrobot.io.dataset_files import (
    GRASP_SCHEMA_VERSION,
    RECORD_COLUMN_PREFIX,
    SPLITS,
    rejected_lines_section,
)
from devrobot.io.groundtruth import RECORD_PREFIX
from devrobot.rng import make_rngs

__all__ = [
    "GRASP_STREAMS",
    "SPLIT_UNITS",
    "GraspDatasetConfig",
    "PortStream",
    "SessionRows",
    "assign_splits",
    "format_grasp_card",
    "latest_at_or_before",
    "make_grasp_card",
    "session_rows",
]

GRASP_STREAMS: tuple[str, ...] = ("bend", "pressure", "motors")
"""The three ports of a hand, as the sidecar's meta.json names them."""
_COLUMN_PREFIX = {"bend": "bend:", "pressure": "pressure:", "motors": "servo:"}
_NAMES_KEY = {"bend": "bends", "pressure": "pads", "motors": "servos"}
SPLIT_UNITS = ("session", "object")
SYNC_METHOD = "latest"


@dataclass(frozen=True)
class GraspDatasetConfig:
    """How a grasp dataset is built. `test_fraction` of the groups to test, then `val_fraction`
    of the rest to val (`split_by`: "session" or "object", see the module docstring);
    `stratify`: split the groups of each object separately (off by default: with a handful of
    sessions per object every object's share rounds to no test group at all); `seed`: the
    split seed (`make_rngs(seed)["split"]`); `tolerance` (s): a stamp this much after a
    control step still counts as at it; `max_sample_age` (s): a port value older than this at
    a control step drops the row."""

    test_fraction: float = 0.2
    val_fraction: float = 0.2
    seed: int = 0
    split_by: str = "session"
    stratify: bool = False
    tolerance: float = 1e-5
    max_sample_age: float = 0.25

    def __post_init__(self) -> None:
        if self.split_by not in SPLIT_UNITS:
            raise ConfigError(f"grasp dataset split_by must be one of {SPLIT_UNITS}, got "
                              f"{self.split_by!r}")  # fmt: skip
        if not 0.0 <= self.test_fraction < 1.0 or not 0.0 <= self.val_fraction < 1.0:
            raise ConfigError("test_fraction and val_fraction must be in [0, 1)")
        if not 0.0 <= self.tolerance < 1e-3:
            raise ConfigError(f"tolerance must be in [0, 1 ms), got {self.tolerance} s")
        if not self.max_sample_age > 0:
            raise ConfigError(f"max_sample_age must be > 0 s, got {self.max_sample_age}")


@dataclass
class PortStream:
    """One port's messages: `stamps` (n,) s (epoch included), `values` (n, width), the port
    name and the kind of stamp ("tx", "rx" or "unknown")."""

    port: str
    stamps: np.ndarray
    values: np.ndarray
    stamp_kind: str = "tx"


@dataclass
class SessionRows:
    """The rows of one session and what their synchronization did."""

    frame: pd.DataFrame
    sync: dict[str, Any] = field(default_factory=dict)


def latest_at_or_before(
    stamps: np.ndarray, times: np.ndarray, tolerance: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """For each of `times` (s): the index of the last of the sorted `stamps` (s) at or before
    it (+ `tolerance`), -1 where there is none, and its age `time - stamp` (s; inf where
    none; >= -tolerance)."""
    stamps = np.asarray(stamps, dtype=np.float64)
    times = np.asarray(times, dtype=np.float64)
    index = np.searchsorted(stamps, times + tolerance, side="right") - 1
    age = np.full(times.shape, np.inf)
    found = index >= 0
    age[found] = times[found] - stamps[index[found]]
    return index, age


def _record_columns(groundtruth: Mapping[str, np.ndarray], rows: np.ndarray) -> dict:
    """`record.<key>` sidecar arrays -> `record:<key>` (1-D fields: `record:<key>:<i>`)."""
    out: dict[str, Any] = {}
    for key, array in groundtruth.items():
        if not key.startswith(RECORD_PREFIX):
            continue
        name = RECORD_COLUMN_PREFIX + key[len(RECORD_PREFIX) :]
        values = np.asarray(array)[rows]
        columns = [(name, values)] if values.ndim == 1 else [
            (f"{name}:{i}", values[:, i]) for i in range(values.shape[1])
        ]  # fmt: skip
        for column, v in columns:
            if v.dtype.kind == "U":
                out[column] = pd.array(v.tolist(), dtype="str")
            elif v.dtype.kind == "b":
                out[column] = v.astype(bool)
            elif v.dtype.kind in "iu":
                out[column] = v.astype(np.int64)
            else:
                out[column] = v.astype(np.float64)
    return out


def session_rows(
    groundtruth: Mapping[str, Any],
    streams: Mapping[str, PortStream],
    *,
    epoch_offset: float,
    session: int,
    session_id: str,
    seed: int,
    config: GraspDatasetConfig,
) -> SessionRows:
    """Step 1 of the module docstring for one session. `groundtruth`: the session's sidecar
    (`read_groundtruth`: arrays + "meta"); `streams`: "bend", "pressure", "motors" ->
    `PortStream`; `epoch_offset` (s): added to the sidecar's sim time to compare with stamps."""
    meta = groundtruth["meta"]
    missing = [s for s in GRASP_STREAMS if s not in streams]
    if missing:
        raise ValueError(f"session {session_id}: no dump for the {missing} port(s)")
    time = np.asarray(groundtruth["time"], dtype=np.float64) + float(epoch_offset)
    n = time.size
    keep = np.ones(n, dtype=bool)
    no_sample = np.zeros(n, dtype=bool)
    values: dict[str, np.ndarray] = {}
    ages: dict[str, np.ndarray] = {}
    age_stats: dict[str, dict[str, float | None]] = {}
    for name in GRASP_STREAMS:
        stream = streams[name]
        width = len(meta[_NAMES_KEY[name]])
        if stream.values.ndim != 2 or (len(stream.values) and stream.values.shape[1] != width):
            raise ValueError(
                f"session {session_id}: port {stream.port!r} carries "
                f"{stream.values.shape[1:]} values per message, the sidecar names {width}"
            )
        order = np.argsort(stream.stamps, kind="stable")
        index, age = latest_at_or_before(stream.stamps[order], time, config.tolerance)
        no_sample |= index < 0
        keep &= (index >= 0) & (age <= config.max_sample_age)
        safe = order[np.maximum(index, 0)] if len(order) else np.zeros(n, dtype=np.int64)
        values[name] = stream.values[safe] if len(order) else np.zeros((n, width))
        ages[name] = np.maximum(age, 0.0)  # within the tolerance: sensed at the step
    rows = np.flatnonzero(keep)
    for name in GRASP_STREAMS:
        kept = ages[name][rows]
        age_stats[name] = {
            "median_s": float(np.median(kept)) if kept.size else None,
            "max_s": float(kept.max()) if kept.size else None,
        }
    obj = np.asarray(groundtruth["object"]).astype(str)
    columns: dict[str, Any] = {
        "time": time[rows],
        "step": np.asarray(groundtruth["step"], dtype=np.int64)[rows],
        "cycle": rows.astype(np.int64),
        "session": np.full(rows.size, session, dtype=np.int64),
        "session_id": pd.array([session_id] * rows.size, dtype="str"),
        "seed": np.full(rows.size, seed, dtype=np.int64),
        "object": pd.array(obj[rows].tolist(), dtype="str"),
        "object_present": obj[rows] != "",
        "contacts": np.asarray(groundtruth["contacts"], dtype=np.int64)[rows],
        "trial_object": pd.array(_trial_objects(obj)[rows].tolist(), dtype="str"),
    }
    for name in GRASP_STREAMS:
        prefix = _COLUMN_PREFIX[name]
        names = meta[_NAMES_KEY[name]]
        columns.update({f"{prefix}{c}": values[name][rows, i].astype(np.float64)
                        for i, c in enumerate(names)})  # fmt: skip
    columns.update({f"age:{name}": ages[name][rows] for name in GRASP_STREAMS})
    columns.update(_record_columns(groundtruth, rows))
    sync = {
        "session_id": session_id,
        "control_steps": int(n),
        "rows": int(rows.size),
        "dropped_no_sample": int(no_sample.sum()),
        "dropped_stale": int((~keep & ~no_sample).sum()),
        "age": age_stats,
        "stamps": {name: streams[name].stamp_kind for name in GRASP_STREAMS},
        "ports": {name: streams[name].port for name in GRASP_STREAMS},
    }
    return SessionRows(pd.DataFrame(columns), sync)


def _trial_objects(obj: np.ndarray) -> np.ndarray:
    """Each row's trial object: the object on the hand, else the last one removed, else the
    first one to come ('' for a session without any)."""
    out = np.asarray(obj, dtype=object).copy()
    present = np.flatnonzero(out != "")
    if present.size == 0:
        return out.astype(str)
    last = np.maximum.accumulate(np.where(out != "", np.arange(out.size), -1))
    filled = np.where(last >= 0, out[np.maximum(last, 0)], out[present[0]])
    return filled.astype(str)


def assign_splits(frame: pd.DataFrame, config: GraspDatasetConfig) -> tuple[pd.DataFrame, dict]:
    """Step 2 of the module docstring: `frame` (the sessions' rows, `session_rows`) with a
    `group` (the split unit, int64) and a `split` column, and the split's figures. Raises
    RuntimeError if a group straddles splits (a bug)."""
    trial_object = frame["trial_object"].to_numpy(dtype=str)
    if config.split_by == "session":
        keys = frame["session"].to_numpy(dtype=np.int64)
    else:  # (trial object, session)
        keys = np.char.add(np.char.add(trial_object, "\x00"), frame["session"].to_numpy(dtype=str))
    groups = np.unique(keys, return_inverse=True)[1].astype(np.int64).reshape(-1)
    labels = (
        np.unique(trial_object, return_inverse=True)[1].reshape(-1) if config.stratify else None
    )
    rng = make_rngs(config.seed)["split"]
    split = train_val_test_split(len(frame), config.test_fraction, config.val_fraction, rng,
                                 stratify=labels, groups=groups)  # fmt: skip
    out = frame.drop(columns=["trial_object"]).assign(group=groups)
    out["split"] = pd.array(split.tolist(), dtype="str")
    per_group = out.groupby("group")["split"].nunique()
    if (per_group > 1).any():
        raise RuntimeError(f"split: {(per_group > 1).sum()} group(s) straddle splits")
    per_session = out.groupby("session")["split"].nunique()
    info = {
        "by": config.split_by,
        "stratified_by": "object" if config.stratify else None,
        "groups": {name: int(out.loc[out["split"] == name, "group"].nunique()) for name in SPLITS},
        "sessions_straddling": int((per_session > 1).sum()),
    }
    return out, info


# --- the card -----------------------------------------------------------------------------------
def make_grasp_card(
    frame: pd.DataFrame,
    *,
    config: GraspDatasetConfig,
    split_info: Mapping[str, Any],
    sync: Sequence[Mapping[str, Any]],
    rejected: Mapping[str, Mapping[str, int]],
    rejected_first: Mapping[str, Mapping[str, Sequence]],
    hand: str,
) -> dict[str, Any]:
    """`card.json` of a grasp dataset (stable keys; counts over the rows of `frame`).
    `sync`: one `SessionRows.sync` per session; `rejected`: dump file -> {kind: count};
    `rejected_first`: dump file -> {kind: (first line, message)}."""
    obj = frame["object"].astype(str)
    phase_column = RECORD_COLUMN_PREFIX + "phase"
    sessions = []
    for info in sync:
        rows = frame[frame["session_id"] == info["session_id"]]
        sessions.append({
            **{k: info[k] for k in ("session_id", "control_steps", "rows", "dropped_no_sample",
                                    "dropped_stale")},
            "session": int(rows["session"].iat[0]) if len(rows) else None,
            "seed": int(rows["seed"].iat[0]) if len(rows) else None,
            "objects": sorted(set(rows["object"].astype(str)) - {""}),
            "splits": sorted(set(rows["split"].astype(str))),
            "age": info["age"],
            "stamps": info["stamps"],
        })  # fmt: skip
    return {
        "kind": "grasp",
        "schema_version": GRASP_SCHEMA_VERSION,
        "hand": hand,
        "samples": len(frame),
        "sessions": len(sync),
        "object_present_samples": int(frame["object_present"].sum()),
        "contact_samples": int((frame["contacts"] > 0).sum()),
        "per_object": {
            (name or "(none)"): int(n) for name, n in sorted(obj.value_counts().items())
        },
        "per_phase": (
            {str(k): int(v) for k, v in sorted(frame[phase_column].value_counts().items())}
            if phase_column in frame
            else {}
        ),
        "sync": {
            "method": SYNC_METHOD,
            "tolerance_s": config.tolerance,
            "max_sample_age_s": config.max_sample_age,
            "control_steps": int(sum(s["control_steps"] for s in sync)),
            "dropped_no_sample": int(sum(s["dropped_no_sample"] for s in sync)),
            "dropped_stale": int(sum(s["dropped_stale"] for s in sync)),
        },
        "per_session": sessions,
        "rejected": {
            str(f): {str(k): int(c) for k, c in sorted(kinds.items())}
            for f, kinds in sorted(rejected.items())
        },  # fmt: skip
        "rejected_first": {
            str(f): {str(k): [int(v[0]), str(v[1])] for k, v in sorted(kinds.items())}
            for f, kinds in sorted(rejected_first.items())
        },  # fmt: skip
        "splits": {name: int((frame["split"] == name).sum()) for name in SPLITS},
        "split": dict(split_info),
        "seed": config.seed,
    }


def _fmt_age(value: float | None) -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{1000.0 * value:.1f}"


def format_grasp_card(card: Mapping[str, Any]) -> str:
    """The grasp dataset's card as Markdown (readable as plain text too)."""
    sync, split = card["sync"], card["split"]
    groups = split["groups"]
    lines = [
        "# Dataset card: grasp recordings",
        "",
        f"Schema version {card['schema_version']} (grasp), hand `{card['hand']}`, split seed "
        f"{card['seed']}; one row per control step, each port's latest message at or before "
        f"it (`{sync['method']}`).",
        "",
        "| quantity | value |",
        "| --- | --- |",
        f"| samples (control steps) | {card['samples']} |",
        f"| sessions | {card['sessions']} |",
        f"| object on the hand | {card['object_present_samples']} |",
        f"| hand touching the object | {card['contact_samples']} |",
        f"| control steps recorded | {sync['control_steps']} |",
        f"| dropped: a port had no message yet | {sync['dropped_no_sample']} |",
        f"| dropped: a port's message older than {sync['max_sample_age_s']:g} s | "
        f"{sync['dropped_stale']} |",
        f"| train / val / test | {card['splits']['train']} / {card['splits']['val']} / "
        f"{card['splits']['test']} |",
        "",
        "## Rows per object",
        "",
        "| object | samples |",
        "| --- | --- |",
        *(f"| {name} | {n} |" for name, n in card["per_object"].items()),
    ]
    if card["per_phase"]:
        phases = [f"| {k} | {v} |" for k, v in card["per_phase"].items()]
        lines += [
            "",
            "## Rows per phase (driver record)",
            "",
            "| phase | samples |",
            "| --- | --- |",
        ]
        lines += phases
    lines += [
        "",
        "## Sessions",
        "",
        "| session | seed | objects | rows | splits | median / max sample age (ms): bend, "
        "pressure, motors |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for s in card["per_session"]:
        ages = ", ".join(
            f"{_fmt_age(s['age'][k]['median_s'])} / {_fmt_age(s['age'][k]['max_s'])}"
            for k in GRASP_STREAMS
        )
        lines.append(
            f"| {s['session_id']} | {s['seed']} | {', '.join(s['objects']) or '(none)'} | "
            f"{s['rows']} | {', '.join(s['splits'])} | {ages} |"
        )
    unit = (
        "a session (all its rows on one side)"
        if split["by"] == "session"
        else "an object within a session (its trial's rows, before and after the object too)"
    )
    lines += [
        "",
        "## Split",
        "",
        f"By {unit}: {groups['train']} / {groups['val']} / {groups['test']} groups to train / "
        f"val / test, stratified by {split['stratified_by'] or 'nothing'}; "
        f"{split['sessions_straddling']} sessions feed more than one split.",
        "",
    ]
    lines += rejected_lines_section(card)
    return "\n".join(lines) + "\n"
