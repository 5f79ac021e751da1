"""Contacts -> taxel values for the four skin ports, per chip.

After one contact query (`Torso.contacts()`), everything is numpy: each contact point on a skin
link presses with an effective normal force `F = max(solver force, stiffness * penetration)`
(the solver force in dynamic mode, the penetration depth through the skin's compliance in
kinematic mode, where there is no solver). PyBullet reports only 1-2 points between convex
shapes, so each point's footprint is spread over the neighbouring taxels with a Gaussian kernel
of radius `spread_sigma`, gated by the taxel normal facing the contact:

    f_t = sum_c F_c exp(-|p_t - p_c|^2 / (2 sigma^2)) [n_t . n_c >= cos_max_angle]   (kernel)
    v_t = 255 (1 - exp(-f_t / saturation_force))                                    (sensor)

Touch means surfaces within `contact_margin` (0.5 mm): such a contact is always felt by its
nearest facing taxel, whatever the force (so softer or more saturating skins never miss a real
contact, and a kinematic replay feels the resting contacts of a dynamic run); solver forces at
larger gaps (Bullet's speculative contacts) are not touch.
`pressure` mode adds Gaussian noise to active taxels and quantizes to 8 bits (0..255);
`icubsim` mode reads 255 on every taxel of a chip with any active taxel, 0 elsewhere, as
iCub_SIM does. A taxel is active when its noise-free value reaches `touch_threshold`.

The kernel spread runs in compiled numba kernels when numba is importable (a few us per readout
instead of ~15 numpy calls per pressed link); otherwise in numpy (`_taxel_forces_numpy`). Both
evaluate the same formulas on the same points in the same order; they differ only in the last
bits of the three-term dot products (BLAS fuses multiply-adds, the kernels do not), far below
anything the 8-bit ports or the chip threshold can see.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devrobot.config import SkinConfig
from devrobot.icub import SKIN_PARTS
from devrobot.sim.skin_layout import PartLayout, all_part_layouts
from devrobot.sim.torso import ContactArrays, Torso

try:  # optional accelerator; the numpy path computes the same forces
    from numba import njit
    from numba import types as nt

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised only without numba
    HAVE_NUMBA = False


@dataclass
class SkinReading:
    """One readout: the port vectors and the noise-free chip activation per part."""

    ports: dict[str, np.ndarray]  # part -> (192,) or (384,) float values 0..255
    chips_touched: dict[str, np.ndarray]  # part -> (n_chips,) bool
    touched_part_pairs: set[tuple[str, str]]  # body parts in contact (sorted name pairs)


class Skin:
    """The four skin ports of the torso (left/right hand and forearm)."""

    def __init__(self, torso: Torso, config: SkinConfig | None = None, rng=None) -> None:
        self.torso = torso
        self.config = config or SkinConfig()
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.layouts: dict[str, PartLayout] = all_part_layouts(self.config.positions_dir)
        # Flatten all taxels of all parts into one array, grouped by simulated link.
        rows = []  # (sim link, part index, slot, position(3), normal(3), chip)
        for p, part in enumerate(SKIN_PARTS):
            layout = self.layouts[part]
            for slot in layout.taxel_slots:
                link_index, pose = torso.mount(layout.links[slot])
                pos = pose[:3, :3] @ layout.positions[slot] + pose[:3, 3]
                nrm = pose[:3, :3] @ layout.normals[slot]
                rows.append((link_index, p, slot, pos, nrm, layout.chip_of_slot[slot]))
        rows.sort(key=lambda r: (r[0], r[1], r[2]))
        self.taxel_link = np.array([r[0] for r in rows], dtype=np.int64)
        self.taxel_part = np.array([r[1] for r in rows], dtype=np.int64)
        self.taxel_slot = np.array([r[2] for r in rows], dtype=np.int64)
        self.taxel_position = np.array([r[3] for r in rows])  # sim-link frame, metres
        self.taxel_normal = np.array([r[4] for r in rows])
        self.taxel_chip = np.array([r[5] for r in rows], dtype=np.int64)
        self.link_taxels: dict[int, slice] = {}
        for link in np.unique(self.taxel_link):
            idx = np.flatnonzero(self.taxel_link == link)
            self.link_taxels[int(link)] = slice(int(idx[0]), int(idx[-1]) + 1)
        self._taxel_sq = (self.taxel_position**2).sum(1)
        # For the kernels: taxel rows [first, stop) of each link (row link + 1; none: 0, 0) and
        # one (n_taxels, 7) table: position, normal, |position|^2.
        self._link_rows = np.zeros((len(torso.link_names) + 1, 2), dtype=np.int64)
        for link, sl in self.link_taxels.items():
            self._link_rows[link + 1] = sl.start, sl.stop
        self._taxel_table = np.column_stack(
            [self.taxel_position, self.taxel_normal, self._taxel_sq]
        ).astype(np.float64)
        self._part_rows = [
            (part, rows, self.taxel_slot[rows])
            for p, part in enumerate(SKIN_PARTS)
            for rows in [np.flatnonzero(self.taxel_part == p)]
        ]
        self._link_has_skin = np.zeros(len(torso.link_names) + 1, dtype=bool)  # row = link + 1
        self._link_has_skin[np.asarray(list(self.link_taxels), dtype=np.int64) + 1] = True
        self.n_chips = {part: self.layouts[part].n_chips for part in SKIN_PARTS}
        self._chip_flat_offset = np.cumsum([0] + [self.n_chips[p] for p in SKIN_PARTS])
        self._taxel_chip_flat = (self._chip_flat_offset[self.taxel_part] + self.taxel_chip).astype(
            np.int64
        )
        # Force at which a taxel reaches touch_threshold (inverse of the sensor curve), a hair up.
        cfg = self.config
        self._felt_force = (
            -cfg.saturation_force * np.log1p(-min(cfg.touch_threshold, 254.999) / 255.0) * 1.001
        )
        # Body-part codes for `touched_part_pairs`, numbered in name order (so that the smaller
        # code is the smaller name): row link + 1 of the robot, then 'external' for other bodies.
        names = sorted(set(torso.link_part.values()) | {"?", "external"})
        self._link_part_code = np.array(
            [
                names.index(torso.link_part.get(link, "?"))
                for link in range(-1, len(torso.link_names))
            ],
            dtype=np.int64,
        )
        self._link_part_names = names
        self._external_code = names.index("external")
        self._pair_names = [(a, b) for a in names for b in names]  # code a * len(names) + b
        # One readout is one flat buffer: part p's port is [_port_offset[p], _port_offset[p + 1]).
        self._port_offset = np.cumsum(
            [0] + [len(self.layouts[p].positions) for p in SKIN_PARTS], dtype=np.int64
        )
        self._port_index = self._port_offset[self.taxel_part] + self.taxel_slot
        self._zero_ports = {
            part: np.zeros(len(self.layouts[part].positions)) for part in SKIN_PARTS
        }
        self._values = np.empty(len(self.taxel_link))  # kernel scratch: taxel values, active
        self._active = np.empty(len(self.taxel_link), dtype=np.int64)
        self._analysed: tuple | None = None  # (contacts, config, analysis) of the last query

    # -- readout ---------------------------------------------------------------------------------
    def effective_forces(self, contacts: ContactArrays) -> np.ndarray:
        """F per contact point (N): 0 for surfaces farther apart than `contact_margin`; else
        the solver force or stiffness x penetration, whichever is larger, and at least the
        force that is just felt. One definition of touch for dynamic runs, kinematic sampling
        and replay: the solver holds resting contacts at ~0 penetration (a kinematic pose of
        the same configuration has no solver force) and pushes speculatively at gaps up to the
        breaking threshold (not touch)."""
        gate = contacts.distance <= self.config.contact_margin
        pressed = self.config.stiffness * np.maximum(0.0, -contacts.distance)
        force = np.maximum(np.maximum(contacts.force, pressed), self._felt_force)
        return np.where(gate, force, 0.0)

    def taxel_forces(self, contacts: ContactArrays) -> np.ndarray:
        """Spread contact forces onto taxels: (n_taxels,) kernel-weighted force sum (N)."""
        analysis = self._analyse(contacts)
        if analysis is None:
            return self._taxel_forces_numpy(contacts)
        f_eff, points, links, _, ids, values = analysis
        forces = np.zeros(len(self.taxel_link))
        if len(points) == 0:
            return forces
        cfg = self.config
        origins, rotations = self.torso.link_world_poses(links.tolist())
        _spread_points(
            forces, points, links, origins, rotations, f_eff, ids, values, self._link_rows,
            self._taxel_table, cfg.contact_margin, 1.0 / (2.0 * cfg.spread_sigma**2),
            cfg.cos_max_angle, self._felt_force,
        )  # fmt: skip
        return forces

    def _analyse(self, contacts: ContactArrays) -> tuple | None:
        """One compiled pass over the contacts (memoized for the last ContactArrays): effective
        forces, the points that press skin links, those links, the touched part-pair codes,
        and the packed arrays. None without numba, for no contacts, or for arrays of other
        dtypes than PyBullet's (the numpy path then handles them)."""
        if not HAVE_NUMBA or len(contacts) == 0:
            return None
        memo = self._analysed
        if memo is not None and memo[0] is contacts and memo[1] is self.config:
            return memo[2]
        ids, values = contacts.packed_ids, contacts.packed_values
        if ids is None or values is None:
            ids = np.column_stack(
                [contacts.body_a, contacts.body_b, contacts.link_a, contacts.link_b]
            )
            values = np.column_stack(
                [contacts.position_a, contacts.position_b, contacts.normal_on_b,
                 contacts.distance, contacts.force]
            )  # fmt: skip
        cfg = self.config
        try:
            f_eff, packed = _analyse_contacts(
                self.torso.body, ids, values, self._link_has_skin, self._link_part_code,
                self._external_code, len(self._link_part_names), cfg.contact_margin,
                cfg.stiffness, self._felt_force,
            )  # fmt: skip
        except TypeError:  # arrays of other dtypes than PyBullet's (int64 ids, float64 values)
            return None
        m, n_links = int(packed[0]), int(packed[1])
        analysis = (
            f_eff, packed[3 : 3 + m], packed[3 + m : 3 + m + n_links],
            packed[3 + m + n_links :], ids, values,
        )  # fmt: skip
        self._analysed = (contacts, self.config, analysis)
        return analysis

    def _taxel_forces_numpy(self, contacts: ContactArrays) -> np.ndarray:
        """`taxel_forces` in numpy (the reference, and the path without numba)."""
        cfg = self.config
        forces = np.zeros(len(self.taxel_link))
        if len(contacts) == 0:
            return forces
        f_eff = self.effective_forces(contacts)
        body = self.torso.body
        has_skin = self._link_has_skin
        # Each contact can press a skin link on side A (outward normal -n_B) and/or side B (+n_B).
        ia = np.flatnonzero((contacts.body_a == body) & (f_eff > 0) & has_skin[contacts.link_a + 1])
        ib = np.flatnonzero((contacts.body_b == body) & (f_eff > 0) & has_skin[contacts.link_b + 1])
        if len(ia) + len(ib) == 0:
            return forces
        link = np.concatenate([contacts.link_a[ia], contacts.link_b[ib]])
        point = np.concatenate([contacts.position_a[ia], contacts.position_b[ib]])
        normal = np.concatenate([-contacts.normal_on_b[ia], contacts.normal_on_b[ib]])
        index = np.concatenate([ia, ib])
        force = f_eff[index]
        close = contacts.distance[index] <= cfg.contact_margin
        links = np.unique(link)
        origins, rotations = self.torso.link_world_poses(links.tolist())
        inv_two_sigma2 = 1.0 / (2.0 * cfg.spread_sigma**2)
        for origin, rot, li in zip(origins, rotations, links.tolist()):
            sel = link == li
            sl = self.link_taxels[li]
            p_local = (point[sel] - origin) @ rot  # (k, 3) in the link frame
            n_local = normal[sel] @ rot
            taxels = self.taxel_position[sl]
            # |t - p|^2 = |t|^2 - 2 t.p + |p|^2, (T, k)
            d2 = self._taxel_sq[sl, None] - 2.0 * taxels @ p_local.T + (p_local**2).sum(1)
            facing = self.taxel_normal[sl] @ n_local.T >= cfg.cos_max_angle
            weights = np.exp(-d2 * inv_two_sigma2) * facing  # kernel
            f = force[sel]
            w_max = weights.max(axis=0)
            # A touch is always felt by the nearest facing taxel.
            weak = close[sel] & (w_max > 0) & (f * w_max < self._felt_force)
            if weak.any():
                f = np.where(weak, self._felt_force / np.maximum(w_max, 1e-300), f)
            forces[sl] += weights @ f
        return forces

    def read(self, contacts: ContactArrays, forces: np.ndarray | None = None) -> SkinReading:
        """Port vectors of the four parts for these contacts (draws noise in pressure mode).

        `forces`: the contacts' taxel forces if already computed (`taxel_forces`)."""
        cfg = self.config
        if forces is None:
            forces = self.taxel_forces(contacts)
        pairs = self.touched_part_pairs(contacts)
        if not forces.any():
            return SkinReading(
                {p: v.copy() for p, v in self._zero_ports.items()},
                {p: np.zeros(self.n_chips[p], dtype=bool) for p in SKIN_PARTS},
                pairs,
            )
        if HAVE_NUMBA:
            n_active, chip_flat = self._activate_compiled(forces)
            flat = np.zeros(self._port_offset[-1])
            if cfg.mode == "icubsim":
                _icubsim_ports(chip_flat, self._taxel_chip_flat, self._port_index, flat)
            else:
                noise = self.rng.normal(0.0, cfg.noise_std, size=n_active)  # sensor noise
                _pressure_ports(self._values, self._active, noise, self._port_index, flat)
            ports = {
                part: flat[self._port_offset[p] : self._port_offset[p + 1]]
                for p, part in enumerate(SKIN_PARTS)
            }
            return SkinReading(ports, self._split_chips(chip_flat), pairs)
        values, active, chip_flat = self._activation(forces)
        if cfg.mode == "icubsim":
            out = np.where(chip_flat[self._taxel_chip_flat], 255.0, 0.0)
        else:
            out = np.zeros_like(values)
            on = np.flatnonzero(active)
            noisy = values[on] + self.rng.normal(0.0, cfg.noise_std, size=len(on))  # sensor noise
            out[on] = np.clip(np.rint(noisy), 1.0, 255.0)  # 8-bit quantization
        ports = {}
        for part, rows, slots in self._part_rows:
            port = self._zero_ports[part].copy()
            port[slots] = out[rows]
            ports[part] = port
        return SkinReading(ports, self._split_chips(chip_flat), pairs)

    def _activation(self, forces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Noise-free taxel values, active taxels and active chips (flat over all parts)."""
        values = 255.0 * (1.0 - np.exp(-forces / self.config.saturation_force))  # sensor
        active = values >= self.config.touch_threshold
        chip_flat = np.zeros(self._chip_flat_offset[-1], dtype=bool)
        chip_flat[self._taxel_chip_flat[active]] = True
        return values, active, chip_flat

    def _split_chips(self, chip_flat: np.ndarray) -> dict[str, np.ndarray]:
        return {
            part: chip_flat[self._chip_flat_offset[p] : self._chip_flat_offset[p + 1]]
            for p, part in enumerate(SKIN_PARTS)
        }

    def chips_touched(
        self, contacts: ContactArrays | None = None, forces: np.ndarray | None = None
    ) -> dict[str, np.ndarray]:
        """Noise-free chip activation per part (the ground truth of what the skin feels)."""
        if forces is None:
            forces = self.taxel_forces(contacts)
        if HAVE_NUMBA:
            return self._split_chips(self._activate_compiled(forces)[1])
        return self._split_chips(self._activation(forces)[2])

    def _activate_compiled(self, forces: np.ndarray) -> tuple[int, np.ndarray]:
        """`_activation` in a kernel: the number of active taxels (their rows in
        `self._active[:n]`, values in `self._values`) and a fresh flat chip vector."""
        cfg = self.config
        chip_flat = np.zeros(self._chip_flat_offset[-1], dtype=bool)
        n_active = _activate(
            forces, cfg.saturation_force, cfg.touch_threshold, self._taxel_chip_flat,
            self._values, self._active, chip_flat,
        )  # fmt: skip
        return n_active, chip_flat

    def touched_part_pairs(self, contacts: ContactArrays) -> set[tuple[str, str]]:
        """Body parts pressing on each other (F > 0); other bodies are called 'external'."""
        if len(contacts) == 0:
            return set()
        analysis = self._analyse(contacts)
        if analysis is not None:
            names = self._pair_names
            return {names[c] for c in analysis[3].tolist()}
        f_eff = self.effective_forces(contacts)
        body = self.torso.body
        part = self.torso.link_part
        pairs = set()
        for i in np.flatnonzero(f_eff > 0):
            a = part.get(int(contacts.link_a[i]), "?") if contacts.body_a[i] == body else "external"
            b = part.get(int(contacts.link_b[i]), "?") if contacts.body_b[i] == body else "external"
            pairs.add((min(a, b), max(a, b)))
        return pairs


# -- compiled kernels (numba) ------------------------------------------------------------------
if HAVE_NUMBA:
    _I1, _I2 = nt.int64[:], nt.int64[:, :]
    _F1, _F2, _F3 = nt.float64[:], nt.float64[:, :], nt.float64[:, :, :]
    _F, _B1 = nt.float64, nt.boolean[:]

    @njit(cache=True, nogil=True)
    def _maximum(a: float, b: float) -> float:
        """np.maximum for two floats (NaN wins)."""
        if a != a or a >= b:
            return a
        return b

    @njit(cache=True, nogil=True)
    def _effective_force(distance, force, margin, stiffness, felt):
        """`Skin.effective_forces` of one contact (N)."""
        if not distance <= margin:  # gate: touching surfaces only
            return 0.0
        pressed = stiffness * _maximum(0.0, -distance)
        return _maximum(_maximum(force, pressed), felt)

    # Explicit argument types (any strides): one compiled version, loaded from the cache at import.
    @njit((nt.int64, _I2, _F2, _B1, _I1, nt.int64, nt.int64, _F, _F, _F), cache=True,
          nogil=True)  # fmt: skip
    def _analyse_contacts(
        body, ids, values, has_skin, part_code, external, n_codes, margin, stiffness, felt
    ):
        """Effective force per contact (`Skin.effective_forces`) and, packed in one int array
        [m, n_links, n_pairs, points (m), links (n_links), pairs (n_pairs)]:

        - the contact points that press a skin link: i for side A of contact i, -(i + 1) for
          side B; all A sides first (contact order), then all B sides (as the numpy path);
        - the pressed links, ascending;
        - the codes lo * n_codes + hi (lo <= hi) of the body-part pairs in contact with F > 0,
          ascending (`Skin.touched_part_pairs`; 'external' for other bodies).
        ids columns: body_a, body_b, link_a, link_b; values column 9: distance, 10: force.
        """
        n = len(ids)
        f_eff = np.empty(n)
        for i in range(n):
            f_eff[i] = _effective_force(values[i, 9], values[i, 10], margin, stiffness, felt)
        points = np.empty(2 * n, dtype=np.int64)
        used = np.zeros(len(has_skin), dtype=np.bool_)
        seen = np.zeros(n_codes * n_codes, dtype=np.bool_)
        m = 0
        for side in range(2):
            for i in range(n):
                on_robot, row = ids[i, side] == body, ids[i, 2 + side] + 1
                if on_robot and f_eff[i] > 0 and has_skin[row]:
                    points[m] = i if side == 0 else -(i + 1)
                    used[row] = True
                    m += 1
        for i in range(n):
            if f_eff[i] > 0:
                a = part_code[ids[i, 2] + 1] if ids[i, 0] == body else external
                b = part_code[ids[i, 3] + 1] if ids[i, 1] == body else external
                seen[min(a, b) * n_codes + max(a, b)] = True
        links = np.flatnonzero(used) - 1
        pairs = np.flatnonzero(seen)
        packed = np.empty(3 + m + len(links) + len(pairs), dtype=np.int64)
        packed[0], packed[1], packed[2] = m, len(links), len(pairs)
        packed[3 : 3 + m] = points[:m]
        packed[3 + m : 3 + m + len(links)] = links
        packed[3 + m + len(links) :] = pairs
        return f_eff, packed

    @njit((_F1, _I1, _I1, _F2, _F3, _F1, _I2, _F2, _I2, _F2, _F, _F, _F, _F), cache=True,
          nogil=True)  # fmt: skip
    def _spread_points(
        forces, points, links, origins, rotations, f_eff, ids, values, link_rows, taxels,
        margin, inv_two_sigma2, cos_max, felt,
    ):  # fmt: skip
        """Add the Gaussian footprint of every pressing point to `forces` (the kernel equation of
        the module doc), link by link, as `Skin._taxel_forces_numpy` does. values columns:
        position_a 0-2, position_b 3-5, normal_on_b 6-8, distance 9; taxels columns: position
        0-2, normal 3-5, |position|^2 6."""
        m = len(points)
        for k in range(len(links)):
            li = links[k]
            kc = 0
            for j in range(m):
                code = points[j]
                kc += (ids[code, 2] if code >= 0 else ids[-code - 1, 3]) == li
            p_local = np.empty((kc, 3))
            n_local = np.empty((kc, 3))
            p_sq = np.empty(kc)
            f = np.empty(kc)
            close = np.empty(kc, dtype=np.bool_)
            c = 0
            for j in range(m):
                code = points[j]
                if code >= 0:  # side A, pressed along -n_B
                    i, col0, sign = code, 0, -1.0
                    if ids[i, 2] != li:
                        continue
                else:
                    i, col0, sign = -code - 1, 3, 1.0
                    if ids[i, 3] != li:
                        continue
                d0 = values[i, col0] - origins[k, 0]
                d1 = values[i, col0 + 1] - origins[k, 1]
                d2 = values[i, col0 + 2] - origins[k, 2]
                n0 = sign * values[i, 6]
                n1 = sign * values[i, 7]
                n2 = sign * values[i, 8]
                for col in range(3):  # into the link frame: (p - origin) R, n R
                    r0, r1, r2 = rotations[k, 0, col], rotations[k, 1, col], rotations[k, 2, col]
                    p_local[c, col] = d0 * r0 + d1 * r1 + d2 * r2
                    n_local[c, col] = n0 * r0 + n1 * r1 + n2 * r2
                p_sq[c] = p_local[c, 0] ** 2 + p_local[c, 1] ** 2 + p_local[c, 2] ** 2
                f[c] = f_eff[i]
                close[c] = values[i, 9] <= margin
                c += 1
            first, stop = link_rows[li + 1, 0], link_rows[li + 1, 1]
            weights = np.empty((stop - first, kc))
            w_max = np.empty(kc)
            for t in range(first, stop):
                tx, ty, tz = taxels[t, 0], taxels[t, 1], taxels[t, 2]
                nx, ny, nz = taxels[t, 3], taxels[t, 4], taxels[t, 5]
                for c in range(kc):
                    # |t - p|^2 = |t|^2 - 2 t.p + |p|^2
                    dot = 2.0 * tx * p_local[c, 0] + 2.0 * ty * p_local[c, 1]
                    dot += 2.0 * tz * p_local[c, 2]
                    dist2 = taxels[t, 6] - dot + p_sq[c]
                    cos = nx * n_local[c, 0] + ny * n_local[c, 1] + nz * n_local[c, 2]
                    x = -dist2 * inv_two_sigma2
                    if cos >= cos_max:
                        w = np.exp(x)  # kernel
                    elif x <= 700.0:  # exp(x) * 0 is exactly 0 (x = NaN fails the test)
                        w = 0.0
                    else:
                        w = np.exp(x) * 0.0
                    weights[t - first, c] = w
                    w_max[c] = w if t == first else _maximum(w_max[c], w)
            for c in range(kc):
                # A touch is always felt by the nearest facing taxel.
                if close[c] and w_max[c] > 0 and f[c] * w_max[c] < felt:
                    f[c] = felt / _maximum(w_max[c], 1e-300)
            for t in range(first, stop):
                acc = 0.0
                for c in range(kc):
                    acc += weights[t - first, c] * f[c]
                forces[t] += acc

    @njit((_F1, _F, _F, _I1, _F1, _I1, _B1), cache=True, nogil=True)
    def _activate(forces, saturation_force, touch_threshold, taxel_chip_flat, values, active,
                  chips):  # fmt: skip
        """`Skin._activation` into buffers: noise-free taxel values (sensor equation), the
        active taxels' rows (ascending) and active chips (flat); returns the active count."""
        m = 0
        for t in range(len(forces)):
            f = forces[t]
            v = 0.0 if f == 0.0 else 255.0 * (1.0 - np.exp(-f / saturation_force))  # sensor
            values[t] = v
            if v >= touch_threshold:
                active[m] = t
                m += 1
                chips[taxel_chip_flat[t]] = True
        return m

    @njit((_F1, _I1, _F1, _I1, _F1), cache=True, nogil=True)
    def _pressure_ports(values, active, noise, port_index, out):
        """All four ports in one buffer `out` (zeros): the first len(noise) active taxels with
        their noise, 8-bit quantized and clipped to [1, 255]."""
        for j in range(len(noise)):
            t = active[j]
            v = np.rint(values[t] + noise[j])  # 8-bit quantization
            out[port_index[t]] = min(max(v, 1.0), 255.0) if v == v else v

    @njit((_B1, _I1, _I1, _F1), cache=True, nogil=True)
    def _icubsim_ports(chips, taxel_chip_flat, port_index, out):
        """iCub_SIM ports into `out` (zeros): 255 on every taxel of an active chip."""
        for t in range(len(taxel_chip_flat)):
            if chips[taxel_chip_flat[t]]:
                out[port_index[t]] = 255.0
