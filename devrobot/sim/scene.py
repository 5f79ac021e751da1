"""The self-touch scene: backend + torso + skin, stepped in control steps.

This is the one scene object: the babbling controllers drive it directly and the Gymnasium
env (`devrobot.envs.self_touch`) wraps it. It holds no controller logic and no recording; an
observer passed to `advance` is called after every physics step it asks for (sensor streams).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from devrobot.config import PhysicsConfig, SkinConfig, TorsoConfig
from devrobot.sim.backend import Backend, steps_per_period
from devrobot.sim.skin import Skin, SkinReading
from devrobot.sim.torso import ContactArrays, Torso

try:  # optional accelerator; the numpy check below gives the same verdicts
    from numba import njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised only without numba
    HAVE_NUMBA = False

_HEALTHY, _NON_FINITE, _TOO_FAST, _OUT_OF_LIMITS = 0, 1, 2, 3


@dataclass
class Health:
    """Why the physics was judged broken (empty when fine)."""

    reason: str = ""

    def __bool__(self) -> bool:
        return not self.reason


class SelfTouchScene:
    """The iCub-like torso alone in the world, with self-collision and the four skin ports."""

    def __init__(
        self,
        physics: PhysicsConfig | None = None,
        torso: TorsoConfig | None = None,
        skin: SkinConfig | None = None,
        control_dt: float = 0.0125,
        skin_rng: np.random.Generator | None = None,
        gui: bool = False,
    ) -> None:
        self.backend = Backend(physics or PhysicsConfig(), gui=gui)
        self.torso = Torso(self.backend, torso or TorsoConfig())
        self.skin = Skin(self.torso, skin or SkinConfig(), rng=skin_rng)
        self.control_dt = control_dt
        self.control_steps = steps_per_period(control_dt, self.backend.physics_dt, "control_dt")
        self._version = 0
        self._cache: dict[str, tuple[tuple[int, int], object]] = {}
        self._kinematic_dirty = False
        # Every motor reads at most one joint (hand joints frozen): the compiled decoding then
        # gives the same bits as the matrix product (one rounded product per motor, exact zeros).
        self._one_joint_per_motor = HAVE_NUMBA and bool(
            ((self.torso.decoding != 0).sum(axis=1) <= 1).all()
        )

    # -- clock and commands ---------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self.backend.time

    @property
    def n_motors(self) -> int:
        return len(self.torso.motor_names)

    def advance(
        self,
        n_control_steps: int = 1,
        on_step: Callable[[SelfTouchScene], None] | None = None,
        next_due_step: Callable[[], int] | None = None,
    ) -> None:
        """Run `n_control_steps` control steps of physics.

        If `on_step` is given, it is called after each physics step whose step count reaches
        `next_due_step()` (so sensor streams sample at physics resolution without a Python call
        per step when nothing is due).
        """
        backend = self.backend
        end = backend.step_count + n_control_steps * self.control_steps
        while backend.step_count < end:
            if on_step is None:
                backend.step(end - backend.step_count)
                break
            due = max(next_due_step(), backend.step_count + 1)
            backend.step(min(due, end) - backend.step_count)
            if backend.step_count >= due:
                on_step(self)

    # -- sensing (each quantity computed at most once per state, then cached) ------------------
    def _token(self) -> tuple[int, int]:
        return (self.backend.step_count, self._version)

    def _cached(self, key: str, compute):
        if self._kinematic_dirty:
            self.backend.detect_collisions()
            self._kinematic_dirty = False
        token = self._token()
        hit = self._cache.get(key)
        if hit is not None and hit[0] == token:
            return hit[1]
        value = compute()
        self._cache[key] = (token, value)
        return value

    def _state_changed(self, needs_detection: bool) -> None:
        self._version += 1
        self._kinematic_dirty = self._kinematic_dirty or needs_detection

    def contacts(self) -> ContactArrays:
        """Contacts at the current state (one query per state)."""
        return self._cached("contacts", self.torso.contacts)

    def taxel_forces(self) -> np.ndarray:
        """Kernel-spread contact force on every taxel (N), see `Skin.taxel_forces`."""
        return self._cached("forces", lambda: self.skin.taxel_forces(self.contacts()))

    def read_skin(self) -> SkinReading:
        """The four port vectors now (noise drawn once per state; later calls reuse it)."""
        return self._cached(
            "reading", lambda: self.skin.read(self.contacts(), forces=self.taxel_forces())
        )

    def chips_touched(self) -> dict[str, np.ndarray]:
        """Noise-free chip activation per part (ground truth)."""
        return self._cached("chips", lambda: self.skin.chips_touched(forces=self.taxel_forces()))

    def touched_part_pairs(self) -> set[tuple[str, str]]:
        return self._cached("pairs", lambda: self.skin.touched_part_pairs(self.contacts()))

    def joint_states(self) -> tuple[np.ndarray, np.ndarray]:
        """Link-joint positions (rad) and velocities (rad/s)."""
        return self._cached("joints", self.torso.joint_states)

    def motor_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(35,) motor positions (deg) and velocities (deg/s)."""

        def compute():
            q, dq = self.joint_states()
            torso = self.torso
            if not self._one_joint_per_motor:
                return torso.joint_rad_to_motor_deg(q), torso.joint_vel_to_motor_deg_s(dq)
            motors, velocities = np.empty(self.n_motors), np.empty(self.n_motors)
            _decode_motors(torso.decoding, q, dq, torso.locked_reading_deg, motors, velocities)
            return motors, velocities

        return self._cached("motors", compute)

    # -- kinematic mode -------------------------------------------------------------------------
    def set_configuration(self, motor_deg: np.ndarray) -> None:
        """Teleport to a configuration without dynamics; contacts are refreshed on demand."""
        self.torso.reset_motors(motor_deg)
        self._state_changed(needs_detection=True)

    def contact_distances(self) -> tuple[np.ndarray, np.ndarray]:
        """Lightweight query: (n, 4) ids (body_a, body_b, link_a, link_b), (n,) distances (m)."""
        return self._cached("distances", self.torso.contact_distances)

    def probe(self, joint_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Kinematic hot path: teleport to link-joint angles (rad) and return contact ids and
        distances, like `contact_distances()` after `set_configuration()`."""
        result = self.torso.probe_joint_configuration(joint_rad)
        self._state_changed(needs_detection=False)
        self._kinematic_dirty = False  # the probe just ran the detection
        self._cache["distances"] = (self._token(), result)
        return result

    def skin_is_quiet(self) -> bool:
        """True when no contact point is within the skin's `contact_margin` now: then no taxel
        feels anything, `read_skin()` reads all zeros and draws no noise (`Skin.read`), so the
        kinematic sampler skips it. Uses the cached contact distances of the last probe."""
        _, distance = self.contact_distances()
        return not (distance <= self.skin.config.contact_margin).any()

    def max_penetration(self) -> float:
        """Deepest interpenetration (m, >= 0) among current contacts."""
        contacts = self.contacts()
        return float(max(0.0, -contacts.distance.min())) if len(contacts) else 0.0

    # -- health and state -----------------------------------------------------------------------
    def check_health(self, max_velocity_deg: float, limit_tolerance_deg: float) -> Health:
        """NaN, exploding velocities or a joint far outside its limits mean a blow-up.

        The joint state is queried afresh (this is the safety net: it also sees changes made
        behind the scene's back) and then serves the other queries of this state."""
        q, dq = self.torso.joint_states()
        self._cache["joints"] = (self._token(), (q, dq))
        tol = float(np.radians(limit_tolerance_deg))
        lo, hi = self.torso.joint_limits[:, 0], self.torso.joint_limits[:, 1]
        if HAVE_NUMBA:
            verdict = _health_verdict(q, dq, lo, hi, tol, float(max_velocity_deg))
        else:
            verdict = _health_verdict_numpy(q, dq, lo, hi, tol, float(max_velocity_deg))
        if verdict == _NON_FINITE:
            return Health("non-finite joint state")
        if verdict == _TOO_FAST:
            return Health(f"joint velocity above {max_velocity_deg} deg/s")
        if verdict == _OUT_OF_LIMITS:
            return Health(f"joint more than {limit_tolerance_deg} deg outside its limits")
        return Health()

    def save_state(self, *, to_file: bool = False) -> tuple[int, int]:
        """(state id, step count) for `restore_state`; `to_file`: see `Backend.save_state`."""
        return self.backend.save_state(to_file=to_file), self.backend.step_count

    def restore_state(self, snapshot: tuple[int, int]) -> None:
        self.backend.restore_state(*snapshot)
        self._state_changed(needs_detection=True)  # PyBullet keeps the old contact list

    def restore_state_file(self, path, step_count: int) -> None:
        """Load a .bullet checkpoint (the clock is set to `step_count`)."""
        self.backend.restore_state_file(path, step_count)
        self._state_changed(needs_detection=True)

    def close(self) -> None:
        self.backend.close()


def _health_verdict_numpy(q, dq, lo, hi, tol: float, max_velocity_deg: float) -> int:
    """The first failed check of `check_health` (0: healthy); angles rad, velocities rad/s."""
    if not (np.isfinite(q).all() and np.isfinite(dq).all()):
        return _NON_FINITE
    if np.abs(dq).max(initial=0.0) * 180.0 / np.pi > max_velocity_deg:
        return _TOO_FAST
    if ((q < lo - tol) | (q > hi + tol)).any():
        return _OUT_OF_LIMITS
    return _HEALTHY


if HAVE_NUMBA:

    @njit(cache=True, nogil=True)
    def _health_verdict(q, dq, lo, hi, tol, max_velocity_deg):
        """`_health_verdict_numpy` in one pass per check."""
        for k in range(len(q)):
            if not (np.isfinite(q[k]) and np.isfinite(dq[k])):
                return _NON_FINITE
        fastest = 0.0
        for k in range(len(dq)):
            fastest = max(fastest, abs(dq[k]))
        if fastest * 180.0 / np.pi > max_velocity_deg:
            return _TOO_FAST
        for k in range(len(q)):
            if q[k] < lo[k] - tol or q[k] > hi[k] + tol:
                return _OUT_OF_LIMITS
        return _HEALTHY

    @njit(cache=True, nogil=True)
    def _decode_motors(decoding, q, dq, locked_reading_deg, motors, velocities):
        """`Torso.joint_rad_to_motor_deg` and `joint_vel_to_motor_deg_s` into `motors` (deg)
        and `velocities` (deg/s): the products with every joint, zeros included (so NaN and
        inf spread as in the matrix product), summed in order."""
        deg = np.pi / 180.0
        for m in range(decoding.shape[0]):
            position = 0.0
            velocity = 0.0
            for j in range(decoding.shape[1]):
                position += decoding[m, j] * q[j]
                velocity += decoding[m, j] * dq[j]
            motors[m] = position / deg + locked_reading_deg[m]
            velocities[m] = velocity / deg
