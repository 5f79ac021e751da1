"""Cog's hand (seed 002, ch. 3): three coupled-cable fingers and an opposing one-joint thumb.

4 motors, 7 joints. Each finger (index, middle, ring) has a proximal joint [-5, 95] deg and a
distal joint [-10, 90] deg (eqs. 3.1-3.4) closed by ONE cable from its motor, routed over both
joints' pulleys (0.5 in diameter: moment arm 6.35 mm) through the project's tendon model
(`devrobot.sim.hands.tendon`). The thesis' pulley friction that makes the cable turn the
proximal joint first (steps 1-7 of section 3.1.1) is modelled by the joints' springs: each
is strongly preloaded against its open stop, the distal one more than the proximal one can
ever reach over its whole range (`coupling_margin` tested), so the cable closes the proximal
joint until it meets resistance (an object or its stop), its tension then rises until it
overcomes the distal preload and the distal joint closes -- the sequence emerges from the
physics, it is not scripted. The thumb's joint is not coupled (one cable, one joint).

Sizes (inches -> m, section 3.1.1): palm 4.0 x 4.0 in, finger diameter 1.0 in (square 1 in
phalanges so that pads are flat faces), proximal 1.75 in, distal 2.75 in, fingers 0.5 in
apart. Simplification (documented): the outer fingers are parallel to the middle one (the
thesis splays them 15 deg so the tips meet when fully closed).

Frames: the palm frame is the toolkit's (x from the wrist to the knuckles, y across, z out of
the palm); the Cog scene (`devrobot.sim.cog_scene`) mounts the hand rolled 90 deg so that the
palm is vertical and the fingers horizontal, as on Cog: palm y is then world up, so the
fingers (index on top) flex in horizontal planes and gravity loads none of the flexion joints.
Flexion turns a fingertip from +x towards +z (over the palm); the thumb stands at the wrist
end of the palm and flexes from pointing out of the palm (+z) towards the fingers (+x).

Sensors (section 3.3): two FSRs per phalange (its proximal and distal half, palmar face), two
on the thumb, one palm FSR over the whole palm and four position-sensing strips (PSRs) across
it, 8-bit potentiometers on the motors and the motors' load current (`devrobot.control.
cog_control`). FSR counts are 8-bit and blind below `FSR_THRESHOLD_N` (20 g).
"""

from __future__ import annotations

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

NAME = "cog"
INCH = 0.0254
PALM_LENGTH = 4.0 * INCH  # x, wrist to knuckles (m)
PALM_HALF_WIDTH = 2.0 * INCH  # y
PALM_HALF_THICKNESS = 0.5 * INCH  # z
FINGER_HALF = 0.5 * INCH  # half the 1 in finger width and thickness
PROXIMAL_LENGTH = 1.75 * INCH  # eq. 3.11-3.12
DISTAL_LENGTH = 2.75 * INCH
FINGER_PITCH = 1.5 * INCH  # 1 in fingers 0.5 in apart
FINGERS = ("index", "middle", "ring")
FINGER_Y = {"index": FINGER_PITCH, "middle": 0.0, "ring": -FINGER_PITCH}
PROXIMAL_LIMITS = (-5.0, 95.0)  # eqs. 3.1, 3.3
DISTAL_LIMITS = (-10.0, 90.0)  # eqs. 3.2, 3.4
THUMB_LENGTH = 2.75 * INCH
THUMB_BASE = (0.35 * INCH, -0.75 * INCH, PALM_HALF_THICKNESS)  # between middle and ring
THUMB_LIMITS = (-30.0, 95.0)
PHALANX_MASS = {"proximal": 0.012, "distal": 0.016, "thumb": 0.018}  # hollowed aluminium (kg)
INERTIA_FLOOR = 1e-5  # kg m^2 per phalanx axis (firm joint stops, as tendon13)

PULLEY_ARM = 0.25 * INCH  # m: the 0.5 in pulley's radius, both joints
SPOOL_RADIUS = 0.006  # m
CABLE_STIFFNESS = 25000.0  # N/m: nylon-coated steel, nearly inextensible (eq. 3.5)
STALL_TORQUE = 0.12  # N m at the spool: eq. 3.13
THUMB_STALL_TORQUE = 0.18  # the uncoupled thumb is stronger (section 3.1.1)
NO_LOAD_SPEED_DEG_S = 480.0  # the finger opens or closes fully in 0.5 s (section 3.1.2)
MOTOR_RANGE_DEG = (-20.0, 220.0)  # spool angles the potentiometer spans (0..255); at -20
# deg every cable is slack with the joints at their open stops
# Preloaded springs: (preload torque at the open pose N m, stiffness N m/rad). The distal
# preload exceeds what the proximal spring needs over its whole range: the 3.1.1 sequence.
PROXIMAL_SPRING = (0.010, 0.005)
DISTAL_SPRING = (0.032, 0.005)
THUMB_SPRING = (0.010, 0.005)
DAMPING_SHARE = 0.2  # joint damping = this share of the b dt / I < 1 bound at DESIGN_DT
DESIGN_DT = 1.0 / 300.0

FSR_THRESHOLD_N = 0.196  # 20 g: the FSRs read nothing below it (section 4.2.1)
FSR_FULL_SCALE_N = 20.0  # N at which an FSR reads 90 % of 255
PALM_FULL_SCALE_N = 8.0
PRESSURE_COUNTS = 255  # 8-bit readings (the 6811's A/D converter)
STRIPS = 4  # position-sensing strips on the palm, along x, at these palm y (m)
STRIP_Y = tuple(float(v) for v in np.linspace(-1.5, 1.5, STRIPS) * INCH)
STRIP_HALF = (PALM_LENGTH / 2 - 0.004, PALM_HALF_WIDTH / STRIPS - 0.001, 0.004)  # side by side


def _box(half, xyz) -> Shape:
    return Shape("box", tuple(half), tuple(xyz))


def _spring(joint: str, preload_stiffness: tuple[float, float]) -> JointSpring:
    """A spring whose torque at q = 0 is -preload (holding the joint at its open stop)."""
    preload, k = preload_stiffness
    return JointSpring(joint, k, 0.0, -float(np.degrees(preload / k)))


def fsr_pads(link: str, length: float, prefix: str, along: str = "x") -> list[PressurePad]:
    """Two FSRs over the palmar (+z) face of a phalanx of `length` (m): its proximal and
    distal half (`along`: the axis the phalanx runs along in its frame)."""
    pads = []
    for k, part in enumerate(("a", "b")):
        centre = [0.0, 0.0, FINGER_HALF]
        half = [FINGER_HALF, FINGER_HALF, 0.003]
        if along == "x":
            centre[0] = length * (0.25 + 0.5 * k)
            half[0] = length / 4 - 0.001
        else:  # the thumb runs along its z, its palmar face is +x
            centre = [FINGER_HALF, 0.0, length * (0.25 + 0.5 * k)]
            half = [0.003, FINGER_HALF, length / 4 - 0.001]
        pads.append(
            PressurePad(f"{prefix}_{part}", link, tuple(centre), tuple(half), FSR_FULL_SCALE_N)
        )
    return pads


def strip_pads() -> list[PressurePad]:
    """The four position-sensing strips across the palm (pads whose contacts also give the
    barycentric position along x, eq. 3.21)."""
    return [
        PressurePad(
            f"strip{k}", "palm", (PALM_LENGTH / 2, y, PALM_HALF_THICKNESS), STRIP_HALF,
            PALM_FULL_SCALE_N,
        )
        for k, y in enumerate(STRIP_Y)
    ]  # fmt: skip


def build_cog() -> HandModel:
    """Cog's hand as data (see the module docstring)."""
    links = [
        Link("mount", 0.0, (_box((0.015, 0.03, 0.02), (-0.025, 0.0, 0.0)),), "mount", "dark"),
        Link(
            "palm", 0.20,
            (_box((PALM_LENGTH / 2, PALM_HALF_WIDTH, PALM_HALF_THICKNESS),
                  (PALM_LENGTH / 2, 0.0, 0.0)),),
            "palm", "white",
        ),
    ]  # fmt: skip
    joints = [
        Joint("rig_tilt", "mount", "palm", (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), (-45.0, 45.0),
              effort=20.0)
    ]  # fmt: skip
    flex_axis = (0.0, -1.0, 0.0)  # +angle turns +x towards +z
    servos, tendons, springs, pads, fingers = [], [], [], [], []
    for name in FINGERS:
        y = FINGER_Y[name]
        for segment, length, origin, limits in (
            ("proximal", PROXIMAL_LENGTH, (PALM_LENGTH, y, 0.0), PROXIMAL_LIMITS),
            ("distal", DISTAL_LENGTH, (PROXIMAL_LENGTH, 0.0, 0.0), DISTAL_LIMITS),
        ):
            link = f"{name}_{segment}"
            parent = "palm" if segment == "proximal" else f"{name}_proximal"
            half = (length / 2 - 0.001, FINGER_HALF, FINGER_HALF)
            links.append(Link(link, PHALANX_MASS[segment], (_box(half, (length / 2, 0, 0)),),
                              name, "white", INERTIA_FLOOR))  # fmt: skip
            joints.append(Joint(link, parent, link, origin, flex_axis, limits))
            pads += fsr_pads(link, length, f"{name}_{segment}")
        servos.append(_motor(name))
        tendons.append(
            Tendon(
                f"{name}_cable", name,
                (TendonRoute(f"{name}_proximal", PULLEY_ARM),
                 TendonRoute(f"{name}_distal", PULLEY_ARM)),
                CABLE_STIFFNESS,
            )
        )  # fmt: skip
        springs += [_spring(f"{name}_proximal", PROXIMAL_SPRING),
                    _spring(f"{name}_distal", DISTAL_SPRING)]  # fmt: skip
        fingers.append(Finger(name, (name,), (), tuple(p.name for p in pads[-4:])))
    # the thumb: along its z (out of the palm) at q = 0, flexing towards +x about -y
    links.append(
        Link("thumb", PHALANX_MASS["thumb"],
             (_box((FINGER_HALF, FINGER_HALF, THUMB_LENGTH / 2 - 0.001),
                   (0.0, 0.0, THUMB_LENGTH / 2)),), "thumb", "white", INERTIA_FLOOR)
    )  # fmt: skip
    joints.append(Joint("thumb", "palm", "thumb", THUMB_BASE, (0.0, 1.0, 0.0), THUMB_LIMITS))
    pads += fsr_pads("thumb", THUMB_LENGTH, "thumb", along="z")
    servos.insert(0, _motor("thumb", THUMB_STALL_TORQUE))  # motors and cables thumb first
    tendons.insert(0, Tendon("thumb_cable", "thumb", (TendonRoute("thumb", PULLEY_ARM),),
                             CABLE_STIFFNESS))  # fmt: skip
    springs.append(_spring("thumb", THUMB_SPRING))
    fingers.insert(0, Finger("thumb", ("thumb",), (), ("thumb_a", "thumb_b")))
    pads.append(
        PressurePad(
            "palm", "palm", (PALM_LENGTH / 2, 0.0, PALM_HALF_THICKNESS),
            (PALM_LENGTH / 2, PALM_HALF_WIDTH, 0.004), PALM_FULL_SCALE_N,
        )
    )  # fmt: skip
    pads += strip_pads()
    model = HandModel(
        name=NAME, body=BodyModel(links, joints), servos=servos, tendons=tendons,
        springs=springs, pads=pads, bends=[], fingers=fingers, port_prefix="/cogHand",
        palm_centre=(PALM_LENGTH / 2, 0.0, PALM_HALF_THICKNESS),
        pressure_counts=PRESSURE_COUNTS, noise=SensorNoise(pressure_counts=0.6, bend_deg=0.0),
        open_servo_deg={s.name: MOTOR_RANGE_DEG[0] for s in servos},  # pot 0: cables slack
    )  # fmt: skip
    size_spring_damping(model, DAMPING_SHARE, DESIGN_DT)
    return model


def _motor(name: str, stall: float = STALL_TORQUE) -> Servo:
    return Servo(name, "tendon", MOTOR_RANGE_DEG, NO_LOAD_SPEED_DEG_S, stall, SPOOL_RADIUS)


FSR_NAMES = tuple(
    [f"{f}_{s}_{p}" for f in FINGERS for s in ("proximal", "distal") for p in "ab"]
    + ["thumb_a", "thumb_b", "palm"]
)
"""The 15 FSRs in port order: index, middle, ring (proximal a, b, distal a, b), thumb, palm."""
MOTORS = ("thumb", *FINGERS)
"""The four motors in port order (one per finger, thumb first)."""


def coupling_margin(model: HandModel | None = None) -> float:
    """Cable tension (N) the distal preload needs minus the most the proximal spring needs
    (at 95 deg): > 0 means the cable finishes the proximal joint before the distal one moves
    (the 3.1.1 sequence); with equal pulley arms."""
    model = model or build_cog()
    springs = {s.joint: s for s in model.springs}
    p, d = springs["middle_proximal"], springs["middle_distal"]
    need_p = p.stiffness * np.radians(PROXIMAL_LIMITS[1] - p.rest_deg) / PULLEY_ARM
    need_d = d.stiffness * np.radians(0.0 - d.rest_deg) / PULLEY_ARM
    return float(need_d - need_p)
