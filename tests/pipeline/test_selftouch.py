"""Self-touch learning end to end: encodings, the complete model's scoring, model files, the
`train` / `evaluate` / `experiment` commands on a real (short) babbling recording."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from devrobot.cli import main
from devrobot.config import (
    SELFTOUCH_SESSION,
    BALSettings,
    ConfigError,
    FilterSettings,
    MRFSOMSettings,
    SelfTouchConfig,
    SOMSettings,
    load_config,
    replace,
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


TINY_SESSION = replace(SELFTOUCH_SESSION, samples=600)


@pytest.fixture(scope="module")
def dataset_dir(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("selftouch")
    BabbleSession(replace(TINY_SESSION, seed=3), root / "run", progress=False).run()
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
    assert set(data.split) == {"train", "val", "test"}
    assert len(data.moves) == len(frame) and (data.moves >= 0).all()
    assert data.split_info["kind"] == "move"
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
    """An associator whose outputs are given: 0.9 where `prediction` is set, else 0.1."""

    threshold = 0.4

    def __init__(self, prediction):
        self.prediction = np.asarray(prediction, dtype=bool)

    def predict(self, X):
        assert len(X) == len(self.prediction), "only the rows the filter passed reach the BAL"
        return self.prediction

    def forward(self, X):
        return np.where(self.predict(X), 0.9, 0.1)


def _part_width(mrfs, part):
    return mrfs["hand" if part.endswith("hand") else "forearm"].weights_.shape[0]


def _no_chips(n):
    return {p: np.zeros((n, 9 if p.endswith("hand") else 23), np.uint8) for p in SKIN_PARTS}


def _scoring_models(soms_mrfs, filter_says, predictions, encoding="part"):
    soms, mrfs = soms_mrfs
    return st.SelfTouchModels(
        soms=soms,
        mrfsoms=mrfs,
        bals={part: _FixedBAL(predictions[part]) for part in SKIN_PARTS},
        filter=_FixedFilter(filter_says),
        bal_encoding=encoding,
    )


def test_complete_model_counts_each_outcome(soms_mrfs):
    _, mrfs = soms_mrfs
    chips = _no_chips(5)
    # rows: 0 no touch/filtered out, 1 no touch/passed (ghost), 2 touch/filtered out (missed),
    # 3 touch on left hand, BAL right (correct), 4 touch on left hand, BAL wrong part (other)
    for row in (2, 3, 4):
        chips["left_hand"][row, 0] = 1
    filter_says = [0, 1, 0, 1, 1]
    winner = int(mrfs["hand"].predict(chips["left_hand"][3:4].astype(float))[0])
    passed = 3  # rows 1, 3, 4 reach the BALs (the filter said touch)
    predictions = {p: np.zeros((passed, _part_width(mrfs, p)), bool) for p in SKIN_PARTS}
    predictions["left_hand"][1, winner] = True  # row 3: exactly the winner
    predictions["right_hand"][2, 0] = True  # row 4: a touch on the wrong part too
    predictions["left_hand"][2, winner] = True
    models = _scoring_models(soms_mrfs, filter_says, predictions)
    result = st.evaluate_complete(models, np.full((5, 32), 0.5), chips)
    assert [st.OUTCOMES[k] for k in result.strict] == [
        "correct", "ghost", "missed", "correct", "other",
    ]  # fmt: skip
    assert result.counts() == {"correct": 2, "ghost": 1, "missed": 1, "other": 1}
    assert result.success() == pytest.approx(0.4)
    assert result.success(touch_only=True) == pytest.approx(1 / 3)  # rows 2, 3, 4 touch


def test_an_mrf_som_winner_that_does_not_hold_the_touch_is_an_other_error(soms_mrfs):
    """Thesis §6.3: an MRF-SOM error counts. The BAL predicts the MRF-SOM winner exactly, but
    that winner's mask leaves out a touched chip: the row is "other", strict and neighbours."""
    import copy

    soms, mrfs = soms_mrfs
    chips = _no_chips(2)
    chips["left_forearm"][:, [0, 1]] = 1  # the same two-chip touch on both rows
    mrf = mrfs["forearm"]
    winner = int(mrf.predict(chips["left_forearm"][:1].astype(float))[0])
    assert mrf.covers(chips["left_forearm"][:1].astype(float))[0]
    broken = copy.deepcopy(mrf)
    broken.masks_ = broken.masks_.copy()
    broken.masks_[winner, 1] = False  # the winner no longer "sees" chip 1
    predictions = {p: np.zeros((2, _part_width(mrfs, p)), bool) for p in SKIN_PARTS}
    predictions["left_forearm"][:, winner] = True
    for maps, expected in (({**mrfs}, "correct"), ({**mrfs, "forearm": broken}, "other")):
        models = _scoring_models((soms, maps), [1, 1], predictions)
        result = st.evaluate_complete(models, np.full((2, 32), 0.5), chips)
        assert [st.OUTCOMES[k] for k in result.strict] == [expected] * 2
        assert [st.OUTCOMES[k] for k in result.neighbours] == [expected] * 2


def test_neighbour_scoring_accepts_only_a_single_unit_next_to_the_winner(soms_mrfs):
    _, mrfs = soms_mrfs
    hand = mrfs["hand"]
    n_hand = hand.weights_.shape[0]
    chips = _no_chips(3)
    chips["left_hand"][:, 0] = 1
    winner = int(hand.predict(chips["left_hand"][:1].astype(float))[0])
    adjacency = hand.map_adjacency()
    neighbour = int(np.flatnonzero(adjacency[winner])[0])
    far = int(np.flatnonzero(~adjacency[winner] & (np.arange(n_hand) != winner))[0])
    predictions = {p: np.zeros((3, _part_width(mrfs, p)), bool) for p in SKIN_PARTS}
    predictions["left_hand"][0, neighbour] = True  # a neighbour: correct with neighbours
    predictions["left_hand"][1, far] = True  # far away: wrong either way
    predictions["left_hand"][2, [winner, neighbour]] = True  # two units: wrong either way
    models = _scoring_models(soms_mrfs, [1, 1, 1], predictions)
    result = st.evaluate_complete(models, np.full((3, 32), 0.5), chips, readout="threshold")
    assert [st.OUTCOMES[k] for k in result.strict] == ["other"] * 3
    assert [st.OUTCOMES[k] for k in result.neighbours] == ["correct", "other", "other"]


def test_thesis_encoding_lets_the_associator_surest_of_its_own_part_answer(soms_mrfs):
    """Encoding "thesis": each associator outputs the whole touch vector; the one with the
    strongest unit in its own part's block gives the complete model's answer."""
    _, mrfs = soms_mrfs
    blocks = st.touch_blocks(mrfs)
    width = blocks[SKIN_PARTS[-1]].stop
    chips = _no_chips(1)
    chips["left_forearm"][0, 3] = 1
    chips["right_hand"][0, 0] = 1  # right hand touches left forearm: two ones
    truth = st.touch_vector(mrfs, chips)[0].astype(bool)
    assert truth.sum() == 2
    wrong = np.zeros(width, bool)
    wrong[blocks["left_hand"].start] = True  # "left hand touched": not what happened
    predictions = {p: wrong[None] for p in SKIN_PARTS}
    predictions["left_forearm"] = truth[None]
    models = _scoring_models(soms_mrfs, [1], predictions, encoding="thesis")

    class Surer(_FixedBAL):  # the left-forearm associator is the surest of its own part
        def forward(self, X):
            return np.where(self.predict(X), 0.95, 0.1)

    models.bals["left_forearm"] = Surer(truth[None])
    result = st.evaluate_complete(models, np.full((1, 32), 0.5), chips)
    assert st.OUTCOMES[result.strict[0]] == "correct"
    models.bals["left_hand"] = Surer(wrong[None])  # now a wrong associator is as sure: first wins
    models.bals["left_forearm"] = _FixedBAL(truth[None])
    result = st.evaluate_complete(models, np.full((1, 32), 0.5), chips)
    assert st.OUTCOMES[result.strict[0]] == "other"


def test_winner_readout_keeps_the_strongest_unit_above_the_threshold():
    class Outputs:
        threshold = 0.4

        def forward(self, X):
            return np.array([[0.1, 0.45, 0.5], [0.3, 0.2, 0.1], [0.9, 0.2, 0.95]])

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


# --- baselines ----------------------------------------------------------------------------------
def _hand_made_data(train_joints, train_chips, test_joints, test_chips) -> st.TouchData:
    joints = np.vstack([train_joints, test_joints])
    chips = {p: np.vstack([train_chips[p], test_chips[p]]) for p in SKIN_PARTS}
    touched = np.zeros(len(joints), bool)
    for part in SKIN_PARTS:
        touched |= chips[part].any(axis=1)
    split = np.array(["train"] * len(train_joints) + ["test"] * len(test_joints))
    return st.TouchData(joints, chips, touched, split, np.zeros((16, 2)), joints)


def test_nearest_neighbour_baseline_copies_the_closest_training_touch(soms_mrfs):
    _, mrfs = soms_mrfs
    train_chips = _no_chips(3)
    train_chips["left_hand"][1, 0] = 1
    train_chips["right_forearm"][2, 5] = 1
    train = np.array([[0.0] * 32, [0.5] * 32, [1.0] * 32])
    test_chips = _no_chips(3)
    test_chips["left_hand"][0, 0] = 1  # near row 1 and touched like it: correct
    test_chips["right_forearm"][1, 6] = 1  # near row 2 but another chip: wrong unless same code
    test = np.array([[0.49] * 32, [0.98] * 32, [0.02] * 32])  # row 2: no touch, near row 0
    data = _hand_made_data(train, train_chips, test, test_chips)
    result = st.nearest_neighbour_baseline(mrfs, data, "test")
    assert st.OUTCOMES[result.strict[0]] == "correct" and st.OUTCOMES[result.strict[2]] == "correct"
    same = (
        mrfs["forearm"].predict(np.eye(23)[[5]])[0] == mrfs["forearm"].predict(np.eye(23)[[6]])[0]
    )
    assert st.OUTCOMES[result.strict[1]] == ("correct" if same else "other")
    nothing = st.no_touch_baseline(mrfs, data, "test")
    assert nothing.success() == pytest.approx(1 / 3) and nothing.success(touch_only=True) == 0.0


# --- training, files ----------------------------------------------------------------------------
def test_thesis_bal_learns_the_touch_vector_on_rows_touching_its_part(data, soms_mrfs, tmp_path):
    soms, mrfs = soms_mrfs
    bal = st.train_bal(data, soms, mrfs, "left_hand", TINY_BAL, seed=0)
    rows = data.rows("train", part="left_hand")
    assert bal.n_features_in_ == 12 + 9 + 12 + 9
    assert bal.n_outputs_ == st.touch_blocks(mrfs)["right_forearm"].stop  # every part's code
    # the history's validation curve is the validation split (thesis Fig. 5.5), never test
    assert len(bal.history_["validation_error_forward"]) == bal.n_epochs_
    assert len(rows) == len(data.rows("train", part="left_hand"))
    models = st.SelfTouchModels(soms=soms, mrfsoms=mrfs, bals={"left_hand": bal})
    models.save(tmp_path / "models")
    loaded = st.load_models(tmp_path / "models")
    assert loaded.bal_encoding == "thesis"
    assert sorted(loaded.soms) == sorted(st.CHAINS)
    assert sorted(loaded.mrfsoms) == ["forearm", "hand"]
    code = st.encode_proprioception(soms, data.joints[:50])
    np.testing.assert_array_equal(loaded.bals["left_hand"].predict(code), bal.predict(code))
    assert loaded.bals["left_hand"].history_ == bal.history_
    assert loaded.mrfsoms["forearm"].region_names_ == mrfs["forearm"].region_names_
    np.testing.assert_array_equal(
        loaded.mrfsoms["hand"].predict(np.eye(9)), mrfs["hand"].predict(np.eye(9))
    )
    assert "bal right_hand" in loaded.missing() and "filter" in loaded.missing()
    accuracy = st.bal_accuracy(loaded, data, "left_hand", "val")
    assert 0.0 <= accuracy <= 1.0


def test_part_encoding_predicts_one_part_or_zeros(data, soms_mrfs):
    soms, mrfs = soms_mrfs
    settings = replace(TINY_BAL, encoding="part")
    bal = st.train_bal(data, soms, mrfs, "right_forearm", settings, seed=0)
    assert bal.n_outputs_ == mrfs["forearm"].weights_.shape[0]


def test_early_stopping_watches_the_validation_split(data, soms_mrfs):
    soms, mrfs = soms_mrfs
    settings = BALSettings(hidden=8, epochs=6, early_stopping=True, early_stopping_target=0.0)
    bal = st.train_bal(data, soms, mrfs, "right_hand", settings, seed=0)
    assert bal.stopped_early_ and bal.n_epochs_ == 3  # target reached: stop after half


def test_two_files_of_one_role_are_an_error_naming_both(soms_mrfs, tmp_path):
    soms, _ = soms_mrfs
    st.save_som(tmp_path / "a.npz", soms["left_hand"], "left_hand")
    st.save_som(tmp_path / "b.npz", soms["left_hand"], "left_hand")
    with pytest.raises(ModelFileError, match=r"b\.npz and .*a\.npz"):
        st.load_models(tmp_path)


def test_model_seeds_are_the_experiments(soms_mrfs):
    seeds = st.model_seeds(4)
    assert seeds == st.model_seeds(4) and seeds != st.model_seeds(5)
    assert len(set(seeds.values())) == len(seeds) == 4 + 2 + 4 + 1


# --- commands -----------------------------------------------------------------------------------
def _tiny_config(tmp_path) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text(
        "[som]\nhand_grid = [3, 3]\nforearm_grid = [3, 4]\nepochs = 10\n"
        "[mrfsom]\nforearm_grid = [4, 3]\nhand_grid = [3, 3]\nforearm_sizes = [1, 2]\nepochs = 3\n"
        "[bal]\nhidden = 12\nepochs = 5\n[filter]\nhidden = [8]\nepochs = 2\n"
    )
    return path


def test_train_and_evaluate_commands(dataset_dir, tmp_path, capsys):
    models = tmp_path / "models"
    config = str(_tiny_config(tmp_path))
    common = ["--config", config, "--out", str(models)]
    assert main(["train", "som", str(dataset_dir), "--part", "all", *common]) == 0
    assert main(["train", "mrfsom", "--part", "all", *common]) == 0
    assert main(["train", "bal", str(dataset_dir), "--touched", "all", *common]) == 0
    assert main(["train", "filter", str(dataset_dir), *common]) == 0
    out = capsys.readouterr().out
    assert f"settings of {config}" in out and "hidden=12" in out  # says which settings it used
    assert "quantization error val" in out and "validation accuracy" in out
    assert (models / "filter.keras").is_file() and (models / "som-left_hand.npz").is_file()
    report = tmp_path / "report"
    assert main(["evaluate", "selftouch", str(dataset_dir), "--models", str(models),
                 "--config", config, "--out", str(report), "--no-renders"]) == 0  # fmt: skip
    metrics = json.loads((report / "results.json").read_text())["metrics"]
    for key in ("som.left_hand.qe_test", "bal.right_forearm.acc_test", "filter.acc_test",
                "complete.success_strict", "complete.touch.success_strict",
                "complete.counts.ghost", "baseline.no_touch.success",
                "baseline.nearest_neighbour.success_strict"):  # fmt: skip
        assert key in metrics
    counts = sum(metrics[f"complete.counts.{k}"] for k in st.OUTCOMES)
    assert counts == metrics["data.test_rows"]
    # the accuracy `train` printed is the one `evaluate` reports
    for line in out.splitlines():
        if line.startswith("train bal:") and "validation accuracy" in line:
            part = line.split()[2].rstrip(",")
            printed = float(line.split("validation accuracy ")[1].split("%")[0])
            assert printed == pytest.approx(100 * metrics[f"bal.{part}.acc_val"], abs=0.05)
    text = (report / "report.md").read_text()
    assert "Table 5.1" in text and "![mrfsom_forearm](figures/mrfsom_forearm.png)" in text
    assert "1-NN baseline" in text and "by move (ours)" in text


def test_train_bal_without_maps_names_every_missing_model_and_its_command(
    dataset_dir, tmp_path, capsys
):
    (tmp_path / "empty").mkdir()
    code = main(["train", "bal", str(dataset_dir), "--models", str(tmp_path / "empty"),
                 "--out", str(tmp_path / "bal")])  # fmt: skip
    assert code == 2
    err = capsys.readouterr().err
    for name in ("som left_forearm", "som right_hand", "mrfsom forearm", "mrfsom hand"):
        assert name in err
    assert f"devrobot train mrfsom --part hand --out {tmp_path / 'empty'}" in err


def test_evaluate_with_missing_models_names_them_and_writes_nothing(dataset_dir, tmp_path, capsys):
    models = tmp_path / "models"
    config = str(_tiny_config(tmp_path))
    assert main(["train", "mrfsom", "--part", "all", "--config", config, "--out", str(models)]) == 0
    report = tmp_path / "report"
    code = main(["evaluate", "selftouch", str(dataset_dir), "--models", str(models),
                 "--out", str(report), "--no-renders"])  # fmt: skip
    assert code == 2
    err = capsys.readouterr().err
    assert "som left_forearm" in err and "bal right_hand" in err and "filter" in err
    assert not report.exists()


def test_bad_grid_is_a_clear_error(dataset_dir, capsys):
    assert main(["train", "som", str(dataset_dir), "--grid", "9by12", "--out", "x"]) == 2
    assert "ROWSxCOLS" in capsys.readouterr().err


# --- the experiment -----------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["selftouch", "selftouch-large-maps"])
def test_experiment_config_file_loads_and_rejects_unknown_keys(tmp_path, name):
    config = load_config(REPO / "experiments" / f"{name}.toml", SelfTouchConfig)
    assert config.name == name and len(config.seeds) >= 5
    assert config.session.mode == "kinematic" and config.session.samples >= 10_000
    assert config.session.torso.hand_joints == "spread"  # finger spread babbled (Table 3.2)
    assert config.bal.threshold == 0.4 and config.filter.hidden == (64, 70)
    bad = tmp_path / "bad.toml"
    bad.write_text("[bal]\nhiden = 3\n")
    with pytest.raises(ConfigError, match=r"bad\.toml.*bal.*hiden"):
        load_config(bad, SelfTouchConfig)


def test_the_selftouch_experiment_uses_the_defaults_every_stage_uses():
    """One source of defaults: the experiment file states no setting that differs from
    `SelfTouchConfig()`, which `devrobot train`, `evaluate` and `demo` use."""
    config = load_config(REPO / "experiments" / "selftouch.toml", SelfTouchConfig)
    assert replace(config, name="selftouch") == SelfTouchConfig()


def test_aggregate_gives_mean_and_std_over_seeds():
    metrics = aggregate({1: {"a": 0.5, "b": None}, 2: {"a": 1.0, "b": 2.0}})
    assert metrics["a"] == {"mean": 0.75, "std": 0.25, "values": [0.5, 1.0]}
    assert metrics["b"]["mean"] == 2.0 and metrics["b"]["values"] == [None, 2.0]


def _tiny_experiment(**changes) -> SelfTouchConfig:
    settings = dict(
        name="tiny", seeds=(1, 2), session=replace(SELFTOUCH_SESSION, samples=300),
        som=TINY_SOM, mrfsom=TINY_MRF, bal=TINY_BAL,
        filter=FilterSettings(hidden=(8,), epochs=2), workers=1, check_duration=0.0,
    )  # fmt: skip
    return SelfTouchConfig(**{**settings, **changes})


def test_experiment_runs_every_seed_writes_results_and_resumes(tmp_path):
    config = _tiny_experiment(check_duration=4.0)
    result = run_experiment(config, tmp_path / "exp", figures=False, progress=lambda _: None)
    results = json.loads((tmp_path / "exp" / "results.json").read_text())
    assert results["seeds"] == [1, 2] and results == result.results
    assert results["split.kind"] == "move" and set(results["split.leak"]) == {"1", "2"}
    for key in ("som.left_forearm.qe_train", "bal.left_hand.acc_test", "filter.acc_test",
                "complete.success_strict", "complete.success_neighbors",
                "complete.touch.success_strict", "baseline.nearest_neighbour.success_strict",
                "baseline.no_touch.success", "split.leak.median_nn_distance",
                "split.leak.random_split_median_nn_distance",
                "complete.counts.correct", "complete.counts.other"):  # fmt: skip
        assert set(results["metrics"][key]) == {"mean", "std", "values"}
        assert len(results["metrics"][key]["values"]) == 2
    assert results["thesis"]["bal.left_hand.acc_test"] == pytest.approx(0.8028)
    # the dynamic label check ran: a full-physics session scored by the kinematic models
    assert results["metrics"]["check.rows"]["mean"] > 0
    assert (tmp_path / "exp" / "seed-1" / "check" / "summary.json").is_file()
    assert any(" > baseline.nearest_neighbour" in key for key in results["targets"])
    # the two seeds babbled differently
    seed_rows = results["metrics"]["data.rows"]["values"]
    first = json.loads((tmp_path / "exp" / "seed-1" / "metrics.json").read_text())
    assert first["data.rows"] == seed_rows[0]
    # a second run finds every seed done and recomputes nothing
    stamp = (tmp_path / "exp" / "seed-1" / "metrics.json").stat().st_mtime_ns
    again = run_experiment(config, tmp_path / "exp", figures=False, progress=lambda _: None)
    assert (tmp_path / "exp" / "seed-1" / "metrics.json").stat().st_mtime_ns == stamp
    assert again.results["metrics"] == results["metrics"]
    other = replace(config, samples=100)
    with pytest.raises(ValueError, match="another config"):
        run_experiment(other, tmp_path / "exp", figures=False, progress=lambda _: None)


@pytest.mark.slow
def test_two_workers_give_the_numbers_of_one(tmp_path):
    """Seeds in parallel processes: same config -> same numbers, whatever the worker count."""

    def numbers(metrics):
        return {k: v for k, v in metrics.items() if not k.startswith("seconds.")}

    one = run_experiment(_tiny_experiment(), tmp_path / "one", figures=False,
                         progress=lambda _: None)  # fmt: skip
    two = run_experiment(_tiny_experiment(workers=2), tmp_path / "two", figures=False,
                         progress=lambda _: None)  # fmt: skip
    assert numbers(two.results["metrics"]) == numbers(one.results["metrics"])


@pytest.mark.slow
def test_models_learn_the_self_touch_of_a_real_babbling_session(tmp_path):
    """One seed of the experiment's settings on the move-grouped split: seed 2, the hardest of
    the five by complete.success_strict in experiments/results/selftouch.json (64.5 %; its
    filter 91.3 %, BAL test 9-30 %, 5.5 % of the touch rows fully right). Every stage must
    learn something it can show on held-out moves; the complete model does not beat the
    trivial baselines on this split (README), so that is not asserted."""
    config = replace(load_config(REPO / "experiments" / "selftouch.toml", SelfTouchConfig),
                     name="one-seed", seeds=(2,), workers=1)  # fmt: skip
    metrics = run_experiment(config, tmp_path, figures=False, progress=lambda _: None)
    metrics = {k: v["mean"] for k, v in metrics.results["metrics"].items()}
    assert metrics["data.moves"] == 10_000 and metrics["split.leak.moves_straddling"] == 0
    assert metrics["split.leak.share_within_0.005"] == 0.0  # no near-copy of a test row trained
    for chain in st.CHAINS:
        assert metrics[f"som.{chain}.qe_test"] < 0.06
    assert metrics["filter.acc_test"] > 0.85  # no-touch share ~68 %
    for part in SKIN_PARTS:  # exact touch vectors of 49-108-unit maps: chance is ~0
        assert metrics[f"bal.{part}.acc_test"] > 0.06
        assert metrics[f"bal.{part}.acc_train"] > metrics[f"bal.{part}.acc_test"]
    assert metrics["complete.touch.success_strict"] > 0.02
    assert metrics["complete.success_neighbors"] >= metrics["complete.success_strict"]
