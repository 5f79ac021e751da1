"""The iCub-like torso as data: links, collision shapes, joints and motor couplings.

This module describes the robot once and writes `urdf/icub_torso.urdf` from that description
(`python -m devrobot.sim.body_model` regenerates it; a test checks the committed file matches).
No pybullet here: the skin layout and the offline pipeline read the same description.

Frames: world z up, x forward, y to the robot's left; lengths in metres; joint origins and
axes in the parent link frame. The left arm is described; the right arm is its mirror image in
the x-z plane (positions y -> -y, rotation axes (ax, ay, az) -> (-ax, ay, -az), rpy (r, p, y) ->
(-r, p, -y)), so the same motor angle moves both arms symmetrically and both share the iCub
limits. Lengths follow the public iKin left-arm parameters (SPEC 2.1): upper arm 0.15228,
forearm 0.1413, wrist to palm 0.0625, shoulder 0.10774 off the torso yaw axis (+ capsule
clearance).
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from devrobot.icub import ARM_MOTORS, ICUBSIM_ARM_LIMITS, ICUBSIM_TORSO_LIMITS, SIDES, TORSO_MOTORS

UPPER_ARM_LENGTH = 0.15228
FOREARM_LENGTH = 0.1413
WRIST_TO_PALM = 0.0625
SHOULDER_OFFSET_Y = 0.10774 + 0.006  # iKin D plus clearance for the arm capsule
SHOULDER_HEIGHT = 0.235  # above the torso yaw frame

UPPER_ARM_RADIUS = 0.026
FOREARM_RADIUS = 0.025
FOREARM_CYLINDER = (-0.022, -0.128)  # z range of the forearm capsule's cylinder, forearm frame
PALM_HALF_EXTENTS = (0.026, 0.011, 0.030)  # x (across), y (thickness), z (length)
PALM_CENTRE_Z = -0.035
FINGER_RADIUS = 0.0075

# (name, base x in hand frame, phalanx lengths proximal->distal)
FINGERS: tuple[tuple[str, float, tuple[float, float, float]], ...] = (
    ("index", 0.0185, (0.024, 0.018, 0.016)),
    ("middle", 0.0062, (0.026, 0.020, 0.017)),
    ("ring", -0.0062, (0.024, 0.018, 0.016)),
    ("little", -0.0185, (0.020, 0.015, 0.014)),
)
THUMB_PHALANGES = (0.022, 0.018, 0.016)


@dataclass(frozen=True)
class Shape:
    """A collision (and visual) primitive in its link frame."""

    kind: str  # "box", "capsule" or "sphere"
    size: tuple[float, ...]  # box: half extents; capsule: (radius, cylinder length); sphere: (r,)
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Link:
    name: str
    mass: float
    shapes: tuple[Shape, ...] = ()
    part: str = ""  # body part for contact bookkeeping: torso, head, left_upper_arm, left_hand...
    colour: str = "white"
    # smallest principal inertia written (kg m^2): PyBullet's joint stops go soft on lighter
    # links (a hand's phalanx of 8 g yields 14 deg to 0.01 N m; 1e-5 holds it within 0.01 deg)
    inertia_floor: float = 0.0


@dataclass(frozen=True)
class Joint:
    """A joint: `kind` "revolute" (limits in degrees, velocity deg/s) or "prismatic" (a slide
    along `axis`: limits in metres, velocity m/s, written as they are). Limits (0, 0): fixed."""

    name: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    axis: tuple[float, float, float]
    limits_deg: tuple[float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    effort: float = 5.0  # N m
    velocity_deg: float = 100.0  # deg/s (prismatic: m/s)
    kind: str = "revolute"

    def __post_init__(self) -> None:
        if self.kind not in JOINT_KINDS:
            raise ValueError(f"joint {self.name!r}: kind must be one of {JOINT_KINDS}")


JOINT_KINDS = ("revolute", "prismatic")


@dataclass(frozen=True)
class MotorCoupling:
    """joint angle = gain * motor angle for every (joint, gain) a motor drives."""

    motor: str  # e.g. "left_index_distal"
    joints: tuple[tuple[str, float], ...]


@dataclass
class BodyModel:
    links: list[Link] = field(default_factory=list)
    joints: list[Joint] = field(default_factory=list)
    couplings: list[MotorCoupling] = field(default_factory=list)

    def link(self, name: str) -> Link:
        return next(link for link in self.links if link.name == name)

    def parent_of(self, link_name: str) -> str | None:
        for joint in self.joints:
            if joint.child == link_name:
                return joint.parent
        return None


def _mirror_xyz(v: tuple[float, float, float]) -> tuple[float, float, float]:
    return (v[0], -v[1], v[2])


def _mirror_axis(v: tuple[float, float, float]) -> tuple[float, float, float]:
    return (-v[0], v[1], -v[2])


def _mirror_rpy(v: tuple[float, float, float]) -> tuple[float, float, float]:
    return (-v[0], v[1], -v[2])


def _mirror_name(name: str) -> str:
    return "right_" + name[len("left_") :] if name.startswith("left_") else name


def _mirror_shape(s: Shape) -> Shape:
    return Shape(s.kind, s.size, _mirror_xyz(s.xyz), _mirror_rpy(s.rpy))


def _capsule_down(radius: float, start: float, end: float) -> Shape:
    """Capsule whose cylinder spans z in [end, start] (end < start) along the link's -z axis."""
    return Shape("capsule", (radius, start - end), (0.0, 0.0, (start + end) / 2))


def _left_arm() -> tuple[list[Link], list[Joint], list[MotorCoupling]]:
    links: list[Link] = []
    joints: list[Joint] = []
    couplings: list[MotorCoupling] = []
    lim = {m: tuple(ICUBSIM_ARM_LIMITS[i]) for i, m in enumerate(ARM_MOTORS)}

    def add_link(name, mass, shapes=(), part="", colour="white"):
        links.append(Link(f"left_{name}", mass, tuple(shapes), part and f"left_{part}", colour))

    def add_joint(name, parent, child, xyz, axis, limits, rpy=(0.0, 0.0, 0.0), **kw):
        parent_name = parent if parent == "chest" else f"left_{parent}"
        joints.append(
            Joint(f"left_{name}", parent_name, f"left_{child}", xyz, axis, limits, rpy, **kw)
        )

    def add_phalanx(name: str, length: float, tip: bool) -> str:
        """A finger segment along -z; the distal one (tip) carries a skin chip."""
        end = -length + (0.0 if tip else 0.002)  # small gap to the next phalanx
        shape = _capsule_down(FINGER_RADIUS, -FINGER_RADIUS, end)
        add_link(name, 0.008, [shape], "hand", "skin" if tip else "white")
        return name

    def couple(motor, *joint_gains):
        couplings.append(
            MotorCoupling(f"left_{motor}", tuple((f"left_{j}", g) for j, g in joint_gains))
        )

    # Shoulder (3 motors), upper arm, elbow, forearm, wrist (3 motors), palm.
    add_link("shoulder_1", 0.05)
    add_link("shoulder_2", 0.05)
    add_link(
        "upper_arm",
        0.55,
        [_capsule_down(UPPER_ARM_RADIUS, -0.03, -UPPER_ARM_LENGTH + 0.01)],
        "upper_arm",
    )
    add_link("forearm", 0.45, [_capsule_down(FOREARM_RADIUS, *FOREARM_CYLINDER)], "forearm", "skin")
    add_link("wrist_1", 0.02)
    add_link("wrist_2", 0.02)
    add_link(
        "hand",
        0.15,
        [Shape("box", PALM_HALF_EXTENTS, (0.0, 0.0, PALM_CENTRE_Z))],
        "hand",
        "skin",
    )
    # Efforts (N m) a few times the gravity load (shoulder ~2.4, elbow ~0.9 N m with the arm
    # horizontal): enough to track targets, weak enough that a blocked arm presses with a
    # modest force instead of crushing the fingers through their joint limits.
    big = dict(effort=8.0, velocity_deg=100.0)
    wrist = dict(effort=3.0, velocity_deg=120.0)
    add_joint(
        "shoulder_pitch", "chest", "shoulder_1", (0.0, SHOULDER_OFFSET_Y, SHOULDER_HEIGHT),
        (0, 1, 0), lim["shoulder_pitch"], **big,
    )  # fmt: skip
    add_joint("shoulder_roll", "shoulder_1", "shoulder_2", (0, 0, 0), (1, 0, 0),
              lim["shoulder_roll"], **big)  # fmt: skip
    add_joint("shoulder_yaw", "shoulder_2", "upper_arm", (0, 0, 0), (0, 0, -1),
              lim["shoulder_yaw"], **big)  # fmt: skip
    add_joint("elbow", "upper_arm", "forearm", (0, 0, -UPPER_ARM_LENGTH), (0, -1, 0),
              lim["elbow"], **big)  # fmt: skip
    add_joint("wrist_prosup", "forearm", "wrist_1", (0, 0, -FOREARM_LENGTH), (0, 0, 1),
              lim["wrist_prosup"], **wrist)  # fmt: skip
    add_joint("wrist_pitch", "wrist_1", "wrist_2", (0, 0, 0), (1, 0, 0), lim["wrist_pitch"],
              **wrist)  # fmt: skip
    add_joint("wrist_yaw", "wrist_2", "hand", (0, 0, 0), (0, 1, 0), lim["wrist_yaw"], **wrist)
    for motor in ARM_MOTORS[:7]:
        couple(motor, (motor, 1.0))

    fingers = dict(effort=0.6, velocity_deg=200.0)
    palm_bottom = PALM_CENTRE_Z - PALM_HALF_EXTENTS[2]
    # Fingers: adduction link, then three phalanges along -z flexing toward the palm side (-y).
    spread_gain = {"index": 1 / 3, "middle": 0.0, "ring": -1 / 6, "little": -1 / 3}
    for finger, base_x, lengths in FINGERS:
        add_link(f"{finger}_base", 0.005)
        add_joint(
            f"{finger}_abduction", "hand", f"{finger}_base", (base_x, 0.0, palm_bottom), (0, -1, 0),
            (0.0, 60.0 * abs(spread_gain[finger])) if spread_gain[finger] >= 0
            else (60.0 * spread_gain[finger], 0.0), **fingers,
        )  # fmt: skip
        parent = f"{finger}_base"
        for k, length in enumerate(lengths):
            child = add_phalanx(f"{finger}_{k + 1}", length, tip=k == 2)
            offset = 0.0 if k == 0 else -lengths[k - 1]
            span = 90.0
            add_joint(f"{finger}_flex_{k + 1}", parent, child, (0.0, 0.0, offset), (-1, 0, 0),
                      (0.0, span), **fingers)  # fmt: skip
            parent = child
    couple("hand_finger", *((f"{f}_abduction", g) for f, g in spread_gain.items()))
    couple("index_proximal", ("index_flex_1", 1.0))
    couple("index_distal", ("index_flex_2", 0.5), ("index_flex_3", 0.5))
    couple("middle_proximal", ("middle_flex_1", 1.0))
    couple("middle_distal", ("middle_flex_2", 0.5), ("middle_flex_3", 0.5))
    couple("pinky", *((f"{f}_flex_{k}", 1 / 3) for f in ("ring", "little") for k in (1, 2, 3)))

    # Thumb: opposition about the palm's long axis, then three phalanges. At zero the thumb
    # points out of the index side of the palm (+x) and down (-z); opposition swings it in
    # front of the palm (-y side).
    add_link("thumb_base", 0.01)
    thumb_root = (PALM_HALF_EXTENTS[0] - 0.002, -0.004, PALM_CENTRE_Z + 0.012)
    add_joint("thumb_oppose", "hand", "thumb_base", thumb_root, (0, 0, 1),
              lim["thumb_oppose"], **fingers)  # fmt: skip
    parent = "thumb_base"
    for k, length in enumerate(THUMB_PHALANGES):
        child = add_phalanx(f"thumb_{k + 1}", length, tip=k == 2)
        if k == 0:
            # Thumb frame: -z points out along the thumb (45 deg between +x and -z).
            xyz, rpy, limits = (0.008, 0.0, 0.0), (0.0, -math.pi / 4, 0.0), lim["thumb_proximal"]
        else:
            xyz, rpy, limits = (0.0, 0.0, -THUMB_PHALANGES[k - 1]), (0.0, 0.0, 0.0), (0.0, 90.0)
        add_joint(f"thumb_flex_{k + 1}", parent, child, xyz, (-1, 0, 0), limits, rpy, **fingers)
        parent = child
    couple("thumb_oppose", ("thumb_oppose", 1.0))
    couple("thumb_proximal", ("thumb_flex_1", 1.0))
    couple("thumb_distal", ("thumb_flex_2", 0.5), ("thumb_flex_3", 0.5))
    return links, joints, couplings


def build_body_model() -> BodyModel:
    """The whole robot: fixed base, 3 torso joints, chest + head, two arms with hands."""
    model = BodyModel()
    model.links += [
        Link("base_link", 0.0, (Shape("box", (0.05, 0.07, 0.04), (0.0, 0.0, -0.05)),), "torso"),
        Link("torso_1", 0.1),
        Link("torso_2", 0.1),
        Link(
            "chest",
            3.0,
            (
                Shape("box", (0.05, 0.072, 0.11), (0.0, 0.0, 0.125)),
                Shape("capsule", (0.03, 0.05), (0.0, 0.0, 0.285)),  # neck
            ),
            "torso",
        ),
        Link("head", 0.8, (Shape("sphere", (0.065,), (0.0, 0.0, 0.0)),), "head"),
    ]
    trunk = dict(effort=60.0, velocity_deg=60.0)
    tl = {m: tuple(ICUBSIM_TORSO_LIMITS[i]) for i, m in enumerate(TORSO_MOTORS)}
    model.joints += [
        Joint(
            "torso_pitch", "base_link", "torso_1", (0, 0, 0), (0, 1, 0), tl["torso_pitch"], **trunk
        ),  # fmt: skip
        Joint("torso_roll", "torso_1", "torso_2", (0, 0, 0), (1, 0, 0), tl["torso_roll"], **trunk),
        Joint("torso_yaw", "torso_2", "chest", (0, 0, 0), (0, 0, 1), tl["torso_yaw"], **trunk),
        Joint("neck_fixed", "chest", "head", (0.0, 0.0, 0.38), (0, 0, 1), (0.0, 0.0)),
    ]
    model.couplings += [MotorCoupling(m, ((m, 1.0),)) for m in TORSO_MOTORS]
    links, joints, couplings = _left_arm()
    model.links += links
    model.joints += joints
    model.couplings += couplings
    for link in links:
        model.links.append(
            Link(
                _mirror_name(link.name),
                link.mass,
                tuple(_mirror_shape(s) for s in link.shapes),
                _mirror_name(link.part),
                link.colour,
            )
        )
    for j in joints:
        model.joints.append(
            Joint(
                _mirror_name(j.name),
                _mirror_name(j.parent),
                _mirror_name(j.child),
                _mirror_xyz(j.xyz),
                _mirror_axis(j.axis),
                j.limits_deg,
                _mirror_rpy(j.rpy),
                j.effort,
                j.velocity_deg,
            )
        )
    for c in couplings:
        model.couplings.append(
            MotorCoupling(_mirror_name(c.motor), tuple((_mirror_name(n), g) for n, g in c.joints))
        )
    return model


def arm_motor_names(side: str) -> list[str]:
    """The 16 motor names of one arm in iCub port order, e.g. 'left_shoulder_pitch'."""
    if side not in SIDES:
        raise ValueError(f"side must be one of {SIDES}, got {side!r}")
    return [f"{side}_{m}" for m in ARM_MOTORS]


def all_motor_names() -> list[str]:
    """Torso (yaw, roll, pitch), then left arm, then right arm: 35 motors."""
    return list(TORSO_MOTORS) + arm_motor_names("left") + arm_motor_names("right")


# ---------------------------------------------------------------------------------------------
# URDF writing

_COLOURS = {
    "white": "0.9 0.9 0.88 1",
    "skin": "0.35 0.55 0.85 1",
    "dark": "0.25 0.25 0.28 1",
    "pad": "0.85 0.35 0.25 1",
}


def _fmt(values, digits: int = 6) -> str:
    return " ".join(f"{v:.{digits}g}" for v in values)


def link_inertia(link: Link) -> tuple[float, float, float]:
    """The diagonal inertia (kg m^2) written for `link`: its first shape's, at least its floor."""
    return tuple(max(i, link.inertia_floor) for i in _inertia(link.mass, link.shapes))


def _inertia(mass: float, shapes: tuple[Shape, ...]) -> tuple[float, float, float]:
    """Diagonal inertia (kg m^2) of a solid box/capsule/sphere about its centre, or a small one."""
    if not shapes or mass <= 0:
        return (1e-5, 1e-5, 1e-5)
    s = shapes[0]
    if s.kind == "box":
        x, y, z = (2 * h for h in s.size)
        return (
            mass * (y * y + z * z) / 12,
            mass * (x * x + z * z) / 12,
            mass * (x * x + y * y) / 12,
        )
    if s.kind == "capsule":
        r, length = s.size
        h = length + 2 * r
        ixx = mass * (3 * r * r + h * h) / 12
        return (ixx, ixx, mass * r * r / 2)
    r = s.size[0]
    i = 2 * mass * r * r / 5
    return (i, i, i)


def _geometry_xml(s: Shape) -> str:
    if s.kind == "box":
        return f'<box size="{_fmt(2 * h for h in s.size)}"/>'
    if s.kind == "capsule":
        return f'<capsule radius="{s.size[0]:.6g}" length="{s.size[1]:.6g}"/>'
    return f'<sphere radius="{s.size[0]:.6g}"/>'


def rpy_to_matrix(rpy) -> np.ndarray:
    """URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_to_rpy(rot: np.ndarray) -> tuple[float, float, float]:
    """Inverse of `rpy_to_matrix` (pitch in [-pi/2, pi/2])."""
    pitch = float(np.arcsin(np.clip(-rot[2, 0], -1.0, 1.0)))
    if abs(rot[2, 0]) < 1.0 - 1e-9:
        roll = float(np.arctan2(rot[2, 1], rot[2, 2]))
        yaw = float(np.arctan2(rot[1, 0], rot[0, 0]))
    else:  # gimbal lock: put everything into yaw
        roll = 0.0
        yaw = float(np.arctan2(-rot[0, 1], rot[1, 1]))
    return (roll, pitch, yaw)


def axis_angle_matrix(axis, angle: float) -> np.ndarray:
    """Rotation matrix about a unit `axis` by `angle` radians (Rodrigues)."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)


def joint_transform(joint: Joint, angle: float) -> np.ndarray:
    """4x4 pose of the child link frame in the parent link frame at `angle` radians (a
    prismatic joint: `angle` is its travel in metres along its axis)."""
    t = np.eye(4)
    if joint.kind == "prismatic":
        t[:3, :3] = rpy_to_matrix(joint.rpy)
        axis = np.asarray(joint.axis, dtype=float) / np.linalg.norm(joint.axis)
        t[:3, 3] = np.asarray(joint.xyz) + t[:3, :3] @ axis * angle
        return t
    t[:3, :3] = rpy_to_matrix(joint.rpy) @ axis_angle_matrix(joint.axis, angle)
    t[:3, 3] = joint.xyz
    return t


def subtree_inertia(model: BodyModel, joint: Joint) -> float:
    """Moment of inertia (kg m^2) about `joint`'s axis of everything it moves, at zero pose."""
    children: dict[str, list[Joint]] = {}
    for j in model.joints:
        children.setdefault(j.parent, []).append(j)
    axis = np.asarray(joint.axis, dtype=float)
    axis /= np.linalg.norm(axis)
    total = 0.0
    stack = [(joint.child, np.eye(4))]  # link name, pose in the joint's (child) frame
    while stack:
        name, pose = stack.pop()
        link = model.link(name)
        if link.mass > 0:
            com = pose[:3, :3] @ np.asarray(link.shapes[0].xyz if link.shapes else (0, 0, 0))
            com = com + pose[:3, 3]
            r_perp = com - axis * (com @ axis)
            total += link.mass * float(r_perp @ r_perp) + min(link_inertia(link))
        for j in children.get(name, []):
            stack.append((j.child, pose @ joint_transform(j, 0.0)))
    return total


def joint_damping(model: BodyModel, joint: Joint, physics_dt: float = 1.0 / 240.0) -> float:
    """Viscous joint damping (N m s/rad): 0.05, or less where b dt / I < 0.25 requires it.

    Explicit damping limit-cycles or explodes once b dt / I >= 1 (SPEC 2.4); light finger
    phalanges need far less damping than the arm.
    """
    return min(0.05, 0.25 * subtree_inertia(model, joint) / physics_dt)


def link_pose_in(
    model: BodyModel, link: str, ancestor: str, angles: dict[str, float] | None = None
) -> np.ndarray:
    """4x4 pose of `link`'s frame in `ancestor`'s frame, joints at `angles` (rad, default 0)."""
    angles = angles or {}
    joint_to_child = {j.child: j for j in model.joints}
    pose = np.eye(4)
    name = link
    while name != ancestor:
        if name not in joint_to_child:
            raise ValueError(f"{ancestor!r} is not an ancestor of {link!r}")
        joint = joint_to_child[name]
        pose = joint_transform(joint, angles.get(joint.name, 0.0)) @ pose
        name = joint.parent
    return pose


def joint_angles_for(model: BodyModel, motors_deg: dict[str, float]) -> dict[str, float]:
    """Link-joint angles (rad) that the couplings give for motor angles (deg, by motor name)."""
    angles: dict[str, float] = {}
    for coupling in model.couplings:
        if coupling.motor in motors_deg:
            for joint, gain in coupling.joints:
                angles[joint] = gain * math.radians(motors_deg[coupling.motor])
    return angles


def to_urdf(
    model: BodyModel,
    locked_joints: dict[str, float] | None = None,
    robot_name: str = "devrobot_icub_torso",
    damping: Callable[[BodyModel, Joint], float] | None = None,
) -> str:
    """URDF text for the model (revolute joints in radians, limits from degrees).

    `locked_joints` maps joint names to angles (radians): those joints are written as fixed
    joints frozen at that angle, so PyBullet can merge their links into the parent
    (URDF_MERGE_FIXED_LINKS) and simulate far fewer bodies. `damping(model, joint)` gives each
    revolute joint's URDF damping (N m s/rad; default `joint_damping`); the hands apply their
    joint damping themselves (devrobot.sim.hands.tendon) and write 0 here.
    """
    locked = locked_joints or {}
    damping = damping or joint_damping
    out = ['<?xml version="1.0"?>', f'<robot name="{robot_name}">']
    out += [
        f'  <material name="{name}"><color rgba="{rgba}"/></material>'
        for name, rgba in _COLOURS.items()
    ]
    for link in model.links:
        out.append(f'  <link name="{link.name}">')
        com = link.shapes[0].xyz if link.shapes else (0.0, 0.0, 0.0)
        ixx, iyy, izz = link_inertia(link)
        out.append(
            f'    <inertial><origin xyz="{_fmt(com)}" rpy="0 0 0"/><mass value="{link.mass:.6g}"/>'
            f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>'
            "</inertial>"
        )
        for s in link.shapes:
            origin = f'<origin xyz="{_fmt(s.xyz)}" rpy="{_fmt(s.rpy)}"/>'
            geometry = f"<geometry>{_geometry_xml(s)}</geometry>"
            out.append(f'    <visual>{origin}{geometry}<material name="{link.colour}"/></visual>')
            out.append(f"    <collision>{origin}{geometry}</collision>")
        out.append("  </link>")
    for j in model.joints:
        fixed = j.limits_deg[0] == j.limits_deg[1] == 0.0 or j.name in locked
        rpy = j.rpy
        if j.name in locked:
            rpy = matrix_to_rpy(joint_transform(j, locked[j.name])[:3, :3])
        out.append(f'  <joint name="{j.name}" type="{"fixed" if fixed else j.kind}">')
        out.append(f'    <parent link="{j.parent}"/><child link="{j.child}"/>')
        out.append(f'    <origin xyz="{_fmt(j.xyz)}" rpy="{_fmt(rpy, 9)}"/>')
        if not fixed:
            prismatic = j.kind == "prismatic"  # limits in m, velocity in m/s: as they are
            lo, hi = j.limits_deg if prismatic else np.radians(j.limits_deg)
            velocity = j.velocity_deg if prismatic else math.radians(j.velocity_deg)
            out.append(f'    <axis xyz="{_fmt(j.axis)}"/>')
            out.append(
                f'    <limit lower="{lo:.8f}" upper="{hi:.8f}" effort="{j.effort:.6g}" '
                f'velocity="{velocity:.6g}"/>'
            )
            out.append(f'    <dynamics damping="{damping(model, j):.6g}" friction="0.0"/>')
        out.append("  </joint>")
    out.append("</robot>")
    return "\n".join(out) + "\n"


REPO_URDF = Path(__file__).resolve().parents[2] / "urdf" / "icub_torso.urdf"


def urdf_path(locked_joints: dict[str, float] | None = None) -> Path:
    """A URDF file for the robot: the repository copy when nothing is locked and it exists,
    else a generated copy in a cache folder keyed by the text's hash."""
    if not locked_joints and REPO_URDF.exists():
        return REPO_URDF
    text = to_urdf(build_body_model(), locked_joints)
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    cache = Path(tempfile.gettempdir()) / "devrobot-urdf" / f"icub_torso_{digest}.urdf"
    if not cache.exists():
        cache.parent.mkdir(parents=True, exist_ok=True)
        tmp = cache.with_name(f".{cache.name}.{os.getpid()}.tmp")
        tmp.write_text(text)
        os.replace(tmp, cache)
    return cache


if __name__ == "__main__":
    REPO_URDF.parent.mkdir(parents=True, exist_ok=True)
    REPO_URDF.write_text(to_urdf(build_body_model()))
    print(f"wrote {REPO_URDF}")
