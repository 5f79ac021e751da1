"""Dumps -> dataset: read the streams, synchronize (both methods), measure, preprocess, write.

`build_from_dumps` is what `devrobot dataset build` runs. It works on our own recordings (with
a ground-truth sidecar: the mislabel rates of both synchronization methods are measured and go
into the card, and each row's babbling move and settled flag come from it) and on dumps from
iCub_SIM or a real iCub (no sidecar: the rates are None and the moves are detected from the
joint trajectories, `devrobot.data.moves.detect_moves`).
`export_thesis_json` writes a dataset in the layout of the thesis' JSON dump. No pybullet here.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from devrobot.data.dataset import build_dataset
from devrobot.data.mislabel import measure_against_groundtruth
from devrobot.data.moves import MoveLabels, moves_from_groundtruth
from devrobot.data.preprocess import PreprocessConfig
from devrobot.data.sync import Streams, streams_from_dumps, sync_interpolate, sync_thesis
from devrobot.icub import ARM_MOTORS, SKIN_PARTS
from devrobot.io.atomic import atomic_write_text
from devrobot.io.dataset_files import read_dataset
from devrobot.io.dump_problems import DumpFormatError
from devrobot.io.dump_reader import find_port_dumps
from devrobot.io.groundtruth import GROUNDTRUTH_DIR, read_groundtruth

SYNC_METHODS = ("interpolate", "thesis")


@dataclass
class BuildResult:
    """What a build wrote and measured."""

    path: Path
    card: dict
    sync_reports: dict[str, dict]  # method -> measurement against the sidecar (or {})

    def line(self) -> str:
        card = self.card
        sync = card.get("sync", {})
        rate = sync.get("mislabel_rate")
        thesis = sync.get("mislabel_rate_thesis")
        rates = (
            f"mislabel {rate:.3%} ({sync.get('method')}), thesis method {thesis:.3%}"
            if rate is not None and thesis is not None
            else "no ground truth: mislabel rates not measured"
        )
        splits = card["splits"]
        leak = card["split"]["leak"]
        near = leak["median_nn_distance"]
        return (
            f"dataset: {card['samples']:,} samples ({card['touch_samples']:,} touch; rows "
            f"{card['rows']}, moves {card['moves']['source']}), train/val/test "
            f"{splits['train']:,}/{splits['val']:,}/{splits['test']:,} by move (test rows' "
            f"median nn distance {'n/a' if near is None else f'{near:.4f}'}), "
            f"unique {card['unique_fraction'] or 0:.1%}, {rates}, "
            f"{sum(sum(k.values()) for k in card['rejected'].values())} rejected lines "
            f"-> {self.path}"
        )


def _rejected(streams: Streams) -> dict[str, dict[str, int]]:
    """Per source file: counts of every problem kind the reader saw (non-zero only)."""
    out: dict[str, dict[str, int]] = {}
    for report in streams.problems.values():
        counts = {kind: int(n) for kind, n in report.counts.items() if n}
        out[str(report.source)] = counts
    return out


def _epoch_offset(run_dir: Path) -> float | None:
    try:
        saved = json.loads((run_dir / "config.json").read_text())
        return float(saved["config"]["ports"]["epoch_offset"])
    except (FileNotFoundError, KeyError, ValueError, TypeError):
        return None


def build_from_dumps(
    run_dir: str | Path,
    out: str | Path,
    *,
    method: str = "interpolate",
    preprocess: PreprocessConfig | None = None,
    mapping: Mapping[str, str] | None = None,
    strict: bool = False,
    overwrite: bool = False,
) -> BuildResult:
    """Build a dataset directory `out` from the yarpdatadumper folders under `run_dir`."""
    if method not in SYNC_METHODS:
        raise ValueError(f"sync method must be one of {SYNC_METHODS}, got {method!r}")
    run_dir = Path(run_dir)
    streams = streams_from_dumps(run_dir, mapping=mapping)
    rejected = _rejected(streams)
    if strict:
        for report in streams.problems.values():
            if report.total_rejected or report.total_flagged:
                first = report.first_problem()
                raise DumpFormatError(
                    f"{report.source}:{first[1]}: {first[2]} (--strict: {report.summary()})"
                )
    synced = {"interpolate": sync_interpolate(streams), "thesis": sync_thesis(streams)}
    reports: dict[str, dict] = {}
    epoch = _epoch_offset(run_dir)
    chosen = synced[method]
    moves: MoveLabels | None = None  # None: detected from the joints by the preprocessing
    if (run_dir / GROUNDTRUTH_DIR).is_dir() and epoch is not None:
        groundtruth = read_groundtruth(run_dir)
        for name, samples in synced.items():
            reports[name] = measure_against_groundtruth(samples, groundtruth, epoch_offset=epoch)
        if "move" in groundtruth and "settled" in groundtruth:
            moves = moves_from_groundtruth(chosen.time, groundtruth, epoch_offset=epoch)

    def rate(name: str) -> float | None:
        value = reports.get(name, {}).get("mislabel_rate")
        return None if value is None or not np.isfinite(value) else float(value)

    sync_report = {
        "method": chosen.method,
        "mislabel_rate": rate(method),
        "mislabel_rate_thesis": rate("thesis"),
    }
    folders = find_port_dumps(run_dir)
    sources = {port: folders[port] for port in streams.ports.values()}
    path = build_dataset(
        chosen,
        out=Path(out),
        config=preprocess or PreprocessConfig(),
        sync_report=sync_report,
        rejected=rejected,
        sources=sources,
        moves=moves,
        overwrite=overwrite,
    )
    card = read_dataset(path).card
    return BuildResult(path, card, reports)


def export_thesis_json(dataset_dir: str | Path, out_file: str | Path) -> Path:
    """Write the dataset in the thesis' JSON layout (seed 001 §3.2).

    The thesis' figure of the layout is not in the extracted text; what the text says is that
    each record pairs both arms' 16 joint angles (degrees) with the skin vectors of the four
    parts. Records here: `{"left-arm": [16], "right-arm": [16], "left-hand": [9],
    "left-forearm": [23], "right-hand": [9], "right-forearm": [23], "touch": 0|1,
    "split": "train"|"val"|"test", "mirrored": bool}` with the 32 compressed binary chip values the
    thesis trained on, in a top-level `{"joint_order": [...], "samples": [...]}`.
    """
    dataset = read_dataset(dataset_dir)
    joints = dataset.joints
    chips = {part: dataset.chips(part) for part in SKIN_PARTS}
    frame = dataset.frame
    records: list[dict[str, Any]] = []
    for i in range(len(frame)):
        record: dict[str, Any] = {
            "left-arm": joints[i, :16].tolist(),
            "right-arm": joints[i, 16:].tolist(),
        }
        touch = 0
        for part in SKIN_PARTS:
            values = chips[part][i].tolist()
            record[part.replace("_", "-")] = values
            touch |= int(any(values))
        record["touch"] = touch
        record["split"] = str(frame["split"].iat[i])
        record["mirrored"] = bool(frame["mirrored"].iat[i])
        records.append(record)
    payload = {"joint_order": list(ARM_MOTORS), "samples": records}
    return atomic_write_text(out_file, json.dumps(payload) + "\n")
