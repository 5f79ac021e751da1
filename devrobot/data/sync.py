"""Pairing the six dumped streams (2 arm states, 4 skin ports) into :class:`SyncedSamples` rows.

Pure, vectorized numpy on arrays; the only I/O is :func:`streams_from_dumps`, which reads a run's
yarpdatadumper folders into a :class:`Streams`. No pybullet.

Two methods:

- :func:`sync_thesis` -- the reference method of seed 001 §3.7 (SPEC 5), reproduced exactly:
  round stamps to milliseconds, average duplicates, merge on the rounded time, keep complete
  rows, fill rows with >= 3 of 6 streams from the neighbouring merged rows, drop the rest.
- :func:`sync_interpolate` -- the default: one row per skin sample instant, the arm states
  interpolated (or nearest) at that instant, the other skin parts taken from their bracketing
  samples and kept only where those samples agree on the chip pattern (see its docstring for
  why that, and not a plain zero-order hold, is the default).

On our recordings (every stream samples at physics steps with its own period and phase) no
merged row of the thesis method ever holds all 6 streams: it keeps about 0.7 rows per second,
all through the fill rule, against about 60 for the default method.

Both return ``time`` with the epoch included (the dump's own clock) and ``time_error`` in seconds.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from devrobot.data.samples import SyncedSamples
from devrobot.icub import (
    CHIP_SLOTS,
    PORT_SIZE,
    SKIN_PARTS,
    SLOTS_PER_CHIP,
    TAXEL_OFFSETS,
    part_kind,
)

__all__ = [
    "ARM_PARTS",
    "HOLD_MODES",
    "JOINT_MODES",
    "STREAM_PARTS",
    "MissingStreamsError",
    "Streams",
    "chip_activity",
    "streams_from_dumps",
    "sync_interpolate",
    "sync_thesis",
    "thesis_ms_keys",
]

ARM_PARTS: tuple[str, ...] = ("left_arm", "right_arm")
STREAM_PARTS: tuple[str, ...] = ARM_PARTS + SKIN_PARTS
"""The six streams the pipeline pairs, in the thesis' order: two arms, then the skin parts."""
ARM_WIDTH = 16
JOINT_MODES = ("interpolate", "nearest")
HOLD_MODES = ("bracket", "previous")


def _width(part: str) -> int:
    return ARM_WIDTH if part in ARM_PARTS else PORT_SIZE[part_kind(part)]


# --------------------------------------------------------------------------------------------
# Input
# --------------------------------------------------------------------------------------------


class MissingStreamsError(ValueError):
    """A recording lacks the dump of some of the six streams (`missing` parts; `ports`: the
    port names that were found)."""

    def __init__(self, missing: list[str], ports: list[str]) -> None:
        self.missing = list(missing)
        self.ports = list(ports)
        super().__init__(
            f"no dump found for {self.missing} among ports {self.ports}; pass mapping= "
            f"({{part: port}}) if the names differ"
        )


@dataclass
class Streams:
    """The six streams of one recording, as arrays.

    stamps: part -> (n,) seconds (the dump's clock, epoch included), non-decreasing;
    values: part -> (n, width): arms 16 motors in degrees, hands 192 and forearms 384 port values.
    stamp_kind: part -> which stamp the times are: "tx" (sender time = sensing time in our
        recordings), "rx" (receive time: sensing time + transport latency), "unknown" (a
        single stamp with no ``Stamp:`` line) or "given" (arrays built by hand).
    ports: part -> the port name it was read from (empty for hand-built streams).
    problems: part -> the reader's problem report for that port (rejected/flagged lines).
    notes: anything the constructor had to fix (e.g. rows re-sorted by stamp).

    Construction validates the parts, shapes and finiteness and sorts each stream by stamp
    (stably; counted in ``notes``) so the methods can binary-search.
    """

    stamps: dict[str, np.ndarray]
    values: dict[str, np.ndarray]
    stamp_kind: dict[str, str] = field(default_factory=dict)
    ports: dict[str, str] = field(default_factory=dict)
    problems: dict[str, Any] = field(default_factory=dict)
    notes: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        missing = [p for p in STREAM_PARTS if p not in self.stamps or p not in self.values]
        if missing:
            raise ValueError(f"streams missing for {missing}; need all of {STREAM_PARTS}")
        extra = sorted((set(self.stamps) | set(self.values)) - set(STREAM_PARTS))
        if extra:
            raise ValueError(f"unknown stream parts {extra}; expected {STREAM_PARTS}")
        stamps, values = {}, {}
        for part in STREAM_PARTS:
            t = np.asarray(self.stamps[part], dtype=np.float64)
            v = np.asarray(self.values[part])
            if v.dtype.kind not in "fiu":
                raise ValueError(f"{part}: values must be numeric, got dtype {v.dtype}")
            if t.ndim != 1:
                raise ValueError(f"{part}: stamps must be 1-D, got shape {t.shape}")
            width = _width(part)
            if v.ndim != 2 or v.shape != (t.shape[0], width):
                raise ValueError(f"{part}: values must be ({t.shape[0]}, {width}), got {v.shape}")
            if not np.isfinite(t).all():
                raise ValueError(f"{part}: stamps must be finite")
            if t.size > 1 and (np.diff(t) < 0).any():
                order = np.argsort(t, kind="stable")
                self.notes.setdefault("resorted", {})[part] = int(
                    np.count_nonzero(order != np.arange(t.size))
                )
                t, v = t[order], v[order]
            stamps[part], values[part] = t, v
            self.stamp_kind.setdefault(part, "given")
        self.stamps, self.values = stamps, values

    def __len__(self) -> int:
        return sum(int(t.size) for t in self.stamps.values())

    def shifted(self, offsets: Mapping[str, float]) -> Streams:
        """A copy with ``offsets[part]`` seconds added to that part's stamps (others unchanged).

        For latency correction by hand or to desynchronize a stream on purpose in tests.
        """
        unknown = sorted(set(offsets) - set(STREAM_PARTS))
        if unknown:
            raise ValueError(f"unknown stream parts {unknown}; expected {STREAM_PARTS}")
        stamps = {p: t + float(offsets.get(p, 0.0)) for p, t in self.stamps.items()}
        return replace(
            self, stamps=stamps, stamp_kind=dict(self.stamp_kind), notes=dict(self.notes)
        )


def streams_from_dumps(
    run_dir_or_mapping: str | os.PathLike[str] | Mapping[str, str | os.PathLike[str]],
    *,
    mapping: Mapping[str, str] | None = None,
    stamp: str | None = None,
    prefer: str = "tx",
) -> Streams:
    """Read the six streams of a recording from its yarpdatadumper folders.

    ``run_dir_or_mapping``: a run directory (searched with ``find_port_dumps``) or an already
    found ``{port name: dump folder}`` mapping. Ports are assigned to parts by
    :func:`devrobot.io.dump_parts.map_ports_to_parts` (by name; ``mapping`` ``{part: port}``
    overrides it; every port not used is reported in ``notes``).

    Stamps are the tx stamp when the dump has one (``Stamp: tx`` or ``tx+rx``), else its single
    stamp (``rx`` or of unknown kind); ``Streams.stamp_kind`` records which. ``stamp`` forces
    the reader's stamp mode for dumps whose ``info.log`` lacks a ``Stamp:`` line; ``prefer="rx"``
    takes the rx stamp of ``tx+rx`` dumps instead (to study rx-only synchronization). The reader's
    problem reports are kept in ``Streams.problems`` (nothing is dropped silently).
    """
    from devrobot.io.dump_parts import map_ports_to_parts
    from devrobot.io.dump_reader import find_port_dumps, read_port_dump

    if prefer not in ("tx", "rx"):
        raise ValueError(f"prefer must be 'tx' or 'rx', got {prefer!r}")
    found_notes: list[str] = []
    if isinstance(run_dir_or_mapping, (str, os.PathLike)):
        folders = find_port_dumps(run_dir_or_mapping, warnings_out=found_notes)
    else:
        folders = {str(k): Path(v) for k, v in run_dir_or_mapping.items()}
    by_part = map_ports_to_parts(folders, mapping, warnings_out=found_notes)
    port_of_folder = {Path(folder): port for port, folder in folders.items()}
    chosen = {
        part: (port_of_folder[Path(folder)], Path(folder))
        for part, folder in by_part.items()
        if part in STREAM_PARTS
    }
    ignored = sorted(set(folders) - {port for port, _ in chosen.values()})
    missing = [p for p in STREAM_PARTS if p not in chosen]
    if missing:
        raise MissingStreamsError(missing, sorted(folders))
    stamps, values, kinds, ports, problems = {}, {}, {}, {}, {}
    for part in STREAM_PARTS:
        port, folder = chosen[part]
        dump = read_port_dump(folder, stamp=stamp)
        data = dump.data
        if data.rx is not None and (prefer == "rx" or data.tx is None):
            kind, t = "rx", data.rx
        elif data.tx is not None:
            kind, t = "tx", data.tx
        else:
            kind, t = "unknown", data.stamp
        values_part = data.values
        if len(data) == 0:
            values_part = np.zeros((0, _width(part)))
        elif values_part.shape[1] != _width(part):
            raise ValueError(
                f"{data.source}: port {port!r} read as {part} carries {values_part.shape[1]} "
                f"values per message, expected {_width(part)}"
            )
        stamps[part], values[part], kinds[part] = t, values_part, kind
        ports[part], problems[part] = port, data.problems
        found_notes.extend(dump.warnings)
    notes: dict[str, Any] = {"ignored_ports": ignored}
    if found_notes:
        notes["reader_warnings"] = found_notes
    return Streams(stamps, values, kinds, ports, problems, notes)


# --------------------------------------------------------------------------------------------
# Skin helpers
# --------------------------------------------------------------------------------------------

_TAXEL_INDEX: dict[str, np.ndarray] = {
    kind: np.array(
        [[chip * SLOTS_PER_CHIP + o for o in TAXEL_OFFSETS] for chip in CHIP_SLOTS[kind]],
        dtype=np.intp,
    )
    for kind in CHIP_SLOTS
}


def chip_activity(part: str, values: np.ndarray, threshold: float = 0.0) -> np.ndarray:
    """(n, n_chips) bool: a chip is active when any of its taxels reads above ``threshold``.

    Chips in CHIP_SLOTS order (9 per hand, 23 per forearm), the order of the ground truth's
    ``chips_touched``. Our skin reads exactly 0 on inactive taxels (>= 1 on active ones), so the
    default threshold 0 recovers the noise-free activation; real skin needs a higher one.
    """
    values = np.asarray(values)
    index = _TAXEL_INDEX[part_kind(part)]
    return (values[:, index] > threshold).any(axis=2)


# --------------------------------------------------------------------------------------------
# Thesis method
# --------------------------------------------------------------------------------------------


def thesis_ms_keys(stamps: np.ndarray) -> np.ndarray:
    """Stamps (s) rounded to 3 decimals, as int64 milliseconds.

    Stamps are first taken at the dump's microsecond resolution (``%.6f``: exact for
    UNIX-sized times, whose float has ~0.1 us error), then rounded to the millisecond with
    ties to even (``round(1700000000.0125, 3)`` on the decimal text -> ``...0.012``). Integer
    keys make "the same rounded timestamp" an exact comparison across streams.
    """
    us = np.rint(np.asarray(stamps, dtype=np.float64) * 1e6).astype(np.int64)
    q, r = np.divmod(us, 1000)
    return q + ((r > 500) | ((r == 500) & (q % 2 == 1)))


@dataclass
class _Grouped:
    keys: np.ndarray  # (g,) unique rounded ms
    mean: np.ndarray  # (g, width) averaged values
    tmin: np.ndarray  # (g,) earliest original stamp in the group
    tmax: np.ndarray  # (g,) latest original stamp in the group
    n: int  # samples before grouping


def _group_by_ms(stamps: np.ndarray, values: np.ndarray) -> _Grouped:
    keys = thesis_ms_keys(stamps)
    n = keys.size
    if n == 0:
        empty = np.zeros(0)
        return _Grouped(keys, np.zeros((0, values.shape[1])), empty, empty, 0)
    order = np.argsort(keys, kind="stable")
    k, t, v = keys[order], stamps[order], values[order].astype(np.float64)
    starts = np.flatnonzero(np.r_[True, k[1:] != k[:-1]])
    counts = np.diff(np.r_[starts, n])
    if starts.size == n:  # no duplicates: nothing to average
        return _Grouped(k, v, t, t, n)
    mean = np.add.reduceat(v, starts, axis=0) / counts[:, None]
    return _Grouped(
        k[starts], mean, np.minimum.reduceat(t, starts), np.maximum.reduceat(t, starts), n
    )


def sync_thesis(streams: Streams) -> SyncedSamples:
    """Seed 001 §3.7, exactly (SPEC 5): the reference method.

    1. Round every stamp to 3 decimals (:func:`thesis_ms_keys`).
    2. Within one stream, average the rows that share a rounded stamp (value-wise mean).
    3. Merge the 6 streams on the rounded time: one merged row per distinct rounded stamp of
       any stream, in time order, holding the streams that have that stamp.
    4. Keep rows with all 6 streams.
    5. A row with 3, 4 or 5 streams: each missing stream is filled from the merged row directly
       above (earlier) if that row has the stream of its own, else from the row directly below
       (later); fills come only from a neighbour's own data, never from a neighbour's fill,
       and different missing streams may come from different neighbours. If any missing
       stream is in neither neighbour the row is dropped.
    6. Drop rows with fewer than 3 streams (their data can still fill a neighbour).

    ``time`` is the rounded stamp (s). ``time_error`` is max - min over the original
    (unrounded) stamps of every sample used in the row (averaged duplicates and fills
    included): how far apart in time the paired samples really are. ``info``: ``merged_rows``,
    ``complete`` (all 6), ``filled``, ``dropped`` (= ``dropped_few`` with < 3 streams +
    ``dropped_unfillable``), ``kept``, ``averaged`` (samples merged into a duplicate, per part)
    and ``fills`` (filled cells per part).
    """
    groups = {p: _group_by_ms(streams.stamps[p], streams.values[p]) for p in STREAM_PARTS}
    all_keys = np.unique(np.concatenate([g.keys for g in groups.values()]))
    n_rows = all_keys.size
    n_parts = len(STREAM_PARTS)
    own = np.full((n_rows, n_parts), -1, dtype=np.int64)  # group index of each stream's own data
    for j, part in enumerate(STREAM_PARTS):
        g = groups[part]
        own[np.searchsorted(all_keys, g.keys), j] = np.arange(g.keys.size)
    present = own >= 0
    count = present.sum(axis=1)
    complete = count == n_parts
    # Source group per cell: own data, else the row above's own data, else the row below's.
    above = np.full_like(own, -1)
    above[1:] = own[:-1]
    below = np.full_like(own, -1)
    below[:-1] = own[1:]
    source = np.where(present, own, np.where(above >= 0, above, below))
    candidate = (count >= 3) & ~complete
    fillable = (source >= 0).all(axis=1)
    filled = candidate & fillable
    keep = complete | filled
    src = source[keep]

    time_lo = np.full(src.shape[0], np.inf)
    time_hi = np.full(src.shape[0], -np.inf)
    out: dict[str, np.ndarray] = {}
    for j, part in enumerate(STREAM_PARTS):
        g = groups[part]
        idx = src[:, j]
        out[part] = g.mean[idx]
        np.minimum(time_lo, g.tmin[idx], out=time_lo)
        np.maximum(time_hi, g.tmax[idx], out=time_hi)
    fills = ~present & (source >= 0) & keep[:, None]
    info = {
        "merged_rows": int(n_rows),
        "complete": int(complete.sum()),
        "filled": int(filled.sum()),
        "dropped": int(n_rows - keep.sum()),
        "dropped_few": int((count < 3).sum()),
        "dropped_unfillable": int((candidate & ~fillable).sum()),
        "kept": int(keep.sum()),
        "averaged": {p: int(groups[p].n - groups[p].keys.size) for p in STREAM_PARTS},
        "fills": {p: int(fills[:, j].sum()) for j, p in enumerate(STREAM_PARTS)},
        "stamp_kind": dict(streams.stamp_kind),
    }
    return SyncedSamples(
        time=all_keys[keep] / 1000.0,
        joints=np.concatenate([out["left_arm"], out["right_arm"]], axis=1),
        skin={p: out[p] for p in SKIN_PARTS},
        time_error=time_hi - time_lo,
        method="thesis",
        info=info,
    )


# --------------------------------------------------------------------------------------------
# Default method
# --------------------------------------------------------------------------------------------


@dataclass
class _Bracket:
    """For each row time: the stream samples at or before (lo) and after (hi) it."""

    lo: np.ndarray  # clipped indices (valid only where has_lo / has_hi)
    hi: np.ndarray
    d_lo: np.ndarray  # row time - stamp[lo] (inf where there is none)
    d_hi: np.ndarray  # stamp[hi] - row time (inf where there is none)

    @property
    def exact(self) -> np.ndarray:
        return self.d_lo == 0.0


def _bracket(stamps: np.ndarray, times: np.ndarray) -> _Bracket:
    n = stamps.size
    hi = np.searchsorted(stamps, times, side="right")
    lo = hi - 1
    if n == 0:
        inf = np.full(times.shape, np.inf)
        zero = np.zeros(times.shape, dtype=np.intp)
        return _Bracket(zero, zero, inf, inf.copy())
    lo_c = np.clip(lo, 0, n - 1)
    hi_c = np.clip(hi, 0, n - 1)
    d_lo = np.where(lo >= 0, times - stamps[lo_c], np.inf)
    d_hi = np.where(hi < n, stamps[hi_c] - times, np.inf)
    return _Bracket(lo_c, hi_c, d_lo, d_hi)


def sync_interpolate(
    streams: Streams,
    *,
    latency: Mapping[str, float] | None = None,
    tolerance: float = 0.05,
    mode: str = "interpolate",
    hold: str = "bracket",
    threshold: float = 0.0,
) -> SyncedSamples:
    """The default method: one row per skin sample instant, arms interpolated to it.

    Rows: every distinct (latency-corrected) stamp of any of the four skin streams; ``time`` is
    that stamp, so the row describes the instant the defining skin part was sensed.

    Stamps: ``latency[part]`` seconds (default 0) is subtracted from each stream's stamps
    first, so that every stamp means "sensing time". Our recordings stamp tx = sensing time
    (latency 0); a dump stamped only with rx should pass each port's mean transport latency.

    Arms (``mode``): ``"interpolate"`` -- linear interpolation between the arm samples at or
    before and after the row time; the row needs both within ``tolerance`` (an exact sample
    at the row time needs nothing else). ``"nearest"`` -- the nearer arm sample, within
    ``tolerance``.

    Other skin parts (``hold``): the four skin streams are sampled independently (~20 Hz, phase
    drifting), so at a row defined by one part the others have no sample at that instant.

    - ``"previous"``: zero-order hold, the most recent sample at or before the row time
      (within ``tolerance``). Measured against the ground truth this mislabels ~0.5-1 % of
      the rows: a held part is on average 25 ms (up to 70 ms) old, and whenever a touch
      starts or ends on that part within that age the held value contradicts the row's joints.
    - ``"bracket"`` (default): take the samples before and after the row time; if their chip
      patterns (:func:`chip_activity` with ``threshold``) agree, the part's touch state is taken
      as constant in between and the nearer of the two samples is used (it must be within
      ``tolerance``); if they disagree, a touch started or ended on that part somewhere in
      the gap, the row's label for it is unknowable, and the row is dropped (counted in
      ``info["dropped_skin_transition"]``). This is the choice that makes the measured
      mislabel rate small (see ``devrobot.data.mislabel``): on 120 s / 60 s babbling
      recordings 0.04 % / 0.03 % of the rows against 0.5 % / 1.1 % for ``"previous"``, at the
      cost of 11-15 % of the candidate rows, all around chip changes (the skin chatters at
      the chip level many times a second during contact). Comparing only the parts' touched /
      untouched state instead of the chip pattern drops half as many rows but doubles to
      quadruples the mislabels. It uses the sample after the row, which is fine offline.

    ``time_error``: the largest distance from the row time to any sample used in it -- the
    bracketing arm samples (both, when interpolating; 0 for an exact arm sample) and the held
    skin samples (0 for the defining part). ``info`` counts ``candidate_rows``, ``kept``,
    ``dropped`` and, per cause (a row may have several), ``dropped_joints`` (an arm has no
    usable sample within ``tolerance``), ``dropped_skin_gap`` (a skin part has none within
    ``tolerance``) and ``dropped_skin_transition``; ``shared_instants`` counts rows where
    several skin parts were sensed at the same instant.
    """
    if mode not in JOINT_MODES:
        raise ValueError(f"mode must be one of {JOINT_MODES}, got {mode!r}")
    if hold not in HOLD_MODES:
        raise ValueError(f"hold must be one of {HOLD_MODES}, got {hold!r}")
    if not tolerance > 0:
        raise ValueError(f"tolerance must be > 0 s, got {tolerance}")
    latency = dict(latency or {})
    unknown = sorted(set(latency) - set(STREAM_PARTS))
    if unknown:
        raise ValueError(f"latency names unknown parts {unknown}; expected {STREAM_PARTS}")
    stamps = {p: streams.stamps[p] - float(latency.get(p, 0.0)) for p in STREAM_PARTS}

    skin_stamps = [stamps[p] for p in SKIN_PARTS]
    all_skin = np.concatenate(skin_stamps)
    row_t = np.unique(all_skin)
    n = row_t.size
    err = np.zeros(n)
    bad_joints = np.zeros(n, dtype=bool)
    bad_gap = np.zeros(n, dtype=bool)
    bad_transition = np.zeros(n, dtype=bool)

    # Arms: (lo, hi, weight of hi) per row.
    arm_plan = {}
    for part in ARM_PARTS:
        b = _bracket(stamps[part], row_t)
        exact = b.exact
        if mode == "interpolate":
            ok = exact | ((b.d_lo <= tolerance) & (b.d_hi <= tolerance))
            with np.errstate(invalid="ignore", divide="ignore"):
                w = np.where(exact | ~ok, 0.0, b.d_lo / (b.d_lo + b.d_hi))
            e = np.where(exact, 0.0, np.maximum(b.d_lo, b.d_hi))
            arm_plan[part] = (b.lo, b.hi, w)
        else:
            use_hi = b.d_hi < b.d_lo
            e = np.minimum(b.d_lo, b.d_hi)
            ok = e <= tolerance
            idx = np.where(use_hi, b.hi, b.lo)
            arm_plan[part] = (idx, idx, np.zeros(n))
        bad_joints |= ~ok
        np.maximum(err, np.where(ok, e, 0.0), out=err)

    # Skin: one sample index per row and part.
    skin_plan = {}
    for part in SKIN_PARTS:
        b = _bracket(stamps[part], row_t)
        exact = b.exact
        if hold == "previous":
            idx = b.lo
            e = np.where(exact, 0.0, b.d_lo)
            gap = e > tolerance
        else:
            values = streams.values[part]
            pattern = chip_activity(part, values, threshold)
            same_next = np.zeros(values.shape[0], dtype=bool)
            if values.shape[0] > 1:
                same_next[:-1] = (pattern[1:] == pattern[:-1]).all(axis=1)
            both = np.isfinite(b.d_lo) & np.isfinite(b.d_hi)
            use_hi = b.d_hi < b.d_lo
            idx = np.where(exact | ~use_hi, b.lo, b.hi)
            e = np.where(exact, 0.0, np.minimum(b.d_lo, b.d_hi))
            gap = ~exact & (~both | (e > tolerance))
            if values.shape[0]:
                bad_transition |= ~exact & both & ~same_next[b.lo]
        bad_gap |= gap
        np.maximum(err, np.where(gap, 0.0, e), out=err)
        skin_plan[part] = idx

    keep = ~(bad_joints | bad_gap | bad_transition)
    joints = []
    for part in ARM_PARTS:
        lo, hi, w = (a[keep] for a in arm_plan[part])
        v = streams.values[part]
        if v.shape[0] == 0:
            joints.append(np.zeros((0, ARM_WIDTH)))
            continue
        v_lo = v[lo].astype(np.float64)
        joints.append(v_lo + w[:, None] * (v[hi] - v_lo) if mode == "interpolate" else v_lo)
    skin = {}
    for part in SKIN_PARTS:
        v = streams.values[part]
        skin[part] = v[skin_plan[part][keep]] if v.shape[0] else np.zeros((0, v.shape[1]))
    n_defining = np.zeros(n, dtype=np.int64)
    for t in skin_stamps:
        n_defining[np.searchsorted(row_t, t)] += 1
    info = {
        "candidate_rows": int(n),
        "kept": int(keep.sum()),
        "dropped": int(n - keep.sum()),
        "dropped_joints": int(bad_joints.sum()),
        "dropped_skin_gap": int(bad_gap.sum()),
        "dropped_skin_transition": int(bad_transition.sum()),
        "shared_instants": int((n_defining > 1).sum()),
        "mode": mode,
        "hold": hold,
        "tolerance": float(tolerance),
        "latency": {p: float(latency.get(p, 0.0)) for p in STREAM_PARTS},
        "stamp_kind": dict(streams.stamp_kind),
    }
    return SyncedSamples(
        time=row_t[keep],
        joints=np.concatenate(joints, axis=1),
        skin=skin,
        time_error=err[keep],
        method=f"interpolate:{mode}:{hold}",
        info=info,
    )
