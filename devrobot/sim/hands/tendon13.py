"""The tendon-driven hand of seed 004 (Gómez et al.): 13 servos, elastic tendons, adaptive joints.

Counting (documented choice): the paper's "13 degrees of freedom driven by 13 servomotors"
are read as 13 actuated DoF: each servo winds one elastic tendon, and a finger's flexor and
extensor tendons each run over all its flexion joints, so 17 joints move under 13 servos
(underactuation: a finger curls proximal-first and wraps around an object by itself).
  - 5 flexors (palmar side, adaptive joint mechanism at every joint) and 5 extensors (dorsal
    side, constant arms): the ten motorActivities of the network contract / extend a finger;
  - thumb opposition and the index / little finger spread: one tendon each against a spring.
Sensors follow Table I: 5 bend sensors (0-90 deg, one per finger) and 15 pressure sensors:
1 palm, 5 fingertips, 5 on the back of the hand, 4 on the middle phalanges (not the thumb) --
20 sensors in all (the paper's sensorField has 16 units; how the controller folds 20 readings
into 16 is the controller's business, see devrobot.control).

Frames: the palm lies face up (palm frame: x from the wrist towards the fingers, y towards the
thumb, z out of the palm), fingers extended along +x; flexion turns a fingertip towards +z, the
thumb's joints turn it from the +y edge over the palm. The mount is fixed to the world; the rig
joint `rig_tilt` (about y) tilts the palm for the holding test. Inertias are those of solid
boxes; phalanges are boxes so that pads are flat faces.
"""

from __future__ import annotations

from devrobot.sim.body_model import BodyModel, Joint, Link, Shape
from devrobot.sim.hands.model import (
    AdaptiveGuide,
    BendSensor,
    Finger,
    HandModel,
    JointSpring,
    PressurePad,
    Servo,
    Tendon,
    TendonRoute,
)
from devrobot.sim.hands.tendon import size_spring_damping

NAME = "tendon13"
PALM_LENGTH = 0.090  # x, wrist to knuckles (m)
PALM_HALF_WIDTH = 0.042  # y
PALM_HALF_THICKNESS = 0.011  # z
# thenar / hypothenar ridges along the palm's sides: a sphere on the palm cannot roll away
RIDGE_HALF = (0.032, 0.005, 0.003)
RIDGE_X, RIDGE_Y = 0.050, 0.036
HEEL_HALF, HEEL_X = (0.008, 0.030, 0.0075), 0.010  # the heel of the hand at the wrist end
PHALANX_HALF_WIDTH = 0.008
INERTIA_FLOOR = 1e-5  # kg m^2 per phalanx axis (body_model.Link.inertia_floor: firm joint stops)
PHALANX_HALF_THICKNESS = 0.008
FINGERS = (  # name, y of the knuckle (m), phalanx lengths proximal -> distal (m), masses (kg)
    ("index", 0.027, (0.044, 0.026, 0.022), (0.012, 0.008, 0.008)),
    ("middle", 0.009, (0.047, 0.029, 0.023), (0.013, 0.009, 0.008)),
    ("ring", -0.009, (0.044, 0.027, 0.022), (0.012, 0.008, 0.008)),
    ("little", -0.027, (0.036, 0.022, 0.020), (0.010, 0.007, 0.007)),
)
THUMB_BASE = (0.030, PALM_HALF_WIDTH, 0.0)  # the thumb's CMC joint, palm frame (m)
THUMB = ((0.030, 0.028, 0.022), (0.012, 0.009, 0.008))  # metacarpal, proximal, distal
FLEX_LIMITS = ((0.0, 90.0), (0.0, 90.0), (0.0, 80.0))  # MCP, PIP, DIP (deg)
THUMB_LIMITS = ((0.0, 90.0), (0.0, 80.0), (0.0, 80.0))  # opposition, MCP, IP
SPREAD_LIMITS = (-15.0, 15.0)
# Joint springs (N m/rad) and their rest angles (deg, beyond the open stop): the preload they
# give at the stop grows distally, so a free finger curls proximal-first against gravity.
FLEX_SPRING = (0.006, 0.015, 0.020)
FLEX_SPRING_REST = (-15.0, -60.0, -80.0)
FLEX_GUIDES = (  # adaptive mechanism per flexion joint: lever L, rest offset x0 (m)
    AdaptiveGuide(lever=0.014, rest_offset=0.004, spring=2000.0, theta2=0.6),
    AdaptiveGuide(lever=0.011, rest_offset=0.003, spring=2000.0, theta2=0.6),
    AdaptiveGuide(lever=0.008, rest_offset=0.0025, spring=2000.0, theta2=0.6),
)
EXTENSOR_ARMS = (-0.005, -0.004, -0.003)
TENDON_STIFFNESS = 400.0  # N/m: the elastic (nylon in spring-steel guide) tendons
DAMPING_SHARE = 0.2  # joint damping = this share of the b dt / I < 1 stability bound at 300 Hz
DESIGN_DT = 1.0 / 300.0  # physics step the damping is sized for (s)
SERVO = dict(range_deg=(0.0, 240.0), speed_deg_s=300.0, stall_torque=0.15, spool_radius=0.015)
# an extensor pays out cable as the finger closes (its path shortens): its spool turns negative
EXTENSOR_SERVO = dict(SERVO, range_deg=(-100.0, 40.0))
EXTENSOR_OPEN_DEG = 5.0  # extensors just taut in the open pose
THUMB_OPPOSITION_OPEN_DEG = 31.0  # servo angle that raises the thumb about 45 deg


def _box(half: tuple[float, float, float], xyz: tuple[float, float, float]) -> Shape:
    return Shape("box", half, xyz)


def _phalanx(name: str, length: float, mass: float, part: str) -> Link:
    half = (length / 2 - 0.001, PHALANX_HALF_WIDTH, PHALANX_HALF_THICKNESS)
    return Link(name, mass, (_box(half, (length / 2, 0.0, 0.0)),), part, "white", INERTIA_FLOOR)


def build_tendon13() -> HandModel:
    """The 13-servo tendon-driven hand as data."""
    links = [
        Link("mount", 0.0, (_box((0.015, 0.03, 0.02), (-0.02, 0.0, -0.02)),), "mount", "dark"),
        Link(
            "palm", 0.25,
            (_box((PALM_LENGTH / 2, PALM_HALF_WIDTH, PALM_HALF_THICKNESS),
                  (PALM_LENGTH / 2, 0.0, 0.0)),
             *(_box(RIDGE_HALF, (RIDGE_X, side * RIDGE_Y, PALM_HALF_THICKNESS + RIDGE_HALF[2]))
               for side in (1, -1)),
             _box(HEEL_HALF, (HEEL_X, 0.0, PALM_HALF_THICKNESS + HEEL_HALF[2]))),
            "palm", "white",
        ),
    ]  # fmt: skip
    joints = [Joint("rig_tilt", "mount", "palm", (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), (-45.0, 45.0),
                    effort=20.0)]  # fmt: skip
    tendons: list[Tendon] = []
    springs: list[JointSpring] = []
    servos: list[Servo] = []
    pads: list[PressurePad] = []
    bends: list[BendSensor] = []
    fingers: list[Finger] = []
    flex_axis = (0.0, -1.0, 0.0)  # +angle turns +x towards +z

    for name, y, lengths, masses in FINGERS:
        parent = "palm"
        knuckle = (PALM_LENGTH, y, 0.0)
        if name in ("index", "little"):
            links.append(Link(f"{name}_knuckle", 0.002, (), name))
            joints.append(
                Joint(
                    f"{name}_spread",
                    "palm",
                    f"{name}_knuckle",
                    knuckle,
                    (0.0, 0.0, 1.0 if name == "index" else -1.0),
                    SPREAD_LIMITS,
                )
            )
            parent, knuckle = f"{name}_knuckle", (0.0, 0.0, 0.0)
        flex_joints = []
        for k, (segment, length, mass) in enumerate(
            zip(("proximal", "middle", "distal"), lengths, masses)
        ):
            link = f"{name}_{segment}"
            joint = f"{name}_{('mcp', 'pip', 'dip')[k]}"
            origin = knuckle if k == 0 else (lengths[k - 1], 0.0, 0.0)
            links.append(_phalanx(link, length, mass, name))
            joints.append(Joint(joint, parent, link, origin, flex_axis, FLEX_LIMITS[k]))
            flex_joints.append(joint)
            parent = link
        _finger_tendons(name, flex_joints, tendons, springs, servos)
        tip = _pad(f"{name}_tip", f"{name}_distal", lengths[2])
        middle = _pad(f"{name}_middle", f"{name}_middle", lengths[1])
        pads += [tip, middle]
        bends.append(BendSensor(f"{name}_bend", tuple(flex_joints)))
        fingers.append(Finger(name, (f"{name}_flexor",), (f"{name}_extensor",),
                              (tip.name, middle.name)))  # fmt: skip
        if name in ("index", "little"):
            servos.append(Servo(f"{name}_spread", **SERVO))
            tendons.append(Tendon(f"{name}_spread", f"{name}_spread",
                                  (TendonRoute(f"{name}_spread", 0.004),)))  # fmt: skip
            springs.append(JointSpring(f"{name}_spread", 0.05, 0.0))

    # thumb: opposition lifts it from the palm's +y edge, MCP and IP curl it over the palm
    thumb_axis = (1.0, 0.0, 0.0)  # +angle turns +y towards +z
    parent = "palm"
    thumb_joints = []
    for k, (segment, length, mass) in enumerate(zip(("metacarpal", "proximal", "distal"), *THUMB)):
        link = f"thumb_{segment}"
        joint = f"thumb_{('opposition', 'mcp', 'ip')[k]}"
        origin = THUMB_BASE if k == 0 else (0.0, THUMB[0][k - 1], 0.0)
        half = (PHALANX_HALF_WIDTH, length / 2 - 0.001, PHALANX_HALF_THICKNESS)
        links.append(
            Link(link, mass, (_box(half, (0.0, length / 2, 0.0)),), "thumb", "white", INERTIA_FLOOR)
        )
        joints.append(Joint(joint, parent, link, origin, thumb_axis, THUMB_LIMITS[k]))
        thumb_joints.append(joint)
        parent = link
    servos.append(Servo("thumb_opposition", **SERVO))
    tendons.append(
        Tendon(
            "thumb_opposition",
            "thumb_opposition",
            (TendonRoute("thumb_opposition", 0.006),),
            stiffness=2000.0,
        )
    )
    springs.append(JointSpring("thumb_opposition", 0.05, 0.0))
    _finger_tendons("thumb", thumb_joints[1:], tendons, springs, servos)
    tip_length = THUMB[0][2]  # the thumb's distal phalanx runs along its y axis
    thumb_tip = PressurePad(
        "thumb_tip", "thumb_distal", (0.0, tip_length / 2, PHALANX_HALF_THICKNESS),
        (PHALANX_HALF_WIDTH, tip_length / 2 - 0.002, 0.003),
    )  # fmt: skip
    pads.append(thumb_tip)
    bends.append(BendSensor("thumb_bend", tuple(thumb_joints[1:])))
    fingers.insert(0, Finger("thumb", ("thumb_flexor",), ("thumb_extensor",), ("thumb_tip",)))

    # palm and back of the hand: palm face up (+z), five back pads under the finger columns
    pads.append(
        PressurePad(
            "palm",
            "palm",
            (PALM_LENGTH / 2, 0.0, PALM_HALF_THICKNESS + 0.003),
            (PALM_LENGTH / 2 - 0.004, PALM_HALF_WIDTH, 0.006),
        )
    )  # ridges too
    back_y = [y for _, y, _, _ in FINGERS] + [PALM_HALF_WIDTH - 0.006]
    back_x = [0.07] * 4 + [THUMB_BASE[0]]
    back_names = [f"back_{f}" for f, *_ in FINGERS] + ["back_thumb"]
    for pad_name, x, y in zip(back_names, back_x, back_y):
        pads.append(PressurePad(pad_name, "palm", (x, y, -PALM_HALF_THICKNESS),
                                (0.018, 0.008, 0.003)))  # fmt: skip
    order = ["palm"] + [f"{f}_tip" for f in ("thumb", "index", "middle", "ring", "little")]
    order += back_names[-1:] + back_names[:-1]
    order += [f"{f}_middle" for f in ("index", "middle", "ring", "little")]
    pads.sort(key=lambda p: order.index(p.name))
    bends.sort(key=lambda b: ("thumb", "index", "middle", "ring", "little").index(b.name[:-5]))

    open_pose = {s.name: 0.0 for s in servos}
    open_pose.update({f"{f}_extensor": EXTENSOR_OPEN_DEG for f in
                      ("thumb", "index", "middle", "ring", "little")})  # fmt: skip
    open_pose["thumb_opposition"] = THUMB_OPPOSITION_OPEN_DEG
    body = BodyModel(links, joints)
    model = HandModel(
        name=NAME, body=body, servos=servos, tendons=tendons, springs=springs, pads=pads,
        bends=bends, fingers=fingers, port_prefix="/tendonHand", open_servo_deg=open_pose,
        palm_centre=(PALM_LENGTH / 2, 0.0, PALM_HALF_THICKNESS),
    )  # fmt: skip
    size_spring_damping(model, DAMPING_SHARE, DESIGN_DT)
    return model


def _finger_tendons(finger, joints, tendons, springs, servos) -> None:
    """Flexor (adaptive guides) and extensor over every flexion joint of one finger."""
    guides = FLEX_GUIDES[-len(joints) :] if finger == "thumb" else FLEX_GUIDES
    springs_k = FLEX_SPRING[-len(joints) :] if finger == "thumb" else FLEX_SPRING
    rests = FLEX_SPRING_REST[-len(joints) :] if finger == "thumb" else FLEX_SPRING_REST
    arms = EXTENSOR_ARMS[-len(joints) :] if finger == "thumb" else EXTENSOR_ARMS
    servos += [Servo(f"{finger}_flexor", **SERVO), Servo(f"{finger}_extensor", **EXTENSOR_SERVO)]
    tendons.append(Tendon(f"{finger}_flexor", f"{finger}_flexor",
                          tuple(TendonRoute(j, g.lever, g) for j, g in zip(joints, guides)),
                          TENDON_STIFFNESS))  # fmt: skip
    tendons.append(Tendon(f"{finger}_extensor", f"{finger}_extensor",
                          tuple(TendonRoute(j, a) for j, a in zip(joints, arms)),
                          TENDON_STIFFNESS))  # fmt: skip
    springs += [JointSpring(j, k, 0.0, rest) for j, k, rest in zip(joints, springs_k, rests)]


def _pad(name: str, link: str, length: float) -> PressurePad:
    """A pad over the palmar (+z) face of a phalanx of `length` (m)."""
    return PressurePad(name, link, (length / 2, 0.0, PHALANX_HALF_THICKNESS),
                       (length / 2 - 0.002, PHALANX_HALF_WIDTH, 0.003))  # fmt: skip
