"""The iCub-like torso in a Backend: motors <-> joints, targets, state, self-collision filter.

The user's joint space is the 35 iCub motors (torso yaw, roll, pitch; 16 per arm) in degrees.
The URDF has more joints than motors (coupled finger phalanges): `coupling` (n_joints x 35)
maps motor angles to link-joint angles, `decoding` (35 x n_joints) reads the encoders back
(a distal motor reads the sum of its two phalanges, the pinky motor half the sum of the six
ring and little phalanges). The conversion degrees <-> radians happens here and nowhere else.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from devrobot.config import TorsoConfig
from devrobot.icub import (
    ARM_MOTORS,
    ICUBSIM_ARM_LIMITS,
    ICUBSIM_TORSO_LIMITS,
    SIDES,
    TORSO_MOTORS,
)
from devrobot.sim import body_model as bm
from devrobot.sim._bullet import pybullet
from devrobot.sim.backend import Backend

DEG = np.pi / 180.0


@dataclass(frozen=True)
class ContactArrays:
    """Contacts of the robot with itself or other bodies at one instant (all arrays (n,)).

    link_a/link_b: link indices (-1 = base) on body_a/body_b; position_a/position_b (n, 3) in
    world metres; normal_on_b (n, 3) points from B to A; distance (m, < 0 = penetration);
    force: normal force (N, 0 in kinematic mode).

    `packed_ids` (n, 4) int64 (body_a, body_b, link_a, link_b) and `packed_values` (n, 11)
    float64 (position_a, position_b, normal_on_b, distance, force): the two arrays the fields
    above are views of, when built from PyBullet (the compiled skin kernels read these).
    """

    body_a: np.ndarray
    body_b: np.ndarray
    link_a: np.ndarray
    link_b: np.ndarray
    position_a: np.ndarray
    position_b: np.ndarray
    normal_on_b: np.ndarray
    distance: np.ndarray
    force: np.ndarray
    packed_ids: np.ndarray | None = field(default=None, repr=False, compare=False)
    packed_values: np.ndarray | None = field(default=None, repr=False, compare=False)

    def __len__(self) -> int:
        return len(self.distance)


def _packed_contacts(ids: np.ndarray, vec: np.ndarray) -> ContactArrays:
    return ContactArrays(
        ids[:, 0], ids[:, 1], ids[:, 2], ids[:, 3],
        vec[:, 0:3], vec[:, 3:6], vec[:, 6:9], vec[:, 9], vec[:, 10], ids, vec,
    )  # fmt: skip


_NO_CONTACTS = _packed_contacts(np.zeros((0, 4), dtype=np.int64), np.zeros((0, 11)))


def contacts_from_pybullet(points) -> ContactArrays:
    if not points:
        return _NO_CONTACTS  # (empty arrays: nothing to share)
    ids = np.array([p[1:5] for p in points], dtype=np.int64)
    vec = np.array([p[5] + p[6] + p[7] + p[8:10] for p in points], dtype=float)
    return _packed_contacts(ids, vec)


HAND_MOTORS = ARM_MOTORS[7:]


def rest_motors_deg(config: TorsoConfig) -> np.ndarray:
    """(35,) rest pose: torso then left arm then right arm, clipped to the motor limits."""
    pose = dict(config.rest_pose)
    torso = [pose.get(m, 0.0) for m in TORSO_MOTORS]
    arm = [pose.get(m, 0.0) for m in ARM_MOTORS]
    q = np.array(torso + arm + arm, dtype=float)
    limits = np.vstack([ICUBSIM_TORSO_LIMITS, ICUBSIM_ARM_LIMITS, ICUBSIM_ARM_LIMITS])
    return np.clip(q, limits[:, 0], limits[:, 1])


def locked_motors(config: TorsoConfig) -> list[str]:
    """Motors whose joints are frozen (merged) in the physics for this config."""
    locked = list(TORSO_MOTORS) if config.torso_locked else []
    hand = {"all": (), "spread": HAND_MOTORS[1:], "none": HAND_MOTORS}[config.hand_joints]
    for side in SIDES:
        locked += [f"{side}_{m}" for m in hand]
    return locked


class Torso:
    """The robot body loaded into a backend, with self-collision on."""

    def __init__(
        self,
        backend: Backend,
        config: TorsoConfig | None = None,
        base_position=(0.0, 0.0, 0.6),
    ) -> None:
        self.backend = backend
        self.config = config or TorsoConfig()
        self.model = bm.build_body_model()
        self.motor_names = bm.all_motor_names()
        motor_index = {m: i for i, m in enumerate(self.motor_names)}
        self.rest_motors_deg = rest_motors_deg(self.config)
        by_motor = {cp.motor: cp for cp in self.model.couplings}
        locked = locked_motors(self.config)
        self.locked_motor_mask = np.zeros(len(self.motor_names), dtype=bool)
        self.locked_motor_mask[[motor_index[m] for m in locked]] = True
        locked_joints: dict[str, float] = {}
        for motor in locked:
            angle = self.rest_motors_deg[motor_index[motor]] * DEG
            for joint, gain in by_motor[motor].joints:
                locked_joints[joint] = gain * angle
        self.locked_joints = locked_joints
        c = backend.client
        flags = (
            pybullet.URDF_USE_SELF_COLLISION
            | pybullet.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT
            | pybullet.URDF_USE_INERTIA_FROM_FILE
            | pybullet.URDF_MERGE_FIXED_LINKS
        )
        self.body = backend.load_urdf(
            bm.urdf_path(locked_joints),
            basePosition=base_position,
            useFixedBase=True,
            flags=flags,
        )
        n = c.getNumJoints(self.body)
        infos = [c.getJointInfo(self.body, i) for i in range(n)]
        self.link_names: list[str] = [info[12].decode() for info in infos]
        self.base_name = c.getBodyInfo(self.body)[0].decode()
        self.link_index = {name: i for i, name in enumerate(self.link_names)}
        self.link_index[self.base_name] = -1
        self.joint_ids = np.array(
            [i for i, info in enumerate(infos) if info[2] == pybullet.JOINT_REVOLUTE],
            dtype=np.int64,
        )
        self.joint_names = [infos[i][1].decode() for i in self.joint_ids]
        col = {name: k for k, name in enumerate(self.joint_names)}
        n_motors = len(self.motor_names)
        self.coupling = np.zeros((len(self.joint_ids), n_motors))
        self.decoding = np.zeros((n_motors, len(self.joint_ids)))
        for m, motor in enumerate(self.motor_names):
            gains = [(j, g) for j, g in by_motor[motor].joints if g != 0.0 and j in col]
            total = sum(abs(g) for _, g in gains)
            for joint, gain in gains:
                self.coupling[col[joint], m] = gain
                self.decoding[m, col[joint]] = np.sign(gain) / total  # encoder = mean reading
        # Frozen motors read their frozen angle.
        self.locked_reading_deg = np.where(self.locked_motor_mask, self.rest_motors_deg, 0.0)
        self.motor_limits_deg = np.vstack(
            [ICUBSIM_TORSO_LIMITS, ICUBSIM_ARM_LIMITS, ICUBSIM_ARM_LIMITS]
        )
        joints = {j.name: j for j in self.model.joints}
        self.joint_effort = np.array([joints[j].effort for j in self.joint_names])
        self.joint_max_velocity = np.array([joints[j].velocity_deg * DEG for j in self.joint_names])
        self.joint_limits = np.array([np.radians(joints[j].limits_deg) for j in self.joint_names])
        self._joint_id_list = self.joint_ids.tolist()
        self._joint_effort_list = self.joint_effort.tolist()
        self._zero_vel = [[0.0]] * len(self.joint_ids)
        self._mounts = self._resolve_mounts()
        # Body part of each simulated link: its own, else that of the links merged into it.
        self.link_part: dict[int, str] = {}
        for link in sorted(self.model.links, key=lambda lk: lk.name not in self.link_index):
            if link.part:
                self.link_part.setdefault(self.mount(link.name)[0], link.part)
        self._filter_collisions()
        self.reset_motors(self.rest_motors_deg)
        self.hold_current()

    def _resolve_mounts(self) -> dict[str, tuple[int, np.ndarray]]:
        """For every model link: the simulated link it was merged into and its pose there."""
        joint_to_child = {j.child: j for j in self.model.joints}
        mounts: dict[str, tuple[int, np.ndarray]] = {}
        for link in self.model.links:
            transform = np.eye(4)
            name = link.name
            while name not in self.link_index:
                joint = joint_to_child[name]
                transform = bm.joint_transform(joint, self.locked_joints.get(joint.name, 0.0)) @ (
                    transform
                )
                name = joint.parent
            mounts[link.name] = (self.link_index[name], transform)
        return mounts

    def mount(self, link_name: str) -> tuple[int, np.ndarray]:
        """(simulated link index, 4x4 pose of `link_name`'s frame in that link's frame).

        A link of the body model that was merged into its parent (frozen joints) is carried by
        the parent: skin taxels defined in its frame are moved with this transform.
        """
        return self._mounts[link_name]

    # -- motor <-> joint --------------------------------------------------------------------------
    def motor_to_joint_rad(self, motor_deg: np.ndarray) -> np.ndarray:
        return self.coupling @ (np.asarray(motor_deg, dtype=float) * DEG)

    def joint_rad_to_motor_deg(self, joint_rad: np.ndarray) -> np.ndarray:
        return (self.decoding @ joint_rad) / DEG + self.locked_reading_deg

    def joint_vel_to_motor_deg_s(self, joint_rad_s: np.ndarray) -> np.ndarray:
        return (self.decoding @ joint_rad_s) / DEG

    def clip_motors(self, motor_deg: np.ndarray) -> np.ndarray:
        """The configuration the robot can take: motor limits applied, frozen motors at their
        frozen angle (what the encoders would read after reaching `motor_deg`)."""
        clipped = np.clip(motor_deg, self.motor_limits_deg[:, 0], self.motor_limits_deg[:, 1])
        return np.where(self.locked_motor_mask, self.rest_motors_deg, clipped)

    # -- commands ---------------------------------------------------------------------------------
    def set_position_targets(self, motor_deg: np.ndarray, max_velocity_deg: float | None = None):
        """Position control toward `motor_deg` (35,), clipped to the motor limits.

        Each joint moves at most at its velocity limit (or `max_velocity_deg`, deg/s, if lower),
        with its effort limit, like the iCub's position controller.
        """
        q = self.motor_to_joint_rad(self.clip_motors(motor_deg))
        vmax = self.joint_max_velocity
        if max_velocity_deg is not None:
            vmax = np.minimum(vmax, max_velocity_deg * DEG)
        control = pybullet.setJointMotorControl2
        mode = pybullet.POSITION_CONTROL
        body, cid = self.body, self.backend.client_id
        for j, target, force, v in zip(
            self._joint_id_list, q.tolist(), self._joint_effort_list, vmax.tolist()
        ):
            control(body, j, mode, targetPosition=target, force=force, positionGain=0.3,
                    maxVelocity=v, physicsClientId=cid)  # fmt: skip

    def set_velocity_targets(self, motor_deg_s: np.ndarray) -> None:
        """Velocity control: motor velocities (35,) in deg/s, clipped to each joint's limit."""
        v = self.coupling @ (np.asarray(motor_deg_s, dtype=float) * DEG)
        v = np.clip(v, -self.joint_max_velocity, self.joint_max_velocity)
        self.backend.client.setJointMotorControlArray(
            self.body, self.joint_ids.tolist(), pybullet.VELOCITY_CONTROL,
            targetVelocities=v.tolist(), forces=self.joint_effort.tolist(),
        )  # fmt: skip

    def hold_current(self) -> None:
        """Position targets at the current configuration (used after reset/restore)."""
        self.set_position_targets(self.motor_positions_deg())

    # -- state ------------------------------------------------------------------------------------
    def joint_states(self) -> tuple[np.ndarray, np.ndarray]:
        """Link-joint positions (rad) and velocities (rad/s), (n_joints,) each."""
        states = pybullet.getJointStates(
            self.body, self._joint_id_list, physicsClientId=self.backend.client_id
        )
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def motor_positions_deg(self) -> np.ndarray:
        return self.joint_rad_to_motor_deg(self.joint_states()[0])

    def motor_state_deg(self) -> tuple[np.ndarray, np.ndarray]:
        q, dq = self.joint_states()
        return self.joint_rad_to_motor_deg(q), self.joint_vel_to_motor_deg_s(dq)

    def reset_motors(self, motor_deg: np.ndarray) -> None:
        """Teleport to a configuration with zero velocity (kinematic mode, reset)."""
        q = self.motor_to_joint_rad(self.clip_motors(motor_deg))
        pybullet.resetJointStatesMultiDof(
            self.body, self._joint_id_list, q[:, None].tolist(), targetVelocities=self._zero_vel,
            physicsClientId=self.backend.client_id,
        )  # fmt: skip

    def contacts(self) -> ContactArrays:
        """All contact points involving the robot (self-contacts and other bodies)."""
        return contacts_from_pybullet(self.backend.client.getContactPoints(bodyA=self.body))

    def contact_distances(self) -> tuple[np.ndarray, np.ndarray]:
        """Lightweight contact query: (n, 4) ids (body_a, body_b, link_a, link_b) and (n,)
        signed distances (m), for the kinematic sweep that needs nothing else."""
        points = pybullet.getContactPoints(self.body, physicsClientId=self.backend.client_id)
        if not points:
            return np.zeros((0, 4), dtype=np.int64), np.zeros(0)
        ids = np.array([p[1:5] for p in points], dtype=np.int64)
        return ids, np.array([p[8] for p in points])

    def probe_joint_configuration(self, joint_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Teleport the link joints to `joint_rad` (radians, zero velocity), detect collisions and
        return `contact_distances()`: the kinematic sweep's hot path, one call per check."""
        cid = self.backend.client_id
        pybullet.resetJointStatesMultiDof(
            self.body, self._joint_id_list, joint_rad[:, None].tolist(),
            targetVelocities=self._zero_vel, physicsClientId=cid,
        )  # fmt: skip
        pybullet.performCollisionDetection(physicsClientId=cid)
        return self.contact_distances()

    def link_world_poses(self, link_indices: list[int]) -> tuple[np.ndarray, np.ndarray]:
        """World positions (n, 3) and rotation matrices (n, 3, 3) of link (URDF) frames."""
        c = self.backend.client
        n_links = len(self.link_names)
        if any(not -1 <= li < n_links for li in link_indices):
            # (PyBullet segfaults on an out-of-range link index instead of raising)
            raise ValueError(f"link indices must be in [-1, {n_links}), got {link_indices}")
        if -1 not in link_indices:  # the hot path (skin readout): two calls, no wrapper
            states = pybullet.getLinkStates(
                self.body, link_indices, computeForwardKinematics=1,
                physicsClientId=self.backend.client_id,
            ) or ()  # fmt: skip
            matrix = pybullet.getMatrixFromQuaternion
            pos = np.array([s[4] for s in states], dtype=float).reshape(-1, 3)
            rot = np.array([matrix(s[5]) for s in states], dtype=float).reshape(-1, 3, 3)
            return pos, rot
        pos = np.zeros((len(link_indices), 3))
        rot = np.zeros((len(link_indices), 3, 3))
        links = [li for li in link_indices if li != -1]
        states = iter(c.getLinkStates(self.body, links, computeForwardKinematics=1) or ())
        for k, li in enumerate(link_indices):
            if li == -1:
                # PyBullet gives the base's inertial frame; compose back to its URDF link frame.
                com_p, com_q = c.getBasePositionAndOrientation(self.body)
                local_p, local_q = c.getDynamicsInfo(self.body, -1)[3:5]
                inv_p, inv_q = c.invertTransform(local_p, local_q)
                p, q = c.multiplyTransforms(com_p, com_q, inv_p, inv_q)
            else:
                state = next(states)
                p, q = state[4], state[5]
            pos[k] = p
            rot[k] = np.reshape(c.getMatrixFromQuaternion(q), (3, 3))
        return pos, rot

    def motion_radii(self) -> np.ndarray:
        """(n_links + 1, n_joints) lever arms r[L, j] (m): how far any point of link L can be
        from the axis of joint j, for every configuration (0 where j does not move L).

        Row 0 is the base, row L + 1 link L. A point of L moves at most sum_j r[L, j] |dq_j| when
        the joints change by dq (radians): used by the kinematic sweep to step safely.
        Bound: the path through the joint origins between j and L (each hop is rigid, so its
        length holds in every configuration) plus L's reach (origin to its AABB's far corner).
        """
        if getattr(self, "_motion_radii", None) is not None:
            return self._motion_radii
        c = self.backend.client
        n_links = len(self.link_names)
        origins, _ = self.link_world_poses(list(range(n_links)))
        parent = [c.getJointInfo(self.body, i)[16] for i in range(n_links)]
        col = {int(j): k for k, j in enumerate(self.joint_ids)}
        radii = np.zeros((n_links + 1, len(self.joint_ids)))
        for link in range(n_links):
            lo, hi = (np.asarray(v) for v in c.getAABB(self.body, link))
            corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                                for z in (lo[2], hi[2])])  # fmt: skip
            reach = float(np.linalg.norm(corners - origins[link], axis=1).max())
            path = 0.0
            node = link
            while node != -1:
                if node in col:
                    radii[link + 1, col[node]] = path + reach
                up = parent[node]
                if up != -1:
                    path += float(np.linalg.norm(origins[node] - origins[up]))
                node = up
        self._motion_radii = radii
        return radii

    # -- self-collision filter --------------------------------------------------------------------
    def _filter_collisions(self) -> None:
        """Disable collision for pairs that always touch.

        PyBullet's EXCLUDE_PARENT flag only skips direct parent/child pairs. We also skip each
        link against its nearest ancestor that has a collision shape (e.g. palm vs forearm,
        across the massless wrist links), and neighbouring fingers of one hand (index-middle,
        middle-ring, ring-little), which are side by side by construction. Everything else,
        thumb against fingers included, collides.
        """
        c = self.backend.client
        has_shape = {link.name for link in self.model.links if link.shapes}
        model_pairs: set[tuple[str, str]] = set()
        for link in self.model.links:
            if link.name not in has_shape:
                continue
            ancestor = self.model.parent_of(link.name)
            while ancestor is not None and ancestor not in has_shape:
                ancestor = self.model.parent_of(ancestor)
            if ancestor is not None:
                model_pairs.add((ancestor, link.name))
        neighbours = (("index", "middle"), ("middle", "ring"), ("ring", "little"))
        for side in SIDES:
            for f1, f2 in neighbours:
                for a in (1, 2, 3):
                    for b in (1, 2, 3):
                        model_pairs.add((f"{side}_{f1}_{a}", f"{side}_{f2}_{b}"))
        sim_pairs = set()
        for a, b in model_pairs:
            ia, ib = self.mount(a)[0], self.mount(b)[0]
            if ia != ib:
                sim_pairs.add((min(ia, ib), max(ia, ib)))
        for ia, ib in sorted(sim_pairs):
            c.setCollisionFilterPair(self.body, self.body, ia, ib, 0)
        self.filtered_pairs = sorted(sim_pairs)
