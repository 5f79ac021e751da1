"""How many synchronized samples carry the wrong touch label, measured against the ground truth.

A row of :class:`~devrobot.data.samples.SyncedSamples` says "at these joint angles the skin felt
this". The ground-truth sidecar (``devrobot.io.groundtruth``) has, per control step, the exact
motor angles and the noise-free chip activation. The row's *true* label is the ground truth's
chip activation at the row's joint angles; no physics is needed to find it, because the row's
joints came from the recording:

1. Candidate steps: the control steps within ``window`` seconds of the row time minus the
   epoch (the dump clock is sim time + ``epoch_offset``), so a desynchronized row is still
   matched to its joints' true time as long as the error is under ``window``.
2. Among them, the steps whose 32 arm joints (``motors_deg[:, 3:35]``) are within
   ``match_tolerance`` degrees (max abs) of the row's joints hold "those joint angles"; of these
   the one nearest in time to the row is taken (a still or slowly moving arm has several; the
   contact state can change while the joints stay put -- the arm pushing, contact chatter --
   and the row claims to describe its ``time``). The row is then ``matched``.
3. If no step is that close the row is ``unmatched``: its joints were sensed between two control
   steps (streams sample at physics steps, 3 per control step) or interpolated between two
   samples, so no ground-truth step holds exactly them. It is labelled with the step nearest
   in joint space (exact ties to the nearest in time), and counted; when that step and its
   neighbour on the side nearer in joint space disagree on any chip it is also ``ambiguous``
   (a touch started or ended right there: the true label is either step's; such rows bound
   the measurement's own resolution).

Resolution. The ground truth exists only at control steps (80 Hz) while the streams sample at
physics steps (240 Hz), so two thirds of the skin samples are sensed between two ground-truth
steps. Contacts can chatter at the physics rate -- in phase with the control loop, a hand can
touch at the in-between physics steps and not at the control steps for seconds -- and such a
sample is then "mislabelled" against the ground truth although the skin told the truth at its
instant, in the rows it defines and in those that hold it. This floor dominates the per-part
rates (up to a few % for a chattering hand); the touch/no-touch rate over all parts is barely
affected, since another part is usually touching at the same time.

A row pairing skin sensed at time A with joints sensed at time B is exactly a mislabel: its skin
chips are compared with the ground-truth chips at B's joints. Reported: the touch/no-touch
mislabel rate (any chip of any part), the same per part, a row-level chip mislabel rate (any
chip differs) and the cell-level chip disagreement rate, plus the rows' time errors.

Vectorized over rows: the search loops over the (<= window / control dt) steps of the window,
each a pass over all rows.
No pybullet.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from devrobot.data.samples import SyncedSamples
from devrobot.data.sync import chip_activity
from devrobot.icub import CHIP_SLOTS, SKIN_PARTS, part_kind

__all__ = ["label_rows", "measure_against_groundtruth", "skin_chips"]

_N_CHIPS = [len(CHIP_SLOTS[part_kind(p)]) for p in SKIN_PARTS]
_CHIP_EDGES = np.cumsum([0] + _N_CHIPS)
_TIE_DEG = 1e-6
_GRID_S = 1.5e-6  # a row time this close to a step's time is that step (dumps keep 1 us)


def skin_chips(samples: SyncedSamples, threshold: float = 0.0) -> np.ndarray:
    """(n, 64) bool chip activity of the rows' skin vectors, parts in SKIN_PARTS order."""
    return np.concatenate(
        [chip_activity(p, samples.skin[p], threshold) for p in SKIN_PARTS], axis=1
    )


def _check_groundtruth(groundtruth: Mapping) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    for key in ("time", "motors_deg", "chips_touched"):
        if key not in groundtruth:
            raise ValueError(f"ground truth has no {key!r} array")
    meta = groundtruth.get("meta") or {}
    parts = meta.get("skin_parts")
    if parts is not None and tuple(parts) != SKIN_PARTS:
        raise ValueError(f"ground-truth skin parts {parts} differ from {SKIN_PARTS}")
    time = np.asarray(groundtruth["time"], dtype=np.float64)
    motors = np.asarray(groundtruth["motors_deg"], dtype=np.float64)
    chips = np.asarray(groundtruth["chips_touched"], dtype=bool)
    if motors.shape != (time.size, 35) or chips.shape != (time.size, int(_CHIP_EDGES[-1])):
        raise ValueError(
            f"ground truth shapes: time {time.shape}, motors_deg {motors.shape} (want (n, 35)), "
            f"chips_touched {chips.shape} (want (n, {_CHIP_EDGES[-1]}))"
        )
    if time.size == 0:
        raise ValueError("ground truth is empty")
    if time.size > 1 and (np.diff(time) < 0).any():
        order = np.argsort(time, kind="stable")
        time, motors, chips = time[order], motors[order], chips[order]
    return time, motors[:, 3:35], chips


def _nearest_steps(
    gt_time: np.ndarray,
    gt_joints: np.ndarray,
    row_t: np.ndarray,
    joints: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    *,
    match_tolerance: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Per row, the step in ``[lo, hi)`` that holds the row's joints (see the module docstring).

    Among the steps within ``match_tolerance`` deg (max abs) of the row's joints, the one
    nearest in time to the row; if there is none, the nearest in joint space (exact ties to
    the nearest in time). Loops over the window offsets (at most a window's worth of steps),
    each a vectorized pass over all rows; the search runs in float32, the returned distance is
    recomputed in float64.
    """
    n = row_t.size
    n_gt = gt_time.size
    gj = gt_joints.astype(np.float32)
    rj = joints.astype(np.float32)
    best_d = np.full(n, np.inf, dtype=np.float32)  # nearest in joint space
    best_d_dt = np.full(n, np.inf)
    best_d_step = np.zeros(n, dtype=np.int64)
    tol_dt = np.full(n, np.inf)  # nearest in time among those within tolerance
    tol_step = np.full(n, -1, dtype=np.int64)
    tol32 = np.float32(match_tolerance)
    width = hi - lo
    for k in range(int(width.max()) if n else 0):
        live = np.flatnonzero(width > k)
        idx = lo[live] + k
        d = np.abs(gj[idx] - rj[live]).max(axis=1)
        dt = np.abs(gt_time[idx] - row_t[live])
        bd = best_d[live]
        better = (d < bd - _TIE_DEG) | ((d <= bd + _TIE_DEG) & (dt < best_d_dt[live]))
        upd = live[better]
        best_d[upd] = np.minimum(d[better], bd[better])
        best_d_dt[upd] = dt[better]
        best_d_step[upd] = idx[better]
        close = (d <= tol32) & (dt < tol_dt[live])
        upd = live[close]
        tol_dt[upd] = dt[close]
        tol_step[upd] = idx[close]
    step = np.where(tol_step >= 0, tol_step, best_d_step)
    step = np.clip(step, 0, max(n_gt - 1, 0))
    dist = np.abs(gt_joints[step] - joints).max(axis=1) if n else np.zeros(0)
    return step, dist


def label_rows(
    samples: SyncedSamples,
    groundtruth: Mapping,
    *,
    epoch_offset: float,
    window: float = 1.0,
    match_tolerance: float = 0.05,
    threshold: float = 0.0,
) -> dict[str, np.ndarray]:
    """Per-row labels: the row's skin chips against the ground truth at the row's joints.

    Returns arrays over rows: ``step`` (index into the ground-truth arrays), ``joint_distance``
    (deg, max abs), ``matched``, ``ambiguous``, ``skin_chips`` and ``true_chips`` ((n, 64)),
    ``touch_mislabeled`` (any-chip touch state differs), ``part_mislabeled`` ((n, 4), per part
    in SKIN_PARTS order), ``chip_mislabeled`` (any chip differs). See the module docstring.
    """
    gt_time, gt_joints, gt_chips = _check_groundtruth(groundtruth)
    n = len(samples)
    row_t = np.asarray(samples.time, dtype=np.float64) - float(epoch_offset)
    joints = np.asarray(samples.joints, dtype=np.float64)
    n_gt = gt_time.size
    lo = np.searchsorted(gt_time, row_t - window, side="left")
    hi = np.searchsorted(gt_time, row_t + window, side="right")
    # A row with no step in its window (time far off) is searched around its nearest step.
    empty = hi <= lo
    if empty.any():
        near = np.clip(np.searchsorted(gt_time, row_t[empty]), 0, n_gt - 1)
        lo[empty], hi[empty] = near, near + 1
    step, dist = _nearest_steps(
        gt_time, gt_joints, row_t, joints, lo, hi, match_tolerance=match_tolerance
    )
    matched = dist <= match_tolerance
    # The neighbouring step on the side nearer in joint space.
    if n_gt > 1:
        prev = np.maximum(step - 1, 0)
        nxt = np.minimum(step + 1, n_gt - 1)
        d_prev = np.where(step > 0, np.abs(gt_joints[prev] - joints).max(axis=1), np.inf)
        d_next = np.where(step < n_gt - 1, np.abs(gt_joints[nxt] - joints).max(axis=1), np.inf)
        other = np.where(d_prev <= d_next, prev, nxt)
        ambiguous = ~matched & (gt_chips[other] != gt_chips[step]).any(axis=1)
    else:
        ambiguous = np.zeros(n, dtype=bool)
    near = np.clip(np.searchsorted(gt_time, row_t), 1, max(n_gt - 1, 1))
    if n_gt > 1:
        gap = np.minimum(np.abs(gt_time[near] - row_t), np.abs(gt_time[near - 1] - row_t))
    else:
        gap = np.abs(gt_time[0] - row_t)
    on_grid = gap <= _GRID_S
    have = skin_chips(samples, threshold)
    truth = gt_chips[step]
    part_have = np.stack(
        [have[:, a:b].any(axis=1) for a, b in zip(_CHIP_EDGES[:-1], _CHIP_EDGES[1:])], axis=1
    ).reshape(n, len(SKIN_PARTS))
    part_true = np.stack(
        [truth[:, a:b].any(axis=1) for a, b in zip(_CHIP_EDGES[:-1], _CHIP_EDGES[1:])], axis=1
    ).reshape(n, len(SKIN_PARTS))
    return {
        "step": step,
        "joint_distance": dist,
        "matched": matched,
        "ambiguous": ambiguous,
        "on_grid": on_grid,
        "skin_chips": have,
        "true_chips": truth,
        "touch_mislabeled": have.any(axis=1) != truth.any(axis=1),
        "part_mislabeled": part_have != part_true,
        "chip_mislabeled": (have != truth).any(axis=1),
    }


def _rate(mask: np.ndarray) -> float:
    return float(mask.mean()) if mask.size else float("nan")


def measure_against_groundtruth(
    samples: SyncedSamples,
    groundtruth: Mapping,
    *,
    epoch_offset: float,
    window: float = 1.0,
    match_tolerance: float = 0.05,
    threshold: float = 0.0,
) -> dict:
    """Mislabel rates and time errors of a synchronized table (module docstring for the method).

    Keys: ``n_samples``; ``mislabel_rate`` (fraction of rows whose touch/no-touch label, any
    chip of any part, disagrees with the ground truth at the row's joints);
    ``mislabel_rate_per_part`` (part -> the same for that part alone); ``chip_mislabel_rate``
    (rows with any chip wrong); ``chip_disagreement_rate`` (row x chip cells that disagree);
    ``mislabel_rate_unambiguous`` (``mislabel_rate`` over the rows that are not ``ambiguous``);
    ``mislabeled`` (row count behind ``mislabel_rate``); ``matched`` / ``unmatched`` /
    ``ambiguous`` / ``on_grid`` (row time = a control step's time) counts; ``touch_fraction``
    (rows truly touching); ``time_error_mean``, ``time_error_p95``, ``time_error_max`` (s, NaN
    rows ignored); ``joint_distance_p95`` and ``joint_distance_max`` (deg).
    """
    lab = label_rows(
        samples,
        groundtruth,
        epoch_offset=epoch_offset,
        window=window,
        match_tolerance=match_tolerance,
        threshold=threshold,
    )
    n = len(samples)
    te = np.asarray(samples.time_error, dtype=np.float64)
    te = te[np.isfinite(te)]
    clear = ~lab["ambiguous"]
    grid = lab["on_grid"]
    dist = lab["joint_distance"]
    return {
        "method": samples.method,
        "n_samples": int(n),
        "mislabel_rate": _rate(lab["touch_mislabeled"]),
        "mislabel_rate_per_part": {
            p: _rate(lab["part_mislabeled"][:, j]) for j, p in enumerate(SKIN_PARTS)
        },
        "chip_mislabel_rate": _rate(lab["chip_mislabeled"]),
        "chip_disagreement_rate": _rate(lab["skin_chips"] != lab["true_chips"]),
        "mislabel_rate_unambiguous": _rate(lab["touch_mislabeled"][clear]),
        "mislabeled": int(lab["touch_mislabeled"].sum()),
        "on_grid": int(grid.sum()),
        "matched": int(lab["matched"].sum()),
        "unmatched": int((~lab["matched"]).sum()),
        "ambiguous": int(lab["ambiguous"].sum()),
        "touch_fraction": _rate(lab["true_chips"].any(axis=1)),
        "time_error_mean": float(te.mean()) if te.size else float("nan"),
        "time_error_p95": float(np.percentile(te, 95)) if te.size else float("nan"),
        "time_error_max": float(te.max()) if te.size else float("nan"),
        "joint_distance_p95": float(np.percentile(dist, 95)) if n else float("nan"),
        "joint_distance_max": float(dist.max()) if n else float("nan"),
    }
