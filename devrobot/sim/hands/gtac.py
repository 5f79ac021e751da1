"""The GTac-Hand of seed 003 (Lu et al.): anthropomorphic, cable-driven, underactuated, 15 units.

Mechanics (seed 003 section II-C, Fig. 5): ten rotational joints actuated by six motors. The
index, middle, ring and little fingers have a metacarpophalangeal (`<f>_mcp`) and a proximal
interphalangeal (`<f>_pip`) joint; their distal phalanx is connected to the middle one ("the
distal and middle phalanges are connected", written as a fixed joint bent `DISTAL_BEND_DEG`).
One cable per finger, pulled by that finger's motor, runs over both joints (the toolkit's
tendon model, `devrobot.sim.hands.tendon`): the PIP spring is preloaded beyond what the MCP
spring ever needs (`coupling_margin` > 0), so a free finger closes its proximal phalanx first
and the middle + distal pair once the proximal one meets resistance or its stop (the coupled
sequence emerges from the physics). The thumb has two DoF: radial abduction of the
carpometacarpal joint (`thumb_cmc`, a position servo: the gesture's set-point) and flexion of
the metacarpophalangeal joint (`thumb_mcp`, its own cable and motor).

Motors (the `motors_state` port, degrees, in this order): `thumb_abduction`, `thumb_flexion`,
`index`, `middle`, `ring`, `little` (`MOTORS`). A flexion motor's angle is its spool angle:
spool radius = the joints' cable arm, so 1 deg of motor winds what 1 deg of summed joint
flexion takes up.

Sizes are a human hand's (palm 95 x 84 mm, fingers 16 mm wide, 84-101 mm long), so the bar of
SPEC 2.5 (outer radius 40 mm, 102 mm long) is enclosed: it lies across the palm near the
knuckles (`BAR_CENTRE`), the fingers wrap it from the knuckle side, the abducted thumb from
the wrist side.

Frames: the root `mount` is fixed to the world; the palm hangs from it by the fixed joint
`palm_mount`, rolled 90 deg about x (as on a robot arm's flange with the palm facing sideways):
palm frame x from the wrist to the knuckles (world +x), y across the palm towards the thumb
(world up), z out of the palm (world -y). So a held bar stands upright, its axis along palm y,
and gravity loads no flexion joint. Finger flexion turns a fingertip from +x towards +z. The
thumb's metacarpal points along its link y: at `thumb_cmc` = 0 it lies in the palm plane
pointing out of the palm's thumb edge (+y, the open hand), at 90 deg it stands out of the
palm (+z), opposing the fingers; `thumb_mcp` flexion turns the thumb's phalanges from its
metacarpal's direction towards palm +x, over a held bar.

Sensing (section II-C.3, Fig. 6): 15 GTac units, one per finger section: f in 0..4 (thumb,
index, middle, ring, little), s in 0..2 (distal, middle, proximal). For the fingers the
proximal unit sits on the proximal phalanx, the middle and distal units on the middle and
distal phalanges; for the thumb the proximal unit is on the metacarpal (the thenar / palm
side), the middle one on its proximal phalanx, the distal one on its distal phalanx. Each unit
is a `PressurePad` (the section's palmar face, the model's ground truth of its normal force)
and a `SectionFrame` (`section_frames`): the unit's centre on that face and its axes (x along
the phalanx towards the tip, z out of the palmar face, y = z x x), in which
`devrobot.sim.gtac_skin` expresses the contact forces. The unit order is k = 3 f + s (the
frame contract of `devrobot.data.ecs_features`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from devrobot.sim.body_model import BodyModel, Joint, Link, Shape
from devrobot.sim.hands.model import (
    Finger,
    HandModel,
    JointSpring,
    PressurePad,
    SensorNoise,
    Servo,
    Tendon,
    TendonRoute,
)
from devrobot.sim.hands.tendon import size_spring_damping

NAME = "gtac"
PALM_LENGTH = 0.095  # x, wrist to knuckles (m)
PALM_HALF_WIDTH = 0.042  # y
PALM_HALF_THICKNESS = 0.012  # z
PHALANX_HALF_WIDTH = 0.008  # 16 mm wide fingers, 2 mm apart
PHALANX_HALF_THICKNESS = 0.008
INERTIA_FLOOR = 1e-5  # kg m^2 (firm joint stops, as the other hands)
FINGERS = ("thumb", "index", "middle", "ring", "little")  # f = 0..4
SECTIONS = ("distal", "middle", "proximal")  # s = 0..2
LONG_FINGERS = (  # name, knuckle y (m), (proximal, middle, distal) lengths (m), masses (kg)
    ("index", 0.027, (0.045, 0.026, 0.022), (0.012, 0.008, 0.007)),
    ("middle", 0.009, (0.048, 0.029, 0.024), (0.013, 0.009, 0.007)),
    ("ring", -0.009, (0.045, 0.027, 0.023), (0.012, 0.008, 0.007)),
    ("little", -0.027, (0.038, 0.022, 0.020), (0.010, 0.007, 0.006)),
)
DISTAL_BEND_DEG = 15.0  # the connected distal phalanx, bent towards the palm
MCP_LIMITS = (0.0, 90.0)  # deg
PIP_LIMITS = (0.0, 100.0)
THUMB_BASE = (0.030, 0.036, PALM_HALF_THICKNESS)  # thumb_cmc axis on the thenar (palm frame, m)
THUMB_LENGTHS = (0.034, 0.030, 0.026)  # metacarpal, proximal, distal (m)
THUMB_MASSES = (0.014, 0.010, 0.008)
THUMB_CMC_LIMITS = (0.0, 100.0)  # radial abduction (deg)
THUMB_MCP_LIMITS = (0.0, 90.0)
# the bar's centre when it lies in the open hand (palm frame, m): over the knuckle end of the
# palm, its axis along y (`devrobot.sim.ecs_scene` places it there)
BAR_CENTRE = (0.090, 0.004, PALM_HALF_THICKNESS + 0.040 + 0.001)

CABLE_ARM = 0.008  # m: the cable's moment arm at the thumb's MCP
# the long fingers' cable arms (m): the larger MCP arm keeps the proximal phalanx pressing on
# an object while the middle + distal pair closes on it (with equal arms the fingertip's
# reaction lifts the proximal phalanx off a cylinder: only the fingertips would hold it)
MCP_ARM, PIP_ARM = 0.011, 0.006
SPOOL_RADIUS = CABLE_ARM  # 1 deg of motor = 1 deg of thumb flexion
CABLE_STIFFNESS = 5000.0  # N/m: a nearly inextensible cable (stability checked at build)
FLEX_STALL_TORQUE = 0.15  # N m at the spool: 19 N of cable tension at most
FLEX_SPEED_DEG_S = 400.0  # servo no-load speed (faster than eq. 6's 1.5 deg per 1/150 s)
MOTOR_RANGE_DEG = (0.0, 200.0)
# Springs: (preload torque at the open stop N m, stiffness N m/rad). The PIP preload exceeds
# what the MCP spring needs over its whole range: proximal first, then middle + distal.
MCP_SPRING = (0.006, 0.004)
PIP_SPRING = (0.020, 0.004)
THUMB_MCP_SPRING = (0.006, 0.004)
DAMPING_SHARE = 0.2  # joint damping = this share of the b dt / I < 1 bound at DESIGN_DT
DESIGN_DT = 1.0 / 300.0
ABDUCTION_SERVO = dict(kind="position", speed_deg_s=200.0, stall_torque=0.6, position_gain=0.2)
MOTORS = ("thumb_abduction", "thumb_flexion", "index", "middle", "ring", "little")
"""The six motors in port order."""


@dataclass(frozen=True)
class SectionFrame:
    """A GTac unit's frame in its link's frame: `origin` (m) the FA-I grid's centre on the
    palmar face, `rotation` the unit -> link rotation matrix (rows), whose columns are the
    unit's x (along the phalanx, towards the tip), y and z (out of the face) axes;
    `half_length`, `half_width` (m) the face's extent along x and y (contacts on the face
    press the unit)."""

    name: str
    link: str
    origin: tuple[float, float, float]
    rotation: tuple[tuple[float, float, float], ...]
    half_length: float
    half_width: float


_FINGER_ROT = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))  # link axes = unit axes
# thumb links run along their y, palmar face +x: unit x = link y, unit z = link x, y = z x x
_THUMB_ROT = ((0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))


def unit_names() -> list[str]:
    """The 15 units `<finger>_<section>` in frame order k = 3 f + s."""
    return [f"{f}_{s}" for f in FINGERS for s in SECTIONS]


def _box(half, xyz, rpy=(0.0, 0.0, 0.0)) -> Shape:
    return Shape("box", tuple(half), tuple(xyz), tuple(rpy))


def _spring(joint: str, preload_stiffness: tuple[float, float]) -> JointSpring:
    """A spring whose torque at q = 0 is -preload (holding the joint at its open stop)."""
    preload, k = preload_stiffness
    return JointSpring(joint, k, 0.0, -math.degrees(preload / k))


def _finger_section(name: str, link: str, length: float) -> tuple[SectionFrame, PressurePad]:
    """The unit on a finger phalanx of `length` (m) along its link x, palmar face +z."""
    face = PHALANX_HALF_THICKNESS
    frame = SectionFrame(name, link, (length / 2, 0.0, face), _FINGER_ROT,
                         length / 2 - 0.001, PHALANX_HALF_WIDTH)  # fmt: skip
    pad = PressurePad(name, link, (length / 2, 0.0, face),
                      (length / 2 - 0.001, PHALANX_HALF_WIDTH, 0.002), 10.0, 0.002)  # fmt: skip
    return frame, pad


def _thumb_section(name: str, link: str, length: float) -> tuple[SectionFrame, PressurePad]:
    """The unit on a thumb link of `length` (m) along its y, palmar face +x."""
    face = PHALANX_HALF_THICKNESS
    frame = SectionFrame(name, link, (face, length / 2, 0.0), _THUMB_ROT,
                         length / 2 - 0.001, PHALANX_HALF_WIDTH)  # fmt: skip
    pad = PressurePad(name, link, (face, length / 2, 0.0),
                      (0.002, length / 2 - 0.001, PHALANX_HALF_WIDTH), 10.0, 0.002)  # fmt: skip
    return frame, pad


def _layout() -> tuple[BodyModel, list[SectionFrame], list[PressurePad]]:
    links = [
        Link("mount", 0.0, (_box((0.015, 0.03, 0.02), (-0.03, 0.0, 0.0)),), "mount", "dark"),
        Link("palm", 0.25,
             (_box((PALM_LENGTH / 2, PALM_HALF_WIDTH, PALM_HALF_THICKNESS),
                   (PALM_LENGTH / 2, 0.0, 0.0)),), "palm", "white"),
    ]  # fmt: skip
    joints = [Joint("palm_mount", "mount", "palm", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0),
                    (math.pi / 2, 0.0, 0.0))]  # fmt: skip
    frames: dict[str, SectionFrame] = {}
    pads: dict[str, PressurePad] = {}
    flex_axis = (0.0, -1.0, 0.0)  # +angle turns +x towards +z
    for name, y, lengths, masses in LONG_FINGERS:
        half = PHALANX_HALF_THICKNESS
        for segment, length, mass in zip(("proximal", "middle", "distal"), lengths, masses):
            box = _box((length / 2 - 0.001, PHALANX_HALF_WIDTH, half), (length / 2, 0.0, 0.0))
            links.append(Link(f"{name}_{segment}", mass, (box,), name, "white", INERTIA_FLOOR))
            frames[f"{name}_{segment}"], pads[f"{name}_{segment}"] = _finger_section(
                f"{name}_{segment}", f"{name}_{segment}", length
            )
        joints += [
            Joint(f"{name}_mcp", "palm", f"{name}_proximal", (PALM_LENGTH, y, 0.0), flex_axis,
                  MCP_LIMITS, effort=1.0, velocity_deg=400.0),
            Joint(f"{name}_pip", f"{name}_proximal", f"{name}_middle", (lengths[0], 0.0, 0.0),
                  flex_axis, PIP_LIMITS, effort=1.0, velocity_deg=400.0),
            Joint(f"{name}_dip_fixed", f"{name}_middle", f"{name}_distal",
                  (lengths[1], 0.0, 0.0), flex_axis, (0.0, 0.0),
                  (0.0, -math.radians(DISTAL_BEND_DEG), 0.0)),
        ]  # fmt: skip
    thumb_links = ("thumb_proximal", "thumb_middle", "thumb_distal")  # metacarpal, phalanges
    for link, length, mass in zip(thumb_links, THUMB_LENGTHS, THUMB_MASSES):
        box = _box((PHALANX_HALF_THICKNESS, length / 2 - 0.001, PHALANX_HALF_WIDTH),
                   (0.0, length / 2, 0.0))  # fmt: skip
        links.append(Link(link, mass, (box,), "thumb", "white", INERTIA_FLOOR))
        frames[link], pads[link] = _thumb_section(link, link, length)
    joints += [
        # radial abduction: +angle turns the metacarpal from +y (in the palm plane) to +z
        Joint("thumb_cmc", "palm", "thumb_proximal", THUMB_BASE, (1.0, 0.0, 0.0),
              THUMB_CMC_LIMITS, effort=1.0, velocity_deg=200.0),
        # flexion: +angle turns the phalanges from the metacarpal's y towards palm +x
        Joint("thumb_mcp", "thumb_proximal", "thumb_middle", (0.0, THUMB_LENGTHS[0], 0.0),
              (0.0, 0.0, -1.0), THUMB_MCP_LIMITS, effort=1.0, velocity_deg=400.0),
        Joint("thumb_ip_fixed", "thumb_middle", "thumb_distal", (0.0, THUMB_LENGTHS[1], 0.0),
              (0.0, 0.0, -1.0), (0.0, 0.0), (0.0, 0.0, -math.radians(DISTAL_BEND_DEG))),
    ]  # fmt: skip
    order = unit_names()
    return (
        BodyModel(links, joints),
        [frames[n] for n in order],
        [pads[n] for n in order],
    )


def build_gtac() -> HandModel:
    """The GTac-like hand as data (see the module docstring)."""
    body, _, pads = _layout()
    servos = [Servo("thumb_abduction", range_deg=THUMB_CMC_LIMITS, joint="thumb_cmc",
                    **ABDUCTION_SERVO)]  # fmt: skip
    tendons: list[Tendon] = []
    springs: list[JointSpring] = []
    fingers: list[Finger] = []
    motor = dict(range_deg=MOTOR_RANGE_DEG, speed_deg_s=FLEX_SPEED_DEG_S,
                 stall_torque=FLEX_STALL_TORQUE, spool_radius=SPOOL_RADIUS)  # fmt: skip
    servos.append(Servo("thumb_flexion", **motor))
    tendons.append(Tendon("thumb_cable", "thumb_flexion", (TendonRoute("thumb_mcp", CABLE_ARM),),
                          CABLE_STIFFNESS))  # fmt: skip
    springs.append(_spring("thumb_mcp", THUMB_MCP_SPRING))
    fingers.append(Finger("thumb", ("thumb_flexion",), (), tuple(f"thumb_{s}" for s in SECTIONS)))
    for name, *_ in LONG_FINGERS:
        servos.append(Servo(name, **motor))
        tendons.append(Tendon(f"{name}_cable", name,
                              (TendonRoute(f"{name}_mcp", MCP_ARM),
                               TendonRoute(f"{name}_pip", PIP_ARM)), CABLE_STIFFNESS))  # fmt: skip
        springs += [_spring(f"{name}_mcp", MCP_SPRING), _spring(f"{name}_pip", PIP_SPRING)]
        fingers.append(Finger(name, (name,), (), tuple(f"{name}_{s}" for s in SECTIONS)))
    model = HandModel(
        name=NAME, body=body, servos=servos, tendons=tendons, springs=springs, pads=pads,
        bends=[], fingers=fingers, port_prefix="/gtacHand", palm_link="palm",
        palm_centre=(PALM_LENGTH / 2, 0.0, PALM_HALF_THICKNESS), tilt_joint="",
        noise=SensorNoise(pressure_counts=0.0, bend_deg=0.0),
        open_servo_deg={s.name: 0.0 for s in servos},
    )  # fmt: skip
    size_spring_damping(model, DAMPING_SHARE, DESIGN_DT)
    return model


def section_frames() -> list[SectionFrame]:
    """The 15 units' frames in frame order k = 3 f + s (`unit_names()`)."""
    return _layout()[1]


def section_rotations() -> np.ndarray:
    """(15, 3, 3) unit -> link rotations (columns: the unit's x, y, z in its link frame)."""
    return np.array([np.array(f.rotation, dtype=float) for f in section_frames()])


def coupling_margin(model: HandModel | None = None) -> float:
    """Cable tension (N) the PIP preload needs minus the most the MCP spring needs (at its
    upper stop): > 0 means a free finger's cable finishes the proximal joint before the
    middle + distal pair moves (the coupled sequence)."""
    model = model or build_gtac()
    springs = {s.joint: s for s in model.springs}
    mcp, pip = springs["index_mcp"], springs["index_pip"]
    need_mcp = mcp.stiffness * math.radians(MCP_LIMITS[1] - mcp.rest_deg) / MCP_ARM
    need_pip = pip.stiffness * math.radians(0.0 - pip.rest_deg) / PIP_ARM
    return float(need_pip - need_mcp)
