"""Configs are data: frozen dataclasses, validated in `__post_init__`, loaded from TOML.

A config is exactly constructor arguments. `load_config(path)` reads a TOML file whose tables
mirror the dataclass fields (e.g. `[skin] mode = "icubsim"`); unknown keys and wrong types are
errors that name the file and the key. `to_dict` gives the JSON saved beside every output.
No pybullet here: the offline pipeline reads the same configs.

Units: seconds, metres, newtons, degrees at the motor/port boundary.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import tomllib

from devrobot.icub import ARM_MOTORS, RANDOM_STEP_SIZES, THESIS_BABBLING_RANGES, TORSO_MOTORS


class ConfigError(ValueError):
    """A config file or value is invalid; the message names the file and the key."""


# --- simulation ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class PhysicsConfig:
    """Physics settings. `physics_dt` in seconds (240 Hz default); gravity in m/s^2 along -z."""

    physics_dt: float = 1.0 / 240.0
    solver_iterations: int = 20
    gravity: float = 9.81
    contact_breaking_threshold: float = 0.002  # metres: contacts reported within this distance

    def __post_init__(self) -> None:
        if not (0.0 < self.physics_dt <= 1.0 / 240.0 + 1e-12):
            raise ConfigError(f"physics.physics_dt must be in (0, 1/240] s, got {self.physics_dt}")
        if self.solver_iterations < 1:
            raise ConfigError(
                f"physics.solver_iterations must be >= 1, got {self.solver_iterations}"
            )


DEFAULT_REST_POSE: tuple[tuple[str, float], ...] = (
    ("hand_finger", 49.0),
    ("thumb_oppose", 20.0),
    ("thumb_proximal", 10.0),
    ("thumb_distal", 20.0),
    ("index_proximal", 10.0),
    ("index_distal", 20.0),
    ("middle_proximal", 10.0),
    ("middle_distal", 20.0),
    ("pinky", 30.0),
)


@dataclass(frozen=True)
class TorsoConfig:
    """Which motors are articulated in the physics, and the pose of the others.

    `hand_joints`: "all" (all 9 hand motors drive their finger links), "spread" (only
    hand_finger, the fingers' adduction, is articulated; flexion and opposition are frozen at
    `rest_pose`) or "none" (default: the whole hand is rigid at `rest_pose`). With articulated
    fingers, hands pressed together by the arms can push the light finger links past their
    joint limits (PyBullet's limits are soft under large contact forces), which the session
    counts as blow-ups; the rigid hand never does. `torso_locked`: freeze the 3 torso joints.
    Frozen joints become fixed joints merged into their parent link, which makes the physics
    several times faster (the babbling of seed 001 moves neither the torso nor the finger
    flexion); their motors still appear on the ports, reading the frozen angle, and commands to
    them are ignored. `rest_pose`: (motor, degrees) pairs; unnamed motors rest at 0 (clipped).
    """

    hand_joints: str = "none"
    torso_locked: bool = True
    rest_pose: tuple[tuple[str, float], ...] = DEFAULT_REST_POSE

    def __post_init__(self) -> None:
        if self.hand_joints not in ("all", "spread", "none"):
            raise ConfigError(
                f"torso.hand_joints must be 'all', 'spread' or 'none', got {self.hand_joints!r}"
            )
        unknown = [m for m, _ in self.rest_pose if m not in ARM_MOTORS + TORSO_MOTORS]
        if unknown:
            raise ConfigError(f"torso.rest_pose names unknown motors {unknown}")


@dataclass(frozen=True)
class SkinConfig:
    """Skin sensor model (see `devrobot.sim.skin`). Metres, newtons, port units 0..255."""

    mode: str = "pressure"
    spread_sigma: float = 0.006
    saturation_force: float = 1.0
    stiffness: float = 500.0  # N/m, compliance used when there is no solver force
    thickness: float = 0.002  # m: the skin's depth (contacts this deep are within the margin)
    noise_std: float = 1.0
    touch_threshold: float = 1.0
    cos_max_angle: float = 0.0  # taxels facing more than 90 degrees away feel nothing
    positions_dir: str = ""  # skinGui positions/*.txt to load ('' = the built-in layout)
    contact_margin: float = 0.0005  # m: surfaces this close (or closer) touch

    def __post_init__(self) -> None:
        if self.mode not in ("pressure", "icubsim"):
            raise ConfigError(f"skin.mode must be 'pressure' or 'icubsim', got {self.mode!r}")
        for name in ("spread_sigma", "saturation_force", "stiffness", "thickness"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"skin.{name} must be > 0, got {getattr(self, name)}")
        if self.noise_std < 0:
            raise ConfigError(f"skin.noise_std must be >= 0, got {self.noise_std}")
        if self.contact_margin < 0:
            raise ConfigError(f"skin.contact_margin must be >= 0, got {self.contact_margin}")


@dataclass(frozen=True)
class StreamTiming:
    """One sensor stream: period drawn uniformly in [period_min, period_max] s per sample,
    transport latency latency_mean +- latency_jitter s (uniform), never reordering a stream."""

    period_min: float
    period_max: float
    latency_mean: float = 0.002
    latency_jitter: float = 0.001

    def __post_init__(self) -> None:
        if not (0.0 < self.period_min <= self.period_max):
            raise ConfigError(
                f"stream periods need 0 < period_min <= period_max, got "
                f"{self.period_min}, {self.period_max}"
            )
        if (
            self.latency_mean < 0
            or self.latency_jitter < 0
            or self.latency_jitter > self.latency_mean
        ):
            raise ConfigError(
                f"stream latency needs 0 <= latency_jitter <= latency_mean, got "
                f"{self.latency_mean} +- {self.latency_jitter}"
            )


@dataclass(frozen=True)
class PortsConfig:
    """The YARP ports a session publishes and how their dumps are stamped."""

    joints: StreamTiming = StreamTiming(0.010, 0.030)
    skin: StreamTiming = StreamTiming(0.030, 0.070)
    epoch_offset: float = 1_700_000_000.0  # added to sim time so stamps look like UNIX time
    prefix: str = "/icubSim"
    stamp: str = "tx"  # data.log stamps: "tx", "rx" or "tx+rx" (yarpdatadumper --txTime --rxTime)
    # data.log numbers: "repr" (shortest round trip), "g15" (%.15g), "yarp2" (%f, zeros
    # stripped) or "yarp3" (%.21g as YARP >= 3.3.3 writes); see dump_writer.format_floats
    float_style: str = "repr"

    def __post_init__(self) -> None:
        _check_dump_stamps(self.stamp, self.float_style)
        if not self.prefix.startswith("/"):
            raise ConfigError(f"ports.prefix must start with '/', got {self.prefix!r}")


def _check_dump_stamps(stamp: str, float_style: str) -> None:
    """The data.log stamp mode and float style of a ports config (ConfigError otherwise)."""
    if stamp not in ("tx", "rx", "tx+rx"):
        raise ConfigError(f"ports.stamp must be 'tx', 'rx' or 'tx+rx', got {stamp!r}")
    if float_style not in ("repr", "g15", "yarp2", "yarp3"):
        raise ConfigError(
            f"ports.float_style must be repr, g15, yarp2 or yarp3, got {float_style!r}"
        )


@dataclass(frozen=True)
class HandPortsConfig:
    """The three ports of a hand in the grasp scene (names from its `HandModel.ports()`) and
    how their dumps are stamped. Seed 004 gives no sensor rates for its hand: every stream
    defaults to the self-touch joints' 10-30 ms (several samples per 0.08 s learning cycle).
    `epoch_offset`, `stamp`, `float_style` as in `PortsConfig`."""

    bend: StreamTiming = StreamTiming(0.010, 0.030)
    pressure: StreamTiming = StreamTiming(0.010, 0.030)
    motors: StreamTiming = StreamTiming(0.010, 0.030)
    epoch_offset: float = 1_700_000_000.0
    stamp: str = "tx"
    float_style: str = "repr"

    def __post_init__(self) -> None:
        _check_dump_stamps(self.stamp, self.float_style)


# --- babbling -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class RandomStepConfig:
    """Seed 001 §3.5 random-step babbling.

    `ranges`: babbled motor -> (min, max) degrees (Table 3.2 mapped onto motors, see
    `devrobot.icub.THESIS_BABBLING_RANGES`); `hold_pose`: (motor, degrees) for the arm motors
    that are not babbled (chosen so that the babbling really produces self-touch);
    `arms`: "alternate" (one arm babbles while the other holds still, switching every
    `switch_every` moves), "left", "right" or "both". The held arm's pose is redrawn from the
    ranges every `restart_every` moves (the start pose changes during the session).
    """

    step_sizes: tuple[int, ...] = RANDOM_STEP_SIZES
    ranges: tuple[tuple[str, float, float], ...] = tuple(
        (m, lo, hi) for m, (lo, hi) in THESIS_BABBLING_RANGES.items()
    )
    hold_pose: tuple[tuple[str, float], ...] = (("shoulder_yaw", 45.0),)
    arms: str = "alternate"
    switch_every: int = 20
    restart_every: int = 40
    settle_velocity: float = 2.0  # deg/s: joints count as settled below this speed
    settle_hold: float = 0.05  # s the joints must stay below settle_velocity
    settle_timeout: float = 2.0  # s: give up waiting (a blocked arm) and count the sample anyway
    dwell: float = 0.2  # s spent at the settled pose (skin samples there count)

    def __post_init__(self) -> None:
        if not self.step_sizes or any(k <= 0 for k in self.step_sizes):
            raise ConfigError(f"babbling.step_sizes must be positive, got {self.step_sizes}")
        for m, lo, hi in self.ranges:
            if m not in ARM_MOTORS:
                raise ConfigError(f"babbling.ranges: unknown motor {m!r}; expected {ARM_MOTORS}")
            if lo > hi:
                raise ConfigError(f"babbling.ranges[{m}]: min {lo} > max {hi}")
        if self.arms not in ("alternate", "left", "right", "both"):
            raise ConfigError(f"babbling.arms must be alternate/left/right/both, got {self.arms!r}")
        if self.switch_every < 1 or self.restart_every < 1:
            raise ConfigError("babbling.switch_every and restart_every must be >= 1")


@dataclass(frozen=True)
class SinusoidalConfig:
    """icub-hri `babbling` module: ref = start + A sin(2 pi f t), v = 10 (ref - enc), |v| <= 20.

    Defaults are the module's code defaults (A = 5 deg, f = 0.2 Hz, 20 s per babble); its
    config file uses A = 20, f = 0.1, 10 s. `part`: "arm" (joints 0-6) or "hand" (7-15);
    `start_pose`: 16 degrees; the start pose is jittered by +-`start_jitter` deg on arm joints
    for each new babble (the thesis varied it to widen coverage).
    """

    amplitude: float = 5.0
    frequency: float = 0.2
    babble_duration: float = 20.0
    part: str = "arm"
    arm: str = "left"
    gain: float = 10.0
    max_velocity: float = 20.0
    start_pose: tuple[float, ...] = (-55, 35, 0, 50, -45, 0, 0, 0, 10, 0, 0, 0, 0, 0, 0, 0)
    start_jitter: float = 0.0
    move_to_start_time: float = 2.0

    def __post_init__(self) -> None:
        if self.part not in ("arm", "hand"):
            raise ConfigError(f"sinusoidal.part must be 'arm' or 'hand', got {self.part!r}")
        if self.arm not in ("left", "right"):
            raise ConfigError(f"sinusoidal.arm must be 'left' or 'right', got {self.arm!r}")
        if len(self.start_pose) != 16:
            raise ConfigError(f"sinusoidal.start_pose needs 16 values, got {len(self.start_pose)}")
        if self.frequency <= 0 or self.babble_duration <= 0 or self.max_velocity <= 0:
            raise ConfigError("sinusoidal frequency, babble_duration, max_velocity must be > 0")


@dataclass(frozen=True)
class KinematicConfig:
    """Kinematic sampling: no dynamics; each move is swept from the last configuration toward the
    new target and stops at first contact (see `devrobot.control.kinematic`)."""

    max_depth: float = 0.003  # m: deepest interpenetration ever recorded (skin compliance)
    sweep_step: float = 0.014  # m: largest approach of two points between sweep checks
    bisection_tolerance: float = 0.0005  # m: stop refining once depth is within this
    max_bisections: int = 12

    def __post_init__(self) -> None:
        if not (0 < self.bisection_tolerance < self.max_depth):
            raise ConfigError("kinematic: need 0 < bisection_tolerance < max_depth")
        if self.sweep_step <= 0 or self.max_bisections < 1:
            raise ConfigError("kinematic: sweep_step must be > 0 and max_bisections >= 1")


@dataclass(frozen=True)
class SessionConfig:
    """A whole babbling session: scene, ports, controller, length, seed."""

    mode: str = "random"  # "random", "sinusoidal" or "kinematic"
    seed: int = 0
    duration: float = 600.0  # simulated seconds (random, sinusoidal)
    samples: int = 10_000  # configurations (kinematic)
    control_dt: float = 0.0125  # s (80 Hz); a whole multiple of physics_dt
    flush_interval: float = 5.0  # simulated seconds between flushes + checkpoints
    snapshot_interval: float = 1.0  # s between in-memory good states (blow-up recovery)
    max_joint_velocity: float = 2000.0  # deg/s above which the physics has blown up
    limit_tolerance: float = 10.0  # deg a joint may be outside its limits before it is a blow-up
    physics: PhysicsConfig = PhysicsConfig()
    torso: TorsoConfig = TorsoConfig()
    skin: SkinConfig = SkinConfig()
    ports: PortsConfig = PortsConfig()
    babbling: RandomStepConfig = RandomStepConfig()
    sinusoidal: SinusoidalConfig = SinusoidalConfig()
    kinematic: KinematicConfig = KinematicConfig()

    def __post_init__(self) -> None:
        if self.mode not in ("random", "sinusoidal", "kinematic"):
            raise ConfigError(f"mode must be random, sinusoidal or kinematic, got {self.mode!r}")
        if self.duration <= 0 or self.samples <= 0:
            raise ConfigError("duration and samples must be > 0")
        _check_control_dt(self.control_dt, self.physics.physics_dt)
        if self.flush_interval <= 0 or self.snapshot_interval <= 0:
            raise ConfigError("flush_interval and snapshot_interval must be > 0")


def _check_control_dt(control_dt: float, physics_dt: float) -> None:
    """A control step is a whole number (>= 1) of physics steps (SPEC 2.3), else ConfigError."""
    ratio = control_dt / physics_dt
    if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-6:
        raise ConfigError(
            f"control_dt ({control_dt} s) must be a whole multiple of physics_dt "
            f"({physics_dt} s); got {ratio:.6f} steps"
        )


GRASP_PHYSICS = PhysicsConfig(physics_dt=1.0 / 300.0, solver_iterations=30)
"""Physics of the grasp scene: 300 Hz (a 0.08 s learning cycle is 24 steps), 30 solver
iterations for the light finger links."""


@dataclass(frozen=True)
class Morphology:
    """Changes to the hand's body (defaults: the intact hand): `disabled_pads` read nothing
    (broken sensors), `weak_servo` keeps `weak_factor` of its stall torque, `friction` is the
    lateral friction of every link (a covering material)."""

    disabled_pads: tuple[str, ...] = ()
    weak_servo: str = ""
    weak_factor: float = 0.5
    friction: float = 0.8

    def __post_init__(self) -> None:
        if self.friction < 0 or not 0 < self.weak_factor <= 1:
            raise ConfigError("morphology needs friction >= 0 and 0 < weak_factor <= 1")


@dataclass(frozen=True)
class GraspSessionConfig:
    """A recording on the grasp scene (`devrobot.grasp_session.GraspSession`): the hand, its
    covering, the physics and ports, the seed, the control step and the bookkeeping intervals.
    What is grasped when is the driver's business (the controller that runs the session).

    `control_dt`: one control step / learning cycle, s (seed 004: about 0.08 s), a whole
    multiple of `physics.physics_dt`; `max_duration`: simulated seconds after which the session
    stops even if the driver is not done; `flush_interval`: simulated seconds between flushes +
    checkpoints; `snapshot_interval`: s between in-memory good states (blow-up recovery);
    `morphology`: changes to the hand (dead pads, a weak motor, the covering's friction)."""

    hand: str = "tendon13"
    seed: int = 0
    control_dt: float = 0.08
    max_duration: float = 600.0
    flush_interval: float = 5.0
    snapshot_interval: float = 1.0
    morphology: Morphology = Morphology()
    physics: PhysicsConfig = GRASP_PHYSICS
    ports: HandPortsConfig = HandPortsConfig()

    def __post_init__(self) -> None:
        if not self.hand:
            raise ConfigError("hand must name a hand (e.g. 'tendon13')")
        if self.max_duration <= 0:
            raise ConfigError(f"max_duration must be > 0 s, got {self.max_duration}")
        _check_control_dt(self.control_dt, self.physics.physics_dt)
        if self.flush_interval <= 0 or self.snapshot_interval <= 0:
            raise ConfigError("flush_interval and snapshot_interval must be > 0")


# --- self-touch learning (issue 4; seed 001 chapters 4-6) --------------------------------------
@dataclass(frozen=True)
class SOMSettings:
    """The four proprioceptive SOMs (SPEC 6.1): a "forearm" map takes one arm's normalized
    joints 0-4, a "hand" map its joints 5-15. Grids are (rows, cols); thesis: 8x8 hands, 9x12
    forearms, 500 epochs, alpha 0.5 -> 0.01 (exponential decay per epoch). `train_rows`:
    "touch" (the training rows with a touch: what the BAL associators see) or "all"."""

    hand_grid: tuple[int, int] = (8, 8)
    forearm_grid: tuple[int, int] = (9, 12)
    topology: str = "rectangular"
    epochs: int = 500
    alpha_start: float = 0.5
    alpha_end: float = 0.01
    sigma_end: float = 0.5
    algorithm: str = "online"
    train_rows: str = "touch"

    def __post_init__(self) -> None:
        if min(self.hand_grid + self.forearm_grid) < 1 or self.epochs < 1:
            raise ConfigError("som: grids need >= 1 unit per side and epochs >= 1")
        if self.train_rows not in ("touch", "all"):
            raise ConfigError(f"som.train_rows must be 'touch' or 'all', got {self.train_rows!r}")
        if self.algorithm not in ("online", "batch"):
            raise ConfigError(f"som.algorithm must be 'online' or 'batch', got {self.algorithm!r}")


@dataclass(frozen=True)
class MRFSOMSettings:
    """The two touch MRF-SOMs (SPEC 6.2), one per skin kind, shared by the left and right
    part (their chips are numbered alike). Trained on synthetic touches: every connected chip
    patch of the listed sizes (`devrobot.data.synthetic_touch`). Thesis: forearm 12x9 with 4
    quadrant masks, hand 7x7 with fingers / palm masks."""

    forearm_grid: tuple[int, int] = (12, 9)
    hand_grid: tuple[int, int] = (7, 7)
    forearm_sizes: tuple[int, ...] = (1, 2, 3, 4, 5)
    hand_sizes: tuple[int, ...] = (1, 2, 3, 4)
    overlap: int = 1
    epochs: int = 30
    alpha_start: float = 0.5
    alpha_end: float = 0.01

    def __post_init__(self) -> None:
        if min(self.forearm_grid + self.hand_grid) < 1 or self.epochs < 1:
            raise ConfigError("mrfsom: grids need >= 1 unit per side and epochs >= 1")
        if not self.forearm_sizes or not self.hand_sizes:
            raise ConfigError("mrfsom: forearm_sizes and hand_sizes must not be empty")
        if min(self.forearm_sizes + self.hand_sizes) < 1:
            raise ConfigError("mrfsom: patch sizes must be >= 1")


@dataclass(frozen=True)
class BALSettings:
    """The four BAL associators (SPEC 6.3), one per touched skin part.

    Thesis: 300-350 hidden units, 800 epochs, threshold 0.4, enhancement (0.15, 0.65, 0.35),
    early stop once the test accuracy is >= 0.8 after half the epochs. Our defaults were chosen
    on the VALIDATION split of a 10,000-pose kinematic recording of seed 11 (not one of the
    experiment's seeds; `devrobot babble --mode kinematic --hand-joints spread --samples 10000
    --seed 11`, then `dataset build`; left hand / left forearm associators, thesis encoding,
    validation accuracy on the rows touching the part): restore the best validation epoch
    (`restore_best`; last epoch: 7.8 % / 25.6 %, best: 13.8 % / 27.2 % -- online BAL with a
    constant rate oscillates from epoch to epoch), 700 hidden units (21.2 % / 18.9 %; the hand
    sets hold three times as many rows as the forearm sets, so 700 is better on the rows in
    all), learning rate 0.02 (0.05: 10.7 % / 22.2 %), threshold 0.4 (0.3 was no better in a
    first scan), 60 epochs (the best epoch was 16-60 in every run), weight scale 1.0 (0.1 leaves
    the hidden layer nothing to learn), no enhancement. `encoding`: "thesis" (the touch vector
    of every part, trained on the rows touching the associator's part) or "part" (its own
    part's code or zeros, on every touch row). `readout`: "threshold" (thesis: every unit above
    `threshold` is 1) or "winner" (per block the strongest unit if above `threshold`; the
    associator's own part, which its training rows always touch, is its strongest unit).
    Early stopping and `restore_best` watch the validation split, never the test split."""

    hidden: int = 700
    epochs: int = 60
    learning_rate: float = 0.02
    learning_rate_backward: float | None = None
    learning_rate_decay: float = 1.0
    weight_scale: float = 1.0
    threshold: float = 0.4
    enhancement: tuple[float, float, float] | None = None
    early_stopping: bool = False
    early_stopping_target: float = 0.8
    restore_best: bool = True
    unique_pairs: bool = False
    readout: str = "winner"
    encoding: str = "thesis"

    def __post_init__(self) -> None:
        if self.hidden < 1 or self.epochs < 1:
            raise ConfigError("bal: hidden and epochs must be >= 1")
        if self.readout not in ("threshold", "winner"):
            raise ConfigError(f"bal.readout must be 'threshold' or 'winner', got {self.readout!r}")
        if self.encoding not in ("thesis", "part"):
            raise ConfigError(f"bal.encoding must be 'thesis' or 'part', got {self.encoding!r}")


@dataclass(frozen=True)
class FilterSettings:
    """The touch filter MLP (SPEC 6.4): 32 -> hidden -> 1, Adam; thesis 250 epochs."""

    hidden: tuple[int, ...] = (64, 70)
    epochs: int = 250
    batch_size: int = 256
    learning_rate: float = 1e-3

    def __post_init__(self) -> None:
        if not self.hidden or min(self.hidden) < 1 or self.epochs < 1 or self.batch_size < 1:
            raise ConfigError("filter: hidden widths, epochs and batch_size must be >= 1")


SELFTOUCH_SESSION = SessionConfig(
    mode="kinematic", samples=10_000, torso=TorsoConfig(hand_joints="spread")
)
"""The self-touch experiment's babbling: 10,000 settled poses per seed (kinematic random-step
moves that stop at first contact, one labelled pose per move, as the thesis' ~10,000 samples),
with the finger spread (hand_finger, Table 3.2's [40, 58] deg) articulated and babbled."""


@dataclass(frozen=True)
class SelfTouchConfig:
    """A self-touch experiment (`devrobot experiment run`), and the single source of the
    self-touch defaults (the demo and every `devrobot train` stage use these).

    For every seed: babble with `session` (its seed replaced by the experiment seed), build the
    dataset (one settled pose per move, split by move into train / val / test), train every
    model on "train", score "val" and "test". `check_duration` > 0 also records that many
    simulated seconds of *dynamic* random-step babbling per seed and scores the models on its
    settled poses: a check of the kinematic labels against the full physics. `samples`, if
    > 0, caps the dataset rows used per seed (the first rows in time order). `workers`: seeds
    run in parallel processes (results do not depend on it)."""

    name: str = "selftouch"
    seeds: tuple[int, ...] = (1, 2, 3, 4, 5)
    session: SessionConfig = SELFTOUCH_SESSION
    check_duration: float = 60.0
    samples: int = 0
    workers: int = 2
    som: SOMSettings = SOMSettings()
    mrfsom: MRFSOMSettings = MRFSOMSettings()
    bal: BALSettings = BALSettings()
    filter: FilterSettings = FilterSettings()

    def __post_init__(self) -> None:
        if not self.seeds or len(set(self.seeds)) != len(self.seeds):
            raise ConfigError("seeds must be a non-empty list of distinct integers")
        if self.check_duration < 0 or self.samples < 0:
            raise ConfigError("check_duration and samples must be >= 0")
        if self.workers < 1:
            raise ConfigError(f"workers must be >= 1, got {self.workers}")


GENE_SETS = ("parameters", "structure", "all")


# --- grasp learning (seed 004) ------------------------------------------------------------------
@dataclass(frozen=True)
class GraspSchedule:
    """When things happen in a learning run, in learning cycles (0.08 s each)."""

    cycles: int = 300
    place_cycle: int = 5
    tilt_cycle: int = 110  # the holding test starts here (0: no test)
    tilt_cycles: int = 10
    hold_cycles: int = 25  # 2 s at 0.08 s per cycle
    remove_cycle: int = 160  # the object is taken away (>= cycles: never)
    tilt_deg: float = 30.0
    hold_tolerance: float = 0.02  # m: the object may move this much during the test
    min_fingers: int = 3  # fingers (thumb included) on the object at the end: an enclosing grasp
    snapshot_cycles: tuple[int, ...] = (0, 40, 80, 120, 159, 200, 299)  # weights kept (Fig. 10)

    def __post_init__(self) -> None:
        if not 0 <= self.place_cycle < self.cycles:
            raise ConfigError(f"place_cycle {self.place_cycle} must lie in [0, {self.cycles})")
        if self.tilt_cycle:
            end = self.tilt_end
            if not (
                self.place_cycle < self.tilt_cycle and end <= min(self.remove_cycle, self.cycles)
            ):
                raise ConfigError(
                    f"the holding test (cycles {self.tilt_cycle}-{end}, levelling included) "
                    f"must fit between placing ({self.place_cycle}) and removal "
                    f"({self.remove_cycle}) within {self.cycles} cycles"
                )

    @property
    def hold_end(self) -> int:
        return self.tilt_cycle + self.tilt_cycles + self.hold_cycles

    @property
    def tilt_end(self) -> int:
        """First cycle after the palm is level again."""
        return self.hold_end + self.tilt_cycles

    def tilt_at(self, cycle: int) -> float:
        """Palm tilt (deg) commanded during `cycle`."""
        if not self.tilt_cycle or cycle < self.tilt_cycle or cycle >= self.tilt_end:
            return 0.0
        if cycle < self.tilt_cycle + self.tilt_cycles:
            return self.tilt_deg * (cycle - self.tilt_cycle + 1) / self.tilt_cycles
        if cycle < self.hold_end:
            return self.tilt_deg
        return self.tilt_deg * (self.tilt_end - cycle - 1) / self.tilt_cycles


@dataclass(frozen=True)
class ActuationSettings:
    """How motor activities move the servos (the paper gives no step size; choices here).

    `servo_step_deg`: change of a finger's flexor target per learning cycle for a net contract /
    extend command. 48 deg is 20 % of the flexors' 0-240 deg travel. The servo follows its
    target at 300 deg/s (devrobot.sim.hands.tendon13.SERVO: 24 deg per 0.08 s cycle), so a step
    completes over two cycles and consecutive steps pile up in the target. An unbiased random
    walk of such steps takes a finger from open to the object (~100-150 deg of flexor) within a
    few cycles and mixes over the whole travel in a few tens of cycles, so exploration finds
    the object long before the holding test; with 12 deg steps (20 positions) it needed hundreds
    of cycles and the fingers rarely reached it. Measured with learning on (tuning objects only):
    sphere-60 + sphere-50 x seeds 1-30 held 85 % (36 deg), 92 % (48 deg), 90 % (60 deg), the
    5 objects x seeds 1-10 94 % (12 deg, seeds 1-4: 25 %); larger steps skip the window in which
    a small sphere's pads press without the finger curling past it. A faster servo does not
    help: at 600 deg/s the fingers strike hard enough to flick the light sphere-60 (34 g) off
    the palm in 6 of 30 seeds (300 deg/s: none), 70 % held.
    `extensor_ratio`: the extensor pays out this share of the flexor's step (its cable path
    shortens as the finger closes), so the antagonist stays nearly taut without fighting.
    `limit_windup` (5 objects x seeds 1-10): held 92 % with learning, 14 % without (off, the
    default: 94 % and 26 %); a stalled finger then opens at its first extend command, so the
    random walk alone encloses the object less often.
    """

    servo_step_deg: float = 48.0
    extensor_ratio: float = 0.45
    limit_windup: bool = False  # flexor targets at most one step ahead of the servo angle


@dataclass(frozen=True)
class EvolutionSettings:
    """CMA-ES settings: `population` offspring per generation, `generations` in all."""

    generations: int = 30
    population: int = 24
    sigma0: float = 0.15  # initial step size in the unit cube of genes
    diagonal: bool = True  # separable CMA-ES: a few hundred genes, a few hundred evaluations
    seed: int = 1
    # which genes evolve (the others keep the hand-designed values): "parameters" = the scalar
    # genes (alpha, theta1, theta2, learning rate, ...) and the ligands; "structure" adds the
    # field sizes; "all" adds every receptor (508 genes: many more evaluations needed)
    genes: str = "parameters"

    def __post_init__(self) -> None:
        if self.generations < 1 or self.population < 2:
            raise ConfigError("evolution needs generations >= 1 and population >= 2")
        if not 0 < self.sigma0 <= 1:
            raise ConfigError(f"sigma0 must be in (0, 1], got {self.sigma0}")
        if self.genes not in GENE_SETS:
            raise ConfigError(f"genes must be one of {GENE_SETS}, got {self.genes!r}")


@dataclass(frozen=True)
class RobustnessSettings:
    """The paper's future work: morphology changes the learning must cope with. Each change
    is scored on the experiment's objects and seeds, learning from scratch on the changed hand,
    beside the intact hand."""

    disabled_pads: tuple[str, ...] = ("index_tip", "middle_tip")  # 2 pressure sensors dead
    weak_servo: str = "index_flexor"
    weak_factor: float = 0.4  # share of its stall torque left to the weakened motor
    friction: float = 1.5  # a rubber-like covering of the links (intact: 0.8)


@dataclass(frozen=True)
class GraspExperimentConfig:
    """The grasp-learning experiment of seed 004 (`devrobot experiment run
    experiments/grasp_ligand.toml`): learning runs of the hand-designed network with and
    without learning on `objects` x `seeds`, an evolution of the network specification whose
    fitness sees only `fitness_objects` x `fitness_seeds` (shorter `fitness_schedule`), the
    evolved specification scored on the same objects and seeds as the hand-designed one and
    on `heldout_objects` x `heldout_seeds` that its fitness never saw, and the morphology
    changes of `robustness`. `workers`: trials run in parallel processes (results do not
    depend on it)."""

    kind: str = "grasp_ligand"
    name: str = "grasp_ligand"
    hand: str = "tendon13"
    objects: tuple[str, ...] = (
        "sphere-60",
        "cylinder-50",
        "box-40x60x40",
        "sphere-50",
        "cylinder-40",
    )
    seeds: tuple[int, ...] = (1, 2, 3, 4, 5, 6, 7, 8, 9, 10)
    fitness_objects: tuple[str, ...] = ("sphere-60", "cylinder-50", "box-40x60x40")
    fitness_seeds: tuple[int, ...] = (101,)
    heldout_objects: tuple[str, ...] = (
        "cylinder-60",
        "box-50x70x50",
        "sphere-60-rubber",
        "box-45x45x45",
    )
    heldout_seeds: tuple[int, ...] = (201, 202, 203, 204, 205, 206, 207, 208, 209, 210)
    schedule: GraspSchedule = GraspSchedule()
    fitness_schedule: GraspSchedule = GraspSchedule(
        cycles=150, tilt_cycle=100, remove_cycle=150, snapshot_cycles=()
    )
    actuation: ActuationSettings = ActuationSettings()
    evolution: EvolutionSettings = EvolutionSettings()
    robustness: RobustnessSettings = RobustnessSettings()
    workers: int = 2

    def __post_init__(self) -> None:
        if self.kind != "grasp_ligand":
            raise ConfigError(f"kind must be 'grasp_ligand', got {self.kind!r}")
        for name in ("objects", "seeds", "fitness_objects", "fitness_seeds", "heldout_objects",
                     "heldout_seeds"):  # fmt: skip
            values = getattr(self, name)
            if not values or len(set(values)) != len(values):
                raise ConfigError(f"{name} must be a non-empty list of distinct values")
        seen = set(self.fitness_objects) & set(self.heldout_objects)
        if seen:
            raise ConfigError(f"heldout_objects must be unseen by the fitness: {sorted(seen)}")
        seen = set(self.fitness_seeds) & (set(self.heldout_seeds) | set(self.seeds))
        if seen:
            raise ConfigError(f"fitness_seeds must differ from the scoring seeds: {sorted(seen)}")
        if self.workers < 1:
            raise ConfigError(f"workers must be >= 1, got {self.workers}")


# --- haptic recognition: the T-MPSOM chain (issue 12, Hands part 3, the model side) ---------------
HAPTIC_OBJECTS: tuple[str, ...] = (
    "boccia", "boule", "cylinder", "metal-cylinder", "block-1", "block-2",
)  # fmt: skip
"""The six objects of seed 000 Table 1."""


@dataclass(frozen=True)
class TMPSOMChainSettings:
    """The haptic model of seed 000 (devrobot.models.haptic_chain): three T-MPSOMs in a chain
    (wrist + lift -> + hand configuration -> + tactile), the STM, a 15 x 15 SOM.

    Map shapes (rows, cols): rows spread over input a, cols over input b, chosen so that
    (size of a) / rows ~ (size of b) / cols (the paper's observation): map1 5 x 5 over the
    wrist (5 units) and lift (5 units) codes; map2 10 x 9 over map1's 25 outputs and the hand
    code (6 joints x 4 units = 24): 2.5 vs 2.7; map3 46 x 23 = 1058 over map2's 90 outputs and
    the 45 pressures: 1.96 vs 1.96. Population code of a real value v in [lo, hi] (ranges
    from the training grasps): `units` Gaussian tuning curves, centres evenly spaced over
    [lo, hi], sigma = their spacing, v clipped to the range. `arbor_sigma` and the
    neighbourhood in neuron spacings (`neighbourhood_start` 0: max(rows, cols) / 4);
    `iterations` training grasps (the paper's 5000); the SOM: `som_samples` online updates
    (1000) drawn from the training explorations' STM outputs, over `som_epochs` epochs of
    the SOM's own schedule; `stm_normalize`: the STM sum scaled to unit length first.
    What a map passes on (issue 12; devrobot.models.haptic_chain module doc): `pool_axis`
    "a" flattens a map's output with its rows (the axis over its input a) as the fast
    index, so the next arbor pools those and keeps the newly added input's axis ("b":
    row-major, the first order, which smeared the finger-joint code); `softmax` names the
    variant(s) whose output is passed on as the softmax of its z-scores over the map at
    temperature `softmax_tau` (the paper's suggestion for the additive variant).
    """

    variant: str = "multiplicative"
    map1: tuple[int, int] = (5, 5)
    map2: tuple[int, int] = (10, 9)
    map3: tuple[int, int] = (46, 23)
    wrist_units: int = 5
    lift_units: int = 5
    joint_units: int = 4
    arbor_sigma: float = 0.5
    pool_axis: str = "a"
    softmax: str = "additive"
    softmax_tau: float = 0.5
    alpha_start: float = 0.3
    alpha_end: float = 0.01
    neighbourhood_start: float = 0.0
    neighbourhood_end: float = 0.5
    iterations: int = 5000
    stm_normalize: bool = True
    som_grid: tuple[int, int] = (15, 15)
    som_samples: int = 1000
    som_epochs: int = 10
    som_alpha_start: float = 0.5
    som_alpha_end: float = 0.01
    som_sigma_start: float = 7.5
    som_sigma_end: float = 0.5

    def __post_init__(self) -> None:
        if self.variant not in ("multiplicative", "additive"):
            raise ConfigError(
                f"variant must be 'multiplicative' or 'additive', got {self.variant!r}"
            )
        for name in ("map1", "map2", "map3", "som_grid"):
            if any(side < 1 for side in getattr(self, name)):
                raise ConfigError(f"{name} sides must be >= 1, got {getattr(self, name)}")
        for name in ("wrist_units", "lift_units", "joint_units", "iterations", "som_samples",
                     "som_epochs"):  # fmt: skip
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.som_samples < self.som_epochs:
            raise ConfigError("som_samples must be >= som_epochs (samples per epoch >= 1)")
        if not 0 < self.alpha_end <= self.alpha_start <= 1:
            raise ConfigError("need 0 < alpha_end <= alpha_start <= 1")
        for name in ("arbor_sigma", "neighbourhood_end", "som_alpha_start", "som_alpha_end",
                     "som_sigma_start", "som_sigma_end"):  # fmt: skip
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.neighbourhood_start < 0:
            raise ConfigError("neighbourhood_start must be >= 0 (0: max(rows, cols) / 4)")
        if self.pool_axis not in ("a", "b"):
            raise ConfigError(f"pool_axis must be 'a' or 'b', got {self.pool_axis!r}")
        if self.softmax not in ("none", "additive", "multiplicative", "both"):
            raise ConfigError(
                f"softmax must be 'none', 'additive', 'multiplicative' or 'both', got "
                f"{self.softmax!r}"
            )
        if not self.softmax_tau > 0:
            raise ConfigError(f"softmax_tau must be > 0, got {self.softmax_tau!r}")


@dataclass(frozen=True)
class HapticExperimentConfig:
    """The haptic-recognition experiment of seed 000 (`devrobot experiment run
    experiments/haptic_tmpsom.toml`): `explorations` explorations of each of `objects`
    recorded with `record_seed` (the paper's 30: training set and the paper's test set), and
    `heldout_explorations` more of each with `heldout_seed` (other poses, never trained on);
    each variant trained with every model seed in `seeds`; the additive variant also with its
    map sides scaled by each of `sweep_scales` (seeds `sweep_seeds`), the paper's open
    question. `workers`: processes recording the explorations."""

    kind: str = "haptic_tmpsom"
    name: str = "haptic_tmpsom"
    objects: tuple[str, ...] = HAPTIC_OBJECTS
    explorations: int = 5
    record_seed: int = 1
    heldout_explorations: int = 2
    heldout_seed: int = 101
    seeds: tuple[int, ...] = (1, 2, 3, 4, 5)
    variants: tuple[str, ...] = ("multiplicative", "additive")
    chain: TMPSOMChainSettings = TMPSOMChainSettings()
    sweep_scales: tuple[float, ...] = (0.5, 1.0, 1.5)
    sweep_seeds: tuple[int, ...] = (1, 2, 3)
    workers: int = 2

    def __post_init__(self) -> None:
        if self.kind != "haptic_tmpsom":
            raise ConfigError(f"kind must be 'haptic_tmpsom', got {self.kind!r}")
        for name in ("objects", "seeds", "variants"):
            values = getattr(self, name)
            if not values or len(set(values)) != len(values):
                raise ConfigError(f"{name} must be a non-empty list of distinct values")
        bad = [v for v in self.variants if v not in ("multiplicative", "additive")]
        if bad:
            raise ConfigError(f"variants: unknown {bad}; expected multiplicative, additive")
        if self.explorations < 2 or self.heldout_explorations < 0:
            raise ConfigError("need explorations >= 2 and heldout_explorations >= 0")
        if self.record_seed == self.heldout_seed:
            raise ConfigError("heldout_seed must differ from record_seed (new explorations)")
        if any(s <= 0 for s in self.sweep_scales):
            raise ConfigError(f"sweep_scales must be > 0, got {self.sweep_scales}")
        if self.workers < 1:
            raise ConfigError(f"workers must be >= 1, got {self.workers}")


# --- loading and saving -------------------------------------------------------------------------
def to_dict(config: Any) -> dict:
    """A JSON-ready dict of a (nested) config dataclass."""
    return dataclasses.asdict(config)


class _Place(typing.NamedTuple):
    """Where a value sits in a config source: the source (file), the table path, the key."""

    source: str
    table: tuple[str, ...] = ()
    key: str | None = None

    def __str__(self) -> str:
        text = self.source
        if self.table:
            text += f", table [{'.'.join(self.table)}]"
        return text if self.key is None else f"{text}, key {self.key}"

    def at(self, key: str) -> _Place:
        return self._replace(key=key)

    def item(self, index: int) -> _Place:
        return self._replace(key=f"{self.key}[{index}]")

    def inside(self) -> _Place:
        """The table that the value at this key opens."""
        return _Place(self.source, (*self.table, str(self.key)))


def _coerce(tp: Any, value: Any, where: _Place) -> Any:
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ConfigError(f"{where}: expected a table, got {type(value).__name__}")
        return _from_dict(tp, value, where.inside())
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: expected a list, got {type(value).__name__}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(args[0], v, where.item(i)) for i, v in enumerate(value))
        if len(args) != len(value):
            raise ConfigError(f"{where}: expected {len(args)} values, got {len(value)}")
        return tuple(_coerce(a, v, where.item(i)) for i, (a, v) in enumerate(zip(args, value)))
    if origin in (typing.Union, types.UnionType):
        errors = []
        for arg in typing.get_args(tp):
            if arg is type(None):
                if value is None:
                    return None
                continue
            try:
                return _coerce(arg, value, where)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError("; ".join(errors) or f"{where}: invalid value {value!r}")
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: expected a number, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
        return value
    return value


def from_dict(cls: type, data: dict, where: str = "config", table: tuple[str, ...] = ()) -> Any:
    """Build dataclass `cls` from a dict, checking keys and types.

    Errors name the source `where` (a file name), the table and the key, e.g.
    `my.toml, table [skin]: unknown key(s) ['colour']; expected some of [...]` or
    `my.toml, table [skin], key mode: expected a string, got 1`; `table`: the path of the table
    `data` is within the source, when it is not the top level (("session",) -> [session.skin]).
    """
    return _from_dict(cls, data, _Place(where, tuple(table)))


def _from_dict(cls: type, data: dict, where: _Place) -> Any:
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {unknown}; expected some of {sorted(names)}")
    kwargs = {k: _coerce(hints[k], v, where.at(k)) for k, v in data.items()}
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def read_toml(path: str | Path, what: str = "config") -> dict:
    """The tables of a TOML file; a missing file or bad TOML is a `ConfigError` naming it."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path}: {what} file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: invalid TOML: {exc}") from None


def load_config(path: str | Path, cls: type = SessionConfig) -> Any:
    """Load a TOML file into `cls`; errors name the file."""
    return from_dict(cls, read_toml(path), str(path))


def replace(config: Any, **changes: Any) -> Any:
    """`dataclasses.replace` that also accepts dotted keys for nested configs: 'skin.mode'."""
    nested: dict[str, dict[str, Any]] = {}
    direct = {}
    for key, value in changes.items():
        head, _, rest = key.partition(".")
        if rest:
            nested.setdefault(head, {})[rest] = value
        else:
            direct[key] = value
    for head, sub in nested.items():
        direct[head] = replace(getattr(config, head), **sub)
    return dataclasses.replace(config, **direct)


__all__ = [
    "BALSettings",
    "ConfigError",
    "FilterSettings",
    "GRASP_PHYSICS",
    "GraspSessionConfig",
    "HAPTIC_OBJECTS",
    "HandPortsConfig",
    "HapticExperimentConfig",
    "KinematicConfig",
    "MRFSOMSettings",
    "PhysicsConfig",
    "PortsConfig",
    "RandomStepConfig",
    "SELFTOUCH_SESSION",
    "SOMSettings",
    "SelfTouchConfig",
    "SessionConfig",
    "SinusoidalConfig",
    "SkinConfig",
    "StreamTiming",
    "TMPSOMChainSettings",
    "TorsoConfig",
    "from_dict",
    "load_config",
    "read_toml",
    "replace",
    "to_dict",
]


# --- haptic exploration with the Lucs Haptic Hand II (issue 12, Hands part 3; seed 000) --------
LUCS_OBJECTS: tuple[str, ...] = (
    "boccia", "boule", "cylinder", "metal-cylinder", "block-1", "block-2",
)  # fmt: skip


@dataclass(frozen=True)
class HapticGraspConfig:
    """The Grasping Module (seed 000 §5.1; `devrobot.control.haptic_grasp.GraspingModule`).

    A closing segment's servo target advances `close_speed_deg_s`, at most `lead_deg` ahead of
    its measured angle; it stops when the summed reading of its sensors reaches
    `threshold_counts`, when it reaches its maximal position (within `limit_tolerance_deg`),
    or when it has made less than 0.5 deg of progress for `stall_s` (blocked where it has no
    sensor); a stopped segment's target is its angle + `squeeze_deg` (it keeps pressing). A
    finger's distal segment starts once its proximal one has stopped. All stopped: the hand
    holds `hold_s`, then opens at `open_speed_deg_s` until every segment is within
    `open_tolerance_deg` of open."""

    threshold_counts: float = 350.0
    close_speed_deg_s: float = 90.0
    open_speed_deg_s: float = 240.0
    lead_deg: float = 6.0
    squeeze_deg: float = 3.0
    stall_s: float = 0.12
    limit_tolerance_deg: float = 1.5
    hold_s: float = 0.15
    open_tolerance_deg: float = 3.0

    def __post_init__(self) -> None:
        if self.threshold_counts <= 0:
            raise ConfigError(f"threshold_counts must be > 0, got {self.threshold_counts}")
        for name in ("close_speed_deg_s", "open_speed_deg_s", "lead_deg", "stall_s",
                     "limit_tolerance_deg", "open_tolerance_deg"):  # fmt: skip
            if getattr(self, name) <= 0:
                raise ConfigError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.squeeze_deg < 0 or self.hold_s < 0:
            raise ConfigError("squeeze_deg and hold_s must be >= 0")


@dataclass(frozen=True)
class HapticCommanderConfig:
    """The Commander Module (seed 000 §5.1): one exploration = `grasps` grasps, the (height,
    wrist angle) pairs taken height by height, angle by angle from `lifts_m` (the lifting
    mechanism's travel below its top, m; 0.30 m - 0.05 m - lift is the plate's height above the
    table) x `wrist_deg` (the paper: 9 grasps, 2 heights, 5 angles). Between grasps the lift
    and wrist move at `lift_speed_m_s` / `wrist_speed_deg_s` and settle `settle_s`."""

    grasps: int = 9
    lifts_m: tuple[float, ...] = (0.095, 0.118)
    wrist_deg: tuple[float, ...] = (-48.0, -24.0, 0.0, 24.0, 48.0)
    lift_speed_m_s: float = 0.25
    wrist_speed_deg_s: float = 240.0
    settle_s: float = 0.1

    def __post_init__(self) -> None:
        if not self.lifts_m or not self.wrist_deg:
            raise ConfigError("lifts_m and wrist_deg need at least one value each")
        if not 1 <= self.grasps <= len(self.lifts_m) * len(self.wrist_deg):
            raise ConfigError(
                f"grasps must be 1..{len(self.lifts_m) * len(self.wrist_deg)} (heights x wrist "
                f"angles), got {self.grasps}"
            )
        if min(self.lifts_m) < 0 or max(self.lifts_m) > 0.17:
            raise ConfigError(f"lifts_m must lie in the lift's travel [0, 0.17] m: {self.lifts_m}")
        if max(abs(a) for a in self.wrist_deg) > 90:
            raise ConfigError(f"wrist_deg must lie in [-90, 90]: {self.wrist_deg}")
        if self.lift_speed_m_s <= 0 or self.wrist_speed_deg_s <= 0 or self.settle_s < 0:
            raise ConfigError("lift / wrist speeds must be > 0 and settle_s >= 0")


@dataclass(frozen=True)
class HapticSessionConfig:
    """One recorded haptic session (`devrobot.haptic_session.HapticSession`): the Lucs hand
    explores `object` `explorations` times (the object put back at a new pose drawn from the
    seed before each); `exploration0` numbers the first. `control_dt` s (the grasping module
    reads the sensors and commands the servos every control step: the 50 Hz of RC servos), the
    rest as in `GraspSessionConfig`."""

    hand: str = "lucs"
    object: str = "boccia"
    seed: int = 0
    explorations: int = 1
    exploration0: int = 0
    control_dt: float = 0.02
    max_duration: float = 600.0
    flush_interval: float = 30.0  # an exploration is ~11 s: checkpoints at its start and end
    snapshot_interval: float = 1.0
    physics: PhysicsConfig = GRASP_PHYSICS
    ports: HandPortsConfig = HandPortsConfig()
    grasp: HapticGraspConfig = HapticGraspConfig()
    commander: HapticCommanderConfig = HapticCommanderConfig()

    def __post_init__(self) -> None:
        if self.hand != "lucs":
            raise ConfigError(f"haptic sessions run the Lucs hand ('lucs'), not {self.hand!r}")
        if self.explorations < 1 or self.exploration0 < 0:
            raise ConfigError("explorations must be >= 1 and exploration0 >= 0")
        if self.max_duration <= 0:
            raise ConfigError(f"max_duration must be > 0 s, got {self.max_duration}")
        _check_control_dt(self.control_dt, self.physics.physics_dt)
        if self.flush_interval <= 0 or self.snapshot_interval <= 0:
            raise ConfigError("flush_interval and snapshot_interval must be > 0")


@dataclass(frozen=True)
class HapticExploreConfig:
    """`devrobot haptic explore` / `devrobot.pipeline.haptic.explore`: `explorations` of each
    of `objects`, each a session of its own seeded from `SeedSequence(seed)` (the results do not
    depend on `workers`), with the settings of `session` (its object, seed, explorations and
    exploration0 are set per exploration)."""

    objects: tuple[str, ...] = LUCS_OBJECTS
    explorations: int = 5
    seed: int = 1
    workers: int = 1
    session: HapticSessionConfig = HapticSessionConfig()

    def __post_init__(self) -> None:
        if self.explorations < 1 or self.workers < 1 or not self.objects:
            raise ConfigError("explorations and workers must be >= 1, objects not empty")


__all__ += [
    "HapticCommanderConfig",
    "HapticExploreConfig",
    "HapticGraspConfig",
    "HapticSessionConfig",
    "LUCS_OBJECTS",
]
# --- Hands, part 4: Cog's hand (issue 14) --------------------------------------------------------
COG_TRIAL_KINDS = ("hardness", "slip", "grasp")


@dataclass(frozen=True)
class CogSessionConfig:
    """A recording of Cog's trials (`devrobot.cog_session`): `kind` of every trial, the
    `objects` (each `trials` times, in order), the run `seed` (trial k gets its own seed from
    it), the curled `finger` of hardness trials, the grasp `action` of grasp trials, and how
    the dumps are stamped (`epoch_offset` s, `float_style`). Samples every 0.14 s (the 6811's
    rate, `devrobot.cog_trials.SAMPLE_PERIOD`); `gap_s` of sim time between trials."""

    kind: str = "hardness"
    objects: tuple[str, ...] = ("cog-1",)
    trials: int = 1
    seed: int = 1
    finger: str = "middle"
    action: int = 0
    gap_s: float = 1.0
    epoch_offset: float = 1_700_000_000.0
    float_style: str = "repr"

    def __post_init__(self) -> None:
        if self.kind not in COG_TRIAL_KINDS:
            raise ConfigError(f"kind must be one of {COG_TRIAL_KINDS}, got {self.kind!r}")
        if not self.objects:
            raise ConfigError("objects must name at least one object")
        if self.trials < 1:
            raise ConfigError(f"trials must be >= 1, got {self.trials}")
        if self.seed < 0:
            raise ConfigError(f"seed must be >= 0, got {self.seed}")
        if self.gap_s < 0:
            raise ConfigError(f"gap_s must be >= 0, got {self.gap_s}")
        _check_dump_stamps("tx", self.float_style)


# --- Hands, part 4: Cog's hand learners (seed 002 ch. 4; devrobot.pipeline.cog_experiment) ----
@dataclass(frozen=True)
class CompetitiveSettings:
    """The hardness network (devrobot.models.competitive.CompetitiveNet, eq. 4.5)."""

    n_neurons: int = 6
    epochs: int = 500
    learning_rate: float = 0.3
    learning_rate_end: float = 0.01
    beta: float = 0.5  # feedback factor of eq. 4.5
    radius: int = 3  # K of eq. 4.5
    width_start: float = 3.0  # Mexican-hat width (neurons) at the first / last epoch
    width_end: float = 0.5
    confused_epochs: int = 5  # the short training of Fig. 4-9

    def __post_init__(self) -> None:
        if self.n_neurons < 2 or self.epochs < 1 or self.confused_epochs < 1:
            raise ConfigError("competitive: n_neurons >= 2, epochs and confused_epochs >= 1")


@dataclass(frozen=True)
class SlipNetSettings:
    """The slip networks (devrobot.models.backprop.MomentumMLP, eqs. 4.7-4.12): first hidden
    layer `first_hidden`, second one each of `second_hidden`, each trained with each of
    `learning_rates`; the pair with the lowest validation error is the slip detector."""

    first_hidden: int = 6
    second_hidden: tuple[int, ...] = (2, 6, 15)
    learning_rates: tuple[float, ...] = (0.1, 0.5, 0.8, 1.0, 1.5, 2.0, 3.0)
    momentum: float = 0.5
    epochs: int = 500
    target_sse: float = 0.006
    val_share: float = 0.2  # shares of the slip trials (whole trials) for validation / test
    test_share: float = 0.2

    def __post_init__(self) -> None:
        if not self.second_hidden or not self.learning_rates:
            raise ConfigError("slip: second_hidden and learning_rates must be non-empty")
        if not (0 < self.val_share < 1 and 0 < self.test_share < 1
                and self.val_share + self.test_share < 1):  # fmt: skip
            raise ConfigError("slip: val_share, test_share in (0, 1) with a sum below 1")


@dataclass(frozen=True)
class RPNSettings:
    """The grasp learning (devrobot.models.rpn.ClassifiedRPN): `learning_trials` grasps per
    hardness class with `grasp_trial` in the loop at (`learning_rate`, `damping`), then
    `test_trials` choosing equally among the actions within `test_margin` of the best merit
    (Table 4.3). The grid of Fig. 4-17 and the
    long runs of Fig. 4-18 (pairs (damping ξ, learning rate η)) replay a table of
    `table_trials` recorded grasps per action of class `figure_class` (0-based)."""

    learning_rate: float = 1.0
    damping: float = 1.0
    learning_trials: int = 30
    test_trials: int = 15
    test_margin: float = 0.05  # after learning: the actions within this merit of the best
    figure_class: int = 2  # the thesis shows H(x) = 3 (1-based)
    table_trials: int = 3
    grid: tuple[tuple[float, float], ...] = ((0.1, 5.0), (0.9, 5.0), (5.0, 0.1), (5.0, 5.0))
    grid_steps: int = 40
    long_runs: tuple[tuple[float, float], ...] = ((0.3, 0.3), (1.0, 1.0))
    long_steps: int = 400

    def __post_init__(self) -> None:
        if min(self.learning_trials, self.test_trials, self.table_trials) < 1:
            raise ConfigError("grasp: learning_trials, test_trials, table_trials must be >= 1")


@dataclass(frozen=True)
class CogHandConfig:
    """Cog's hand learners, seed 002 ch. 4 (`devrobot experiment run experiments/cog_hand.toml`):
    hardness curls of `objects` (`hardness_trials` each, seed `hardness_seed`) train the
    competitive net; held-out: `heldout_objects` and the training objects recorded with
    `heldout_seed` (`heldout_trials` each); `slips` slip trials of `slip_object` split whole by
    trial; the grasp learning draws its seeds from `grasp_seed` on. Seconds, SI units."""

    kind: str = "cog_hand"
    name: str = "cog_hand"
    seed: int = 1  # the models' and the split's seed
    objects: tuple[str, ...] = tuple(f"cog-{k}" for k in range(1, 9))
    hardness_trials: int = 10
    hardness_seed: int = 1
    heldout_objects: tuple[str, ...] = ("cog-test-a", "cog-test-b", "cog-test-c", "cog-test-d")
    heldout_seed: int = 1001
    heldout_trials: int = 3
    slip_object: str = "paper-cup"
    slips: int = 50
    slip_seed: int = 2001
    grasp_seed: int = 3001
    competitive: CompetitiveSettings = CompetitiveSettings()
    slip: SlipNetSettings = SlipNetSettings()
    grasp: RPNSettings = RPNSettings()
    workers: int = 2

    def __post_init__(self) -> None:
        if self.kind != "cog_hand":
            raise ConfigError(f"kind must be 'cog_hand', got {self.kind!r}")
        for name in ("objects", "heldout_objects"):
            values = getattr(self, name)
            if not values or len(set(values)) != len(values):
                raise ConfigError(f"{name} must be a non-empty list of distinct names")
        seen = set(self.objects) & set(self.heldout_objects)
        if seen:
            raise ConfigError(f"heldout_objects must not be training objects: {sorted(seen)}")
        if len({self.hardness_seed, self.heldout_seed, self.slip_seed, self.grasp_seed}) < 4:
            raise ConfigError("hardness_seed, heldout_seed, slip_seed, grasp_seed must differ")
        if min(self.hardness_trials, self.heldout_trials, self.slips, self.workers) < 1:
            raise ConfigError("hardness_trials, heldout_trials, slips, workers must be >= 1")


__all__ += ["CogHandConfig", "CompetitiveSettings", "RPNSettings", "SlipNetSettings"]


# --- Hands, part 2: the GTac-like hand and its ECS recordings (issue 11; seed 003) -------------
ECS_PHYSICS = PhysicsConfig(physics_dt=1.0 / 300.0, solver_iterations=20)
"""Physics of the ECS scene: 300 Hz (the GTac-Hand senses every 2nd step, 150 Hz)."""
ECS_FRAME_S = 1.0 / 150.0  # s: one GTac frame = one control step


@dataclass(frozen=True)
class EcsSessionConfig:
    """One ECS recording (`devrobot.ecs_session.EcsSession`): the GTac hand grasps the bar with
    grasp `gesture` (0..3, `devrobot.control.ecs_grasp.GESTURES`) after `rest_s` of the open
    hand (>= 2 s: Algorithm 1's 300-frame baseline), holds it `settle_s` once the fixture has
    let go, then receives the 9 stimuli, `samples_per_class` trial frames per class
    (`devrobot.control.ecs_stimuli.schedule`, drawn from `seed`). The skin and motor ports
    publish every `control_dt` = 1/150 s exactly; stamps: `epoch_offset` (s), `float_style`.
    `max_grasp_s`: the grasp's time limit (it goes on to the stimuli with whatever holds)."""

    hand: str = "gtac"
    gesture: int = 0
    samples_per_class: int = 6500
    seed: int = 1
    rest_s: float = 2.0
    settle_s: float = 1.0
    max_grasp_s: float = 4.0
    control_dt: float = ECS_FRAME_S
    max_duration: float = 36000.0
    flush_interval: float = 10.0
    snapshot_interval: float = 1.0
    physics: PhysicsConfig = ECS_PHYSICS
    epoch_offset: float = 1_700_000_000.0
    float_style: str = "repr"

    def __post_init__(self) -> None:
        if self.hand != "gtac":
            raise ConfigError(f"ECS sessions run the GTac hand ('gtac'), not {self.hand!r}")
        if not 0 <= self.gesture <= 3:
            raise ConfigError(f"gesture must be 0..3 (the 4 grasp gestures), got {self.gesture}")
        if self.samples_per_class < 3:
            raise ConfigError(f"samples_per_class must be >= 3, got {self.samples_per_class}")
        if self.seed < 0:
            raise ConfigError(f"seed must be >= 0, got {self.seed}")
        if self.rest_s < 2.0 - 1e-9:
            raise ConfigError(f"rest_s must be >= 2 s (the 300-frame baseline), got {self.rest_s}")
        if self.settle_s < 0 or self.max_grasp_s <= 0 or self.max_duration <= 0:
            raise ConfigError("settle_s must be >= 0, max_grasp_s and max_duration > 0")
        if abs(self.control_dt - ECS_FRAME_S) > 1e-12:
            raise ConfigError(f"control_dt must be 1/150 s (one GTac frame), got {self.control_dt}")
        _check_control_dt(self.control_dt, self.physics.physics_dt)
        if self.flush_interval <= 0 or self.snapshot_interval <= 0:
            raise ConfigError("flush_interval and snapshot_interval must be > 0")
        _check_dump_stamps("tx", self.float_style)

    @property
    def ports(self) -> HandPortsConfig:
        """How the dumps are stamped (tx), for the recording machinery."""
        frame = StreamTiming(self.control_dt, self.control_dt)
        return HandPortsConfig(bend=frame, pressure=frame, motors=frame,
                               epoch_offset=self.epoch_offset, stamp="tx",
                               float_style=self.float_style)  # fmt: skip


__all__ += ["ECS_FRAME_S", "ECS_PHYSICS", "EcsSessionConfig"]


# --- Hands, part 2: the ECS experiment of seed 003 (issue 11; devrobot.pipeline.ecs_experiment)
@dataclass(frozen=True)
class ECSExperimentConfig:
    """The ECS experiment (`devrobot experiment run experiments/ecs.toml`): record `gestures`
    grasp gestures x 9 stimulus classes x `samples_per_class` frames (150 Hz) at
    `record_seed`; build the dataset (Algorithm 1 + SWF, thresholds `t1` / `t2` in counts);
    cross-validate the CNN with / without SWF, SWF only and QDA under `schemes` with `folds`
    folds (CNN: `epochs`, `batch_size`, Adam 0.001); fit the final CNN on every frame; then
    `handover_trials` live handovers and `ballhit_trials` x `hits_per_trial` ball hits with it
    (at `live_seed`). `seed`: folds, weights, shuffles, dropout. Paper size: 4 gestures x 6500
    frames per class (234,000 frames)."""

    kind: str = "ecs"
    name: str = "ecs"
    seed: int = 1
    record_seed: int = 1
    gestures: int = 4
    samples_per_class: int = 720  # 3 trials of ~1.6 s per class and gesture
    t1: float = 60.0
    t2: float = 25.0
    folds: int = 5
    schemes: tuple[str, ...] = ("shuffled", "grouped")
    epochs: int = 15
    batch_size: int = 12
    live_seed: int = 101
    handover_trials: int = 20
    ballhit_trials: int = 6
    hits_per_trial: int = 10
    workers: int = 2

    def __post_init__(self) -> None:
        if self.kind != "ecs":
            raise ConfigError(f"kind must be 'ecs', got {self.kind!r}")
        bad = sorted(set(self.schemes) - {"shuffled", "grouped"})
        if bad or not self.schemes or len(set(self.schemes)) != len(self.schemes):
            raise ConfigError(f"schemes must be distinct of 'shuffled', 'grouped', got "
                              f"{list(self.schemes)}")  # fmt: skip
        if min(self.gestures, self.samples_per_class, self.epochs, self.batch_size,
               self.workers) < 1:  # fmt: skip
            raise ConfigError("gestures, samples_per_class, epochs, batch_size, workers must be "
                              ">= 1")  # fmt: skip
        if self.folds < 2:
            raise ConfigError(f"folds must be >= 2, got {self.folds}")
        if min(self.handover_trials, self.ballhit_trials, self.hits_per_trial) < 0:
            raise ConfigError("handover_trials, ballhit_trials, hits_per_trial must be >= 0")
        if not (self.t1 > 0 and self.t2 > 0):
            raise ConfigError(f"t1 and t2 must be > 0 counts, got {self.t1}, {self.t2}")


__all__ += ["ECSExperimentConfig"]
