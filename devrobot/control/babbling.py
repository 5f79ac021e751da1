"""Motor babbling controllers that drive the self-touch scene (SPEC 3.1).

A controller is called once per control step with the scene and sets motor targets. It holds no
physics: the scene is passed in. `settled` tells whether the current instant counts as a sample
(random-step: after the joints settled; sinusoidal: while babbling). State for checkpoints is
plain JSON (`state()` / `load_state()`); randomness comes from the Generator passed in.

Motor vectors are (35,) degrees: torso yaw, roll, pitch, then left arm 0-15, then right arm.
"""

from __future__ import annotations

import numpy as np

from devrobot.config import RandomStepConfig, SinusoidalConfig
from devrobot.icub import ARM_MOTORS, SIDES

ARM_OFFSET = {"left": 3, "right": 19}


def arm_slice(side: str) -> slice:
    return slice(ARM_OFFSET[side], ARM_OFFSET[side] + 16)


class RandomStepBabbler:
    """Seed 001 §3.5: every move, each babbled joint steps by d*k, k from `step_sizes`, d = +-1,
    clamped to its range; one arm babbles while the other holds still (or both babble); wait for
    the joints to settle, dwell, and move again.

    The walk steps from the last commanded target (not the encoder), so a blocked arm does not
    bias the walk. Every `restart_every` moves both arms jump to a fresh random pose inside the
    ranges: the start pose changes during the session.
    """

    def __init__(self, config: RandomStepConfig, rng: np.random.Generator) -> None:
        self.config = config
        self.rng = rng
        self.babbled = np.array([ARM_MOTORS.index(m) for m, _, _ in config.ranges], dtype=int)
        self.lo = np.array([lo for _, lo, _ in config.ranges])
        self.hi = np.array([hi for _, _, hi in config.ranges])
        self.hold = dict(config.hold_pose)
        self.targets: np.ndarray | None = None
        self.moves = 0
        self.phase = "move"
        self.phase_start = 0.0
        self.calm_since: float | None = None
        self.settled = False
        self.active_arms: tuple[str, ...] = ()

    # -- helpers --------------------------------------------------------------------------------
    def _arms_for_move(self) -> tuple[str, ...]:
        arms = self.config.arms
        if arms == "both":
            return SIDES
        if arms in SIDES:
            return (arms,)
        return (SIDES[(self.moves // self.config.switch_every) % 2],)

    def _random_pose(self, side: str) -> None:
        sl = arm_slice(side)
        arm = self.targets[sl]
        arm[self.babbled] = self.rng.uniform(self.lo, self.hi)
        self.targets[sl] = arm

    def initial_targets(self, rest_motors_deg: np.ndarray, clip) -> np.ndarray:
        """Rest pose with the hold pose applied and random babbled joints, both arms."""
        self.targets = np.asarray(rest_motors_deg, dtype=float).copy()
        for side in SIDES:
            for motor, value in self.hold.items():
                self.targets[ARM_OFFSET[side] + ARM_MOTORS.index(motor)] = value
            self._random_pose(side)
        self.targets = clip(self.targets)
        return self.targets

    def reset(self, scene) -> None:
        """Start from the scene's rest pose with the hold pose applied and random arm poses."""
        self.initial_targets(scene.torso.rest_motors_deg, scene.torso.clip_motors)
        self._start_move(scene, new_step=False)

    def next_targets(self, clip) -> np.ndarray:
        """Advance the walk by one move and return the new (35,) targets (`clip`: limits)."""
        cfg = self.config
        self.moves += 1
        if self.moves % cfg.restart_every == 0:
            for side in SIDES:
                self._random_pose(side)
        else:
            for side in self._arms_for_move():
                sl = arm_slice(side)
                arm = self.targets[sl]
                k = self.rng.choice(np.asarray(cfg.step_sizes), size=len(self.babbled))
                d = self.rng.choice(np.array([-1.0, 1.0]), size=len(self.babbled))
                arm[self.babbled] = np.clip(arm[self.babbled] + k * d, self.lo, self.hi)
                self.targets[sl] = arm
        self.targets = clip(self.targets)
        return self.targets

    def _start_move(self, scene, new_step: bool = True) -> None:
        if new_step:
            self.next_targets(scene.torso.clip_motors)
        self.active_arms = self._arms_for_move()
        scene.torso.set_position_targets(self.targets)
        self.phase = "move"
        self.phase_start = scene.time
        self.calm_since = None
        self.settled = False

    # -- control step ---------------------------------------------------------------------------
    def update(self, scene) -> None:
        cfg = self.config
        t = scene.time
        if self.phase == "move":
            _, velocity = scene.motor_state()
            calm = np.abs(velocity).max() < cfg.settle_velocity
            self.calm_since = (
                (self.calm_since if self.calm_since is not None else t) if calm else None
            )
            settled = self.calm_since is not None and t - self.calm_since >= cfg.settle_hold
            if settled or t - self.phase_start >= cfg.settle_timeout:
                self.phase = "dwell"
                self.phase_start = t
                self.settled = True
        elif t - self.phase_start >= cfg.dwell:
            self._start_move(scene)

    def reissue(self, scene) -> None:
        """Send the current targets again (after a state restore)."""
        scene.torso.set_position_targets(self.targets)

    def recover(self, scene) -> None:
        """After a blow-up: abandon the current move and babble a new one from here."""
        self.targets = scene.torso.clip_motors(scene.motor_state()[0])
        self._start_move(scene)

    # -- checkpoints ----------------------------------------------------------------------------
    def state(self) -> dict:
        return {
            "targets": self.targets.tolist(), "moves": self.moves, "phase": self.phase,
            "phase_start": self.phase_start, "calm_since": self.calm_since,
            "settled": self.settled, "active_arms": list(self.active_arms),
        }  # fmt: skip

    def load_state(self, state: dict, scene) -> None:
        self.targets = np.asarray(state["targets"], dtype=float)
        self.moves = int(state["moves"])
        self.phase = state["phase"]
        self.phase_start = float(state["phase_start"])
        self.calm_since = state["calm_since"]
        self.settled = bool(state["settled"])
        self.active_arms = tuple(state["active_arms"])
        self.reissue(scene)


class SinusoidalBabbler:
    """icub-hri `babbling`: move to the start pose, then velocity control
    `ref_j = start_j + A sin(2 pi f t)`, `v_j = gain (ref_j - enc_j)` clipped to +-max_velocity,
    on joints 0-6 (arm) or 7-15 (hand) of one arm; every other motor is servoed to its start
    value the same way. After each babble of `babble_duration` s a new one starts (with the start
    pose jittered when `start_jitter` > 0).
    """

    def __init__(self, config: SinusoidalConfig, rng: np.random.Generator) -> None:
        self.config = config
        self.rng = rng
        self.joints = np.arange(0, 7) if config.part == "arm" else np.arange(7, 16)
        self.start: np.ndarray | None = None
        self.phase = "to_start"
        self.phase_start = 0.0
        self.babbles = 0
        self.settled = False

    @property
    def moves(self) -> int:
        return self.babbles

    def _new_start(self, scene) -> None:
        cfg = self.config
        start = scene.torso.rest_motors_deg.copy()
        for side in SIDES:
            start[arm_slice(side)] = cfg.start_pose
        if cfg.start_jitter > 0 and self.babbles > 0:
            sl = arm_slice(cfg.arm)
            arm = start[sl]
            arm[:7] += self.rng.uniform(-cfg.start_jitter, cfg.start_jitter, size=7)
            start[sl] = arm
        self.start = scene.torso.clip_motors(start)
        scene.torso.set_position_targets(self.start)
        self.phase = "to_start"
        self.phase_start = scene.time
        self.settled = False

    def reset(self, scene) -> None:
        self.babbles = 0
        self._new_start(scene)

    def update(self, scene) -> None:
        cfg = self.config
        t = scene.time
        if self.phase == "to_start":
            if t - self.phase_start >= cfg.move_to_start_time:
                self.phase = "babble"
                self.phase_start = t
                self.settled = True
            return
        tb = t - self.phase_start
        if tb >= cfg.babble_duration:
            self.babbles += 1
            self._new_start(scene)
            return
        ref = self.start.copy()
        sl = arm_slice(cfg.arm)
        arm = ref[sl]
        arm[self.joints] += cfg.amplitude * np.sin(2 * np.pi * cfg.frequency * tb)
        ref[sl] = arm
        encoders = scene.motor_state()[0]
        velocity = np.clip(cfg.gain * (ref - encoders), -cfg.max_velocity, cfg.max_velocity)
        scene.torso.set_velocity_targets(velocity)

    def reissue(self, scene) -> None:
        if self.phase == "to_start":
            scene.torso.set_position_targets(self.start)

    def recover(self, scene) -> None:
        self.babbles += 1
        self._new_start(scene)

    def state(self) -> dict:
        return {"start": self.start.tolist(), "phase": self.phase, "phase_start": self.phase_start,
                "babbles": self.babbles, "settled": self.settled}  # fmt: skip

    def load_state(self, state: dict, scene) -> None:
        self.start = np.asarray(state["start"], dtype=float)
        self.phase = state["phase"]
        self.phase_start = float(state["phase_start"])
        self.babbles = int(state["babbles"])
        self.settled = bool(state["settled"])
        self.reissue(scene)
