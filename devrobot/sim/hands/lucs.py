"""The Lucs Haptic Hand II of seed 000 (Johnsson & Balkenius): 8 DoF, RC servos, 45 sensors.

Seed 000 section 3 / Fig. 2: three fingers, each a proximal and a distal segment, mounted
symmetrically on a triangular plastic plate; the plate sits on a wrist (a bearing and a stick
turned by an RC servo: horizontal rotation) that hangs from a lifting mechanism (a splint moved
by another RC servo). Every segment is an RC servo with a bracket and carries a sensor plate of
7 or 8 piezo-electric touch sensors on its inner side: 45 sensors in all. Here: proximal plates
8 sensors (4 rows x 2 columns), distal plates 7 (3 rows x 2 columns and one across the tip):
3 x (8 + 7) = 45.

Frames (documented choice: the paper gives no dimensions): the mount is the top of the lifting
column, fixed to the world; the hand hangs from it and grasps downwards an object standing on
the table under it (`devrobot.sim.haptic_scene`). Joint `lift` is prismatic along -z (0 = top,
travel in m downwards, driven by a rack and pinion: servo angle deg -> travel m), `wrist`
turns the plate about the vertical axis (deg), each finger's `f<k>_proximal` joint sits at a
vertex of the plate (finger k at azimuth 120 k deg) and closes it towards the axis (+ angle
swings the hanging finger inwards), `f<k>_distal` closes the distal segment the same way.
All 8 servos are position servos with the speed and torque of a standard RC servo.
"""

from __future__ import annotations

import math

from devrobot.sim.body_model import BodyModel, Joint, Link, Shape
from devrobot.sim.hands.model import Finger, HandModel, PressurePad, SensorNoise, Servo

NAME = "lucs"
N_FINGERS = 3
SEGMENTS = ("proximal", "distal")
WRIST_DROP = 0.05  # m: the wrist's stick, from the lift carriage down to the plate
PLATE_HALF_THICKNESS = 0.003  # m
FINGER_RADIUS = 0.065  # m: proximal joint axes from the wrist axis (the plate's vertices)
KNUCKLE_DROP = 0.008  # m: proximal joint axes below the plate's underside
SEGMENT_LENGTH = {"proximal": 0.055, "distal": 0.050}  # m, joint to joint / tip
SEGMENT_HALF_THICKNESS = 0.006  # m, radial (the sensor plate on the inner face)
# the proximal bracket reaches this far past the distal joint: its lower inner edge, not the
# splayed distal segment's upper corner, is what a closing finger presses on an object with
PROXIMAL_OVERHANG = 0.005  # m
SEGMENT_HALF_WIDTH = 0.010  # m, tangential
SEGMENT_MASS = {"proximal": 0.055, "distal": 0.045}  # kg: an RC servo (45 g) + bracket
SEGMENT_LIMITS = {"proximal": (-10.0, 80.0), "distal": (-45.0, 90.0)}  # deg
# the open hand: distal segments splayed outwards, so that a closing proximal segment meets an
# object before its fingertip does and the hand can wrap it
OPEN_DEG = {"proximal": 0.0, "distal": -40.0}
LIFT_TRAVEL = 0.17  # m
LIFT_PINION = 0.055  # m: 180 deg of the lift servo = 0.173 m of travel
WRIST_LIMITS = (-90.0, 90.0)  # deg
INERTIA_FLOOR = 1e-5  # kg m^2 (body_model.Link.inertia_floor: firm joint stops)
# A standard RC servo (HS-422-like at 6 V): 0.16 s / 60 deg, 4.1 kg cm; the lift a stronger one
FINGER_SERVO = dict(kind="position", speed_deg_s=375.0, stall_torque=0.40, position_gain=0.3)
# the proximal segment carries the distal one and takes its reaction: a stronger servo
# (HS-645-like, 9.6 kg cm), so that a closing distal segment does not back-drive it
PROXIMAL_SERVO = dict(FINGER_SERVO, stall_torque=0.94)
WRIST_SERVO = dict(kind="position", speed_deg_s=300.0, stall_torque=0.60, position_gain=0.3)
LIFT_SERVO = dict(kind="position", speed_deg_s=250.0, stall_torque=0.94, position_gain=0.3,
                  pinion_radius=LIFT_PINION)  # fmt: skip
# sensor plates: rows from the segment's joint towards its end, 2 columns (-y, +y)
ROWS = {"proximal": 4, "distal": 3}
# Sensor full scale (N at 90 % of the 10-bit range, `Hand.pressure_counts`): the largest force
# a segment squeezes an object with, so that a grasp's readings stay graded (seed 000 Fig. 3)
# instead of saturating. The strongest servo (the proximal one, 0.94 N m stall) pressing at
# mid-segment (0.0275 m from its joint) pushes 0.94 / 0.0275 = 34 N; measured grasps (clamped
# objects, 6 objects x 9 grasps) end with 7-30 N on a segment's plate and peaks of ~22 N on one
# contact. (The first value, 4 N, put the 2-4 lit sensors of a grasp at ~990 counts.)
PAD_FULL_SCALE = PROXIMAL_SERVO["stall_torque"] / (SEGMENT_LENGTH["proximal"] / 2)  # 34.2 N
# The sensor plate's elastic cover spreads each contact over neighbouring sensors
# (`HandModel.pad_spread_m`, SPEC 2.2): sigma = one sensor pitch across the plate (2 columns on
# a 20 mm wide segment: 10 mm; along it the pitch is 12-14 mm). PyBullet touches a convex object
# at 1-2 points: with the spread a contact lights its sensor and, graded, its neighbours
# (weight 0.8-0.9 at the next sensor, ~0.1 two rows away, ~0 at the plate's far end).
PAD_SPREAD = 0.010  # m
# The Grasping Module's stop threshold (`HapticGraspConfig.threshold_counts`, 350 counts summed
# over a plate) stays: with this full scale it is 2.0 N on one sensor, ~1.4 N spread over six,
# while a closing segment's plate carries 8-19 N at the first control step in contact
# (measured on block-1, boccia, cylinder), so segments still stop at contact.
PAD_MARGIN = 0.0015  # m
PRESSURE_NOISE = 3.0  # counts (1 sd)


def finger_names() -> list[str]:
    return [f"f{k}" for k in range(N_FINGERS)]


def segment_names() -> list[str]:
    """The six finger segments (= their joints and servos), proximal then distal per finger."""
    return [f"{f}_{s}" for f in finger_names() for s in SEGMENTS]


def _box(half: tuple[float, float, float], xyz: tuple[float, float, float],
         rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Shape:  # fmt: skip
    return Shape("box", half, xyz, rpy)


def _extent(segment: str) -> float:
    """Length (m) of a segment's bracket from its joint (the proximal one overhangs)."""
    return SEGMENT_LENGTH[segment] + (PROXIMAL_OVERHANG if segment == "proximal" else 0.0)


def _segment_pads(finger: str, segment: str) -> list[PressurePad]:
    """The sensor plate of one segment: pads on its inner (-x) face, numbered row by row from
    the joint, column -y first; the distal plate's last sensor spans the tip."""
    length = _extent(segment)
    usable = length - 0.003
    rows = ROWS[segment] + (1 if segment == "distal" else 0)
    pitch = usable / rows
    half_z = pitch / 2 - 0.0005
    x = -SEGMENT_HALF_THICKNESS
    pads = []
    for r in range(rows):
        z = -(0.002 + pitch * (r + 0.5))
        if segment == "distal" and r == rows - 1:  # the tip sensor, across the width
            columns = [(0.0, SEGMENT_HALF_WIDTH - 0.001)]
        else:
            half_y = SEGMENT_HALF_WIDTH / 2 - 0.0005
            columns = [(-SEGMENT_HALF_WIDTH / 2, half_y), (SEGMENT_HALF_WIDTH / 2, half_y)]
        for y, half_y in columns:
            pads.append(
                PressurePad(
                    f"{finger}_{segment}_{len(pads)}",
                    f"{finger}_{segment}",
                    (x, y, z),
                    (0.002, half_y, half_z),
                    full_scale=PAD_FULL_SCALE,
                    margin=PAD_MARGIN,
                )  # fmt: skip
            )
    return pads


def build_lucs() -> HandModel:
    """The Lucs Haptic Hand II as data."""
    links = [
        Link("mount", 0.0, (_box((0.02, 0.02, 0.03), (0.0, 0.0, 0.04)),), "mount", "dark"),
        Link("carriage", 0.15,
             (_box((0.015, 0.015, 0.012), (0.0, 0.0, 0.0)),
              _box((0.004, 0.004, WRIST_DROP / 2 - 0.006), (0.0, 0.0, -WRIST_DROP / 2))),
             "lift", "dark"),
    ]  # fmt: skip
    # the triangular plate: a hub and three spokes out to the vertices (boxes only in URDF)
    spokes = []
    for k in range(N_FINGERS):
        azimuth = 2 * math.pi * k / N_FINGERS
        mid = FINGER_RADIUS / 2
        spokes.append(_box((FINGER_RADIUS / 2 + 0.008, 0.012, PLATE_HALF_THICKNESS),
                           (mid * math.cos(azimuth), mid * math.sin(azimuth), 0.0),
                           (0.0, 0.0, azimuth)))  # fmt: skip
    links.append(
        Link("plate", 0.08, (_box((0.02, 0.02, PLATE_HALF_THICKNESS), (0.0, 0.0, 0.0)), *spokes),
             "plate", "white", INERTIA_FLOOR)
    )  # fmt: skip
    joints = [
        Joint("lift", "mount", "carriage", (0.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, LIFT_TRAVEL),
              effort=20.0, velocity_deg=0.25, kind="prismatic"),
        Joint("wrist", "carriage", "plate", (0.0, 0.0, -WRIST_DROP), (0.0, 0.0, 1.0),
              WRIST_LIMITS, effort=0.6, velocity_deg=300.0),
    ]  # fmt: skip
    servos = [
        Servo("lift", range_deg=(0.0, math.degrees(LIFT_TRAVEL / LIFT_PINION)), joint="lift",
              **LIFT_SERVO),
        Servo("wrist", range_deg=WRIST_LIMITS, joint="wrist", **WRIST_SERVO),
    ]  # fmt: skip
    pads: list[PressurePad] = []
    fingers: list[Finger] = []
    for k, finger in enumerate(finger_names()):
        azimuth = 2 * math.pi * k / N_FINGERS
        parent = "plate"
        origin = (FINGER_RADIUS * math.cos(azimuth), FINGER_RADIUS * math.sin(azimuth),
                  -PLATE_HALF_THICKNESS - KNUCKLE_DROP)  # fmt: skip
        rpy = (0.0, 0.0, azimuth)  # the finger's x points outwards, radially
        finger_pads: list[str] = []
        for segment in SEGMENTS:
            name = f"{finger}_{segment}"
            length = SEGMENT_LENGTH[segment]
            extent = _extent(segment)
            half = (SEGMENT_HALF_THICKNESS, SEGMENT_HALF_WIDTH, extent / 2 - 0.001)
            links.append(Link(name, SEGMENT_MASS[segment], (_box(half, (0.0, 0.0, -extent / 2)),),
                              finger, "white", INERTIA_FLOOR))  # fmt: skip
            # +angle about y swings the hanging segment (-z) towards -x: inwards
            joints.append(
                Joint(
                    name,
                    parent,
                    name,
                    origin,
                    (0.0, 1.0, 0.0),
                    SEGMENT_LIMITS[segment],
                    rpy,
                    effort=0.94,
                    velocity_deg=375.0,
                )
            )
            kind = PROXIMAL_SERVO if segment == "proximal" else FINGER_SERVO
            servos.append(Servo(name, range_deg=SEGMENT_LIMITS[segment], joint=name, **kind))
            segment_pads = _segment_pads(finger, segment)
            pads += segment_pads
            finger_pads += [p.name for p in segment_pads]
            parent, origin, rpy = name, (0.0, 0.0, -length), (0.0, 0.0, 0.0)
        fingers.append(Finger(finger, (f"{finger}_proximal", f"{finger}_distal"), (),
                              tuple(finger_pads)))  # fmt: skip
    return HandModel(
        name=NAME, body=BodyModel(links, joints), servos=servos, pads=pads, fingers=fingers,
        port_prefix="/lucsHand", palm_link="plate",
        palm_centre=(0.0, 0.0, -PLATE_HALF_THICKNESS), tilt_joint="",
        noise=SensorNoise(pressure_counts=PRESSURE_NOISE), pad_spread_m=PAD_SPREAD,
        open_servo_deg={"lift": 0.0, "wrist": 0.0,
                        **{f"{f}_{s}": OPEN_DEG[s] for f in finger_names() for s in SEGMENTS}},
    )  # fmt: skip


def segment_pads(model: HandModel) -> dict[str, list[int]]:
    """Pad indices (model order) of each finger segment, in `segment_names()` order."""
    out: dict[str, list[int]] = {name: [] for name in segment_names()}
    for i, pad in enumerate(model.pads):
        out[pad.link].append(i)
    return out
