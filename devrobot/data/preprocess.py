"""Preprocessing of synchronized samples: pure functions on arrays (seed 001 §3.1, §5.4; SPEC 5).

From raw port vectors and joint angles in degrees to what the models learn from:

- `live_values`: drop the slots of a skin port that are always 0. A hand keeps its 9 real chips
  and a forearm its 23, 12 slots each *including* the two thermal pads, so a hand gives 108
  values and a forearm 276: the thesis' "108 + 276 = 384 values for one limb" (§3.1). With
  `taxels_only=True` the pads go too (90 / 230 values: 10 taxels per chip).
- `chip_values`: one value per chip (9 hand / 23 forearm, in `devrobot.icub.CHIP_SLOTS` order)
  from the chip's 10 taxels (iCub_SIM fires all taxels of a touched chip together, so the
  thesis reduced a limb's 384 values to 32 "without any information loss").
- `binarize`: touch 0/1 (thesis §5.4: 0..255 -> {0, 1}).
- `normalize_joints` / `denormalize_joints`: every joint to [0, 1] with its own min/max (the
  per-joint normalization the thesis found clearly best, §5.4), from Table 3.1 ("thesis") or
  the iCub_SIM limits ("icubsim"); out-of-range values are clipped and counted.
- `mirror_samples`: the left/right complement of each sample (thesis §3.5, "symmetrical
  complements").
- `row_keys`, `first_occurrence`, `duplicates`, `unique_fraction`: repeated configurations
  (the thesis saw 75-80% unique).
- `touched_part_labels`, `split_by_touched_part`, `touched_part_combinations`: split by body
  part (thesis §5.5: one data set per touched limb part).
- `sample_groups`, `train_test_split_indices`, `train_val_test_split`: a seeded (numpy
  Generator), optionally stratified and grouped train/val/test split.

The thesis text puts the always-zero pad values of a chip at "the fourth and seventh position";
the iCub skin puts its thermal pads at 0-based offsets 6 and 10 (SPEC 2.2), which is what the
port vectors here follow (`devrobot.icub.THERMAL_PAD_OFFSETS`).

Joint arrays are (n, 16) for one arm or (n, 32) for both, left arm first (`SyncedSamples`);
skin arrays are (n, 192) per hand and (n, 384) per forearm in port units 0..255. No pybullet,
no file I/O, no global RNG.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from devrobot.config import ConfigError
from devrobot.config import from_dict as _config_from_dict
from devrobot.icub import (
    ARM_MOTORS,
    CENTRE_TAXEL_OFFSET,
    CHIP_SLOTS,
    ICUBSIM_ARM_LIMITS,
    PORT_SIZE,
    SKIN_PARTS,
    SLOTS_PER_CHIP,
    TAXEL_OFFSETS,
    THESIS_NORMALIZATION_RANGES,
)

__all__ = [
    "CHIP_REDUCE_RULES",
    "NORMALIZATION_TABLES",
    "NormalizedJoints",
    "PreprocessConfig",
    "ROW_RULES",
    "binarize",
    "chip_values",
    "denormalize_joints",
    "duplicates",
    "first_occurrence",
    "live_slot_indices",
    "live_values",
    "mirror_part",
    "mirror_samples",
    "normalization_ranges",
    "normalize_joints",
    "row_keys",
    "sample_groups",
    "split_by_touched_part",
    "touched_part_combinations",
    "touched_part_labels",
    "train_test_split_indices",
    "train_val_test_split",
    "unique_fraction",
]

N_ARM_JOINTS = len(ARM_MOTORS)

NORMALIZATION_TABLES: dict[str, np.ndarray] = {
    "thesis": THESIS_NORMALIZATION_RANGES,
    "icubsim": ICUBSIM_ARM_LIMITS,
}
"""Named (16, 2) min/max tables (degrees) for `normalize_joints`; both arms use the same one."""

ROW_RULES: tuple[str, ...] = ("settled", "all")
"""Which synchronized rows become dataset rows: one per babbling move, the settled pose's
sample (SPEC 3.1), or every skin sample."""

CHIP_REDUCE_RULES: tuple[str, ...] = ("max", "mean", "centre")
"""How `chip_values` turns a chip's 10 taxels into one value: the largest taxel, their mean,
or the centre taxel (offset 3)."""


# --- skin ---------------------------------------------------------------------------------------
def _kind(part: str) -> str:
    """'left_hand' or 'hand' -> 'hand'; 'right_forearm' or 'forearm' -> 'forearm'."""
    kind = part.rsplit("_", 1)[-1]
    if kind not in PORT_SIZE or (part != kind and part not in SKIN_PARTS):
        raise ValueError(f"unknown skin part {part!r}; expected one of {SKIN_PARTS} or a kind")
    return kind


def _port_array(values: np.ndarray, part: str) -> tuple[np.ndarray, str]:
    kind = _kind(part)
    arr = np.asarray(values)
    if arr.ndim != 2 or arr.shape[1] != PORT_SIZE[kind]:
        raise ValueError(
            f"{part}: expected (n, {PORT_SIZE[kind]}) port vectors, got shape {arr.shape}"
        )
    return arr, kind


def live_slot_indices(part: str, *, taxels_only: bool = False) -> np.ndarray:
    """Port slots kept by `live_values`, in chip order then slot offset.

    All 12 slots of every real chip (pads included), or only the 10 taxels with `taxels_only`.
    """
    kind = _kind(part)
    offsets = TAXEL_OFFSETS if taxels_only else tuple(range(SLOTS_PER_CHIP))
    chips = np.asarray(CHIP_SLOTS[kind])[:, None] * SLOTS_PER_CHIP
    return (chips + np.asarray(offsets)[None, :]).ravel()


def live_values(skin_part_array: np.ndarray, part: str, *, taxels_only: bool = False) -> np.ndarray:
    """Drop the always-zero slots of a skin port.

    `skin_part_array`: (n, 192) hand or (n, 384) forearm port vectors; `part`: 'left_hand',
    'right_forearm', ... (or just 'hand' / 'forearm'). Returns (n, 108) for a hand and (n, 276)
    for a forearm: 12 slots for each real chip, pads included, as the thesis counted
    (108 + 276 = 384 per limb); (n, 90) / (n, 230) with `taxels_only=True`. Hand slots outside
    0-59 and 96-143 and the forearm's always-zero ranges (1-based 193-204, 217-252, 265-288,
    325-336, 361-384) are exactly the slots of the chips that do not exist.
    """
    arr, _ = _port_array(skin_part_array, part)
    return arr[:, live_slot_indices(part, taxels_only=taxels_only)]


def chip_values(skin_part_array: np.ndarray, part: str, reduce: str = "max") -> np.ndarray:
    """One value per chip from its 10 taxels (the pads are ignored).

    Returns (n, 9) for a hand (index, middle, ring, little, thumb fingertips, then palm
    triangles 0-3) and (n, 23) for a forearm, in `devrobot.icub.CHIP_SLOTS` order, float64 in
    port units. `reduce`: "max" (default), "mean" or "centre" (the taxel at offset 3).
    """
    arr, kind = _port_array(skin_part_array, part)
    if reduce not in CHIP_REDUCE_RULES:
        raise ValueError(f"reduce must be one of {CHIP_REDUCE_RULES}, got {reduce!r}")
    n_chips = len(CHIP_SLOTS[kind])
    if reduce == "centre":
        slots = np.asarray(CHIP_SLOTS[kind]) * SLOTS_PER_CHIP + CENTRE_TAXEL_OFFSET
        return arr[:, slots].astype(np.float64)
    taxels = live_values(arr, kind, taxels_only=True).reshape(len(arr), n_chips, -1)
    taxels = taxels.astype(np.float64)
    return taxels.max(axis=2) if reduce == "max" else taxels.mean(axis=2)


def binarize(chips: np.ndarray, threshold: float = 0.0) -> np.ndarray:
    """Touch as 0/1 uint8: 1 where a chip value is strictly above `threshold` (port units)."""
    values = np.asarray(chips)
    if np.isnan(values).any():
        raise ValueError("binarize: chip values contain NaN")
    return (values > threshold).astype(np.uint8)


# --- joints -------------------------------------------------------------------------------------
class NormalizedJoints(NamedTuple):
    """`values`: normalized joints in [0, 1], same shape as the input; `clipped`: (n_joints,)
    int64, how many rows of each joint column were outside the range and got clipped."""

    values: np.ndarray
    clipped: np.ndarray


def normalization_ranges(ranges: str | np.ndarray = "thesis") -> np.ndarray:
    """The (16, 2) min/max table (degrees) named by `ranges` ("thesis", "icubsim") or given."""
    if isinstance(ranges, str):
        if ranges not in NORMALIZATION_TABLES:
            raise ValueError(
                f"unknown normalization ranges {ranges!r}; expected one of "
                f"{sorted(NORMALIZATION_TABLES)} or a (16, 2) array"
            )
        table = NORMALIZATION_TABLES[ranges]
    else:
        table = np.asarray(ranges, dtype=np.float64)
    if table.shape != (N_ARM_JOINTS, 2):
        raise ValueError(f"normalization ranges must be (16, 2) min/max, got {table.shape}")
    if not np.isfinite(table).all() or not (table[:, 1] > table[:, 0]).all():
        bad = [ARM_MOTORS[i] for i in np.flatnonzero(~(table[:, 1] > table[:, 0]))]
        raise ValueError(f"normalization ranges need finite min < max; bad for {bad}")
    return table.copy()


def _ranges_for(joints: np.ndarray, ranges: str | np.ndarray) -> np.ndarray:
    """Per-column (n_cols, 2) ranges: the 16-joint table repeated for each arm."""
    table = normalization_ranges(ranges)
    if joints.ndim != 2 or joints.shape[1] % N_ARM_JOINTS or joints.shape[1] == 0:
        raise ValueError(f"joints must be (n, 16) or (n, 32) degrees, got shape {joints.shape}")
    return np.tile(table, (joints.shape[1] // N_ARM_JOINTS, 1))


def normalize_joints(
    joints_deg: np.ndarray, ranges: str | np.ndarray = "thesis", *, tolerance: float = 1e-6
) -> NormalizedJoints:
    """Each joint to [0, 1] with its own range; out-of-range values are clipped and counted.

    `joints_deg`: (n, 16) or (n, 32) degrees (left arm then right; both arms use the same 16
    ranges). `ranges`: "thesis" (seed 001 Table 3.1), "icubsim" (iCub_SIM limits) or a
    (16, 2) min/max array. A value beyond the range by more than `tolerance` degrees counts as
    clipped (float noise at a limit does not). Non-finite angles are an error.
    """
    joints = np.asarray(joints_deg, dtype=np.float64)
    per_column = _ranges_for(joints, ranges)
    if not np.isfinite(joints).all():
        cols = sorted({int(c) for c in np.nonzero(~np.isfinite(joints))[1]})
        raise ValueError(f"normalize_joints: non-finite angles in joint columns {cols}")
    lo, hi = per_column[:, 0], per_column[:, 1]
    outside = (joints < lo - tolerance) | (joints > hi + tolerance)
    # seed 001 §3.1: val_i = (val_i - min_i) / (max_i - min_i)
    values = np.clip((joints - lo) / (hi - lo), 0.0, 1.0)
    return NormalizedJoints(values, outside.sum(axis=0).astype(np.int64))


def denormalize_joints(normalized: np.ndarray, ranges: str | np.ndarray = "thesis") -> np.ndarray:
    """Inverse of `normalize_joints` (for values in [0, 1]): degrees, same shape."""
    values = np.asarray(normalized, dtype=np.float64)
    per_column = _ranges_for(values, ranges)
    lo, hi = per_column[:, 0], per_column[:, 1]
    return lo + values * (hi - lo)


# --- mirror -------------------------------------------------------------------------------------
def mirror_part(part: str) -> str:
    """'left_hand' <-> 'right_hand', 'left_forearm' <-> 'right_forearm'."""
    if part not in SKIN_PARTS:
        raise ValueError(f"unknown skin part {part!r}; expected one of {SKIN_PARTS}")
    side, kind = part.split("_", 1)
    return f"{'right' if side == 'left' else 'left'}_{kind}"


def mirror_samples(
    joints: np.ndarray, chips_per_part: Mapping[str, np.ndarray]
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The left/right mirror image of every sample.

    The torso is mirror-symmetric and its right arm mirrors the left arm's joint axes, so the
    same motor angles give mirrored poses: mirroring swaps the left and right 16-joint vectors
    and swaps each left skin part with the right one, chip by chip with the same chip index
    (the right layouts are the mirror images of the left ones). Works for chip values, binary
    chips or raw port vectors alike. `joints`: (n, 32); `chips_per_part`: part -> (n, k), all
    four parts. Returns new arrays (copies); applying it twice gives the input back.
    """
    joints = np.asarray(joints)
    if joints.ndim != 2 or joints.shape[1] != 2 * N_ARM_JOINTS:
        raise ValueError(f"mirror_samples: joints must be (n, 32), got shape {joints.shape}")
    missing = sorted(set(SKIN_PARTS) - set(chips_per_part))
    if missing:
        raise ValueError(f"mirror_samples: missing skin parts {missing}")
    for part in SKIN_PARTS:
        if len(chips_per_part[part]) != len(joints):
            raise ValueError(
                f"mirror_samples: {part} has {len(chips_per_part[part])} rows, "
                f"joints have {len(joints)}"
            )
    mirrored_joints = np.concatenate([joints[:, N_ARM_JOINTS:], joints[:, :N_ARM_JOINTS]], axis=1)
    mirrored = {part: np.array(chips_per_part[mirror_part(part)]) for part in SKIN_PARTS}
    return mirrored_joints, mirrored


# --- duplicates ---------------------------------------------------------------------------------
def row_keys(
    normalized_joints: np.ndarray, binary_chips: np.ndarray, decimals: int = 3
) -> np.ndarray:
    """An exact int64 key per row: normalized joints rounded to `decimals`, then the 0/1 chips.

    Rows with equal keys are the same configuration (same rounded pose, same touch).
    """
    joints = np.asarray(normalized_joints, dtype=np.float64)
    chips = np.asarray(binary_chips)
    if len(joints) != len(chips):
        raise ValueError(f"row_keys: {len(joints)} joint rows but {len(chips)} chip rows")
    scaled = np.rint(joints * 10.0**decimals).astype(np.int64)
    return np.concatenate([scaled, chips.astype(np.int64).reshape(len(chips), -1)], axis=1)


def first_occurrence(keys: np.ndarray) -> np.ndarray:
    """(n,) int64: for each row, the index of the first row with an identical key."""
    keys = np.asarray(keys)
    if keys.ndim != 2:
        raise ValueError(f"keys must be a (n, k) matrix, got shape {keys.shape}")
    if len(keys) == 0:
        return np.zeros(0, dtype=np.int64)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    return first[inverse.ravel()].astype(np.int64)


def duplicates(keys: np.ndarray) -> tuple[np.ndarray, int]:
    """(unique_mask, n_unique): True for the first row of each distinct key, and how many
    distinct keys there are. Later copies of a key are False."""
    first = first_occurrence(keys)
    unique_mask = first == np.arange(len(first))
    return unique_mask, int(unique_mask.sum())


def unique_fraction(keys: np.ndarray) -> float | None:
    """Distinct keys / rows (the thesis saw 0.75-0.80); None for no rows."""
    _, n_unique = duplicates(keys)
    return n_unique / len(keys) if len(keys) else None


# --- body parts ---------------------------------------------------------------------------------
def touched_part_labels(chips: Mapping[str, np.ndarray]) -> np.ndarray:
    """(n, 4) bool: whether any chip of each part (`SKIN_PARTS` order: left_hand, left_forearm,
    right_hand, right_forearm) is non-zero. `chips`: part -> (n, k) binary or chip values."""
    missing = sorted(set(SKIN_PARTS) - set(chips))
    if missing:
        raise ValueError(f"touched_part_labels: missing skin parts {missing}")
    return np.stack([np.asarray(chips[part]).any(axis=1) for part in SKIN_PARTS], axis=1)


def split_by_touched_part(labels: np.ndarray) -> dict[str, np.ndarray]:
    """part -> row indices where that part is touched (thesis §5.5: one set per limb part).

    `labels`: (n, 4) from `touched_part_labels`. A row touching two parts (left hand on right
    forearm) is in both sets; rows with no touch are in none.
    """
    labels = np.asarray(labels, dtype=bool)
    if labels.ndim != 2 or labels.shape[1] != len(SKIN_PARTS):
        raise ValueError(f"labels must be (n, {len(SKIN_PARTS)}), got shape {labels.shape}")
    return {part: np.flatnonzero(labels[:, i]) for i, part in enumerate(SKIN_PARTS)}


def touched_part_combinations(labels: np.ndarray) -> dict[str, int]:
    """Touch rows per combination of touched parts: {"left_hand|right_forearm": count, ...}.

    Names are joined with '|' in `SKIN_PARTS` order; a touch on one part only (a hand on the
    torso) has its single name, three parts at once a three-name key. No-touch rows are not
    counted. Keys are sorted.
    """
    labels = np.asarray(labels, dtype=bool)
    counts: dict[str, int] = {}
    patterns, number = np.unique(labels[labels.any(axis=1)], axis=0, return_counts=True)
    for pattern, count in zip(patterns, number):
        key = "|".join(part for part, on in zip(SKIN_PARTS, pattern) if on)
        counts[key] = int(count)
    return dict(sorted(counts.items()))


# --- split --------------------------------------------------------------------------------------
def sample_groups(n: int, links: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """(n,) int64 group ids: connected components of the rows joined by `links`.

    Each link is a pair of equal-length index arrays (a[i] and b[i] belong together), e.g. a
    sample and its mirror image, or a duplicate and its first occurrence. A group's id is its
    smallest row index. Keeping groups on one side of a split stops copies leaking into test.
    """
    label = np.arange(n, dtype=np.int64)
    pairs = [(np.asarray(a, np.int64), np.asarray(b, np.int64)) for a, b in links]
    for a, b in pairs:
        in_range = all(((idx >= 0) & (idx < n)).all() for idx in (a, b))
        if a.shape != b.shape or a.ndim != 1 or not in_range:
            raise ValueError("sample_groups: links must be equal-length arrays of row indices")
    changed = True
    while changed:
        before = label.copy()
        for a, b in pairs:
            low = np.minimum(label[a], label[b])
            np.minimum.at(label, a, low)
            np.minimum.at(label, b, low)
        label = label[label]  # follow each row to its group's current root
        changed = not np.array_equal(label, before)
    return label


def train_test_split_indices(
    n: int,
    test_fraction: float,
    rng: np.random.Generator,
    *,
    stratify: np.ndarray | None = None,
    groups: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(train, test) sorted row indices, drawn with `rng` (no global RNG).

    `stratify`: (n,) labels (e.g. touch / no touch); each label's groups are split separately,
    round(test_fraction * count) of them to test. `groups`: (n,) group ids (`sample_groups`);
    the rows of a group always land on the same side, and a group is stratified by the label
    of its first row. Same Generator state -> same split.
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy Generator, got {type(rng).__name__}")
    if not 0.0 <= test_fraction < 1.0:
        raise ValueError(f"test_fraction must be in [0, 1), got {test_fraction}")
    group_of = np.arange(n) if groups is None else np.asarray(groups)
    labels = np.zeros(n, dtype=np.int64) if stratify is None else np.asarray(stratify)
    if group_of.shape != (n,) or labels.shape != (n,):
        raise ValueError(f"stratify and groups must be ({n},) arrays")
    group_ids, first_row, group_index = np.unique(group_of, return_index=True, return_inverse=True)
    group_label = labels[first_row]
    test_group = np.zeros(len(group_ids), dtype=bool)
    for label in np.unique(group_label):
        members = np.flatnonzero(group_label == label)
        n_test = int(round(test_fraction * len(members)))
        test_group[rng.permutation(members)[:n_test]] = True
    is_test = test_group[group_index.ravel()]
    return np.flatnonzero(~is_test), np.flatnonzero(is_test)


def train_val_test_split(
    n: int,
    test_fraction: float,
    val_fraction: float,
    rng: np.random.Generator,
    *,
    stratify: np.ndarray | None = None,
    groups: np.ndarray | None = None,
) -> np.ndarray:
    """(n,) "train" / "val" / "test" per row, drawn with `rng`.

    `test_fraction` of the groups (of each `stratify` label) go to test, then `val_fraction`
    of the remaining groups (of each label) to val, both by `train_test_split_indices` on the
    same Generator; a group's rows always share a split.
    """
    if not 0.0 <= val_fraction < 1.0:
        raise ValueError(f"val_fraction must be in [0, 1), got {val_fraction}")
    labels = np.zeros(n, dtype=np.int64) if stratify is None else np.asarray(stratify)
    group_of = np.arange(n) if groups is None else np.asarray(groups)
    train, test = train_test_split_indices(n, test_fraction, rng, stratify=labels, groups=group_of)
    _, val = train_test_split_indices(
        len(train), val_fraction, rng, stratify=labels[train], groups=group_of[train]
    )
    split = np.full(n, "train", dtype=object)
    split[test] = "test"
    split[train[val]] = "val"
    return split


# --- config -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PreprocessConfig:
    """How a dataset is built from synchronized samples.

    `rows`: "settled" (one row per babbling move: the middle, in time, of the move's settled
    rows; moves without one are dropped and counted) or "all" (every synchronized row).
    `normalization`: "thesis" (seed 001 Table 3.1), "icubsim" (iCub_SIM limits) or "custom"
    (then `ranges` holds 16 (min, max) pairs in degrees, used for both arms). `mirror`: add the
    left/right mirror image of every selected sample. `drop_duplicates`: keep only the first
    row of each configuration (key: normalized joints rounded to `duplicate_decimals` + binary
    chips); otherwise duplicates are kept and flagged. Split by sample group (a babbling move
    with its mirrors and the exact copies of its rows): `test_fraction` of the groups to test,
    `val_fraction` of the remaining ones to val; `stratify`: split groups with and without a
    touch separately. `seed`: the dataset's split seed (`devrobot.rng.make_rngs(seed)["split"]`).
    `chip_reduce`: "max", "mean" or "centre" (`chip_values`). `binarize_threshold`: a chip is
    touched when its value is above this (port units 0..255). `keep_raw_chips`: also store the
    chip values before binarization. `near_copy_radius`: rows of different moves closer than
    this in normalized joint space (Euclidean) are near-copies and join one group (0: off).
    Move detection without a ground-truth sidecar
    (`devrobot.data.moves.detect_moves`): `settle_velocity` deg/s held for `settle_hold` s
    (as `RandomStepConfig`), `move_min_step` deg (a settled pose closer than this to the
    previous one is the same move).
    """

    normalization: str = "thesis"
    ranges: tuple[tuple[float, float], ...] = ()
    mirror: bool = True
    drop_duplicates: bool = False
    duplicate_decimals: int = 3
    test_fraction: float = 0.2
    stratify: bool = True
    seed: int = 0
    chip_reduce: str = "max"
    binarize_threshold: float = 0.0
    keep_raw_chips: bool = True
    rows: str = "settled"
    val_fraction: float = 0.2
    settle_velocity: float = 2.0
    settle_hold: float = 0.05
    move_min_step: float = 1.0
    near_copy_radius: float = 0.005

    def __post_init__(self) -> None:
        if self.rows not in ROW_RULES:
            raise ConfigError(f"preprocess.rows must be one of {ROW_RULES}, got {self.rows!r}")
        if not 0.0 <= self.val_fraction < 1.0:
            raise ConfigError(f"preprocess.val_fraction must be in [0, 1), got {self.val_fraction}")
        if not self.settle_velocity > 0 or not self.settle_hold >= 0 or not self.move_min_step >= 0:
            raise ConfigError(
                "preprocess.settle_velocity must be > 0 deg/s, settle_hold >= 0 s and "
                f"move_min_step >= 0 deg; got {self.settle_velocity}, {self.settle_hold}, "
                f"{self.move_min_step}"
            )
        if not 0.0 <= self.near_copy_radius < 1.0:
            raise ConfigError(
                f"preprocess.near_copy_radius must be in [0, 1), got {self.near_copy_radius}"
            )
        names = (*NORMALIZATION_TABLES, "custom")
        if self.normalization not in names:
            raise ConfigError(
                f"preprocess.normalization must be one of {names}, got {self.normalization!r}"
            )
        if self.normalization == "custom":
            if len(self.ranges) != N_ARM_JOINTS:
                raise ConfigError(
                    f"preprocess.ranges needs 16 (min, max) pairs for 'custom' normalization, "
                    f"got {len(self.ranges)}"
                )
            try:
                normalization_ranges(np.asarray(self.ranges, dtype=np.float64))
            except ValueError as exc:
                raise ConfigError(f"preprocess.ranges: {exc}") from None
        elif self.ranges:
            raise ConfigError(
                f"preprocess.ranges is only used with normalization 'custom', not "
                f"{self.normalization!r}"
            )
        if not 0 <= self.duplicate_decimals <= 12:
            raise ConfigError(
                f"preprocess.duplicate_decimals must be in [0, 12], got {self.duplicate_decimals}"
            )
        if not 0.0 <= self.test_fraction < 1.0:
            raise ConfigError(
                f"preprocess.test_fraction must be in [0, 1), got {self.test_fraction}"
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"preprocess.seed must be a non-negative integer, got {self.seed!r}")
        if self.chip_reduce not in CHIP_REDUCE_RULES:
            raise ConfigError(
                f"preprocess.chip_reduce must be one of {CHIP_REDUCE_RULES}, "
                f"got {self.chip_reduce!r}"
            )
        if not 0.0 <= self.binarize_threshold < 255.0:
            raise ConfigError(
                f"preprocess.binarize_threshold must be in [0, 255), got {self.binarize_threshold}"
            )

    @classmethod
    def from_dict(cls, data: dict[str, Any], where: str = "preprocess") -> PreprocessConfig:
        """Build from a dict (a TOML table / JSON object); errors name `where.key`."""
        return _config_from_dict(cls, data, where)

    def normalization_ranges(self) -> np.ndarray:
        """The (16, 2) min/max table in degrees this config normalizes with."""
        if self.normalization == "custom":
            return normalization_ranges(np.asarray(self.ranges, dtype=np.float64))
        return normalization_ranges(self.normalization)
