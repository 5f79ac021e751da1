"""The ECS scene of seed 003: the GTac-like hand holding an object (the bar), its 15 GTac units,
and a stimulus applied at the top of the held object.

A `GraspScene` (backend, hand, ground, snapshots, checkpoints) with the GTac hand
(`devrobot.sim.hands.gtac`: palm vertical, palm y = world up), physics at 300 Hz
(`ECS_PHYSICS`) and a control step of 1/150 s (`ECS_CONTROL_DT`: the GTac-Hand's 150 Hz
cycle, 2 physics steps).

The hand frame (= the palm frame, every stimulus and pose below is in it): x from the wrist
to the knuckles (along the fingers), y across the palm towards the thumb (the held bar's axis,
world up), z the palm normal (out of the palm, towards a held object).

The bar (`sim/objects.py` "gtac-bar", SPEC 2.5: hollow, 102 mm, outer radius 40 mm, 2 mm wall,
26.2 g) collides as a solid cylinder with the hollow bar's mass and thin-shell inertia: the hand
only ever touches its outer surface.

API (what the ECS session and the live loops call):
  - `place_object(spec, xyz=None, quaternion=None, fixture=True)`: any `sim/objects.py` spec
    (or name) at a pose in the hand frame (default: the bar's place in the open hand,
    `gtac.BAR_CENTRE`, a cylinder's axis along hand y); with `fixture` a fixed constraint (the
    fixture / the experimenter's hand, at most `FIXTURE_FORCE` N) holds it there until
    `release_fixture()` (call it once the grasp holds the object).
  - `skin_frame()` -> (285,) int64 raw counts now (`devrobot.sim.gtac_skin`; noise drawn once
    per physics step from `sensor_rng`, then reused); `skin_reading()` the full `SkinReading`.
  - `apply_stimulus(force_hand (3,) N, torque_hand (3,) N m)`: a wrench applied at the top of
    the held object (the end of its axis on the thumb side, + hand y) every physics step from
    now on until changed (`clear_stimulus()` = zeros); PyBullet clears external forces after
    each step, so `step_physics` re-applies it before every step.
  - `object_top()` -> the world point the stimulus acts at; `object_in_hand()` -> pose (7,).
"""

from __future__ import annotations

import numpy as np

from devrobot.config import ECS_FRAME_S, ECS_PHYSICS, PhysicsConfig
from devrobot.sim._bullet import pybullet
from devrobot.sim.grasp_scene import GraspScene, PlacedObject
from devrobot.sim.gtac_skin import GTacSkin, SkinReading
from devrobot.sim.hands import gtac
from devrobot.sim.hands.builder import hand_model
from devrobot.sim.objects import ObjectSpec, object_spec, spawn

HAND = "gtac"
ECS_CONTROL_DT = ECS_FRAME_S  # s: 1/150 (ECS_PHYSICS: 300 Hz, 20 solver iterations)
FIXTURE_FORCE = 50.0  # N: the fixture holds the object against far more than a grasp pushes
BAR = "gtac-bar"
# a cylinder in the hand: its axis (the object's z) along hand y
CYLINDER_IN_HAND = (-np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5))  # -90 deg about x: z -> +y


def _quat_mul(a, b) -> np.ndarray:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ])  # fmt: skip


class EcsScene(GraspScene):
    """The GTac hand, its skin, an object in it and the stimulus on that object."""

    def __init__(
        self,
        physics: PhysicsConfig | None = None,
        control_dt: float = ECS_CONTROL_DT,
        sensor_rng: np.random.Generator | None = None,
        skin_seed: int = 0,
        gui: bool = False,
        friction: float = 0.8,
    ) -> None:
        super().__init__(hand_model(HAND), physics or ECS_PHYSICS, control_dt,
                         sensor_rng=sensor_rng, gui=gui, friction=friction)  # fmt: skip
        self.skin = GTacSkin(self.hand, seed=skin_seed)
        self.skin_seed = int(skin_seed)
        self.fixture: int | None = None
        self.object_xyz = tuple(gtac.BAR_CENTRE)
        self.object_quat = tuple(CYLINDER_IN_HAND)
        self.stimulus_force = np.zeros(3)
        self.stimulus_torque = np.zeros(3)
        self._skin: tuple[int, SkinReading] | None = None
        self._all_joints = list(self.hand.joint_index.values())
        # the palm is fixed to the mount: its frame never moves
        self._palm = self.hand.palm_pose()
        self._palm_quat = self.backend.client.getLinkState(
            self.hand.body, self.hand.link_index[self.model.palm_link]
        )[5]

    # -- frames ---------------------------------------------------------------------------------
    def hand_frame(self) -> tuple[np.ndarray, np.ndarray]:
        """World origin (m) and rotation (3, 3, hand -> world) of the hand (palm) frame."""
        return self._palm

    def object_in_hand(self) -> np.ndarray | None:
        """The object's centre (m) and quaternion (x, y, z, w) in the hand frame, or None."""
        return self.object_pose_in_palm()

    # -- objects --------------------------------------------------------------------------------
    def place_object(
        self,
        name: str | ObjectSpec = BAR,
        xyz: tuple[float, float, float] | None = None,
        quaternion: tuple[float, float, float, float] | None = None,
        fixture: bool = True,
    ) -> PlacedObject:
        """Put `name` at `xyz` (m) with `quaternion` (x, y, z, w), both in the hand frame
        (defaults: `gtac.BAR_CENTRE`, a cylinder's axis along hand y), held by the fixture
        when `fixture`; replaces any object."""
        self.remove_object()
        spec = object_spec(name) if isinstance(name, str) else name
        xyz = tuple(gtac.BAR_CENTRE) if xyz is None else tuple(map(float, xyz))
        if quaternion is None:
            quaternion = CYLINDER_IN_HAND if spec.shape == "cylinder" else (0.0, 0.0, 0.0, 1.0)
        quaternion = tuple(map(float, quaternion))
        origin, rot = self.hand_frame()
        world_xyz = origin + rot @ np.asarray(xyz)
        world_quat = _quat_mul(self._palm_quat, quaternion)
        body = spawn(self.backend, spec, world_xyz, tuple(world_quat))
        self.object = PlacedObject(spec, body, self.time)
        self.object_xyz, self.object_quat = xyz, quaternion
        if fixture:
            c = self.backend.client
            self.fixture = c.createConstraint(
                body, -1, -1, -1, pybullet.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                world_xyz.tolist(), childFrameOrientation=world_quat.tolist(),
            )  # fmt: skip
            c.changeConstraint(self.fixture, maxForce=FIXTURE_FORCE)
        self._reading = None
        self._skin = None
        return self.object

    def release_fixture(self) -> None:
        """The fixture lets go: from now on only the grasp holds the object."""
        if self.fixture is not None:
            self.backend.client.removeConstraint(self.fixture)
            self.fixture = None

    def remove_object(self) -> None:
        self.release_fixture()
        self.clear_stimulus()
        super().remove_object()
        self._skin = None

    # -- the stimulus ---------------------------------------------------------------------------
    def apply_stimulus(self, force_hand, torque_hand) -> None:
        """A wrench in the hand frame (N, N m) at the top of the object, every physics step."""
        force = np.asarray(force_hand, dtype=float).reshape(3)
        torque = np.asarray(torque_hand, dtype=float).reshape(3)
        if not (np.isfinite(force).all() and np.isfinite(torque).all()):
            raise ValueError(f"stimulus must be finite, got force {force}, torque {torque}")
        self.stimulus_force, self.stimulus_torque = force, torque

    def clear_stimulus(self) -> None:
        self.stimulus_force = np.zeros(3)
        self.stimulus_torque = np.zeros(3)

    def object_top(self) -> np.ndarray | None:
        """World point (m) at the top of the object: the end of a cylinder's axis on the hand's
        +y side (the object's extent along hand y above its centre for other shapes)."""
        if self.object is None:
            return None
        c = self.backend.client
        pos, orn = c.getBasePositionAndOrientation(self.object.body)
        rot = np.asarray(c.getMatrixFromQuaternion(orn)).reshape(3, 3)
        _, hand_rot = self.hand_frame()
        up = hand_rot[:, 1]
        spec = self.object.spec
        if spec.shape == "cylinder":
            axis = rot[:, 2] * (spec.size[1] / 2)
            return np.asarray(pos) + (axis if axis @ up >= 0 else -axis)
        half = spec.size[0] / 2 if spec.shape == "sphere" else float(
            np.abs(rot.T @ up) @ (np.asarray(spec.size) / 2)
        )  # fmt: skip
        return np.asarray(pos) + up * half

    def _apply_wrench(self) -> None:
        if self.object is None or not (self.stimulus_force.any() or self.stimulus_torque.any()):
            return
        c = self.backend.client
        _, rot = self.hand_frame()
        body = self.object.body
        if self.stimulus_force.any():
            c.applyExternalForce(body, -1, (rot @ self.stimulus_force).tolist(),
                                 self.object_top().tolist(), pybullet.WORLD_FRAME)  # fmt: skip
        if self.stimulus_torque.any():
            c.applyExternalTorque(body, -1, (rot @ self.stimulus_torque).tolist(),
                                  pybullet.WORLD_FRAME)  # fmt: skip

    def step_physics(self, n: int = 1) -> None:
        """`n` physics steps: tendon torques and the stimulus re-applied before each."""
        for _ in range(n):
            self.hand.apply_torques()
            self._apply_wrench()
            self.backend.step(1)

    # -- sensing --------------------------------------------------------------------------------
    def skin_reading(self) -> SkinReading:
        """The 15 units now (noise drawn once per physics step, then reused)."""
        step = self.backend.step_count
        if self._skin is not None and self._skin[0] == step:
            return self._skin[1]
        reading = self.skin.read(self.sensor_rng)
        self._skin = (step, reading)
        return reading

    def skin_frame(self) -> np.ndarray:
        """(285,) int64 raw counts now, in the `ecs_features` frame order."""
        return self.skin_reading().counts

    def _health_joints(self) -> list[int]:
        return self._all_joints

    # -- state: the fixture is not part of a PyBullet state; where it was made is kept ----------
    def _object_state(self) -> dict | None:
        state = super()._object_state()
        if state is not None:
            state["xyz"] = list(self.object_xyz)
            state["quaternion"] = list(self.object_quat)
            state["fixture"] = self.fixture is not None
        return state

    def _match_object(self, state: dict | None) -> None:
        if state is None:
            self.remove_object()
            return
        spec = ObjectSpec(**{**state["spec"], "size": tuple(state["spec"]["size"])})
        xyz, quat = tuple(state["xyz"]), tuple(state["quaternion"])
        same = (
            self.object is not None and self.object.spec == spec
            and self.object.body == state["body"] and self.object_xyz == xyz
            and self.object_quat == quat and (self.fixture is not None) == state["fixture"]
        )  # fmt: skip
        if not same:
            placed = self.place_object(spec, xyz, quat, fixture=bool(state["fixture"]))
            if placed.body != state["body"]:
                raise RuntimeError(
                    f"object {spec.name!r} came back as body {placed.body}, the saved state has "
                    f"it as body {state['body']}; the world cannot be restored"
                )
        self.object.placed_at = float(state["placed_at"])

    def checkpoint_state(self) -> dict:
        state = super().checkpoint_state()
        state["stimulus"] = [self.stimulus_force.tolist(), self.stimulus_torque.tolist()]
        skin = None
        if self._skin is not None and self._skin[0] == self.backend.step_count:
            r = self._skin[1]
            skin = {"counts": r.counts.tolist(), "taxel_force": r.taxel_force.tolist(),
                    "unit_force": r.unit_force.tolist(), "offset": r.offset.tolist()}  # fmt: skip
        state["skin"] = skin
        return state

    def restore_checkpoint(self, bullet_file, state: dict) -> None:
        super().restore_checkpoint(bullet_file, state)
        force, torque = state["stimulus"]
        self.apply_stimulus(force, torque)
        skin = state["skin"]
        self._skin = None
        if skin is not None:
            self._skin = (int(state["step_count"]), SkinReading(
                np.asarray(skin["counts"], dtype=np.int64),
                np.asarray(skin["taxel_force"], dtype=float),
                np.asarray(skin["unit_force"], dtype=float),
                np.asarray(skin["offset"], dtype=float),
            ))  # fmt: skip

    def restore_state(self, snapshot) -> None:
        super().restore_state(snapshot)
        self._skin = None
