"""Self-touch learning (seed 001 chapters 4-6, SPEC 6.1-6.5): train every model from a dataset
and score the complete model.

The models of one run and what each sees (joints are the dataset's 32 normalized joints, left
arm 0-15 then right arm 16-31; chips are the 64 binary chips):

- four SOMs, one per *chain* (`CHAINS`): a "forearm" chain is one arm's joints 0-4
  (shoulder, elbow), a "hand" chain its joints 5-15 (wrist, fingers); trained on the training
  rows (by default those with a touch);
- two MRF-SOMs, one per skin kind ("forearm": 23 chips, "hand": 9), trained on synthetic
  touches; the left and right part of a kind share one map (their chips are numbered alike);
- four BAL associators, one per *touched part* (`SKIN_PARTS`): input = the four SOM winners
  one-hot and concatenated (4 ones, `encode_proprioception`); output = the part's MRF-SOM
  winner one-hot, or all zeros when the part is not touched (`encode_touch`). Trained on the
  training rows with a touch. The four outputs side by side are the thesis' touch vector (one
  one per touched part: 2 ones for "right hand touches left forearm");
- the touch filter (Keras MLP) on all rows: touch anywhere or not.

Complete model (SPEC 6.5, seed 001 ch. 6), per test row: the filter decides touch / no touch;
a touch row goes through the SOMs and the four associators, whose thresholded outputs must equal
the MRF-SOM code of the real touch on every part. Outcomes: Correct (no touch filtered out, or
touch with every part right), Ghost (filter said touch, there was none), Missed (touch filtered
out), Other (a touch with some part wrong). "Neighbours" scoring also accepts, on a touched
part, a single predicted unit that is a map neighbour of the MRF-SOM winner (thesis §6.4).

This reading of the thesis is a choice, documented here: the thesis trains "4 associators, one
per touched part", each on "full proprioceptive information (both arms) with one MRF-SOM"; we
train each on every touch row so that a zero output says "this part is not touched", which
lets the complete model say *where* a touch is without being told. The BAL accuracy on just the
rows where the part is touched (the thesis' per-part sets) is reported as well
(`acc_test_touched`). No pybullet here.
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
    "CompleteResult",
    "SelfTouchModels",
    "TouchData",
    "encode_proprioception",
    "encode_touch",
    "evaluate_complete",
    "evaluate_models",
    "load_models",
    "read_out",
    "touch_data",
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
@dataclass
class TouchData:
    """The arrays of one dataset the models need, row-aligned.

    `joints`: (n, 32) normalized joints; `chips`: part -> (n, n_chips) uint8; `touched`: (n,)
    any chip touched; `split`: (n,) "train" / "test"; `ranges`: (16, 2) degrees, the
    normalization table the dataset was built with; `motors`: (n, 32) joints in degrees.
    """

    joints: np.ndarray
    chips: dict[str, np.ndarray]
    touched: np.ndarray
    split: np.ndarray
    ranges: np.ndarray
    motors: np.ndarray

    def rows(self, split: str, *, touch_only: bool = False) -> np.ndarray:
        """Row indices of a split ("train", "test" or "all"), optionally only touch rows."""
        mask = np.ones(len(self.split), bool) if split == "all" else self.split == split
        if touch_only:
            mask &= self.touched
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
    return TouchData(
        joints=joints,
        chips={part: dataset.chips(part) for part in SKIN_PARTS},
        touched=touched.astype(bool),
        split=split,
        ranges=ranges,
        motors=dataset.joints,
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
    rows = data.rows("train", touch_only=settings.train_rows == "touch")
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


def _validation_split(n: int, fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    order = np.random.default_rng(seed).permutation(n)
    n_val = int(round(fraction * n))
    return np.sort(order[n_val:]), np.sort(order[:n_val])


def train_bal(
    data: TouchData,
    soms: Mapping[str, SOM],
    mrfsoms: Mapping[str, MRFSOM],
    part: str,
    settings: BALSettings,
    seed: int,
) -> BAL:
    """Fit the associator of one touched part on the training rows with a touch (SPEC 6.3)."""
    if part not in SKIN_PARTS:
        raise ValueError(f"unknown skin part {part!r}; expected one of {SKIN_PARTS}")
    rows = data.rows("train", touch_only=True)
    if len(rows) == 0:
        raise ValueError(f"BAL {part}: the training split has no touch rows")
    X = encode_proprioception(soms, data.joints[rows])
    Y = encode_touch(mrfsoms, part, data.chips[part][rows])
    if settings.unique_pairs:  # first row of each distinct (input, target) pair, in row order
        _, first = np.unique(np.hstack([X, Y]), axis=0, return_index=True)
        X, Y = X[np.sort(first)], Y[np.sort(first)]
    # without early stopping the test rows only feed the per-epoch history (train/test curves
    # of thesis Fig. 5.5); early stopping watches a share of the training rows instead
    test_rows = data.rows("test", touch_only=True)
    validation = None
    if len(test_rows):
        validation = (
            encode_proprioception(soms, data.joints[test_rows]),
            encode_touch(mrfsoms, part, data.chips[part][test_rows]),
        )
    if settings.validation_fraction > 0:
        fit_rows, val_rows = _validation_split(len(X), settings.validation_fraction, seed)
        validation = (X[val_rows], Y[val_rows])
        X, Y = X[fit_rows], Y[fit_rows]
    bal = BAL(
        hidden=settings.hidden, learning_rate=settings.learning_rate,
        learning_rate_backward=settings.learning_rate_backward,
        learning_rate_decay=settings.learning_rate_decay, epochs=settings.epochs,
        weight_scale=settings.weight_scale, threshold=settings.threshold,
        enhancement=settings.enhancement, early_stopping=settings.early_stopping,
        early_stopping_target=settings.early_stopping_target, random_state=seed,
    )  # fmt: skip
    return bal.fit(X, Y, validation=validation)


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
    BAL, `filter` a TouchFilter (or None), `seconds` model name -> training wall time."""

    soms: dict[str, SOM] = field(default_factory=dict)
    mrfsoms: dict[str, MRFSOM] = field(default_factory=dict)
    bals: dict[str, BAL] = field(default_factory=dict)
    filter: Any = None
    seconds: dict[str, float] = field(default_factory=dict)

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
        paths += [save_bal(directory / f"bal-{p}.npz", m, p) for p, m in self.bals.items()]
        if self.filter is not None:
            paths.append(self.filter.save(directory / "filter.keras", {"role": "filter"}))
        return paths


def save_som(path: Path, som: SOM, chain: str) -> Path:
    return save_model(path, som, {"role": "som", "chain": chain, "columns": list(CHAINS[chain])})


def save_mrfsom(path: Path, mrf: MRFSOM, kind: str) -> Path:
    return save_model(path, mrf, {"role": "mrfsom", "kind": kind})


def save_bal(path: Path, bal: BAL, part: str) -> Path:
    return save_model(path, bal, {"role": "bal", "part": part})


def load_models(directory: str | Path) -> SelfTouchModels:
    """Every devrobot model file in `directory`, sorted by the role its metadata names.

    Two files of the same role and key (two SOMs of one chain) are an error naming both.
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise ModelFileError(f"{directory}: no such model directory")
    models = SelfTouchModels()
    seen: dict[tuple[str, str], Path] = {}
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
    filters = sorted(directory.glob("*.keras"))
    if len(filters) > 1:
        raise ModelFileError(f"{directory}: more than one touch filter: {filters}")
    if filters:
        from devrobot.models.touch_filter import TouchFilter

        models.filter = TouchFilter.load(filters[0])
    return models


def train_models(
    data: TouchData,
    seed: int,
    som: SOMSettings,
    mrfsom: MRFSOMSettings,
    bal: BALSettings,
    filter_settings: FilterSettings | None,
    progress: Progress = _quiet,
) -> SelfTouchModels:
    """Train all models of one run; each model gets its own child seed of `seed`."""
    seeds = np.random.SeedSequence(seed).generate_state(16)
    models = SelfTouchModels()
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
    for k, chain in enumerate(CHAINS):
        models.soms[chain] = timed(
            f"som {chain}", lambda c=chain, k=k: train_som(data, c, som, int(seeds[k]))
        )
    for k, kind in enumerate(MRF_REGIONS):
        models.mrfsoms[kind] = timed(
            f"mrfsom {kind}", lambda kd=kind, k=k: train_mrfsom(kd, mrfsom, int(seeds[4 + k]))
        )
    if not has_touch:
        progress("  no touch in the training split: no BAL associators")
    for k, part in enumerate(SKIN_PARTS if has_touch else ()):
        models.bals[part] = timed(
            f"bal {part}",
            lambda p=part, k=k: train_bal(
                data, models.soms, models.mrfsoms, p, bal, int(seeds[6 + k])
            ),
        )
    if filter_settings is not None:
        models.filter = timed("filter", lambda: train_filter(data, filter_settings, int(seeds[10])))
    return models


# --- evaluation --------------------------------------------------------------------------------
@dataclass
class CompleteResult:
    """Complete-model outcome per evaluated row (`OUTCOMES` index), strict and with neighbours.

    `strict`, `neighbours`: (n,) int8 index into `OUTCOMES`; `filter_touch`: (n,) bool filter
    output; `truth_touch`: (n,) bool.
    """

    strict: np.ndarray
    neighbours: np.ndarray
    filter_touch: np.ndarray
    truth_touch: np.ndarray

    def counts(self, neighbours: bool = False) -> dict[str, int]:
        outcome = self.neighbours if neighbours else self.strict
        return {name: int(np.sum(outcome == k)) for k, name in enumerate(OUTCOMES)}

    def success(self, neighbours: bool = False) -> float:
        outcome = self.neighbours if neighbours else self.strict
        return float(np.mean(outcome == 0)) if len(outcome) else float("nan")


def _block_matches(
    predicted: np.ndarray, winners: np.ndarray, adjacency: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Per row: predicted one-hot block equals the winner's code (strict); or, for a touched
    part, a single predicted unit that is the winner or one of its map neighbours."""
    n, units = predicted.shape
    truth = np.zeros((n, units), dtype=bool)
    touched = winners >= 0
    truth[np.flatnonzero(touched), winners[touched]] = True
    strict = np.all(predicted == truth, axis=1)
    single = predicted.sum(axis=1) == 1
    unit = np.argmax(predicted, axis=1)
    near = np.zeros(n, dtype=bool)
    rows = np.flatnonzero(touched & single)
    near[rows] = adjacency[winners[rows], unit[rows]] | (winners[rows] == unit[rows])
    return strict, strict | near


def evaluate_complete(
    models: SelfTouchModels,
    joints: np.ndarray,
    chips: Mapping[str, np.ndarray],
    readout: str = "winner",
) -> CompleteResult:
    """Run filter -> SOMs -> BALs on `joints` (n, 32) and score against the MRF-SOM code of
    the real touch `chips` (part -> (n, n_chips)); see the module docstring."""
    missing = models.missing()
    if missing:
        raise ValueError(f"the complete model needs {', '.join(missing)}")
    n = len(joints)
    truth_touch = np.zeros(n, dtype=bool)
    for part in SKIN_PARTS:
        truth_touch |= np.asarray(chips[part]).any(axis=1)
    filter_touch = models.filter.predict(joints).astype(bool)
    strict = np.zeros(n, dtype=np.int8)  # OUTCOMES index; 0 = correct
    strict[filter_touch & ~truth_touch] = OUTCOMES.index("ghost")
    strict[~filter_touch & truth_touch] = OUTCOMES.index("missed")
    neighbours = strict.copy()
    rows = np.flatnonzero(filter_touch & truth_touch)
    if len(rows):
        code = encode_proprioception(models.soms, joints[rows])
        all_strict = np.ones(len(rows), dtype=bool)
        all_near = np.ones(len(rows), dtype=bool)
        for part in SKIN_PARTS:
            mrf = models.mrfsoms[part_kind(part)]
            winners = mrf_winners(models.mrfsoms, part, np.asarray(chips[part])[rows])
            predicted = read_out(models.bals[part], code, readout)
            ok, ok_near = _block_matches(predicted, winners, mrf.map_adjacency())
            all_strict &= ok
            all_near &= ok_near
        strict[rows[~all_strict]] = OUTCOMES.index("other")
        neighbours[rows[~all_near]] = OUTCOMES.index("other")
    return CompleteResult(strict, neighbours, filter_touch, truth_touch)


def read_out(bal: BAL, X: np.ndarray, readout: str = "winner") -> np.ndarray:
    """(n, units) bool touch code an associator predicts for the proprioceptive code `X`.

    "threshold": the thesis rule, every output above ``bal.threshold`` is 1 (``bal.predict``);
    "winner": the output is one MRF-SOM's one-hot block, so only its strongest unit can be the
    winner: 1 there if above ``bal.threshold``, all zeros (part not touched) otherwise.
    """
    if readout == "threshold":
        return bal.predict(X).astype(bool)
    if readout != "winner":
        raise ValueError(f"readout must be 'threshold' or 'winner', got {readout!r}")
    activations = bal.forward(X)
    code = np.zeros(activations.shape, dtype=bool)
    strongest = np.argmax(activations, axis=1)
    rows = np.flatnonzero(activations[np.arange(len(X)), strongest] > bal.threshold)
    code[rows, strongest[rows]] = True
    return code


def _accuracy(bal: BAL, X: np.ndarray, Y: np.ndarray, readout: str) -> float:
    if len(X) == 0:
        return float("nan")
    return float(np.mean(np.all(read_out(bal, X, readout) == (Y > 0.5), axis=1)))


def evaluate_models(
    models: SelfTouchModels,
    data: TouchData,
    som_settings: SOMSettings | None = None,
    readout: str = "winner",
) -> dict:
    """Every table's numbers for one run, flat keys (`som.<chain>.qe_train`, ...); the SOMs'
    errors are measured on the rows `som_settings.train_rows` names, the associators are read
    out with `readout` (see `read_out`)."""
    som_settings = som_settings or SOMSettings()
    metrics: dict[str, Any] = {}
    som_train = data.rows("train", touch_only=som_settings.train_rows == "touch")
    som_test = data.rows("test", touch_only=som_settings.train_rows == "touch")
    for chain, som in models.soms.items():
        columns = list(CHAINS[chain])
        train_x = data.joints[np.ix_(som_train, columns)]
        test_x = data.joints[np.ix_(som_test, columns)]
        metrics[f"som.{chain}.qe_train"] = som.quantization_error(train_x)
        metrics[f"som.{chain}.qe_test"] = som.quantization_error(test_x) if len(test_x) else None
        metrics[f"som.{chain}.te_test"] = som.topographic_error(test_x) if len(test_x) else None
    for kind, mrf in models.mrfsoms.items():
        touches = np.vstack(
            [data.chips[p][data.touched] for p in SKIN_PARTS if part_kind(p) == kind]
        )
        touches = touches[touches.any(axis=1)].astype(np.float64)
        if len(touches):  # share of real touches some winner's mask covers; map units in use
            metrics[f"mrfsom.{kind}.coverage"] = float(mrf.covers(touches).mean())
            metrics[f"mrfsom.{kind}.winners_used"] = int(len(np.unique(mrf.predict(touches))))
    if len(models.bals) == len(SKIN_PARTS) and len(models.soms) == len(CHAINS):
        for split in ("train", "test"):
            rows = data.rows(split, touch_only=True)
            X = encode_proprioception(models.soms, data.joints[rows])
            for part, bal in models.bals.items():
                chips = data.chips[part][rows]
                Y = encode_touch(models.mrfsoms, part, chips)
                metrics[f"bal.{part}.acc_{split}"] = _accuracy(bal, X, Y, readout)
                on_part = chips.any(axis=1)
                metrics[f"bal.{part}.acc_{split}_touched"] = _accuracy(
                    bal, X[on_part], Y[on_part], readout
                )
        for part, bal in models.bals.items():
            metrics[f"bal.{part}.epochs"] = int(bal.n_epochs_)
    if models.filter is not None:
        for split in ("train", "test"):
            rows = data.rows(split)
            predicted = models.filter.predict(data.joints[rows]).astype(bool)
            metrics[f"filter.acc_{split}"] = float(np.mean(predicted == data.touched[rows]))
    if not models.missing():
        rows = data.rows("test")
        result = evaluate_complete(
            models, data.joints[rows], {p: c[rows] for p, c in data.chips.items()}, readout
        )
        metrics["complete.success_strict"] = result.success()
        metrics["complete.success_neighbors"] = result.success(neighbours=True)
        for name, count in result.counts().items():
            metrics[f"complete.counts.{name}"] = count
        for name, count in result.counts(neighbours=True).items():
            metrics[f"complete.counts_neighbors.{name}"] = count
    metrics["data.rows"] = int(len(data.split))
    metrics["data.touch_rows"] = int(data.touched.sum())
    metrics["data.train_touch_rows"] = int(len(data.rows("train", touch_only=True)))
    metrics["data.test_rows"] = int(len(data.rows("test")))
    for name, seconds in models.seconds.items():
        metrics[f"seconds.{name.replace(' ', '.')}"] = seconds
    # an empty set (no test row touching a part) has no accuracy: None, which JSON can hold
    return {
        k: None if isinstance(v, float) and not np.isfinite(v) else v for k, v in metrics.items()
    }
