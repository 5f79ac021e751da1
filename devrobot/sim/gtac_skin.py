"""The 15 GTac units of the GTac-like hand, read from PyBullet's contacts (seed 003; SPEC 2.2, 2.4).

One unit per finger section (`devrobot.sim.hands.gtac`, frame order k = 3 f + s), each a 4 x 4
grid of piezoresistive taxels at 2.5 mm pitch (FA-I, normal force) around the centre of the
section's palmar face and a Hall sensor under it (SA-II, 3-axis gross force: x, y shear, z
normal), in the unit's frame (x along the phalanx towards the tip, y across, z out of the face).

Per physics step, vectorized over the hand's contact points (numpy, one `getLinkStates` call):
  - a point presses a unit when it lies on the unit's face (within its length and width plus
    `FACE_MARGIN_M`, at most `FACE_DEPTH_M` from the face plane) on the unit's link; its force
    on the unit F = N n + f1 d1 + f2 d2 (normal force and the two lateral friction forces of
    the point, N, turned into the unit frame). The pressing force is -F_z (N, >= 0).
  - FA-I: PyBullet gives a convex contact only 1-2 points, so every point's pressing force is
    spread over the 16 taxels by the elastomer cover's footprint, a Gaussian of
    `FOOTPRINT_SIGMA_M` around the point (weights normalized to 1: the force is conserved;
    as `HandModel.pad_spread_m` does for pads); taxel counts = baseline + `FA_GAIN` x force.
  - SA-II: the summed force of the unit's points (x, y shear from the friction forces, z the
    pressing normal force) x `SA_GAIN` + baseline + a magnetic offset that follows the unit's
    orientation: D_k (R_k^T e) counts, e the unit vector of a fixed stray field in the world
    and D_k a random (3, 3) matrix of the unit scaled to spectral norm `DRIFT_COUNTS`, so
    turning a unit shifts its SA-II by at most 2 x DRIFT_COUNTS = 20 counts (vector norm)
    even without contact: the disturbance Algorithm 1's contact gate removes (< T2 = 25).
  - counts: + Gaussian noise (`FA_NOISE`, `SA_NOISE` counts, from the scene's sensor
    Generator), rounded to integers, FA-I clipped to 0..`FA_MAX` (12-bit ADC), SA-II to
    +-`SA_MAX` (16-bit signed).

Units and scales (raw counts, the paper's "digital form"): FA-I `FA_GAIN` = 200 counts/N of
taxel force, so a section pressed with 1 N reads SR = 200 above its baseline; SA-II `SA_GAIN`
= 100 counts/N. A firm grasp (0.5-2 N per section) puts SR in the hundreds: eq. 6's
a dBz + (1 - a) SR = 0.3 x 100 F + 0.7 x 200 F = 170 F, so a finger with two sections at
~1 N passes T_g = 100 (averaged over its 3 sections); ecs_features' T1 = 60 (0.3 N) and
T2 = 25 (0.25 N) detect a touch well above the noise (after the 6-frame moving average: SR
~1.2 counts sd, |dB| ~0.5); a tactile event (|d| > 20 counts per frame) is a change of 0.1 N
of a section's force (FA) or 0.2 N (SA) within 1/150 s.

Calibration (baselines, drift matrices) comes from its own seed (`GTacSkin(seed=...)`), the
same for every scene built with it, so a session rebuilt from a checkpoint reads the same
sensors; per-frame noise comes from the Generator passed to `read`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devrobot.sim.hands.gtac import section_frames
from devrobot.sim.hands.hand import Hand, quaternion_matrices

try:  # the per-frame kernel; `GTacSkin.physical_numpy` gives the same numbers (tested)
    from numba import njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised only without numba
    HAVE_NUMBA = False

N_UNITS = 15
GRID = 4
TAXEL_PITCH_M = 0.0025
N_TAXELS = GRID * GRID
N_SIGNALS = N_TAXELS + 3  # 19 per unit
RAW_PER_FRAME = N_UNITS * N_SIGNALS  # 285

FA_GAIN = 200.0  # counts per N of taxel normal force
SA_GAIN = 100.0  # counts per N of the unit's gross force (each axis)
FA_NOISE = 1.5  # counts (1 sd) per taxel
SA_NOISE = 1.0  # counts (1 sd) per axis
FA_MAX = 4095  # 12-bit
SA_MAX = 32767  # 16-bit signed
FA_BASELINE = (60.0, 220.0)  # counts: each taxel's unloaded reading, uniform in this range
SA_BASELINE_SD = 400.0  # counts: the Hall sensor's static field at rest (per axis)
DRIFT_COUNTS = 10.0  # counts: spectral norm of a unit's stray-field coupling D_k
STRAY_FIELD = np.array([0.35, -0.55, -0.76]) / np.linalg.norm([0.35, -0.55, -0.76])
FOOTPRINT_SIGMA_M = 0.0025  # m: the elastomer cover's spread (one taxel pitch)
FACE_MARGIN_M = 0.002  # m: a point this far beyond a face's edge still presses it
FACE_DEPTH_M = 0.004  # m: points within this distance of the face plane press it
_SENSED = np.array([1.0, 1.0, -1.0])  # force on the unit -> (x shear, y shear, z pressing)
_UNITS = np.arange(N_UNITS)


def taxel_positions() -> np.ndarray:
    """(16, 2) taxel centres (m) in the unit frame, row-major: row r (1..4) along y, column c
    (1..4) along x (the ``ecs_features`` order: x_e uses columns, y_e rows)."""
    offsets = (np.arange(GRID) - (GRID - 1) / 2) * TAXEL_PITCH_M
    rows, cols = np.meshgrid(offsets, offsets, indexing="ij")
    return np.stack([cols.ravel(), rows.ravel()], axis=1)


@dataclass
class SkinReading:
    """One frame of the 15 units: raw counts (285,) int64 in the frame-contract order, and the
    noiseless physical values behind them: taxel forces (15, 16) N, unit forces (15, 3) N
    (x, y shear, z pressing) and the magnetic offsets (15, 3) counts."""

    counts: np.ndarray
    taxel_force: np.ndarray
    unit_force: np.ndarray
    offset: np.ndarray


class GTacSkin:
    """The 15 GTac units of `hand` (a `Hand` of the GTac model); `seed` fixes the calibration."""

    def __init__(self, hand: Hand, seed: int = 0) -> None:
        self.hand = hand
        frames = section_frames()
        names = [f.name for f in frames]
        pads = [p.name for p in hand.model.pads]
        if names != pads:
            raise ValueError(f"hand {hand.model.name!r} has pads {pads}; GTac units are {names}")
        self.unit_link = np.array([hand.link_index[f.link] for f in frames], dtype=np.int64)
        if len(set(self.unit_link.tolist())) != N_UNITS:
            raise ValueError("every GTac unit needs a link of its own")
        self._unit_of_link = {int(k): u for u, k in enumerate(self.unit_link)}
        self.origin = np.array([f.origin for f in frames])  # (15, 3) m, link frame
        self.rotation = np.array([f.rotation for f in frames], dtype=float)  # unit -> link
        self.half = np.array([[f.half_length, f.half_width] for f in frames])
        self.taxels = taxel_positions()
        self._unit_links = self.unit_link.tolist()
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), 3_0_0_3]))
        self.fa_baseline = rng.uniform(*FA_BASELINE, size=(N_UNITS, N_TAXELS))
        self.sa_baseline = rng.normal(0.0, SA_BASELINE_SD, size=(N_UNITS, 3))
        coupling = rng.normal(size=(N_UNITS, 3, 3))
        coupling /= np.linalg.norm(coupling, ord=2, axis=(1, 2))[:, None, None]
        self.drift = DRIFT_COUNTS * coupling
        # link index + 1 (the base is -1) -> unit, -1 for links without a unit
        self._unit_lookup = np.full(max(hand.link_index.values()) + 2, -1, dtype=np.int64)
        self._unit_lookup[self.unit_link + 1] = np.arange(N_UNITS)

    # -- geometry -------------------------------------------------------------------------------
    def unit_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """World origins (15, 3) m and rotations (15, 3, 3) (unit -> world) of the 15 units."""
        c = self.hand.backend.client
        states = c.getLinkStates(self.hand.body, self._unit_links)
        link_pos = np.array([s[4] for s in states])
        link_rot = quaternion_matrices(np.array([s[5] for s in states]))
        origin = link_pos + np.matmul(link_rot, self.origin[:, :, None])[:, :, 0]
        return origin, link_rot @ self.rotation

    def offsets(self, unit_rot: np.ndarray) -> np.ndarray:
        """(15, 3) SA-II magnetic offsets (counts) of units with rotations (15, 3, 3)."""
        field = STRAY_FIELD @ unit_rot  # (15, 3): R_k^T e
        return np.matmul(self.drift, field[:, :, None])[:, :, 0]

    # -- reading --------------------------------------------------------------------------------
    def contact_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The hand's contact points now: link (n,), world position on the hand (n, 3) m, force
        on the hand (n, 3) N (normal + both lateral friction forces). Self-contacts count on
        both links (the force reversed on the second)."""
        body = self.hand.body
        points = self.hand.backend.client.getContactPoints(bodyA=body)
        if not points:
            return np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros((0, 3))
        # columns of getContactPoints: 2 bodyB, 3 linkA, 4 linkB, 5 posA, 6 posB, 7 normal on
        # B (from B to A), 9 normal force, 10/11 lateral friction 1 and its direction, 12/13
        links = np.array([p[3] for p in points], np.int64)
        where = np.array([p[5] for p in points])
        scalars = np.array([(p[9], p[10], p[12]) for p in points])  # (n, 3) N
        dirs = np.array([(p[7], p[11], p[13]) for p in points])  # (n, 3, 3)
        force = np.matmul(scalars[:, None, :], dirs)[:, 0]  # N n + f1 d1 + f2 d2
        own = np.array([p[2] == body for p in points])
        if own.any():  # a self-contact presses both links
            links = np.concatenate([links, [p[4] for p, o in zip(points, own) if o]])
            where = np.concatenate([where, [p[6] for p, o in zip(points, own) if o]])
            force = np.concatenate([force, -force[own]])
        return links, where, force

    def physical(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Noiseless (taxel forces (15, 16) N, unit forces (15, 3) N, unit rotations (15, 3,
        3) unit -> world): `physical_numpy`'s numbers from one compiled call."""
        if not HAVE_NUMBA:
            return self.physical_numpy()
        links, where, force = self.contact_arrays()
        states = self.hand.backend.client.getLinkStates(self.hand.body, self._unit_links)
        link_pos = np.array([s[4] for s in states])
        link_quat = np.array([s[5] for s in states])
        return _skin_kernel(
            links, where, force, link_pos, link_quat, self._unit_lookup, self.origin,
            self.rotation, self.half, self.taxels, FACE_MARGIN_M, FACE_DEPTH_M,
            0.5 / FOOTPRINT_SIGMA_M**2,
        )  # fmt: skip

    def physical_numpy(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`physical` in numpy (the reference the compiled kernel is tested against)."""
        links, where, force = self.contact_arrays()
        origin, rot = self.unit_poses()
        taxel_force = np.zeros((N_UNITS, N_TAXELS))
        unit_force = np.zeros((N_UNITS, 3))
        if not links.size:
            return taxel_force, unit_force, rot
        unit = self._unit_lookup[np.clip(links + 1, 0, len(self._unit_lookup) - 1)]
        keep = unit >= 0
        if not keep.any():
            return taxel_force, unit_force, rot
        unit, where, force = unit[keep], where[keep], force[keep]
        r = rot[unit]  # (n, 3, 3) unit -> world
        # world -> unit frame: local = R_k^T (p - o_k), forces likewise (row vector @ R)
        local = np.matmul((where - origin[unit])[:, None, :], r)[:, 0]
        f_unit = np.matmul(force[:, None, :], r)[:, 0]
        half = self.half[unit]
        on_face = (
            (np.abs(local[:, 0]) <= half[:, 0] + FACE_MARGIN_M)
            & (np.abs(local[:, 1]) <= half[:, 1] + FACE_MARGIN_M)
            & (np.abs(local[:, 2]) <= FACE_DEPTH_M)
        )
        if not on_face.any():
            return taxel_force, unit_force, rot
        unit, local, f_unit = unit[on_face], local[on_face], f_unit[on_face]
        sensed = f_unit * _SENSED  # the object's push on the sensor: x, y shear, z pressing (+)
        onehot = (unit[:, None] == _UNITS).astype(float)  # (n, 15)
        unit_force = onehot.T @ sensed
        pressing = np.maximum(sensed[:, 2], 0.0)
        d2 = ((local[:, None, :2] - self.taxels[None]) ** 2).sum(axis=2)  # (n, 16) m^2
        d2 -= d2.min(axis=1, keepdims=True)  # the nearest taxel weighs 1
        weight = np.exp(d2 * (-0.5 / FOOTPRINT_SIGMA_M**2))
        weight *= (pressing / weight.sum(axis=1))[:, None]  # each point's force, conserved
        taxel_force = onehot.T @ weight
        return taxel_force, unit_force, rot

    def read(self, rng: np.random.Generator | None) -> SkinReading:
        """One frame of raw counts now (noise from `rng`; None: noiseless, still rounded)."""
        taxel_force, unit_force, rot = self.physical()
        offset = self.offsets(rot)
        fa = self.fa_baseline + FA_GAIN * taxel_force
        sa = self.sa_baseline + SA_GAIN * unit_force + offset
        if rng is not None:
            fa = fa + rng.normal(0.0, FA_NOISE, fa.shape)
            sa = sa + rng.normal(0.0, SA_NOISE, sa.shape)
        counts = np.empty((N_UNITS, N_SIGNALS), dtype=np.int64)
        counts[:, :N_TAXELS] = np.clip(np.rint(fa), 0, FA_MAX)
        counts[:, N_TAXELS:] = np.clip(np.rint(sa), -SA_MAX, SA_MAX)
        return SkinReading(counts.reshape(-1), taxel_force, unit_force, offset)


if HAVE_NUMBA:

    @njit(cache=True, nogil=True)
    def _skin_kernel(links, where, force, link_pos, link_quat, lookup, origin, rotation, half,
                     taxels, margin, depth, inv_2s2):  # fmt: skip
        """`GTacSkin.physical_numpy` point by point: unit frames from the links' poses, each
        contact point on a unit's face into that unit's force and taxel footprint."""
        n_units = origin.shape[0]
        rot = np.empty((n_units, 3, 3))
        org = np.empty((n_units, 3))
        link_rot = np.empty((3, 3))
        for k in range(n_units):
            x, y, z, w = link_quat[k, 0], link_quat[k, 1], link_quat[k, 2], link_quat[k, 3]
            link_rot[0, 0] = 1 - 2 * (y * y + z * z)
            link_rot[0, 1] = 2 * (x * y - z * w)
            link_rot[0, 2] = 2 * (x * z + y * w)
            link_rot[1, 0] = 2 * (x * y + z * w)
            link_rot[1, 1] = 1 - 2 * (x * x + z * z)
            link_rot[1, 2] = 2 * (y * z - x * w)
            link_rot[2, 0] = 2 * (x * z - y * w)
            link_rot[2, 1] = 2 * (y * z + x * w)
            link_rot[2, 2] = 1 - 2 * (x * x + y * y)
            for i in range(3):
                org[k, i] = link_pos[k, i]
                for j in range(3):
                    org[k, i] += link_rot[i, j] * origin[k, j]
                    total = 0.0
                    for m in range(3):
                        total += link_rot[i, m] * rotation[k, m, j]
                    rot[k, i, j] = total
        taxel_force = np.zeros((n_units, taxels.shape[0]))
        unit_force = np.zeros((n_units, 3))
        local = np.empty(3)
        f = np.empty(3)
        d2 = np.empty(taxels.shape[0])
        for p in range(links.shape[0]):
            slot = links[p] + 1
            if slot < 0 or slot >= lookup.shape[0] or lookup[slot] < 0:
                continue
            u = lookup[slot]
            for j in range(3):  # R_u^T (p - o_u) and R_u^T F
                local[j] = 0.0
                f[j] = 0.0
                for m in range(3):
                    local[j] += (where[p, m] - org[u, m]) * rot[u, m, j]
                    f[j] += force[p, m] * rot[u, m, j]
            if (abs(local[0]) > half[u, 0] + margin or abs(local[1]) > half[u, 1] + margin
                    or abs(local[2]) > depth):  # fmt: skip
                continue
            unit_force[u, 0] += f[0]
            unit_force[u, 1] += f[1]
            unit_force[u, 2] -= f[2]  # pressing is +
            pressing = max(-f[2], 0.0)
            low = np.inf
            for t in range(taxels.shape[0]):
                dx, dy = local[0] - taxels[t, 0], local[1] - taxels[t, 1]
                d2[t] = dx * dx + dy * dy
                low = min(low, d2[t])
            total = 0.0
            for t in range(taxels.shape[0]):
                d2[t] = np.exp(-(d2[t] - low) * inv_2s2)
                total += d2[t]
            for t in range(taxels.shape[0]):
                taxel_force[u, t] += pressing * d2[t] / total
        return taxel_force, unit_force, rot
