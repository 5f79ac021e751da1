"""Network specification of the ligand-receptor controller (seed 004 §IV) and its genome.

`NetworkSpec` is what artificial evolution produces (SPEC 3.2): the size of each neural field,
the receptors each unit expresses, the signals (ligands) the sensor neurons release and the
parameters of the value system and of learning. `LigandReceptorNetwork`
(devrobot.control.ligand) grows a network from it.

Receptors and ligands are real numbers, "shapes" in [0, 30] (`RECEPTOR_RANGE`); two of them
interact when their affinity (eq. 4, a = exp(-alpha (aff1 - aff2)^2)) reaches
`affinity_threshold`. Every unit expresses a fixed number of receptor slots per field (sensor 1,
hidden 2, motor 5, motor activities 2 in the default; any number >= 1 is valid); a slot
duplicated inside a unit changes nothing.

Sensor field layout (16 inputs, each normalised to [0, 1]: pressure / full scale, bend angle /
90 deg), the order the scene must feed (`SENSOR_NAMES`):
0 palm, 1-5 fingertips (thumb, index, middle, ring, little), 6-9 middle of the fingers (index,
middle, ring, little; the thumb has none), 10-14 bend (thumb..little), 15 mean of the five
back-of-hand sensors. Finger f's pressure (value system) is tip_f + mid_f.

Motor activities: 2 per finger, fingers thumb, index, middle, ring, little; activity 2f
contracts finger f, 2f+1 extends it.

Genome (`spec_to_vector` / `spec_from_vector`, for CMA-ES): a fixed-length real vector, every
gene bounded (`gene_bounds`, names in `gene_names`); decoding clips to the bounds and rounds the
integer genes, so any real vector decodes to a valid spec. Layout:
  4 integer genes: hidden rows, hidden cols, motor rows, motor cols, each in [1, MAX_SIDE = 8]
  (Table II's 8x8 is the largest field searched);
  scalar genes (`SCALAR_GENES`, bounds there): affinity alpha and threshold, eq. 5 slope,
  theta1, theta2, learning rate, punish ratio, hidden slope and threshold, activity threshold,
  palm threshold, pressure-change threshold, pressure memory;
  ligand genes: explore, rest, 5 finger ligands, in RECEPTOR_RANGE;
  receptor genes: sensor_size x sensor slots, 64 x hidden slots, 64 x motor slots,
  n_activities x activity slots, in RECEPTOR_RANGE. A field smaller than 8x8 uses the first
  rows*cols units' genes (row-major); `spec_to_vector` fills the unused units' genes with the
  middle of the range (they decode to nothing, so spec -> vector -> spec is exact).
Not genes (kept from the template): sensor_size, n_activities (fixed by the hand), the number of
receptor slots per field and the weight initialisation (mean 0.0002, sigma 0.0001: the paper
prints "sigma=0001", read here as 0.0001, half the mean, so nearly all initial weights are small
and positive as in Fig. 7).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace

import numpy as np

RECEPTOR_RANGE: tuple[float, float] = (0.0, 30.0)
MAX_SIDE = 8
N_FINGERS = 5
FINGERS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "little")

SENSOR_PALM = 0
SENSOR_TIPS: tuple[int, ...] = (1, 2, 3, 4, 5)
SENSOR_MIDS: tuple[int | None, ...] = (None, 6, 7, 8, 9)  # thumb has no middle sensor
SENSOR_BENDS: tuple[int, ...] = (10, 11, 12, 13, 14)
SENSOR_BACK = 15
SENSOR_NAMES: tuple[str, ...] = (
    ("palm",)
    + tuple(f"tip_{f}" for f in FINGERS)
    + tuple(f"mid_{f}" for f in FINGERS[1:])
    + tuple(f"bend_{f}" for f in FINGERS)
    + ("back_mean",)
)

# (name, low, high): the evolvable scalar genes and their bounds.
SCALAR_GENES: tuple[tuple[str, float, float], ...] = (
    ("affinity_alpha", 0.5, 100.0),
    ("affinity_threshold", 0.05, 0.99),
    ("sigmoid_slope", 0.1, 20.0),
    # theta1 >= 0.5: below sigma(0) = 0.5 every unlearned neuron would self-fire, with no input
    ("theta1", 0.5, 0.99),
    ("theta2", 0.0, 1.0),
    ("learning_rate", 0.0, 0.2),
    ("punish_ratio", 0.0, 2.0),
    ("hidden_slope", 1.0, 100.0),
    ("hidden_threshold", 0.0, 1.0),
    ("activity_threshold", 0.05, 0.95),
    ("palm_threshold", 0.0, 1.0),
    ("pressure_change_threshold", 0.0, 0.5),
    ("pressure_memory", 0.0, 0.99),
)
SHAPE_GENES: tuple[str, ...] = ("hidden_rows", "hidden_cols", "motor_rows", "motor_cols")
RECEPTOR_FIELDS: tuple[str, ...] = (
    "sensor_receptors",
    "hidden_receptors",
    "motor_receptors",
    "activity_receptors",
)

Receptors = tuple[tuple[float, ...], ...]


def _as_receptors(value, name: str, n_units: int) -> Receptors:
    """Tuple-of-tuples of floats, n_units rows, the same slot count >= 1 in every row."""
    rows = tuple(tuple(float(v) for v in row) for row in value)
    if len(rows) != n_units:
        raise ValueError(f"NetworkSpec.{name}: expected {n_units} units, got {len(rows)}")
    slots = {len(r) for r in rows}
    if len(slots) != 1 or 0 in slots:
        raise ValueError(
            f"NetworkSpec.{name}: every unit needs the same number (>= 1) of receptor slots, "
            f"got slot counts {sorted(slots)}"
        )
    if not all(math.isfinite(v) for r in rows for v in r):
        raise ValueError(f"NetworkSpec.{name}: receptor values must be finite")
    return rows


@dataclass(frozen=True, kw_only=True)
class NetworkSpec:
    """Decoded genome: fields, receptors, ligands, value system and learning parameters.

    Pressures and the palm threshold are in the sensor field's normalised units ([0, 1] full
    scale); rates are per learning cycle (0.08 s on the robot).
    """

    sensor_size: int = 16  # sensorField 1x16 (SENSOR_NAMES)
    hidden_shape: tuple[int, int] = (8, 8)  # hiddenField, sigmoid units
    motor_shape: tuple[int, int] = (8, 8)  # motorField, eq. 5 units
    n_activities: int = 10  # motorActivities: 2f contract, 2f+1 extend finger f
    affinity_alpha: float  # alpha of eq. 4
    affinity_threshold: float  # affinity at/above which receptors match / a ligand binds
    sigmoid_slope: float  # alpha of sigma in eq. 5
    theta1: float  # eq. 5: sigma >= theta1 -> the neuron fires by itself
    theta2: float  # eq. 5: below theta1, fires randomly when mu ~ U(0,1) <= theta2
    learning_rate: float  # Hebbian rate of the hidden->motor weights (reward)
    punish_ratio: float  # punishment rate / reward rate
    hidden_slope: float  # hidden unit h = sigmoid(hidden_slope * (u - hidden_threshold))
    hidden_threshold: float  # u = weighted mean of connected sensors; silence -> h ~ 0
    activity_threshold: float  # activity fires when its weighted share of active inputs >= it
    palm_threshold: float  # palm input above it releases the explore ligand
    pressure_change_threshold: float  # |change of a finger's pressure| above it -> signal
    pressure_memory: float  # m of the pressure neurons' memory b <- m b + (1 - m) p
    explore_ligand: float  # released by the palm neuron while the palm is pressed
    rest_ligand: float  # released by the palm neuron while it is not
    finger_ligands: tuple[float, ...]  # released by finger f's pressure neurons on a change
    sensor_receptors: Receptors
    hidden_receptors: Receptors
    motor_receptors: Receptors
    activity_receptors: Receptors
    weight_mean: float = 0.0002  # initial weights ~ N(mean, sigma), clipped to [-1, 1]
    weight_sigma: float = 0.0001

    def __post_init__(self) -> None:
        def fail(msg: str) -> None:
            raise ValueError(f"NetworkSpec: {msg}")

        for name in ("sensor_size", "n_activities"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v <= 0:
                fail(f"{name} must be a positive integer, got {v!r}")
            object.__setattr__(self, name, int(v))
        for name in ("hidden_shape", "motor_shape"):
            v = tuple(getattr(self, name))
            if len(v) != 2 or not all(
                isinstance(s, (int, np.integer)) and not isinstance(s, bool) and s > 0 for s in v
            ):
                fail(f"{name} must be two positive integers (rows, cols), got {v!r}")
            object.__setattr__(self, name, (int(v[0]), int(v[1])))
        floats = [n for n, _, _ in SCALAR_GENES] + [
            "explore_ligand",
            "rest_ligand",
            "weight_mean",
            "weight_sigma",
        ]
        for name in floats:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.number)):
                fail(f"{name} must be a number, got {v!r}")
            if not math.isfinite(float(v)):
                fail(f"{name} must be finite, got {v!r}")
            object.__setattr__(self, name, float(v))
        if self.affinity_alpha <= 0:
            fail(f"affinity_alpha must be > 0 (eq. 4), got {self.affinity_alpha}")
        if not 0.0 < self.affinity_threshold <= 1.0:
            fail(f"affinity_threshold must be in (0, 1], got {self.affinity_threshold}")
        for name in ("sigmoid_slope", "hidden_slope"):
            if getattr(self, name) <= 0:
                fail(f"{name} must be > 0, got {getattr(self, name)}")
        for name in ("theta1", "theta2", "activity_threshold"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                fail(f"{name} must be in [0, 1], got {getattr(self, name)}")
        for name in ("learning_rate", "punish_ratio", "pressure_change_threshold", "weight_sigma"):
            if getattr(self, name) < 0:
                fail(f"{name} must be >= 0, got {getattr(self, name)}")
        if not 0.0 <= self.pressure_memory < 1.0:
            fail(f"pressure_memory must be in [0, 1), got {self.pressure_memory}")
        if self.n_activities % 2:
            fail(
                f"n_activities must be even (contract, extend per finger), got {self.n_activities}"
            )
        ligands = tuple(float(v) for v in self.finger_ligands)
        if len(ligands) != self.n_activities // 2:
            fail(
                f"finger_ligands needs one ligand per finger ({self.n_activities // 2}), "
                f"got {len(ligands)}"
            )
        if not all(math.isfinite(v) for v in ligands):
            fail("finger_ligands must be finite")
        object.__setattr__(self, "finger_ligands", ligands)
        sizes = {
            "sensor_receptors": self.sensor_size,
            "hidden_receptors": self.n_hidden,
            "motor_receptors": self.n_motor,
            "activity_receptors": self.n_activities,
        }
        for name, n in sizes.items():
            object.__setattr__(self, name, _as_receptors(getattr(self, name), name, n))

    @property
    def n_hidden(self) -> int:
        return self.hidden_shape[0] * self.hidden_shape[1]

    @property
    def n_motor(self) -> int:
        return self.motor_shape[0] * self.motor_shape[1]

    @property
    def n_fingers(self) -> int:
        return self.n_activities // 2

    def slots(self, field: str) -> int:
        """Receptor slots per unit of `field` ("sensor", "hidden", "motor", "activity")."""
        return len(getattr(self, f"{field}_receptors")[0])


# --- the hand-designed specification ("before evolution") ------------------------------------
# Receptor shapes of the default layout, 1 apart or more (affinity e^-12 ~ 6e-6 at alpha = 12),
# except the two rest receptors, 0.36 apart (affinity 0.21 < 0.5: no connection) that both bind
# the rest ligand between them (0.18 away: affinity 0.68).
_T = (1.0, 2.0, 3.0, 4.0, 5.0)  # finger f's contact sensors <-> hidden contact row f
_PALM, _BEND, _BACK = 6.0, 7.0, 8.0  # palm / bend / back-of-hand sensors <-> hidden rows 5-7
_CONTACT = 9.0  # hidden contact units <-> motor neurons
_ACT = tuple(10.0 + k for k in range(10))  # motor neurons <-> motor activity k
_FINGER_LIGAND = (21.0, 22.0, 23.0, 24.0, 25.0)
_EXPLORE = 27.0
_REST = 28.0
_REST_MOTOR = 28.18
_REST_ACTIVITY = 27.82


def default_spec(rng: np.random.Generator | int | None = None, jitter: float = 0.02) -> NetworkSpec:
    """Table II network with a hand-designed receptor layout (the starting point of evolution).

    - sensor -> hidden: hidden rows 0-4 read finger f's tip and middle sensors (contact
      detectors), row 5 the palm, row 6 the bend sensors, row 7 the back of the hand.
    - hidden -> motor: every motor neuron reads the 40 contact detectors (so self-firing needs
      touch: with no touch, sigma(0) = 0.5 < theta1 and the neuron can only fire randomly);
      rows 5-7 feed no motor neuron until evolution gives them a matching receptor.
    - motor -> activities: motor neuron m drives activity m % 10 (7 neurons for activities 0-3,
      6 for the others) and binds that finger's ligand (learns from that finger's pressure),
      the explore ligand and the rest ligand (may fire randomly with and without an object).
    - contract activities bind the rest ligand: while nothing presses the palm they are silent
      and the fingers can only extend (the hand returns to / stays in the open pose).

    `rng` (Generator or seed) adds uniform noise of +-`jitter` to every receptor and ligand so
    that a population does not start on a lattice; None gives the exact layout.
    """
    if rng is not None and not isinstance(rng, np.random.Generator):
        rng = np.random.Generator(np.random.PCG64(rng))

    def shake(values: list[list[float]] | list[float]) -> np.ndarray:
        a = np.asarray(values, dtype=float)
        if rng is None or jitter == 0:
            return a
        return a + rng.uniform(-jitter, jitter, size=a.shape)

    sensor = [[_PALM]] + [[t] for t in _T] + [[t] for t in _T[1:]] + [[_BEND]] * 5 + [[_BACK]]
    hidden = []
    for row in range(8):
        for _ in range(8):
            if row < 5:
                hidden.append([_T[row], _CONTACT])
            else:
                r = (_PALM, _BEND, _BACK)[row - 5]
                hidden.append([r, r])
    motor = []
    for m in range(64):
        k = m % 10
        motor.append([_CONTACT, _ACT[k], _FINGER_LIGAND[k // 2], _EXPLORE, _REST_MOTOR])
    activity = [[_ACT[k], _REST_ACTIVITY if k % 2 == 0 else _ACT[k]] for k in range(10)]
    ligands = shake([_EXPLORE, _REST, *_FINGER_LIGAND])
    return NetworkSpec(
        affinity_alpha=12.0,
        affinity_threshold=0.5,
        sigmoid_slope=4.0,
        theta1=0.7,
        theta2=0.5,
        learning_rate=0.02,
        punish_ratio=1.0,
        hidden_slope=60.0,
        hidden_threshold=0.1,
        activity_threshold=0.5,
        palm_threshold=0.1,
        pressure_change_threshold=0.01,
        pressure_memory=0.9,
        explore_ligand=ligands[0],
        rest_ligand=ligands[1],
        finger_ligands=tuple(ligands[2:]),
        sensor_receptors=shake(sensor),
        hidden_receptors=shake(hidden),
        motor_receptors=shake(motor),
        activity_receptors=shake(activity),
    )


# --- genome vector ---------------------------------------------------------------------------
def _receptor_units(spec: NetworkSpec) -> dict[str, int]:
    """Units whose receptor genes the vector carries, per receptor field."""
    return {
        "sensor_receptors": spec.sensor_size,
        "hidden_receptors": MAX_SIDE * MAX_SIDE,
        "motor_receptors": MAX_SIDE * MAX_SIDE,
        "activity_receptors": spec.n_activities,
    }


def gene_names(template: NetworkSpec) -> list[str]:
    """Name of every gene of `template`'s genome, in vector order."""
    names = list(SHAPE_GENES) + [n for n, _, _ in SCALAR_GENES]
    names += ["explore_ligand", "rest_ligand"]
    names += [f"finger_ligand[{f}]" for f in range(template.n_fingers)]
    for field, units in _receptor_units(template).items():
        slots = len(getattr(template, field)[0])
        names += [f"{field}[{u}][{s}]" for u in range(units) for s in range(slots)]
    return names


def gene_bounds(template: NetworkSpec) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of every gene, in vector order (shapes [1, 8]; see SCALAR_GENES)."""
    n = len(gene_names(template))
    lo = np.full(n, RECEPTOR_RANGE[0])
    hi = np.full(n, RECEPTOR_RANGE[1])
    lo[: len(SHAPE_GENES)], hi[: len(SHAPE_GENES)] = 1.0, float(MAX_SIDE)
    off = len(SHAPE_GENES)
    for i, (_, a, b) in enumerate(SCALAR_GENES):
        lo[off + i], hi[off + i] = a, b
    return lo, hi


def spec_to_vector(spec: NetworkSpec) -> np.ndarray:
    """Genome vector of `spec` (float64, layout in the module docstring)."""
    for name in ("hidden_shape", "motor_shape"):
        if max(getattr(spec, name)) > MAX_SIDE:
            raise ValueError(
                f"spec_to_vector: {name} {getattr(spec, name)} exceeds the genome's "
                f"{MAX_SIDE}x{MAX_SIDE} maximum"
            )
    parts = [np.array([*spec.hidden_shape, *spec.motor_shape], dtype=float)]
    parts.append(np.array([getattr(spec, n) for n, _, _ in SCALAR_GENES]))
    parts.append(np.array([spec.explore_ligand, spec.rest_ligand, *spec.finger_ligands]))
    middle = 0.5 * (RECEPTOR_RANGE[0] + RECEPTOR_RANGE[1])
    for field, units in _receptor_units(spec).items():
        rec = np.asarray(getattr(spec, field), dtype=float)
        full = np.full((units, rec.shape[1]), middle)
        full[: rec.shape[0]] = rec
        parts.append(full.ravel())
    return np.concatenate(parts)


def spec_from_vector(x: np.ndarray, template: NetworkSpec) -> NetworkSpec:
    """Decode a genome vector (clipped to `gene_bounds(template)`, sizes rounded) into a spec.

    `template` supplies what is not a gene: sensor_size, n_activities, receptor slot counts,
    weight initialisation.
    """
    lo, hi = gene_bounds(template)
    x = np.asarray(x, dtype=float).ravel()
    if x.shape != lo.shape:
        raise ValueError(
            f"spec_from_vector: expected a genome of {lo.size} genes for this template, "
            f"got {x.size}"
        )
    x = np.clip(np.where(np.isnan(x), 0.5 * (lo + hi), x), lo, hi)  # NaN -> middle of range
    shapes = [int(np.clip(round(v), 1, MAX_SIDE)) for v in x[: len(SHAPE_GENES)]]
    off = len(SHAPE_GENES)
    scalars = {n: float(x[off + i]) for i, (n, _, _) in enumerate(SCALAR_GENES)}
    off += len(SCALAR_GENES)
    nf = template.n_fingers
    explore, rest = float(x[off]), float(x[off + 1])
    finger = tuple(float(v) for v in x[off + 2 : off + 2 + nf])
    off += 2 + nf
    used = {
        "sensor_receptors": template.sensor_size,
        "hidden_receptors": shapes[0] * shapes[1],
        "motor_receptors": shapes[2] * shapes[3],
        "activity_receptors": template.n_activities,
    }
    receptors = {}
    for field, units in _receptor_units(template).items():
        slots = len(getattr(template, field)[0])
        block = x[off : off + units * slots].reshape(units, slots)
        receptors[field] = block[: used[field]]
        off += units * slots
    return replace(
        template,
        hidden_shape=(shapes[0], shapes[1]),
        motor_shape=(shapes[2], shapes[3]),
        explore_ligand=explore,
        rest_ligand=rest,
        finger_ligands=finger,
        **scalars,
        **receptors,
    )


# --- JSON ------------------------------------------------------------------------------------
SPEC_FORMAT = "devrobot.ligand_spec/1"


def spec_to_dict(spec: NetworkSpec) -> dict:
    """JSON-ready dict of `spec` (lists for tuples), tagged with SPEC_FORMAT."""
    d = asdict(spec)
    for k, v in d.items():
        if isinstance(v, tuple):
            d[k] = [list(r) if isinstance(r, tuple) else r for r in v]
    return {"format": SPEC_FORMAT, **d}


def spec_from_dict(d: dict) -> NetworkSpec:
    """Inverse of `spec_to_dict`; unknown or missing keys raise ValueError naming them."""
    if not isinstance(d, dict):
        raise ValueError(f"spec_from_dict: expected a dict, got {type(d).__name__}")
    d = dict(d)
    fmt = d.pop("format", SPEC_FORMAT)
    if fmt != SPEC_FORMAT:
        raise ValueError(f"spec_from_dict: format {fmt!r}, expected {SPEC_FORMAT!r}")
    known = {f.name for f in fields(NetworkSpec)}
    unknown = sorted(set(d) - known)
    if unknown:
        raise ValueError(f"spec_from_dict: unknown keys {unknown}")
    try:
        return NetworkSpec(**d)
    except TypeError as exc:  # a missing required field
        raise ValueError(f"spec_from_dict: {exc}") from None
