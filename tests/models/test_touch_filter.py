"""Touch filter (SPEC 6.4): learning a synthetic touch task, determinism, persistence, API."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from sklearn.base import clone

from devrobot.icub import SKIN_PARTS
from devrobot.io.dataset_files import NORMALIZED_COLUMNS, Dataset, chip_columns
from devrobot.models.persist import ModelFileError
from devrobot.models.touch_filter import TouchFilter, sidecar_path, touch_labels_from_dataset

pytest.importorskip("keras")


def _touch_task(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Uniform joints in [0, 1]^32; touch where left joint 3 and right joint 3 (column 19)
    are closer than 0.25 (a smooth band, about 44 % touches); the other 30 columns are noise."""
    X = rng.random((n, 32))
    return X, (np.abs(X[:, 3] - X[:, 19]) < 0.25).astype(np.int64)


@pytest.fixture(scope="module")
def task():
    rng = np.random.default_rng(0)
    X_train, y_train = _touch_task(rng, 4000)
    X_test, y_test = _touch_task(rng, 1000)
    return X_train, y_train, X_test, y_test


@pytest.fixture(scope="module")
def fitted(task):
    X_train, y_train, _, _ = task
    return TouchFilter(epochs=30, batch_size=128, random_state=0).fit(X_train, y_train)


def test_learns_synthetic_touch_task(task, fitted):
    _, _, X_test, y_test = task
    assert fitted.score(X_test, y_test) > 0.90
    assert set(fitted.history_) == {"loss", "accuracy"}
    assert len(fitted.history_["loss"]) == 30
    assert fitted.history_["loss"][-1] < fitted.history_["loss"][0]
    assert fitted.n_features_in_ == 32
    np.testing.assert_array_equal(fitted.classes_, [0, 1])
    # thesis architecture 32 -> 64 -> 70 -> 1
    assert [layer.units for layer in fitted.model_.layers] == [64, 70, 1]
    assert fitted.model_.layers[0].activation.__name__ == "relu"
    assert fitted.model_.layers[-1].activation.__name__ == "sigmoid"


def test_predict_proba_is_batched_and_consistent(task, fitted, monkeypatch):
    _, _, X_test, _ = task
    calls = []
    model = fitted.model_
    original = type(model).__call__

    def counting_call(self, *args, **kwargs):
        calls.append(np.shape(args[0]))
        return original(self, *args, **kwargs)

    monkeypatch.setattr(type(model), "__call__", counting_call)
    proba = fitted.predict_proba(X_test)
    assert len(calls) == 1 and calls[0] == X_test.shape
    monkeypatch.undo()
    assert proba.shape == (len(X_test), 2)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)
    assert np.all((proba >= 0) & (proba <= 1))
    np.testing.assert_array_equal(fitted.predict(X_test), (proba[:, 1] > 0.5).astype(int))


def test_fixed_random_state_is_deterministic():
    rng = np.random.default_rng(5)
    X, y = _touch_task(rng, 300)
    params = dict(hidden=(16, 8), epochs=3, batch_size=32, random_state=11)
    first = TouchFilter(**params).fit(X, y)
    second = TouchFilter(**params).fit(X, y)
    np.testing.assert_array_equal(first.predict_proba(X), second.predict_proba(X))
    assert first.history_ == second.history_
    other = TouchFilter(**{**params, "random_state": 12}).fit(X, y)
    assert not np.array_equal(first.predict_proba(X), other.predict_proba(X))


def test_validation_fraction_reports_val_metrics():
    rng = np.random.default_rng(6)
    X, y = _touch_task(rng, 200)
    model = TouchFilter(hidden=(8,), epochs=2, validation_fraction=0.2, random_state=1).fit(X, y)
    assert set(model.history_) == {"loss", "accuracy", "val_loss", "val_accuracy"}
    assert all(len(v) == 2 for v in model.history_.values())


def test_save_load_round_trip(tmp_path, task, fitted):
    _, _, X_test, _ = task
    path = fitted.save(tmp_path / "filter.keras", metadata={"seed": 0})
    assert path.is_file() and sidecar_path(path).is_file()
    assert sidecar_path(path).name == "filter.keras.json"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp files left
    loaded = TouchFilter.load(path)
    np.testing.assert_array_equal(loaded.predict_proba(X_test), fitted.predict_proba(X_test))
    np.testing.assert_array_equal(loaded.predict(X_test), fitted.predict(X_test))
    assert loaded.get_params() == fitted.get_params()
    assert loaded.history_ == fitted.history_
    np.testing.assert_array_equal(loaded.classes_, fitted.classes_)
    assert loaded.n_features_in_ == 32


def test_save_needs_keras_suffix(tmp_path, fitted):
    with pytest.raises(ValueError, match="must end in .keras"):
        fitted.save(tmp_path / "filter.h5")


def test_missing_and_corrupt_files_name_the_file(tmp_path, fitted):
    missing = tmp_path / "absent.keras"
    with pytest.raises(ModelFileError, match="absent.keras"):
        TouchFilter.load(missing)

    path = fitted.save(tmp_path / "filter.keras")
    good_model = path.read_bytes()
    good_sidecar = sidecar_path(path).read_text()

    path.write_bytes(b"this is not a keras archive")
    with pytest.raises(ModelFileError, match=r"filter\.keras: cannot read"):
        TouchFilter.load(path)

    path.write_bytes(good_model[: len(good_model) // 2])  # truncated zip
    with pytest.raises(ModelFileError, match=r"filter\.keras"):
        TouchFilter.load(path)

    path.write_bytes(good_model)
    sidecar_path(path).write_text("{not json")
    with pytest.raises(ModelFileError, match=r"filter\.keras\.json: corrupt"):
        TouchFilter.load(path)

    header = json.loads(good_sidecar)
    sidecar_path(path).write_text(json.dumps({**header, "format_version": 9}))
    with pytest.raises(ModelFileError, match="format version 9"):
        TouchFilter.load(path)

    wrong_width = {**header, "params": {**header["params"], "hidden": [64, 71]}}
    sidecar_path(path).write_text(json.dumps(wrong_width))
    with pytest.raises(ModelFileError, match="do not match"):
        TouchFilter.load(path)

    sidecar_path(path).unlink()
    with pytest.raises(ModelFileError, match=r"filter\.keras\.json: .*missing"):
        TouchFilter.load(path)


def test_clone_and_params():
    model = TouchFilter(hidden=(8, 4), epochs=5, learning_rate=0.01, random_state=3)
    copy = clone(model)
    assert copy is not model
    assert copy.get_params() == model.get_params()
    assert TouchFilter().get_params() == {
        "hidden": (64, 70),
        "epochs": 250,
        "batch_size": 32,
        "learning_rate": 1e-3,
        "validation_fraction": 0.0,
        "random_state": None,
        "verbose": 0,
    }


def test_clone_of_fitted_is_unfitted(fitted):
    copy = clone(fitted)
    assert not hasattr(copy, "model_")
    assert copy.get_params() == fitted.get_params()


def test_input_validation(task, fitted):
    _, _, X_test, _ = task
    with pytest.raises(ValueError, match="features"):
        fitted.predict(X_test[:, :31])
    with pytest.raises(ValueError, match="features"):
        fitted.predict_proba(np.hstack([X_test, X_test[:, :1]]))
    rng = np.random.default_rng(1)
    X = rng.random((20, 32))
    with pytest.raises(ValueError, match="binary"):
        TouchFilter(epochs=1).fit(X, np.arange(20) % 3)
    with pytest.raises(ValueError, match="binary"):
        TouchFilter(epochs=1).fit(X, np.zeros(20))
    with pytest.raises(ValueError, match="NaN|nan|infinity"):
        TouchFilter(epochs=1).fit(np.full((20, 32), np.nan), np.arange(20) % 2)
    for bad in (
        {"hidden": (64, 0)},
        {"hidden": "64"},
        {"epochs": 0},
        {"batch_size": 1.5},
        {"learning_rate": 0},
        {"validation_fraction": 1.0},
        {"random_state": -1},
    ):
        with pytest.raises(ValueError):
            TouchFilter(**bad).fit(X, np.arange(20) % 2)


def test_unfitted_predict_raises():
    from sklearn.exceptions import NotFittedError

    with pytest.raises(NotFittedError):
        TouchFilter().predict(np.zeros((2, 32)))


def test_touch_labels_from_dataset():
    rng = np.random.default_rng(2)
    n = 6
    frame = pd.DataFrame(rng.random((n, 32)), columns=list(NORMALIZED_COLUMNS))
    for part in SKIN_PARTS:
        for column in chip_columns(part):
            frame[column] = np.zeros(n, dtype=np.uint8)
    frame.loc[1, chip_columns("left_hand")[0]] = 1
    frame.loc[4, chip_columns("right_forearm")[22]] = 1
    frame.loc[4, chip_columns("left_forearm")[3]] = 1
    frame["split"] = ["train", "train", "test", "train", "test", "train"]
    dataset = Dataset(Path("synthetic"), frame, card={}, build={})
    X, y, split = touch_labels_from_dataset(dataset)
    np.testing.assert_array_equal(X, frame[list(NORMALIZED_COLUMNS)].to_numpy())
    np.testing.assert_array_equal(y, [0, 1, 0, 0, 1, 0])
    assert y.dtype == np.int64
    np.testing.assert_array_equal(split, frame["split"].to_numpy())
    assert X[split == "train"].shape == (4, 32)


def test_progress_reports_each_keras_epoch_and_changes_nothing(task):
    X_train, y_train, X_test, _ = task
    calls = []
    params = dict(hidden=(8,), epochs=3, batch_size=256, random_state=5)
    watched = TouchFilter(**params).fit(X_train, y_train, progress=lambda *a: calls.append(a))
    plain = TouchFilter(**params).fit(X_train, y_train)
    assert calls == [(1, 3), (2, 3), (3, 3)]
    for a, b in zip(watched.model_.get_weights(), plain.model_.get_weights(), strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(watched.predict_proba(X_test), plain.predict_proba(X_test))


def _forwarded(chunks: list[bytes]) -> bytes:
    import os
    import threading

    from devrobot.models.touch_filter import _forward_stderr

    source_r, source_w = os.pipe()
    sink_r, sink_w = os.pipe()
    pump = threading.Thread(target=_forward_stderr, args=(source_r, sink_w))
    pump.start()
    for chunk in chunks:
        os.write(source_w, chunk)
    os.close(source_w)
    pump.join(timeout=10)
    os.close(sink_w)
    with open(sink_r, "rb") as sink:
        return sink.read()


def test_stderr_filter_drops_tensorflow_startup_noise_and_keeps_the_rest():
    noise = (
        b"WARNING: All log messages before absl::InitializeLog() is called are written to STDERR\n"
        b"I0000 00:00:1.5 1 port.cc:153] oneDNN custom operations are on. You may see ...\n"
        b"E0000 00:00:1.6 1 cuda_platform.cc:57] failed call to cuInit: INTERNAL: CUDA error\n"
        b"=== Source Location Trace: === \n"
        b"external/xla/xla/stream_executor/cuda/cuda_status.cc:50\n"
        b"\n"
        b"E0000 00:00:1.7 1 node_def_util.cc:684] NodeDef mentions attribute use_unbounded_"
        b"threadpool which is not in the op definition: Op<name=MapDataset>\n"
    )
    real = b"E0000 00:00:1.8 1 cuda_driver.cc:1] out of memory on device 0\nTraceback: boom\n"
    out = _forwarded([noise[:50], noise[50:], real, b"\rbar  50%", b"\rbar 100%\n"])
    assert out == real + b"\rbar  50%\rbar 100%\n"


def test_quiet_tensorflow_passes_other_stderr_lines_through(capfd):
    import os

    from devrobot.models.touch_filter import _quiet_tensorflow

    with _quiet_tensorflow():
        os.write(2, b"a real error\n")
        os.write(2, b"I0 port.cc:153] oneDNN custom operations are on.\n")
    os.write(2, b"after\n")
    assert capfd.readouterr().err == "a real error\nafter\n"
