"""A robot hand as data: its body (links, joints), servos, tendons, springs, sensors and ports.

Every hand of devrobot (the tendon-driven 13-servo hand, the GTac-like hand, the Lucs Haptic
Hand II, Cog's hand) is one `HandModel`, written once in its own module under
`devrobot.sim.hands` and turned into `urdf/<name>.urdf` by `devrobot.sim.hands.builder` (the
committed file equals the generated one, tested). No pybullet here: the offline pipeline reads
the same description (port names, sensor order).

Frames and units: the body reuses `devrobot.sim.body_model` (lengths in metres, joint origins
and axes in the parent link frame, limits in degrees). A hand's root link is `mount`, fixed to
the world by the scene; a rig joint (`rig_tilt`) between `mount` and the palm lets a scene tilt
the palm (the holding test) and is not a degree of freedom of the hand. Pressure pads are boxes
in their link's frame; a contact point inside the box (plus `margin`) presses the pad.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from devrobot.sim.body_model import BodyModel, Joint

SERVO_KINDS = ("tendon", "position")


@dataclass(frozen=True)
class AdaptiveGuide:
    """The adjustable power mechanism of seed 004 (Fig. 2-3, eqs. 1-3) at one joint.

    The wire guide sits `rest_offset` (m) from the fulcrum when the tendon is slack and is
    pushed away by the tension F against a spring of `spring` (N/m): the moment arm
    L sin(theta1) grows with load, so the joint moves fast and weak when free and slow and
    strong under load. `lever` L (m); `beta`, `theta2` (rad) as in eq. 2 (constant: the spring
    is attached near the fulcrum, as the paper assumes).
    """

    lever: float = 0.012
    rest_offset: float = 0.004
    spring: float = 400.0
    beta: float = 0.0
    theta2: float = 1.2

    def __post_init__(self) -> None:
        if self.lever <= 0 or self.rest_offset <= 0 or self.spring <= 0:
            raise ValueError(
                f"adaptive guide needs lever, rest_offset and spring > 0, got {self.lever}, "
                f"{self.rest_offset}, {self.spring}"
            )
        if self.rest_offset >= self.lever:
            raise ValueError(
                f"adaptive guide rest_offset ({self.rest_offset} m) must be shorter than the "
                f"lever ({self.lever} m)"
            )


@dataclass(frozen=True)
class TendonRoute:
    """One joint a tendon passes: `arm` is the moment arm (m) at zero load; positive arms flex
    the joint (the tendon shortens as the joint angle grows), negative ones extend it. With a
    `guide` the arm follows the adaptive mechanism instead (sign of `arm` kept)."""

    joint: str
    arm: float
    guide: AdaptiveGuide | None = None


@dataclass(frozen=True)
class Tendon:
    """An elastic tendon pulled by `servo` over `route` (proximal joint first).

    Tension = `stiffness` (N/m) x stretch, never negative: stretch = spool displacement - path
    length, path length = sum of arm x joint angle over the route (eq. of SPEC 2.4)."""

    name: str
    servo: str
    route: tuple[TendonRoute, ...]
    stiffness: float = 400.0

    def __post_init__(self) -> None:
        if not self.route:
            raise ValueError(f"tendon {self.name!r} passes no joint")
        if self.stiffness <= 0:
            raise ValueError(f"tendon {self.name!r}: stiffness must be > 0, got {self.stiffness}")


@dataclass(frozen=True)
class JointSpring:
    """Passive spring and damper of a tendon-driven joint: torque = -stiffness (q - rest) -
    damping dq; stiffness N m/rad, rest degrees, damping N m s/rad."""

    joint: str
    stiffness: float
    damping: float
    rest_deg: float = 0.0


@dataclass(frozen=True)
class Servo:
    """An actuator. `kind="tendon"`: it winds a tendon on a spool of `spool_radius` (m); its
    angle (deg, within `range_deg`) moves at most `speed_deg_s` towards its target, and it is
    back-driven when the tension needs more than `stall_torque` (N m). `kind="position"`: it
    holds `joint` at its target angle with at most `stall_torque` (PyBullet's position motor).
    A position servo on a prismatic joint drives it through a rack and pinion of
    `pinion_radius` (m): joint travel (m) = pinion_radius x servo angle (rad); its angle, range
    and speed stay in degrees and it pushes the rack with at most stall_torque / pinion_radius
    (N).
    """

    name: str
    kind: str = "tendon"
    range_deg: tuple[float, float] = (0.0, 180.0)
    speed_deg_s: float = 300.0
    stall_torque: float = 0.3
    spool_radius: float = 0.012
    joint: str = ""
    position_gain: float = 0.3  # PyBullet positionGain of a position servo
    pinion_radius: float = 0.0  # m: > 0 for a position servo on a prismatic joint

    def __post_init__(self) -> None:
        if self.kind not in SERVO_KINDS:
            raise ValueError(f"servo {self.name!r}: kind must be one of {SERVO_KINDS}")
        if self.kind == "position" and not self.joint:
            raise ValueError(f"position servo {self.name!r} names no joint")
        lo, hi = self.range_deg
        if not lo < hi:
            raise ValueError(f"servo {self.name!r}: range_deg must be (low, high), got {lo, hi}")
        if self.speed_deg_s <= 0 or self.stall_torque <= 0 or self.spool_radius <= 0:
            raise ValueError(f"servo {self.name!r}: speed, stall torque, spool radius must be > 0")
        if self.pinion_radius < 0:
            raise ValueError(f"servo {self.name!r}: pinion_radius must be >= 0 m")


@dataclass(frozen=True)
class PressurePad:
    """A force-sensing pad: a box (`centre`, `half_extents`, m, link frame) on `link`; the
    normal forces of the contact points inside it (grown by `margin`) add up to its force (N).
    `full_scale` (N) is the force at which the reading reaches 90 % of its range."""

    name: str
    link: str
    centre: tuple[float, float, float]
    half_extents: tuple[float, float, float]
    full_scale: float = 10.0
    margin: float = 0.002


@dataclass(frozen=True)
class BendSensor:
    """A flex sensor along a finger: reads the mean flexion of `joints` (deg), clipped to
    `range_deg` (seed 004 Table I: 0-90 degrees)."""

    name: str
    joints: tuple[str, ...]
    range_deg: tuple[float, float] = (0.0, 90.0)


@dataclass(frozen=True)
class Finger:
    """The servos that close (`flexors`) and open (`extensors`) one finger, and its sensors."""

    name: str
    flexors: tuple[str, ...]
    extensors: tuple[str, ...] = ()
    pads: tuple[str, ...] = ()


@dataclass(frozen=True)
class SensorNoise:
    """Sensor noise: Gaussian on pressure readings (counts) and bend readings (deg)."""

    pressure_counts: float = 2.0
    bend_deg: float = 0.5


@dataclass
class HandModel:
    """One hand: body, actuation, sensing and the names of its ports (`<prefix>/bend:o`...)."""

    name: str
    body: BodyModel
    servos: list[Servo]
    tendons: list[Tendon] = field(default_factory=list)
    springs: list[JointSpring] = field(default_factory=list)
    pads: list[PressurePad] = field(default_factory=list)
    bends: list[BendSensor] = field(default_factory=list)
    fingers: list[Finger] = field(default_factory=list)
    port_prefix: str = "/hand"
    palm_link: str = "palm"
    palm_centre: tuple[float, float, float] = (0.0, 0.0, 0.0)  # on the palm's surface, palm frame
    tilt_joint: str = "rig_tilt"  # "" for a hand without the rig's tilt joint
    pressure_counts: int = 1023  # 10-bit ADC of the FSR readings
    # m: sigma of the sensor plates' elastic cover, which spreads each contact point's force
    # over the pads of its link (Gaussian in the distance to each pad, `Hand.pad_forces`);
    # 0: no cover, a point presses only the pads it is inside
    pad_spread_m: float = 0.0
    noise: SensorNoise = field(default_factory=SensorNoise)
    open_servo_deg: dict[str, float] = field(default_factory=dict)  # the open (initial) pose

    def __post_init__(self) -> None:
        self.validate()

    # -- lookups --------------------------------------------------------------------------------
    def joint(self, name: str) -> Joint:
        for j in self.body.joints:
            if j.name == name:
                return j
        raise KeyError(f"hand {self.name!r} has no joint {name!r}")

    @property
    def servo_names(self) -> list[str]:
        return [s.name for s in self.servos]

    @property
    def pad_names(self) -> list[str]:
        return [p.name for p in self.pads]

    @property
    def tendon_joints(self) -> list[str]:
        """Joints moved by tendons (torque-controlled), in body order."""
        routed = {r.joint for t in self.tendons for r in t.route}
        return [j.name for j in self.body.joints if j.name in routed]

    def ports(self) -> dict[str, str]:
        """Port names by stream: bend, pressure, motors (servo angles)."""
        p = self.port_prefix
        return {
            "bend": f"{p}/bend:o",
            "pressure": f"{p}/pressure:o",
            "motors": f"{p}/motors/state:o",
        }

    # -- checks ---------------------------------------------------------------------------------
    def validate(self) -> None:
        """Every name refers to something that exists; raises ValueError naming what is wrong."""
        if not self.pad_spread_m >= 0.0:
            raise ValueError(f"hand {self.name!r}: pad_spread_m must be >= 0 m, "
                             f"got {self.pad_spread_m}")  # fmt: skip
        links = {link.name for link in self.body.links}
        joints = {j.name for j in self.body.joints}
        servos = {s.name for s in self.servos}

        def need(kind: str, name: str, known: set[str], owner: str) -> None:
            if name not in known:
                raise ValueError(f"hand {self.name!r}: {owner} names unknown {kind} {name!r}")

        for group, names in (
            ("servo", [s.name for s in self.servos]),
            ("pad", self.pad_names),
            ("tendon", [t.name for t in self.tendons]),
        ):
            dup = {n for n in names if names.count(n) > 1}
            if dup:
                raise ValueError(f"hand {self.name!r}: duplicate {group} names {sorted(dup)}")
        for s in self.servos:
            if s.kind == "position":
                need("joint", s.joint, joints, f"servo {s.name!r}")
                if (self.joint(s.joint).kind == "prismatic") != (s.pinion_radius > 0):
                    raise ValueError(
                        f"hand {self.name!r}: servo {s.name!r} needs pinion_radius > 0 exactly "
                        f"when its joint {s.joint!r} is prismatic"
                    )
        for t in self.tendons:
            need("servo", t.servo, servos, f"tendon {t.name!r}")
            for r in t.route:
                need("joint", r.joint, joints, f"tendon {t.name!r}")
        routed = set(self.tendon_joints)
        sprung = {s.joint for s in self.springs}
        for s in self.springs:
            need("joint", s.joint, joints, "spring")
        missing = routed - sprung
        if missing:
            raise ValueError(
                f"hand {self.name!r}: tendon-driven joints without a spring/damper: "
                f"{sorted(missing)} (every torque-controlled joint needs one)"
            )
        for p in self.pads:
            need("link", p.link, links, f"pad {p.name!r}")
        for b in self.bends:
            for j in b.joints:
                need("joint", j, joints, f"bend sensor {b.name!r}")
        for f in self.fingers:
            for s in f.flexors + f.extensors:
                need("servo", s, servos, f"finger {f.name!r}")
            for p in f.pads:
                need("pad", p, set(self.pad_names), f"finger {f.name!r}")
        need("link", self.palm_link, links, "palm_link")
        for name in self.open_servo_deg:
            need("servo", name, servos, "open_servo_deg")
