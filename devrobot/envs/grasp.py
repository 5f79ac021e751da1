"""The grasp scene as a Gymnasium environment: an object on the palm of a tendon-driven hand.

`GraspEnv` wraps one `devrobot.sim.grasp_scene.GraspScene` and exposes it as `env.scene`, so
controllers (`devrobot.control`) can drive the very scene the env steps and observes. The env
holds no physics: it turns actions into servo targets, advances the scene one control step
(`control_dt`, 0.08 s by default: one learning cycle of seed 004's robot) and reads it back.

Actions, chosen by `action=`:
    "servos"  (default) `Box` (13,) float32: every servo's target angle (deg) in
              `scene.model.servo_names` order, bounded by (and clipped to) each servo's range.
    "fingers" `MultiDiscrete([3] * 5, start=-1)`: one command per finger in
              `scene.model.fingers` order (thumb, index, middle, ring, little): -1 extend,
              0 hold, +1 contract -- what `devrobot.control.ligand.finger_commands` makes of the
              network's 10 motor activities. Contract moves the finger's flexor targets by
              +`finger_step_deg` and its extensor targets by -`extensor_ratio` x that (the
              extensor pays out the cable the closing finger's dorsal path gives up); extend
              does the opposite; targets stay in the servo ranges. This is the actuation of
              `devrobot.control.grasp_learning` (defaults: `devrobot.config.ActuationSettings`).
              With `limit_windup=True` a
              flexor target also stays at most one step ahead of the servo's measured angle
              (contract: min(target + step, angle + step)) and the extensors move by
              -`extensor_ratio` x the flexor's actual travel, so a finger stalled on an object
              does not wind up and extending at once undoes contracting.

Observation (a `Dict`, all float32, fresh arrays every call):
    bend            (5,)  bend sensors, deg, 0..90 (one per finger, thumb first)
    pressure        (15,) FSR readings, integer counts 0..1023 in `model.pad_names` order
    servo_angles    (13,) servo angles, deg, in `servo_names` order; kept within each servo's
                    range +-`SERVO_ANGLE_TOLERANCE_DEG` (clipped servos named in info)
    object_in_palm  (1,)  1.0 while an object lies in the palm region, else 0.0
`gymnasium.wrappers.FlattenObservation` turns it into one flat Box (34,) when a learner needs it.

The palm region: the object's centre within `PALM_RADIUS_M` (8 cm) of the palm centre (the palm
pad's centre on the palm's mid-plane, palm frame) and above that mid-plane (palm frame z > 0).

Reward (a shaping, not the success criterion): the sum over the finger pads (tips and middle
phalanges, not the palm or the back) of their normal force in N, each capped at its full-scale
force (`PressurePad.full_scale`, 10 N), minus `DROP_PENALTY` on the step the object leaves the
palm region. Terminated when the object leaves the palm region; truncated after
`episode_steps` control steps. The success criterion of the grasp experiment (the object held
>= 2 s while the palm tilts 30 deg) is `tilt_test`.

Info (fresh objects every call): `time` (simulated s), `object` (its name, or None),
`object_position` (centre in the palm frame, m), `object_world_pose` (position m and quaternion
x, y, z, w, world frame), `object_contacts` (number of hand links touching the object),
`contact_links` (their names, sorted), `pad_forces` (pad name -> N, exact), `servo_targets`
(servo name -> deg) and `servos_clipped` (servos whose angle was clipped into the observation).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from devrobot.config import ActuationSettings, PhysicsConfig
from devrobot.sim.backend import Camera
from devrobot.sim.grasp_scene import MOUNT_XYZ, GraspScene, HandReading
from devrobot.sim.hands.model import HandModel
from devrobot.sim.objects import object_spec

PALM_RADIUS_M = 0.08
"""An object whose centre is farther than this (m) from the palm centre has left the palm."""

DROP_PENALTY = 10.0
"""Subtracted from the reward on the step the object leaves the palm region."""

SERVO_ANGLE_TOLERANCE_DEG = 10.0
"""How far (deg) a servo angle may read outside its range inside the observation space (a
back-driven servo can be pushed a little past it); readings are clipped to this band and the
clipped servos are named in `info["servos_clipped"]`."""

EXTEND, HOLD, CONTRACT = -1, 0, 1
"""The three values of one finger's command with `action="fingers"`."""

RENDER_CAMERA = Camera(target=(0.09, 0.0, MOUNT_XYZ[2] + 0.02), distance=0.33, yaw=60.0,
                       pitch=-35.0, width=320, height=240)  # fmt: skip
"""Offscreen camera above the hand, looking at the palm from the little finger's side."""

ACTION_KINDS = ("servos", "fingers")


@dataclass(frozen=True)
class TiltTestResult:
    """Outcome of `GraspEnv.tilt_test`.

    held: the object stayed within the tolerance of its start position (palm frame) at every
    control step of the ramp and the hold; held_s: simulated s from the start of the tilt until
    the first step it did not (the whole test when held); max_displacement_m: the largest
    distance from the start position (m; inf once the object is gone); final_displacement_m:
    that distance at the end (what `devrobot.control.grasp_learning` judges); tilt_deg: the
    palm's measured tilt at the end (deg about the palm's y axis, + fingertips down)."""

    held: bool
    held_s: float
    max_displacement_m: float
    final_displacement_m: float
    tilt_deg: float


class GraspEnv(gymnasium.Env):
    """A hand fixed palm up, an object placed on its palm, rewarded for pressing it with the
    fingers; the episode ends when the object falls off."""

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 12.5}

    def __init__(
        self,
        hand: str | HandModel = "tendon13",
        objects: str | Sequence[str] = "sphere-60",
        offset_range_m: float = 0.005,
        action: str = "servos",
        finger_step_deg: float = ActuationSettings().servo_step_deg,
        extensor_ratio: float = ActuationSettings().extensor_ratio,
        limit_windup: bool = ActuationSettings().limit_windup,
        control_dt: float = 0.08,
        settle_steps: int = 5,
        episode_steps: int = 300,
        physics: PhysicsConfig | None = None,
        render_mode: str | None = None,
    ) -> None:
        """`objects`: one object name or several (reset picks one with `np_random`);
        `offset_range_m`: the object is placed up to this far (m, uniform along the palm's x and
        y) from the palm centre; `settle_steps`: control steps the open hand holds still after
        placing it; other arguments as in the module docstring."""
        names = [objects] if isinstance(objects, str) else list(objects)
        if not names:
            raise ValueError("objects must name at least one object")
        for name in names:
            object_spec(name)  # an unknown name fails here, with the list of known ones
        if action not in ACTION_KINDS:
            raise ValueError(f"action must be one of {ACTION_KINDS}, got {action!r}")
        if not 0.0 <= offset_range_m <= 0.03:
            raise ValueError(f"offset_range_m must be in [0, 0.03] m, got {offset_range_m}")
        if finger_step_deg <= 0 or extensor_ratio < 0:
            raise ValueError(
                f"finger_step_deg must be > 0 and extensor_ratio >= 0, got {finger_step_deg} "
                f"and {extensor_ratio}"
            )
        if episode_steps < 1 or settle_steps < 0:
            raise ValueError(
                f"episode_steps must be >= 1 and settle_steps >= 0, got {episode_steps} "
                f"and {settle_steps}"
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        self.scene = GraspScene(
            hand=hand, physics=physics, control_dt=control_dt, gui=render_mode == "human"
        )
        self.object_names = names
        self.offset_range_m = offset_range_m
        self.action_kind = action
        self.finger_step_deg = finger_step_deg
        self.extensor_ratio = extensor_ratio
        self.limit_windup = limit_windup
        self.control_dt = control_dt
        self.settle_steps = settle_steps
        self.episode_steps = episode_steps
        self.render_mode = render_mode
        self.metadata = {**type(self).metadata, "render_fps": 1.0 / control_dt}
        # The world right after construction: open hand, no object. Every reset returns here.
        self._initial_state = self.scene.save_state()
        self.elapsed_steps = 0
        self._had_object = False
        self._wall_clock: float | None = None

        model = self.scene.model
        self.servo_names = model.servo_names
        self._servo_range = np.array([s.range_deg for s in model.servos], dtype=float)
        self.n_fingers = len(model.fingers)
        if action == "servos":
            self.action_space = spaces.Box(
                low=self._servo_range[:, 0].astype(np.float32),
                high=self._servo_range[:, 1].astype(np.float32),
                dtype=np.float32,
            )
        else:
            n_fingers = len(model.fingers)
            self.action_space = spaces.MultiDiscrete([3] * n_fingers, start=[EXTEND] * n_fingers)
        self._angle_low = (self._servo_range[:, 0] - SERVO_ANGLE_TOLERANCE_DEG).astype(np.float32)
        self._angle_high = (self._servo_range[:, 1] + SERVO_ANGLE_TOLERANCE_DEG).astype(np.float32)
        bend_range = np.array([b.range_deg for b in model.bends], dtype=np.float32)
        self.observation_space = spaces.Dict(
            {
                "bend": spaces.Box(bend_range[:, 0], bend_range[:, 1], dtype=np.float32),
                "pressure": spaces.Box(
                    0.0, float(model.pressure_counts), (len(model.pads),), np.float32
                ),
                "servo_angles": spaces.Box(self._angle_low, self._angle_high, dtype=np.float32),
                "object_in_palm": spaces.Box(0.0, 1.0, (1,), np.float32),
            }
        )
        pads = {p.name: p for p in model.pads}
        finger_pads = [name for f in model.fingers for name in f.pads]
        self._finger_pad_cols = np.array([model.pad_names.index(n) for n in finger_pads])
        self._finger_pad_cap = np.array([pads[n].full_scale for n in finger_pads])
        centre = model.palm_centre
        self.palm_centre = np.array([centre[0], centre[1], 0.0])  # palm frame, m
        self._link_names = {k: name for name, k in self.scene.hand.link_index.items()}

    # -- Gymnasium API --------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Open hand, level palm, an object placed on it, `settle_steps` control steps held.

        The object is one of `objects` and its offset uniform in +-`offset_range_m`, both drawn
        from `self.np_random`, as is the sensor noise Generator: the same seed and the same
        actions give bitwise identical observations. `options`: "object" (a name, or None for
        an empty hand that never terminates) and "offset" ((dx, dy) m) override the draws.
        """
        super().reset(seed=seed)
        options = dict(options or {})
        name = self.object_names[int(self.np_random.integers(len(self.object_names)))]
        offset = self.np_random.uniform(-self.offset_range_m, self.offset_range_m, 2)
        name = options.pop("object", name)
        offset = np.asarray(options.pop("offset", offset), dtype=float)
        if options:
            raise ValueError(f"unknown reset option(s) {sorted(options)}; expected 'object', "
                             "'offset'")  # fmt: skip
        if offset.shape != (2,) or not np.isfinite(offset).all():
            raise ValueError(f"options['offset'] must be (dx, dy) in m, got {offset}")
        scene = self.scene
        scene.remove_object()
        scene.restore_state(self._initial_state)
        scene.hand.set_tilt(0.0)
        scene.hand.open()
        scene.sensor_rng = self.np_random.spawn(1)[0]
        if name is not None:
            scene.place_object(name, offset=(float(offset[0]), float(offset[1])))
        scene.advance(self.settle_steps)
        self._check_health()
        self._had_object = name is not None
        self.elapsed_steps = 0
        self._wall_clock = None
        observation, reading, clipped = self._observe()
        return observation, self._info(reading, clipped)

    def step(
        self, action: np.ndarray
    ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """Apply `action` (see the module docstring), advance one control step."""
        self._apply(action)
        self.scene.advance(1)
        self._check_health()
        self.elapsed_steps += 1
        observation, reading, clipped = self._observe()
        dropped = self._had_object and not observation["object_in_palm"][0]
        forces = reading.pad_force[self._finger_pad_cols]
        reward = float(np.minimum(forces, self._finger_pad_cap).sum())
        if dropped:
            reward -= DROP_PENALTY
        truncated = self.elapsed_steps >= self.episode_steps
        if self.render_mode == "human":
            self.render()
        return observation, reward, bool(dropped), truncated, self._info(reading, clipped)

    def render(self) -> np.ndarray | None:
        """ "rgb_array": (240, 320, 3) uint8 RGB from an offscreen camera above the hand.
        "human": the PyBullet GUI shows the world; this paces it to real time."""
        if self.render_mode == "rgb_array":
            return self.scene.backend.render(RENDER_CAMERA)
        if self.render_mode == "human":
            now = time.perf_counter()
            if self._wall_clock is not None:
                time.sleep(max(0.0, self._wall_clock + self.control_dt - now))
            self._wall_clock = time.perf_counter()
        return None

    def close(self) -> None:
        self.scene.close()

    # -- the grasp experiment's success criterion -----------------------------------------------
    def tilt_test(
        self,
        policy: Callable[[dict[str, np.ndarray]], Any] | None = None,
        tilt_deg: float = 30.0,
        ramp_steps: int = 10,
        hold_s: float = 2.0,
        tolerance_m: float = 0.02,
    ) -> TiltTestResult:
        """Tilt the palm to `tilt_deg` (+: fingertips down) over `ramp_steps` control steps,
        hold it `hold_s` s, and tell whether the object stayed within `tolerance_m` (m) of
        where it was at the start, in the palm frame.

        The servo targets are held unless `policy(observation)` gives an action each control
        step (the controller keeps running during the test). The test runs outside the episode
        clock (`elapsed_steps` does not move) and leaves the palm tilted; `reset` levels it.
        """
        if ramp_steps < 1 or hold_s < 0 or tolerance_m <= 0:
            raise ValueError(
                f"tilt_test needs ramp_steps >= 1, hold_s >= 0, tolerance_m > 0; got "
                f"{ramp_steps}, {hold_s}, {tolerance_m}"
            )
        scene = self.scene
        start = scene.object_in_palm_frame()
        if start is None:
            raise RuntimeError("tilt_test needs an object on the palm; reset with one first")
        start_tilt = scene.hand.tilt_deg
        hold_steps = math.ceil(hold_s / self.control_dt - 1e-9)
        observation = self._observe()[0]
        worst, distance, held_s, held = 0.0, 0.0, 0.0, True
        for k in range(ramp_steps + hold_steps):
            share = min(1.0, (k + 1) / ramp_steps)
            scene.hand.set_tilt(start_tilt + share * (tilt_deg - start_tilt))
            if policy is not None:
                self._apply(policy(observation))
            scene.advance(1)
            self._check_health()
            observation = self._observe()[0]
            where = scene.object_in_palm_frame()
            distance = math.inf if where is None else float(np.linalg.norm(where - start))
            worst = max(worst, distance)
            if held and distance <= tolerance_m:
                held_s = (k + 1) * self.control_dt
            else:
                held = False
        return TiltTestResult(held, held_s, worst, distance, self._palm_tilt_deg())

    # -- helpers --------------------------------------------------------------------------------
    def _apply(self, action: Any) -> None:
        """Set the servo targets an action asks for (validated, clipped to the ranges)."""
        hand = self.scene.hand
        if self.action_kind == "servos":
            targets = np.asarray(action, dtype=float)
            if targets.shape != (len(self.servo_names),):
                raise ValueError(
                    f"action must have shape ({len(self.servo_names)},) (servo targets, deg), "
                    f"got {targets.shape}"
                )
            if not np.isfinite(targets).all():
                raise ValueError(f"action must be finite (servo targets, deg), got {targets}")
        else:
            commands = np.asarray(action)
            if (
                commands.shape != (self.n_fingers,)
                or not np.isin(commands, (EXTEND, HOLD, CONTRACT)).all()
            ):
                raise ValueError(
                    f"action must be {self.n_fingers} finger commands in "
                    f"{{-1 extend, 0 hold, +1 contract}}, got {action!r}"
                )
            targets = self._finger_targets(commands)
        targets = np.clip(targets, self._servo_range[:, 0], self._servo_range[:, 1])
        hand.set_servo_targets(dict(zip(self.servo_names, targets.tolist())))

    def _finger_targets(self, commands: np.ndarray) -> np.ndarray:
        """Servo targets (deg) after one command per finger (-1 extend, 0 hold, +1 contract)."""
        targets = self.scene.hand.finger_targets(
            commands, self.finger_step_deg, self.extensor_ratio, self.limit_windup
        )
        return np.array([targets[name] for name in self.servo_names])

    def _object_in_palm(self) -> bool:
        where = self.scene.object_in_palm_frame()
        if where is None:
            return False
        return bool(where[2] > 0.0 and np.linalg.norm(where - self.palm_centre) <= PALM_RADIUS_M)

    def _observe(self) -> tuple[dict[str, np.ndarray], HandReading, list[str]]:
        """Observation, reading and clipped servos now (one sensor read, one noise draw)."""
        reading = self.scene.read_sensors()
        angles = self.scene.hand.servo_angles_deg()
        outside = (angles < self._angle_low) | (angles > self._angle_high)
        clipped = [self.servo_names[i] for i in np.flatnonzero(outside)]
        observation = {
            "bend": np.array(reading.bend, dtype=np.float32),
            "pressure": np.array(reading.pressure, dtype=np.float32),
            "servo_angles": np.clip(angles, self._angle_low, self._angle_high).astype(np.float32),
            "object_in_palm": np.array([float(self._object_in_palm())], dtype=np.float32),
        }
        return observation, reading, clipped

    def _info(self, reading: HandReading, servos_clipped: list[str]) -> dict[str, Any]:
        scene = self.scene
        info: dict[str, Any] = {
            "time": scene.time,
            "object": None,
            "object_position": None,
            "object_world_pose": None,
            "object_contacts": 0,
            "contact_links": [],
            "pad_forces": dict(zip(scene.model.pad_names, reading.pad_force.tolist())),
            "servo_targets": scene.hand.servo_targets_deg(),
            "servos_clipped": servos_clipped,
        }
        if scene.object is not None:
            position, quaternion = scene.object_pose()
            truth = scene.contact_truth()
            links = truth.hand_links[truth.other_bodies == scene.object.body]
            names = sorted({self._link_names[int(k)] for k in links})
            info.update(
                object=scene.object.spec.name,
                object_position=scene.object_in_palm_frame().tolist(),
                object_world_pose=(position.tolist(), quaternion.tolist()),
                object_contacts=len(names),
                contact_links=names,
            )
        return info

    def _palm_tilt_deg(self) -> float:
        """Measured palm tilt (deg about its y axis; +: the fingertips, palm x, point down)."""
        _, rot = self.scene.hand.palm_pose()
        return math.degrees(math.atan2(-rot[2, 0], rot[0, 0]))

    def _check_health(self) -> None:
        problem = self.scene.is_healthy()
        if problem:
            raise RuntimeError(
                f"grasp physics blew up at t = {self.scene.time:.3f} s ({problem}); the episode "
                "cannot go on: reset the env"
            )
