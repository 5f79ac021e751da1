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
from devrobot.data.samples import SyncedSamples
from devrobot.data.sync import Streams, streams_from_dumps, sync_interpolate, sync_thesis
from devrobot.icub import ARM_MOTORS, SKIN_PARTS
from devrobot.io.atomic import atomic_write_text
from devrobot.io.dataset_files import (
    GRASP_SCHEMA_VERSION,
    TOUCHED_COLUMNS,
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


@dataclass
class _Session:
    """One run folder read and synchronized: the chosen method's rows and what was measured."""

    samples: SyncedSamples
    reports: dict[str, dict]
    moves: MoveLabels | None
    rejected: dict[str, dict[str, int]]
    sources: dict[str, Path]
    sync_report: dict[str, Any]


def _read_session(run_dir: Path, method: str, mapping, strict: bool) -> _Session:
    """Read the dumps of one run folder, synchronize them (both methods: the other one's
    mislabel rate goes into the card), measure against the sidecar if there is one."""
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
    return _Session(chosen, reports, moves, rejected, sources, sync_report)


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
    """Build a dataset directory `out` from the yarpdatadumper folders under `run_dir`, or,
    when `run_dir` holds session folders instead (`devrobot babble --sessions N`), from all
    of them (`build_from_sessions`)."""
    if method not in SYNC_METHODS:
        raise ValueError(f"sync method must be one of {SYNC_METHODS}, got {method!r}")
    run_dir = Path(run_dir)
    if session_folders(run_dir):
        return build_from_sessions(run_dir, out, method=method, preprocess=preprocess,
                                   mapping=mapping, strict=strict, overwrite=overwrite)  # fmt: skip
    session = _read_session(run_dir, method, mapping, strict)
    path = build_dataset(
        session.samples,
        out=Path(out),
        config=preprocess or PreprocessConfig(),
        sync_report=session.sync_report,
        rejected=session.rejected,
        sources=session.sources,
        moves=session.moves,
        overwrite=overwrite,
    )
    card = read_dataset(path).card
    return BuildResult(path, card, session.reports)


# --- many sessions (issue 13): `devrobot babble --sessions N` run folders --------------------
def _is_dump_folder(folder: Path) -> bool:
    return (folder / "data.log").is_file() or (folder / "info.log").is_file()


def session_folders(path: str | Path) -> list[Path]:
    """The session folders of a many-session run (`devrobot babble --sessions N`): the
    sub-folders of `path` with dumps inside, sorted by name; [] when `path` is itself a run
    folder (one of its sub-folders is a dump folder) or has none."""
    path = Path(path)
    if not path.is_dir():
        return []
    children = sorted(p for p in path.iterdir() if p.is_dir() and not p.name.startswith("."))
    if any(_is_dump_folder(child) for child in children):
        return []
    return [child for child in children
            if any(_is_dump_folder(d) for d in child.iterdir() if d.is_dir())]  # fmt: skip


def _compact_skin(values: np.ndarray) -> np.ndarray:
    """Port values as uint8 when that is lossless (they are 0..255 integers): 1/8 the memory."""
    small = values.astype(np.uint8)
    return small if np.array_equal(small, values) else values


def build_from_sessions(
    run_dir: str | Path,
    out: str | Path,
    *,
    method: str = "interpolate",
    preprocess: PreprocessConfig | None = None,
    mapping: Mapping[str, str] | None = None,
    strict: bool = False,
    overwrite: bool = False,
) -> BuildResult:
    """One dataset from every session folder under `run_dir` (`session_folders`), streaming:
    each session is read, synchronized, measured against its sidecar and reduced to the rows
    the preprocessing keeps (step 1 of `devrobot.data.dataset`: one settled row per move, or
    every row) before the next is read, so memory holds one session's dumps plus the kept
    rows. The kept rows are then preprocessed together (duplicates, near-copies and the
    train/val/test split across sessions; a row's `session` column is its session's index).
    The card counts per session (`sessions`: rows, moves, touch rows, split sizes, mislabel
    rate, rejected lines) and its `moves` counts are summed over the sessions; the mislabel
    rates are the sessions' weighted by their measured rows."""
    from devrobot.data.dataset import _select_rows
    from devrobot.data.moves import detect_moves

    config = preprocess or PreprocessConfig()
    folders = session_folders(run_dir)
    if not folders:
        raise FileNotFoundError(f"{run_dir}: no session folder (a sub-folder with dumps) inside")
    kept: list[SyncedSamples] = []
    labels: list[MoveLabels] = []
    sessions: list[dict[str, Any]] = []
    rejected: dict[str, dict[str, int]] = {}
    sources: dict[str, Path] = {}
    reports: dict[str, dict] = {}
    measured: dict[str, list[tuple[float, int]]] = {"interpolate": [], "thesis": []}
    move_totals: dict[str, int] = {}
    sources_of_moves = set()
    for k, folder in enumerate(folders):
        one = _read_session(folder, method, mapping, strict)
        samples = one.samples
        if len(samples) == 0:
            raise ValueError(f"{folder}: no synchronized row (the session recorded nothing)")
        moves = one.moves or detect_moves(
            samples.time, samples.joints, settle_velocity=config.settle_velocity,
            settle_hold=config.settle_hold, min_step=config.move_min_step,
        )  # fmt: skip
        moves = MoveLabels(moves.move, moves.settled, moves.source,
                           np.full(len(moves), k, dtype=np.int64))  # fmt: skip
        sources_of_moves.add(moves.source)
        rows, info = _select_rows(samples, moves, config)
        for key, value in info.items():
            if key != "source":
                move_totals[key] = move_totals.get(key, 0) + int(value)
        kept.append(SyncedSamples(
            time=samples.time[rows], joints=samples.joints[rows],
            skin={p: _compact_skin(samples.skin[p][rows]) for p in SKIN_PARTS},
            time_error=samples.time_error[rows], method=samples.method,
            info={"session": folder.name, **samples.info},
        ))  # fmt: skip
        labels.append(moves.take(rows))
        for name, report in one.reports.items():
            reports[f"{folder.name}:{name}"] = report
            if report.get("mislabel_rate") is not None and np.isfinite(report["mislabel_rate"]):
                measured[name].append((float(report["mislabel_rate"]), int(report["n_samples"])))
        rejected.update(one.rejected)
        sources.update({f"{folder.name}:{port}": path for port, path in one.sources.items()})
        sessions.append({
            "id": folder.name, "index": k, "seed": _session_seed(folder),
            "synced_rows": int(len(samples)), "kept_rows": int(len(rows)),
            "moves": int(info["moves"]), "mislabel_rate": one.sync_report["mislabel_rate"],
            "rejected_lines": int(sum(sum(c.values()) for c in one.rejected.values())),
        })  # fmt: skip
        del one, samples, moves
    if len(sources_of_moves) > 1:
        raise ValueError(
            f"{run_dir}: the sessions' move labels come from "
            f"{sorted(sources_of_moves)}; build sessions of one kind together"
        )
    merged = SyncedSamples(
        time=np.concatenate([s.time for s in kept]),
        joints=np.concatenate([s.joints for s in kept]),
        skin={p: np.concatenate([s.skin[p] for s in kept]) for p in SKIN_PARTS},
        time_error=np.concatenate([s.time_error for s in kept]),
        method=kept[0].method,
        info={"sessions": [s.info for s in kept]},
    )
    merged_moves = MoveLabels(
        np.concatenate([m.move for m in labels]), np.concatenate([m.settled for m in labels]),
        labels[0].source, np.concatenate([m.session for m in labels]),
    )  # fmt: skip
    del kept, labels

    def weighted(name: str) -> float | None:
        pairs = measured[name]
        total = sum(n for _, n in pairs)
        return sum(r * n for r, n in pairs) / total if pairs and total else None

    sync_report = {"method": merged.method, "mislabel_rate": weighted(method),
                   "mislabel_rate_thesis": weighted("thesis")}  # fmt: skip

    def card_extra(table) -> dict[str, Any]:
        frame = table.frame
        touch = frame[list(TOUCHED_COLUMNS)].any(axis=1)
        for entry in sessions:
            mine = frame["session"].to_numpy() == entry["index"]
            entry["samples"] = int(mine.sum())
            entry["touch_samples"] = int((touch.to_numpy() & mine).sum())
            entry["splits"] = {name: int(((frame["split"] == name).to_numpy() & mine).sum())
                               for name in ("train", "val", "test")}  # fmt: skip
        moves_card = {"source": table.moves["source"], **move_totals}
        return {"sessions": sessions, "moves": moves_card}

    path = build_dataset(
        merged, out=Path(out), config=config, sync_report=sync_report, rejected=rejected,
        sources=sources, moves=merged_moves, overwrite=overwrite, card_extra=card_extra,
    )  # fmt: skip
    return BuildResult(path, read_dataset(path).card, reports)


def _session_seed(folder: Path) -> int | None:
    try:
        saved = json.loads((folder / "config.json").read_text())
        return int(saved.get("seed", saved["config"]["seed"]))
    except (OSError, ValueError, KeyError, TypeError):
        return None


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


# --- ECS recordings (issue 11, Hands part 2) ----------------------------------------------------
def build_ecs_from_dumps(path: str | Path, out: str | Path, **options: Any):
    """`devrobot dataset build --kind ecs`: the ECS dataset of GTac stimulus recordings (one
    recording or a folder of them); see `devrobot.data.ecs_dataset.build_ecs_dataset`."""
    from devrobot.data.ecs_dataset import build_ecs_dataset

    return build_ecs_dataset(path, out, **options)
