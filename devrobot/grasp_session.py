"""A grasp session: a driver runs the grasp scene while its hand's ports are recorded.

Output folder (the layout of every recording, `devrobot.recording`):
    <out>/config.json                     the GraspSessionConfig (seed included), software version
    <out>/tendonHand_bend_o/{data,info}.log   one yarpdatadumper folder per port of the hand:
    <out>/tendonHand_pressure_o/...           bend sensors (deg), pressure pads (counts),
    <out>/tendonHand_motors_state_o/...       servo angles (deg)
    <out>/groundtruth/                    exact state per control step
                                          (`devrobot.io.groundtruth.GraspGroundTruthWriter`)
    <out>/checkpoint.json (+ .bullet)     what `GraspSession.resume` needs
    <out>/summary.json                    counts and timings of the finished run

A *driver* (`GraspDriver`) is the controller: it opens the hand, places and removes objects,
commands the servos and advances the scene one control step per `cycle`; the session records
what the hand senses meanwhile and the driver's per-cycle record beside the ground truth. The
scripted grasp (`devrobot.control.grasp_script.ScriptedGrasp`) and the grasp-learning run
(`devrobot.control.grasp_learning.GraspLearningRun`) are drivers.

The recording loop is the babbling session's (`devrobot.recording.RecordingSession`): samples
are committed only at healthy snapshots; a blow-up (`GraspScene.is_healthy()` not '') restores
the last snapshot (object included), is counted, and the driver recovers (its `recover(scene)`
if it has one; otherwise the object is taken off the hand, and after `RESET_AFTER_BLOWUPS` in a
row the hand is opened too); every `flush_interval` simulated seconds the dumps are flushed and
a checkpoint is written. PyBullet's saved worlds lack its contact caches, so the session goes
on from each checkpoint in a new scene restored from the checkpoint files, as `resume` does: a
killed-and-resumed session writes the same bytes as one that never stopped (the driver's
`state()` must hold everything its future depends on).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from devrobot.config import GraspSessionConfig, from_dict
from devrobot.io.groundtruth import GraspGroundTruthWriter
from devrobot.recording import CONFIG_FILE, RecordingSession, read_run_folder
from devrobot.rng import make_rngs
from devrobot.sim.grasp_scene import GraspScene, build_scene
from devrobot.sim.sensors import SensorStreams, hand_sources

RESET_AFTER_BLOWUPS = 5  # blow-ups in a row after which the fallback recovery opens the hand
_RNG_NAMES = ("hand_noise", "ports")

__all__ = ["GraspDriver", "GraspSession", "GraspSummary", "RecoveringDriver"]


@runtime_checkable
class GraspDriver(Protocol):
    """The controller of a grasp session.

    `reset(scene)`: the start of the session (hand open, no object). `cycle(scene, on_step,
    next_due_step)`: one control step / learning cycle: act, then call
    `scene.advance(1, on_step, next_due_step)` exactly once, and return the cycle's record (a
    dict of scalars or 1-D sequences with the same keys every cycle; {} for none). `done`:
    the session ends. `state()` / `load_state(state)`: JSON-ready state for checkpoints; a
    driver built anew and given `load_state(state())` must continue exactly as the original."""

    @property
    def done(self) -> bool: ...

    def reset(self, scene: GraspScene) -> None: ...

    def cycle(
        self,
        scene: GraspScene,
        on_step: Callable[[GraspScene], None] | None,
        next_due_step: Callable[[], int] | None,
    ) -> dict: ...

    def state(self) -> dict: ...

    def load_state(self, state: dict) -> None: ...


@runtime_checkable
class RecoveringDriver(GraspDriver, Protocol):
    """A driver that chooses what to do after a physics blow-up: `recover(scene)` is called
    once the session has restored the last healthy snapshot (scene and driver state)."""

    def recover(self, scene: GraspScene) -> None: ...


@dataclass
class GraspSummary:
    """What a grasp session wrote; `line()` is the one-line summary."""

    out_dir: str
    hand: str
    sim_time: float
    wall_time: float
    cycles: int
    object_cycles: int
    contact_cycles: int
    samples_per_port: dict[str, int]
    blowups: int
    driver_done: bool
    resumed: bool = False

    def line(self) -> str:
        per_port = ", ".join(
            f"{port.strip('/').split('/')[1].removesuffix(':o')} {n:,}"  # /hand/motors/state:o
            for port, n in self.samples_per_port.items()
        )
        rtf = self.sim_time / self.wall_time if self.wall_time > 0 else math.inf
        end = "" if self.driver_done else " (stopped at max_duration, driver not done)"
        return (
            f"grasp ({self.hand}): {self.cycles:,} cycles, {self.sim_time:.1f} s simulated{end}; "
            f"object on the hand {self.object_cycles:,} cycles, touching {self.contact_cycles:,}; "
            f"samples per port: {per_port}; {self.blowups} blow-ups; wall {self.wall_time:.1f} s "
            f"(RTF {rtf:.1f}) -> {self.out_dir}"
        )


class GraspSession(RecordingSession):
    """Run (or resume) one recording of `driver` on a grasp scene in `out_dir`."""

    resume_hint = "`GraspSession.resume({out}, driver_factory)`"
    rng_names = _RNG_NAMES

    def __init__(
        self,
        config: GraspSessionConfig,
        out_dir: str | Path,
        driver: GraspDriver,
        *,
        progress: bool = True,
        gui: bool = False,
        _resume: bool = False,
    ) -> None:
        if not isinstance(driver, GraspDriver):
            raise TypeError(
                f"{type(driver).__name__} is not a grasp driver: it needs done, reset(scene), "
                "cycle(scene, on_step, next_due_step), state() and load_state(state)"
            )
        super().__init__(config, out_dir, progress=progress, resume=_resume)
        self.gui = gui  # the PyBullet window, paced to real time
        self._wall_start: float | None = None
        self.ports = config.ports
        self.driver = driver
        self.rngs = make_rngs(config.seed)
        self.scene = self._new_scene()
        self.streams = SensorStreams(
            config.ports,
            self.scene.backend.physics_dt,
            self.rngs["ports"],
            hand_sources(self.scene.model.ports(), config.ports),
        )
        self.samples_per_port = {port: 0 for port in self.streams.ports}
        self.cycles = 0
        self.object_cycles = 0
        self.contact_cycles = 0
        self._cycle_record: dict = {}

    def _new_scene(self) -> GraspScene:
        cfg = self.config
        return build_scene(
            cfg.hand, cfg.morphology, physics=cfg.physics, control_dt=cfg.control_dt,
            sensor_rng=self.rngs["hand_noise"], gui=self.gui,
        )  # fmt: skip

    # -- construction for resume ----------------------------------------------------------------
    @classmethod
    def resume(
        cls,
        out_dir: str | Path,
        driver_factory: Callable[[], GraspDriver],
        *,
        progress: bool = True,
        gui: bool = False,
    ) -> GraspSession:
        """Continue a killed (or finished) session from its last checkpoint; `driver_factory()`
        builds the driver as the session was started with (its state comes from the
        checkpoint)."""
        out_dir = Path(out_dir)
        saved, checkpoint = read_run_folder(out_dir)
        config = from_dict(GraspSessionConfig, saved["config"], str(out_dir / CONFIG_FILE))
        session = cls(config, out_dir, driver_factory(), progress=progress, gui=gui, _resume=True)
        session._load_checkpoint(checkpoint)
        return session

    # -- running --------------------------------------------------------------------------------
    def run(self) -> GraspSummary:
        started = time.perf_counter()
        try:
            self._record(None)
        finally:
            self.scene.close()
        summary = GraspSummary(
            out_dir=str(self.out_dir),
            hand=self.config.hand,
            sim_time=self.scene.backend.time,
            wall_time=time.perf_counter() - started,
            cycles=self.cycles,
            object_cycles=self.object_cycles,
            contact_cycles=self.contact_cycles,
            samples_per_port=dict(self.samples_per_port),
            blowups=self.blowups,
            driver_done=bool(self.driver.done),
            resumed=self.resumed,
        )
        return self._write_summary_file(summary)

    # -- hooks of the recording loop ------------------------------------------------------------
    def _finished(self) -> bool:
        return bool(self.driver.done) or self.scene.time >= self.config.max_duration - 1e-9

    def _start(self) -> None:
        self.driver.reset(self.scene)

    def _control_step(self, collect) -> None:
        record = self.driver.cycle(self.scene, collect, self.streams.next_due_step)
        self._cycle_record = dict(record or {})
        if self.gui:  # no faster than real time, so that one can watch
            now = time.perf_counter()
            if self._wall_start is None:
                self._wall_start = now - self.scene.time
            ahead = self.scene.time - (now - self._wall_start)
            if ahead > 0:
                time.sleep(ahead)

    def _health(self) -> str:
        return self.scene.is_healthy()

    def _recover(self, consecutive: int, snapshot: dict) -> dict:
        if isinstance(self.driver, RecoveringDriver):
            self.driver.recover(self.scene)
            return snapshot
        self.scene.remove_object()  # the experimenter takes the object off the hand
        if consecutive >= RESET_AFTER_BLOWUPS:
            self.scene.hand.open()
        return snapshot

    def _ground_truth_row(self) -> tuple:
        scene = self.scene
        hand = scene.hand
        name = scene.object.spec.name if scene.object is not None else ""
        return (
            scene.backend.step_count, scene.time, name, scene.object_pose_in_palm(),
            scene.object_contacts(), hand.pad_forces(), hand.tendon_tensions,
            hand.servo_angles_deg(), self._cycle_record,
        )  # fmt: skip

    def _count_row(self, row: tuple) -> None:
        self.cycles += 1
        if row[2]:
            self.object_cycles += 1
        if row[4] > 0:
            self.contact_cycles += 1

    def _groundtruth_writer(self, n_chunks: int) -> GraspGroundTruthWriter:
        model = self.scene.model
        return GraspGroundTruthWriter(
            self.out_dir, hand=model.name, pads=model.pad_names,
            tendons=[t.name for t in model.tendons], servos=model.servo_names,
            bends=[b.name for b in model.bends], ports=model.ports(), n_chunks=n_chunks,
        )  # fmt: skip

    # -- checkpoints ----------------------------------------------------------------------------
    def _controller_state(self) -> dict:
        return self.driver.state()

    def _load_controller(self, state: dict) -> None:
        self.driver.load_state(state)

    def _save_physics(self) -> dict:
        name = self._write_bullet()
        return {"bullet": name, "scene": self.scene.checkpoint_state()}

    def _load_physics(self, ck: dict) -> None:
        self.scene.restore_checkpoint(self.out_dir / ck["bullet"], ck["scene"])

    def _after_checkpoint(self, checkpoint_file: Path) -> None:
        """Go on in a new scene restored from the checkpoint files, and with the driver state
        read back from them, exactly as `resume` starts."""
        ck = json.loads(checkpoint_file.read_text())
        self.scene.close()
        self.scene = self._new_scene()
        self._load_physics(ck)
        self._load_controller(ck["controller"])

    def _counters(self) -> dict[str, Any]:
        return {
            "samples_per_port": self.samples_per_port,
            "blowups": self.blowups,
            "cycles": self.cycles,
            "object_cycles": self.object_cycles,
            "contact_cycles": self.contact_cycles,
        }

    def _load_counters(self, counters: dict) -> None:
        self.samples_per_port = dict(counters["samples_per_port"])
        self.blowups = int(counters["blowups"])
        self.cycles = int(counters["cycles"])
        self.object_cycles = int(counters["object_cycles"])
        self.contact_cycles = int(counters["contact_cycles"])
