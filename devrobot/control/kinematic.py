"""Fast kinematic sampling of labeled configurations: no dynamics, swept moves that stop at
first contact, the way a real arm is stopped by its own body.

Each move of the random-step walk (`RandomStepBabbler.next_targets`) goes from the last recorded
configuration q0 toward the new target q1 along the joint-space segment q(s) = q0 + s (q1 - q0).

Stopping rule (documented and tested):
1. Certified steps. Between PyBullet checks the sweep advances on collision proxies that hold
   every collision shape as Bullet sees it (`devrobot.sim.proxies`): a lower bound on the signed
   distance of each link pair, and bounds on how fast it can change along the segment (the
   joints of only one of the two links' chains, with their lever arms; eqs. M, T there). From a
   point where every pair keeps a positive margin, the next stretch over which no margin can be
   used up is certified, so no link can pass through another, however thin. PyBullet is asked
   only where a margin is used up, and at the end of the move. Where the certified steps
   shrink below `bisection_tolerance / max travel` the sweep takes that smallest step (as the
   stepped sweep's floor), so it always progresses.
2. The sweep stops at the first checked s where a pair that was apart at q0 is in contact
   (penetration > 0): the arm touched something.
3. If at that s any penetration exceeds `max_depth` (the skin's compliance), bisect between the
   last certified s and it until 0 < depth <= max_depth (or `max_bisections` are spent; then
   the contact-free end is taken). A recorded configuration is never deeper than `max_depth`.
4. Pairs already touching at q0 may stay in contact (sliding along the surface) as long as they
   stay within `max_depth` (their margin is G + max_depth); rule 3 applies to them too.
5. Without any contact the move reaches q1.

The labels are PyBullet's, as before: the skin reads the contacts of the last check, at the
recorded configuration, which a replay of that configuration reproduces. What changed with the
certified steps is where the checks fall, hence where a stopping move stops (the first checked
contact): the same seed gives other stopping configurations than the stepped sweep, with the
same rule. `sweep_stepped` is that earlier sweep, kept as the reference and for a world with
other bodies (the proxies know only the torso): fixed steps of at most `sweep_step` of relative
travel (14 mm by default, less than a finger's 15 mm thickness), shortened near pairs by
conservative advancement on PyBullet's distances.

A restart pose (a jump, not a sweep) that penetrates deeper than `max_depth` is redrawn.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devrobot.config import KinematicConfig, RandomStepConfig
from devrobot.control.babbling import RandomStepBabbler
from devrobot.sim.proxies import CollisionProxies

DEG = np.pi / 180.0


@dataclass
class SweepResult:
    """Where a move stopped: fraction s of the segment, configuration, why, and cost."""

    s: float
    motors_deg: np.ndarray
    reason: str  # "target", "contact" or "depth"
    checks: int  # PyBullet collision queries, the start's included
    depth: float
    evaluations: int = 0  # proxy bound evaluations of the certified sweep


class KinematicSampler:
    """Random-step walk in the kinematic scene with swept, contact-stopped moves."""

    def __init__(
        self,
        scene,
        config: KinematicConfig,
        babbling: RandomStepConfig,
        rng: np.random.Generator,
    ) -> None:
        self.scene = scene
        self.config = config
        self.walk = RandomStepBabbler(babbling, rng)
        torso = scene.torso
        self.radii = torso.motion_radii()  # (links + 1, joints)
        self.coupling = torso.coupling
        side_of = {link + 1: part.split("_", 1)[0] for link, part in torso.link_part.items()}
        self.arm_rows = [
            np.array([r for r, sd in side_of.items() if sd == side], dtype=np.int64)
            for side in ("left", "right")
        ]
        self.articulated_hands = torso.config.hand_joints != "none"
        # The certified sweep needs the torso alone in the world (the proxies know its links).
        alone = scene.backend.client.getNumBodies() == 1
        self.proxies = CollisionProxies(torso) if alone else None
        self.current: np.ndarray | None = None
        self.redrawn = 0
        self._last_query = None  # (configuration, result): the sweep starts where the last ended

    @property
    def moves(self) -> int:
        return self.walk.moves

    settled = True  # every kinematic sample counts

    def state(self) -> dict:
        """JSON-ready state for checkpoints: the walk and the current configuration."""
        return {"walk": self.walk.state(), "current": self.current.tolist(),
                "redrawn": self.redrawn}  # fmt: skip

    def load_state(self, state: dict, scene=None) -> None:
        walk = state["walk"]
        self.walk.targets = np.asarray(walk["targets"], dtype=float)
        self.walk.moves = int(walk["moves"])
        self.current = np.asarray(state["current"], dtype=float)
        self.redrawn = int(state["redrawn"])
        self._last_query = None
        self.scene.set_configuration(self.current)

    def reissue(self, scene=None) -> None:
        """Nothing to re-send: there are no motor targets in kinematic mode."""

    def reset(self) -> np.ndarray:
        torso = self.scene.torso
        targets = self.walk.initial_targets(torso.rest_motors_deg, torso.clip_motors)
        self.current = self._place_restart(targets)
        return self.current

    def _place_restart(self, targets: np.ndarray) -> np.ndarray:
        """Jump to a restart pose; redraw while it penetrates deeper than max_depth."""
        for _ in range(100):
            self.scene.set_configuration(targets)
            if self.scene.max_penetration() <= self.config.max_depth:
                return targets.copy()
            self.redrawn += 1
            for side in ("left", "right"):
                self.walk._random_pose(side)
            targets = self.scene.torso.clip_motors(self.walk.targets)
            self.walk.targets = targets
        raise RuntimeError("kinematic sampler: no restart pose within max_depth after 100 draws")

    def next_sample(self) -> SweepResult:
        """Babble one move, sweep it, leave the scene at the stopping configuration."""
        q0 = self.current
        restart = (self.walk.moves + 1) % self.walk.config.restart_every == 0
        q1 = self.walk.next_targets(self.scene.torso.clip_motors).copy()
        if restart:
            self.current = self._place_restart(q1)
            return SweepResult(1.0, self.current, "target", 1, self.scene.max_penetration())
        result = self.sweep(q0, q1)
        self.current = result.motors_deg
        # The walk continues from where the arm stopped.
        self.walk.targets = result.motors_deg.copy()
        return result

    # -- the sweep ------------------------------------------------------------------------------
    def _probe(self, joint_rad: np.ndarray) -> tuple[np.ndarray, ...]:
        """Contacts at link-joint angles (rad): link_a, link_b, pair keys, signed distances (m)
        (the stepped sweep's view of `scene.probe`)."""
        ids, distance = self.scene.probe(joint_rad)
        link_b = np.where(ids[:, 1] == self.scene.torso.body, ids[:, 3], -2)  # -2: another body
        return ids[:, 2], link_b, link_b * 1000 + ids[:, 2], distance

    def sweep(self, q0: np.ndarray, q1: np.ndarray) -> SweepResult:
        """Sweep q0 -> q1 (motor degrees) by the stopping rule; the scene is left at the result."""
        if self.proxies is None:
            return self.sweep_stepped(q0, q1)
        cfg = self.config
        scene = self.scene
        j0 = self.coupling @ (q0 * DEG)
        dj = self.coupling @ ((q1 - q0) * DEG)  # link-joint change per unit s (rad)
        last = self._last_query
        if last is not None and (last[0] is q0 or np.array_equal(last[0], q0)):
            start = last[1]
        else:
            start = scene.probe(j0)
        here = start
        s = 0.0
        checks = 1
        evaluations = 0
        while True:
            s_next, s_safe, n = self.proxies.walk(j0, dj, s, cfg.bisection_tolerance,
                                                  cfg.max_depth, start, here)  # fmt: skip
            evaluations += n
            if n == 0:  # no motion at all
                scene.set_configuration(q1)
                return SweepResult(1.0, q1, "target", checks, scene.max_penetration())
            here = scene.probe(j0 + s_next * dj)
            checks += 1
            distance = here[1]
            depth = float(max(0.0, -distance.min())) if len(distance) else 0.0
            if depth > cfg.max_depth:
                result, probe = self._bisect(j0, dj, q0, q1, s_safe, s_next, checks)
                result.evaluations = evaluations
                return self._finish(result, probe)
            if depth > 0 and self._new_contact(start, here):
                return self._finish(SweepResult(s_next, q0 + s_next * (q1 - q0), "contact",
                                                checks, depth, evaluations), here)  # fmt: skip
            if s_next >= 1.0:
                return self._finish(SweepResult(1.0, q1.copy(), "target", checks, depth,
                                                evaluations), here)  # fmt: skip
            s = s_next

    def _new_contact(self, start, here) -> bool:
        """Whether a link pair penetrates in `here` that did not at the sweep's start."""
        index = self.proxies.pair_index
        (ids0, d0), (ids, d) = start, here
        before = set(index[ids0[d0 < 0, 2] + 1, ids0[d0 < 0, 3] + 1].tolist())
        return any(p not in before for p in index[ids[d < 0, 2] + 1, ids[d < 0, 3] + 1].tolist())

    def sweep_stepped(self, q0: np.ndarray, q1: np.ndarray) -> SweepResult:
        """The stepped sweep (module docstring): PyBullet checks at most `sweep_step` of
        relative travel apart. The reference for `sweep`, and the rule with other bodies."""
        cfg = self.config
        j0 = self.coupling @ (q0 * DEG)
        dj = self.coupling @ ((q1 - q0) * DEG)  # link-joint change per unit s (rad)
        travel = self.radii @ np.abs(dj)  # (links + 1,) max displacement per unit s (m)
        max_travel = float(travel.max())
        if max_travel <= 0:
            self.scene.set_configuration(q1)
            return SweepResult(1.0, q1, "target", 1, self.scene.max_penetration())
        # Nothing near: no two points approach each other by more than sweep_step between
        # checks (less than the thinnest link, so nothing can be jumped over). Near pairs slow
        # it further. Relative travel: moving vs static links <= the mover's travel; links of
        # one arm form a chain, so their relative travel <= the descendant's; the two arms add
        # up; articulated fingers are siblings on a hand and add up too.
        side_max = [float(travel[rows].max(initial=0.0)) for rows in self.arm_rows]
        relative = sum(side_max) + (max(side_max) if self.articulated_hands else 0.0)
        far_step = cfg.sweep_step / max(relative, 1e-12)
        min_step = cfg.bisection_tolerance / max_travel

        def q_at(s: float) -> np.ndarray:
            return q0 + s * (q1 - q0)

        if self._last_query is not None and np.array_equal(self._last_query[0], q0):
            link_a, link_b, keys, distance = self._last_query[1]
        else:
            link_a, link_b, keys, distance = self._probe(j0)
        touching0 = set(keys[distance < 0].tolist())
        s = 0.0
        checks = 1
        while True:
            # Conservative advancement from the current check's separated pairs.
            step = far_step
            if len(distance):
                apart = distance >= 0
                rel = travel[link_a[apart] + 1] + travel[np.maximum(link_b[apart], -1) + 1]
                if len(rel):
                    with np.errstate(divide="ignore"):
                        step = min(step, float(np.min(distance[apart] / rel)))
            s_next = min(1.0, s + max(step, min_step))
            probe = self._probe(j0 + s_next * dj)
            link_a, link_b, keys, distance = probe
            checks += 1
            depth = float(max(0.0, -distance.min())) if len(distance) else 0.0
            if depth > cfg.max_depth:
                return self._finish(self._bisect(j0, dj, q0, q1, s, s_next, checks, keyed=True)[0])
            if depth > 0 and any(k not in touching0 for k in keys[distance < 0].tolist()):
                return self._finish(SweepResult(s_next, q_at(s_next), "contact", checks, depth),
                                    probe)  # fmt: skip
            if s_next >= 1.0:
                return self._finish(SweepResult(1.0, q1.copy(), "target", checks, depth), probe)
            s = s_next

    def _finish(self, result: SweepResult, probe=None) -> SweepResult:
        """Remember the last probe (the next sweep starts there) and leave the scene in sync."""
        self._last_query = (result.motors_deg, probe) if probe is not None else None
        return result

    def _bisect(self, j0, dj, q0, q1, s_lo: float, s_hi: float, checks: int, keyed=False):
        """Find s in (s_lo, s_hi] with 0 < depth <= max_depth; s_lo is within max_depth.
        Returns the result and the probe at its s (the scene is left there): `scene.probe`'s
        (ids, distances), or the stepped sweep's view of it when `keyed`."""
        cfg = self.config

        def probe_at(s: float):
            probe = self._probe(j0 + s * dj) if keyed else self.scene.probe(j0 + s * dj)
            distance = probe[-1]
            return probe, (float(max(0.0, -distance.min())) if len(distance) else 0.0)

        for _ in range(cfg.max_bisections):
            mid = 0.5 * (s_lo + s_hi)
            checks += 1
            probe, depth = probe_at(mid)
            if depth > cfg.max_depth:
                s_hi = mid
            elif depth > 0.0:
                return SweepResult(mid, q0 + mid * (q1 - q0), "depth", checks, depth), probe
            else:
                s_lo = mid
            if (s_hi - s_lo) <= 1e-6:
                break
        checks += 1
        probe, depth = probe_at(s_lo)
        return SweepResult(s_lo, q0 + s_lo * (q1 - q0), "depth", checks, depth), probe
