"""The haptic model of seed 000 section 5: three T-MPSOMs in a chain, the STM, the final SOM.

Per grasp (one row of a haptic dataset, `devrobot.pipeline.haptic`):

    map1 = T-MPSOM(a = wrist code, b = lift code)                        5 x 5  =   25 neurons
    map2 = T-MPSOM(a = map1's activity (25), b = hand configuration code) 10 x 9  =   90
    map3 = T-MPSOM(a = map2's activity (90), b = the 45 pressures)       46 x 23 = 1058

STM: map3's activity summed over the grasps of an exploration (one 1058-vector per
exploration). SOM: `devrobot.models.SOM` 15 x 15 (225 neurons) on the STM vectors.

What a map passes on (the paper leaves both open; issue 12):

- Order of a map's 2-D output as the next map's input vector a. The next map's arbor
  (eq. 3) pools neighbouring elements of a (about 2 for map3: 90 inputs over 46 rows), so
  the flattening decides which neurons are pooled. `pool_axis` "a" (default): the rows, the
  axis that spreads over the map's own input a (the earlier, already integrated one: wrist +
  lift for map1, map1 for map2), are the fast index, so the next arbor pools neighbouring
  rows of one column and keeps the axis of the modality the map added (input b: the hand
  configuration for map2) at full resolution; "b": row-major, which pools neighbouring
  columns and smears the finger-joint code (on the training explorations, leave-one-out
  1-NN by object of map2's arbor-pooled output fell from 0.90 to 0.63 with "b", 0.90 with
  "a"; the STM 0.83 -> 1.00 multiplicative).
- `softmax` / `softmax_tau`: the activity the additive variant passes on (to the next map
  and to the STM) is the softmax of its z-scores over the map (seed 000 section 7 names
  softmax activity as a possible improvement of the additive variant). A sum of two partial
  sums varies by a few per cent around its mean, so the finger-joint part of it was lost
  under the pressures' larger variation; exp(s_a + s_b) = exp(s_a) exp(s_b) restores a
  conjunctive (product-like) code. The multiplicative variant passes its activity as it is.

Input codes (the paper says only "vectors that represent the configuration"): a real value v
(wrist angle in deg, lift in m, each finger joint in deg) becomes a population code of
`units` Gaussian tuning curves r_k = exp(-(v - c_k)^2 / 2 w^2), centres c_k evenly spaced over
the training grasps' range [lo, hi] of that value, w their spacing (v clipped to the range):
neighbouring values overlap, and the code is non-negative like the pressures, so the
T-MPSOM's normalized products stay meaningful. The hand code is the 6 joints' codes side by
side (joint-major). The pressures enter as they are (counts; the T-MPSOM normalizes).

Training (seed 000 section 6): `iterations` (5000) grasps, each iteration one grasp, the
explorations drawn at random from the training set and their grasps presented in order; all
three maps learn at every iteration on the activity the previous map computed. Then every
training exploration's STM output, the SOM trained on `som_samples` (1000) of them drawn at
random (with replacement), then every exploration's winner on the SOM (its centre of activity
in Fig. 5).

Model directory: `chain.json` (settings, codes' ranges, training explorations' labels and SOM
winners), `map1.npz`, `map2.npz`, `map3.npz`, `som.npz` (`devrobot.models.persist`, no pickle).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from devrobot.config import TMPSOMChainSettings, from_dict
from devrobot.io.atomic import atomic_write_json
from devrobot.models.persist import ModelFileError, load_model, save_model
from devrobot.models.som import SOM
from devrobot.models.tmpsom import TMPSOM, normalize

__all__ = [
    "CHAIN_FILE",
    "Explorations",
    "HapticChain",
    "PopulationCode",
    "classify_by_region",
    "explorations_from_frame",
    "loo_placed",
    "population_code",
    "scaled_settings",
    "separated",
    "separation_score",
]

CHAIN_FILE = "chain.json"
CHAIN_FORMAT = "devrobot-tmpsom-chain"
CHAIN_VERSION = 2
OLD_SETTINGS = {1: {"pool_axis": "b", "softmax": "none"}}  # what version-1 chains did
MAP_NAMES = ("map1", "map2", "map3")
Progress = Callable[[int, int], None]


# --- the data -----------------------------------------------------------------------------------
@dataclass
class Explorations:
    """The grasps of a haptic dataset grouped by exploration (rows sorted by exploration,
    then grasp). `index`: each grasp's exploration 0..E-1; `keys`: (session, exploration) of
    each; `objects`, `shapes`: (E,) labels."""

    wrist: np.ndarray  # (G,) deg
    lift: np.ndarray  # (G,) m
    joints: np.ndarray  # (G, n_joints) deg
    pressure: np.ndarray  # (G, n_sensors) counts
    index: np.ndarray  # (G,) int
    keys: list[tuple]
    objects: np.ndarray  # (E,) str
    shapes: np.ndarray  # (E,) str
    joint_names: tuple[str, ...]
    pressure_names: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.keys)

    def subset(self, explorations) -> Explorations:
        """The explorations at positions `explorations` (renumbered 0..)."""
        explorations = np.asarray(explorations, dtype=int)
        remap = -np.ones(len(self), dtype=int)
        remap[explorations] = np.arange(len(explorations))
        rows = np.flatnonzero(np.isin(self.index, explorations))
        rows = rows[np.argsort(remap[self.index[rows]], kind="stable")]
        return Explorations(
            self.wrist[rows], self.lift[rows], self.joints[rows], self.pressure[rows],
            remap[self.index[rows]], [self.keys[e] for e in explorations],
            self.objects[explorations], self.shapes[explorations], self.joint_names,
            self.pressure_names,
        )  # fmt: skip


REQUIRED = ("exploration", "object", "shape", "grasp", "lift_m", "wrist_deg")


def explorations_from_frame(frame: pd.DataFrame, where: str = "haptic dataset") -> Explorations:
    """Group a haptic dataset's rows by (session, exploration); errors name `where`."""
    missing = [c for c in REQUIRED if c not in frame.columns]
    joints = tuple(c for c in frame.columns if c.startswith("joint:"))
    pressures = tuple(c for c in frame.columns if c.startswith("pressure:"))
    if missing or not joints or not pressures:
        raise ValueError(
            f"{where}: not a haptic dataset: missing columns {missing or ''}"
            f"{' joint:<name>' if not joints else ''}"
            f"{' pressure:<sensor>' if not pressures else ''}"
            f"; expected {list(REQUIRED)} + joint:* + pressure:*"
        )
    if len(frame) == 0:
        raise ValueError(f"{where}: no grasps")
    numeric = frame[["lift_m", "wrist_deg", *joints, *pressures]].to_numpy(dtype=np.float64)
    bad = ~np.isfinite(numeric).all(axis=1)
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{where}: row {row} holds a non-finite value ({bad.sum()} such rows)")
    session = frame["session"] if "session" in frame.columns else pd.Series(0, index=frame.index)
    keyed = frame.assign(_session=session.astype(str)).sort_values(
        ["_session", "exploration", "grasp"], kind="stable"
    )
    group = keyed.groupby(["_session", "exploration"], sort=False)
    index = group.ngroup().to_numpy()
    labels = group[["object", "shape"]].nunique()
    mixed = labels[(labels["object"] > 1) | (labels["shape"] > 1)]
    if len(mixed):
        raise ValueError(f"{where}: exploration {mixed.index[0]} holds more than one object")
    first = group[["object", "shape"]].first()
    return Explorations(
        wrist=keyed["wrist_deg"].to_numpy(dtype=np.float64),
        lift=keyed["lift_m"].to_numpy(dtype=np.float64),
        joints=keyed[list(joints)].to_numpy(dtype=np.float64),
        pressure=keyed[list(pressures)].to_numpy(dtype=np.float64),
        index=index,
        keys=[tuple(k) for k in first.index],
        objects=first["object"].to_numpy(dtype=str),
        shapes=first["shape"].to_numpy(dtype=str),
        joint_names=joints,
        pressure_names=pressures,
    )


# --- input codes --------------------------------------------------------------------------------
def population_code(values, low: float, high: float, units: int) -> np.ndarray:
    """(n, units) Gaussian population code of `values` over [low, high] (module doc)."""
    v = np.clip(np.asarray(values, dtype=np.float64), low, high)
    if units == 1:
        return np.ones((v.shape[0], 1))
    centres = np.linspace(low, high, units)
    width = (high - low) / (units - 1) if high > low else 1.0
    # r_k = exp(-(v - c_k)^2 / 2 w^2)
    return np.exp(-((v[:, None] - centres[None, :]) ** 2) / (2.0 * width * width))


@dataclass
class PopulationCode:
    """The ranges of the codes, from the training grasps: wrist (deg), lift (m), joints (deg)."""

    wrist: tuple[float, float]
    lift: tuple[float, float]
    joints: list[tuple[float, float]]

    @classmethod
    def fit(cls, data: Explorations) -> PopulationCode:
        def span(v):
            return float(np.min(v)), float(np.max(v))

        return cls(span(data.wrist), span(data.lift), [span(c) for c in data.joints.T])

    def encode(self, data: Explorations, settings: TMPSOMChainSettings):
        """(wrist code (G, wrist_units), lift code, hand code (G, 6 x joint_units), pressures)."""
        if data.joints.shape[1] != len(self.joints):
            raise ValueError(
                f"the model was trained on {len(self.joints)} finger joints, the data has "
                f"{data.joints.shape[1]}"
            )
        hand = np.hstack([population_code(data.joints[:, k], *span, settings.joint_units)
                          for k, span in enumerate(self.joints)])  # fmt: skip
        return (
            population_code(data.wrist, *self.wrist, settings.wrist_units),
            population_code(data.lift, *self.lift, settings.lift_units),
            hand,
            data.pressure,
        )


def scaled_settings(settings: TMPSOMChainSettings, scale: float) -> TMPSOMChainSettings:
    """The chain with every map side multiplied by `scale` (rounded, >= 1): the size sweep."""

    def side(shape):
        return tuple(max(1, int(round(s * scale))) for s in shape)

    return replace(settings, map1=side(settings.map1), map2=side(settings.map2),
                   map3=side(settings.map3))  # fmt: skip


# --- the model ----------------------------------------------------------------------------------
class HapticChain:
    """map1 -> map2 -> map3 (T-MPSOMs), STM, SOM (module doc). Build with `HapticChain(settings,
    seed)`, then `fit(train)`; `winners(data)` gives each exploration's SOM unit coordinates."""

    def __init__(self, settings: TMPSOMChainSettings | None = None, seed: int = 0):
        self.settings = TMPSOMChainSettings() if settings is None else settings
        self.seed = int(seed)
        self.code: PopulationCode | None = None
        self.maps: list[TMPSOM] = []
        self.som: SOM | None = None
        self.reference: dict = {}
        self.train_seconds: dict[str, float] = {}

    # ------------------------------------------------------------------ building
    def _streams(self) -> dict[str, np.random.Generator]:
        children = np.random.SeedSequence(self.seed).spawn(5)
        names = ("map1", "map2", "map3", "order", "som")
        return {n: np.random.default_rng(c) for n, c in zip(names, children)}

    def _build_maps(self, n_hand: int, n_pressure: int, rngs) -> list[TMPSOM]:
        s = self.settings
        sizes_a = (s.wrist_units, s.map1[0] * s.map1[1], s.map2[0] * s.map2[1])
        sizes_b = (s.lift_units, n_hand, n_pressure)
        maps = []
        for name, shape, n_a, n_b in zip(MAP_NAMES, (s.map1, s.map2, s.map3), sizes_a, sizes_b):
            maps.append(TMPSOM(
                shape=tuple(shape), n_a=int(n_a), n_b=int(n_b), variant=s.variant,
                arbor_sigma=s.arbor_sigma, alpha_start=s.alpha_start, alpha_end=s.alpha_end,
                sigma_start=s.neighbourhood_start or None, sigma_end=s.neighbourhood_end,
                iterations=s.iterations, random_state=int(rngs[name].integers(2**31)),
            ).initialize())  # fmt: skip
        return maps

    @property
    def n_neurons(self) -> tuple[int, ...]:
        """Neurons of map1, map2, map3 and the SOM."""
        s = self.settings
        return (*(m.n_neurons for m in self.maps), s.som_grid[0] * s.som_grid[1])

    # ------------------------------------------------------------------ training
    def fit(self, data: Explorations, progress: Progress | None = None) -> HapticChain:
        """Train the three maps, then the SOM (module doc); returns self."""
        s = self.settings
        rngs = self._streams()
        self.code = PopulationCode.fit(data)
        wrist, lift, hand, pressure = self.code.encode(data, s)
        self.maps = self._build_maps(hand.shape[1], pressure.shape[1], rngs)
        by_exploration = [np.flatnonzero(data.index == e) for e in range(len(data))]
        started = time.perf_counter()
        queue: list[int] = []
        m1, m2, m3 = self.maps
        tick = max(1, s.iterations // 100)
        for t in range(s.iterations):
            if not queue:  # a random exploration, its grasps in order
                queue = list(by_exploration[int(rngs["order"].integers(len(data)))][::-1])
            g = queue.pop()
            x1 = m1.step(wrist[g], lift[g])
            x2 = m2.step(self._as_input(x1), hand[g])
            m3.step(self._as_input(x2), pressure[g])
            if progress is not None and ((t + 1) % tick == 0 or t + 1 == s.iterations):
                progress(t + 1, s.iterations)
        self.train_seconds["maps"] = time.perf_counter() - started
        self.train_seconds["per_iteration"] = self.train_seconds["maps"] / s.iterations
        started = time.perf_counter()
        stm = self.som_input(data)
        # 1000 online SOM updates on samples drawn from the training STM outputs, in
        # som_epochs epochs of the SOM's schedule (alpha, radius decay per epoch)
        per_epoch = s.som_samples // s.som_epochs
        order = rngs["som"].integers(0, len(stm), size=(s.som_epochs, per_epoch))
        n_units = s.som_grid[0] * s.som_grid[1]
        initial = stm[rngs["som"].integers(0, len(stm), size=n_units)]
        initial = initial + 1e-3 * rngs["som"].random(initial.shape) / np.sqrt(stm.shape[1])
        self.som = SOM(
            grid=tuple(s.som_grid), alpha_start=s.som_alpha_start, alpha_end=s.som_alpha_end,
            sigma_start=s.som_sigma_start, sigma_end=s.som_sigma_end, epochs=s.som_epochs,
            random_state=self.seed,
        ).fit_with(stm, initial, order)  # fmt: skip
        self.train_seconds["som"] = time.perf_counter() - started
        self.reference = {
            "objects": [str(o) for o in data.objects],
            "shapes": [str(o) for o in data.shapes],
            "keys": [[str(k) for k in key] for key in data.keys],
            "winners": self.winners(data).tolist(),
        }
        return self

    # ------------------------------------------------------------------ inference
    def _check_fitted(self) -> None:
        if self.code is None or not self.maps or self.som is None:
            raise ValueError("the haptic chain is not trained (fit it or load a model directory)")

    def grasp_activity(self, data: Explorations) -> np.ndarray:
        """(G, map3 neurons): what map3 passes to the STM for every grasp (its activity, or
        its softmax: `_passed`; the maps' weights fixed)."""
        x3 = self._passed(self.map_outputs(data)[2])
        return x3.reshape(x3.shape[0], -1)

    def map_outputs(self, data: Explorations) -> list[np.ndarray]:
        """[(G, rows, cols) activity x (eq. 1 / 2) of map1, map2, map3] for every grasp (the
        maps' weights fixed), each map fed what the previous one passes on."""
        if self.code is None or not self.maps:
            raise ValueError("the haptic chain is not trained")
        wrist, lift, hand, pressure = self.code.encode(data, self.settings)
        x1 = self.maps[0].activity(wrist, lift)
        x2 = self.maps[1].activity(self._as_input(x1), hand)
        return [x1, x2, self.maps[2].activity(self._as_input(x2), pressure)]

    def _passed(self, x: np.ndarray) -> np.ndarray:
        """The (..., rows, cols) activity a map passes on (to the next map, the STM): x itself,
        or, for the variant(s) `settings.softmax` names, the softmax over the map of its
        z-scores at temperature tau = `settings.softmax_tau` (module doc):
        p_ij = exp(z_ij / tau) / sum_kl exp(z_kl / tau), z = (x - mean x) / std x."""
        tau = float(self.settings.softmax_tau)
        if self.settings.softmax not in ("both", self.settings.variant):
            return x
        flat = x.reshape(*x.shape[:-2], -1)
        z = (flat - flat.mean(-1, keepdims=True)) / (flat.std(-1, keepdims=True) + 1e-12)
        e = np.exp((z - z.max(-1, keepdims=True)) / tau)
        return (e / e.sum(-1, keepdims=True)).reshape(x.shape)

    def _as_input(self, x: np.ndarray) -> np.ndarray:
        """A map's (..., rows, cols) activity as the next map's input a (..., rows * cols),
        in the order of `settings.pool_axis` (module doc): "a" puts the rows (the axis of the
        map's input a) as the fast index, so the next map's arbor pools neighbouring rows of
        one column; "b" the cols (row-major, the original order)."""
        x = self._passed(x)
        if self.settings.pool_axis == "a":
            x = np.swapaxes(x, -1, -2)
        return np.ascontiguousarray(x).reshape(*x.shape[:-2], -1)

    def stm(self, data: Explorations) -> np.ndarray:
        """(E, map3 neurons): the STM, map3's activity summed over each exploration's grasps."""
        x3 = self.grasp_activity(data)
        out = np.zeros((len(data), x3.shape[1]))
        np.add.at(out, data.index, x3)
        return out

    def som_input(self, data: Explorations) -> np.ndarray:
        stm = self.stm(data)
        return normalize(stm) if self.settings.stm_normalize else stm

    def winners(self, data: Explorations) -> np.ndarray:
        """(E, 2) map coordinates (row, col) of each exploration's winning SOM unit."""
        self._check_fitted()
        units = self.som.predict(self.som_input(data))
        return self.som.grid_positions_[units]

    def classify(self, data: Explorations) -> np.ndarray:
        """(E,) object of the nearest training region of the SOM (`classify_by_region`)."""
        self._check_fitted()
        return classify_by_region(
            np.asarray(self.reference["winners"]), np.asarray(self.reference["objects"]),
            self.winners(data),
        )  # fmt: skip

    # ------------------------------------------------------------------ files
    def save(self, directory) -> Path:
        """Write the model directory (module doc); returns it."""
        self._check_fitted()
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        for name, model in zip(MAP_NAMES, self.maps):
            save_model(directory / f"{name}.npz", model, {"seed": self.seed, "map": name})
        save_model(directory / "som.npz", self.som, {"seed": self.seed})
        atomic_write_json(directory / CHAIN_FILE, {
            "format": CHAIN_FORMAT, "format_version": CHAIN_VERSION, "seed": self.seed,
            "settings": asdict(self.settings), "code": asdict(self.code),
            "reference": self.reference, "train_seconds": self.train_seconds,
            "neurons": list(self.n_neurons),
        })  # fmt: skip
        return directory

    @classmethod
    def load(cls, directory) -> HapticChain:
        """Read a model directory written by `save`; errors name the file."""
        directory = Path(directory)
        path = directory / CHAIN_FILE
        try:
            header = json.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise ModelFileError(f"{path}: missing (not a T-MPSOM model directory)") from None
        except (OSError, ValueError) as exc:
            raise ModelFileError(f"{path}: cannot read: {exc}") from None
        if not isinstance(header, dict) or header.get("format") != CHAIN_FORMAT:
            raise ModelFileError(f"{path}: not a T-MPSOM chain file")
        version = header.get("format_version")
        if version in OLD_SETTINGS and isinstance(header.get("settings"), dict):
            header["settings"] = {**OLD_SETTINGS[version], **header["settings"]}
        elif version != CHAIN_VERSION:
            raise ModelFileError(
                f"{path}: chain format version {version!r}, this devrobot reads "
                f"{sorted({*OLD_SETTINGS, CHAIN_VERSION})}"
            )
        try:
            settings = from_dict(TMPSOMChainSettings, header["settings"], str(path), ("settings",))
            chain = cls(settings, int(header["seed"]))
            code = header["code"]
            chain.code = PopulationCode(tuple(code["wrist"]), tuple(code["lift"]),
                                        [tuple(j) for j in code["joints"]])  # fmt: skip
            chain.reference = dict(header["reference"])
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFileError(f"{path}: malformed chain header: {exc}") from None
        chain.train_seconds = dict(header.get("train_seconds", {}))
        chain.maps = [load_model(directory / f"{n}.npz", TMPSOM)[0] for n in MAP_NAMES]
        chain.som = load_model(directory / "som.npz", SOM)[0]
        return chain


# --- scores -------------------------------------------------------------------------------------
def _map_distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sqrt(np.sum((a[:, None, :] - b[None, :, :]) ** 2, axis=-1))


def loo_placed(positions: np.ndarray, labels) -> np.ndarray:
    """(E,) bool: every other exploration nearest to this one on the map (leave one out; all
    of them when several are equally near) has its label. Two explorations of different
    labels on the same unit are both misplaced."""
    labels = np.asarray(labels)
    d = _map_distances(positions, positions)
    np.fill_diagonal(d, np.inf)
    nearest = d <= d.min(axis=1, keepdims=True) + 1e-9
    return np.array([bool(np.all(labels[row] == labels[e])) for e, row in enumerate(nearest)])


def separated(positions: np.ndarray, labels) -> tuple[int, list[str]]:
    """How many labels are in a region of their own: every exploration of the label is
    leave-one-out placed (`loo_placed`); and which."""
    labels = np.asarray(labels)
    placed = loo_placed(positions, labels)
    names = [str(c) for c in dict.fromkeys(labels.tolist()) if placed[labels == c].all()]
    return len(names), names


def separation_score(positions: np.ndarray, labels) -> float:
    """Silhouette (-1..1) of the winners' map coordinates grouped by label (sklearn,
    Euclidean map distance); 0 when every winner is the same unit."""
    from sklearn.metrics import silhouette_score

    labels = np.asarray(labels)
    n_labels = len(set(labels.tolist()))
    if not 2 <= n_labels <= len(labels) - 1:
        return float("nan")
    if np.ptp(positions, axis=0).max() == 0:
        return 0.0
    return float(silhouette_score(positions, labels, metric="euclidean"))


def classify_by_region(ref_positions: np.ndarray, ref_labels, positions: np.ndarray):
    """(n,) label of the nearest object region: the label of the training winner nearest to
    each winner in `positions` (map distance); on a tie the label holding more of the tied
    winners, then the first in training order."""
    ref_labels = np.asarray(ref_labels)
    d = _map_distances(positions, ref_positions)
    out = []
    for row in d:
        tied = ref_labels[row <= row.min() + 1e-9]
        names, counts = np.unique(tied, return_counts=True)
        best = set(names[counts == counts.max()].tolist())
        out.append(next(label for label in ref_labels if label in best))
    return np.array(out)
