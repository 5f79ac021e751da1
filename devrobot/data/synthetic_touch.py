"""Synthetic touches covering every possible contact of a skin part (training set of SPEC 6.2).

A touch is a binary vector over a part's chips (hand: 9 = fingertips index, middle, ring,
little, thumb, then the 4 palm chips; forearm: 23, in ``CHIP_SLOTS`` order). The thesis trains
the MRF-SOMs on touches that cover the whole skin rather than on babbling data; here a touch is
a contiguous patch of chips.

Neighbour rule (``chip_adjacency``). Chip centres are the mean taxel positions of each chip in
``part_layout(f"left_{kind}")`` (no pybullet). Chips are split into islands: the forearm is one
island (3-D centre distances on the cylinder stand in for distances on the unrolled surface);
on the hand every fingertip is its own island (its positions are in its own phalanx frame) and
the palm is one island. Two chips of the same island are neighbours when their centre distance
is at most ``NEIGHBOUR_FACTOR[kind]`` times the smallest centre distance between two chips of
one island of that part. Forearm, factor 1.25: the nearest chips lie 23.6, 24.7 and 29.2 mm
apart (the triangles around a chip), the next ones 35 mm and more, so every chip gets its 3-5
surrounding triangles. Hand palm, factor 1.7: the 4 palm triangles form a 2 x 2 block with side
pairs 23-37 mm apart and diagonal pairs 40 mm apart; the factor keeps the 4 side pairs only.
Chips of different islands are never neighbours.

Patches (``chip_patches``). A patch of size k is a connected set of k chips of the neighbour
graph: grown from each chip by adding, one at a time, a neighbour of the chips taken so far;
every such set is enumerated (all ties in distance are kept), so size 1 gives one patch per
chip and size 2 one per neighbour pair. An island smaller than k gives no patch of size k
(a fingertip patch never spans two fingers). Duplicate patches are dropped.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from devrobot.icub import CHIP_SLOTS, FINGERTIP_ORDER
from devrobot.sim.skin_layout import part_layout

__all__ = [
    "NEIGHBOUR_FACTOR",
    "chip_adjacency",
    "chip_centres",
    "chip_islands",
    "chip_patches",
    "region_of_chip",
    "synthetic_touches",
]

NEIGHBOUR_FACTOR: dict[str, float] = {"forearm": 1.25, "hand": 1.7}
"""Chips are neighbours when their centre distance is <= this times the part's smallest one."""

_KINDS = ("hand", "forearm")
_N_FINGERTIPS = len(FINGERTIP_ORDER)


def _check_kind(kind: str) -> str:
    if kind not in _KINDS:
        raise ValueError(f"part_kind must be one of {_KINDS}, got {kind!r}")
    return kind


@cache
def _centres(kind: str) -> np.ndarray:
    layout = part_layout(f"left_{kind}")
    return np.array(
        [layout.positions[layout.chip_of_slot == c].mean(axis=0) for c in range(layout.n_chips)]
    )


def chip_centres(kind: str) -> np.ndarray:
    """(n_chips, 3) mean taxel position of each chip, in its link frame (left part)."""
    return _centres(_check_kind(kind)).copy()


def chip_islands(kind: str) -> np.ndarray:
    """(n_chips,) island id: forearm all 0; hand fingertips 0..4 each alone, palm chips 5."""
    n_chips = len(CHIP_SLOTS[_check_kind(kind)])
    if kind == "forearm":
        return np.zeros(n_chips, dtype=np.int64)
    islands = np.full(n_chips, _N_FINGERTIPS, dtype=np.int64)
    islands[:_N_FINGERTIPS] = np.arange(_N_FINGERTIPS)
    return islands


@cache
def _adjacency(kind: str) -> np.ndarray:
    centres = _centres(kind)
    islands = chip_islands(kind)
    distance = np.linalg.norm(centres[:, None] - centres[None], axis=-1)
    same_island = (islands[:, None] == islands[None]) & ~np.eye(len(islands), dtype=bool)
    if not same_island.any():
        return same_island
    limit = NEIGHBOUR_FACTOR[kind] * distance[same_island].min()
    return same_island & (distance <= limit)


def chip_adjacency(kind: str) -> np.ndarray:
    """(n_chips, n_chips) symmetric bool neighbour graph of the chips (see module doc)."""
    return _adjacency(_check_kind(kind)).copy()


def chip_patches(kind: str, size: int) -> list[tuple[int, ...]]:
    """Every connected set of ``size`` chips, as sorted chip-index tuples, in sorted order."""
    adjacency = _adjacency(_check_kind(kind))
    if size < 1:
        raise ValueError(f"patch size must be >= 1, got {size}")
    neighbours = [frozenset(np.flatnonzero(row).tolist()) for row in adjacency]
    current = {frozenset([c]) for c in range(len(neighbours))}
    for _ in range(size - 1):
        grown = set()
        for patch in current:
            frontier = set().union(*(neighbours[c] for c in patch)) - patch
            grown.update(patch | {c} for c in frontier)
        current = grown
    return sorted(tuple(sorted(p)) for p in current)


def synthetic_touches(part_kind: str, sizes=(1, 2, 3), rng=None) -> np.ndarray:
    """(n, n_chips) uint8: every patch of every size in ``sizes``, deduplicated.

    Rows are ordered by size, then lexicographically by chip indices; ``rng`` (None, int or
    Generator) shuffles the rows when given.
    """
    _check_kind(part_kind)
    n_chips = len(CHIP_SLOTS[part_kind])
    patches = []
    for size in sorted(set(int(s) for s in sizes)):
        patches.extend(chip_patches(part_kind, size))
    touches = np.zeros((len(patches), n_chips), dtype=np.uint8)
    for row, patch in enumerate(patches):
        touches[row, list(patch)] = 1
    if rng is not None:
        touches = touches[np.random.default_rng(rng).permutation(len(touches))]
    return touches


def region_of_chip(kind: str) -> list[str]:
    """Region name of each chip.

    forearm: "quadrant_0".."quadrant_3" by the angle of the chip centre around the cylinder
    axis (z), quadrant q centred on q * 90 degrees from +x (boundaries at 45 + q * 90, so no
    chip lies on a boundary); hand: "fingers" for the 5 fingertips, "palm" for the 4 palm chips.
    """
    if _check_kind(kind) == "hand":
        n_chips = len(CHIP_SLOTS["hand"])
        return ["fingers"] * _N_FINGERTIPS + ["palm"] * (n_chips - _N_FINGERTIPS)
    centres = _centres("forearm")
    angle = np.degrees(np.arctan2(centres[:, 1], centres[:, 0]))
    quadrant = np.floor((angle + 45.0) / 90.0).astype(int) % 4
    return [f"quadrant_{q}" for q in quadrant]
