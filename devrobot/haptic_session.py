"""A haptic session: the Lucs Haptic Hand II explores one object, recorded (seed 000 §6).

Output folder (the layout of every recording, `devrobot.recording`; the grasp session's):
    <out>/config.json                     the HapticSessionConfig (seed included), version
    <out>/lucsHand_pressure_o/{data,info}.log   the 45 sensors (counts, model pad order)
    <out>/lucsHand_motors_state_o/...           the 8 servo angles (deg: lift, wrist, then
                                                proximal, distal of fingers f0, f1, f2)
    <out>/groundtruth/                    exact state per control step with the Commander's
                                          grasp events (`record.exploration`, `record.grasp`,
                                          `record.phase`, `record.height`, `record.lift_m`,
                                          `record.wrist_deg`, `record.grasp_end`,
                                          `record.segments`)
    <out>/checkpoint.json (+ .bullet)     what `HapticSession.resume` needs
    <out>/summary.json                    counts and timings of the finished run

It is a `GraspSession` with the haptic scene (`devrobot.sim.haptic_scene.HapticScene`: the
object clamped under the hand), the Commander as its driver
(`devrobot.control.haptic_grasp.HapticExplorer`), and the two ports the Lucs hand has (no bend
sensors). Blow-ups, snapshots, flushes, checkpoints and resume are the grasp session's: a
killed-and-resumed session writes the same bytes as one that never stopped.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from devrobot.config import HapticSessionConfig, from_dict
from devrobot.control.haptic_grasp import HapticExplorer
from devrobot.grasp_session import GraspSession, GraspSummary
from devrobot.recording import CONFIG_FILE, read_run_folder
from devrobot.sim.haptic_scene import HapticScene
from devrobot.sim.sensors import SensorStreams, hand_sources

HAPTIC_STREAMS = ("pressure", "motors")

__all__ = ["HAPTIC_STREAMS", "HapticSession", "HapticSummary", "explorer_for"]


def explorer_for(config: HapticSessionConfig) -> HapticExplorer:
    """The Commander that a session of `config` runs."""
    return HapticExplorer(
        config.object, seed=config.seed, explorations=config.explorations,
        exploration0=config.exploration0, grasp=config.grasp, commander=config.commander,
        control_dt=config.control_dt,
    )  # fmt: skip


@dataclass
class HapticSummary(GraspSummary):
    """A grasp summary with the exploration's counts."""

    object: str = ""
    explorations: int = 0
    grasps_completed: int = 0
    retries: int = 0

    def line(self) -> str:
        rtf = self.sim_time / self.wall_time if self.wall_time > 0 else float("inf")
        per_port = ", ".join(
            f"{port.strip('/').split('/')[1].removesuffix(':o')} {n:,}"
            for port, n in self.samples_per_port.items()
        )
        end = "" if self.driver_done else " (stopped at max_duration, not done)"
        return (
            f"haptic ({self.object}): {self.explorations} exploration(s), "
            f"{self.grasps_completed} grasps completed{end}, {self.sim_time:.1f} s simulated; "
            f"samples per port: {per_port}; {self.blowups} blow-ups, {self.retries} grasps "
            f"redone; wall {self.wall_time:.1f} s (RTF {rtf:.1f}) -> {self.out_dir}"
        )


class HapticSession(GraspSession):
    """Run (or resume) one recorded haptic session in `out_dir`."""

    resume_hint = "`HapticSession.resume({out})` (or the same `devrobot haptic explore`)"

    def __init__(
        self,
        config: HapticSessionConfig,
        out_dir: str | Path,
        driver: HapticExplorer | None = None,
        *,
        progress: bool = False,
        gui: bool = False,
        _resume: bool = False,
    ) -> None:
        super().__init__(config, out_dir, driver or explorer_for(config), progress=progress,
                         gui=gui, _resume=_resume)  # fmt: skip
        ports = self.scene.model.ports()
        sources = [s for s in hand_sources(ports, config.ports) if s.name in HAPTIC_STREAMS]
        self.streams = SensorStreams(config.ports, self.scene.backend.physics_dt,
                                     self.rngs["ports"], sources)  # fmt: skip
        self.samples_per_port = {port: 0 for port in self.streams.ports}

    def _new_scene(self) -> HapticScene:
        cfg = self.config
        return HapticScene(cfg.physics, cfg.control_dt, sensor_rng=self.rngs["hand_noise"],
                           gui=self.gui, hand=cfg.hand)  # fmt: skip

    @classmethod
    def resume(
        cls,
        out_dir: str | Path,
        driver_factory: Callable[[], HapticExplorer] | None = None,
        *,
        progress: bool = False,
        gui: bool = False,
    ) -> HapticSession:
        """Continue a killed (or finished) session from its last checkpoint."""
        out_dir = Path(out_dir)
        saved, checkpoint = read_run_folder(out_dir)
        config = from_dict(HapticSessionConfig, saved["config"], str(out_dir / CONFIG_FILE))
        driver = driver_factory() if driver_factory is not None else explorer_for(config)
        session = cls(config, out_dir, driver, progress=progress, gui=gui, _resume=True)
        session._load_checkpoint(checkpoint)
        return session

    def _ground_truth_row(self) -> tuple:
        """The grasp session's row, with the exact pad forces of this step's reading (taken
        once per physics step: the sensors' port and the grasping module share it)."""
        scene = self.scene
        hand = scene.hand
        name = scene.object.spec.name if scene.object is not None else ""
        return (
            scene.backend.step_count, scene.time, name, scene.object_pose_in_palm(),
            scene.object_contacts(), scene.read_sensors().pad_force.copy(),
            hand.tendon_tensions, hand.servo_angles_deg(), self._cycle_record,
        )  # fmt: skip

    def run(self) -> HapticSummary:
        base = super().run()
        summary = HapticSummary(
            **base.__dict__, object=self.config.object, explorations=self.config.explorations,
            grasps_completed=int(self.driver.completed), retries=int(self.driver.retries),
        )  # fmt: skip
        return self._write_summary_file(summary)
