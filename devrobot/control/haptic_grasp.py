"""The Grasping Module and the Commander Module of seed 000 (§5.1) on the Lucs Haptic Hand II.

`GraspingModule` carries out one grasp: the proximal segments start closing; every control
step each moving segment's summed sensor reading is compared with the threshold, and the
segment stops when it passes it, when the segment reaches its maximal position, or when it is
blocked where it has no sensor (no progress for `stall_s`); once a finger's proximal segment
has stopped, its distal segment closes the same way ("the idea of this procedure is to let the
robot hand take a shape that is in accordance with the grasped object"). When all six have
stopped the hand holds still for `hold_s` -- the last control step of the hold is the grasp's
end, the state the haptic dataset keeps -- and then opens.

`HapticExplorer` is the Commander and the session's driver (`devrobot.grasp_session`'s
`GraspDriver` protocol): it puts the object on the table at the exploration's pose, moves the
lift and the wrist to each (height, angle) of the schedule, lets the grasping module grasp,
and after `grasps` grasps decides the exploration is complete; with several explorations per
session the hand rises and the object is put back at a new pose between them. Its per-cycle
record (the ground-truth sidecar's `record.*`) holds the grasp events: `exploration`, `grasp`,
`phase`, `height`, `lift_m`, `wrist_deg`, `grasp_end` and the six segments' states.

Everything counts in control steps (integers), so that a checkpointed driver continues exactly.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from devrobot.config import HapticCommanderConfig, HapticGraspConfig
from devrobot.sim.hands.lucs import segment_names, segment_pads
from devrobot.sim.haptic_scene import HapticScene, exploration_pose

# segment states (the record's `segments`)
IDLE, MOVING, STOP_THRESHOLD, STOP_LIMIT, STOP_STALLED = 0, 1, 2, 3, 4
STOPPED = (STOP_THRESHOLD, STOP_LIMIT, STOP_STALLED)
PROGRESS_DEG = 0.5  # deg: less than this over `stall_s` is no progress
PHASES = ("place", "position", "close", "hold", "open", "retract", "done")

__all__ = [
    "GraspingModule",
    "HapticExplorer",
    "IDLE",
    "MOVING",
    "PHASES",
    "STOP_LIMIT",
    "STOP_STALLED",
    "STOP_THRESHOLD",
    "grasp_schedule",
]


def grasp_schedule(config: HapticCommanderConfig) -> list[tuple[int, float, float]]:
    """(height index, lift m, wrist deg) of each grasp of an exploration: height by height,
    angle by angle, the first `config.grasps`."""
    pairs = [(h, lift, angle) for h, lift in enumerate(config.lifts_m)
             for angle in config.wrist_deg]  # fmt: skip
    return pairs[: config.grasps]


def _steps(seconds: float, control_dt: float) -> int:
    return max(1, int(math.ceil(seconds / control_dt - 1e-9)))


class GraspingModule:
    """One grasp at a time: `start()`, then `step(scene)` once per control step before the
    scene advances, until `phase` is "done" (see the module docstring)."""

    def __init__(self, scene_model, config: HapticGraspConfig, control_dt: float) -> None:
        self.config = config
        self.control_dt = control_dt
        self.segments = segment_names()
        pads = segment_pads(scene_model)
        self._pads = [np.asarray(pads[s]) for s in self.segments]
        self._sum = np.zeros((len(self.segments), len(scene_model.pads)))  # (6, 45): 1 = mine
        for i, idx in enumerate(self._pads):
            self._sum[i, idx] = 1.0
        servos = {s.name: s for s in scene_model.servos}
        self._open = np.array([scene_model.open_servo_deg.get(s, 0.0) for s in self.segments])
        self._max = np.array([servos[s].range_deg[1] for s in self.segments])
        self._close_step = config.close_speed_deg_s * control_dt
        self._open_step = config.open_speed_deg_s * control_dt
        self._stall_steps = _steps(config.stall_s, control_dt)
        self._hold_steps = _steps(config.hold_s, control_dt) if config.hold_s > 0 else 0
        self.phase = "done"
        self.state = np.zeros(6, dtype=np.int64)
        self.target = np.zeros(6)
        self.best = np.zeros(6)  # the largest angle a moving segment reached
        self.still = np.zeros(6, dtype=np.int64)  # control steps since it last progressed
        self.hold_left = 0
        self.grasp_end = False  # True in the control step that ends the hold

    # -- the grasp ------------------------------------------------------------------------------
    def start(self, angles_deg: np.ndarray) -> None:
        """Begin a grasp with the segments at `angles_deg` (segment order): proximal move."""
        self.phase = "close"
        self.state[:] = IDLE
        self.state[0::2] = MOVING
        self.target = np.asarray(angles_deg, dtype=float).copy()
        self.best = self.target.copy()
        self.still[:] = 0
        self.grasp_end = False

    def segment_readings(self, pressure: np.ndarray) -> np.ndarray:
        """Summed sensor reading (counts) of each segment."""
        return self._sum @ pressure  # integer counts: the sums are exact

    def step(self, angles_deg: np.ndarray, pressure: np.ndarray) -> dict[str, float]:
        """One control step on the segments' angles (deg) and the sensors' counts now; returns
        the servo targets (deg) to command."""
        cfg = self.config
        self.grasp_end = False
        if self.phase == "close":
            sums = self.segment_readings(pressure)
            for i in np.flatnonzero(self.state == MOVING):
                angle = angles_deg[i]
                if angle > self.best[i] + PROGRESS_DEG:
                    self.best[i] = angle
                    self.still[i] = 0
                else:
                    self.still[i] += 1
                if sums[i] >= cfg.threshold_counts:
                    self._stop(i, STOP_THRESHOLD, angle)
                elif angle >= self._max[i] - cfg.limit_tolerance_deg:
                    self._stop(i, STOP_LIMIT, angle)
                elif self.still[i] >= self._stall_steps:
                    self._stop(i, STOP_STALLED, angle)
                else:
                    ahead = min(self.target[i] + self._close_step, angle + cfg.lead_deg)
                    self.target[i] = min(max(ahead, self.target[i]), self._max[i])
            for f in range(0, 6, 2):  # a finger's distal starts once its proximal stopped
                if self.state[f] in STOPPED and self.state[f + 1] == IDLE:
                    self.state[f + 1] = MOVING
                    self.best[f + 1] = angles_deg[f + 1]
                    self.still[f + 1] = 0
            if (self.state >= STOP_THRESHOLD).all():  # every segment in STOPPED
                self.phase = "hold"
                self.hold_left = self._hold_steps
        elif self.phase == "hold":
            self.hold_left -= 1
            if self.hold_left <= 0:
                self.grasp_end = True
                self.phase = "open"
        elif self.phase == "open":
            self.target = np.maximum(self.target - self._open_step, self._open)
            if (np.abs(angles_deg - self._open) <= cfg.open_tolerance_deg).all() and (
                self.target <= self._open + 1e-9
            ).all():
                self.phase = "done"
                self.state[:] = IDLE
        return dict(zip(self.segments, self.target.tolist()))

    def _stop(self, i: int, why: int, angle: float) -> None:
        self.state[i] = why
        self.target[i] = min(angle + self.config.squeeze_deg, self._max[i])

    def abort(self) -> None:
        """Open now (after a physics blow-up): the grasp is not completed."""
        self.phase = "open"
        self.grasp_end = False

    # -- checkpoints ----------------------------------------------------------------------------
    def state_dict(self) -> dict:
        return {
            "phase": self.phase, "state": self.state.tolist(), "target": self.target.tolist(),
            "best": self.best.tolist(), "still": self.still.tolist(),
            "hold_left": self.hold_left, "grasp_end": self.grasp_end,
        }  # fmt: skip

    def load_state_dict(self, state: dict) -> None:
        self.phase = str(state["phase"])
        self.state = np.asarray(state["state"], dtype=np.int64)
        self.target = np.asarray(state["target"], dtype=float)
        self.best = np.asarray(state["best"], dtype=float)
        self.still = np.asarray(state["still"], dtype=np.int64)
        self.hold_left = int(state["hold_left"])
        self.grasp_end = bool(state["grasp_end"])


class HapticExplorer:
    """The Commander as a grasp-session driver: `explorations` explorations of `object_name`
    (numbered from `exploration0`), each at a pose drawn from `seed` and its number."""

    def __init__(
        self,
        object_name: str,
        *,
        seed: int,
        explorations: int = 1,
        exploration0: int = 0,
        grasp: HapticGraspConfig | None = None,
        commander: HapticCommanderConfig | None = None,
        control_dt: float = 0.02,
    ) -> None:
        self.object_name = object_name
        self.seed = int(seed)
        self.explorations = int(explorations)
        self.exploration0 = int(exploration0)
        self.grasp_config = grasp or HapticGraspConfig()
        self.commander = commander or HapticCommanderConfig()
        self.control_dt = control_dt
        self.schedule = grasp_schedule(self.commander)
        self.module: GraspingModule | None = None
        self.phase = "place"
        self.exploration = 0  # within this session
        self.grasp = 0
        self.settle_left = 0
        self.lift_target = 0.0  # m
        self.wrist_target = 0.0  # deg
        self.completed = 0  # grasps completed (grasp_end seen)
        self.retries = 0  # grasps redone after a blow-up

    # -- the driver protocol --------------------------------------------------------------------
    @property
    def done(self) -> bool:
        return self.phase == "done"

    def pose(self, exploration: int) -> tuple[tuple[float, float], float]:
        """Object offset (m) and yaw (deg) of this session's exploration `exploration`."""
        rng = np.random.default_rng([self.seed, self.exploration0 + exploration])
        return exploration_pose(rng)

    def reset(self, scene: HapticScene) -> None:
        scene.hand.open()
        scene.remove_object()
        self.module = GraspingModule(scene.model, self.grasp_config, self.control_dt)
        self.phase = "place"

    def _servo(self, scene: HapticScene) -> dict[str, float]:
        return dict(zip(scene.model.servo_names, scene.hand.servo_angles_deg().tolist()))

    def cycle(
        self,
        scene: HapticScene,
        on_step: Callable[[HapticScene], None] | None,
        next_due_step: Callable[[], int] | None,
    ) -> dict:
        if self.module is None:
            self.module = GraspingModule(scene.model, self.grasp_config, self.control_dt)
        module = self.module
        cfg = self.commander
        hand = scene.hand
        pinion = scene.model.servos[0].pinion_radius
        grasp_end = False
        if self.phase == "place":
            offset, yaw = self.pose(self.exploration)
            scene.place_object(self.object_name, offset, yaw_deg=yaw)
            self.grasp = 0
            self.phase = "position"
            self._aim()
        elif self.phase == "position":
            angles = self._servo(scene)
            lift_now = math.radians(angles["lift"]) * pinion
            lift_step = cfg.lift_speed_m_s * self.control_dt
            wrist_step = cfg.wrist_speed_deg_s * self.control_dt
            lift_cmd = math.degrees(_toward(lift_now, self.lift_target, lift_step) / pinion)
            wrist_cmd = _toward(angles["wrist"], self.wrist_target, wrist_step)
            hand.set_servo_targets({"lift": lift_cmd, "wrist": wrist_cmd})
            there = (abs(lift_now - self.lift_target) < 1e-3
                     and abs(angles["wrist"] - self.wrist_target) < 1.0)  # fmt: skip
            if there:
                hand.set_servo_targets({"lift": math.degrees(self.lift_target / pinion),
                                        "wrist": self.wrist_target})  # fmt: skip
                self.settle_left -= 1
                if self.settle_left <= 0:
                    module.start(self._segment_angles(scene))
                    self.phase = "close"
        elif self.phase in ("close", "hold", "open"):
            targets = module.step(self._segment_angles(scene), scene.read_sensors().pressure)
            hand.set_servo_targets(targets)
            grasp_end = module.grasp_end
            if grasp_end:
                self.completed += 1
            self.phase = module.phase if module.phase != "done" else self._next_grasp()
        elif self.phase == "retract":
            angles = self._servo(scene)
            lift_now = math.radians(angles["lift"]) * pinion
            step = cfg.lift_speed_m_s * self.control_dt
            hand.set_servo_targets({"lift": math.degrees(_toward(lift_now, 0.0, step) / pinion)})
            if lift_now < 1e-3:
                self.exploration += 1
                self.phase = "place" if self.exploration < self.explorations else "done"
        record = self._record(grasp_end)
        scene.advance(1, on_step, next_due_step)
        return record

    def _aim(self) -> None:
        height, lift, wrist = self.schedule[self.grasp]
        self.lift_target, self.wrist_target = float(lift), float(wrist)
        self.settle_left = _steps(self.commander.settle_s, self.control_dt)

    def _next_grasp(self) -> str:
        self.grasp += 1
        if self.grasp < len(self.schedule):
            self._aim()
            return "position"
        return "retract"

    def _segment_angles(self, scene: HapticScene) -> np.ndarray:
        angles = self._servo(scene)
        return np.array([angles[s] for s in segment_names()])

    def _record(self, grasp_end: bool) -> dict:
        k = min(self.grasp, len(self.schedule) - 1)
        height, lift, wrist = self.schedule[k]
        states = self.module.state if self.module is not None else np.zeros(6, dtype=np.int64)
        return {
            "exploration": self.exploration0 + min(self.exploration, self.explorations - 1),
            "grasp": k,
            "phase": self.phase,
            "height": height,
            "lift_m": float(lift),
            "wrist_deg": float(wrist),
            "grasp_end": bool(grasp_end),
            "segments": states.astype(np.int64).tolist(),
        }

    def recover(self, scene: HapticScene) -> None:
        """After a blow-up (the session restored the last healthy snapshot): open the hand and
        redo the current grasp."""
        self.retries += 1
        if self.phase in ("close", "hold") and self.module is not None:
            self.module.abort()
            self.phase = "open"
            self.grasp -= 1  # `_next_grasp` after opening comes back to this grasp

    def state(self) -> dict:
        return {
            "phase": self.phase, "exploration": self.exploration, "grasp": self.grasp,
            "settle_left": self.settle_left, "lift_target": self.lift_target,
            "wrist_target": self.wrist_target, "completed": self.completed,
            "retries": self.retries,
            "module": None if self.module is None else self.module.state_dict(),
        }  # fmt: skip

    def load_state(self, state: dict) -> None:
        self.phase = str(state["phase"])
        self.exploration = int(state["exploration"])
        self.grasp = int(state["grasp"])
        self.settle_left = int(state["settle_left"])
        self.lift_target = float(state["lift_target"])
        self.wrist_target = float(state["wrist_target"])
        self.completed = int(state["completed"])
        self.retries = int(state["retries"])
        if state["module"] is not None:
            if self.module is None:
                from devrobot.sim.hands.builder import hand_model

                self.module = GraspingModule(hand_model("lucs"), self.grasp_config,
                                             self.control_dt)  # fmt: skip
            self.module.load_state_dict(state["module"])


def _toward(now: float, goal: float, step: float) -> float:
    """`now` moved at most `step` towards `goal`."""
    return goal if abs(goal - now) <= step else now + math.copysign(step, goal - now)
