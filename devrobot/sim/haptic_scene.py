"""The haptic exploration scene of seed 000: the Lucs Haptic Hand II above a table, the object
held upright under it on a fixture, clamped so that a grasp does not knock it away.

A `GraspScene` (backend, hand, ground, sensors, snapshots, checkpoints) with the Lucs hand
hanging from its mount (`GraspScene.MOUNT_XYZ`, 0.30 m above the table) and one difference in
how an object is put in: `place_object` stands it under the wrist axis -- spheres as they are,
cylinders upright, blocks on their smallest face (Table 1: height 110 mm) -- with its top at
`TOP_Z` (a fixture of adjustable height: the lift's two heights then grasp every object at the
same depths below its top, and the proximal segments reach the spheres' equators), at a small
`offset` (m) and `yaw` (deg) about the vertical, and clamps it there with a fixed constraint
that gives way only beyond `clamp_force` (N), as a fixture or an experimenter's hand holds a
test object still (the fixture's stem is thin and below the fingers' reach: not simulated).
`exploration_pose` draws that offset and yaw from a Generator (one per exploration, so that
explorations recorded with other seeds differ).
"""

from __future__ import annotations

import math

import numpy as np

from devrobot.config import GRASP_PHYSICS, PhysicsConfig
from devrobot.sim._bullet import pybullet
from devrobot.sim.grasp_scene import GraspScene, PlacedObject
from devrobot.sim.hands.builder import hand_model
from devrobot.sim.objects import ObjectSpec, object_spec, spawn

HAND = "lucs"
CLAMP_FORCE = 200.0  # N: the fixture holds the object against far more than a grasp pushes
TOP_Z = 0.125  # m: the object's top above the table (the tallest, the 121 mm cylinder, ~stands)
POSE_OFFSET_M = 0.004  # m: radius of the disc an exploration's object offset is drawn from
HAPTIC_CONTROL_DT = 0.02  # s: the grasping module reads the sensors every control step (50 Hz)


def exploration_pose(rng: np.random.Generator) -> tuple[tuple[float, float], float]:
    """An exploration's object pose: an offset (m) uniform in a disc of `POSE_OFFSET_M` and a
    yaw (deg) uniform in [0, 360)."""
    radius = POSE_OFFSET_M * math.sqrt(rng.uniform())
    angle = rng.uniform(0.0, 2 * math.pi)
    yaw = float(rng.uniform(0.0, 360.0))
    return (radius * math.cos(angle), radius * math.sin(angle)), yaw


def standing_orientation(spec: ObjectSpec, yaw_deg: float) -> tuple[float, ...]:
    """Quaternion (x, y, z, w) of `spec` standing on the table turned by `yaw_deg`: a
    cylinder's axis (its frame's z) vertical, a box's longest side vertical."""
    yaw = math.radians(yaw_deg)
    if spec.shape == "box":
        longest = int(np.argmax(spec.size))
        tilt = {0: (0.0, math.pi / 2, 0.0), 1: (math.pi / 2, 0.0, 0.0), 2: (0.0, 0.0, 0.0)}
        turn = pybullet.getQuaternionFromEuler([0.0, 0.0, yaw])
        return tuple(
            pybullet.multiplyTransforms(
                [0, 0, 0], turn, [0, 0, 0], pybullet.getQuaternionFromEuler(tilt[longest])
            )[1]
        )
    return tuple(pybullet.getQuaternionFromEuler([0.0, 0.0, yaw]))


def standing_height(spec: ObjectSpec) -> float:
    """Height (m) of the object standing on the table."""
    if spec.shape == "sphere":
        return spec.size[0]
    if spec.shape == "cylinder":
        return spec.size[1]
    return max(spec.size)


class HapticScene(GraspScene):
    """The Lucs hand and a clamped object on the table under it."""

    def __init__(
        self,
        physics: PhysicsConfig | None = None,
        control_dt: float = HAPTIC_CONTROL_DT,
        sensor_rng: np.random.Generator | None = None,
        gui: bool = False,
        clamp_force: float = CLAMP_FORCE,
        hand: str = HAND,
    ) -> None:
        super().__init__(hand_model(hand), physics or GRASP_PHYSICS, control_dt,
                         sensor_rng=sensor_rng, gui=gui)  # fmt: skip
        self.clamp_force = clamp_force
        self.clamp: int | None = None
        self.object_offset: tuple[float, float] = (0.0, 0.0)
        self.object_yaw = 0.0
        c = self.backend.client
        self._all_joints = list(range(c.getNumJoints(self.hand.body)))

    def place_object(
        self, name: str | ObjectSpec, offset: tuple[float, float] = (0.0, 0.0),
        drop_gap: float = 0.0, yaw_deg: float = 0.0,
    ) -> PlacedObject:  # fmt: skip
        """Stand the object under the wrist axis with its top at `TOP_Z` + `drop_gap` (m),
        `offset` (m, world x, y) from the axis and turned by `yaw_deg`, clamped there;
        replaces any object."""
        self.remove_object()
        spec = object_spec(name) if isinstance(name, str) else name
        mount = np.asarray(self.backend.client.getBasePositionAndOrientation(self.hand.body)[0])
        xyz = [
            mount[0] + offset[0],
            mount[1] + offset[1],
            TOP_Z + drop_gap - standing_height(spec) / 2,
        ]
        orientation = standing_orientation(spec, yaw_deg)
        body = spawn(self.backend, spec, np.asarray(xyz), orientation)
        c = self.backend.client
        self.clamp = c.createConstraint(
            body, -1, -1, -1, pybullet.JOINT_FIXED, [0, 0, 0], [0, 0, 0], xyz,
            childFrameOrientation=list(orientation),
        )  # fmt: skip
        c.changeConstraint(self.clamp, maxForce=self.clamp_force)
        self.object = PlacedObject(spec, body, self.time)
        self.object_offset = (float(offset[0]), float(offset[1]))
        self.object_yaw = float(yaw_deg)
        self._reading = None
        return self.object

    def remove_object(self) -> None:
        if self.clamp is not None:
            self.backend.client.removeConstraint(self.clamp)
            self.clamp = None
        super().remove_object()

    # -- state: the clamp is not part of a PyBullet state; the pose it was made at is kept -------
    def _object_state(self) -> dict | None:
        state = super()._object_state()
        if state is not None:
            state["offset"] = list(self.object_offset)
            state["yaw_deg"] = self.object_yaw
        return state

    def _match_object(self, state: dict | None) -> None:
        if state is not None:
            spec = ObjectSpec(**{**state["spec"], "size": tuple(state["spec"]["size"])})
            offset = tuple(state["offset"])
            yaw = float(state["yaw_deg"])
            same = (
                self.object is not None and self.object.spec == spec
                and self.object.body == state["body"] and self.object_offset == offset
                and self.object_yaw == yaw
            )  # fmt: skip
            if not same:
                placed = self.place_object(spec, offset, yaw_deg=yaw)
                if placed.body != state["body"]:
                    raise RuntimeError(
                        f"object {spec.name!r} came back as body {placed.body}, the saved state "
                        f"has it as body {state['body']}; the world cannot be restored"
                    )
            self.object.placed_at = float(state["placed_at"])
            return
        super()._match_object(state)

    def _health_joints(self) -> list[int]:
        """Every joint: the Lucs hand has only position servos (the lift's speed is in m/s)."""
        return self._all_joints

    def joint_positions(self) -> np.ndarray:
        """The hand's 8 joints now in servo order: lift (m), wrist and fingers (deg)."""
        hand = self.hand
        c = self.backend.client
        out = []
        for s in self.model.servos:
            q = c.getJointState(hand.body, hand.joint_index[s.joint])[0]
            out.append(q if s.pinion_radius else math.degrees(q))
        return np.array(out)
