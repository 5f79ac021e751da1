"""The grasp scene: backend + one hand + the objects placed on its palm, stepped in control steps.

The counterpart of `devrobot.sim.scene.SelfTouchScene` for the hands: controllers drive it, the
Gymnasium env `devrobot/Grasp-v0` wraps it, and recording sessions attach sensor streams as
observers of `advance` (called after the physics steps they are due at). The scene holds no
controller logic. Every physics step it lets the hand's tendons compute their torques first.

Frames: world z up; the hand's mount sits at `MOUNT_XYZ`, palm face up, fingers along +x. An
object is placed `drop_gap` (m) above the palm centre and settles under gravity.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import NamedTuple

import numpy as np

from devrobot.config import GRASP_PHYSICS, ConfigError, Morphology, PhysicsConfig
from devrobot.sim._bullet import pybullet
from devrobot.sim.backend import Backend, steps_per_period
from devrobot.sim.hands.builder import hand_model
from devrobot.sim.hands.hand import Hand
from devrobot.sim.hands.model import HandModel
from devrobot.sim.objects import ObjectSpec, object_spec, spawn

MOUNT_XYZ = (0.0, 0.0, 0.30)  # m: at 0.10 the open fingertips reached the ground at 30 deg of tilt
MAX_LINK_SPEED = 20.0  # m/s: anything faster is a physics blow-up
GROUND_CLEARANCE = 0.02  # m: the hand's reach must stay this far above the ground


def hand_reach(model: HandModel) -> float:
    """Radius (m) of a ball about the mount's origin that holds the whole hand in every pose:
    along each chain, the lengths of the joint offsets plus the farthest point of the link's
    shapes (box: its half diagonal; capsule: radius + half length; sphere: radius)."""
    by_child = {j.child: j for j in model.body.joints}

    def to_frame(link: str) -> float:
        joint = by_child.get(link)
        return 0.0 if joint is None else to_frame(joint.parent) + float(np.linalg.norm(joint.xyz))

    reach = 0.0
    for link in model.body.links:
        for shape in link.shapes:
            size = np.asarray(shape.size, dtype=float)
            radius = {"box": np.linalg.norm(size), "capsule": size[0] + size[-1] / 2}.get(
                shape.kind, size[0]
            )
            reach = max(reach, to_frame(link.name) + float(np.linalg.norm(shape.xyz)) + radius)
    return reach


@dataclass
class HandReading:
    """One noisy reading of a hand's sensors: bend (deg), pressure (counts), and the exact
    pad forces (N) the counts came from (ground truth)."""

    bend: np.ndarray
    pressure: np.ndarray
    pad_force: np.ndarray


class SceneSnapshot(NamedTuple):
    """An in-process snapshot of a grasp scene (`GraspScene.save_state`)."""

    state_id: int
    step: int
    hand: dict
    object: dict | None


@dataclass
class PlacedObject:
    spec: ObjectSpec
    body: int
    placed_at: float  # s of sim time


@dataclass
class ContactTruth:
    """Ground truth of one state: hand link and object of every contact point, forces (N)."""

    hand_links: np.ndarray
    other_bodies: np.ndarray
    forces: np.ndarray


def build_scene(
    hand: str,
    morphology: Morphology | None = None,
    *,
    physics: PhysicsConfig | None = None,
    control_dt: float = 0.08,
    sensor_rng: np.random.Generator | None = None,
    gui: bool = False,
) -> GraspScene:
    """The grasp scene of hand `hand` with `morphology`'s changes applied; unknown pad or
    servo names are a ConfigError naming what the hand has."""
    model = hand_model(hand)
    m = morphology or Morphology()
    if m.weak_servo:
        if m.weak_servo not in model.servo_names:
            raise ConfigError(
                f"no servo {m.weak_servo!r} to weaken; hand {hand!r} has {model.servo_names}"
            )
        model.servos = [
            dataclasses.replace(s, stall_torque=s.stall_torque * m.weak_factor)
            if s.name == m.weak_servo else s
            for s in model.servos
        ]  # fmt: skip
    unknown = sorted(set(m.disabled_pads) - set(model.pad_names))
    if unknown:
        raise ConfigError(f"disabled_pads: hand {hand!r} has no pads {unknown}; "
                          f"its pads are {model.pad_names}")  # fmt: skip
    scene = GraspScene(model, physics, control_dt, sensor_rng=sensor_rng, gui=gui,
                       friction=m.friction)  # fmt: skip
    scene.disabled_pads = [model.pad_names.index(p) for p in m.disabled_pads]
    return scene


class GraspScene:
    """A hand fixed to the world, its sensors, and objects put on and taken off its palm."""

    def __init__(
        self,
        hand: str | HandModel = "tendon13",
        physics: PhysicsConfig | None = None,
        control_dt: float = 0.08,
        sensor_rng: np.random.Generator | None = None,
        gui: bool = False,
        friction: float = 0.8,
    ) -> None:
        self.backend = Backend(physics or GRASP_PHYSICS, gui=gui)
        model = hand_model(hand) if isinstance(hand, str) else hand
        self.hand = Hand(self.backend, model, MOUNT_XYZ)
        c = self.backend.client
        self.ground = c.createMultiBody(0.0, c.createCollisionShape(pybullet.GEOM_PLANE))
        # The ground catches dropped objects. Where no pose of the hand reaches it, its pairs
        # with the hand's links are left out: they never touch, but the plane's unbounded box
        # overlaps every link and their narrowphase cost ~30 % of a physics step.
        if MOUNT_XYZ[2] - hand_reach(model) > GROUND_CLEARANCE:
            for link in self.hand.link_index.values():
                c.setCollisionFilterPair(self.hand.body, self.ground, link, -1, 0)
        self.control_dt = control_dt
        self.control_steps = steps_per_period(control_dt, self.backend.physics_dt, "control_dt")
        self.sensor_rng = sensor_rng
        self.object: PlacedObject | None = None
        self.disabled_pads: list[int] = []  # pads (model order) that read nothing (broken)
        self._reading: tuple[int, HandReading] | None = None
        self.set_friction(friction)
        by_name = {link.name: link.part for link in model.body.links}
        self._link_part = {k: by_name[name] for name, k in self.hand.link_index.items()}

    # -- clock ----------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self.backend.time

    @property
    def model(self) -> HandModel:
        return self.hand.model

    def step_physics(self, n: int = 1) -> None:
        """`n` physics steps, the tendons' torques recomputed before each."""
        for _ in range(n):
            self.hand.apply_torques()
            self.backend.step(1)

    def advance(
        self,
        n_control_steps: int = 1,
        on_step: Callable[[GraspScene], None] | None = None,
        next_due_step: Callable[[], int] | None = None,
    ) -> None:
        """Run `n_control_steps` control steps; `on_step(scene)` after every physics step that
        reaches `next_due_step()` (sensor streams), as `SelfTouchScene.advance` does."""
        backend = self.backend
        end = backend.step_count + n_control_steps * self.control_steps
        while backend.step_count < end:
            self.step_physics(1)
            if on_step is not None and backend.step_count >= next_due_step():
                on_step(self)

    # -- objects --------------------------------------------------------------------------------
    def place_object(
        self, name: str | ObjectSpec, offset: tuple[float, float] = (0.0, 0.0),
        drop_gap: float = 0.002,
    ) -> PlacedObject:  # fmt: skip
        """Put an object `drop_gap` (m) above the palm centre (`offset` (m) along the palm's x,
        y), its nearest point that far from the hand; a cylinder lies with its axis across the
        palm (along y), a box as its sizes say (x, y, z). Replaces any object there."""
        self.remove_object()
        spec = object_spec(name) if isinstance(name, str) else name
        palm_xyz, rot = self.hand.palm_pose()
        centre = np.asarray(self.model.palm_centre) + np.array(
            [offset[0], offset[1], spec.half_height + drop_gap]
        )
        xyz = palm_xyz + rot @ centre
        c = self.backend.client
        orientation = (0.0, 0.0, 0.0, 1.0)
        if spec.shape == "cylinder":
            orientation = c.getQuaternionFromEuler([np.pi / 2, 0.0, 0.0])  # axis along y
        body = spawn(self.backend, spec, xyz, tuple(orientation))
        # over the palm's ridges or heel that height is inside the hand (a cylinder across the
        # palm 4 mm, a 110 mm block 13 mm): lift it out, drop_gap clear of what it was in
        for _ in range(4):
            near = c.getClosestPoints(self.hand.body, body, 0.0)
            gap = min((p[8] for p in near), default=0.0)
            if gap >= 0.0:
                break
            xyz = xyz + rot[:, 2] * (drop_gap - gap)  # along the palm normal
            c.resetBasePositionAndOrientation(body, xyz.tolist(), orientation)
        self.object = PlacedObject(spec, body, self.time)
        self._reading = None
        return self.object

    def remove_object(self) -> None:
        """Take the object away (the experimenter lifts it off the hand)."""
        if self.object is not None:
            self.backend.client.removeBody(self.object.body)
            self.object = None
            self._reading = None

    def object_pose(self) -> tuple[np.ndarray, np.ndarray] | None:
        """World position (m) and quaternion (x, y, z, w) of the object, or None."""
        if self.object is None:
            return None
        pos, orn = self.backend.client.getBasePositionAndOrientation(self.object.body)
        return np.asarray(pos), np.asarray(orn)

    def object_in_palm_frame(self) -> np.ndarray | None:
        """Object centre in the palm frame (m), or None."""
        pose = self.object_pose()
        if pose is None:
            return None
        palm_xyz, rot = self.hand.palm_pose()
        return rot.T @ (pose[0] - palm_xyz)

    def object_contacts(self) -> int:
        """Number of hand links touching the object now."""
        if self.object is None:
            return 0
        points = self.backend.client.getContactPoints(bodyA=self.hand.body, bodyB=self.object.body)
        return len({p[3] for p in points})

    def fingers_on_object(self) -> int:
        """How many fingers (thumb included) touch the object now, by their links' parts."""
        if self.object is None:
            return 0
        points = self.backend.client.getContactPoints(bodyA=self.hand.body, bodyB=self.object.body)
        fingers = {f.name for f in self.model.fingers}
        return len({self._link_part[p[3]] for p in points} & fingers)

    # -- morphology -----------------------------------------------------------------------------
    def set_friction(self, friction: float) -> None:
        """Lateral friction of every hand link (a covering material raises it)."""
        c = self.backend.client
        for link in self.hand.link_index.values():
            c.changeDynamics(self.hand.body, link, lateralFriction=friction)
        self.friction = friction

    # -- sensing --------------------------------------------------------------------------------
    def read_sensors(self) -> HandReading:
        """Bend and pressure readings now (noise drawn once per physics step, then reused)."""
        step = self.backend.step_count
        if self._reading is not None and self._reading[0] == step:
            return self._reading[1]
        forces = self.hand.pad_forces()
        forces[self.disabled_pads] = 0.0
        reading = HandReading(
            bend=self.hand.bend_deg(self.sensor_rng),
            pressure=self.hand.pressure_counts(forces, self.sensor_rng),
            pad_force=forces,
        )
        self._reading = (step, reading)
        return reading

    def contact_truth(self) -> ContactTruth:
        points = self.hand.contact_points()
        return ContactTruth(
            hand_links=np.array([p[0] for p in points], dtype=np.int64),
            other_bodies=np.array([p[3] for p in points], dtype=np.int64),
            forces=np.array([p[2] for p in points]),
        )

    def _health_joints(self) -> list[int]:
        """The joints `is_healthy` checks (the tendon-driven ones; a subclass may widen it)."""
        return self.hand.tendon_joint_ids

    def is_healthy(self) -> str:
        """'' when the physics is sane, else why not (NaN, a joint faster than 200 rad/s or the
        object faster than 20 m/s)."""
        c = self.backend.client
        states = c.getJointStates(self.hand.body, self._health_joints())
        q = np.array([s[0] for s in states])
        dq = np.array([s[1] for s in states])
        if not (np.isfinite(q).all() and np.isfinite(dq).all()):
            return "non-finite joint state"
        if np.abs(dq).max(initial=0.0) > 200.0:
            return "joint faster than 200 rad/s"
        pose = self.object_pose()
        if pose is not None:
            v, _ = c.getBaseVelocity(self.object.body)
            if not np.isfinite(pose[0]).all() or np.linalg.norm(v) > MAX_LINK_SPEED:
                return "object state exploded"
        return ""

    # -- state ----------------------------------------------------------------------------------
    def object_pose_in_palm(self) -> np.ndarray | None:
        """The object's centre (m) and orientation quaternion (x, y, z, w) in the palm frame, 7
        values, or None without an object (the grasp sidecar's `object_pose`)."""
        if self.object is None:
            return None
        c = self.backend.client
        pos, orn = c.getBasePositionAndOrientation(self.object.body)
        palm = c.getLinkState(self.hand.body, self.hand.link_index[self.model.palm_link])
        # in double precision: PyBullet's invertTransform / multiplyTransforms work in float32
        rot = np.asarray(c.getMatrixFromQuaternion(palm[5])).reshape(3, 3)
        xyz = rot.T @ (np.asarray(pos) - np.asarray(palm[4]))
        px, py, pz, pw = palm[5]
        ax, ay, az, aw = -px, -py, -pz, pw  # the palm's inverse rotation (unit quaternion)
        bx, by, bz, bw = orn
        quaternion = (
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        )  # Hamilton product, (x, y, z, w) as PyBullet writes them
        return np.concatenate([xyz, quaternion])

    def _object_state(self) -> dict | None:
        if self.object is None:
            return None
        spec = self.object.spec
        return {"spec": asdict(spec), "placed_at": self.object.placed_at, "body": self.object.body}

    def _match_object(self, state: dict | None) -> None:
        """Make the world hold the object `state` names (a PyBullet state restores into the
        same bodies only): put it back or take it away; its pose comes with the state."""
        if state is None:
            self.remove_object()
            return
        spec = ObjectSpec(**{**state["spec"], "size": tuple(state["spec"]["size"])})
        if self.object is None or self.object.spec != spec or self.object.body != state["body"]:
            placed = self.place_object(spec)
            if placed.body != state["body"]:
                raise RuntimeError(
                    f"object {spec.name!r} came back as body {placed.body}, the saved state has "
                    f"it as body {state['body']}; the world cannot be restored"
                )
        self.object.placed_at = float(state["placed_at"])

    def save_state(self, *, to_file: bool = False) -> SceneSnapshot:
        """A snapshot for `restore_state` (`to_file`: see `Backend.save_state`)."""
        return SceneSnapshot(
            self.backend.save_state(to_file=to_file), self.backend.step_count, self.hand.state(),
            self._object_state(),
        )  # fmt: skip

    def restore_state(self, snapshot: SceneSnapshot) -> None:
        """Back to `snapshot`, the object it had included (put back or taken away)."""
        self._match_object(snapshot.object)
        self.backend.restore_state(snapshot.state_id, snapshot.step)
        self.hand.load_state(snapshot.hand)
        self._reading = None

    def checkpoint_state(self) -> dict:
        """JSON-ready state beside a `.bullet` file (`Backend.save_state_file`): step count,
        hand, object, and the reading of this step if one was taken (its noise is drawn)."""
        reading = None
        if self._reading is not None and self._reading[0] == self.backend.step_count:
            r = self._reading[1]
            reading = {"bend": r.bend.tolist(), "pressure": r.pressure.tolist(),
                       "pad_force": r.pad_force.tolist()}  # fmt: skip
        return {
            "step_count": self.backend.step_count,
            "hand": self.hand.state(),
            "object": self._object_state(),
            "reading": reading,
        }

    def restore_checkpoint(self, bullet_file, state: dict) -> None:
        """Load a checkpoint (`.bullet` file + `checkpoint_state()`) into this scene: a new
        scene built like the one that saved it continues exactly as that one would have after
        doing the same (PyBullet's contact caches are not saved, so the writer of a checkpoint
        continues in a new scene too)."""
        self._match_object(state["object"])
        step = int(state["step_count"])
        self.backend.restore_state_file(bullet_file, step)
        self.hand.load_state(state["hand"])
        reading = state["reading"]
        self._reading = None
        if reading is not None:
            self._reading = (step, HandReading(
                bend=np.asarray(reading["bend"], dtype=np.float64),
                pressure=np.asarray(reading["pressure"], dtype=np.int64),
                pad_force=np.asarray(reading["pad_force"], dtype=np.float64),
            ))  # fmt: skip

    def close(self) -> None:
        self.backend.close()

    def __enter__(self) -> GraspScene:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
