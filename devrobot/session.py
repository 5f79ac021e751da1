"""A babbling session: scene + controller + sensor streams -> yarpdatadumper dumps + sidecar.

Output folder (`devrobot.recording`):
    <out>/config.json                 the SessionConfig (seed included) and software version
    <out>/icubSim_<port>/{data,info}.log  one yarpdatadumper folder per port (7 ports)
    <out>/groundtruth/                exact state per control step (devrobot.io.groundtruth)
    <out>/checkpoint.json (+ .bullet) what `resume` needs: flushed sizes, RNG, controller state
    <out>/summary.json                counts and timings of the finished run

The dynamic modes run the shared recording loop of `devrobot.recording.RecordingSession`:
nothing is recorded from a broken physics state: samples wait in a pending list and are
committed only at the next healthy snapshot; a blow-up (NaN, exploding velocity, joint far out
of its limits) restores the last snapshot, is counted, and the controller babbles a new move.
Every `flush_interval` simulated seconds the dumps are fsync'ed and a checkpoint is written; the
uninterrupted run reloads its own checkpoint exactly as `resume` does, so a killed-and-resumed
run writes the same bytes as one that never stopped.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from devrobot.config import ConfigError, SessionConfig, from_dict, to_dict
from devrobot.config import replace as config_replace
from devrobot.control.babbling import RandomStepBabbler, SinusoidalBabbler
from devrobot.control.kinematic import KinematicSampler
from devrobot.icub import SKIN_PARTS, skin_port_name
from devrobot.io.atomic import atomic_write_json
from devrobot.io.groundtruth import GroundTruthWriter, pair_vector
from devrobot.recording import (
    CONFIG_FILE,
    MAX_CONSECUTIVE_BLOWUPS,
    RecordingSession,
    progress_bar,
    read_run_folder,
)
from devrobot.rng import make_rngs
from devrobot.sim.scene import SelfTouchScene
from devrobot.sim.sensors import MOTOR_SLICES, Sample, SensorStreams

KINEMATIC_QUERY_THRESHOLD = 0.08  # contact breaking threshold: near pairs reported a bit early
KINEMATIC_SAMPLE_PERIOD = 0.05  # s of virtual time between kinematic samples on the ports
KINEMATIC_FLUSH_EVERY = 5000  # samples between checkpoints in kinematic mode
_RNG_NAMES = ("controller", "skin_noise", "ports")
RESET_AFTER_BLOWUPS = 5  # consecutive blow-ups after which the arms restart from the rest pose
__all__ = ["MAX_CONSECUTIVE_BLOWUPS", "RESET_AFTER_BLOWUPS", "BabbleSession", "SessionSummary"]


@dataclass
class SessionSummary:
    """What a session wrote; `line()` is the one-line summary the CLI prints."""

    out_dir: str
    mode: str
    sim_time: float
    wall_time: float
    samples_per_port: dict[str, int]
    touch_samples_per_part: dict[str, int]
    moves: int
    settled_touch_moves: int
    blowups: int
    resumed: bool = False
    extra: dict = field(default_factory=dict)

    def line(self) -> str:
        per_port = ", ".join(
            f"{_short_port(port)} {n:,}" for port, n in self.samples_per_port.items()
        )
        touches = ", ".join(f"{p} {n}" for p, n in self.touch_samples_per_part.items())
        if self.mode == "kinematic":  # no dynamics: configurations on a virtual port clock
            configs = self.extra.get("configurations", 0)
            return (
                f"kinematic: {configs:,} configurations ({self.sim_time:.1f} s of virtual port "
                f"time, {KINEMATIC_SAMPLE_PERIOD * 1000:g} ms apart); samples per port: "
                f"{per_port}; touch samples: {touches}; wall {self.wall_time:.1f} s "
                f"({configs / max(self.wall_time, 1e-9):,.0f} configs/s) -> {self.out_dir}"
            )
        rtf = self.sim_time / self.wall_time if self.wall_time > 0 else math.inf
        return (
            f"{self.mode}: {self.sim_time:.1f} s simulated; samples per port: {per_port}; "
            f"touch samples: {touches}; {self.moves} moves, {self.blowups} blow-ups; "
            f"wall {self.wall_time:.1f} s (RTF {rtf:.1f}) -> {self.out_dir}"
        )


def _short_port(port: str) -> str:
    """'/icubSim/skin/left_hand_comp' -> 'skin/left_hand', '/icubSim/torso/state:o' -> 'torso'."""
    parts = port.strip("/").split("/")[1:]
    name = "/".join(parts).removesuffix("/state:o").removesuffix("_comp")
    return name


class BabbleSession(RecordingSession):
    """Run (or resume) one recording in `out_dir`."""

    resume_hint = "`devrobot babble --resume {out}`"
    rng_names = _RNG_NAMES

    def __init__(
        self,
        config: SessionConfig,
        out_dir: str | Path,
        *,
        gui: bool = False,
        progress: bool = True,
        _resume: bool = False,
    ) -> None:
        super().__init__(config, out_dir, progress=progress, resume=_resume)
        self.gui = gui
        self.ports = config.ports
        self.rngs = make_rngs(config.seed)
        physics = config.physics
        if config.mode == "kinematic":
            physics = config_replace(physics, contact_breaking_threshold=KINEMATIC_QUERY_THRESHOLD)
        self.scene = SelfTouchScene(
            physics, config.torso, config.skin, config.control_dt, self.rngs["skin_noise"], gui=gui
        )
        self.streams = SensorStreams(
            config.ports, self.scene.backend.physics_dt, self.rngs["ports"]
        )
        if config.mode == "random":
            self.controller = RandomStepBabbler(config.babbling, self.rngs["controller"])
        elif config.mode == "sinusoidal":
            self.controller = SinusoidalBabbler(config.sinusoidal, self.rngs["controller"])
        else:
            self.controller = KinematicSampler(
                self.scene, config.kinematic, config.babbling, self.rngs["controller"]
            )
        self.samples_per_port = {port: 0 for port in self.streams.ports}
        self.touch_samples = {part: 0 for part in SKIN_PARTS}
        self.settled_touch_moves = 0
        self.configurations = 0
        self._last_counted_move = -1
        self._skin_port_part = {skin_port_name(p, config.ports.prefix): p for p in SKIN_PARTS}
        self._wall_pace = 0.0

    # -- construction for resume ----------------------------------------------------------------
    @classmethod
    def resume(
        cls,
        out_dir: str | Path,
        *,
        duration: float | None = None,
        samples: int | None = None,
        gui: bool = False,
        progress: bool = True,
    ) -> BabbleSession:
        """Continue a killed (or finished) session from its last checkpoint, same seed stream.

        `duration` / `samples` extend a finished session."""
        out_dir = Path(out_dir)
        saved, checkpoint = read_run_folder(out_dir)
        config = from_dict(SessionConfig, saved["config"], str(out_dir / CONFIG_FILE))
        _check_resume_target(out_dir, config, checkpoint, duration, samples)
        changes = {}
        if duration is not None:
            changes["duration"] = duration
        if samples is not None:
            changes["samples"] = samples
        if changes:
            config = config_replace(config, **changes)
            atomic_write_json(out_dir / CONFIG_FILE, {**saved, "config": to_dict(config)})
        session = cls(config, out_dir, gui=gui, progress=progress, _resume=True)
        session._load_checkpoint(checkpoint)
        return session

    # -- running --------------------------------------------------------------------------------
    def run(self) -> SessionSummary:
        started = time.perf_counter()
        try:
            if self.config.mode == "kinematic":
                self._run_kinematic()
            else:
                self._run_dynamic()
        finally:
            self.scene.close()
        return self._write_summary(started)

    # -- the dynamic modes: hooks of the shared recording loop ----------------------------------
    def _run_dynamic(self) -> None:
        self._wall_pace = time.perf_counter() - self.scene.time
        self._record(self.config.duration)

    def _finished(self) -> bool:
        return self.scene.time >= self.config.duration - 1e-9

    def _start(self) -> None:
        self.controller.reset(self.scene)

    def _control_step(self, collect) -> None:
        self.controller.update(self.scene)
        self.scene.advance(1, on_step=collect, next_due_step=self.streams.next_due_step)

    def _health(self) -> str:
        cfg = self.config
        return self.scene.check_health(cfg.max_joint_velocity, cfg.limit_tolerance).reason

    def _recover(self, consecutive: int, snapshot: dict) -> dict:
        scene = self.scene
        if consecutive >= RESET_AFTER_BLOWUPS:
            # every new move from this snapshot blows up again (e.g. a joint pressed to the
            # edge of its tolerance): start over from the rest pose
            scene.set_configuration(scene.torso.rest_motors_deg)
            self._drop_snapshot(snapshot)
            snapshot = self._snapshot()
        self.controller.recover(scene)
        return snapshot

    def _ground_truth_row(self) -> tuple:
        scene, controller = self.scene, self.controller
        motors = scene.motor_state()[0]
        chips = scene.chips_touched()
        pairs = scene.touched_part_pairs()
        chip_vector = np.concatenate([chips[p] for p in SKIN_PARTS])
        return (scene.backend.step_count, scene.time, motors, chip_vector, pair_vector(pairs),
                controller.settled, controller.moves)  # fmt: skip

    def _count_sample(self, sample: Sample) -> None:
        part = self._skin_port_part.get(sample.port)
        if part is not None and sample.values.any():
            self.touch_samples[part] += 1

    def _count_row(self, row: tuple) -> None:
        _, _, _, chip_vector, _, settled, move = row
        if settled and move != self._last_counted_move and chip_vector.any():
            self.settled_touch_moves += 1  # a move that ended in touch
            self._last_counted_move = move

    def _pace(self) -> None:
        if self.gui:  # pace the window at real time
            ahead = self.scene.time - (time.perf_counter() - self._wall_pace)
            if ahead > 0:
                time.sleep(ahead)

    def _groundtruth_writer(self, n_chunks: int) -> GroundTruthWriter:
        return GroundTruthWriter(self.out_dir, n_chunks=n_chunks)

    def _run_kinematic(self) -> None:
        """One labelled configuration per sample, written straight to the writers: the seven
        port lines (all stamped tx = rx = its virtual time) and a ground-truth row. A sample
        whose configuration has no contact within the skin's margin reads all zeros without a
        skin readout (`SelfTouchScene.skin_is_quiet`: no noise is drawn then either)."""
        cfg = self.config
        scene = self.scene
        sampler: KinematicSampler = self.controller
        if not self.resumed:
            self._open_dumps()
            sampler.reset()
            self._checkpoint()
        bar = progress_bar(self.progress, cfg.samples, self.configurations, "configs")
        epoch = cfg.ports.epoch_offset
        stamp = cfg.ports.stamp
        streams = self.streams.streams
        writers = [self.dumps[stream.port] for stream in streams]
        sources = [
            (stream.source[5:], None) if stream.source.startswith("skin:")
            else (None, MOTOR_SLICES[stream.source])
            for stream in streams
        ]  # fmt: skip
        quiet_ports = {
            part: np.zeros(scene.skin.layouts[part].positions.shape[0]) for part in SKIN_PARTS
        }
        quiet_chips = np.zeros(sum(scene.skin.n_chips[p] for p in SKIN_PARTS), dtype=bool)
        quiet_pairs = pair_vector(set())
        add_row = self.groundtruth.add
        touch_samples = self.touch_samples
        try:
            while self.configurations < cfg.samples:
                result = sampler.next_sample()
                k = self.configurations
                t = k * KINEMATIC_SAMPLE_PERIOD
                tx = epoch + t
                motors = result.motors_deg
                if scene.skin_is_quiet():
                    ports, chip_vector, pairs = quiet_ports, quiet_chips, quiet_pairs
                else:
                    reading = scene.read_skin()
                    ports = reading.ports
                    chip_vector = np.concatenate([reading.chips_touched[p] for p in SKIN_PARTS])
                    pairs = pair_vector(reading.touched_part_pairs)
                    for part in SKIN_PARTS:
                        if ports[part].any():
                            touch_samples[part] += 1
                    if chip_vector.any():
                        self.settled_touch_moves += 1  # every configuration is its own move
                        self._last_counted_move = k
                for writer, (part, motor_slice) in zip(writers, sources):
                    values = ports[part] if part is not None else motors[motor_slice]
                    if stamp == "tx+rx":
                        writer.write(k, tx, values, rx=tx)
                    else:
                        writer.write(k, tx, values)
                add_row(k, t, motors.copy(), chip_vector, pairs, True, k)
                self.configurations += 1
                if self.configurations % KINEMATIC_FLUSH_EVERY == 0:
                    self._sync_kinematic_counters()
                    self._checkpoint()
                    bar.update_to(self.configurations)
            self._sync_kinematic_counters()
            self._checkpoint()
            bar.update_to(self.configurations)
        finally:
            bar.close()
        self.dumps.close_all(epoch + self.configurations * KINEMATIC_SAMPLE_PERIOD)

    def _sync_kinematic_counters(self) -> None:
        """Streams and per-port counts after the kinematic samples so far (one each)."""
        for stream in self.streams.streams:
            stream.seq = self.configurations
            self.samples_per_port[stream.port] = self.configurations

    # -- checkpoints (resume) -------------------------------------------------------------------
    def _controller_state(self) -> dict:
        return self.controller.state()

    def _load_controller(self, state: dict) -> None:
        self.controller.load_state(state, self.scene)

    def _save_physics(self) -> dict:
        """The physics state for dynamic modes (a .bullet file), reloaded at once."""
        if self.config.mode == "kinematic":
            return {"bullet": None}
        name = self._write_bullet()
        # Continue from the file exactly as a resumed run would.
        self.scene.restore_state_file(self.out_dir / name, self.scene.backend.step_count)
        self.controller.reissue(self.scene)
        return {"bullet": name}

    def _load_physics(self, ck: dict) -> None:
        if ck["bullet"]:
            self.scene.restore_state_file(self.out_dir / ck["bullet"], int(ck["step_count"]))

    def _counters(self) -> dict:
        return {
            "samples_per_port": self.samples_per_port,
            "touch_samples": self.touch_samples,
            "blowups": self.blowups,
            "settled_touch_moves": self.settled_touch_moves,
            "last_counted_move": self._last_counted_move,
            "configurations": self.configurations,
        }

    def _load_counters(self, counters: dict) -> None:
        self.samples_per_port = dict(counters["samples_per_port"])
        self.touch_samples = dict(counters["touch_samples"])
        self.blowups = int(counters["blowups"])
        self.settled_touch_moves = int(counters["settled_touch_moves"])
        self._last_counted_move = int(counters["last_counted_move"])
        self.configurations = int(counters["configurations"])

    def _write_summary(self, started: float) -> SessionSummary:
        mode = self.config.mode
        sim_time = (
            self.configurations * KINEMATIC_SAMPLE_PERIOD
            if mode == "kinematic"
            else self.scene.backend.time
        )
        summary = SessionSummary(
            out_dir=str(self.out_dir),
            mode=mode,
            sim_time=sim_time,
            wall_time=time.perf_counter() - started,
            samples_per_port=dict(self.samples_per_port),
            touch_samples_per_part=dict(self.touch_samples),
            moves=int(self.controller.moves),
            settled_touch_moves=self.settled_touch_moves,
            blowups=self.blowups,
            resumed=self.resumed,
            extra={"configurations": self.configurations} if mode == "kinematic" else {},
        )
        return self._write_summary_file(summary)


def _check_resume_target(
    out_dir: Path, config: SessionConfig, checkpoint: dict, duration: float | None,
    samples: int | None,
) -> None:  # fmt: skip
    """A resume continues a session: a new target below what is already recorded is an error
    naming the recorded amount (simulated seconds, or configurations in kinematic mode)."""
    if config.mode == "kinematic":
        done = int(checkpoint["counters"]["configurations"])
        if samples is not None and samples < done:
            raise ConfigError(
                f"{out_dir}: {done:,} configurations are already recorded (target "
                f"{config.samples:,}); a resume cannot shorten a session to {samples:,}: give "
                f"samples above {done:,}, or none to finish the recorded target"
            )
        return
    done = int(checkpoint["step_count"]) * config.physics.physics_dt
    if duration is not None and duration < done - 1e-9:
        raise ConfigError(
            f"{out_dir}: {done:g} s are already recorded (target {config.duration:g} s); a "
            f"resume cannot shorten a session to {duration:g} s: give a duration above "
            f"{done:g} s, or none to finish the recorded target"
        )
