"""Dumps -> dataset: read the streams, synchronize (both methods), measure, preprocess, write.

`build_from_dumps` is what `devrobot dataset build` runs. It works on our own recordings (with
a ground-truth sidecar: the mislabel rates of both synchronization methods are measured and go
into the card, and each row's babbling move and settled flag come from it) and on dumps from
iCub_SIM or a real iCub (no sidecar: the rates are None and the moves are detected from the
joint trajectories, `devrobot.data.moves.detect_moves`).
`build_grasp_from_dumps` is `devrobot dataset build --kind grasp`: the recordings of grasp
sessions (`devrobot.grasp_session`), one row per control step of their sidecars
(`devrobot.data.grasp_dataset`).
`export_thesis_json` writes a dataset in the layout of the thesis' JSON dump. No pybullet here.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from devrobot.config import to_dict
from devrobot.data.dataset import build_dataset, software_versions
from devrobot.data.grasp_dataset import (
    GRASP_STREAMS,
    GraspDatasetConfig,
    PortStream,
    assign_splits,
    format_grasp_card,
    make_grasp_card,
    session_rows,
)
from devrobot.data.mislabel import measure_against_groundtruth
from devrobot.data.moves import MoveLabels, moves_from_groundtruth
from devrobot.data.preprocess import PreprocessConfig
from devrobot.data.sync import Streams, streams_from_dumps, sync_interpolate, sync_thesis
from devrobot.icub import ARM_MOTORS, SKIN_PARTS
from devrobot.io.atomic import atomic_write_text
from devrobot.io.dataset_files import (
    GRASP_SCHEMA_VERSION,
    read_dataset,
    source_hashes,
    write_dataset,
)
from devrobot.io.dump_problems import DumpFormatError, ProblemReport
from devrobot.io.dump_reader import find_port_dumps, read_port_dump
from devrobot.io.groundtruth import GRASP_KIND, GROUNDTRUTH_DIR, read_groundtruth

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


# --- grasp recordings ---------------------------------------------------------------------------
@dataclass
class GraspBuildResult:
    """What a grasp build wrote."""

    path: Path
    card: dict

    def line(self) -> str:
        c = self.card
        splits, sync = c["splits"], c["sync"]
        rejected = sum(sum(k.values()) for k in c["rejected"].values())
        return (
            f"grasp dataset: {c['samples']:,} control steps from {c['sessions']} session(s) "
            f"({c['object_present_samples']:,} with an object, {c['contact_samples']:,} "
            f"touching), train/val/test {splits['train']:,}/{splits['val']:,}/"
            f"{splits['test']:,} by {c['split']['by']}, "
            f"{sync['dropped_no_sample'] + sync['dropped_stale']} control steps dropped, "
            f"{rejected} rejected dump lines -> {self.path}"
        )


def _is_grasp_run(folder: Path) -> bool:
    try:
        meta = json.loads((folder / GROUNDTRUTH_DIR / "meta.json").read_text())
    except (OSError, ValueError):
        return False
    return isinstance(meta, dict) and meta.get("kind") == GRASP_KIND


def find_grasp_runs(path: str | Path) -> list[Path]:
    """`path` itself if it is a grasp recording (a grasp sidecar in groundtruth/), else its
    sub-folders that are (sorted by name); FileNotFoundError naming `path` if there is none."""
    path = Path(path)
    if _is_grasp_run(path):
        return [path]
    runs = (
        sorted(p for p in path.iterdir() if p.is_dir() and _is_grasp_run(p))
        if path.is_dir()
        else []
    )
    if not runs:
        raise FileNotFoundError(
            f"{path}: no grasp recording here (a folder with a grasp ground-truth sidecar in "
            f"{GROUNDTRUTH_DIR}/, as a grasp session writes, or a folder of such folders)"
        )
    return runs


def _port_stream(folder: Path, port: str, strict: bool) -> tuple[PortStream, ProblemReport]:
    data = read_port_dump(folder, strict=strict).data
    if data.tx is not None:
        kind, stamps = "tx", data.tx
    elif data.rx is not None:
        kind, stamps = "rx", data.rx
    else:
        kind, stamps = "unknown", data.stamp
    values = np.ascontiguousarray(data.values) if len(data) else np.zeros((0, data.width))
    return PortStream(port, np.asarray(stamps, dtype=np.float64), values, kind), data.problems


def build_grasp_from_dumps(
    path: str | Path,
    out: str | Path,
    *,
    config: GraspDatasetConfig | None = None,
    strict: bool = False,
    overwrite: bool = False,
) -> GraspBuildResult:
    """Build a grasp dataset at `out` from one grasp recording or a folder of them (each a
    session: its rows share a `session` number, in folder-name order, and its folder name
    as `session_id`). `strict`: any bad dump line is a DumpFormatError naming file and line;
    otherwise each is counted in the card (with the first line of each kind)."""
    config = config or GraspDatasetConfig()
    frames, syncs, sources = [], [], {}
    rejected: dict[str, dict[str, int]] = {}
    rejected_first: dict[str, dict[str, tuple[int, str]]] = {}
    hand = None
    for session, run in enumerate(find_grasp_runs(path)):
        try:
            saved = json.loads((run / "config.json").read_text())
            epoch, seed = float(saved["config"]["ports"]["epoch_offset"]), int(saved["seed"])
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise FileNotFoundError(f"{run / 'config.json'}: the session's config is needed "
                                    f"(epoch offset, seed): {exc}") from None  # fmt: skip
        groundtruth = read_groundtruth(run)
        meta = groundtruth["meta"]
        hand = hand or meta["hand"]
        folders = find_port_dumps(run)
        streams = {}
        for name in GRASP_STREAMS:
            port = meta["ports"][name]
            if port not in folders:
                raise FileNotFoundError(f"{run}: no dump of port {port} ({name}); found "
                                        f"{sorted(folders)}")  # fmt: skip
            streams[name], report = _port_stream(folders[port], port, strict)
            counts = {kind: int(n) for kind, n in report.counts.items() if n}
            rejected[str(report.source)] = counts
            rejected_first[str(report.source)] = {
                kind: (report.first_line[kind], report.first_message[kind]) for kind in counts
            }
            sources[f"{run.name}:{port}"] = folders[port]
        rows = session_rows(groundtruth, streams, epoch_offset=epoch, session=session,
                            session_id=run.name, seed=seed, config=config)  # fmt: skip
        if frames and list(rows.frame.columns) != list(frames[0].columns):
            extra = sorted(set(rows.frame.columns) ^ set(frames[0].columns))
            raise ValueError(
                f"{run}: its rows have other columns than the first session's ({extra}); "
                "build sessions of one driver and hand together"
            )
        frames.append(rows.frame)
        syncs.append(rows.sync)
    frame = pd.concat(frames, ignore_index=True)
    if len(frame) == 0:
        raise ValueError(f"{path}: no control step has a message from every port")
    frame, split_info = assign_splits(frame, config)
    card = make_grasp_card(frame, config=config, split_info=split_info, sync=syncs,
                           rejected=rejected, rejected_first=rejected_first, hand=hand)  # fmt: skip
    build = {
        "kind": GRASP_KIND,
        "schema_version": GRASP_SCHEMA_VERSION,
        "config": to_dict(config),
        "seed": config.seed,
        "sources": source_hashes(sources),
        "sync": {"method": card["sync"]["method"], "sessions": syncs},
        "software": software_versions(),
    }
    written = write_dataset(out, frame, card=card, build=build,
                            card_markdown=format_grasp_card(card), overwrite=overwrite,
                            kind="grasp")  # fmt: skip
    return GraspBuildResult(written, read_dataset(written).card)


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
