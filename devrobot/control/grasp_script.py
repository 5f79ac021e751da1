"""A scripted grasp: open the hand, put the object on the palm, close every finger, hold,
take the object away, open again -- the baseline grasp controller (no learning) and the
driver the recording tests use.

Phases, in control cycles (0.08 s each by default):

    open     (open_cycles)    the hand open, no object;
    settle   (settle_cycles)  the object is placed on the palm at the first cycle and settles;
    close    (close_cycles)   every finger's flexor servo winds `step_deg` per cycle up to
                              `max_flex_deg` (10 deg per cycle to 160 deg by default) while its
                              extensor pays out `extensor_ratio` (0.45) times the flexor angle;
                              with `stop_counts` a finger stops closing once its pads' summed
                              pressure reading reaches that many counts (the threshold grasp of
                              the Lucs grasping module, seed 000: close until the segment's
                              sensors pass a threshold or the joint reaches its limit);
    hold     (hold_cycles)    the servo targets stay where the closing left them;
    release  (release_cycles) the object is taken away at the first cycle and the servos go
                              back to the open pose;

then `done`. The fingers move by the hand's one actuation rule (`Hand.finger_targets`: a
contract command winds the flexors one step and pays the extensors out by the ratio), one
command per finger and cycle while it closes, up to the last whole step at or below
`max_flex_deg`. Each cycle's record: `cycle`, `phase`, `object_present`, `flexor_deg` (the
fingers' flexor windings beyond the open pose, deg, in the hand's finger order) and `closing`
(fingers still closing). Angles in degrees at the servo boundary, as `Hand.set_servo_targets`.
"""

from __future__ import annotations

import numpy as np

PHASES: tuple[str, ...] = ("open", "settle", "close", "hold", "release")


class ScriptedGrasp:
    """The scripted grasp of one object (see the module docstring); a driver of
    `devrobot.grasp_session.GraspSession`."""

    def __init__(
        self,
        object_name: str,
        close_cycles: int = 16,
        hold_cycles: int = 10,
        *,
        open_cycles: int = 3,
        settle_cycles: int = 5,
        release_cycles: int = 8,
        step_deg: float = 10.0,
        max_flex_deg: float = 160.0,
        extensor_ratio: float = 0.45,
        stop_counts: float | None = None,
    ) -> None:
        lengths = (open_cycles, settle_cycles, close_cycles, hold_cycles, release_cycles)
        if min(lengths) < 0 or settle_cycles < 1 or release_cycles < 1:
            raise ValueError(
                f"phase lengths (open, settle, close, hold, release) must be >= 0 with settle "
                f"and release >= 1 (they place and remove the object), got {lengths}"
            )
        if step_deg <= 0 or max_flex_deg <= 0 or extensor_ratio < 0:
            raise ValueError("step_deg and max_flex_deg must be > 0 and extensor_ratio >= 0")
        self.object_name = object_name
        self.step_deg = float(step_deg)
        self.max_flex_deg = float(max_flex_deg)
        self.extensor_ratio = float(extensor_ratio)
        self.stop_counts = stop_counts
        self.phase_lengths = tuple(int(x) for x in lengths)
        self.phase_starts = tuple(int(x) for x in np.cumsum((0,) + lengths[:-1]))
        self.total_cycles = int(sum(lengths))
        self.cycle_index = 0
        self.flex_deg: list[float] = []  # per finger, beyond the open pose
        self.closing: list[bool] = []

    # -- schedule -------------------------------------------------------------------------------
    @property
    def done(self) -> bool:
        return self.cycle_index >= self.total_cycles

    def phase_at(self, cycle: int) -> str:
        """The phase of `cycle` (the last phase for cycles past the end)."""
        for phase, start, length in zip(PHASES, self.phase_starts, self.phase_lengths):
            if cycle < start + length:
                return phase
        return PHASES[-1]

    # -- the driver protocol --------------------------------------------------------------------
    def reset(self, scene) -> None:
        """Fingers fully extended, palm level, no object."""
        scene.remove_object()
        scene.hand.set_tilt(0.0)
        scene.hand.open()
        n = len(scene.model.fingers)
        self.cycle_index = 0
        self.flex_deg = [0.0] * n
        self.closing = [True] * n

    def cycle(self, scene, on_step=None, next_due_step=None) -> dict:
        """One control cycle: the phase's event, servo targets, then one control step."""
        k = self.cycle_index
        phase = self.phase_at(k)
        start = self.phase_starts[PHASES.index(phase)]
        if phase == "settle" and k == start:
            scene.place_object(self.object_name)
        elif phase == "release" and k == start:
            scene.remove_object()
        if phase == "close":
            commands = self._close_commands(scene)
            if any(commands):
                targets = scene.hand.finger_targets(commands, self.step_deg, self.extensor_ratio)
                scene.hand.set_servo_targets(targets)
        elif phase == "release" and k == start:
            self.flex_deg = [0.0] * len(self.flex_deg)
            scene.hand.set_servo_targets(dict(scene.model.open_servo_deg))
        scene.advance(1, on_step, next_due_step)
        self.cycle_index += 1
        return {
            "cycle": k,
            "phase": phase,
            "object_present": scene.object is not None,
            "flexor_deg": list(self.flex_deg),
            "closing": int(sum(self.closing)) if phase == "close" else 0,
        }

    def _close_commands(self, scene) -> list[int]:
        """+1 (contract) for every finger still closing, 0 for the others; a finger stops at
        `max_flex_deg` or, with `stop_counts`, once its pads read that many counts together."""
        model = scene.model
        pressure = None
        if self.stop_counts is not None:
            pressure = scene.read_sensors().pressure
            pad_index = {name: i for i, name in enumerate(model.pad_names)}
        commands = [0] * len(model.fingers)
        for f, finger in enumerate(model.fingers):
            if pressure is not None and self.closing[f]:
                felt = float(sum(pressure[pad_index[p]] for p in finger.pads))
                if felt >= self.stop_counts:
                    self.closing[f] = False  # the threshold is reached: this finger stops
            if not self.closing[f]:
                continue
            if self.flex_deg[f] + self.step_deg <= self.max_flex_deg + 1e-9:
                commands[f] = 1
                self.flex_deg[f] += self.step_deg
            else:
                self.closing[f] = False  # fully wound
        return commands

    def recover(self, scene) -> None:
        """After a physics blow-up (the session restored the last good state): go straight to
        the release (the object is taken away, the hand opens)."""
        release = self.phase_starts[PHASES.index("release")]
        if self.cycle_index < release:
            self.cycle_index = release

    def state(self) -> dict:
        return {
            "cycle_index": self.cycle_index,
            "flex_deg": list(self.flex_deg),
            "closing": list(self.closing),
        }

    def load_state(self, state: dict) -> None:
        self.cycle_index = int(state["cycle_index"])
        self.flex_deg = [float(v) for v in state["flex_deg"]]
        self.closing = [bool(v) for v in state["closing"]]
