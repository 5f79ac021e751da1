"""The objects and helpers of seed 003's two live tasks, on top of a PyBullet world.

Handover (the paper's Fig. 11b): the hand holds an **egg** (``EGG``: the library's "egg", a
sphere of 45 mm diameter and 40 g: an egg is 43-45 mm across and 55-60 mm long; a sphere of its
width keeps a convex contact PyBullet handles well and gives the grasp the egg's curvature
across; mass 40 g as in the paper). A ``Holder`` (the person's fingers: a box driven by a
world constraint with bounded force, moved every physics step) waits a random delay, comes in
from a random direction around the reverse of the pull axis until it is within 2 mm of the
egg, closes on it (a ball joint egg <-> holder at that point, bounded force: a person's pinch)
and pulls it away (a ramped force along a random direction within ``PULL_CONE_DEG`` of the
pull axis, no faster than a random speed, compliant sideways: a person's arm). The hand's
conditioner has to decide the release. ``EggMonitor`` keeps what decides success: the egg's
lowest height (dropped: below ``DROP_BELOW_M`` under its grasp height), the peak grasp force
(the largest summed normal force on one hand link, N; crushed above ``EGG_CRUSH_N``), and
whether the egg ends in the holder.

Ball hit (Fig. 12a): the hand holds a **racket** (``spawn_racket``: the handle is a solid
cylinder of outer radius 43 mm and the GTac bar's length 102 mm with the mass of a thin-walled
one, a thin shaft and a flat head above it, one rigid compound body) and a **shuttlecock**
(``Shuttlecock``: a 5.2 g sphere of 13 mm radius on a 0.52 m string, the string a
point-to-point constraint to a fixed pivot, i.e. a massless rod: the shuttle is released from
45 deg and swings down onto the head's face at the bottom of its arc, ~1.7 m/s). Two pivots,
one over each half of the face (``hit_point``): a hit on the left half (seen by the person who
releases it, facing the head: the head's -x side, the shuttle flying along +y of the head
frame) turns the racket clockwise seen from its top, twist_cw, the paper's "left hit"
(``devrobot.control.ecs_conditioner.TWIST_SIDE``). ``hit_schedule`` draws a trial: balanced,
shuffled sides, release times with jitter, hit points spread over each half.

Frames: the **object frame** of a held object is its centre with z along its axis towards its
top (the bar axis of SPEC 6.7's stimuli); for the racket, x across the face and y the face
normal (the side the shuttle comes from is -y). Everything here takes world positions and a
rotation matrix (columns = the object frame's axes in the world) and touches PyBullet only
through the client it is given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from devrobot.sim._bullet import pybullet
from devrobot.sim.objects import ObjectSpec, object_spec

__all__ = [
    "DROP_BELOW_M",
    "EGG",
    "EGG_CRUSH_N",
    "PULL_CONE_DEG",
    "RACKET",
    "SHUTTLE_MASS_KG",
    "STRING_M",
    "EggMonitor",
    "Holder",
    "HolderPlan",
    "RacketGeometry",
    "Shuttlecock",
    "contact_force_by_link",
    "draw_holder_plan",
    "hit_point",
    "racket_frame",
    "hit_schedule",
    "spawn_racket",
]

EGG: ObjectSpec = object_spec("egg")
EGG_CRUSH_N = 25.0  # N: a chicken egg's shell cracks at ~25-40 N of static compression
DROP_BELOW_M = 0.05  # m below its grasp height: the egg has fallen out of every hand
PULL_CONE_DEG = 10.0  # deg: spread of the person's pull direction about the pull axis
SHUTTLE_MASS_KG = 0.0052  # seed 003
SHUTTLE_RADIUS_M = 0.013  # the cork's half width
STRING_M = 0.52  # seed 003
RELEASE_DEG = 45.0  # seed 003


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        raise ValueError("a direction must not be the zero vector")
    return v / n


def _random_in_cone(rng: np.random.Generator, axis, cone_deg: float) -> np.ndarray:
    """A unit vector uniform over the spherical cap of half angle `cone_deg` about `axis`."""
    axis = _unit(axis)
    cos_max = math.cos(math.radians(cone_deg))
    cos_t = 1.0 - rng.uniform(0.0, 1.0) * (1.0 - cos_max)
    sin_t = math.sqrt(max(0.0, 1.0 - cos_t * cos_t))
    phi = rng.uniform(0.0, 2 * math.pi)
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = _unit(np.cross(axis, helper))
    w = np.cross(axis, u)
    return cos_t * axis + sin_t * (math.cos(phi) * u + math.sin(phi) * w)


def contact_force_by_link(client, body_a: int, body_b: int) -> dict[int, float]:
    """Summed normal force (N) of the contacts between `body_a` and `body_b`, by link of a."""
    out: dict[int, float] = {}
    for point in client.getContactPoints(bodyA=body_a, bodyB=body_b):
        out[point[3]] = out.get(point[3], 0.0) + float(point[9])
    return out


# --------------------------------------------------------------------------------- handover
@dataclass(frozen=True)
class HolderPlan:
    """One person's way of taking the egg: wait `delay_s` (s, from the start of the task
    phase), come in along `approach` (unit, world: the direction it moves in) at
    `approach_speed` (m/s) from `start_gap` (m) away, hold on `grip_s` (s), then pull along
    `pull` (unit, world) at `pull_speed` (m/s) for `pull_distance` (m), with at most
    `pull_force` (N) beyond carrying its own and the egg's weight, reached over `pull_ramp_s`
    (s): a person pulls smoothly and gently and waits for the hand to let go (against a hand
    that holds on, the pull stalls at that force)."""

    delay_s: float
    approach: tuple[float, float, float]
    approach_speed: float
    grip_s: float
    pull: tuple[float, float, float]
    pull_speed: float
    pull_force: float = 3.0
    pull_ramp_s: float = 0.25
    pull_distance: float = 0.15
    start_gap: float = 0.08


def draw_holder_plan(
    rng: np.random.Generator, pull_axis, *, delay_s=(0.5, 2.0),
    cone_deg: float = PULL_CONE_DEG, approach_cone_deg: float = 10.0, pull_force=(1.5, 3.0),
) -> HolderPlan:  # fmt: skip
    """A randomized plan around `pull_axis` (world): delay, speeds, directions (the pull
    within `cone_deg` of the axis, the approach within `approach_cone_deg` of its reverse:
    the person comes in from the pull side, past the hand's fingers), force and its ramp."""
    pull = _random_in_cone(rng, pull_axis, cone_deg)
    approach = -_random_in_cone(rng, pull_axis, approach_cone_deg)
    return HolderPlan(
        delay_s=float(rng.uniform(*delay_s)),
        approach=tuple(float(v) for v in approach),
        approach_speed=float(rng.uniform(0.08, 0.15)),
        grip_s=float(rng.uniform(0.15, 0.4)),
        pull=tuple(float(v) for v in pull),
        pull_speed=float(rng.uniform(0.05, 0.15)),
        pull_force=float(rng.uniform(*pull_force)),
        pull_ramp_s=float(rng.uniform(0.15, 0.4)),
    )


class Holder:
    """The person's fingers: a 30 x 30 x 20 mm box of 0.1 kg that a world constraint moves
    along the plan (at most the weight of the box and the egg, plus the plan's `pull_force`
    while pulling, N); it takes the egg with a fixed constraint of at most `grip_force` N (a
    firm pinch) the first physics step it is within `ATTACH_GAP_M` of it (fingers close on
    an egg without knocking it).

    ``update(t)`` once per physics step (`t`: s since the task phase started) before stepping.
    ``stage``: "waiting", "approach", "grip", "pull", "hold"; ``attached`` once it has the egg;
    ``pull_started`` (s) when the pull began (None before).
    """

    HALF = (0.015, 0.015, 0.010)
    MASS = 0.1
    ATTACH_GAP_M = 0.002
    LATERAL_STIFFNESS = 30.0  # N/m: the arm's sideways give while it pulls
    AXIAL_DAMPING = 20.0  # N s/m beyond the pull speed

    def __init__(self, client, egg_body: int, plan: HolderPlan, *, grip_force: float = 20.0,
                 gravity: float = 9.81) -> None:  # fmt: skip
        self.client = client
        self.egg = egg_body
        self.plan = plan
        self.grip_force = float(grip_force)
        egg_xyz = np.asarray(client.getBasePositionAndOrientation(egg_body)[0])
        self.approach = _unit(plan.approach)
        self.pull = _unit(plan.pull)
        self.reach = EGG.size[0] / 2 + self.HALF[2]  # m: box centre to egg centre, touching
        # the box's face normal along the approach, starting start_gap clear of the egg
        self.start = egg_xyz - self.approach * (self.reach + plan.start_gap)
        self.orientation = _face_along(self.approach)
        box = client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=list(self.HALF))
        visual = client.createVisualShape(pybullet.GEOM_BOX, halfExtents=list(self.HALF),
                                          rgbaColor=[0.9, 0.75, 0.65, 1.0])  # fmt: skip
        self.body = client.createMultiBody(self.MASS, box, visual, self.start.tolist(),
                                           self.orientation)  # fmt: skip
        client.changeDynamics(self.body, -1, lateralFriction=1.0)
        self.drive = client.createConstraint(self.body, -1, -1, -1, pybullet.JOINT_FIXED,
                                             [0, 0, 0], [0, 0, 0], self.start.tolist(),
                                             childFrameOrientation=self.orientation)  # fmt: skip
        self.carry_force = (self.MASS + EGG.mass) * gravity
        self.drive_force = self.carry_force
        client.changeConstraint(self.drive, maxForce=self.drive_force)
        self.target = self.start.copy()
        self.stage = "waiting"
        self.attached = False
        self.grip: int | None = None
        self.contact_t: float | None = None
        self.pull_started: float | None = None
        self._pull_from: np.ndarray | None = None
        self._last_t = 0.0

    def touching(self) -> bool:
        """Within `ATTACH_GAP_M` of the egg (or in contact)."""
        return bool(self.client.getClosestPoints(self.body, self.egg, self.ATTACH_GAP_M))

    def update(self, t: float) -> None:
        dt = max(0.0, t - self._last_t)
        self._last_t = t
        plan = self.plan
        if self.stage == "waiting" and t >= plan.delay_s:
            self.stage = "approach"
        if self.stage == "approach":
            if self.touching():
                self._take(t)
            else:
                self.target = self.target + self.approach * plan.approach_speed * dt
                if np.linalg.norm(self.target - self.start) > plan.start_gap + 0.05:
                    self.stage = "hold"  # missed the egg (it is not where it was)
        if self.stage == "grip" and t - self.contact_t >= plan.grip_s:
            self.stage = "pull"
            self.pull_started = t
            self._pull_from = np.asarray(self.client.getBasePositionAndOrientation(self.body)[0])
            self.client.removeConstraint(self.drive)  # the arm goes compliant: a force now
            self.drive = None
        if self.stage == "pull":
            self._pull_force(t)
            return
        self.client.changeConstraint(self.drive, self.target.tolist(), self.orientation,
                                     maxForce=self.drive_force)  # fmt: skip

    def _pull_force(self, t: float) -> None:
        """The pull as a force on the box (world, N): it carries the box and the egg, pulls
        `pull_force` (ramped over `pull_ramp_s`) along `pull`, no faster than `pull_speed`
        (an axial damper beyond it), and keeps to the pull line with a soft lateral spring
        (`LATERAL_STIFFNESS` N/m, critically damped): a person's arm gives way sideways.
        After `pull_distance` the box is held where it is (a constraint again)."""
        c, plan = self.client, self.plan
        xyz = np.asarray(c.getBasePositionAndOrientation(self.body)[0])
        v = np.asarray(c.getBaseVelocity(self.body)[0])
        along = float((xyz - self._pull_from) @ self.pull)
        if along >= plan.pull_distance:
            self.stage = "hold"
            self.target = xyz
            self.drive = c.createConstraint(self.body, -1, -1, -1, pybullet.JOINT_FIXED,
                                            [0, 0, 0], [0, 0, 0], xyz.tolist(),
                                            childFrameOrientation=self.orientation)  # fmt: skip
            c.changeConstraint(self.drive, maxForce=self.carry_force + plan.pull_force)
            return
        share = min(1.0, (t - self.pull_started) / max(plan.pull_ramp_s, 1e-9))
        speed = float(v @ self.pull)
        axial = share * plan.pull_force - self.AXIAL_DAMPING * max(0.0, speed - plan.pull_speed)
        off = (xyz - self._pull_from) - along * self.pull
        v_off = v - speed * self.pull
        k = self.LATERAL_STIFFNESS
        lateral = -k * off - 2.0 * np.sqrt(k * (self.MASS + EGG.mass)) * v_off
        force = np.array([0.0, 0.0, self.carry_force]) + axial * self.pull + lateral
        c.applyExternalForce(self.body, -1, force.tolist(), xyz.tolist(), pybullet.WORLD_FRAME)

    def _take(self, t: float) -> None:
        c = self.client
        h_xyz, h_orn = c.getBasePositionAndOrientation(self.body)
        e_xyz, e_orn = c.getBasePositionAndOrientation(self.egg)
        # the pinch: a ball joint at the egg's point nearest the box (the egg can swivel in
        # the fingers; the person's pull acts there as a force, like a stimulus at its top)
        pinch = np.asarray(e_xyz) - self.approach * (EGG.size[0] / 2)
        in_holder = c.multiplyTransforms(*c.invertTransform(h_xyz, h_orn), pinch.tolist(),
                                         [0, 0, 0, 1])[0]  # fmt: skip
        in_egg = c.multiplyTransforms(*c.invertTransform(e_xyz, e_orn), pinch.tolist(),
                                      [0, 0, 0, 1])[0]  # fmt: skip
        self.grip = c.createConstraint(self.body, -1, self.egg, -1, pybullet.JOINT_POINT2POINT,
                                       [0, 0, 0], in_holder, in_egg)  # fmt: skip
        c.changeConstraint(self.grip, maxForce=self.grip_force)
        self.attached = True
        self.contact_t = t
        self.target = np.asarray(h_xyz, dtype=np.float64)
        self.stage = "grip"

    def egg_offset(self) -> float:
        """Distance (m) from the holder's centre to the egg's centre."""
        c = self.client
        h = np.asarray(c.getBasePositionAndOrientation(self.body)[0])
        e = np.asarray(c.getBasePositionAndOrientation(self.egg)[0])
        return float(np.linalg.norm(e - h))

    def holds_egg(self) -> bool:
        """The egg is attached and within 10 mm of where the grip fixed it."""
        return self.attached and self.egg_offset() <= self.reach + 0.01


def _face_along(direction) -> list[float]:
    """Quaternion (x, y, z, w) turning a box's z axis onto `direction`."""
    z = _unit(direction)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = _unit(np.cross(helper, z))
    y = np.cross(z, x)
    return _quaternion(np.column_stack([x, y, z]))


def _quaternion(rot: np.ndarray) -> list[float]:
    """(x, y, z, w) of a rotation matrix (Shepperd's method)."""
    m = np.asarray(rot, dtype=np.float64)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4]
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        q = [0.0, 0.0, 0.0, (m[k, j] - m[j, k]) / s]
        q[i] = s / 4
        q[j] = (m[j, i] + m[i, j]) / s
        q[k] = (m[k, i] + m[i, k]) / s
    return [float(v) for v in q]


class EggMonitor:
    """What decides a handover: the peak grasp force (N: the largest summed normal force on
    one hand link, over the physics steps sampled) and whether the egg fell: its lowest height
    (m, world z) while no holder had it (``lowest_free_z``) against its height once grasped
    (``start_z``; set it when the grasp holds), or it slipped from the holder's pinch."""

    def __init__(self, client, egg_body: int, hand_body: int) -> None:
        self.client = client
        self.egg = egg_body
        self.hand = hand_body
        self.start_z = float(client.getBasePositionAndOrientation(egg_body)[0][2])
        self.lowest_free_z = self.start_z
        self.slipped_from_holder = False
        self.peak_force = 0.0

    def sample(self, holder: Holder | None = None) -> None:
        """Once per physics step; `holder`: the person, if one is there."""
        z = float(self.client.getBasePositionAndOrientation(self.egg)[0][2])
        if holder is None or not holder.attached:
            self.lowest_free_z = min(self.lowest_free_z, z)
        elif holder.egg_offset() > holder.reach + DROP_BELOW_M:
            self.slipped_from_holder = True
        forces = contact_force_by_link(self.client, self.hand, self.egg)
        if forces:
            self.peak_force = max(self.peak_force, max(forces.values()))

    @property
    def dropped(self) -> bool:
        return self.lowest_free_z < self.start_z - DROP_BELOW_M or self.slipped_from_holder

    @property
    def crushed(self) -> bool:
        return self.peak_force > EGG_CRUSH_N


# --------------------------------------------------------------------------------- ball hit
@dataclass(frozen=True)
class RacketGeometry:
    """The racket in its object frame (m, kg): the handle (the bar the hand holds) centred at
    the origin along z, a shaft above it, a flat head (x across, y thickness, z up) on top."""

    bar_radius: float = 0.043  # SPEC 2.5
    bar_length: float = 0.102  # the GTac bar's length
    bar_mass: float = 0.028  # a 2 mm wall like the 26.2 g bar, 3 mm wider
    shaft_radius: float = 0.005
    shaft_length: float = 0.01
    shaft_mass: float = 0.006
    head_size: tuple[float, float, float] = (0.24, 0.006, 0.07)
    head_mass: float = 0.035

    @property
    def head_centre_z(self) -> float:
        return self.bar_length / 2 + self.shaft_length + self.head_size[2] / 2

    @property
    def mass(self) -> float:
        return self.bar_mass + self.shaft_mass + self.head_mass

    def parts(self) -> list[tuple[str, float, np.ndarray, np.ndarray]]:
        """(kind, mass, centre (3,), diagonal inertia about its own centre (3,)) per part."""
        r, h = self.bar_radius, self.bar_length
        bar_i = [self.bar_mass * (6 * r * r + h * h) / 12] * 2 + [self.bar_mass * r * r]  # shell
        rs, hs = self.shaft_radius, self.shaft_length
        ms = self.shaft_mass
        shaft_i = [ms * (3 * rs * rs + hs * hs) / 12] * 2 + [ms * rs * rs / 2]
        x, y, z = self.head_size
        mh = self.head_mass
        head_i = [mh * (y * y + z * z) / 12, mh * (x * x + z * z) / 12, mh * (x * x + y * y) / 12]
        shaft_z = self.bar_length / 2 + self.shaft_length / 2
        return [
            ("bar", self.bar_mass, np.zeros(3), np.asarray(bar_i)),
            ("shaft", ms, np.array([0.0, 0.0, shaft_z]), np.asarray(shaft_i)),
            ("head", mh, np.array([0.0, 0.0, self.head_centre_z]), np.asarray(head_i)),
        ]

    def mass_properties(self) -> tuple[np.ndarray, np.ndarray]:
        """Centre of mass (3,) in the object frame and the diagonal inertia about it (3,)."""
        parts = self.parts()
        total = sum(p[1] for p in parts)
        com = sum(p[1] * p[2] for p in parts) / total
        inertia = np.zeros(3)
        for _, m, c, i in parts:
            d = c - com
            inertia += i + m * (d @ d - d * d)  # parallel axes (diagonal terms)
        return com, inertia


RACKET = RacketGeometry()


def spawn_racket(client, centre, rotation, geometry: RacketGeometry = RACKET,
                 friction: float = 0.6) -> int:  # fmt: skip
    """The racket as one rigid compound body, its handle centred at `centre` (world, m) with
    the object frame's axes the columns of `rotation`; returns the body id. The body's base
    frame is the object frame (its inertial frame shifted to the centre of mass)."""
    g = geometry
    p = pybullet
    shapes = dict(
        shapeTypes=[p.GEOM_CYLINDER, p.GEOM_CYLINDER, p.GEOM_BOX],
        radii=[g.bar_radius, g.shaft_radius, 0.0],
        lengths=[g.bar_length, g.shaft_length, 0.0],
        halfExtents=[[0, 0, 0], [0, 0, 0], [s / 2 for s in g.head_size]],
        collisionFramePositions=[part[2].tolist() for part in g.parts()],
    )
    collision = client.createCollisionShapeArray(**shapes)
    visual = client.createVisualShapeArray(
        shapeTypes=shapes["shapeTypes"], radii=shapes["radii"], lengths=shapes["lengths"],
        halfExtents=shapes["halfExtents"],
        visualFramePositions=shapes["collisionFramePositions"],
        rgbaColors=[[0.2, 0.2, 0.25, 1], [0.6, 0.6, 0.6, 1], [0.9, 0.9, 0.95, 1]],
    )  # fmt: skip
    com, inertia = g.mass_properties()
    body = client.createMultiBody(
        baseMass=g.mass, baseCollisionShapeIndex=collision, baseVisualShapeIndex=visual,
        basePosition=[float(v) for v in centre],
        baseOrientation=_quaternion(np.asarray(rotation, dtype=np.float64)),
        baseInertialFramePosition=com.tolist(),
    )  # fmt: skip
    client.changeDynamics(body, -1, localInertiaDiagonal=inertia.tolist(),
                          lateralFriction=friction)  # fmt: skip
    return body


def racket_frame(client, body: int, geometry: RacketGeometry = RACKET):
    """The racket's object frame now: (origin (3,) world m, rotation (3, 3)). PyBullet reports
    a body's inertial frame (the centre of mass); the handle's centre is -com from it."""
    xyz, orn = client.getBasePositionAndOrientation(body)
    rot = np.asarray(client.getMatrixFromQuaternion(orn), dtype=np.float64).reshape(3, 3)
    com, _ = geometry.mass_properties()
    return np.asarray(xyz) - rot @ com, rot


def hit_point(side: str, spread: float, height: float, geometry: RacketGeometry = RACKET):
    """The point on the head's face (object frame, m) a `side` ("left" / "right") hit aims at:
    `spread` in [0, 1] from 45 % to 90 % of the half width out from the axis, `height` in
    [-1, 1] over the middle half of the head; on the face the shuttle comes from (-y).

    The head is wide and low (``RACKET``: 240 x 70 mm right above the handle) so that an
    off-centre hit's lever about the handle's axis (54-108 mm: the twist) is at least its
    lever above the grip (79-114 mm: the bending a hit also brings)."""
    if side not in ("left", "right"):
        raise ValueError(f"side must be 'left' or 'right', got {side!r}")
    half_w = geometry.head_size[0] / 2
    x = (0.45 + 0.45 * float(spread)) * half_w * (-1.0 if side == "left" else 1.0)
    z = geometry.head_centre_z + 0.25 * float(height) * geometry.head_size[2]
    return np.array([x, -geometry.head_size[1] / 2, z])


@dataclass(frozen=True)
class PlannedHit:
    """One release: the `side` hit, the release time `release_s` (s from the start of the
    task phase) and where on the half it lands (`spread`, `height`, see ``hit_point``)."""

    side: str
    release_s: float
    spread: float
    height: float


def hit_schedule(rng: np.random.Generator, hits: int = 10, *, start_s: float = 1.0,
                 interval_s: float = 2.5, jitter_s: float = 0.3) -> list[PlannedHit]:  # fmt: skip
    """`hits` releases, half left and half right (odd: one more of a random side) in a
    shuffled order, `interval_s` + U(0, `jitter_s`) apart, starting at `start_s`."""
    if hits < 1:
        raise ValueError(f"hits must be >= 1, got {hits}")
    sides = ["left"] * (hits // 2) + ["right"] * (hits // 2)
    if hits % 2:
        sides.append(str(rng.choice(["left", "right"])))
    sides = [sides[k] for k in rng.permutation(hits)]
    out, t = [], float(start_s)
    for side in sides:
        t += float(rng.uniform(0.0, jitter_s))
        out.append(PlannedHit(side, t, float(rng.uniform()), float(rng.uniform(-1, 1))))
        t += interval_s
    return out


class Shuttlecock:
    """A 5.2 g shuttle on a 0.52 m string (a point-to-point constraint to a fixed pivot),
    released at rest 45 deg from the vertical so that it reaches `target` (world, m) at the
    bottom of its arc flying along `direction` (world; made horizontal). ``impact_t`` is the
    time (the `t` of ``update``) of its first contact with `racket_body`; ``remove()`` takes
    it away (the person catches it after the bounce)."""

    def __init__(self, client, target, direction, racket_body: int) -> None:
        self.client = client
        self.racket = racket_body
        d = np.asarray(direction, dtype=np.float64).copy()
        d[2] = 0.0
        d = _unit(d)
        # the bob's centre at the bottom, one radius before the face
        bottom = np.asarray(target, dtype=np.float64) - d * SHUTTLE_RADIUS_M
        self.pivot = bottom + np.array([0.0, 0.0, STRING_M])
        a = math.radians(RELEASE_DEG)
        start = self.pivot + STRING_M * (-math.sin(a) * d - math.cos(a) * np.array([0, 0, 1.0]))
        sphere = client.createCollisionShape(pybullet.GEOM_SPHERE, radius=SHUTTLE_RADIUS_M)
        visual = client.createVisualShape(pybullet.GEOM_SPHERE, radius=SHUTTLE_RADIUS_M,
                                          rgbaColor=[1, 1, 1, 1])  # fmt: skip
        self.body = client.createMultiBody(SHUTTLE_MASS_KG, sphere, visual, start.tolist())
        r = SHUTTLE_RADIUS_M
        inertia = [0.4 * SHUTTLE_MASS_KG * r * r] * 3
        client.changeDynamics(self.body, -1, localInertiaDiagonal=inertia, restitution=0.3,
                              lateralFriction=0.3, linearDamping=0.0,
                              angularDamping=0.0)  # fmt: skip
        string = (self.pivot - start).tolist()  # the pivot in the shuttle's frame (no rotation)
        self.string = client.createConstraint(self.body, -1, -1, -1, pybullet.JOINT_POINT2POINT,
                                              [0, 0, 0], string, self.pivot.tolist())  # fmt: skip
        self.impact_t: float | None = None
        self.impact_speed: float | None = None
        self._speed = 0.0
        self.removed = False

    def update(self, t: float) -> None:
        """Once per physics step: notes the first contact with the racket."""
        if self.removed or self.impact_t is not None:
            return
        if self.client.getContactPoints(bodyA=self.body, bodyB=self.racket):
            self.impact_t = t
            self.impact_speed = self._speed  # the speed it came in at (the last step before)
        else:
            v, _ = self.client.getBaseVelocity(self.body)
            self._speed = float(np.linalg.norm(v))

    def remove(self) -> None:
        if not self.removed:
            self.client.removeConstraint(self.string)
            self.client.removeBody(self.body)
            self.removed = True
