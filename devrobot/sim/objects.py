"""The seeds' test objects by name: shape, size, mass, material friction (SPEC 2.5).

Names carry their size in millimetres: `sphere-60` (diameter), `cylinder-50` (diameter; length
80 mm unless named `cylinder-50x120`), `box-50x50x80` (x by y by z). The Lucs objects of seed 000
Table 1 and the GTac bar are here under their papers' names. `spawn` puts one in a world (the
only function here that touches pybullet, through the backend's client).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from devrobot.sim._bullet import pybullet
from devrobot.sim.backend import Backend

SHAPES = ("sphere", "cylinder", "box")

# Material: (lateral friction, rolling friction, density kg/m^3 of a solid piece)
MATERIALS: dict[str, tuple[float, float, float]] = {
    "plastic": (0.5, 0.0005, 300.0),  # hollow plastic balls and bottles: light for their size
    "metal": (0.35, 0.0002, 7800.0),
    "board": (0.55, 0.0005, 700.0),
    "wood": (0.6, 0.0005, 650.0),
    "foam": (0.9, 0.002, 60.0),
    "rubber": (1.0, 0.002, 1100.0),
    "paper": (0.5, 0.001, 700.0),
}


@dataclass(frozen=True)
class ObjectSpec:
    """A rigid test object. `size` in metres: sphere (diameter,), cylinder (diameter, length),
    box (x, y, z); `mass` kg; `material` gives the frictions."""

    name: str
    shape: str
    size: tuple[float, ...]
    mass: float
    material: str = "plastic"
    hollow: bool = False  # thin-walled (inertia of a shell)
    # compliant contact (Cog's objects, seed 002): PyBullet's contactStiffness (N/m) and
    # contactDamping (N s/m); 0 = the default rigid contact
    contact_stiffness: float = 0.0
    contact_damping: float = 0.0
    # a soft shell over a rigid core of this diameter (m; 0 = no core): squashed flat against
    # the core, a sponge stops giving way
    core_diameter: float = 0.0

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ValueError(f"object {self.name!r}: shape must be one of {SHAPES}")
        need = {"sphere": 1, "cylinder": 2, "box": 3}[self.shape]
        if len(self.size) != need or min(self.size) <= 0:
            raise ValueError(f"object {self.name!r}: {self.shape} needs {need} sizes > 0")
        if self.mass <= 0:
            raise ValueError(f"object {self.name!r}: mass must be > 0, got {self.mass}")
        if self.material not in MATERIALS:
            raise ValueError(f"object {self.name!r}: unknown material {self.material!r}")

    @property
    def friction(self) -> float:
        return MATERIALS[self.material][0]

    @property
    def half_height(self) -> float:
        """Half its extent along the palm normal as `spawn` lays it (m)."""
        if self.shape == "box":
            return self.size[2] / 2
        return self.size[0] / 2  # spheres, and cylinders lying on their side


def _sphere(name, diameter_mm, material="plastic", mass=None) -> ObjectSpec:
    d = diameter_mm / 1000
    return ObjectSpec(name, "sphere", (d,), mass or _solid_mass("sphere", (d,), material), material)


def _solid_mass(shape: str, size: tuple[float, ...], material: str) -> float:
    density = MATERIALS[material][2]
    if shape == "sphere":
        volume = math.pi * size[0] ** 3 / 6
    elif shape == "cylinder":
        volume = math.pi * size[0] ** 2 / 4 * size[1]
    else:
        volume = size[0] * size[1] * size[2]
    return round(density * volume, 4)


LIBRARY: dict[str, ObjectSpec] = {
    spec.name: spec
    for spec in (
        # Gómez-style objects: heavy enough to press the palm sensor, small enough to enclose
        _sphere("sphere-50", 50),
        _sphere("sphere-60", 60),
        _sphere("sphere-70", 70),
        ObjectSpec("sphere-60-rubber", "sphere", (0.060,), 0.12, "rubber"),
        ObjectSpec("cylinder-40", "cylinder", (0.040, 0.080), 0.06, "plastic"),
        ObjectSpec("cylinder-50", "cylinder", (0.050, 0.080), 0.08, "plastic"),
        ObjectSpec("cylinder-60", "cylinder", (0.060, 0.075), 0.10, "board"),
        ObjectSpec("box-40x60x40", "box", (0.040, 0.060, 0.040), 0.06, "wood"),
        ObjectSpec("box-50x70x50", "box", (0.050, 0.070, 0.050), 0.10, "wood"),
        ObjectSpec("box-45x45x45", "box", (0.045, 0.045, 0.045), 0.06, "foam"),
        # Lucs test objects, seed 000 Table 1
        ObjectSpec("boccia", "sphere", (0.072,), 0.10, "plastic", hollow=True),
        ObjectSpec("boule", "sphere", (0.082,), 0.70, "metal", hollow=True),
        ObjectSpec("cylinder", "cylinder", (0.062, 0.121), 0.12, "board", hollow=True),
        ObjectSpec("metal-cylinder", "cylinder", (0.075, 0.109), 0.35, "metal", hollow=True),
        ObjectSpec("block-1", "box", (0.110, 0.050, 0.050), 0.18, "wood"),
        ObjectSpec("block-2", "box", (0.110, 0.058, 0.050), 0.21, "wood"),
        # GTac, seed 003
        ObjectSpec("gtac-bar", "cylinder", (0.080, 0.102), 0.0262, "plastic", hollow=True),
        ObjectSpec("egg", "sphere", (0.045,), 0.040, "plastic"),
    )
}
# Cog, seed 002 (Hands, part 4): eight objects of equal size and different compliance, held-out
# test objects between them, a paper cup (`devrobot.sim.cog_scene.COG_OBJECTS` has their
# classes). Their own library: they are made for Cog's hand, not for lying on an open palm.
COG_LIBRARY: dict[str, ObjectSpec] = {}
COG_DIAMETER, COG_HEIGHT = 0.050, 0.110
COG_COMPLIANCE = {  # (shell contact stiffness N/m, shell depth over a rigid core mm (0: none),
    # mass kg, material). cog-1 is the thesis' very spongy object: 14 mm of very soft foam
    # over a core, blind to the FSR (< 20 g) until squashed onto the core, then pressing over
    # the whole FSR (a Δt like a hard object's, a higher force: section 4.2.1). The others
    # soften from wood to soft foam rubber so that under the curl's stall force (about 2 N per
    # phalanx) the finger sinks from 0.04 mm up to about 10 mm into them (Bullet's contact
    # stiffness is about 3x the nominal one), spaced in log stiffness: the soft ones
    # (classes 1-2) let the finger go on moving after the contact (Δt, eq. 4.6), the harder
    # ones (3-5) are told apart by the FSR footprint (the max force). The soft ones have a core
    # (foam over a rigid insert): a firm grasp's 10-30 N cannot push a finger through them.
    # Masses and materials (friction) are the earlier ladder's, so grasp outcomes still follow
    # mass and crush force. Held-out objects lie between their classes' training objects by
    # a fixed rule (the log-mean of a class's two training objects, or 10 % stiffer than a
    # class's sole one; test-d half cog-8's), fixed before any held-out result was seen.
    "cog-1": (5.0, 14.0, 0.03, "foam"), "cog-2": (30.0, 12.0, 0.054, "rubber"),
    "cog-3": (40.0, 12.0, 0.056, "rubber"), "cog-4": (150.0, 8.0, 0.066, "rubber"),
    "cog-5": (1000.0, 6.0, 0.072, "rubber"), "cog-6": (1500.0, 6.0, 0.074, "rubber"),
    "cog-7": (5000.0, 0.0, 0.081, "rubber"), "cog-8": (40000.0, 0.0, 0.096, "wood"),
    "cog-test-a": (35.0, 12.0, 0.055, "rubber"), "cog-test-b": (165.0, 8.0, 0.067, "rubber"),
    "cog-test-c": (1200.0, 6.0, 0.073, "rubber"), "cog-test-d": (20000.0, 0.0, 0.090, "wood"),
}  # fmt: skip
for _name, (_k, _squash, _mass, _material) in COG_COMPLIANCE.items():
    COG_LIBRARY[_name] = ObjectSpec(
        _name,
        "cylinder",
        (COG_DIAMETER, COG_HEIGHT),
        _mass,
        _material,
        contact_stiffness=_k,
        contact_damping=round(2.0 * math.sqrt(_k * 0.02), 3),
        core_diameter=COG_DIAMETER - 2 * _squash / 1000 if _squash > 0 else 0.0,
    )
COG_LIBRARY["paper-cup"] = ObjectSpec(
    "paper-cup",
    "cylinder",
    (0.065, 0.095),
    0.012,
    "paper",
    hollow=True,
    contact_stiffness=1500.0,
    contact_damping=8.0,
)

_PATTERN = re.compile(r"^(sphere|cylinder|box)-(\d+(?:\.\d+)?(?:x\d+(?:\.\d+)?){0,2})$")


def object_spec(name: str, material: str = "plastic") -> ObjectSpec:
    """A library object, or one made from its name (`sphere-55`, `cylinder-45x90`,
    `box-40x50x60`, sizes in mm) with the mass of a solid piece of `material`."""
    if name in LIBRARY:
        return LIBRARY[name]
    if name in COG_LIBRARY:
        return COG_LIBRARY[name]
    match = _PATTERN.match(name)
    if not match:
        raise ValueError(
            f"unknown object {name!r}: use a library name "
            f"({', '.join(sorted(LIBRARY) + sorted(COG_LIBRARY))}) or "
            "sphere-<d>, cylinder-<d>[x<length>], box-<x>x<y>x<z> in mm"
        )
    shape = match.group(1)
    sizes = tuple(float(v) / 1000 for v in match.group(2).split("x"))
    if shape == "cylinder" and len(sizes) == 1:
        sizes = (sizes[0], 0.080)
    need = {"sphere": 1, "cylinder": 2, "box": 3}[shape]
    if len(sizes) != need:
        raise ValueError(f"object {name!r}: a {shape} needs {need} sizes in its name")
    return ObjectSpec(name, shape, sizes, _solid_mass(shape, sizes, material), material)


def _inertia(spec: ObjectSpec) -> list[float]:
    """Diagonal inertia (kg m^2) in the object's frame (cylinder axis z)."""
    m = spec.mass
    if spec.shape == "sphere":
        r = spec.size[0] / 2
        i = (2 / 3 if spec.hollow else 2 / 5) * m * r * r
        return [i, i, i]
    if spec.shape == "cylinder":
        r, h = spec.size[0] / 2, spec.size[1]
        axial = m * r * r * (1.0 if spec.hollow else 0.5)
        across = m * (6 * r * r + h * h) / 12 if spec.hollow else m * (3 * r * r + h * h) / 12
        return [across, across, axial]
    x, y, z = spec.size
    return [m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12]


def spawn(
    backend: Backend,
    spec: ObjectSpec,
    xyz: np.ndarray,
    quaternion: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0),
) -> int:
    """Create `spec` at world position `xyz` (m) with orientation `quaternion` (x, y, z, w);
    returns the body id. Cylinders have their axis along the object's z."""
    c = backend.client
    p = pybullet
    if spec.shape == "sphere":
        kwargs = {"shapeType": p.GEOM_SPHERE, "radius": spec.size[0] / 2}
        visual = dict(kwargs)
    elif spec.shape == "cylinder":
        kwargs = {"shapeType": p.GEOM_CYLINDER, "radius": spec.size[0] / 2, "height": spec.size[1]}
        visual = {"shapeType": p.GEOM_CYLINDER, "radius": spec.size[0] / 2, "length": spec.size[1]}
    else:
        kwargs = {"shapeType": p.GEOM_BOX, "halfExtents": [s / 2 for s in spec.size]}
        visual = dict(kwargs)
    collision = c.createCollisionShape(**kwargs)
    shape = c.createVisualShape(**visual, rgbaColor=_COLOURS.get(spec.material, [0.6, 0.6, 0.6, 1]))
    if spec.core_diameter > 0 and spec.shape == "cylinder":  # soft shell (link 0), rigid core
        core = c.createCollisionShape(p.GEOM_CYLINDER, radius=spec.core_diameter / 2,
                                      height=spec.size[1] - 0.002)  # fmt: skip
        body = c.createMultiBody(
            baseMass=spec.mass * 0.9, baseCollisionShapeIndex=core, baseVisualShapeIndex=-1,
            basePosition=list(map(float, xyz)), baseOrientation=list(quaternion),
            linkMasses=[spec.mass * 0.1], linkCollisionShapeIndices=[collision],
            linkVisualShapeIndices=[shape], linkPositions=[[0, 0, 0]],
            linkOrientations=[[0, 0, 0, 1]], linkInertialFramePositions=[[0, 0, 0]],
            linkInertialFrameOrientations=[[0, 0, 0, 1]], linkParentIndices=[0],
            linkJointTypes=[p.JOINT_FIXED], linkJointAxis=[[0, 0, 1]],
        )  # fmt: skip
        links = (-1, 0)
    else:
        body = c.createMultiBody(
            baseMass=spec.mass, baseCollisionShapeIndex=collision, baseVisualShapeIndex=shape,
            basePosition=list(map(float, xyz)), baseOrientation=list(quaternion),
        )  # fmt: skip
        links = (-1,)
    lateral, rolling, _ = MATERIALS[spec.material]
    for link in links:
        c.changeDynamics(body, link, lateralFriction=lateral, rollingFriction=rolling,
                         spinningFriction=rolling)  # fmt: skip
    c.changeDynamics(body, -1, localInertiaDiagonal=_inertia(spec))
    if spec.contact_stiffness > 0:  # a compliant object (Cog's): the shell when there is one
        c.changeDynamics(body, links[-1], contactStiffness=spec.contact_stiffness,
                         contactDamping=spec.contact_damping)  # fmt: skip
    return body


_COLOURS = {
    "plastic": [0.85, 0.55, 0.15, 1.0],
    "metal": [0.6, 0.62, 0.66, 1.0],
    "board": [0.7, 0.6, 0.45, 1.0],
    "wood": [0.65, 0.45, 0.25, 1.0],
    "foam": [0.9, 0.85, 0.4, 1.0],
    "rubber": [0.2, 0.5, 0.3, 1.0],
    "paper": [0.95, 0.95, 0.9, 1.0],
}
