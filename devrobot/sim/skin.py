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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devrobot.config import SkinConfig
from devrobot.icub import SKIN_PARTS
from devrobot.sim.skin_layout import PartLayout, all_part_layouts
from devrobot.sim.torso import ContactArrays, Torso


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
        self._part_rows = [
            (part, rows, self.taxel_slot[rows])
            for p, part in enumerate(SKIN_PARTS)
            for rows in [np.flatnonzero(self.taxel_part == p)]
        ]
        self._link_has_skin = np.zeros(len(torso.link_names) + 1, dtype=bool)  # row = link + 1
        self._link_has_skin[np.asarray(list(self.link_taxels), dtype=np.int64) + 1] = True
        self.n_chips = {part: self.layouts[part].n_chips for part in SKIN_PARTS}
        self._chip_flat_offset = np.cumsum([0] + [self.n_chips[p] for p in SKIN_PARTS])
        self._taxel_chip_flat = self._chip_flat_offset[self.taxel_part] + self.taxel_chip
        # Force at which a taxel reaches touch_threshold (inverse of the sensor curve), a hair up.
        cfg = self.config
        self._felt_force = (
            -cfg.saturation_force * np.log1p(-min(cfg.touch_threshold, 254.999) / 255.0) * 1.001
        )
        self._zero_ports = {
            part: np.zeros(len(self.layouts[part].positions)) for part in SKIN_PARTS
        }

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
        return self._split_chips(self._activation(forces)[2])

    def touched_part_pairs(self, contacts: ContactArrays) -> set[tuple[str, str]]:
        """Body parts pressing on each other (F > 0); other bodies are called 'external'."""
        if len(contacts) == 0:
            return set()
        f_eff = self.effective_forces(contacts)
        body = self.torso.body
        part = self.torso.link_part
        pairs = set()
        for i in np.flatnonzero(f_eff > 0):
            a = part.get(int(contacts.link_a[i]), "?") if contacts.body_a[i] == body else "external"
            b = part.get(int(contacts.link_b[i]), "?") if contacts.body_b[i] == body else "external"
            pairs.add((min(a, b), max(a, b)))
        return pairs
