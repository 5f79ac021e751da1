"""Babbling moves of a recording: which move each synchronized row belongs to, whether the
joints had settled, the one-row-per-move selection, and how much a split leaks (SPEC 3.1, 9).

Random-step babbling (seed 001 §3.5) steps the joints, waits for them to settle, dwells and
steps again; the thesis counts one sample per settled pose. The synchronized table has a row at
every skin sample (about 50 per second), so the rows of one move are near-copies of each other
(20 ms and ~0.001 apart in normalized joint space): a split that separates them puts a
near-copy of almost every test row into training. Rows are therefore labelled with their move
and the split keeps moves whole (`devrobot.data.dataset`).

Two sources of the labels:

- `moves_from_groundtruth`: our recordings' sidecar has, per control step, the controller's
  `move` counter and `settled` flag. A row stamped at sim time s (row time minus the epoch
  offset, the mapping `devrobot.data.mislabel` uses) was sensed during the control step
  (t[k-1], t[k]] that the sidecar records at t[k], so it takes step k's labels.
- `detect_moves`: without a sidecar (iCub_SIM or real-robot dumps), from the rows' joint
  trajectories the way `RandomStepBabbler` decides: a row is settled once every joint's speed
  has stayed below `settle_velocity` for `settle_hold` seconds; a move runs from the end of one
  settled period to the end of the next, so each move holds (at most) one settled period.

No pybullet, no file I/O.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

__all__ = [
    "MOVE_SOURCES",
    "MoveLabels",
    "detect_moves",
    "joint_speed",
    "move_keys",
    "moves_from_groundtruth",
    "moves_straddling",
    "near_copy_links",
    "select_settled",
    "split_leakage",
]

MOVE_SOURCES: tuple[str, ...] = ("groundtruth", "detected", "given")
"""Where move labels come from: the sidecar, detection from the joints, or the caller."""
STAMP_TOLERANCE_S = 4e-4
"""s: a row stamped this little after a control step's time still belongs to that step (the
thesis method rounds stamps to ms; dumps keep 1 us; physics steps are >= 1 ms apart)."""
LEAK_RADIUS = 0.005
"""Normalized 32-D joint distance under which a training row counts as a near-copy."""


@dataclass(frozen=True)
class MoveLabels:
    """Per synchronized row: `session` (int64), `move` (int64, the babbling move, counted from
    the session start) and `settled` (bool: the joints had settled at that instant); `source`:
    one of `MOVE_SOURCES`."""

    move: np.ndarray
    settled: np.ndarray
    source: str
    session: np.ndarray | None = None

    def __post_init__(self) -> None:
        move = np.asarray(self.move, dtype=np.int64)
        settled = np.asarray(self.settled, dtype=bool)
        n = len(move)
        session = (
            np.zeros(n, dtype=np.int64)
            if self.session is None
            else np.asarray(self.session, dtype=np.int64)
        )
        if move.shape != (n,) or settled.shape != (n,) or session.shape != (n,):
            raise ValueError(
                f"MoveLabels: move {move.shape}, settled {settled.shape} and session "
                f"{session.shape} must be equal-length 1-D arrays"
            )
        if self.source not in MOVE_SOURCES:
            raise ValueError(
                f"MoveLabels.source must be one of {MOVE_SOURCES}, got {self.source!r}"
            )
        object.__setattr__(self, "move", move)
        object.__setattr__(self, "settled", settled)
        object.__setattr__(self, "session", session)

    def __len__(self) -> int:
        return len(self.move)

    @classmethod
    def one_per_row(cls, n: int, source: str = "given") -> MoveLabels:
        """Every row its own settled move (kinematic sampling: each sample is a move)."""
        return cls(np.arange(n, dtype=np.int64), np.ones(n, dtype=bool), source)

    def take(self, rows: np.ndarray) -> MoveLabels:
        """The labels of `rows` (indices or a mask)."""
        return MoveLabels(self.move[rows], self.settled[rows], self.source, self.session[rows])


def moves_from_groundtruth(
    time: np.ndarray, groundtruth: Mapping, *, epoch_offset: float
) -> MoveLabels:
    """Labels of rows stamped `time` (s, epoch included) from a sidecar's `time`, `move`,
    `settled` arrays (`devrobot.io.groundtruth.read_groundtruth`).

    Row time minus `epoch_offset` is sim time s; the row takes the labels of the first control
    step recorded at or after s - `STAMP_TOLERANCE_S` (the step it was sensed in). Rows before
    the first step take the first step's, rows after the last the last step's.
    """
    for key in ("time", "move", "settled"):
        if key not in groundtruth:
            raise ValueError(f"ground truth has no {key!r} array (a sidecar from an older run?)")
    gt_time = np.asarray(groundtruth["time"], dtype=np.float64)
    gt_move = np.asarray(groundtruth["move"], dtype=np.int64)
    gt_settled = np.asarray(groundtruth["settled"], dtype=bool)
    if gt_time.size == 0:
        raise ValueError("ground truth is empty")
    if gt_move.shape != gt_time.shape or gt_settled.shape != gt_time.shape:
        raise ValueError(
            f"ground truth shapes: time {gt_time.shape}, move {gt_move.shape}, "
            f"settled {gt_settled.shape}"
        )
    if gt_time.size > 1 and (np.diff(gt_time) < 0).any():
        order = np.argsort(gt_time, kind="stable")
        gt_time, gt_move, gt_settled = gt_time[order], gt_move[order], gt_settled[order]
    sim_time = np.asarray(time, dtype=np.float64) - float(epoch_offset)
    step = np.searchsorted(gt_time, sim_time - STAMP_TOLERANCE_S, side="left")
    step = np.clip(step, 0, gt_time.size - 1)
    return MoveLabels(gt_move[step], gt_settled[step], "groundtruth")


def joint_speed(time: np.ndarray, joints: np.ndarray) -> np.ndarray:
    """(n,) deg/s: the fastest joint's mean speed between each row and the previous one,
    max_j |q_i,j - q_i-1,j| / (t_i - t_i-1); row 0 gets row 1's (a single row: 0). Rows at
    the same instant count as still when their joints agree, else as infinitely fast."""
    t = np.asarray(time, dtype=np.float64)
    q = np.asarray(joints, dtype=np.float64)
    n = len(t)
    if q.ndim != 2 or len(q) != n:
        raise ValueError(f"joints must be ({n}, k) degrees, got shape {q.shape}")
    if n < 2:
        return np.zeros(n)
    dq = np.abs(np.diff(q, axis=0)).max(axis=1)
    dt = np.diff(t)
    if (dt < 0).any():
        raise ValueError("joint_speed: row times must be sorted")
    with np.errstate(divide="ignore", invalid="ignore"):
        speed = np.where(dt > 0, dq / dt, np.where(dq > 0, np.inf, 0.0))
    return np.concatenate([speed[:1], speed])


def detect_moves(
    time: np.ndarray,
    joints: np.ndarray,
    *,
    settle_velocity: float = 2.0,
    settle_hold: float = 0.05,
    min_step: float = 1.0,
) -> MoveLabels:
    """Moves and settled rows from the joint trajectory alone (`RandomStepBabbler`'s rule).

    `time`: (n,) s, sorted; `joints`: (n, k) degrees. A row is calm when `joint_speed` is
    below `settle_velocity` deg/s; it is settled when the calm run it is in started at least
    `settle_hold` s before it (t_i - t_calm_start >= settle_hold). A new move starts at the
    first row after each settled period, so move k = the rows from the end of settled period
    k-1 to the end of settled period k (the rows after the last one form a last, unsettled
    move). Moves are numbered 0, 1, ... from the first row.

    A settled period whose pose (its last row) is within `min_step` degrees (every joint) of
    the previous period's is the same pose, not a new move: the two join one move. An arm
    pressed against the body stops and slips in turn, a string of settled periods at one pose
    that the controller counts as one move (it settles by its timeout); babbling steps every
    joint by >= 5 degrees. `min_step` = 0 keeps every period its own move.
    """
    if not settle_velocity > 0 or not settle_hold >= 0 or not min_step >= 0:
        raise ValueError(
            f"settle_velocity must be > 0 deg/s, settle_hold >= 0 s and min_step >= 0 deg, got "
            f"{settle_velocity}, {settle_hold}, {min_step}"
        )
    t = np.asarray(time, dtype=np.float64)
    q = np.asarray(joints, dtype=np.float64)
    n = len(t)
    calm = joint_speed(t, q) < settle_velocity
    # Index of the first row of each row's calm run (runs start where calm switches on).
    starts = calm & ~np.concatenate([[False], calm[:-1]])
    run_start = np.maximum.accumulate(np.where(starts, np.arange(n), 0)) if n else starts
    settled = calm & (t - t[run_start] >= settle_hold - 1e-9)
    # A move ends with its settled period: a new one begins at each settled -> unsettled edge,
    # unless the next settled period holds the same pose.
    last = np.flatnonzero(settled & ~np.concatenate([settled[1:], [False]]))  # period ends
    same = np.zeros(len(last), dtype=bool)
    if len(last) > 1:
        same[1:] = (np.abs(q[last[1:]] - q[last[:-1]]) < min_step).all(axis=1)
    kept = np.ones(len(last), dtype=bool)  # the boundary after period p stays unless p + 1
    kept[:-1] = ~same[1:]  # holds the same pose
    boundary = last[kept] + 1
    ends = np.zeros(n + 1, dtype=bool)
    ends[boundary] = True
    move = np.cumsum(ends[:n]).astype(np.int64)
    return MoveLabels(move, settled, "detected")


def move_keys(labels: MoveLabels) -> np.ndarray:
    """(n,) int64: one id per (session, move) pair, equal for the rows of one move; ids are
    the index of the move's first row."""
    if len(labels) == 0:
        return np.zeros(0, dtype=np.int64)
    pairs = np.stack([labels.session, labels.move], axis=1)
    _, first, inverse = np.unique(pairs, axis=0, return_index=True, return_inverse=True)
    return first[inverse.ravel()].astype(np.int64)


def select_settled(time: np.ndarray, labels: MoveLabels) -> tuple[np.ndarray, int]:
    """One row per move: (sorted row indices, moves dropped for having no settled row).

    Of each (session, move)'s settled rows the middle one in time is taken (of an even
    count, the earlier of the two middle rows), the settled pose's sample (seed 001 §3.1).
    """
    t = np.asarray(time, dtype=np.float64)
    if len(t) != len(labels):
        raise ValueError(f"select_settled: {len(t)} times but {len(labels)} labels")
    keys = move_keys(labels)
    n_moves = len(np.unique(keys))
    rows = np.flatnonzero(labels.settled)
    if rows.size == 0:
        return rows.astype(np.int64), n_moves
    order = rows[np.lexsort((t[rows], keys[rows]))]  # by move, then by time
    k = keys[order]
    bounds = np.flatnonzero(np.concatenate([[True], k[1:] != k[:-1], [True]]))
    first, count = bounds[:-1], np.diff(bounds)
    chosen = order[first + (count - 1) // 2]
    return np.sort(chosen).astype(np.int64), n_moves - len(chosen)


def moves_straddling(keys: np.ndarray, split: np.ndarray) -> np.ndarray:
    """The move keys whose rows are in more than one split (sorted); must be empty."""
    import pandas as pd

    keys = np.asarray(keys)
    split = np.asarray(split).astype(str)
    if keys.shape != split.shape:
        raise ValueError(f"moves_straddling: keys {keys.shape} and split {split.shape} differ")
    sides = pd.Series(split).groupby(keys).nunique()
    return np.sort(sides.index[sides.to_numpy() > 1].to_numpy())


def near_copy_links(
    normalized: np.ndarray, groups: np.ndarray, radius: float = LEAK_RADIUS, chunk: int = 4096
) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (a, b) of rows of different `groups` within `radius` of each other (Euclidean, in
    normalized joint space): near-copies that a split must keep together (SPEC 9).

    Linking them (`devrobot.data.preprocess.sample_groups`) leaves every row's nearest row of
    another group farther than `radius`. Pairs inside one group are skipped; the search runs
    in chunks of `chunk` query rows, so memory stays bounded on dense data.
    """
    from scipy.spatial import cKDTree

    x = np.asarray(normalized, dtype=np.float64)
    groups = np.asarray(groups)
    if x.ndim != 2 or groups.shape != (len(x),):
        raise ValueError(f"near_copy_links: normalized {x.shape} and groups {groups.shape}")
    empty = np.zeros(0, dtype=np.int64)
    if len(x) < 2 or radius <= 0:
        return empty, empty
    tree = cKDTree(x)
    a_parts, b_parts = [], []
    for lo in range(0, len(x), chunk):
        hits = tree.query_ball_point(x[lo : lo + chunk], radius)
        count = np.fromiter((len(h) for h in hits), dtype=np.int64, count=len(hits))
        if not count.any():
            continue
        a = np.repeat(np.arange(lo, lo + len(hits), dtype=np.int64), count)
        b = np.concatenate([np.asarray(h, dtype=np.int64) for h in hits if len(h)])
        cross = (a < b) & (groups[a] != groups[b])
        a_parts.append(a[cross])
        b_parts.append(b[cross])
    if not a_parts:
        return empty, empty
    return np.concatenate(a_parts), np.concatenate(b_parts)


def _nearest(points: np.ndarray, queries: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    from scipy.spatial import cKDTree

    distance, index = cKDTree(points).query(queries, k=1)
    return np.asarray(distance, dtype=np.float64), np.asarray(index, dtype=np.int64)


def _leak_figures(
    normalized: np.ndarray, time: np.ndarray, test: np.ndarray, radius: float
) -> tuple[float | None, float | None, float | None]:
    """Median nn distance, median |time gap| (s) and share within `radius` of the test rows'
    nearest non-test rows; None where there are no test rows or no others."""
    if not test.any() or test.all():
        return None, None, None
    distance, index = _nearest(normalized[~test], normalized[test])
    gap = np.abs(time[test] - time[~test][index])
    return float(np.median(distance)), float(np.median(gap)), float((distance <= radius).mean())


def split_leakage(
    normalized: np.ndarray,
    time: np.ndarray,
    split: np.ndarray,
    rng: np.random.Generator,
    *,
    radius: float = LEAK_RADIUS,
) -> dict[str, float | None]:
    """How close each test row's nearest train+val row is, for this split and a random one.

    `normalized`: (n, 32) joints in [0, 1]; `time`: (n,) s; `split`: (n,) "train" / "val" /
    "test"; `rng`: draws the random ROW split with the same number of test rows. Euclidean
    distance in the normalized 32-D joint space. Returns `median_nn_distance`,
    `median_time_gap_s` (|test row time - its neighbour's time|), `share_within_<radius>`
    (test rows with a neighbour at distance <= radius) and the same three prefixed
    `random_split_`.
    """
    x = np.asarray(normalized, dtype=np.float64)
    t = np.asarray(time, dtype=np.float64)
    test = np.asarray(split).astype(str) == "test"
    if x.ndim != 2 or len(x) != len(t) or len(test) != len(t):
        raise ValueError(
            f"split_leakage: normalized {x.shape}, time {t.shape}, split {test.shape} disagree"
        )
    share = f"share_within_{radius:g}"
    out: dict[str, float | None] = {}
    out["median_nn_distance"], out["median_time_gap_s"], out[share] = _leak_figures(
        x, t, test, radius
    )
    random_test = np.zeros(len(t), dtype=bool)
    random_test[rng.permutation(len(t))[: int(test.sum())]] = True
    figures = _leak_figures(x, t, random_test, radius)
    for key, value in zip(("median_nn_distance", "median_time_gap_s", share), figures):
        out[f"random_split_{key}"] = value
    return out
