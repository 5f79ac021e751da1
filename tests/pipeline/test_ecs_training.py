"""`devrobot dataset build --kind ecs` then `devrobot train ecs` end to end on a tiny dataset
(contract-layout synthetic recordings, 2 epochs): the model files load without pickle and give
the same predictions, metrics.json has both schemes, grouped folds never split a trial."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "models"))
from ecs_recording import write_session  # noqa: E402

from devrobot import cli  # noqa: E402
from devrobot.data.ecs_dataset import read_ecs_dataset  # noqa: E402
from devrobot.models.ecs import ECSCNN, ECSQDA, NumpyCNN  # noqa: E402
from devrobot.models.ecs_cv import fold_indices, trial_groups  # noqa: E402
from devrobot.models.persist import load_model  # noqa: E402
from devrobot.pipeline.ecs_training import model_config  # noqa: E402


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("ecs-train")
    write_session(root / "runs", gestures=2, seed=3, trials_per_class=3, trial_frames=(15, 25))
    out = root / "dataset"
    assert cli.main(["dataset", "build", str(root / "runs"), "--kind", "ecs", "--out",
                     str(out)]) == 0  # fmt: skip
    return out


def test_train_ecs_cnn_cli_end_to_end(dataset, tmp_path, capsys):
    out = tmp_path / "ecs-cnn"
    code = cli.main(["train", "ecs", str(dataset), "--model", "cnn", "--swf", "--folds", "3",
                     "--epochs", "2", "--out", str(out)])  # fmt: skip
    assert code == 0
    captured = capsys.readouterr()
    line = captured.out.strip().splitlines()[-1]
    assert line.startswith("train ecs: CNN w/ SWF (15x33, 2985 parameters)")
    assert "shuffled 3-fold" in line and "grouped 3-fold" in line
    assert "grouped folds, epoch 2/2" in captured.err and "final, epoch 2/2" in captured.err
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics["schemes"]) == {"shuffled", "grouped"}
    assert metrics["flat"]["cnn.swf.params"] == 2985
    for key in ("cnn.swf.acc_shuffled", "cnn.swf.acc_grouped",
                "cnn.swf.nearest_neighbour_grouped", "cnn.swf.majority_shuffled"):  # fmt: skip
        assert 0.0 <= metrics["flat"][key] <= 1.0
    data = read_ecs_dataset(dataset)
    assert metrics["n_frames"] == len(data.table)
    assert sum(metrics["frames_per_class"].values()) == len(data.table)
    assert (out / "confusion-shuffled.png").stat().st_size > 0
    assert (out / "confusion-grouped.png").stat().st_size > 0
    # the saved files: Keras and numpy agree, and the live loop's .npz needs no Keras
    keras_model = ECSCNN.load(out / "cnn.keras")
    numpy_model = NumpyCNN.load(out / "cnn.npz")
    frames = np.asarray(data.frames[:50], dtype=np.float64)
    np.testing.assert_allclose(keras_model.predict_proba(frames), numpy_model.predict_proba(frames),
                               atol=1e-5)  # fmt: skip
    assert len(keras_model.history_["loss"]) == 2


def test_train_ecs_qda_and_no_swf(dataset, tmp_path, capsys):
    out = tmp_path / "ecs-qda"
    assert cli.main(["train", "ecs", str(dataset), "--model", "qda", "--folds", "3",
                     "--scheme", "grouped", "--out", str(out), "--no-progress"]) == 0  # fmt: skip
    line = capsys.readouterr().out.strip()
    assert line.startswith("train ecs: QDA w/o SWF (15x19)") and "shuffled" not in line
    model, meta = load_model(out / "qda.npz", ECSQDA)
    data = read_ecs_dataset(dataset)
    x = np.asarray(data.frames, dtype=np.float64)[:, :, :19]
    metrics = json.loads((out / "metrics.json").read_text())
    assert 0 <= metrics["flat"]["qda.acc_grouped"] <= 1 and meta["inputs"] == "noswf"
    assert model.predict(x).shape == (len(x),)
    assert model_config("cnn", False).name == "cnn.noswf"
    assert model_config("qda", True).inputs == "swf"


def test_grouped_folds_of_the_dataset_never_split_a_trial(dataset):
    data = read_ecs_dataset(dataset)
    groups = trial_groups(data.trials, data.recordings)
    for train, test in fold_indices(data.labels, groups, "grouped", folds=5, seed=1):
        assert not set(data.trials[train]) & set(data.trials[test])
