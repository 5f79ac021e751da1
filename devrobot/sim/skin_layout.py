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
from pathlib import Path

import numpy as np

from devrobot.config import DEFAULT_REST_POSE
from devrobot.icub import (
    CHIP_SLOTS,
    FINGERTIP_ORDER,
    PORT_SIZE,
    SKIN_PARTS,
    SLOTS_PER_CHIP,
    TAXEL_OFFSETS,
    part_kind,
)
from devrobot.io.skingui import SkinPositionsError, read_positions, write_positions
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


def all_part_layouts(positions_dir: str | Path | None = None) -> dict[str, PartLayout]:
    """Layouts of the four parts: generated, or read from skinGui files in `positions_dir`."""
    if positions_dir:
        return {part: read_part_layout(part, Path(positions_dir) / f"{part}.txt")
                for part in SKIN_PARTS}  # fmt: skip
    return {part: part_layout(part) for part in SKIN_PARTS}


# ---------------------------------------------------------------------------------------------
# skinGui position files. A file holds the whole part in ONE frame, the part's root link
# (`<side>_hand` or `<side>_forearm`), as the iCub's files do; fingertip rows are expressed in
# the hand frame with the fingers at the default rest pose (`DEFAULT_REST_POSE`).

REPO_POSITIONS_DIR = Path(__file__).resolve().parents[2] / "urdf" / "skin" / "positions"


def root_link(part: str) -> str:
    return part  # 'left_hand' / 'left_forearm' are the link names of the part roots


def _rest_angles() -> dict[str, float]:
    model = bm.build_body_model()
    pose = dict(DEFAULT_REST_POSE)
    motors = {f"{side}_{m}": v for side in ("left", "right") for m, v in pose.items()}
    return bm.joint_angles_for(model, motors)


def _slot_links(part: str) -> tuple[str, ...]:
    """The link each slot's taxel is mounted on, per our chip assignment."""
    return part_layout(part).links


def layout_in_root_frame(layout: PartLayout) -> tuple[np.ndarray, np.ndarray]:
    """(positions, normals) of every slot in the part's root link frame at the rest pose."""
    model = bm.build_body_model()
    angles = _rest_angles()
    positions = np.zeros_like(layout.positions)
    normals = np.zeros_like(layout.normals)
    root = root_link(layout.part)
    for link in set(layout.links) - {""}:
        pose = bm.link_pose_in(model, link, root, angles)
        rows = np.array([name == link for name in layout.links])
        positions[rows] = layout.positions[rows] @ pose[:3, :3].T + pose[:3, 3]
        normals[rows] = layout.normals[rows] @ pose[:3, :3].T
    return positions, normals


def write_part_layout(part: str, path: str | Path) -> Path:
    """Write a part's generated layout as a skinGui positions file (root frame)."""
    positions, normals = layout_in_root_frame(part_layout(part))
    return write_positions(path, part, positions, normals)


def read_part_layout(part: str, path: str | Path) -> PartLayout:
    """A part's layout from a skinGui positions file (ours or a real iCub's).

    Rows are taken in the part's root frame; slots our chip map assigns to fingertips are moved
    into their distal-phalanx frames (rest-pose kinematics), so articulated fingers carry them.
    Rows of zeros are empty slots: they are not taxels, whatever the port map says.
    """
    data = read_positions(path)
    size = PORT_SIZE[part_kind(part)]
    if len(data) != size:
        raise SkinPositionsError(f"{path}: {len(data)} rows, expected {size} for {part}")
    model = bm.build_body_model()
    angles = _rest_angles()
    generated = part_layout(part)
    links = list(generated.links)
    chip_of_slot = generated.chip_of_slot.copy()
    positions = np.zeros((size, 3))
    normals = np.zeros((size, 3))
    valid = data.valid
    root = root_link(part)
    for slot in range(size):
        if chip_of_slot[slot] < 0 or not valid[slot]:
            chip_of_slot[slot] = -1
            links[slot] = ""
            continue
        pose = bm.link_pose_in(model, links[slot], root, angles)
        rot, origin = pose[:3, :3], pose[:3, 3]
        positions[slot] = rot.T @ (data.positions[slot] - origin)
        normal = rot.T @ data.normals[slot]
        normals[slot] = normal / max(np.linalg.norm(normal), 1e-12)
    return PartLayout(part, positions, normals, tuple(links), chip_of_slot)


def chip_touch_counts(values: np.ndarray, part: str) -> np.ndarray:
    """Messages in which each chip of `part` had any non-zero taxel.

    `values`: (n_messages, port_size) skin port vectors (port units); returns (n_chips,) int64
    in chip order (hand: index, middle, ring, little, thumb, palm 0-3; forearm: 23 triangles).
    """
    layout = part_layout(part)
    values = np.asarray(values)
    if values.ndim != 2 or values.shape[1] != layout.chip_of_slot.size:
        raise ValueError(
            f"{part}: expected (n, {layout.chip_of_slot.size}) port vectors, got {values.shape}"
        )
    slots = layout.taxel_slots
    chip_of_taxel = layout.chip_of_slot[slots]
    taxel_active = values[:, slots] != 0
    chip_active = np.stack(
        [taxel_active[:, chip_of_taxel == chip].any(axis=1) for chip in range(layout.n_chips)],
        axis=1,
    )
    return chip_active.sum(axis=0).astype(np.int64)


if __name__ == "__main__":
    REPO_POSITIONS_DIR.mkdir(parents=True, exist_ok=True)
    for skin_part in SKIN_PARTS:
        print(f"wrote {write_part_layout(skin_part, REPO_POSITIONS_DIR / f'{skin_part}.txt')}")


def chip_count(part: str) -> int:
    return len(CHIP_SLOTS[part_kind(part)])
