"""ECS recordings -> the ECS dataset (`devrobot dataset build RUNS --kind ecs`). No pybullet.

THE RECORDING CONTRACT (issue 11; `devrobot ecs record` writes it): one recording per gesture,
`OUT/gesture-<g>/`, in the layout of every devrobot recording (config.json with
`config.ports.epoch_offset`, one yarpdatadumper folder per port, `groundtruth/` the grasp
sidecar, checkpoint.json, summary.json). Port `/gtacHand/skin:o` carries one message per
150 Hz frame, 285 raw counts in the order of `devrobot.data.ecs_features`; the sidecar has one
row per frame (`time` in simulated seconds) with the driver's `record.phase` ("rest" | "grasp"
| "settle" | "stimulus"), `record.gesture`, `record.trial` (-1 outside any stimulus trial),
`record.ecs_class` (one of `ECS_CLASSES`, "" outside trials), `record.force_n` (3,) N and
`record.torque_nm` (3,) N m (the wrench at the top of the bar, hand frame). The first 300
frames (2 s) are the untouched open hand ("rest").

What a build does, per recording (sorted by folder name):
1. parse the skin port with the project's dump reader (`strict`: a bad line is a
   `DumpFormatError` naming file and line; otherwise it is rejected, counted on the card with
   its first line);
2. align frames with ground-truth rows by tx stamp - epoch offset == row time (within
   ``STAMP_TOLERANCE``, the dumps' microsecond rounding): every row must find its frame
   unless a rejected dump line explains it; anything else is an error naming the dump and
   the first unmatched instant (SPEC 9: never a label paired with the wrong frame);
3. Algorithm 1 + SWF (`recording_features`, T1 / T2 as given) over the aligned frames in
   time order; the first 300 frames are the baseline (they must all be "rest"); a missing
   frame is a gap, and the ``GAP_GUARD`` frames after it (moving average, differences) are
   dropped;
4. keep the frames that belong to a trial (`record.trial` >= 0); the rest is counted
   (baseline, outside a trial, after a gap, no skin frame).

Trials are numbered anew across the dataset (`trial`: unique per (recording, source trial),
the unit of grouped cross-validation and of the train / val / test split).

Dataset directory (`devrobot.io.dataset_files`, kind "ecs"): `data.parquet` one row per kept
frame (`ecs_frame_columns`), `frames.npy` (n, 15, 33) float32 the features of those rows in
the same order (the frames without SWF are its channels 0-18: the same Algorithm 1 output,
checked at build time), card.json / card.md (frames per class, gesture, recording; trials per
class; unlabelled frames and rejected dump lines and why; the thresholds), build.json.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from devrobot.data.ecs_features import (
    BASELINE_SAMPLES,
    DEFAULT_T1,
    DEFAULT_T2,
    ECS_CLASSES,
    EVENT_THRESHOLD,
    FRAME_RATE_HZ,
    MOVING_AVERAGE,
    N_FEATURES,
    N_RAW,
    N_SECTIONS,
    RAW_PER_FRAME,
    SR_MIN,
    class_indices,
    recording_features,
)

__all__ = [
    "ECS_KIND",
    "FRAMES_FILE",
    "GAP_GUARD",
    "MOTORS_PORT",
    "RECORD_KEYS",
    "SKIN_PORT",
    "EcsBuildResult",
    "EcsDataset",
    "build_ecs_dataset",
    "ecs_frame_columns",
    "find_ecs_recordings",
    "format_ecs_card",
    "read_ecs_dataset",
    "recording_rows",
]

ECS_KIND = "ecs"
SKIN_PORT = "/gtacHand/skin:o"
MOTORS_PORT = "/gtacHand/motors_state:o"
FRAMES_FILE = "frames.npy"
STAMP_TOLERANCE = 1e-5  # s: dump stamps are rounded to microseconds; frames are 6.7 ms apart
GAP_GUARD = MOVING_AVERAGE  # frames after a missing one whose filter window spans the gap
PHASES = ("rest", "grasp", "settle", "stimulus")
RECORD_KEYS = ("phase", "gesture", "trial", "ecs_class", "force_n", "torque_nm")
UNLABELLED_REASONS = ("baseline", "outside_trial", "after_gap", "no_skin_frame")
WRENCH = ("x", "y", "z")


def ecs_frame_columns() -> dict[str, str]:
    """Column -> dtype kind of an ECS dataset's data.parquet (one row per kept frame)."""
    columns = {
        "recording": "int64", "recording_id": "str", "gesture": "int64", "trial": "int64",
        "source_trial": "int64", "label": "int64", "ecs_class": "str", "frame": "int64",
        "time": "float64", "phase": "str", "contact_sections": "int64",
    }  # fmt: skip
    columns.update({f"force_n:{a}": "float64" for a in WRENCH})
    columns.update({f"torque_nm:{a}": "float64" for a in WRENCH})
    columns["split"] = "str"
    return columns


# --- finding recordings ---------------------------------------------------------------------
def _skin_port(meta: dict) -> str | None:
    ports = meta.get("ports") or {}
    if not isinstance(ports, dict):
        return None
    if "skin" in ports:
        return str(ports["skin"])
    return SKIN_PORT if SKIN_PORT in ports.values() else None


def _is_ecs_recording(folder: Path) -> bool:
    try:
        meta = json.loads((folder / "groundtruth" / "meta.json").read_text())
    except (OSError, ValueError):
        return False
    return isinstance(meta, dict) and meta.get("kind") == "grasp" and _skin_port(meta) is not None


def find_ecs_recordings(path: str | Path) -> list[Path]:
    """`path` itself if it is an ECS recording, else its sub-folders that are (by name);
    FileNotFoundError naming `path` if there is none."""
    path = Path(path)
    if _is_ecs_recording(path):
        return [path]
    runs = (
        sorted(p for p in path.iterdir() if p.is_dir() and _is_ecs_recording(p))
        if path.is_dir()
        else []
    )
    if not runs:
        raise FileNotFoundError(
            f"{path}: no ECS recording here (a folder written by `devrobot ecs record` for one "
            f"gesture, with config.json, groundtruth/ naming the {SKIN_PORT} port and its dump, "
            "or a folder of them)"
        )
    return runs


# --- one recording ----------------------------------------------------------------------------
@dataclass
class RecordingRows:
    """One recording's kept frames: `table` (columns of `ecs_frame_columns` but `trial`,
    `recording`, `split`), `frames` (m, 15, 33), and its counts."""

    table: pd.DataFrame
    frames: np.ndarray
    unlabelled: dict[str, int]
    rejected: dict[str, dict[str, int]]
    rejected_first: dict[str, dict[str, list]]
    rows: int
    skin_frames: int
    extra_frames: int


def _epoch_offset(run: Path) -> float:
    path = run / "config.json"
    try:
        config = json.loads(path.read_text())["config"]
        ports = config.get("ports")  # the grasp sessions' layout; an EcsSession's is flat
        return float(ports["epoch_offset"] if isinstance(ports, dict) else config["epoch_offset"])
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise ValueError(
            f"{path}: the recording's config is needed (expected config.ports.epoch_offset or "
            f"config.epoch_offset, seconds): {type(exc).__name__}: {exc}"
        ) from None


def _groundtruth(run: Path) -> tuple[dict, str]:
    from devrobot.io.groundtruth import read_groundtruth

    gt = read_groundtruth(run)
    where = str(run / "groundtruth")
    missing = [k for k in RECORD_KEYS if f"record.{k}" not in gt]
    if "time" not in gt or missing:
        raise ValueError(
            f"{where}: not an ECS ground truth: missing {['time'] if 'time' not in gt else []}"
            f"{[f'record.{k}' for k in missing]}; expected the driver record keys "
            f"{['record.' + k for k in RECORD_KEYS]}"
        )
    n = len(gt["time"])
    for key, shape in (("force_n", (n, 3)), ("torque_nm", (n, 3))):
        if np.shape(gt[f"record.{key}"]) != shape:
            got = np.shape(gt[f"record.{key}"])
            raise ValueError(f"{where}: record.{key} has shape {got}; expected {shape} (x, y, z "
                             "per row)")  # fmt: skip
    phases = np.asarray(gt["record.phase"]).astype(str)
    bad = ~np.isin(phases, PHASES)
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{where}: row {row} has phase {phases[row]!r}; expected one of {PHASES}")
    return gt, where


def _align(stamps: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Per ground-truth time, the index of the frame stamped at the same instant, or -1."""
    order = np.argsort(stamps, kind="stable")
    sorted_stamps = stamps[order]
    pos = np.searchsorted(sorted_stamps, times)
    best = np.full(times.shape, -1, dtype=np.int64)
    dist = np.full(times.shape, np.inf)
    for candidate in (pos - 1, pos):
        ok = (candidate >= 0) & (candidate < sorted_stamps.size)
        c = np.clip(candidate, 0, max(sorted_stamps.size - 1, 0))
        d = np.where(ok, np.abs(sorted_stamps[c] - times) if sorted_stamps.size else np.inf, np.inf)
        better = d < dist
        best[better], dist[better] = order[c[better]], d[better]
    best[dist > STAMP_TOLERANCE] = -1
    return best


def recording_rows(
    run: Path, *, t1: float = DEFAULT_T1, t2: float = DEFAULT_T2, strict: bool = False
) -> RecordingRows:
    """The kept frames of one ECS recording (steps 1-4 of the module docstring)."""
    from devrobot.io.dump_reader import find_port_dumps, read_port_dump

    run = Path(run)
    epoch = _epoch_offset(run)
    gt, where = _groundtruth(run)
    port = _skin_port(gt["meta"]) or SKIN_PORT
    folders = find_port_dumps(run)
    if port not in folders:
        raise FileNotFoundError(f"{run}: no dump of port {port} (the skin); found "
                                f"{sorted(folders)}")  # fmt: skip
    dump = read_port_dump(folders[port], strict=strict)
    data, report = dump.data, dump.data.problems
    source = str(report.source)
    counts = {kind: int(n) for kind, n in report.counts.items() if n}
    rejected = {source: counts}
    first_bad = {source: {k: [int(report.first_line[k]), str(report.first_message[k])]
                          for k in counts}}  # fmt: skip
    if len(data) and data.width != RAW_PER_FRAME:
        raise ValueError(
            f"{data.source}: messages have {data.width} values; expected {RAW_PER_FRAME} "
            f"(15 sections x (16 FA-I + 3 SA-II) raw counts per 150 Hz frame)"
        )
    if data.tx is None:
        raise ValueError(f"{data.source}: the skin dump has no tx stamps (expected Stamp: tx)")
    stamps = np.asarray(data.tx, dtype=np.float64) - epoch
    times = np.asarray(gt["time"], dtype=np.float64)
    match = _align(stamps, times)
    missing = match < 0
    if missing.sum() > sum(counts.values()):  # more than the rejected lines can explain
        row = int(np.flatnonzero(missing)[0])
        near = stamps[np.argmin(np.abs(stamps - times[row]))] if stamps.size else float("nan")
        raise ValueError(
            f"{data.source}: {int(missing.sum())} ground-truth rows of {where} have no skin "
            f"frame at their instant (first: row {row} at {times[row]:.6f} s; nearest frame "
            f"stamp - epoch offset {near:.6f} s) and only {sum(counts.values())} dump lines were "
            "rejected; expected one frame per row, stamped epoch offset + row time"
        )
    kept_rows = np.flatnonzero(~missing)
    order = kept_rows[np.argsort(times[kept_rows], kind="stable")]
    if np.unique(match[order]).size != order.size:
        raise ValueError(f"{data.source}: one skin frame matches two ground-truth rows")
    raw = np.ascontiguousarray(data.values)[match[order]]
    t = times[order]
    phases = np.asarray(gt["record.phase"]).astype(str)[order]
    n = order.size
    if n < BASELINE_SAMPLES:
        raise ValueError(
            f"{data.source}: {n} aligned frames, fewer than Algorithm 1's baseline of "
            f"{BASELINE_SAMPLES} ({BASELINE_SAMPLES / FRAME_RATE_HZ:.0f} s)"
        )
    gaps = np.flatnonzero(np.diff(t) > 1.5 / FRAME_RATE_HZ) + 1  # first frame after a gap
    if gaps.size and gaps[0] < BASELINE_SAMPLES:
        raise ValueError(f"{data.source}: a frame is missing within the first {BASELINE_SAMPLES} "
                         f"(the baseline of Algorithm 1, before {t[gaps[0]]:.6f} s)")  # fmt: skip
    not_rest = np.flatnonzero(phases[:BASELINE_SAMPLES] != "rest")
    if not_rest.size:
        k = int(not_rest[0])
        raise ValueError(
            f"{where}: frame {k} (at {t[k]:.6f} s) has phase {phases[k]!r}; the first "
            f'{BASELINE_SAMPLES} frames must be the open, untouched hand ("rest"), the '
            "baseline of Algorithm 1"
        )
    features = recording_features(raw, swf=True, t1=t1, t2=t2)
    plain = recording_features(raw, swf=False, t1=t1, t2=t2)
    if not np.array_equal(plain.frames, features.frames[..., :N_RAW]):
        raise AssertionError("frames without SWF are not the first 19 channels of the SWF ones")
    first = features.first_frame
    after_gap = np.zeros(n, dtype=bool)
    for g in gaps:
        after_gap[g : g + GAP_GUARD] = True
    trials = np.asarray(gt["record.trial"], dtype=np.int64)[order]
    in_trial = trials >= 0
    keep = np.zeros(n, dtype=bool)
    keep[first:] = in_trial[first:] & ~after_gap[first:]
    names = np.asarray(gt["record.ecs_class"]).astype(str)[order]
    unlabelled_trial = keep & ~np.isin(names, ECS_CLASSES)
    if unlabelled_trial.any():
        k = int(np.flatnonzero(unlabelled_trial)[0])
        raise ValueError(f"{where}: frame at {t[k]:.6f} s is in trial {trials[k]} but has class "
                         f"{names[k]!r}; expected one of {ECS_CLASSES}")  # fmt: skip
    unlabelled = {
        "baseline": int(first),
        "outside_trial": int((~in_trial[first:]).sum()),
        "after_gap": int((in_trial[first:] & after_gap[first:]).sum()),
        "no_skin_frame": int(missing.sum()),
    }
    idx = np.flatnonzero(keep)
    rows = order[idx]
    force = np.asarray(gt["record.force_n"], dtype=np.float64)[rows]
    torque = np.asarray(gt["record.torque_nm"], dtype=np.float64)[rows]
    table = pd.DataFrame(
        {
            "recording_id": pd.array([run.name] * idx.size, dtype="str"),
            "gesture": np.asarray(gt["record.gesture"], dtype=np.int64)[rows],
            "source_trial": trials[idx],
            "label": class_indices(names[idx]) if idx.size else np.zeros(0, np.int64),
            "ecs_class": pd.array(names[idx].tolist(), dtype="str"),
            "frame": idx.astype(np.int64),
            "time": t[idx],
            "phase": pd.array(phases[idx].tolist(), dtype="str"),
            "contact_sections": features.contact[idx - first].sum(axis=1).astype(np.int64),
            **{f"force_n:{a}": force[:, k] for k, a in enumerate(WRENCH)},
            **{f"torque_nm:{a}": torque[:, k] for k, a in enumerate(WRENCH)},
        }
    )
    # a trial's class must be one: two classes in one trial would mislabel its frames
    classes_per_trial = table.groupby("source_trial")["label"].nunique()
    if (classes_per_trial > 1).any():
        raise ValueError(f"{where}: trial {classes_per_trial[classes_per_trial > 1].index[0]} "
                         "has frames of two ECS classes; a trial has one class")  # fmt: skip
    return RecordingRows(
        table=table, frames=features.frames[idx - first].astype(np.float32),
        unlabelled=unlabelled, rejected=rejected, rejected_first=first_bad,
        rows=int(times.size), skin_frames=int(len(data)),
        extra_frames=int(len(data) - (~missing).sum()),
    )  # fmt: skip


# --- the dataset ------------------------------------------------------------------------------
@dataclass
class EcsBuildResult:
    """What an ECS build wrote."""

    path: Path
    card: dict

    def line(self) -> str:
        c = self.card
        rejected = sum(sum(k.values()) for k in c["rejected"].values())
        unlabelled = sum(c["unlabelled"].values())
        per_class = ", ".join(f"{k} {v:,}" for k, v in c["frames_per_class"].items())
        return (
            f"ecs dataset: {c['samples']:,} frames (15x33) of {c['trials']} trials from "
            f"{c['recordings']} recording(s) ({per_class}); {unlabelled:,} frames unlabelled, "
            f"{rejected} rejected dump lines -> {self.path}"
        )


def _npy_bytes(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, np.ascontiguousarray(array), allow_pickle=False)
    return buffer.getvalue()


def build_ecs_dataset(
    path: str | Path | list[Path],
    out: str | Path,
    *,
    t1: float = DEFAULT_T1,
    t2: float = DEFAULT_T2,
    seed: int = 0,
    test_fraction: float = 0.2,
    val_fraction: float = 0.2,
    strict: bool = False,
    overwrite: bool = False,
) -> EcsBuildResult:
    """Build the ECS dataset at `out` from a recording, a folder of them, or a list of them
    (see the module docstring). `seed`, `test_fraction`, `val_fraction`: the `split` column
    (whole trials, stratified by class; cross-validation ignores it)."""
    from devrobot.data.dataset import software_versions
    from devrobot.data.preprocess import train_val_test_split
    from devrobot.io.dataset_files import (
        ECS_SCHEMA_VERSION,
        SPLITS,
        read_dataset,
        source_hashes,
        write_dataset,
    )
    from devrobot.io.dump_reader import find_port_dumps
    from devrobot.rng import make_rngs

    runs = find_ecs_recordings(path) if isinstance(path, (str, Path)) else [Path(p) for p in path]
    if not runs:
        raise FileNotFoundError("build_ecs_dataset: no recordings given")
    tables, frames, rejected, first = [], [], {}, {}
    unlabelled = dict.fromkeys(UNLABELLED_REASONS, 0)
    per_recording: dict[str, dict[str, int]] = {}
    sources = {}
    for number, run in enumerate(runs):
        if not _is_ecs_recording(run):
            raise FileNotFoundError(f"{run}: not an ECS recording (see find_ecs_recordings)")
        part = recording_rows(run, t1=t1, t2=t2, strict=strict)
        part.table.insert(0, "recording", np.full(len(part.table), number, dtype=np.int64))
        tables.append(part.table)
        frames.append(part.frames)
        rejected.update(part.rejected)
        first.update(part.rejected_first)
        for reason, count in part.unlabelled.items():
            unlabelled[reason] += count
        per_recording[run.name] = {
            "frames": len(part.table),
            "rows": part.rows,
            "skin_frames": part.skin_frames,
            "frames_without_row": part.extra_frames,
            **{f"unlabelled_{k}": v for k, v in part.unlabelled.items()},
        }
        for port, folder in find_port_dumps(run).items():
            sources[f"{run.name}:{port}"] = folder
    table = pd.concat(tables, ignore_index=True)
    all_frames = (
        np.concatenate(frames) if frames else np.zeros((0, N_SECTIONS, N_FEATURES), np.float32)
    )
    if len(table) == 0:
        raise ValueError(f"{runs[0].parent}: no frame of these recordings belongs to a trial")
    keys = np.stack([table["recording"].to_numpy(), table["source_trial"].to_numpy()], axis=1)
    table.insert(3, "trial", np.unique(keys, axis=0, return_inverse=True)[1].reshape(-1))
    table["trial"] = table["trial"].astype(np.int64)
    split = train_val_test_split(len(table), test_fraction, val_fraction,
                                 make_rngs(seed)["split"], stratify=table["label"].to_numpy(),
                                 groups=table["trial"].to_numpy())  # fmt: skip
    table["split"] = pd.array(split.tolist(), dtype="str")
    table = table[list(ecs_frame_columns())]
    trials = table.drop_duplicates("trial")
    card: dict[str, Any] = {
        "kind": ECS_KIND,
        "schema_version": ECS_SCHEMA_VERSION,
        "hand": "gtac",
        "samples": len(table),
        "frame_shape": [N_SECTIONS, N_FEATURES],
        "frame_shape_noswf": [N_SECTIONS, N_RAW],
        "frame_rate_hz": FRAME_RATE_HZ,
        "recordings": len(runs),
        "trials": int(len(trials)),
        "frames_per_class": {c: int((table["ecs_class"] == c).sum()) for c in ECS_CLASSES},
        "trials_per_class": {c: int((trials["ecs_class"] == c).sum()) for c in ECS_CLASSES},
        "frames_per_gesture": {str(k): int(v) for k, v in table.groupby("gesture").size().items()},
        "frames_per_recording": {k: v["frames"] for k, v in per_recording.items()},
        "per_recording": per_recording,
        "unlabelled": unlabelled,
        "rejected": rejected,
        "rejected_first": first,
        "thresholds": {
            "t1": float(t1),
            "t2": float(t2),
            "baseline_samples": BASELINE_SAMPLES,
            "moving_average": MOVING_AVERAGE,
            "event_threshold": EVENT_THRESHOLD,
            "sr_min": SR_MIN,
            "gap_guard": GAP_GUARD,
            "stamp_tolerance_s": STAMP_TOLERANCE,
        },  # fmt: skip
        "splits": {s: int((table["split"] == s).sum()) for s in SPLITS},
        "split": {
            "by": "trial",
            "stratify": "class",
            "seed": int(seed),
            "test_fraction": test_fraction,
            "val_fraction": val_fraction,
        },  # fmt: skip
        "runs": [str(r) for r in runs],
    }
    build = {
        "kind": ECS_KIND,
        "schema_version": ECS_SCHEMA_VERSION,
        "seed": int(seed),
        "thresholds": card["thresholds"],
        "sources": source_hashes(sources),
        "software": software_versions(),
    }
    written = write_dataset(out, table, card=card, build=build, card_markdown=format_ecs_card(card),
                            overwrite=overwrite, kind=ECS_KIND,
                            extra_files={FRAMES_FILE: _npy_bytes(all_frames)})  # fmt: skip
    return EcsBuildResult(written, read_dataset(written).card)


@dataclass
class EcsDataset:
    """An ECS dataset read back: `frames` (n, 15, 33) float32, `table` (the rows), `card`."""

    path: Path
    frames: np.ndarray
    table: pd.DataFrame
    card: dict

    @property
    def labels(self) -> np.ndarray:
        return self.table["label"].to_numpy(np.int64)

    @property
    def trials(self) -> np.ndarray:
        return self.table["trial"].to_numpy(np.int64)

    @property
    def recordings(self) -> np.ndarray:
        return self.table["recording"].to_numpy(np.int64)


def read_ecs_dataset(path: str | Path) -> EcsDataset:
    """Read an ECS dataset directory; DatasetError naming the file that is wrong."""
    from devrobot.io.dataset_files import DatasetError, read_dataset

    dataset = read_dataset(path)
    if dataset.kind != ECS_KIND:
        raise DatasetError(f"{path}: a {dataset.kind} dataset, expected an ECS one "
                           "(devrobot dataset build RUNS --kind ecs)")  # fmt: skip
    file = Path(path) / FRAMES_FILE
    try:
        frames = np.load(file, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise DatasetError(f"{file}: cannot read the frame arrays: {exc}") from None
    expected = (len(dataset.frame), N_SECTIONS, N_FEATURES)
    if frames.shape != expected:
        raise DatasetError(f"{file}: frames have shape {frames.shape}; expected {expected} "
                           "(one 15x33 frame per row of data.parquet)")  # fmt: skip
    return EcsDataset(Path(path), frames, dataset.frame, dataset.card)


def format_ecs_card(card: dict) -> str:
    """The ECS dataset's card as Markdown."""
    from devrobot.io.dataset_files import rejected_lines_section

    th = card["thresholds"]
    lines = [
        "# Dataset card: ECS frames (GTac hand, seed 003)",
        "",
        f"Schema version {card['schema_version']} (ecs). One row per 150 Hz frame inside a "
        "stimulus trial; `frames.npy` holds its 15 x 33 features (Algorithm 1 + sectionwise "
        "features; channels 0-18 are the frame without SWF).",
        "",
        "| quantity | value |",
        "| --- | --- |",
        f"| frames | {card['samples']:,} |",
        f"| trials | {card['trials']} |",
        f"| recordings | {card['recordings']} |",
        f"| train / val / test frames (by trial) | {card['splits']['train']:,} / "
        f"{card['splits']['val']:,} / {card['splits']['test']:,} |",
        f"| thresholds | T1 {th['t1']:g}, T2 {th['t2']:g} counts; baseline "
        f"{th['baseline_samples']} frames, moving average {th['moving_average']}, events "
        f"|d| > {th['event_threshold']:g} |",
        "",
        "## Per class",
        "",
        "| class | frames | trials |",
        "| --- | --- | --- |",
        *(f"| {c} | {card['frames_per_class'][c]:,} | {card['trials_per_class'][c]} |"
          for c in ECS_CLASSES),
        "",
        "## Per gesture",
        "",
        "| gesture | frames |",
        "| --- | --- |",
        *(f"| {g} | {n:,} |" for g, n in card["frames_per_gesture"].items()),
        "",
        "## Per recording",
        "",
        "| recording | frames kept | ground-truth rows | skin frames | baseline | outside a "
        "trial | after a gap | no skin frame |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
        *(f"| {name} | {r['frames']:,} | {r['rows']:,} | {r['skin_frames']:,} | "
          f"{r['unlabelled_baseline']} | {r['unlabelled_outside_trial']:,} | "
          f"{r['unlabelled_after_gap']} | {r['unlabelled_no_skin_frame']} |"
          for name, r in card["per_recording"].items()),
        "",
    ]  # fmt: skip
    lines += rejected_lines_section(card)
    return "\n".join(lines) + "\n"
