"""The Cog scene: Cog's hand (palm vertical, fingers horizontal), its 6811 low level, objects.

The hand (`devrobot.sim.hands.cog`) hangs from a fixed mount rolled 90 deg about the fingers'
axis: the palm faces world -y, the fingers point along world +x and flex in horizontal planes,
palm y is world up (index on top). Every physics step (1/300 s) the DC motors
(`devrobot.control.cog_control.CogMotors`) turn their duty cycles into spool motion, then the
tendon drive computes the joint torques. Every control step (`control_dt`, 0.01 s) the PID loop
(eq. 4.3) and, when enabled, the reflexes update the duties from the 8-bit potentiometers.

Objects stand in front of the palm, their axis vertical, and are held by a support (a fixed
constraint: the experimenter's hand or a stand) until `release_support()`; then only the grip
holds them. Sensors (`read`): 15 FSRs (0..255, blind below 0.196 N = 20 g), 4 palm strips
(barycentric contact position along the strip, eq. 3.21, 1..255; 0 = no contact), 4
potentiometers (0..255 over the spool range), 4 motor currents (0..255 of the stall torque).

The FSR layer (`fsr_effective_force`, updated every control step by `sense`): an FSR's film
saturates locally, so a force concentrated on a narrow footprint reads less than the same force
spread over the sensor (the thesis' spongy-object effect, seed 002 section 4.2.1: a squashed
sponge "has the resistance force orthogonal to the finger surface" over the whole FSR, a hard
object touches it along a line). Each FSR's footprint is the contact width of the object's
cylinder pressed `depth` into the phalanx (2 sqrt(2 R depth), at least `FSR_MIN_WIDTH_M`, at
most the FSR's length) times the FSR's width; its effective force F / (1 + F / (P_s A)) with
P_s = `FSR_SATURATION_PA`. The divider's reading (8-bit, blind below 20 g) then passes the
conditioning circuit's first-order low-pass of time constant `FSR_TAU_S`: a held contact
reads steadily between two 0.14 s samples instead of the last physics step's contact force.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from devrobot.config import PhysicsConfig
from devrobot.control.cog_control import PID, POT_COUNTS, CogMotors, PIDGains, Reflexes
from devrobot.sim._bullet import pybullet
from devrobot.sim.backend import Backend, steps_per_period
from devrobot.sim.hands import cog
from devrobot.sim.hands.hand import Hand
from devrobot.sim.objects import ObjectSpec, object_spec, spawn

COG_PHYSICS = PhysicsConfig(physics_dt=1.0 / 300.0, solver_iterations=10)
"""300 Hz as the grasp scene, 10 solver iterations (the fingers' contacts are few; 30 cost
twice the time and changed no reading of the hardness curl by more than a count)."""
MOUNT_XYZ = (0.0, 0.0, 0.30)
MOUNT_RPY = (math.pi / 2, 0.0, 0.0)  # palm z -> world -y, palm y -> world +z
CONTROL_DT = 0.01  # s: the 6811's PID loop
MAX_SPEED = 20.0  # m/s: faster means a physics blow-up
FSR_TAU_S = 0.05  # s: the FSR conditioning circuit's RC low-pass (time constant), well under
# the 0.14 s sample period, so a new contact shows in the next sample
FSR_SATURATION_PA = 20e3  # Pa: local pressure at which the FSR film's response halves
FSR_MIN_WIDTH_M = 0.002  # m: the FSR's elastomer cover spreads a line contact over this width

# object -> compliance class (0 softest .. 5 hardest; eight training objects fall into six
# classes, the held-out test objects into the class their stiffness lies in), crush force (N:
# the total grip force at which it is damaged; inf = never)
COG_OBJECTS: dict[str, tuple[int, float]] = {
    "cog-1": (0, 5.0), "cog-2": (1, 7.5), "cog-3": (1, 7.5), "cog-4": (2, 9.0),
    "cog-5": (3, 12.0), "cog-6": (3, 12.0), "cog-7": (4, math.inf), "cog-8": (5, math.inf),
    "cog-test-a": (1, 7.5), "cog-test-b": (2, 9.0), "cog-test-c": (3, 12.0),
    "cog-test-d": (5, math.inf), "paper-cup": (-1, 15.0),
}  # fmt: skip
TRAINING_OBJECTS = tuple(f"cog-{k}" for k in range(1, 9))
TEST_OBJECTS = ("cog-test-a", "cog-test-b", "cog-test-c", "cog-test-d")


def compliance_class(name: str) -> int:
    """The object's compliance class (0..5), -1 for objects outside the ladder."""
    return COG_OBJECTS.get(name, (-1, math.inf))[0]


def crush_force(name: str) -> float:
    return COG_OBJECTS.get(name, (-1, math.inf))[1]


@dataclass
class CogReading:
    """One reading of the hand's sensors (what the 6811 samples every 0.14 s) plus the exact
    pad forces (N) the FSR counts came from."""

    pot: np.ndarray  # (4,) counts, motors in cog.MOTORS order
    current: np.ndarray  # (4,) counts
    fsr: np.ndarray  # (15,) counts, cog.FSR_NAMES order
    strip: np.ndarray  # (4,) position counts, 0 = no contact
    force: np.ndarray  # (15,) N


def fsr_counts(force: np.ndarray, full_scale: np.ndarray) -> np.ndarray:
    """8-bit FSR readings for forces (N): nothing below 0.196 N (20 g), then the divider's
    saturating curve 255 F / (F + F_half), F_half = full_scale / 9 (eq. 3.22's shape)."""
    half = full_scale / 9.0
    reading = POT_COUNTS * force / (force + half)
    reading = np.where(force < cog.FSR_THRESHOLD_N, 0.0, reading)
    return np.clip(np.rint(reading), 0, POT_COUNTS).astype(np.int64)


class CogScene:
    """Cog's hand in a PyBullet world, with its motors, PID loop and optional reflexes."""

    def __init__(
        self,
        physics: PhysicsConfig | None = None,
        *,
        control_dt: float = CONTROL_DT,
        gains: PIDGains | None = None,
        reflexes: Reflexes | None = None,
        gui: bool = False,
    ) -> None:
        self.backend = Backend(physics or COG_PHYSICS, gui=gui)
        self.model = cog.build_cog()
        # no self-collision: the parallel fingers never meet, and the pairs cost most of a step
        self.hand = Hand(self.backend, self.model, MOUNT_XYZ, MOUNT_RPY, self_collision=False)
        drive = self.hand.drive
        if list(drive.arrays.servos) != list(cog.MOTORS):
            raise RuntimeError(f"cog hand motors {drive.arrays.servos} != {cog.MOTORS}")
        servos = {s.name: s for s in self.model.servos}
        self.motors = CogMotors(
            np.radians([servos[m].speed_deg_s for m in cog.MOTORS]),
            np.array([servos[m].stall_torque for m in cog.MOTORS]),
            np.array([servos[m].spool_radius for m in cog.MOTORS]),
            self.backend.physics_dt,
        )
        # the drive's own speed limit must not bind: the motor law sets the speed
        drive._speed_limit = np.full(len(cog.MOTORS), np.inf)
        self.control_dt = control_dt
        self.control_steps = steps_per_period(control_dt, self.backend.physics_dt, "control_dt")
        self.pid = PID(len(cog.MOTORS), gains or PIDGains())
        self.reflexes = reflexes
        self.targets = np.zeros(len(cog.MOTORS))  # PID targets, pot counts
        self.last_reflex = (np.zeros(4, bool), np.zeros(4, bool))
        self._range = np.radians(np.array([servos[m].range_deg for m in cog.MOTORS]))
        pads = {p.name: p for p in self.model.pads}
        self._fsr_idx = np.array([self.model.pad_names.index(n) for n in cog.FSR_NAMES])
        self._fsr_full = np.array([pads[n].full_scale for n in cog.FSR_NAMES])
        self._finger_fsr = [
            [cog.FSR_NAMES.index(n) for n in f.pads] for f in self.model.fingers
        ]  # motor order: thumb, index, middle, ring
        self._palm_fsr = cog.FSR_NAMES.index("palm")
        self._strip_pads = [pads[f"strip{k}"] for k in range(cog.STRIPS)]
        self._palm_link = self.hand.link_index["palm"]
        self._fsr_link = np.array([self.hand.link_index[pads[n].link] for n in cog.FSR_NAMES])
        self._fsr_centre = np.array([pads[n].centre for n in cog.FSR_NAMES], float)
        self._fsr_half = np.array([pads[n].half_extents for n in cog.FSR_NAMES], float)
        self._fsr_margin = np.array([pads[n].margin for n in cog.FSR_NAMES], float)
        self._fsr_reach = self._fsr_half + self._fsr_margin[:, None]  # contact box half sizes (m)
        self._fsr_alpha = 1.0 - math.exp(-control_dt / FSR_TAU_S)  # first-order low-pass
        self._fsr_level = np.zeros(len(cog.FSR_NAMES))  # filtered reading, counts (float)
        self._fsr_force = np.zeros(len(cog.FSR_NAMES))  # filtered effective force, N
        self.object: ObjectSpec | None = None
        self.object_body: int | None = None
        self.support: int | None = None
        self.added_mass = 0.0
        self.open()

    # -- clock and stepping ---------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self.backend.time

    def step_physics(self, n: int = 1) -> None:
        for _ in range(n):
            self.motors.update(self.hand.drive)
            self.hand.apply_torques()
            self.backend.step(1)

    def control(self) -> None:
        """One 6811 control step: the FSR layer senses, then PID (and reflexes) -> duties."""
        self.sense()
        pot = self.pot_counts().astype(float)
        if self.reflexes is not None:
            fsr = self.fsr_now()
            finger = np.array([fsr[idx].max() for idx in self._finger_fsr])
            self.targets, curled, released = self.reflexes.apply(
                self.targets, pot, finger, float(fsr[self._palm_fsr]), self.control_dt
            )  # fmt: skip
            self.last_reflex = (curled, released)
        self.motors.duty = self.pid.step(self.targets, pot, self.control_dt)

    def run(self, seconds: float, on_control=None) -> None:
        """Advance `seconds` of sim time in control steps; `on_control(scene)` before each
        control step (the caller updates targets there)."""
        n = int(round(seconds / self.control_dt))
        for _ in range(n):
            if on_control is not None:
                on_control(self)
            self.control()
            self.step_physics(self.control_steps)

    # -- hand -----------------------------------------------------------------------------------
    def open(self) -> None:
        """Teleport to the open pose, motors off, PID reset, targets 0."""
        self.hand.open()
        self.motors.duty[:] = 0.0
        self.pid.reset()
        self.targets[:] = 0.0
        self.reset_fsr()

    def reset_fsr(self) -> None:
        """The FSR layer at rest (nothing touches, the filter discharged)."""
        self._fsr_level[:] = 0.0
        self._fsr_force[:] = 0.0

    def set_targets(self, counts) -> None:
        """PID targets (pot counts, motors in cog.MOTORS order)."""
        self.targets = np.clip(np.asarray(counts, float), 0.0, POT_COUNTS)

    def pot_counts(self) -> np.ndarray:
        """8-bit potentiometers: spool angle over the motor's range -> 0..255."""
        lo, hi = self._range[:, 0], self._range[:, 1]
        ratio = (self.hand.drive.servo_angle - lo) / (hi - lo)
        return np.clip(np.rint(POT_COUNTS * ratio), 0, POT_COUNTS).astype(np.int64)

    def joint_deg(self) -> np.ndarray:
        """Joint angles (deg) in the tendon drive's order (finger proximal, distal ..., thumb)."""
        return np.degrees(self.hand.joint_angles(self.hand.drive.arrays.joints))

    def pad_forces(self) -> np.ndarray:
        return self.hand.pad_forces()

    def fsr_contacts(self) -> tuple[np.ndarray, np.ndarray]:
        """(normal force N, deepest penetration m) on each FSR (cog.FSR_NAMES order) from the
        hand's contacts with the object now (instantaneous, one physics step).

        Vectorized over the contact points and the 15 FSRs (one `getLinkStates` call for the
        touched links): it runs every control step and the per-link, per-FSR Python loops cost
        more than the physics step itself."""
        n = len(cog.FSR_NAMES)
        if self.object_body is None:
            return np.zeros(n), np.zeros(n)
        c = self.backend.client
        pts = c.getContactPoints(bodyA=self.hand.body, bodyB=self.object_body)
        if not pts:
            return np.zeros(n), np.zeros(n)
        links = np.array([p[3] for p in pts])
        touched = np.intersect1d(links, self._fsr_link)
        if not touched.size:
            return np.zeros(n), np.zeros(n)
        where = np.array([p[5] for p in pts])
        normal = np.array([p[9] for p in pts])
        pen = np.maximum(0.0, -np.array([p[8] for p in pts]))
        poses = [c.getBasePositionAndOrientation(self.hand.body)] if touched[0] < 0 else []
        rest = touched[touched >= 0].tolist()
        poses += [state[4:6] for state in c.getLinkStates(self.hand.body, rest)] if rest else []
        local = np.zeros_like(where)
        for link, (pos, orn) in zip(touched.tolist(), poses):
            rot = np.asarray(c.getMatrixFromQuaternion(orn)).reshape(3, 3)
            mine = links == link
            local[mine] = (where[mine] - np.asarray(pos)) @ rot  # world -> link frame
        # on[p, k]: contact point p lies on FSR k (its link, inside its box + margin)
        on = (links[:, None] == self._fsr_link[None, :]) & (
            np.abs(local[:, None, :] - self._fsr_centre[None]) <= self._fsr_reach[None]
        ).all(axis=2)
        force = np.where(on, normal[:, None], 0.0).sum(axis=0)
        depth = np.where(on, pen[:, None], 0.0).max(axis=0)
        return force, depth

    def fsr_effective_force(self, force: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """What the FSR film reports (N) for `force` (N) pressed `depth` (m) into it: the
        footprint A = width x the FSR's width, width = 2 sqrt(2 R depth) (a cylinder of radius R
        on a flat face) clipped to [FSR_MIN_WIDTH_M, the FSR's length]; F / (1 + F / (P_s A))."""
        radius = self.object.size[0] / 2 if self.object is not None else 0.0
        length = 2 * np.maximum(self._fsr_half[:, 0], self._fsr_half[:, 2])  # along the link
        width = 2 * self._fsr_half[:, 1]  # across the finger (the cylinder's axis)
        contact = np.clip(2 * np.sqrt(2 * radius * depth), FSR_MIN_WIDTH_M, length)
        area = contact * width
        return force / (1.0 + force / (FSR_SATURATION_PA * area))

    def sense(self) -> None:
        """One control step of the FSR layer: the film's effective force, the divider's 8-bit
        curve (blind below 20 g), the first-order low-pass (FSR_TAU_S)."""
        force, depth = self.fsr_contacts()
        eff = self.fsr_effective_force(force, depth)
        raw = POT_COUNTS * eff / (eff + self._fsr_full / 9.0)
        raw = np.where(eff < cog.FSR_THRESHOLD_N, 0.0, raw)
        self._fsr_level += self._fsr_alpha * (raw - self._fsr_level)
        self._fsr_force += self._fsr_alpha * (eff - self._fsr_force)

    def fsr_now(self) -> np.ndarray:
        """The FSRs' filtered 8-bit readings now (what the 6811's A/D converts)."""
        return np.clip(np.rint(self._fsr_level), 0, POT_COUNTS).astype(np.int64)

    def read(self, rng: np.random.Generator | None = None) -> CogReading:
        """The sensors now: FSRs (the filtered layer), strips from the contacts, pots,
        currents."""
        level = self._fsr_level
        if rng is not None:  # FSR noise of about 1 % of the reading
            level = np.maximum(0.0, level * (1.0 + 0.01 * rng.standard_normal(15)))
        return CogReading(
            pot=self.pot_counts(),
            current=self.motors.current_counts(self.hand.drive.tension),
            fsr=np.clip(np.rint(level), 0, POT_COUNTS).astype(np.int64),
            strip=self.strip_positions(),
            force=self._fsr_force.copy(),
        )

    def strip_positions(self, points=None) -> np.ndarray:
        """Barycentric contact position along each palm strip (eq. 3.21), 1..255 from its wrist
        end to its finger end; 0 where the strip feels less than the FSR threshold."""
        points = self.hand.contact_points() if points is None else points
        out = np.zeros(cog.STRIPS, dtype=np.int64)
        mine = [p for p in points if p[0] == self._palm_link and p[2] > 0]
        if not mine:
            return out
        palm_xyz, rot = self.hand.palm_pose()
        local = (np.array([p[1] for p in mine]) - palm_xyz) @ rot
        force = np.array([p[2] for p in mine])
        for k, strip in enumerate(self._strip_pads):
            half = np.asarray(strip.half_extents) + strip.margin
            inside = (np.abs(local - np.asarray(strip.centre)) <= half).all(axis=1)
            total = force[inside].sum()
            if total < cog.FSR_THRESHOLD_N:
                continue
            x = (local[inside, 0] * force[inside]).sum() / total  # eq. 3.21
            start = strip.centre[0] - strip.half_extents[0]
            frac = np.clip((x - start) / (2 * strip.half_extents[0]), 0.0, 1.0)
            out[k] = 1 + int(round(254 * frac))
        return out

    # -- objects --------------------------------------------------------------------------------
    def palm_to_world(self, xyz) -> np.ndarray:
        palm_xyz, rot = self.hand.palm_pose()
        return palm_xyz + rot @ np.asarray(xyz, float)

    def place_object(self, name: str | ObjectSpec, palm_xyz, *, support: bool = True) -> int:
        """Stand an object (axis vertical) with its centre at `palm_xyz` (m, palm frame), held
        by a fixed support constraint when `support`."""
        self.remove_object()
        spec = object_spec(name) if isinstance(name, str) else name
        xyz = self.palm_to_world(palm_xyz)
        self.object = spec
        self.object_body = spawn(self.backend, spec, xyz)
        self.reset_fsr()
        self.added_mass = 0.0
        if support:
            c = self.backend.client
            self.support = c.createConstraint(
                self.object_body, -1, -1, -1, pybullet.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                xyz.tolist(),
            )  # fmt: skip
            c.changeConstraint(self.support, maxForce=200.0)
        return self.object_body

    def release_support(self) -> None:
        if self.support is not None:
            self.backend.client.removeConstraint(self.support)
            self.support = None

    def add_mass(self, kg: float) -> None:
        """Load the object (water poured into the cup): its mass grows by `kg`."""
        if self.object_body is None:
            return
        self.added_mass += kg
        self.backend.client.changeDynamics(
            self.object_body, -1, mass=self.object.mass + self.added_mass
        )

    def remove_object(self) -> None:
        self.release_support()
        if self.object_body is not None:
            self.backend.client.removeBody(self.object_body)
        self.object = None
        self.object_body = None

    def object_in_palm(self) -> np.ndarray | None:
        """The object's centre in the palm frame (m) -- the ground truth of slip."""
        if self.object_body is None:
            return None
        pos, _ = self.backend.client.getBasePositionAndOrientation(self.object_body)
        palm_xyz, rot = self.hand.palm_pose()
        return rot.T @ (np.asarray(pos) - palm_xyz)

    def object_contacts(self) -> int:
        if self.object_body is None:
            return 0
        pts = self.backend.client.getContactPoints(bodyA=self.hand.body, bodyB=self.object_body)
        return len(pts)

    def grip_force(self) -> float:
        """Total normal force (N) between the hand and the object (ground truth)."""
        if self.object_body is None:
            return 0.0
        pts = self.backend.client.getContactPoints(bodyA=self.hand.body, bodyB=self.object_body)
        return float(sum(p[9] for p in pts))

    def is_healthy(self) -> str:
        dq = np.array([s[1] for s in self.backend.client.getJointStates(
            self.hand.body, self.hand.tendon_joint_ids)])  # fmt: skip
        if not np.isfinite(dq).all() or np.abs(dq).max() > 200.0:
            return "joint state exploded"
        if self.object_body is not None:
            v, _ = self.backend.client.getBaseVelocity(self.object_body)
            if not np.isfinite(v).all() or np.linalg.norm(v) > MAX_SPEED:
                return "object state exploded"
        return ""

    def close(self) -> None:
        self.backend.close()

    def __enter__(self) -> CogScene:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
