"""A hand in the physics world: its URDF loaded, tendons driving its joints, pads and bend
sensors read from PyBullet's contacts and joint states.

Every physics step the scene calls `apply_torques()` before stepping: the tendon model turns
servo angles and joint states into joint torques (TORQUE_CONTROL; PyBullet's default velocity
motors are switched off on those joints). Position servos and the rig's tilt joint use
PyBullet's position motor. Readings: pad forces (N), FSR counts (0..`pressure_counts`, the
divider's saturating curve reading = full * F / (F + F_half), F_half = full_scale / 9, plus
Gaussian noise), bend sensors (deg, mean flexion of their joints, clipped to 0-90, plus noise).
"""

from __future__ import annotations

import math

import numpy as np

from devrobot.sim._bullet import pybullet
from devrobot.sim.backend import Backend
from devrobot.sim.hands.builder import hand_urdf, urdf_file
from devrobot.sim.hands.model import HandModel
from devrobot.sim.hands.tendon import TendonDrive

JOINT_LIMIT_FORCE = 20.0  # N m: the most a joint stop pushes back (PyBullet's jointLimitForce)


def _quaternion_basis() -> np.ndarray:
    """(4, 4, 3, 3): R = sum_ab q_a q_b B_ab for a unit quaternion q = (x, y, z, w), i.e.
    R = (w^2 - |v|^2) I + 2 v v^T + 2 w [v]_x, v = (x, y, z) (the rotation matrix of q)."""
    basis = np.zeros((4, 4, 3, 3))
    eye = np.eye(3)
    basis[3, 3] += eye  # w^2 I
    for a in range(3):
        basis[a, a] -= eye  # -|v|^2 I
        for b in range(3):
            basis[a, b, a, b] += 2.0  # 2 v v^T
    for a, (i, j) in enumerate(((2, 1), (0, 2), (1, 0))):  # 2 w [v]_x: +2 w v_a at (i, j)
        basis[3, a, i, j] += 1.0
        basis[a, 3, i, j] += 1.0
        basis[3, a, j, i] -= 1.0
        basis[a, 3, j, i] -= 1.0
    return basis


QUATERNION_BASIS = _quaternion_basis()


def quaternion_matrices(quat: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotation matrices (link -> world, as `getMatrixFromQuaternion`) of (n, 4)
    unit quaternions (x, y, z, w): one product with `QUATERNION_BASIS`."""
    return np.tensordot(quat[:, :, None] * quat[:, None, :], QUATERNION_BASIS, 2)


class Hand:
    """One hand, fixed to the world at `base_xyz` (m) with `base_rpy` (rad)."""

    def __init__(
        self,
        backend: Backend,
        model: HandModel,
        base_xyz: tuple[float, float, float] = (0.0, 0.0, 0.1),
        base_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0),
        self_collision: bool = True,
    ) -> None:
        self.backend = backend
        self.model = model
        path = urdf_file(model.name)
        if not path.exists() or path.read_text() != hand_urdf(model):
            raise FileNotFoundError(
                f"{path} is missing or stale; run `python -m devrobot.sim.hands.builder`"
            )
        c = backend.client
        flags = pybullet.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT if self_collision else 0
        self.body = backend.load_urdf(
            path, basePosition=list(base_xyz),
            baseOrientation=c.getQuaternionFromEuler(list(base_rpy)), useFixedBase=True,
            flags=flags | pybullet.URDF_USE_INERTIA_FROM_FILE,
        )  # fmt: skip
        self.joint_index: dict[str, int] = {}
        self.link_index: dict[str, int] = {"mount": -1}
        for k in range(c.getNumJoints(self.body)):
            info = c.getJointInfo(self.body, k)
            self.joint_index[info[1].decode()] = k
            self.link_index[info[12].decode()] = k
        self.drive = TendonDrive(model, backend.physics_dt)
        self.tendon_joint_ids = [self.joint_index[name] for name in self.drive.arrays.joints]
        self._position_servos = [s for s in model.servos if s.kind == "position"]
        self._tendon_servo_col = {name: k for k, name in enumerate(self.drive.arrays.servos)}
        self._position_targets = {s.name: 0.0 for s in self._position_servos}
        self._position_joint_ids = [self.joint_index[s.joint] for s in self._position_servos]
        c.setJointMotorControlArray(
            self.body, self.tendon_joint_ids, pybullet.VELOCITY_CONTROL,
            forces=[0.0] * len(self.tendon_joint_ids),
        )  # fmt: skip
        self._exclude_shapeless_parents()
        for joint in model.body.joints:  # PyBullet reads the limits but not their force
            if joint.name in self.joint_index and joint.limits_deg[0] < joint.limits_deg[1]:
                prismatic = joint.kind == "prismatic"  # its limits are in metres
                lo, hi = joint.limits_deg if prismatic else np.radians(joint.limits_deg)
                c.changeDynamics(
                    self.body, self.joint_index[joint.name], jointLowerLimit=float(lo),
                    jointUpperLimit=float(hi), jointLimitForce=JOINT_LIMIT_FORCE,
                )  # fmt: skip
        self._bend_cols = [[self.joint_index[j] for j in b.joints] for b in model.bends]
        self._bend_joints = sorted({k for cols in self._bend_cols for k in cols})
        self._bend_rows = [np.array([self._bend_joints.index(k) for k in cols])
                           for cols in self._bend_cols]  # fmt: skip
        self._bend_lo = np.array([b.range_deg[0] for b in model.bends])
        self._bend_hi = np.array([b.range_deg[1] for b in model.bends])
        self._pad_arrays()
        self.tilt_deg = 0.0
        self.set_tilt(0.0)
        self.open()

    def _exclude_shapeless_parents(self) -> None:
        """A link whose parent has no shape (a knuckle between two joints) does not collide with
        its grandparent either: the two meet at the joint by design."""
        body = self.model.body
        parent = {j.child: j.parent for j in body.joints}
        c = self.backend.client
        for link in body.links:
            up = parent.get(link.name)
            if up is not None and not body.link(up).shapes and up in parent:
                c.setCollisionFilterPair(
                    self.body, self.body, self.link_index[link.name],
                    self.link_index[parent[up]], 0,
                )  # fmt: skip

    # -- actuation ------------------------------------------------------------------------------
    @property
    def servo_names(self) -> list[str]:
        return self.model.servo_names

    def set_servo_targets(self, targets_deg: dict[str, float]) -> None:
        """Servo target angles (deg) by servo name; servos not named keep their targets."""
        tendon_targets = self.drive.servo_target.copy()
        for name, deg in targets_deg.items():
            if name in self._tendon_servo_col:
                tendon_targets[self._tendon_servo_col[name]] = math.radians(deg)
            elif name in self._position_targets:
                self._position_targets[name] = float(deg)
            else:
                raise KeyError(f"hand {self.model.name!r} has no servo {name!r}")
        self.drive.set_targets(tendon_targets)
        self._command_position_servos()

    def servo_targets_deg(self) -> dict[str, float]:
        out = dict(zip(self.drive.arrays.servos, np.degrees(self.drive.servo_target).tolist()))
        out.update(self._position_targets)
        return {name: out[name] for name in self.servo_names}

    def servo_angles_deg(self) -> np.ndarray:
        """Servo angles (deg) in `servo_names` order (position servos: their joint angle)."""
        angles = dict(zip(self.drive.arrays.servos, np.degrees(self.drive.servo_angle)))
        if self._position_servos:  # one call for all of them
            states = self.backend.client.getJointStates(self.body, self._position_joint_ids)
            for s, state in zip(self._position_servos, states):
                q = state[0]
                angles[s.name] = math.degrees(q / s.pinion_radius if s.pinion_radius else q)
        return np.array([angles[name] for name in self.servo_names])

    def finger_targets(
        self, commands, step_deg: float, extensor_ratio: float, limit_windup: bool = False
    ) -> dict[str, float]:
        """Servo targets (deg) after one command per finger of `model.fingers` (-1 extend,
        0 hold, +1 contract): its flexors' targets move by command x `step_deg` and its
        extensors pay out `extensor_ratio` x the flexors' travel (and take it back). With
        `limit_windup` a flexor's target stays at most one step ahead of its measured angle,
        so a finger stalled on an object opens at the first extend command."""
        targets = self.servo_targets_deg()
        angles = dict(zip(self.servo_names, self.servo_angles_deg()))
        ranges = {s.name: s.range_deg for s in self.model.servos}
        for command, finger in zip(commands, self.model.fingers):
            direction = int(command)
            if direction == 0:
                continue
            travel = []
            for name in finger.flexors:
                new = targets[name] + direction * step_deg
                if limit_windup:
                    lead = angles[name] + direction * step_deg
                    new = min(new, lead) if direction > 0 else max(new, lead)
                new = float(np.clip(new, *ranges[name]))
                travel.append(new - targets[name])
                targets[name] = new
            moved = float(np.mean(travel)) if limit_windup else direction * step_deg
            for name in finger.extensors:
                targets[name] = float(
                    np.clip(targets[name] - extensor_ratio * moved, *ranges[name])
                )
        return targets

    def _command_position_servos(self) -> None:
        """Every position servo's target to PyBullet's position motors, in one call."""
        if not self._position_servos:
            return
        targets, forces, gains = [], [], []
        for s in self._position_servos:
            target = math.radians(self._position_targets[s.name])
            targets.append(target * s.pinion_radius if s.pinion_radius else target)
            forces.append(s.stall_torque / s.pinion_radius if s.pinion_radius else s.stall_torque)
            gains.append(s.position_gain)
        self.backend.client.setJointMotorControlArray(
            self.body, self._position_joint_ids, pybullet.POSITION_CONTROL,
            targetPositions=targets, forces=forces, positionGains=gains,
        )  # fmt: skip

    def set_tilt(self, deg: float) -> None:
        """Rig tilt of the palm (deg about the palm's y axis), held by a stiff position motor
        (a hand without a tilt joint, `model.tilt_joint == ""`, stays at 0)."""
        self.tilt_deg = float(deg)
        if not self.model.tilt_joint:
            return
        self.backend.client.setJointMotorControl2(
            self.body, self.joint_index[self.model.tilt_joint], pybullet.POSITION_CONTROL,
            targetPosition=math.radians(deg), force=50.0, positionGain=0.05,
        )  # fmt: skip

    def open(self) -> None:
        """Teleport to the open pose: joints straight, servos at `open_servo_deg`, no tension."""
        c = self.backend.client
        for name, k in self.joint_index.items():
            if name != self.model.tilt_joint:
                c.resetJointState(self.body, k, 0.0, 0.0)
        pose = np.zeros(len(self.drive.arrays.servos))
        for name, deg in self.model.open_servo_deg.items():
            if name in self._tendon_servo_col:
                pose[self._tendon_servo_col[name]] = math.radians(deg)
            elif name in self._position_targets:
                self._position_targets[name] = deg
        self.drive.reset(pose)
        self._command_position_servos()

    def apply_torques(self) -> None:
        """Tendon torques for the coming physics step (call once before every step)."""
        if not self.tendon_joint_ids:  # position servos only: PyBullet's motors do it all
            return
        cid = self.backend.client_id
        states = pybullet.getJointStates(self.body, self.tendon_joint_ids, physicsClientId=cid)
        q = np.array([s[0] for s in states])
        dq = np.array([s[1] for s in states])
        torque = self.drive.step(q, dq)
        pybullet.setJointMotorControlArray(
            self.body, self.tendon_joint_ids, pybullet.TORQUE_CONTROL, forces=torque.tolist(),
            physicsClientId=cid,
        )  # fmt: skip

    # -- state (what PyBullet's saved worlds do not hold) ----------------------------------------
    def state(self) -> dict:
        """JSON-ready: the tendon drive, position-servo targets (deg) and rig tilt (deg). A
        restored world needs them: motor commands are not part of a PyBullet state."""
        return {
            "drive": self.drive.state(),
            "position_targets": dict(self._position_targets),
            "tilt_deg": self.tilt_deg,
        }

    def load_state(self, state: dict) -> None:
        """Restore `state()` output and re-issue the position motors' commands."""
        self.drive.load_state(state["drive"])
        self._position_targets.update({k: float(v) for k, v in state["position_targets"].items()})
        self._command_position_servos()
        self.set_tilt(float(state["tilt_deg"]))

    @property
    def tendon_tensions(self) -> np.ndarray:
        """(n_tendons,) N, in the model's tendon order."""
        return self.drive.tension.copy()

    # -- sensing --------------------------------------------------------------------------------
    def _pad_arrays(self) -> None:
        pads = self.model.pads
        self._pad_link = np.array([self.link_index[p.link] for p in pads])
        self._pad_centre = np.array([p.centre for p in pads])
        self._pad_half = np.array([p.half_extents for p in pads]) + np.array(
            [[p.margin] * 3 for p in pads]
        )
        self._pad_links = sorted(set(self._pad_link.tolist()))
        self._pad_links_arr = np.array(self._pad_links, dtype=np.int64)
        self._pads_of_link = {k: np.flatnonzero(self._pad_link == k) for k in self._pad_links}
        self._pad_box = (self._pad_centre[:, None, :], self._pad_half[:, None, :])  # (pads,1,3)
        self._pad_half_force = np.array([p.full_scale for p in pads]) / 9.0  # N: F_half
        self._spread = float(self.model.pad_spread_m)

    def joint_angles(self, names: list[str]) -> np.ndarray:
        """Joint angles (rad) by name."""
        ids = [self.joint_index[n] for n in names]
        return np.array([s[0] for s in self.backend.client.getJointStates(self.body, ids)])

    def contact_points(self) -> list[tuple[int, np.ndarray, float, int]]:
        """(hand link, world position on the hand (m), normal force (N), other body) for every
        contact point of the hand now; a self-contact counts on both links."""
        points = []
        for c in self.backend.client.getContactPoints(bodyA=self.body):
            force = c[9]
            points.append((c[3], np.asarray(c[5]), force, c[2]))
            if c[2] == self.body:
                points.append((c[4], np.asarray(c[6]), force, c[1]))
        return points

    def pad_forces(self, points=None) -> np.ndarray:
        """Normal force (N) on every pad (model order) from the hand's contact points.

        `model.pad_spread_m` == 0: a pad's force is the sum of the normal forces of the points
        inside its box (grown by its margin). `pad_spread_m` = sigma > 0: the sensor plate's
        elastic cover spreads the force F of every point that presses the plate (inside some pad
        of its link) over all the pads of that link, pad k getting
        F w_k / sum_j w_j, w_k = exp(-d_k^2 / (2 sigma^2)), d_k (m) the point's distance to pad
        k's box (0 inside it): the plate's total force is conserved."""
        forces = np.zeros(len(self.model.pads))
        points = self.contact_points() if points is None else points
        if not points:
            return forces
        link_list = [p[0] for p in points]
        present = set(link_list)
        touched = [k for k in self._pad_links if k in present]
        if not touched:
            return forces
        links = np.array(link_list)
        where = np.array([p[1] for p in points])
        normal = np.array([p[2] for p in points])
        c = self.backend.client
        moving = [k for k in touched if k >= 0]  # link frames in one call
        frames = [(f[4], f[5]) for f in c.getLinkStates(self.body, moving)] if moving else []
        if touched[0] < 0:
            frames.insert(0, c.getBasePositionAndOrientation(self.body))
        origin = np.array([f[0] for f in frames])  # (links, 3) m, world
        rot = quaternion_matrices(np.array([f[1] for f in frames]))  # (links, 3, 3)
        # each point's link among `touched` (points on links without pads: any frame, they are
        # masked out below by `same`)
        slot = {k: i for i, k in enumerate(touched)}
        row = [slot.get(k, 0) for k in link_list]
        local = np.matmul((where - origin[row])[:, None, :], rot[row])[:, 0]  # world -> link
        # every pad against every point: (pads, points, 3) m, <= 0 inside the pad's box
        centre, half = self._pad_box
        offset = np.abs(local - centre) - half
        same = self._pad_link[:, None] == links  # (pads, points): the pad's link
        inside = (offset.max(axis=2) <= 0.0) & same
        if self._spread <= 0.0:  # the points inside each pad, summed in their order
            return np.cumsum(np.where(inside, normal, 0.0), axis=1)[:, -1]
        on_plate = inside.any(axis=0)  # points elsewhere on the link press no sensor
        d2 = np.square(np.maximum(offset, 0.0)).sum(axis=2)  # squared distance to each box
        weight = np.exp(d2 * (-0.5 / self._spread**2)) * (same & on_plate)  # Gaussian cover
        total = np.where(on_plate, weight.sum(axis=0), 1.0)  # >= 1 on the plate (d = 0)
        return (weight / total) @ normal  # every point's shares sum to 1: force conserved

    def pressure_counts(self, forces: np.ndarray, rng: np.random.Generator | None) -> np.ndarray:
        """FSR readings (integer counts) for pad forces (N), with noise when `rng` is given."""
        full = self.model.pressure_counts
        reading = full * forces / (forces + self._pad_half_force)
        if rng is not None:
            reading = reading + rng.normal(0.0, self.model.noise.pressure_counts, reading.shape)
        return np.clip(np.rint(reading), 0, full).astype(np.int64)

    def bend_deg(self, rng: np.random.Generator | None) -> np.ndarray:
        """Bend sensor readings (deg), one per `model.bends` (none: an empty array)."""
        if not self._bend_joints:
            return np.zeros(0)
        states = self.backend.client.getJointStates(self.body, self._bend_joints)
        angle = np.array([s[0] for s in states])
        out = np.array([math.degrees(np.mean(angle[cols])) for cols in self._bend_rows])
        if rng is not None:
            out = out + rng.normal(0.0, self.model.noise.bend_deg, out.shape)
        return np.clip(out, self._bend_lo, self._bend_hi)

    def palm_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """World position (m) and 3x3 rotation of the palm frame."""
        state = self.backend.client.getLinkState(self.body, self.link_index[self.model.palm_link])
        rot = np.asarray(self.backend.client.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        return np.asarray(state[4]), rot
