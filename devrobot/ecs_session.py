"""An ECS recording: the GTac hand grasps the bar and receives the 9 stimuli (seed 003 III-B).

Output folder (the layout of every recording, `devrobot.recording`; the grasp session's):
    <out>/config.json                  the EcsSessionConfig (seed included), software version
    <out>/gtacHand_skin_o/{data,info}.log          `/gtacHand/skin:o`: one message per 150 Hz
                                       frame (every 2nd physics step, exactly, no jitter), 285
                                       raw counts in the `devrobot.data.ecs_features` order
                                       (written as YARP floats: "115.0")
    <out>/gtacHand_motors_state_o/...  `/gtacHand/motors_state:o`: the 6 motor angles (deg,
                                       `devrobot.sim.hands.gtac.MOTORS` order) at 150 Hz
    <out>/groundtruth/                 one row per control step = per frame (`io/groundtruth`,
                                       kind "grasp"): pad_force = the 15 units' pressing normal
                                       force (N), tendon tensions (N), servo angles (deg), and
                                       the driver's record: `record.phase` ("rest", "grasp",
                                       "settle", "stimulus"), `record.gesture`, `record.trial`
                                       (-1 outside trials), `record.ecs_class` ("" outside
                                       trials), `record.force_n` (3,), `record.torque_nm` (3,)
                                       (the wrench at the bar's top, hand frame)
    <out>/checkpoint.json (+ .bullet)  what `EcsSession.resume` needs
    <out>/summary.json                 counts, frames per class, timings

A frame's tx stamp minus `epoch_offset` is the simulated time of its ground-truth row (the
same instant: both are taken at the end of the control step). Every recording starts with
`rest_s` (>= 2 s, 300 frames) of the open hand with the bar in its fixture, untouched, then
the closed-loop grasp (`devrobot.control.ecs_grasp`), then `settle_s` with the fixture let go,
then the stimulus trials (`devrobot.control.ecs_stimuli`) with rests between them.

Blow-ups, snapshots, flushes, checkpoints and resume are the grasp session's: a killed-and-
resumed session writes the same bytes as one that never stopped. After a blow-up in a trial the
driver skips to the next trial's rest (the restored world would blow up the same way again).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from devrobot.config import EcsSessionConfig, StreamTiming, from_dict
from devrobot.control.ecs_grasp import EcsGrasp
from devrobot.control.ecs_stimuli import StimulusPlayer, schedule
from devrobot.data.ecs_features import BASELINE_SAMPLES, ECS_CLASSES
from devrobot.grasp_session import GraspSession, GraspSummary
from devrobot.io.groundtruth import GraspGroundTruthWriter
from devrobot.recording import CONFIG_FILE, read_run_folder
from devrobot.sim.ecs_scene import BAR, EcsScene
from devrobot.sim.sensors import Sample, SensorStreams, StreamSource

SKIN_PORT = "/gtacHand/skin:o"
MOTORS_PORT = "/gtacHand/motors_state:o"
PHASES = ("rest", "grasp", "settle", "stimulus")
DROP_M = 0.020  # m: the bar's centre this far (a quarter of its 80 mm width) from its settled
# pose in the palm = dropped (a held bar creeps up to ~13 mm under the stimuli; a dropped one
# passes 20 mm seconds before it loses the last contact)

__all__ = ["MOTORS_PORT", "SKIN_PORT", "EcsDriver", "EcsSession", "EcsSummary", "FrameStreams"]


def _skin(scene) -> np.ndarray:
    return scene.skin_frame().copy()


def _motors(scene) -> np.ndarray:
    return scene.hand.servo_angles_deg()


def ecs_sources(period: float) -> list[StreamSource]:
    """The two ports of the GTac hand: skin (285 counts) and motors (6 deg), every `period`."""
    timing = StreamTiming(period, period)
    return [StreamSource(SKIN_PORT, "skin", timing, _skin),
            StreamSource(MOTORS_PORT, "motors", timing, _motors)]  # fmt: skip


class FrameStreams(SensorStreams):
    """Sensor streams that sample exactly every `every` physics steps (the first sample at step
    `every`), with the usual latency draws; no period jitter, no float drift of the schedule."""

    def __init__(self, ports, physics_dt: float, rng, sources: Sequence[StreamSource],
                 every: int) -> None:  # fmt: skip
        super().__init__(ports, physics_dt, rng, sources)
        self.every = int(every)
        for s in self.streams:
            s.next_step = self.every
            s.next_time = self.every * physics_dt

    def sample_due(self, scene) -> list[Sample]:
        step = scene.backend.step_count
        out = super().sample_due(scene)
        for sample in out:
            stream = next(s for s in self.streams if s.port == sample.port)
            stream.next_step = step + self.every
            stream.next_time = stream.next_step * self.physics_dt
        return out


class EcsDriver:
    """Rest -> closed-loop grasp -> settle -> stimulus trials, one control step per cycle."""

    def __init__(self, config: EcsSessionConfig) -> None:
        self.config = config
        rng = np.random.default_rng(np.random.SeedSequence([config.seed, config.gesture, 11]))
        self.trials = schedule(config.samples_per_class, rng)
        self.player = StimulusPlayer(self.trials)
        self.rest_frames = int(round(config.rest_s / config.control_dt))
        self.settle_frames = int(round(config.settle_s / config.control_dt))
        self.max_grasp_frames = int(round(config.max_grasp_s / config.control_dt))
        self.grasp = EcsGrasp(config.gesture)
        self.phase = "rest"
        self.frame = 0  # frames spent in the current phase
        self.skipped = 0  # trials cut short by a blow-up
        self.held_xyz: np.ndarray | None = None  # the bar's settled centre in the palm frame (m)
        self.dropped_at: float | None = None  # sim time (s) the bar left the grasp, if it did

    @property
    def done(self) -> bool:
        """All trials played, or the bar dropped (`DROP_M`): the trials after a drop are not
        recorded (frames of a bar that left the hand would carry labels the skin never felt)."""
        return self.phase == "stimulus" and (self.player.done or self.dropped_at is not None)

    def _bar_dropped(self, scene: EcsScene) -> bool:
        """True once the bar's centre has moved more than `DROP_M` from its settled pose."""
        pose = scene.object_pose_in_palm()
        if self.held_xyz is None:
            self.held_xyz = np.asarray(pose[:3], dtype=float).copy()
        if np.linalg.norm(np.asarray(pose[:3]) - self.held_xyz) > DROP_M:
            self.dropped_at = float(scene.time)
        return self.dropped_at is not None

    def reset(self, scene: EcsScene) -> None:
        scene.hand.open()
        scene.place_object(BAR)

    def _next_phase(self, scene: EcsScene) -> None:
        self.phase = PHASES[PHASES.index(self.phase) + 1]
        self.frame = 0
        if self.phase == "settle":
            scene.release_fixture()

    def cycle(self, scene: EcsScene, on_step: Callable | None, next_due_step: Callable | None):
        raw = scene.skin_frame()
        if self.phase == "rest" and self.frame >= self.rest_frames:
            self._next_phase(scene)
        if self.phase == "rest" and self.frame >= self.rest_frames - BASELINE_SAMPLES:
            self.grasp.update(raw)  # the last 300 rest frames are the grasp's baseline
        if self.phase == "grasp":
            if self.grasp.done or self.frame >= self.max_grasp_frames:
                self._next_phase(scene)
            else:
                abduction = float(scene.hand.servo_angles_deg()[0])
                targets = self.grasp.update(raw, abduction)
                if targets:
                    scene.hand.set_servo_targets(targets)
        if self.phase == "settle" and self.frame >= self.settle_frames:
            self._next_phase(scene)
        trial, name = -1, ""
        force = torque = np.zeros(3)
        if self.phase == "stimulus" and not self._bar_dropped(scene):
            trial, name, force, torque = self.player.next()
            scene.apply_stimulus(force, torque)
        elif self.phase == "stimulus":
            scene.clear_stimulus()
        record = {
            "phase": self.phase, "gesture": int(self.config.gesture), "trial": int(trial),
            "ecs_class": name, "force_n": np.asarray(force, dtype=float).copy(),
            "torque_nm": np.asarray(torque, dtype=float).copy(),
        }  # fmt: skip
        self.frame += 1
        scene.advance(1, on_step, next_due_step)
        return record

    def recover(self, scene: EcsScene) -> None:
        """After a blow-up: skip the rest of the current trial (its rest comes next)."""
        if self.phase != "stimulus" or self.player.done:
            return
        starts = self.player._starts
        later = starts[starts > self.player.position]
        self.player.position = int(later[0]) if later.size else self.player.total
        self.skipped += 1
        scene.clear_stimulus()

    def state(self) -> dict:
        return {
            "phase": self.phase, "frame": self.frame, "position": self.player.position,
            "skipped": self.skipped, "grasp": self.grasp.state(),
            "held_xyz": None if self.held_xyz is None else self.held_xyz.tolist(),
            "dropped_at": self.dropped_at,
        }  # fmt: skip

    def load_state(self, state: dict) -> None:
        self.phase = str(state["phase"])
        self.frame = int(state["frame"])
        self.player.position = int(state["position"])
        self.skipped = int(state["skipped"])
        self.grasp.load_state(state["grasp"])
        held = state.get("held_xyz")
        self.held_xyz = None if held is None else np.asarray(held, dtype=float)
        self.dropped_at = state.get("dropped_at")


@dataclass
class EcsSummary(GraspSummary):
    """A grasp summary with the ECS counts: labelled frames per class, trials, grasp."""

    gesture: int = 0
    trials: int = 0
    trials_skipped: int = 0
    frames_per_class: dict[str, int] = field(default_factory=dict)
    unlabelled_frames: int = 0
    grasp_stopped: dict[str, str] = field(default_factory=dict)
    dropped_at: float | None = None  # sim time (s) the bar left the grasp; later trials not run

    def line(self) -> str:
        rtf = self.sim_time / self.wall_time if self.wall_time > 0 else math.inf
        labelled = sum(self.frames_per_class.values())
        dropped = (
            ""
            if self.dropped_at is None
            else f"BAR DROPPED at {self.dropped_at:.1f} s (later trials not recorded); "
        )
        return (
            f"ecs (gesture {self.gesture}): {self.cycles:,} frames, {self.sim_time:.1f} s "
            f"simulated; {self.trials} trials, {labelled:,} labelled frames "
            f"({min(self.frames_per_class.values(), default=0):,} per class), "
            f"{self.unlabelled_frames:,} outside trials; grasp {self.grasp_stopped}; "
            f"{dropped}"
            f"{self.blowups} blow-ups; wall {self.wall_time:.1f} s (RTF {rtf:.1f}) "
            f"-> {self.out_dir}"
        )


class EcsSession(GraspSession):
    """Run (or resume) one ECS recording in `out_dir`."""

    resume_hint = "`EcsSession.resume({out})` (or the same `devrobot ecs record`)"

    def __init__(
        self,
        config: EcsSessionConfig,
        out_dir: str | Path,
        driver: EcsDriver | None = None,
        *,
        progress: bool = False,
        gui: bool = False,
        _resume: bool = False,
    ) -> None:
        super().__init__(config, out_dir, driver or EcsDriver(config), progress=progress,
                         gui=gui, _resume=_resume)  # fmt: skip
        self.streams = FrameStreams(
            config.ports, self.scene.backend.physics_dt, self.rngs["ports"],
            ecs_sources(config.control_dt), self.scene.control_steps,
        )  # fmt: skip
        self.samples_per_port = {port: 0 for port in self.streams.ports}
        self.frames_per_class = {name: 0 for name in ECS_CLASSES}
        self.unlabelled = 0

    def _new_scene(self) -> EcsScene:
        cfg = self.config
        return EcsScene(cfg.physics, cfg.control_dt, sensor_rng=self.rngs["hand_noise"],
                        skin_seed=cfg.seed, gui=self.gui)  # fmt: skip

    @classmethod
    def resume(cls, out_dir: str | Path, driver_factory=None, *, progress: bool = False,
               gui: bool = False) -> EcsSession:  # fmt: skip
        """Continue a killed (or finished) session from its last checkpoint."""
        out_dir = Path(out_dir)
        saved, checkpoint = read_run_folder(out_dir)
        config = from_dict(EcsSessionConfig, saved["config"], str(out_dir / CONFIG_FILE))
        driver = driver_factory() if driver_factory is not None else EcsDriver(config)
        session = cls(config, out_dir, driver, progress=progress, gui=gui, _resume=True)
        session._load_checkpoint(checkpoint)
        return session

    def _ground_truth_row(self) -> tuple:
        """The grasp row with the units' pressing forces of this step's skin reading as
        pad_force (the reading the skin port sampled)."""
        scene = self.scene
        hand = scene.hand
        name = scene.object.spec.name if scene.object is not None else ""
        return (
            scene.backend.step_count, scene.time, name, scene.object_pose_in_palm(),
            scene.object_contacts(), scene.skin_reading().unit_force[:, 2].copy(),
            hand.tendon_tensions, hand.servo_angles_deg(), self._cycle_record,
        )  # fmt: skip

    def _count_row(self, row: tuple) -> None:
        super()._count_row(row)
        record = row[-1]
        if record["trial"] >= 0:
            self.frames_per_class[record["ecs_class"]] += 1
        else:
            self.unlabelled += 1

    def _groundtruth_writer(self, n_chunks: int) -> GraspGroundTruthWriter:
        model = self.scene.model
        return GraspGroundTruthWriter(
            self.out_dir, hand=model.name, pads=model.pad_names,
            tendons=[t.name for t in model.tendons], servos=model.servo_names, bends=[],
            ports={"skin": SKIN_PORT, "motors": MOTORS_PORT}, n_chunks=n_chunks,
        )  # fmt: skip

    def _counters(self) -> dict:
        return {**super()._counters(), "frames_per_class": dict(self.frames_per_class),
                "unlabelled": self.unlabelled}  # fmt: skip

    def _load_counters(self, counters: dict) -> None:
        super()._load_counters(counters)
        self.frames_per_class = {k: int(v) for k, v in counters["frames_per_class"].items()}
        self.unlabelled = int(counters["unlabelled"])

    def run(self) -> EcsSummary:
        base = super().run()
        summary = EcsSummary(
            **base.__dict__, gesture=self.config.gesture, trials=len(self.driver.trials),
            trials_skipped=self.driver.skipped, frames_per_class=dict(self.frames_per_class),
            unlabelled_frames=self.unlabelled, grasp_stopped=dict(self.driver.grasp.stopped),
            dropped_at=self.driver.dropped_at,
        )  # fmt: skip
        return self._write_summary_file(summary)
