"""The self-touch scene as a Gymnasium environment.

`SelfTouchEnv` wraps one `devrobot.sim.scene.SelfTouchScene` and exposes it as `env.scene`, so
the babbling controllers of `devrobot.control.babbling` drive the very same object the env
steps and observes (there is one scene, never two). The env holds no physics of its own: it
translates actions to motor targets, advances the scene one control step and reads it back.

Action: the 35 motor position targets in degrees (torso yaw, roll, pitch, then left arm 0-15,
then right arm 0-15), bounded by `scene.torso.motor_limits_deg` and clipped to them.

Observation (a `Dict`, all float32, fresh arrays every call):
    joints            (35,) motor encoders, degrees
    joint_velocities  (35,) motor velocities, deg/s
    left_hand, right_hand          (192,) skin port vectors, 0..255
    left_forearm, right_forearm    (384,) skin port vectors, 0..255

Reward: the number of skin chips touched on the four parts at this step (noise-free chip
activation, see `devrobot.sim.skin`), a self-touch curiosity signal. Episodes never terminate;
they are truncated after `episode_steps` control steps.

Info (fresh objects every call): `touched_part_pairs` (sorted [part, part] lists of body parts
pressing on each other), `time` (simulated s), `chips_touched` (part -> one bool per chip) and
`joints_clipped` (motor names whose encoder fell outside the observation band and was clipped).
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from devrobot.config import PhysicsConfig, SkinConfig, TorsoConfig
from devrobot.icub import SKIN_PARTS
from devrobot.sim.backend import Camera
from devrobot.sim.scene import SelfTouchScene
from devrobot.sim.skin import SkinReading

JOINT_LIMIT_TOLERANCE_DEG = 10.0
"""How far (deg) an encoder may read outside its motor limits inside the observation space
(contacts push joints past their limits); readings are clipped to this band and the clipped
motors are named in `info["joints_clipped"]`, so a clipped observation is never silent."""

MAX_JOINT_VELOCITY_DEG_S = 1.0e5
"""Bound (deg/s) of the joint velocity observation; readings are clipped to +-this value."""

RENDER_CAMERA = Camera(width=320, height=240)
"""Offscreen camera in front of the robot, slightly to its left and above (see `Camera`)."""


class SelfTouchEnv(gymnasium.Env):
    """The iCub-like torso alone, position-controlled, rewarded for touching its own skin."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 80}

    def __init__(
        self,
        physics: PhysicsConfig | None = None,
        torso: TorsoConfig | None = None,
        skin: SkinConfig | None = None,
        control_dt: float = 0.0125,
        episode_steps: int = 800,
        render_mode: str | None = None,
    ) -> None:
        if episode_steps < 1:
            raise ValueError(f"episode_steps must be >= 1, got {episode_steps}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        self.scene = SelfTouchScene(physics=physics, torso=torso, skin=skin, control_dt=control_dt)
        self.control_dt = control_dt
        self.episode_steps = episode_steps
        self.render_mode = render_mode
        self.metadata = {**type(self).metadata, "render_fps": 1.0 / control_dt}
        # The world right after construction: the rest pose at rest. Every reset returns here.
        self._initial_state = self.scene.save_state()
        self.elapsed_steps = 0

        limits = self.scene.torso.motor_limits_deg
        self.action_space = spaces.Box(
            low=limits[:, 0].astype(np.float32),
            high=limits[:, 1].astype(np.float32),
            dtype=np.float32,
        )
        self._joint_low = (limits[:, 0] - JOINT_LIMIT_TOLERANCE_DEG).astype(np.float32)
        self._joint_high = (limits[:, 1] + JOINT_LIMIT_TOLERANCE_DEG).astype(np.float32)
        n_motors = self.scene.n_motors
        observation = {
            "joints": spaces.Box(self._joint_low, self._joint_high, dtype=np.float32),
            "joint_velocities": spaces.Box(
                -MAX_JOINT_VELOCITY_DEG_S, MAX_JOINT_VELOCITY_DEG_S, (n_motors,), np.float32
            ),
        }
        for part in SKIN_PARTS:
            n_taxels = len(self.scene.skin.layouts[part].positions)
            observation[part] = spaces.Box(0.0, 255.0, (n_taxels,), np.float32)
        self.observation_space = spaces.Dict(observation)

    # -- Gymnasium API --------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Back to the post-construction state (or `options["motors"]`, 35 degrees), held.

        The skin noise Generator is spawned from `self.np_random`, so the same seed and the
        same actions give bitwise identical observations.
        """
        super().reset(seed=seed)
        options = dict(options or {})
        start_motors_deg = options.pop("motors", None)
        if options:
            raise ValueError(f"unknown reset option(s) {sorted(options)}; expected 'motors'")
        scene = self.scene
        scene.restore_state(self._initial_state)
        if start_motors_deg is None:
            start_motors_deg = scene.torso.rest_motors_deg
        # Teleporting also refreshes the contact query: restoring a state leaves PyBullet's
        # last contact list in place until the next collision detection.
        scene.set_configuration(self._checked_motors(start_motors_deg, "options['motors']"))
        scene.torso.hold_current()
        scene.skin.rng = self.np_random.spawn(1)[0]
        self.elapsed_steps = 0
        observation, reading, joints_clipped = self._observe()
        return observation, self._info(reading, joints_clipped)

    def step(
        self, action: np.ndarray
    ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """Clip `action` (35 motor targets, deg) to the limits, hold it for one control step."""
        targets = self.scene.torso.clip_motors(self._checked_motors(action, "action"))
        self.scene.torso.set_position_targets(targets)
        self.scene.advance(1)
        self.elapsed_steps += 1
        observation, reading, joints_clipped = self._observe()
        reward = float(sum(int(chips.sum()) for chips in reading.chips_touched.values()))
        truncated = self.elapsed_steps >= self.episode_steps
        return observation, reward, False, truncated, self._info(reading, joints_clipped)

    def render(self) -> np.ndarray | None:
        """(240, 320, 3) uint8 RGB from an offscreen camera in front of the torso."""
        if self.render_mode != "rgb_array":
            return None
        return self.scene.backend.render(RENDER_CAMERA)

    def close(self) -> None:
        self.scene.close()

    # -- helpers --------------------------------------------------------------------------------
    def _checked_motors(self, motors_deg: Any, what: str) -> np.ndarray:
        motors = np.asarray(motors_deg, dtype=float)
        if motors.shape != (self.scene.n_motors,):
            raise ValueError(f"{what} must have shape ({self.scene.n_motors},), got {motors.shape}")
        if not np.isfinite(motors).all():
            raise ValueError(f"{what} must be finite (degrees), got {motors}")
        return motors

    def _observe(self) -> tuple[dict[str, np.ndarray], SkinReading, list[str]]:
        """Observation, skin reading and clipped motors now (one skin read, one noise draw)."""
        positions_deg, velocities_deg_s = self.scene.motor_state()
        reading = self.scene.read_skin()
        outside = (positions_deg < self._joint_low) | (positions_deg > self._joint_high)
        joints_clipped = [self.scene.torso.motor_names[i] for i in np.flatnonzero(outside)]
        observation = {
            "joints": np.clip(positions_deg, self._joint_low, self._joint_high).astype(np.float32),
            "joint_velocities": np.clip(
                velocities_deg_s, -MAX_JOINT_VELOCITY_DEG_S, MAX_JOINT_VELOCITY_DEG_S
            ).astype(np.float32),
        }
        for part in SKIN_PARTS:
            observation[part] = np.array(reading.ports[part], dtype=np.float32)
        return observation, reading, joints_clipped

    def _info(self, reading: SkinReading, joints_clipped: list[str]) -> dict[str, Any]:
        return {
            "touched_part_pairs": [list(pair) for pair in sorted(reading.touched_part_pairs)],
            "time": self.scene.time,
            "chips_touched": {
                part: reading.chips_touched[part].astype(bool).tolist() for part in SKIN_PARTS
            },
            "joints_clipped": joints_clipped,
        }
