"""Self-touch learning (seed 001 chapters 4-6, SPEC 6.1-6.5): train every model from a dataset
and score the complete model, next to trivial baselines on the same split.

The models of one run and what each sees (joints are the dataset's 32 normalized joints, left
arm 0-15 then right arm 16-31; chips are the 64 binary chips). A dataset's rows are split by
babbling move into "train", "val" and "test" (`devrobot.data.dataset`): models learn from
"train", settings are chosen on "val", "test" is scored once.

- four SOMs, one per *chain* (`CHAINS`): a "forearm" chain is one arm's joints 0-4
  (shoulder, elbow), a "hand" chain its joints 5-15 (wrist, fingers); trained on the training
  rows (by default those with a touch);
- two MRF-SOMs, one per skin kind ("forearm": 23 chips, "hand": 9), trained on synthetic
  touches; the left and right part of a kind share one map (their chips are numbered alike);
- four BAL associators, one per *touched part* (`SKIN_PARTS`); input = the four SOM winners
  one-hot and concatenated (4 ones, `encode_proprioception`). Two output encodings
  (`BALSettings.encoding`):
  - "thesis" (default, seed 001 §5.5): the associator of part P is trained on the training
    rows where P is touched; its output is the whole touch vector, every part's MRF-SOM code
    side by side (`touch_vector`; "right hand touches left forearm" has two ones: the touching
    and the touched part). Its accuracy is measured on the rows where P is touched: every block
    read out must equal the target (Table 5.2's figure);
  - "part": the associator of P predicts only P's MRF-SOM code, or zeros when P is not touched,
    trained on every training row with a touch. Its accuracy is reported on the same rows.
- the touch filter (Keras MLP) on all training rows: touch anywhere or not.

Complete model (SPEC 6.5, seed 001 ch. 6), per row: the filter decides touch / no touch; a
touch row goes through the SOMs and the associators (encoding "thesis": each associator
predicts the touch vector; the one most sure of a touch on its own part answers; "part": each
associator answers for its part). Ground truth is the real touched chips: on every part the
prediction must be the MRF-SOM winner of the real touch, and that winner's receptive field
(mask) must hold the touch -- an MRF-SOM whose winner does not cover the touch is an error
("Other", thesis §6.3), which a ground truth made of MRF-SOM codes could never show. Outcomes:
Correct (no touch filtered out, or touch with every part right), Ghost (filter said touch,
there was none), Missed (touch filtered out), Other (a touch with some part wrong).
"Neighbours" scoring also accepts, on a touched part, a single predicted unit that is a map
neighbour of the winner (thesis §6.4).

Baselines on the same rows (`baselines`): always "no touch" (its success is the no-touch
share), and a 1-nearest-neighbour lookup (normalized joint space, Euclidean) from the training
rows whose touched chips are scored like the complete model's prediction. No pybullet here.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from devrobot.config import BALSettings, FilterSettings, MRFSOMSettings, SOMSettings, replace
from devrobot.data.synthetic_touch import synthetic_touches
from devrobot.icub import ARM_MOTORS, CHAIN_JOINTS, SIDES, SKIN_PARTS, part_kind
from devrobot.io.dataset_files import Dataset
from devrobot.models import BAL, MRFSOM, SOM, ModelFileError, load_model, save_model

__all__ = [
    "CHAINS",
    "OUTCOMES",
    "SPLITS",
    "CompleteResult",
    "SelfTouchModels",
    "TouchData",
    "bal_accuracy",
    "encode_proprioception",
    "encode_touch",
    "evaluate_complete",
    "evaluate_models",
    "filter_accuracy",
    "load_models",
    "model_seeds",
    "nearest_neighbour_baseline",
    "no_touch_baseline",
    "predict_units",
    "read_out",
    "score_predictions",
    "touch_data",
    "touch_vector",
    "train_bal",
    "train_filter",
    "train_mrfsom",
    "train_models",
    "train_som",
]

CHAINS: dict[str, tuple[int, ...]] = {
    f"{side}_{kind}": tuple(s * len(ARM_MOTORS) + j for j in joints)
    for s, side in enumerate(SIDES)
    for kind, joints in CHAIN_JOINTS.items()
}
"""SOM chain -> columns of the 32 normalized joints (left arm 0-15, right arm 16-31):
left_forearm 0-4, left_hand 5-15, right_forearm 16-20, right_hand 21-31."""

MRF_REGIONS = {"forearm": "quadrants", "hand": "fingers_palm"}
OUTCOMES = ("correct", "ghost", "missed", "other")

Progress = Callable[[str], None]


def _quiet(_: str) -> None:
    return None


# --- data --------------------------------------------------------------------------------------
SPLITS = ("train", "val", "test")


@dataclass
class TouchData:
    """The arrays of one dataset the models need, row-aligned.

    `joints`: (n, 32) normalized joints; `chips`: part -> (n, n_chips) uint8; `touched`: (n,)
    any chip touched; `split`: (n,) "train" / "val" / "test" (grouped by babbling move);
    `ranges`: (16, 2) degrees, the normalization table the dataset was built with; `motors`:
    (n, 32) joints in degrees; `moves`: (n,) babbling move of each row (-1 if the dataset has
    none); `split_info`: the dataset card's "split" entry (kind, counts, leakage figures).
    """

    joints: np.ndarray
    chips: dict[str, np.ndarray]
    touched: np.ndarray
    split: np.ndarray
    ranges: np.ndarray
    motors: np.ndarray
    moves: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    split_info: dict = field(default_factory=dict)

    def rows(self, split: str, *, touch_only: bool = False, part: str | None = None) -> np.ndarray:
        """Row indices of a split ("train", "val", "test" or "all"), optionally only the rows
        with a touch, or only those where `part` is touched."""
        if split != "all" and split not in SPLITS:
            raise ValueError(f"split must be one of {SPLITS} or 'all', got {split!r}")
        mask = np.ones(len(self.split), bool) if split == "all" else self.split == split
        if touch_only:
            mask &= self.touched
        if part is not None:
            mask &= self.chips[part].any(axis=1)
        return np.flatnonzero(mask)


def touch_data(dataset: Dataset, samples: int = 0) -> TouchData:
    """`TouchData` of a dataset; `samples` > 0 keeps only the first `samples` rows in time order
    (their recorded rows and mirror images alike)."""
    from devrobot.data.preprocess import PreprocessConfig
    from devrobot.models.touch_filter import touch_labels_from_dataset  # no TensorFlow import

    frame = dataset.frame
    if samples:
        order = np.argsort(frame["time"].to_numpy(), kind="stable")[:samples]
        frame = frame.iloc[np.sort(order)]
        dataset = Dataset(dataset.path, frame, dataset.card, dataset.build)
    joints, touched, split = touch_labels_from_dataset(dataset)
    ranges = PreprocessConfig.from_dict(dataset.build["config"]).normalization_ranges()
    moves = (
        frame["move"].to_numpy(np.int64) if "move" in frame else np.full(len(frame), -1, np.int64)
    )
    return TouchData(
        joints=joints,
        chips={part: dataset.chips(part) for part in SKIN_PARTS},
        touched=touched.astype(bool),
        split=split,
        ranges=ranges,
        motors=dataset.joints,
        moves=moves,
        split_info=dict(dataset.card.get("split", {})),
    )


# --- training ----------------------------------------------------------------------------------
def chain_kind(chain: str) -> str:
    """'left_forearm' -> 'forearm'."""
    if chain not in CHAINS:
        raise ValueError(f"unknown chain {chain!r}; expected one of {list(CHAINS)}")
    return part_kind(chain)


def train_som(data: TouchData, chain: str, settings: SOMSettings, seed: int, grid=None) -> SOM:
    """Fit the SOM of one chain on the training rows (SPEC 6.1)."""
    kind = chain_kind(chain)
    rows = som_rows(data, "train", settings)
    if len(rows) == 0:
        raise ValueError(f"SOM {chain}: no training rows ({settings.train_rows})")
    grid = grid or (settings.hand_grid if kind == "hand" else settings.forearm_grid)
    som = SOM(
        grid=tuple(grid), topology=settings.topology, epochs=settings.epochs,
        alpha_start=settings.alpha_start, alpha_end=settings.alpha_end,
        sigma_end=settings.sigma_end, algorithm=settings.algorithm, random_state=seed,
    )  # fmt: skip
    return som.fit(data.joints[np.ix_(rows, CHAINS[chain])])


def train_mrfsom(kind: str, settings: MRFSOMSettings, seed: int, grid=None) -> MRFSOM:
    """Fit the MRF-SOM of one skin kind on every synthetic touch of the configured sizes."""
    if kind not in MRF_REGIONS:
        raise ValueError(f"unknown skin kind {kind!r}; expected 'forearm' or 'hand'")
    sizes = settings.forearm_sizes if kind == "forearm" else settings.hand_sizes
    grid = grid or (settings.forearm_grid if kind == "forearm" else settings.hand_grid)
    mrf = MRFSOM(
        grid=tuple(grid), regions=MRF_REGIONS[kind], overlap=settings.overlap,
        epochs=settings.epochs, alpha_start=settings.alpha_start,
        alpha_end=settings.alpha_end, random_state=seed,
    )  # fmt: skip
    return mrf.fit(synthetic_touches(kind, sizes))


def encode_proprioception(soms: Mapping[str, SOM], joints: np.ndarray) -> np.ndarray:
    """(n, sum of units) float: the four SOM winners one-hot, concatenated in `CHAINS` order."""
    if len(joints) == 0:
        return np.zeros((0, sum(soms[chain].weights_.shape[0] for chain in CHAINS)))
    blocks = [soms[chain].transform_onehot(joints[:, list(CHAINS[chain])]) for chain in CHAINS]
    return np.hstack(blocks)


def mrf_winners(mrfsoms: Mapping[str, MRFSOM], part: str, chips: np.ndarray) -> np.ndarray:
    """(n,) MRF-SOM winner of each row's touch on `part`, -1 where the part is not touched."""
    winners = np.full(len(chips), -1, dtype=np.int64)
    touched = chips.any(axis=1)
    if touched.any():
        winners[touched] = mrfsoms[part_kind(part)].predict(chips[touched].astype(np.float64))
    return winners


def encode_touch(mrfsoms: Mapping[str, MRFSOM], part: str, chips: np.ndarray) -> np.ndarray:
    """(n, units) float: one-hot MRF-SOM winner of the part's touch, zeros when untouched."""
    winners = mrf_winners(mrfsoms, part, chips)
    units = mrfsoms[part_kind(part)].weights_.shape[0]
    code = np.zeros((len(chips), units))
    rows = np.flatnonzero(winners >= 0)
    code[rows, winners[rows]] = 1.0
    return code


def touch_blocks(mrfsoms: Mapping[str, MRFSOM]) -> dict[str, slice]:
    """part -> its columns in the thesis' touch vector (`touch_vector`), `SKIN_PARTS` order:
    left hand, left forearm, right hand, right forearm, each as wide as its kind's map."""
    blocks, start = {}, 0
    for part in SKIN_PARTS:
        width = mrfsoms[part_kind(part)].weights_.shape[0]
        blocks[part] = slice(start, start + width)
        start += width
    return blocks


def touch_vector(mrfsoms: Mapping[str, MRFSOM], chips: Mapping[str, np.ndarray]) -> np.ndarray:
    """(n, sum of map units) the thesis' touch vector (seed 001 §5.5): every part's MRF-SOM code
    side by side, `SKIN_PARTS` order; a part that is not touched contributes zeros."""
    return np.hstack([encode_touch(mrfsoms, part, chips[part]) for part in SKIN_PARTS])


def bal_targets(
    mrfsoms: Mapping[str, MRFSOM], part: str, chips: Mapping[str, np.ndarray], encoding: str
) -> np.ndarray:
    """What the associator of `part` learns to output: the touch vector ("thesis") or the
    part's own MRF-SOM code ("part")."""
    if encoding == "thesis":
        return touch_vector(mrfsoms, chips)
    if encoding == "part":
        return encode_touch(mrfsoms, part, chips[part])
    raise ValueError(f"BAL encoding must be 'thesis' or 'part', got {encoding!r}")


def bal_rows(data: TouchData, split: str, part: str, encoding: str) -> np.ndarray:
    """The rows of `split` an associator learns from: those where its part is touched
    ("thesis"), or every row with a touch ("part": zeros teach it "not my part")."""
    if encoding == "thesis":
        return data.rows(split, part=part)
    return data.rows(split, touch_only=True)


def _bal_set(data, soms, mrfsoms, part, rows, encoding) -> tuple[np.ndarray, np.ndarray]:
    chips = {p: c[rows] for p, c in data.chips.items()}
    X = encode_proprioception(soms, data.joints[rows])
    return X, bal_targets(mrfsoms, part, chips, encoding)


def train_bal(
    data: TouchData,
    soms: Mapping[str, SOM],
    mrfsoms: Mapping[str, MRFSOM],
    part: str,
    settings: BALSettings,
    seed: int,
) -> BAL:
    """Fit the associator of one touched part on its training rows (SPEC 6.3, `bal_rows`).

    The validation rows of the same encoding give the per-epoch validation curve (thesis
    Fig. 5.5) and, with `early_stopping`, the stopping rule; the test split is never seen."""
    if part not in SKIN_PARTS:
        raise ValueError(f"unknown skin part {part!r}; expected one of {SKIN_PARTS}")
    rows = bal_rows(data, "train", part, settings.encoding)
    if len(rows) == 0:
        raise ValueError(f"BAL {part}: the training split has no row touching {part}")
    X, Y = _bal_set(data, soms, mrfsoms, part, rows, settings.encoding)
    if settings.unique_pairs:  # first row of each distinct (input, target) pair, in row order
        _, first = np.unique(np.hstack([X, Y]), axis=0, return_index=True)
        X, Y = X[np.sort(first)], Y[np.sort(first)]
    val_rows = bal_rows(data, "val", part, settings.encoding)
    validation = _bal_set(data, soms, mrfsoms, part, val_rows, settings.encoding)
    if settings.early_stopping and len(val_rows) == 0:
        raise ValueError(f"BAL {part}: early stopping needs validation rows touching {part}")
    bal = BAL(
        hidden=settings.hidden, learning_rate=settings.learning_rate,
        learning_rate_backward=settings.learning_rate_backward,
        learning_rate_decay=settings.learning_rate_decay, epochs=settings.epochs,
        weight_scale=settings.weight_scale, threshold=settings.threshold,
        enhancement=settings.enhancement, early_stopping=settings.early_stopping,
        early_stopping_target=settings.early_stopping_target,
        restore_best=settings.restore_best and len(val_rows) > 0, random_state=seed,
    )  # fmt: skip
    return bal.fit(X, Y, validation=validation if len(val_rows) else None)


def train_filter(data: TouchData, settings: FilterSettings, seed: int):
    """Fit the touch filter on every training row (SPEC 6.4). Imports TensorFlow."""
    from devrobot.models.touch_filter import TouchFilter

    rows = data.rows("train")
    touch_filter = TouchFilter(
        hidden=tuple(settings.hidden), epochs=settings.epochs, batch_size=settings.batch_size,
        learning_rate=settings.learning_rate, random_state=seed,
    )  # fmt: skip
    return touch_filter.fit(data.joints[rows], data.touched[rows].astype(np.int64))


# --- the models of one run ---------------------------------------------------------------------
@dataclass
class SelfTouchModels:
    """Every model of one run: `soms` chain -> SOM, `mrfsoms` kind -> MRFSOM, `bals` part ->
    BAL, `filter` a TouchFilter (or None), `seconds` model name -> training wall time,
    `bal_encoding` the associators' output encoding ("thesis" or "part", see the module)."""

    soms: dict[str, SOM] = field(default_factory=dict)
    mrfsoms: dict[str, MRFSOM] = field(default_factory=dict)
    bals: dict[str, BAL] = field(default_factory=dict)
    filter: Any = None
    seconds: dict[str, float] = field(default_factory=dict)
    bal_encoding: str = "thesis"

    def missing(self) -> list[str]:
        """Names of the models the complete model needs but this set lacks."""
        names = [f"som {c}" for c in CHAINS if c not in self.soms]
        names += [f"mrfsom {k}" for k in MRF_REGIONS if k not in self.mrfsoms]
        names += [f"bal {p}" for p in SKIN_PARTS if p not in self.bals]
        return names + ([] if self.filter is not None else ["filter"])

    def save(self, directory: str | Path) -> list[Path]:
        """Write every model into `directory` (`som-<chain>.npz`, `mrfsom-<kind>.npz`,
        `bal-<part>.npz`, `filter.keras` + its sidecar); returns the paths."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        paths = [save_som(directory / f"som-{c}.npz", m, c) for c, m in self.soms.items()]
        paths += [save_mrfsom(directory / f"mrfsom-{k}.npz", m, k) for k, m in self.mrfsoms.items()]
        paths += [
            save_bal(directory / f"bal-{p}.npz", m, p, self.bal_encoding)
            for p, m in self.bals.items()
        ]
        if self.filter is not None:
            paths.append(self.filter.save(directory / "filter.keras", {"role": "filter"}))
        return paths


def save_som(path: Path, som: SOM, chain: str) -> Path:
    return save_model(path, som, {"role": "som", "chain": chain, "columns": list(CHAINS[chain])})


def save_mrfsom(path: Path, mrf: MRFSOM, kind: str) -> Path:
    return save_model(path, mrf, {"role": "mrfsom", "kind": kind})


def save_bal(path: Path, bal: BAL, part: str, encoding: str) -> Path:
    return save_model(path, bal, {"role": "bal", "part": part, "encoding": encoding})


def load_models(directory: str | Path) -> SelfTouchModels:
    """Every devrobot model file in `directory`, sorted by the role its metadata names.

    Two files of the same role and key (two SOMs of one chain) are an error naming both.
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise ModelFileError(f"{directory}: no such model directory")
    models = SelfTouchModels()
    seen: dict[tuple[str, str], Path] = {}
    encodings: dict[str, list[str]] = {}
    for path in sorted(directory.glob("*.npz")):
        estimator, metadata = load_model(path)
        role = metadata.get("role")
        key = {"som": "chain", "mrfsom": "kind", "bal": "part"}.get(role)
        if key is None or key not in metadata:
            raise ModelFileError(f"{path}: metadata names no self-touch role (got {metadata})")
        name = metadata[key]
        if (role, name) in seen:
            raise ModelFileError(f"{path} and {seen[role, name]} are both the {role} of {name}")
        seen[role, name] = path
        getattr(models, f"{role}s")[name] = estimator
        if role == "bal":
            encodings.setdefault(metadata.get("encoding", "part"), []).append(path.name)
    if len(encodings) > 1:
        raise ModelFileError(f"{directory}: associators of different encodings: {encodings}")
    models.bal_encoding = next(iter(encodings), "thesis")
    filters = sorted(directory.glob("*.keras"))
    if len(filters) > 1:
        raise ModelFileError(f"{directory}: more than one touch filter: {filters}")
    if filters:
        from devrobot.models.touch_filter import TouchFilter

        models.filter = TouchFilter.load(filters[0])
    return models


def model_seeds(seed: int) -> dict[str, int]:
    """Model name ("som left_forearm", "mrfsom hand", "bal right_hand", "filter") -> the seed
    it is trained with, children of the run's `seed`: `devrobot train ... --seed S` and an
    experiment seed S train the very same models."""
    state = np.random.SeedSequence(seed).generate_state(16)
    names = [f"som {c}" for c in CHAINS] + [f"mrfsom {k}" for k in MRF_REGIONS]
    names += [f"bal {p}" for p in SKIN_PARTS] + ["filter"]
    return {name: int(state[k]) for k, name in enumerate(names)}


def train_models(
    data: TouchData,
    seed: int,
    som: SOMSettings,
    mrfsom: MRFSOMSettings,
    bal: BALSettings,
    filter_settings: FilterSettings | None,
    progress: Progress = _quiet,
) -> SelfTouchModels:
    """Train all models of one run; each model gets its own child seed (`model_seeds`)."""
    seeds = model_seeds(seed)
    models = SelfTouchModels(bal_encoding=bal.encoding)
    has_touch = len(data.rows("train", touch_only=True)) > 0

    def timed(name: str, fit: Callable[[], Any]) -> Any:
        start = time.perf_counter()
        model = fit()
        models.seconds[name] = time.perf_counter() - start
        progress(f"  {name}: {models.seconds[name]:.1f} s")
        return model

    if som.train_rows == "touch" and not has_touch:
        progress("  no touch in the training split: SOMs trained on every training row")
        som = replace(som, train_rows="all")
    for chain in CHAINS:
        models.soms[chain] = timed(
            f"som {chain}", lambda c=chain: train_som(data, c, som, seeds[f"som {c}"])
        )
    for kind in MRF_REGIONS:
        models.mrfsoms[kind] = timed(
            f"mrfsom {kind}", lambda kd=kind: train_mrfsom(kd, mrfsom, seeds[f"mrfsom {kd}"])
        )
    for part in SKIN_PARTS:
        if len(bal_rows(data, "train", part, bal.encoding)) == 0:
            progress(f"  no training row touches {part}: no associator for it")
            continue
        models.bals[part] = timed(
            f"bal {part}",
            lambda p=part: train_bal(data, models.soms, models.mrfsoms, p, bal, seeds[f"bal {p}"]),
        )
    if filter_settings is not None:
        models.filter = timed(
            "filter", lambda: train_filter(data, filter_settings, seeds["filter"])
        )
    return models


# --- evaluation --------------------------------------------------------------------------------
NO_UNIT, MANY_UNITS = -1, -2  # a part's predicted unit: none (not touched), several (invalid)


@dataclass
class CompleteResult:
    """Outcome per evaluated row (`OUTCOMES` index), strict and with neighbours.

    `strict`, `neighbours`: (n,) int8 index into `OUTCOMES`; `predicted_touch`: (n,) bool, what
    the filter (or a baseline) said; `truth_touch`: (n,) bool, a real touch anywhere.
    """

    strict: np.ndarray
    neighbours: np.ndarray
    predicted_touch: np.ndarray
    truth_touch: np.ndarray

    def counts(self, neighbours: bool = False, touch_only: bool = False) -> dict[str, int]:
        outcome = self._outcome(neighbours, touch_only)
        return {name: int(np.sum(outcome == k)) for k, name in enumerate(OUTCOMES)}

    def success(self, neighbours: bool = False, touch_only: bool = False) -> float:
        """Share of Correct rows (of the rows with a real touch with `touch_only`)."""
        outcome = self._outcome(neighbours, touch_only)
        return float(np.mean(outcome == 0)) if len(outcome) else float("nan")

    def _outcome(self, neighbours: bool, touch_only: bool) -> np.ndarray:
        outcome = self.neighbours if neighbours else self.strict
        return outcome[self.truth_touch] if touch_only else outcome


def code_units(code: np.ndarray) -> np.ndarray:
    """(n,) the unit a one-hot block names: its index, `NO_UNIT` if empty, `MANY_UNITS`."""
    code = np.asarray(code, dtype=bool)
    ones = code.sum(axis=1)
    return np.where(ones == 1, np.argmax(code, axis=1), np.where(ones == 0, NO_UNIT, MANY_UNITS))


def score_predictions(
    mrfsoms: Mapping[str, MRFSOM],
    predicted_touch: np.ndarray,
    predicted_units: Mapping[str, np.ndarray],
    chips: Mapping[str, np.ndarray],
) -> CompleteResult:
    """Score per row a touch decision and, per part, a predicted MRF-SOM unit against the real
    touched `chips` (part -> (n, n_chips)); see the module docstring.

    A part is right when it is not touched and no unit is predicted, or when it is touched, the
    MRF-SOM winner of the real touch covers it (its mask holds every touched chip) and the
    predicted unit is that winner (with neighbours: or a map neighbour of it)."""
    predicted_touch = np.asarray(predicted_touch, dtype=bool)
    n = len(predicted_touch)
    truth_touch = np.zeros(n, dtype=bool)
    part_ok = np.ones(n, dtype=bool)
    part_near = np.ones(n, dtype=bool)
    for part in SKIN_PARTS:
        part_chips = np.asarray(chips[part])
        touched = part_chips.any(axis=1)
        truth_touch |= touched
        mrf = mrfsoms[part_kind(part)]
        winners = mrf_winners(mrfsoms, part, part_chips)
        covered = np.zeros(n, dtype=bool)
        if touched.any():
            covered[touched] = mrf.covers(part_chips[touched].astype(np.float64))
        units = np.asarray(predicted_units[part])
        exact = np.where(touched, covered & (units == winners), units == NO_UNIT)
        rows = np.flatnonzero(touched & covered & (units >= 0))
        near = exact.copy()
        near[rows] |= mrf.map_adjacency()[winners[rows], units[rows]]
        part_ok &= exact
        part_near &= near
    strict = np.zeros(n, dtype=np.int8)  # OUTCOMES index; 0 = correct
    strict[predicted_touch & ~truth_touch] = OUTCOMES.index("ghost")
    strict[~predicted_touch & truth_touch] = OUTCOMES.index("missed")
    neighbours = strict.copy()
    both = predicted_touch & truth_touch
    strict[both & ~part_ok] = OUTCOMES.index("other")
    neighbours[both & ~part_near] = OUTCOMES.index("other")
    return CompleteResult(strict, neighbours, predicted_touch, truth_touch)


def read_out_activations(
    activations: np.ndarray, threshold: float, readout: str = "winner"
) -> np.ndarray:
    """(n, units) bool code of one block of output activations.

    "threshold": the thesis rule, every unit above `threshold` is 1; "winner": the block is one
    MRF-SOM's one-hot code, so only its strongest unit can be the winner: 1 there if above
    `threshold`, all zeros (part not touched) otherwise."""
    if readout == "threshold":
        return activations > threshold
    if readout != "winner":
        raise ValueError(f"readout must be 'threshold' or 'winner', got {readout!r}")
    code = np.zeros(activations.shape, dtype=bool)
    strongest = np.argmax(activations, axis=1)
    rows = np.flatnonzero(activations[np.arange(len(activations)), strongest] > threshold)
    code[rows, strongest[rows]] = True
    return code


def read_out(bal: BAL, X: np.ndarray, readout: str = "winner") -> np.ndarray:
    """(n, units) bool code an associator whose whole output is one block predicts for `X`."""
    if readout not in ("threshold", "winner"):
        raise ValueError(f"readout must be 'threshold' or 'winner', got {readout!r}")
    return read_out_activations(bal.forward(X), bal.threshold, readout)


def read_out_touch_vector(
    activations: np.ndarray,
    threshold: float,
    readout: str,
    blocks: Mapping[str, slice],
    own: str | None = None,
) -> dict[str, np.ndarray]:
    """part -> (n,) unit (or `NO_UNIT` / `MANY_UNITS`) each block of touch-vector activations
    names. With the "winner" readout the block of `own` -- the part the associator was
    trained to find touched, so never "not touched" -- is its strongest unit, without the
    threshold; every other block must pass the threshold to name a unit."""
    units = {}
    for part, cols in blocks.items():
        block = activations[:, cols]
        if part == own and readout == "winner":
            units[part] = np.argmax(block, axis=1)
        else:
            units[part] = code_units(read_out_activations(block, threshold, readout))
    return units


def predict_units(
    models: SelfTouchModels, code: np.ndarray, readout: str = "winner"
) -> dict[str, np.ndarray]:
    """part -> (n,) predicted MRF-SOM unit (or `NO_UNIT` / `MANY_UNITS`) for proprioceptive
    codes `code` of rows the filter passed. Encoding "thesis": every associator predicts the
    touch vector and the one most sure of a touch on its own part answers
    (`read_out_touch_vector`); "part": each associator answers for its own part."""
    if len(code) == 0:
        return {p: np.zeros(0, np.int64) for p in SKIN_PARTS}
    if models.bal_encoding == "part":
        return {p: code_units(read_out(models.bals[p], code, readout)) for p in SKIN_PARTS}
    blocks = touch_blocks(models.mrfsoms)
    outputs = {p: models.bals[p].forward(code) for p in SKIN_PARTS}
    confidence = np.column_stack([outputs[p][:, blocks[p]].max(axis=1) for p in SKIN_PARTS])
    chosen = np.argmax(confidence, axis=1)
    units = {p: np.zeros(len(code), np.int64) for p in SKIN_PARTS}
    for k, part in enumerate(SKIN_PARTS):
        rows = chosen == k
        threshold = models.bals[part].threshold
        answer = read_out_touch_vector(outputs[part][rows], threshold, readout, blocks, part)
        for name, predicted in answer.items():
            units[name][rows] = predicted
    return units


def evaluate_complete(
    models: SelfTouchModels,
    joints: np.ndarray,
    chips: Mapping[str, np.ndarray],
    readout: str = "winner",
) -> CompleteResult:
    """Run filter -> SOMs -> BALs on `joints` (n, 32) and score against the real touched
    `chips` (part -> (n, n_chips)); see the module docstring."""
    missing = models.missing()
    if missing:
        raise ValueError(f"the complete model needs {', '.join(missing)}")
    n = len(joints)
    predicted_touch = models.filter.predict(joints).astype(bool)
    units = {p: np.full(n, NO_UNIT, dtype=np.int64) for p in SKIN_PARTS}
    rows = np.flatnonzero(predicted_touch)
    if len(rows):
        code = encode_proprioception(models.soms, joints[rows])
        for part, predicted in predict_units(models, code, readout).items():
            units[part][rows] = predicted
    return score_predictions(models.mrfsoms, predicted_touch, units, chips)


def nearest_neighbour_baseline(
    mrfsoms: Mapping[str, MRFSOM], data: TouchData, split: str = "test"
) -> CompleteResult:
    """1-NN lookup: each row of `split` takes the touched chips of its nearest training row in
    normalized joint space (Euclidean); scored like the complete model."""
    from sklearn.neighbors import NearestNeighbors

    train, rows = data.rows("train"), data.rows(split)
    if len(train) == 0 or len(rows) == 0:
        empty = np.zeros(len(rows), dtype=bool)
        return score_predictions(
            mrfsoms, empty, {p: np.full(len(rows), NO_UNIT) for p in SKIN_PARTS},
            {p: c[rows] for p, c in data.chips.items()},
        )  # fmt: skip
    lookup = NearestNeighbors(n_neighbors=1).fit(data.joints[train])
    nearest = train[lookup.kneighbors(data.joints[rows], return_distance=False)[:, 0]]
    units = {p: mrf_winners(mrfsoms, p, data.chips[p][nearest]) for p in SKIN_PARTS}
    truth = {p: c[rows] for p, c in data.chips.items()}
    return score_predictions(mrfsoms, data.touched[nearest], units, truth)


def no_touch_baseline(mrfsoms: Mapping[str, MRFSOM], data: TouchData, split: str = "test"):
    """Always "no touch": its success is the share of rows without a touch."""
    rows = data.rows(split)
    units = {p: np.full(len(rows), NO_UNIT) for p in SKIN_PARTS}
    truth = {p: c[rows] for p, c in data.chips.items()}
    return score_predictions(mrfsoms, np.zeros(len(rows), dtype=bool), units, truth)


def bal_accuracy(
    models: SelfTouchModels, data: TouchData, part: str, split: str, readout: str = "winner"
) -> float:
    """Exact-match accuracy of the associator of `part` on the rows of `split` where `part` is
    touched (thesis Table 5.2): every block it reads out equals its target code."""
    rows = data.rows(split, part=part)
    if len(rows) == 0:
        return float("nan")
    X, Y = _bal_set(data, models.soms, models.mrfsoms, part, rows, models.bal_encoding)
    bal = models.bals[part]
    if models.bal_encoding == "thesis":
        blocks, own = touch_blocks(models.mrfsoms), part
    else:  # the part's own code or zeros: read out with the threshold
        blocks, own = {part: slice(0, Y.shape[1])}, None
    predicted = read_out_touch_vector(bal.forward(X), bal.threshold, readout, blocks, own)
    target = {name: code_units(Y[:, cols] > 0.5) for name, cols in blocks.items()}
    right = np.ones(len(rows), dtype=bool)
    for name in blocks:
        right &= predicted[name] == target[name]
    return float(np.mean(right))


def filter_accuracy(models: SelfTouchModels, data: TouchData, split: str) -> float:
    """Share of the rows of `split` whose touch / no touch the filter gets right."""
    rows = data.rows(split)
    if len(rows) == 0:
        return float("nan")
    predicted = models.filter.predict(data.joints[rows]).astype(bool)
    return float(np.mean(predicted == data.touched[rows]))


def som_rows(data: TouchData, split: str, settings: SOMSettings) -> np.ndarray:
    """The rows a SOM learns from (`train`) or is measured on: touch rows or all rows."""
    return data.rows(split, touch_only=settings.train_rows == "touch")


def _complete_metrics(prefix: str, result: CompleteResult, counts: bool) -> dict[str, Any]:
    metrics: dict[str, Any] = {
        f"{prefix}.success_strict": result.success(),
        f"{prefix}.success_neighbors": result.success(neighbours=True),
        f"{prefix}.touch.success_strict": result.success(touch_only=True),
        f"{prefix}.touch.success_neighbors": result.success(neighbours=True, touch_only=True),
    }
    if counts:
        for name, count in result.counts().items():
            metrics[f"{prefix}.counts.{name}"] = count
        for name, count in result.counts(neighbours=True).items():
            metrics[f"{prefix}.counts_neighbors.{name}"] = count
    return metrics


def evaluate_models(
    models: SelfTouchModels,
    data: TouchData,
    som_settings: SOMSettings | None = None,
    readout: str = "winner",
) -> dict:
    """Every table's numbers for one run, flat keys (`som.<chain>.qe_train`, ...), on the
    train, validation and test splits; the complete model and the baselines on "val" (for
    choosing settings, `complete.val.*`) and "test" (`complete.*`, `baseline.*`)."""
    som_settings = som_settings or SOMSettings()
    metrics: dict[str, Any] = {}
    for chain, som in models.soms.items():
        columns = list(CHAINS[chain])
        for split in SPLITS:
            x = data.joints[np.ix_(som_rows(data, split, som_settings), columns)]
            metrics[f"som.{chain}.qe_{split}"] = som.quantization_error(x) if len(x) else None
            if split == "test":
                metrics[f"som.{chain}.te_test"] = som.topographic_error(x) if len(x) else None
    for kind, mrf in models.mrfsoms.items():
        touches = np.vstack(
            [data.chips[p][data.touched] for p in SKIN_PARTS if part_kind(p) == kind]
        )
        touches = touches[touches.any(axis=1)].astype(np.float64)
        if len(touches):  # share of real touches the winner's mask covers; map units in use
            metrics[f"mrfsom.{kind}.coverage"] = float(mrf.covers(touches).mean())
            metrics[f"mrfsom.{kind}.winners_used"] = int(len(np.unique(mrf.predict(touches))))
    if len(models.soms) == len(CHAINS) and len(models.mrfsoms) == len(MRF_REGIONS):
        for part in models.bals:
            for split in SPLITS:
                metrics[f"bal.{part}.acc_{split}"] = bal_accuracy(
                    models, data, part, split, readout
                )
            metrics[f"bal.{part}.epochs"] = int(models.bals[part].n_epochs_)
    if models.filter is not None:
        for split in SPLITS:
            metrics[f"filter.acc_{split}"] = filter_accuracy(models, data, split)
    if not models.missing():
        for split, prefix in (("val", "complete.val"), ("test", "complete")):
            rows = data.rows(split)
            if len(rows) == 0:
                continue
            result = evaluate_complete(
                models, data.joints[rows], {p: c[rows] for p, c in data.chips.items()}, readout
            )
            metrics.update(_complete_metrics(prefix, result, counts=split == "test"))
    if len(models.mrfsoms) == len(MRF_REGIONS):
        nearest = nearest_neighbour_baseline(models.mrfsoms, data, "test")
        metrics.update(_complete_metrics("baseline.nearest_neighbour", nearest, counts=True))
        metrics["baseline.no_touch.success"] = no_touch_baseline(models.mrfsoms, data).success()
    metrics["data.rows"] = int(len(data.split))
    metrics["data.touch_rows"] = int(data.touched.sum())
    for split in SPLITS:
        metrics[f"data.{split}_rows"] = int(len(data.rows(split)))
        metrics[f"data.{split}_touch_rows"] = int(len(data.rows(split, touch_only=True)))
    if len(data.moves) and (data.moves >= 0).any():
        metrics["data.moves"] = int(len(np.unique(data.moves[data.moves >= 0])))
    leak = data.split_info.get("leak", {})
    for key, value in leak.items():
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            metrics[f"split.leak.{key}"] = value
    for name, seconds in models.seconds.items():
        metrics[f"seconds.{name.replace(' ', '.')}"] = seconds
    # an empty set (no test row touching a part) has no accuracy: None, which JSON can hold
    return {
        k: None if isinstance(v, float) and not np.isfinite(v) else v for k, v in metrics.items()
    }
