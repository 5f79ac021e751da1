"""Virtual tendons: servos wind elastic tendons whose paths cross chains of joints (SPEC 2.4).

PyBullet has no tendons, so the hand's tendon-driven joints are torque-controlled and this
module computes their torques every physics step (pure numpy / numba, no pybullet):

    stretch_t = s_t - sum_j r_tj(F_t) q_j            s: spool displacement (m), q: rad
    F_t       = k_t max(0, stretch_t)                 tension, never negative (slack pushes nothing)
    tau_j     = sum_t r_tj F_t - k_j (q_j - q0_j) - b_j dq_j      N m

Moment arms r_tj are constant, or follow the adaptive joint mechanism of seed 004 (eqs. 1-3)
where the route has a guide: the guide's distance from the fulcrum x grows with the load, so the
arm r = L sin(theta1) (eq. 1: T = L F sin theta1) grows with the tension:
    theta1 = atan(x sin(theta2 - beta) / (L - x cos(theta2 - beta)))       (eq. 2, the paper's
             "L - cos" read as L - x cos: the denominator must be a length)
    x      = x0 + F cos(theta1 + theta2 - beta) / k                          (eq. 3 plus the
             guide's rest offset x0: at zero load the paper's x = 0 would give no torque at all)
The pair is solved by fixed-point iteration warm-started from the previous step, and the
tension with it (two passes per step: the arm of the new tension, then the tension of that arm).

Servos move their angle towards the target at a limited speed and are back-driven when the
tension would need more than their stall torque (a weak motor slips). Stability is checked at
build time (`check_stability`): explicit damping needs b dt / I < 1 and the stiffest spring a
joint can feel needs dt^2 (k_j + sum_t k_t r_max^2) / I < 1, or the integration limit-cycles.
The part of a torque that would push a joint through its end stop is left to the stop
(`stop_torque`): PyBullet's limits act only after a joint has passed them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devrobot.sim.body_model import joint_transform, link_inertia
from devrobot.sim.hands.model import HandModel, JointSpring

try:  # the per-step kernel; the numpy functions below give the same numbers (tested)
    from numba import njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised only without numba
    HAVE_NUMBA = False

GUIDE_ITERATIONS = 3  # fixed-point iterations of eqs. 2-3 per pass
GUIDE_STOP = 0.9  # the guide travels at most this share of the lever L


class UnstableHandError(ValueError):
    """A joint's damping or stiffness is too high for the physics step (it would blow up)."""


@dataclass
class TendonArrays:
    """A hand's tendons as arrays: t indexes tendons, j the tendon-driven joints.

    arm (t, j) m signed, zero where the tendon does not pass; guide (t, j) bool with lever,
    rest_offset, guide_spring, phi = theta2 - beta (t, j); stiffness (t,) N/m; spool (t,) m/rad;
    stall_tension (t,) N; servo_of (t,) index into the tendon servos; joint springs k (j,) N m/rad,
    rest (j,) rad, damping (j,) N m s/rad."""

    joints: list[str]
    servos: list[str]
    arm: np.ndarray
    guide: np.ndarray
    lever: np.ndarray
    rest_offset: np.ndarray
    guide_spring: np.ndarray
    phi: np.ndarray
    stiffness: np.ndarray
    spool: np.ndarray
    stall_tension: np.ndarray
    servo_of: np.ndarray
    spring: np.ndarray
    rest: np.ndarray
    damping: np.ndarray

    @property
    def n_tendons(self) -> int:
        return len(self.stiffness)

    def max_arm(self) -> np.ndarray:
        """Largest |moment arm| each route can reach (m), signed like `arm`: with a guide, the
        arm of eqs. 1-2 with the guide at its stop x = 0.9 L."""
        x = GUIDE_STOP * self.lever
        theta1 = np.arctan2(x * np.sin(self.phi), self.lever - x * np.cos(self.phi))  # eq. 2
        return np.where(self.guide, np.sign(self.arm) * self.lever * np.sin(theta1), self.arm)


def tendon_arrays(model: HandModel) -> TendonArrays:
    """Pack `model`'s tendons, servos and springs into arrays (in the model's order)."""
    joints = model.tendon_joints
    col = {name: k for k, name in enumerate(joints)}
    tendon_servos = [s for s in model.servos if s.kind == "tendon"]
    servo_index = {s.name: k for k, s in enumerate(tendon_servos)}
    n_t, n_j = len(model.tendons), len(joints)
    shape = (n_t, n_j)
    arm, lever, offset, gspring, phi = (np.zeros(shape) for _ in range(5))
    lever[:] = 1.0
    offset[:] = 0.5
    gspring[:] = 1.0
    guide = np.zeros(shape, dtype=bool)
    servo_of = np.zeros(n_t, dtype=np.int64)
    for t, tendon in enumerate(model.tendons):
        if tendon.servo not in servo_index:
            raise ValueError(
                f"tendon {tendon.name!r}: servo {tendon.servo!r} is not a tendon servo"
            )
        servo_of[t] = servo_index[tendon.servo]
        for route in tendon.route:
            j = col[route.joint]
            arm[t, j] = route.arm
            if route.guide is not None:
                g = route.guide
                guide[t, j] = True
                lever[t, j], offset[t, j], gspring[t, j] = g.lever, g.rest_offset, g.spring
                phi[t, j] = g.theta2 - g.beta
    servo_of_tendon = [tendon_servos[k] for k in servo_of]
    springs = {s.joint: s for s in model.springs}
    return TendonArrays(
        joints=joints,
        servos=[s.name for s in tendon_servos],
        arm=arm, guide=guide, lever=lever, rest_offset=offset, guide_spring=gspring, phi=phi,
        stiffness=np.array([t.stiffness for t in model.tendons], dtype=float),
        spool=np.array([s.spool_radius for s in servo_of_tendon], dtype=float),
        stall_tension=np.array(
            [s.stall_torque / s.spool_radius for s in servo_of_tendon], dtype=float
        ),
        servo_of=servo_of,
        spring=np.array([springs[j].stiffness for j in joints], dtype=float),
        rest=np.radians([springs[j].rest_deg for j in joints]),
        damping=np.array([springs[j].damping for j in joints], dtype=float),
    )  # fmt: skip


def mass_matrix(model: HandModel, joints: list[str]) -> np.ndarray:
    """Joint-space mass matrix (kg m^2) of `joints` at the zero pose, every other joint held:
    M = sum over links of m Jv^T Jv + Jw^T I Jw (link inertias as `body_model` writes them)."""
    body = model.body
    col = {name: k for k, name in enumerate(joints)}
    by_child = {j.child: j for j in body.joints}
    pose = {}  # link -> 4x4 world pose at zero angles, root = identity

    def world(link: str) -> np.ndarray:
        if link not in pose:
            joint = by_child.get(link)
            pose[link] = (
                np.eye(4) if joint is None else world(joint.parent) @ joint_transform(joint, 0.0)
            )
        return pose[link]

    m_matrix = np.zeros((len(joints), len(joints)))
    for link in body.links:
        if link.mass <= 0:
            continue
        frame = world(link.name)
        com = frame[:3, :3] @ np.asarray(link.shapes[0].xyz if link.shapes else (0.0,) * 3)
        com = com + frame[:3, 3]
        jv = np.zeros((3, len(joints)))
        jw = np.zeros((3, len(joints)))
        name = link.name
        while name in by_child:  # walk up to the root
            joint = by_child[name]
            if joint.name in col:
                child_frame = world(joint.child)
                axis = child_frame[:3, :3] @ np.asarray(joint.axis, dtype=float)
                axis /= np.linalg.norm(axis)
                jw[:, col[joint.name]] = axis
                jv[:, col[joint.name]] = np.cross(axis, com - child_frame[:3, 3])
            name = joint.parent
        inertia = frame[:3, :3] @ np.diag(link_inertia(link)) @ frame[:3, :3].T
        m_matrix += link.mass * jv.T @ jv + jw.T @ inertia @ jw
    return m_matrix


def effective_inertias(model: HandModel, joints: list[str]) -> np.ndarray:
    """1 / (M^-1)_jj (kg m^2): the inertia a torque on joint j alone meets when the other
    joints are free to move (smaller than the subtree inertia of a distal joint)."""
    return 1.0 / np.diag(np.linalg.inv(mass_matrix(model, joints)))


def size_spring_damping(model: HandModel, share: float, design_dt: float) -> None:
    """Set every joint spring's damping to `share` of the explicit-damping stability bound
    I_eff / dt (N m s/rad) at the physics step `design_dt` (s): b dt / I < 1 (SPEC 2.4), with
    I_eff the effective inertia of each joint with the others free (`effective_inertias`)."""
    names = [s.joint for s in model.springs]
    inertia = effective_inertias(model, names)
    model.springs = [
        JointSpring(s.joint, s.stiffness, share * i / design_dt, s.rest_deg)
        for s, i in zip(model.springs, inertia)
    ]


def check_stability(model: HandModel, arrays: TendonArrays, physics_dt: float) -> None:
    """Raise `UnstableHandError` if explicit damping or the stiffest spring the tendons can
    make would make the integration unstable at `physics_dt` (s): dt * eig(M^-1 B) < 1 and
    dt^2 * eig(M^-1 K) < 1 with K = diag(k_j) + sum_t k_t r_t r_t^T at the largest arms. A
    hand without tendons (only position servos) has nothing to check."""
    if not arrays.joints:
        return
    m_inv = np.linalg.inv(mass_matrix(model, arrays.joints))
    r = arrays.max_arm()
    stiffness = np.diag(arrays.spring) + (r.T * arrays.stiffness) @ r
    checks = (
        ("damping", physics_dt * np.diag(arrays.damping), "b dt / I", "lower the damping"),
        ("stiffness", physics_dt**2 * stiffness, "k dt^2 / I", "softer tendons or springs"),
    )
    for what, matrix, formula, advice in checks:
        values, vectors = np.linalg.eig(m_inv @ matrix)
        worst = int(np.argmax(values.real))
        if values.real[worst] >= 1.0:
            joint = arrays.joints[int(np.argmax(np.abs(vectors[:, worst])))]
            raise UnstableHandError(
                f"hand {model.name!r}: {what} unstable at physics step {physics_dt:.4g} s: "
                f"largest {formula} = {values.real[worst]:.2f} (must be < 1), mostly joint "
                f"{joint!r}; {advice} or use a smaller physics step"
            )


# -- the per-step model, numpy reference ---------------------------------------------------------
def adaptive_arm(tension: np.ndarray, theta1: np.ndarray, a: TendonArrays) -> tuple:
    """Moment arms (t, j) for tensions (t,) N, with theta1 (t, j) rad as the warm start; returns
    (arm, theta1). Constant arms where there is no guide."""
    force = tension[:, None]
    sin_phi, cos_phi = np.sin(a.phi), np.cos(a.phi)
    for _ in range(GUIDE_ITERATIONS):
        x = a.rest_offset + force * np.cos(theta1 + a.phi) / a.guide_spring  # eq. 3
        x = np.clip(x, a.rest_offset, GUIDE_STOP * a.lever)
        theta1 = np.arctan2(x * sin_phi, a.lever - x * cos_phi)  # eq. 2
    arm = np.where(a.guide, np.sign(a.arm) * a.lever * np.sin(theta1), a.arm)  # eq. 1: T = L F sin
    return arm, np.where(a.guide, theta1, 0.0)


def tendon_step_numpy(
    a: TendonArrays,
    q: np.ndarray,
    dq: np.ndarray,
    spool_angle: np.ndarray,
    tension: np.ndarray,
    theta1: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One step: joint angles q (j,) rad, velocities dq (j,) rad/s, spool angles (t,) rad (after
    the servo moved), last tensions (t,) N and guide angles (t, j). Returns (torques (j,) N m,
    tensions (t,), theta1 (t, j), spool angles (t,) after stall back-drive)."""
    spool = spool_angle.copy()
    for _ in range(2):
        arm, theta1 = adaptive_arm(tension, theta1, a)
        length = arm @ q  # path length taken up by the joints (m)
        tension = a.stiffness * np.maximum(0.0, spool * a.spool - length)
    over = tension > a.stall_tension  # the servo slips back until it holds its stall tension
    spool = np.where(over, (length + a.stall_tension / a.stiffness) / a.spool, spool)
    tension = np.minimum(tension, a.stall_tension)
    torque = arm.T @ tension - a.spring * (q - a.rest) - a.damping * dq
    return torque, tension, theta1, spool


if HAVE_NUMBA:

    @njit(cache=True, nogil=True)
    def _tendon_step_kernel(
        arm0, guide, lever, rest_offset, guide_spring, phi, stiffness, spool_m, stall,
        spring, rest, damping, q, dq, spool_angle, tension, theta1, torque,
    ):  # fmt: skip
        """`tendon_step_numpy` in place: updates tension, theta1, spool_angle, torque."""
        n_t, n_j = arm0.shape
        arm = np.empty((n_t, n_j))
        for t in range(n_t):
            force = tension[t]
            length = 0.0
            for _ in range(2):
                length = 0.0
                for j in range(n_j):
                    if guide[t, j]:
                        th = theta1[t, j]
                        sp, cp = np.sin(phi[t, j]), np.cos(phi[t, j])
                        for _ in range(3):  # GUIDE_ITERATIONS
                            x = (
                                rest_offset[t, j]
                                + force * np.cos(th + phi[t, j]) / guide_spring[t, j]
                            )
                            x = min(max(x, rest_offset[t, j]), 0.9 * lever[t, j])
                            th = np.arctan2(x * sp, lever[t, j] - x * cp)
                        theta1[t, j] = th
                        a = lever[t, j] * np.sin(th)
                        arm[t, j] = a if arm0[t, j] > 0 else -a
                    else:
                        arm[t, j] = arm0[t, j]
                    length += arm[t, j] * q[j]
                force = stiffness[t] * max(0.0, spool_angle[t] * spool_m[t] - length)
            if force > stall[t]:
                spool_angle[t] = (length + stall[t] / stiffness[t]) / spool_m[t]
                force = stall[t]
            tension[t] = force
        for j in range(n_j):
            total = 0.0
            for t in range(n_t):
                total += arm[t, j] * tension[t]
            torque[j] = total - spring[j] * (q[j] - rest[j]) - damping[j] * dq[j]

    @njit(cache=True, nogil=True)
    def _drive_step_kernel(
        tj, guide, tendon_par, servo_of, joint_par, speed_limit, q, dq, servo_angle,
        servo_target, tension, theta1, torque, dt,
    ):  # fmt: skip
        """`TendonDrive.step` in one call, in place, the same operations in the same order:
        servo motion, `_tendon_step_kernel`, back-drive, `stop_torque`. tj = (arm, lever,
        rest_offset, guide_spring, phi) (5, t, j); tendon_par = (stiffness, spool, stall)
        (3, t); joint_par = (spring, rest, damping, stop lower, upper, inertia) (6, j)."""
        n_s = servo_angle.shape[0]
        for s in range(n_s):  # np.clip(target - angle, -limit, limit)
            step = min(max(servo_target[s] - servo_angle[s], -speed_limit[s]), speed_limit[s])
            servo_angle[s] += step
        n_t = servo_of.shape[0]
        spool = np.empty(n_t)
        for t in range(n_t):
            spool[t] = servo_angle[servo_of[t]]
        _tendon_step_kernel(
            tj[0], guide, tj[1], tj[2], tj[3], tj[4], tendon_par[0], tendon_par[1],
            tendon_par[2], joint_par[0], joint_par[1], joint_par[2], q, dq, spool, tension,
            theta1, torque,
        )  # fmt: skip
        back = np.full(n_s, np.inf)
        for t in range(n_t):  # np.minimum.at(back, servo_of, spool)
            back[servo_of[t]] = min(back[servo_of[t]], spool[t])
        for s in range(n_s):
            servo_angle[s] = min(servo_angle[s], back[s])
        for j in range(torque.shape[0]):  # stop_torque
            free = q[j] + dq[j] * dt
            low = min(0.0, joint_par[5, j] * (joint_par[3, j] - free) / (dt * dt))
            high = max(0.0, joint_par[5, j] * (joint_par[4, j] - free) / (dt * dt))
            torque[j] = min(max(torque[j], low), high)


def stop_torque(
    torque: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    inertia: np.ndarray,
    dt: float,
) -> np.ndarray:
    """Joint torques (N m) less the part a rigid end stop takes: the torque that would carry a
    joint (angles q rad, speeds dq rad/s, stops lower / upper rad, effective inertias kg m^2)
    beyond its stop within the coming step of `dt` s is cut to the torque that brings it to the
    stop, and a joint at or beyond its stop gets no torque pushing it further. Torques away from
    the stops are untouched.

    Why: PyBullet's multibody joint limit acts only once a joint is past its stop, so each step
    a torque carries a joint tau dt^2 / I beyond it (1.6 deg for a fingertip's spring preload
    at 300 Hz) and it chatters there. Semi-implicit Euler: q' = q + dq dt + tau dt^2 / I."""
    free = q + dq * dt  # where the joint goes in one step without torque
    low = np.minimum(0.0, inertia * (lower - free) / (dt * dt))
    high = np.maximum(0.0, inertia * (upper - free) / (dt * dt))
    return np.minimum(np.maximum(torque, low), high)


class TendonDrive:
    """The tendons of one hand in motion: servo angles, tensions and guide state over time.
    `step` returns the joint torques after the end stops took their part (`stop_torque`)."""

    def __init__(self, model: HandModel, physics_dt: float) -> None:
        self.arrays = tendon_arrays(model)
        check_stability(model, self.arrays, physics_dt)
        self.physics_dt = physics_dt
        limits = np.radians([model.joint(j).limits_deg for j in self.arrays.joints]).reshape(-1, 2)
        unlimited = limits[:, 0] >= limits[:, 1]
        self.stop_lower = np.where(unlimited, -np.inf, limits[:, 0])
        self.stop_upper = np.where(unlimited, np.inf, limits[:, 1])
        # 1 / (M^-1)_jj at the zero pose: at most the inertia a joint really meets, so the cut
        # lands it short of the stop rather than beyond
        self.stop_inertia = (
            effective_inertias(model, self.arrays.joints) if self.arrays.joints else np.zeros(0)
        )  # a hand of position servos only has no tendon joints
        servos = {s.name: s for s in model.servos}
        names = self.arrays.servos
        self.servo_range = np.radians([servos[n].range_deg for n in names]).reshape(-1, 2)
        self.servo_speed = np.radians([servos[n].speed_deg_s for n in names])
        n_t, n_j = self.arrays.arm.shape
        self.servo_angle = np.clip(0.0, self.servo_range[:, 0], self.servo_range[:, 1])
        self.servo_target = self.servo_angle.copy()
        self.tension = np.zeros(n_t)
        self.theta1 = np.zeros((n_t, n_j))
        self.torque = np.zeros(n_j)
        self._spool = np.zeros(n_t)
        self._speed_limit = self.servo_speed * physics_dt  # rad per physics step
        a = self.arrays  # packed for the compiled step (fewer arguments to dispatch)
        self._tj = np.stack([a.arm, a.lever, a.rest_offset, a.guide_spring, a.phi])
        self._tendon_par = np.stack([a.stiffness, a.spool, a.stall_tension])
        self._joint_par = np.stack(
            [a.spring, a.rest, a.damping, self.stop_lower, self.stop_upper, self.stop_inertia]
        )

    def set_targets(self, target_rad: np.ndarray) -> None:
        """Servo target angles (rad, one per tendon servo), clipped to their ranges."""
        self.servo_target = np.clip(target_rad, self.servo_range[:, 0], self.servo_range[:, 1])

    def reset(self, angle_rad: np.ndarray) -> None:
        """Servos at `angle_rad` (targets too), tendons unloaded."""
        self.set_targets(angle_rad)
        self.servo_angle = self.servo_target.copy()
        self.tension[:] = 0.0
        self.theta1[:] = 0.0

    def step(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Advance the servos by one physics step and return the joint torques (N m): joint
        angles q (rad) and speeds dq (rad/s), float64 arrays in `arrays.joints` order."""
        if HAVE_NUMBA:  # all of it in one compiled call (same numbers as the steps below)
            _drive_step_kernel(
                self._tj, self.arrays.guide, self._tendon_par, self.arrays.servo_of,
                self._joint_par, self._speed_limit, q, dq, self.servo_angle, self.servo_target,
                self.tension, self.theta1, self.torque, self.physics_dt,
            )  # fmt: skip
            return self.torque
        a = self.arrays
        self.servo_angle += np.clip(
            self.servo_target - self.servo_angle, -self._speed_limit, self._speed_limit
        )
        spool = self.servo_angle[a.servo_of]
        self.torque, self.tension, self.theta1, spool = tendon_step_numpy(
            a, q, dq, spool, self.tension, self.theta1
        )
        # a back-driven servo ends where the tendon left it (several tendons per servo: lowest)
        back = np.full(len(self.servo_angle), np.inf)
        np.minimum.at(back, a.servo_of, spool)
        self.servo_angle = np.minimum(self.servo_angle, back)
        self.torque = stop_torque(
            self.torque, q, dq, self.stop_lower, self.stop_upper, self.stop_inertia,
            self.physics_dt,
        )  # fmt: skip
        return self.torque

    # -- checkpoints ----------------------------------------------------------------------------
    def state(self) -> dict:
        return {
            "servo_angle": self.servo_angle.tolist(), "servo_target": self.servo_target.tolist(),
            "tension": self.tension.tolist(), "theta1": self.theta1.tolist(),
        }  # fmt: skip

    def load_state(self, state: dict) -> None:
        self.servo_angle = np.array(state["servo_angle"], dtype=float)
        self.servo_target = np.array(state["servo_target"], dtype=float)
        self.tension = np.array(state["tension"], dtype=float)
        self.theta1 = np.array(state["theta1"], dtype=float)
