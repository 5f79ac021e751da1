"""Self-touch learning end to end: encodings, the complete model's scoring, model files, the
`train` / `evaluate` / `experiment` commands on a real (short) babbling recording."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from devrobot.cli import main
from devrobot.config import (
    BALSettings,
    ConfigError,
    FilterSettings,
    MRFSOMSettings,
    SelfTouchConfig,
    SessionConfig,
    SOMSettings,
    load_config,
)
from devrobot.icub import SKIN_PARTS
from devrobot.io.dataset_files import read_dataset
from devrobot.models import ModelFileError
from devrobot.pipeline import selftouch as st
from devrobot.pipeline.experiment import aggregate, run_experiment
from devrobot.session import BabbleSession

REPO = Path(__file__).resolve().parents[2]

TINY_SOM = SOMSettings(hand_grid=(3, 3), forearm_grid=(3, 4), epochs=10)
TINY_MRF = MRFSOMSettings(forearm_grid=(4, 3), hand_grid=(3, 3), forearm_sizes=(1, 2), epochs=3)
TINY_BAL = BALSettings(hidden=12, epochs=5)


@pytest.fixture(scope="module")
def dataset_dir(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("selftouch")
    BabbleSession(SessionConfig(duration=20.0, seed=3), root / "run", progress=False).run()
    assert main(["dataset", "build", str(root / "run"), "--out", str(root / "dataset")]) == 0
    return root / "dataset"


@pytest.fixture(scope="module")
def data(dataset_dir) -> st.TouchData:
    return st.touch_data(read_dataset(dataset_dir))


@pytest.fixture(scope="module")
def soms_mrfs(data):
    soms = {chain: st.train_som(data, chain, TINY_SOM, seed=k) for k, chain in enumerate(st.CHAINS)}
    mrfs = {kind: st.train_mrfsom(kind, TINY_MRF, seed=1) for kind in st.MRF_REGIONS}
    return soms, mrfs


# --- encodings ----------------------------------------------------------------------------------
def test_touch_data_rows_agree_with_the_dataset(dataset_dir, data):
    frame = read_dataset(dataset_dir).frame
    assert data.joints.shape == (len(frame), 32) and data.motors.shape == (len(frame), 32)
    assert data.touched.sum() == frame[[f"touched_{p}" for p in SKIN_PARTS]].any(axis=1).sum()
    assert 0 < data.touched.sum() < len(frame)  # the babbling touched and also did not
    assert set(data.split) == {"train", "test"}
    capped = st.touch_data(read_dataset(dataset_dir), samples=100)
    assert len(capped.split) == 100
    order = np.argsort(frame["time"].to_numpy(), kind="stable")[:100]
    np.testing.assert_array_equal(capped.joints, data.joints[np.sort(order)])


def test_chains_split_each_arm_into_shoulder_elbow_and_wrist_hand_joints():
    assert st.CHAINS["left_forearm"] == (0, 1, 2, 3, 4)
    assert st.CHAINS["right_hand"] == tuple(range(21, 32))
    assert sorted(c for cols in st.CHAINS.values() for c in cols) == list(range(32))


def test_proprioceptive_code_has_one_winner_per_som(data, soms_mrfs):
    soms, _ = soms_mrfs
    code = st.encode_proprioception(soms, data.joints)
    assert code.shape == (len(data.joints), 12 + 9 + 12 + 9)  # CHAINS order: forearm first
    np.testing.assert_array_equal(code.sum(axis=1), 4)
    # the block of the left forearm is the SOM's own winner on joints 0-4
    winners = soms["left_forearm"].predict(data.joints[:, :5])
    np.testing.assert_array_equal(np.argmax(code[:, :12], axis=1), winners)


def test_touch_code_is_the_mrf_winner_or_zeros_when_the_part_is_untouched(data, soms_mrfs):
    _, mrfs = soms_mrfs
    for part in SKIN_PARTS:
        chips = data.chips[part]
        code = st.encode_touch(mrfs, part, chips)
        touched = chips.any(axis=1)
        np.testing.assert_array_equal(code.sum(axis=1), touched.astype(float))
        if touched.any():
            kind = "hand" if part.endswith("hand") else "forearm"
            expected = mrfs[kind].predict(chips[touched].astype(float))
            np.testing.assert_array_equal(np.argmax(code[touched], axis=1), expected)


# --- complete-model scoring on hand-made predictions --------------------------------------------
class _FixedFilter:
    def __init__(self, says_touch):
        self.says_touch = np.asarray(says_touch)

    def predict(self, X):
        return self.says_touch[: len(X)].astype(np.int64)


class _FixedBAL:
    threshold = 0.4

    def __init__(self, prediction):
        self.prediction = np.asarray(prediction, dtype=bool)

    def predict(self, X):
        assert len(X) == len(self.prediction), "only the rows the filter passed reach the BAL"
        return self.prediction

    def forward(self, X):
        return np.where(self.predict(X), 0.9, 0.1)


def _scoring_models(soms_mrfs, filter_says, predictions):
    soms, mrfs = soms_mrfs
    return st.SelfTouchModels(
        soms=soms,
        mrfsoms=mrfs,
        bals={part: _FixedBAL(predictions[part]) for part in SKIN_PARTS},
        filter=_FixedFilter(filter_says),
    )


def test_complete_model_counts_each_outcome(soms_mrfs):
    _, mrfs = soms_mrfs
    n_hand, n_forearm = (mrfs[k].weights_.shape[0] for k in ("hand", "forearm"))
    chips = {p: np.zeros((5, 9 if p.endswith("hand") else 23), np.uint8) for p in SKIN_PARTS}
    # rows: 0 no touch/filtered out, 1 no touch/passed (ghost), 2 touch/filtered out (missed),
    # 3 touch on left hand, BAL right (correct), 4 touch on left hand, BAL wrong part (other)
    for row in (2, 3, 4):
        chips["left_hand"][row, 0] = 1
    filter_says = [0, 1, 0, 1, 1]
    winner = int(mrfs["hand"].predict(chips["left_hand"][3:4].astype(float))[0])
    passed = 2  # rows 3, 4 reach the BALs (touch, and the filter said so; a ghost is a ghost)
    predictions = {
        p: np.zeros((passed, n_hand if p.endswith("hand") else n_forearm), bool) for p in SKIN_PARTS
    }
    predictions["left_hand"][0, winner] = True  # row 3: exactly the winner
    predictions["right_hand"][1, 0] = True  # row 4: a touch on the wrong part
    predictions["left_hand"][1, winner] = True
    models = _scoring_models(soms_mrfs, filter_says, predictions)
    result = st.evaluate_complete(models, np.full((5, 32), 0.5), chips)
    assert [st.OUTCOMES[k] for k in result.strict] == [
        "correct",
        "ghost",
        "missed",
        "correct",
        "other",
    ]
    assert result.counts() == {"correct": 2, "ghost": 1, "missed": 1, "other": 1}
    assert result.success() == pytest.approx(0.4)


def test_neighbour_scoring_accepts_only_a_single_unit_next_to_the_winner(soms_mrfs):
    _, mrfs = soms_mrfs
    hand = mrfs["hand"]
    n_hand, n_forearm = hand.weights_.shape[0], mrfs["forearm"].weights_.shape[0]
    chips = {p: np.zeros((3, 9 if p.endswith("hand") else 23), np.uint8) for p in SKIN_PARTS}
    chips["left_hand"][:, 0] = 1
    winner = int(hand.predict(chips["left_hand"][:1].astype(float))[0])
    adjacency = hand.map_adjacency()
    neighbour = int(np.flatnonzero(adjacency[winner])[0])
    far = int(np.flatnonzero(~adjacency[winner] & (np.arange(n_hand) != winner))[0])
    predictions = {
        p: np.zeros((3, n_hand if p.endswith("hand") else n_forearm), bool) for p in SKIN_PARTS
    }
    predictions["left_hand"][0, neighbour] = True  # a neighbour: correct with neighbours
    predictions["left_hand"][1, far] = True  # far away: wrong either way
    predictions["left_hand"][2, [winner, neighbour]] = True  # two units: wrong either way
    models = _scoring_models(soms_mrfs, [1, 1, 1], predictions)
    result = st.evaluate_complete(models, np.full((3, 32), 0.5), chips, readout="threshold")
    assert [st.OUTCOMES[k] for k in result.strict] == ["other"] * 3
    assert [st.OUTCOMES[k] for k in result.neighbours] == ["correct", "other", "other"]


def test_winner_readout_keeps_the_strongest_unit_above_the_threshold():
    class Outputs:
        threshold = 0.4

        def forward(self, X):
            return np.array([[0.1, 0.45, 0.5], [0.3, 0.2, 0.1], [0.9, 0.2, 0.95]])

        def predict(self, X):
            return self.forward(X) > self.threshold

    winner = st.read_out(Outputs(), np.zeros((3, 1)), "winner")
    np.testing.assert_array_equal(winner, [[0, 0, 1], [0, 0, 0], [0, 0, 1]])
    thesis = st.read_out(Outputs(), np.zeros((3, 1)), "threshold")
    np.testing.assert_array_equal(thesis, [[0, 1, 1], [0, 0, 0], [1, 0, 1]])
    with pytest.raises(ValueError, match="readout"):
        st.read_out(Outputs(), np.zeros((3, 1)), "vote")


def test_complete_model_refuses_a_partial_model_set(soms_mrfs):
    soms, mrfs = soms_mrfs
    with pytest.raises(ValueError, match="bal left_hand"):
        st.evaluate_complete(st.SelfTouchModels(soms=soms, mrfsoms=mrfs), np.zeros((1, 32)), {})


# --- training, files ----------------------------------------------------------------------------
def test_bal_learns_from_unique_pairs_and_files_round_trip(data, soms_mrfs, tmp_path):
    soms, mrfs = soms_mrfs
    bal = st.train_bal(data, soms, mrfs, "left_hand", TINY_BAL, seed=0)
    rows = data.rows("train", touch_only=True)
    pairs = np.hstack([
        st.encode_proprioception(soms, data.joints[rows]),
        st.encode_touch(mrfs, "left_hand", data.chips["left_hand"][rows]),
    ])  # fmt: skip
    assert bal.n_features_in_ == pairs.shape[1] - mrfs["hand"].weights_.shape[0]
    assert len(np.unique(pairs, axis=0)) < len(rows)  # held poses repeat rows...
    # ...and the history's validation curve is the test split (thesis Fig. 5.5)
    assert len(bal.history_["validation_error_forward"]) == bal.n_epochs_
    models = st.SelfTouchModels(soms=soms, mrfsoms=mrfs, bals={"left_hand": bal})
    models.save(tmp_path / "models")
    loaded = st.load_models(tmp_path / "models")
    assert sorted(loaded.soms) == sorted(st.CHAINS) and sorted(loaded.mrfsoms) == [
        "forearm",
        "hand",
    ]
    code = st.encode_proprioception(soms, data.joints[:50])
    np.testing.assert_array_equal(loaded.bals["left_hand"].predict(code), bal.predict(code))
    assert loaded.bals["left_hand"].history_ == bal.history_
    assert loaded.mrfsoms["forearm"].region_names_ == mrfs["forearm"].region_names_
    np.testing.assert_array_equal(
        loaded.mrfsoms["hand"].predict(np.eye(9)), mrfs["hand"].predict(np.eye(9))
    )
    assert "bal right_hand" in loaded.missing() and "filter" in loaded.missing()


def test_thesis_early_stopping_on_a_share_of_the_unique_training_pairs(data, soms_mrfs):
    soms, mrfs = soms_mrfs
    settings = BALSettings(
        hidden=8, epochs=6, early_stopping=True, early_stopping_target=0.0,
        validation_fraction=0.25, unique_pairs=True,
    )  # fmt: skip
    bal = st.train_bal(data, soms, mrfs, "right_forearm", settings, seed=0)
    assert bal.stopped_early_ and bal.n_epochs_ == 3  # target reached: stop after half
    assert bal.n_features_in_ == 12 + 9 + 12 + 9


def test_two_files_of_one_role_are_an_error_naming_both(soms_mrfs, tmp_path):
    soms, _ = soms_mrfs
    st.save_som(tmp_path / "a.npz", soms["left_hand"], "left_hand")
    st.save_som(tmp_path / "b.npz", soms["left_hand"], "left_hand")
    with pytest.raises(ModelFileError, match=r"b\.npz and .*a\.npz"):
        st.load_models(tmp_path)


# --- commands -----------------------------------------------------------------------------------
def test_train_and_evaluate_commands(dataset_dir, tmp_path, capsys):
    models = tmp_path / "models"
    for chain in st.CHAINS:
        args = ["train", "som", str(dataset_dir), "--part", chain, "--grid", "3x4"]
        assert main(args + ["--epochs", "5", "--out", str(models / f"som-{chain}")]) == 0
    assert main(["train", "mrfsom", "--part", "forearm", "--grid", "4x3", "--mask", "quadrants",
                 "--epochs", "2", "--out", str(models / "mrf-forearm")]) == 0  # fmt: skip
    assert main(["train", "mrfsom", "--part", "hand", "--grid", "3x3", "--epochs", "2",
                 "--out", str(models / "mrf-hand")]) == 0  # fmt: skip
    for part in SKIN_PARTS:
        assert main(["train", "bal", str(dataset_dir), "--touched", part, "--hidden", "10",
                     "--epochs", "3", "--out", str(models / f"bal-{part}")]) == 0  # fmt: skip
    assert main(["train", "filter", str(dataset_dir), "--epochs", "2",
                 "--out", str(models / "filter")]) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert "quantization error test" in out and "test accuracy" in out
    assert (models / "filter.keras").is_file() and (models / "som-left_hand.npz").is_file()
    report = tmp_path / "report"
    assert main(["evaluate", "selftouch", str(dataset_dir), "--models", str(models),
                 "--out", str(report), "--no-renders"]) == 0  # fmt: skip
    metrics = json.loads((report / "results.json").read_text())["metrics"]
    for key in ("som.left_hand.qe_test", "bal.right_forearm.acc_test", "filter.acc_test",
                "complete.success_strict", "complete.counts.ghost"):  # fmt: skip
        assert key in metrics
    counts = sum(metrics[f"complete.counts.{k}"] for k in st.OUTCOMES)
    assert counts == metrics["data.test_rows"]
    text = (report / "report.md").read_text()
    assert "Table 5.1" in text and "![mrfsom_forearm](figures/mrfsom_forearm.png)" in text


def test_train_bal_without_maps_names_what_is_missing(dataset_dir, tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    code = main(["train", "bal", str(dataset_dir), "--models", str(tmp_path / "empty"),
                 "--out", str(tmp_path / "bal")])  # fmt: skip
    assert code == 2
    assert "missing: som left_forearm" in capsys.readouterr().err


def test_bad_grid_is_a_clear_error(dataset_dir, capsys):
    assert main(["train", "som", str(dataset_dir), "--grid", "9by12", "--out", "x"]) == 2
    assert "ROWSxCOLS" in capsys.readouterr().err


# --- the experiment -----------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["selftouch", "selftouch-large-maps"])
def test_experiment_config_file_loads_and_rejects_unknown_keys(tmp_path, name):
    config = load_config(REPO / "experiments" / f"{name}.toml", SelfTouchConfig)
    assert config.name == name and len(config.seeds) >= 5 and config.samples == 10_000
    assert config.bal.threshold == 0.4 and config.filter.hidden == (64, 70)
    bad = tmp_path / "bad.toml"
    bad.write_text("[bal]\nhiden = 3\n")
    with pytest.raises(ConfigError, match=r"bad\.toml.*bal.*hiden"):
        load_config(bad, SelfTouchConfig)


def test_aggregate_gives_mean_and_std_over_seeds():
    metrics = aggregate({1: {"a": 0.5, "b": None}, 2: {"a": 1.0, "b": 2.0}})
    assert metrics["a"] == {"mean": 0.75, "std": 0.25, "values": [0.5, 1.0]}
    assert metrics["b"]["mean"] == 2.0 and metrics["b"]["values"] == [None, 2.0]


def test_experiment_runs_every_seed_writes_results_and_resumes(tmp_path, capsys):
    config = SelfTouchConfig(
        name="tiny", seeds=(1, 2), duration=6.0, som=TINY_SOM, mrfsom=TINY_MRF, bal=TINY_BAL,
        filter=FilterSettings(hidden=(8,), epochs=2),
    )  # fmt: skip
    result = run_experiment(config, tmp_path / "exp", figures=False, progress=lambda _: None)
    results = json.loads((tmp_path / "exp" / "results.json").read_text())
    assert results["seeds"] == [1, 2] and results == result.results
    for key in ("som.left_forearm.qe_train", "bal.left_hand.acc_test", "filter.acc_test",
                "complete.success_strict", "complete.success_neighbors",
                "complete.counts.correct", "complete.counts.other"):  # fmt: skip
        assert set(results["metrics"][key]) == {"mean", "std", "values"}
        assert len(results["metrics"][key]["values"]) == 2
    assert results["thesis"]["bal.left_hand.acc_test"] == pytest.approx(0.8028)
    # the two seeds babbled differently
    seed_rows = results["metrics"]["data.rows"]["values"]
    first = json.loads((tmp_path / "exp" / "seed-1" / "metrics.json").read_text())
    assert first["data.rows"] == seed_rows[0]
    # a second run finds every seed done and recomputes nothing
    stamp = (tmp_path / "exp" / "seed-1" / "metrics.json").stat().st_mtime_ns
    again = run_experiment(config, tmp_path / "exp", figures=False, progress=lambda _: None)
    assert (tmp_path / "exp" / "seed-1" / "metrics.json").stat().st_mtime_ns == stamp
    assert again.results["metrics"] == results["metrics"]
    # the same config elsewhere gives the same numbers (timings aside)
    twin = run_experiment(config, tmp_path / "twin", figures=False, progress=lambda _: None)

    def numbers(metrics):
        return {k: v for k, v in metrics.items() if not k.startswith("seconds.")}

    assert numbers(twin.results["metrics"]) == numbers(results["metrics"])
    other = SelfTouchConfig(name="tiny", seeds=(1, 2), duration=7.0)
    with pytest.raises(ValueError, match="another config"):
        run_experiment(other, tmp_path / "exp", figures=False, progress=lambda _: None)


@pytest.mark.slow
def test_models_learn_the_self_touch_of_a_real_babbling_session(tmp_path):
    """One seed of the experiment's settings (fewer filter epochs): every stage must learn."""
    config = load_config(REPO / "experiments" / "selftouch.toml", SelfTouchConfig)
    config = SelfTouchConfig(
        name="one-seed", seeds=(4,), duration=config.duration, samples=config.samples,
        som=config.som, mrfsom=config.mrfsom, bal=config.bal,
        filter=FilterSettings(epochs=100, batch_size=256),
    )  # fmt: skip
    metrics = run_experiment(config, tmp_path, figures=False, progress=lambda _: None)
    metrics = {k: v["mean"] for k, v in metrics.results["metrics"].items()}
    assert metrics["data.rows"] == 10_000
    for chain in st.CHAINS:
        assert metrics[f"som.{chain}.qe_test"] < 0.03  # thesis Table 5.1: 0.011-0.022
    for part in SKIN_PARTS:
        assert metrics[f"bal.{part}.acc_test"] > 0.85
    assert metrics["filter.acc_test"] > 0.93
    assert metrics["complete.success_strict"] > 0.85
    assert metrics["complete.success_neighbors"] >= metrics["complete.success_strict"]
