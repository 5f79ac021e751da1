"""Where every taxel sits: chip geometry on the collision surfaces of the torso's skin links.

A chip ("triangle") has 12 port slots: 10 taxels and 2 thermal pads at offsets 6 and 10
(always 0). This module places the chips of the four skin parts on the collision shapes of
`body_model` and returns one `PartLayout` per part with a row per port slot, exactly like the
skinGui `positions/*.txt` files: (x, y, z) in metres and the outward unit normal, both in the
frame of the link the taxel is mounted on; zero rows for pads and unused slots.

No pybullet here. Layout of the left side is computed and the right side is its mirror image
(y -> -y for positions and normals), matching the mirrored link frames of `body_model`.

- forearm: 23 triangles in 4 rings of 6 around the capsule's cylinder (one dorsal triangle of
  the wrist ring left out), covering the whole cylinder;
- hand: 4 palm triangles tiling the palm face (-y side of the left palm box), and one chip on
  each distal phalanx covering its palmar half and its tip, in the fingertip order index,
  middle, ring, little, thumb.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devrobot.icub import (
    CHIP_SLOTS,
    FINGERTIP_ORDER,
    PORT_SIZE,
    SKIN_PARTS,
    SLOTS_PER_CHIP,
    TAXEL_OFFSETS,
    part_kind,
)
from devrobot.sim import body_model as bm

# The 10 taxels of a triangle in barycentric-like 2-D coordinates of an "up" triangle with
# vertices (0, 0), (1, 0), (0.5, 1): the centre (offset 3), three near the corners and two on
# each edge. Listed in TAXEL_OFFSETS order (0, 1, 2, 3, 4, 5, 7, 8, 9, 11).
_TRIANGLE_TAXELS_UV = np.array(
    [
        [0.18, 0.10],  # 0 near corner A
        [0.39, 0.10],  # 1 edge AB
        [0.61, 0.10],  # 2 edge AB
        [0.50, 0.36],  # 3 centre
        [0.82, 0.10],  # 4 near corner B
        [0.71, 0.38],  # 5 edge BC
        [0.60, 0.64],  # 7 edge BC
        [0.50, 0.86],  # 8 near corner C
        [0.40, 0.64],  # 9 edge CA
        [0.29, 0.38],  # 11 edge CA
    ]
)


@dataclass(frozen=True)
class PartLayout:
    """Taxel geometry of one skin port.

    `positions`, `normals`: (port_size, 3) in the frame of `links[slot]` (metres / unit);
    `links`: (port_size,) link name per slot ('' for pads and unused slots);
    `chip_of_slot`: (port_size,) chip index 0..n_chips-1 for taxel slots, -1 elsewhere.
    """

    part: str
    positions: np.ndarray
    normals: np.ndarray
    links: tuple[str, ...]
    chip_of_slot: np.ndarray

    @property
    def n_chips(self) -> int:
        return int(self.chip_of_slot.max()) + 1

    @property
    def taxel_slots(self) -> np.ndarray:
        return np.flatnonzero(self.chip_of_slot >= 0)


def _triangle_uv(up: bool) -> np.ndarray:
    uv = _TRIANGLE_TAXELS_UV.copy()
    if not up:
        uv[:, 1] = 1.0 - uv[:, 1]
    return uv


def _forearm_chips() -> list[tuple[str, np.ndarray, np.ndarray]]:
    """23 chips on the left forearm capsule's cylinder: 4 rings x 6 triangles, one left out."""
    r = bm.FOREARM_RADIUS
    z_top, z_bottom = bm.FOREARM_CYLINDER
    rings, around = 4, 6
    ring_height = (z_top - z_bottom) / rings
    chips = []
    for ring in range(rings):
        for k in range(around):
            if ring == rings - 1 and k == 1:
                continue  # the 24th position (dorsal, wrist ring) carries no chip: 23 triangles
            # Alternate up/down triangles; each spans 2/6 of the circumference, offset by 1/6.
            up = (k + ring) % 2 == 0
            uv = _triangle_uv(up)
            phi0 = 2 * np.pi * (k / around) + (np.pi / around) * (ring % 2)
            phi = phi0 + (uv[:, 0] - 0.5) * (2 * np.pi / around) * 1.6
            z = z_top - ring_height * (ring + uv[:, 1] * 0.9 + 0.05)
            normals = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=1)
            positions = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)
            chips.append(("left_forearm", positions, normals))
    return chips


def _fingertip_chip(link: str, length: float) -> tuple[str, np.ndarray, np.ndarray]:
    """10 taxels on a distal phalanx: 6 on the palmar half of the cylinder, 4 on the cap."""
    r = bm.FINGER_RADIUS
    z_end = -length  # capsule cylinder ends here; the hemispherical cap goes below
    points, normals = [], []
    # Palmar side faces -y in the phalanx frame (fingers flex toward -y).
    for z_frac, phis in ((0.35, (-125.0, -90.0, -55.0)), (0.75, (-125.0, -90.0, -55.0))):
        z = -r + (z_end + r) * z_frac
        for phi_deg in phis:
            phi = np.radians(phi_deg)
            n = np.array([np.cos(phi), np.sin(phi), 0.0])
            points.append(np.array([0.0, 0.0, z]) + r * n)
            normals.append(n)
    # Cap: polar angle theta from -z, azimuth phi.
    for theta_deg, phi_deg in ((0.0, 0.0), (50.0, -90.0), (50.0, -10.0), (50.0, -170.0)):
        theta, phi = np.radians(theta_deg), np.radians(phi_deg)
        n = np.array([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), -np.cos(theta)])
        points.append(np.array([0.0, 0.0, z_end]) + r * n)
        normals.append(n)
    # Reorder so the centre taxel (offset 3) is the palmar middle one.
    order = [0, 2, 3, 1, 5, 4, 6, 7, 8, 9]
    return link, np.array(points)[order], np.array(normals)[order]


def _palm_chips() -> list[tuple[str, np.ndarray, np.ndarray]]:
    """4 triangles on the palm face (y = -half thickness), alternating up/down, 2 x 2 quadrants.

    Chip order: the two near the fingers first (thumb side, then little side), then the two near
    the wrist.
    """
    hx, hy, hz = bm.PALM_HALF_EXTENTS
    z_fingers = bm.PALM_CENTRE_Z - hz
    chips = []
    for row in range(2):
        for col in range(2):
            uv = 0.05 + 0.9 * _triangle_uv(up=(row + col) % 2 == 0)
            x = hx - (col + uv[:, 0]) * hx
            z = z_fingers + (row + uv[:, 1]) * hz
            positions = np.stack([x, np.full_like(x, -hy), z], axis=1)
            normals = np.tile([0.0, -1.0, 0.0], (len(x), 1))
            chips.append(("left_hand", positions, normals))
    return chips


def _left_part_chips(kind: str) -> list[tuple[str, np.ndarray, np.ndarray]]:
    if kind == "forearm":
        return _forearm_chips()
    finger_lengths = {name: lengths for name, _, lengths in bm.FINGERS}
    finger_lengths["thumb"] = bm.THUMB_PHALANGES
    tips = [_fingertip_chip(f"left_{f}_3", finger_lengths[f][2]) for f in FINGERTIP_ORDER]
    return tips + _palm_chips()


def part_layout(part: str) -> PartLayout:
    """The taxel layout of one skin port ('left_hand', 'right_forearm', ...)."""
    if part not in SKIN_PARTS:
        raise ValueError(f"unknown skin part {part!r}; expected one of {SKIN_PARTS}")
    side, kind = part.split("_", 1)
    size = PORT_SIZE[kind]
    positions = np.zeros((size, 3))
    normals = np.zeros((size, 3))
    links = [""] * size
    chip_of_slot = np.full(size, -1, dtype=np.int64)
    chips = _left_part_chips(kind)
    if len(chips) != len(CHIP_SLOTS[kind]):
        raise AssertionError(f"{kind}: {len(chips)} chips for {len(CHIP_SLOTS[kind])} slots")
    for chip_index, ((link, pos, nrm), slot) in enumerate(zip(chips, CHIP_SLOTS[kind])):
        for offset, p, n in zip(TAXEL_OFFSETS, pos, nrm):
            i = slot * SLOTS_PER_CHIP + offset
            positions[i] = p
            normals[i] = n / np.linalg.norm(n)
            links[i] = link if side == "left" else "right_" + link[len("left_") :]
            chip_of_slot[i] = chip_index
    if side == "right":
        positions[:, 1] *= -1.0
        normals[:, 1] *= -1.0
    return PartLayout(part, positions, normals, tuple(links), chip_of_slot)


def all_part_layouts() -> dict[str, PartLayout]:
    return {part: part_layout(part) for part in SKIN_PARTS}


def chip_count(part: str) -> int:
    return len(CHIP_SLOTS[part_kind(part)])
