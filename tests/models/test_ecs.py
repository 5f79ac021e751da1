"""The seed-003 CNN (parameter counts, numpy forward pass == Keras, files without pickle) and
QDA on frames with constant columns."""

from __future__ import annotations

import json

import numpy as np
import pytest
from ecs_synthetic import synthetic_dataset

from devrobot.models.ecs import (
    CNN_PARAMS,
    ECSCNN,
    ECSQDA,
    NumpyCNN,
    build_cnn,
    cnn_parameter_count,
)
from devrobot.models.persist import ModelFileError


@pytest.fixture(scope="module")
def data():
    frames, labels, trials, recordings = synthetic_dataset(
        seed=5, recordings=1, trials_per_class=2, trial_frames=(20, 30)
    )
    return frames, labels


@pytest.fixture(scope="module")
def cnn(data):
    frames, labels = data
    return ECSCNN(epochs=1, random_state=0).fit(frames, labels)


def test_parameter_counts_match_the_paper():
    assert CNN_PARAMS == {33: 2985, 19: 2121}
    for width, expected in CNN_PARAMS.items():
        assert cnn_parameter_count(width) == expected
        model = build_cnn(width)  # asserts Keras agrees with the count
        assert sum(int(np.prod(w.shape)) for w in model.trainable_weights) == expected
        assert [layer.name for layer in model.layers] == [
            "conv1", "pool1", "conv2", "pool2", "flatten", "dropout", "ecs",
        ]  # fmt: skip


def test_numpy_forward_pass_equals_keras(cnn, data):
    frames, _ = data
    assert cnn.n_parameters == 2985 and cnn.width_ == 33
    # several steps per compiled call still make one optimizer step per batch of 12
    assert int(cnn.model_.optimizer.iterations.numpy()) == -(-len(frames) // 12)
    keras_p = cnn.predict_proba(frames[:300])
    numpy_model = cnn.numpy_model()
    np.testing.assert_allclose(numpy_model.predict_proba(frames[:300]), keras_p, atol=1e-5)
    for k in (0, 17, 299):  # one live frame at a time
        single = numpy_model.predict_proba(frames[k])
        assert single.shape == (9,)
        np.testing.assert_allclose(single, keras_p[k], atol=1e-5)
        assert numpy_model.predict(frames[k]) == int(np.argmax(keras_p[k]))
    np.testing.assert_allclose(keras_p.sum(axis=1), 1.0, atol=1e-5)
    with pytest.raises(ValueError, match=r"this model takes \(15, 33\)"):
        numpy_model.predict_proba(frames[0, :, :19])


def test_save_load_round_trip_without_pickle(cnn, data, tmp_path):
    frames, _ = data
    path = cnn.save(tmp_path / "ecs.keras", metadata={"seed": 0})
    assert path.is_file() and (tmp_path / "ecs.keras.json").is_file()
    weights = tmp_path / "ecs.npz"
    with np.load(weights, allow_pickle=False) as archive:  # no object arrays inside
        assert "conv1_kernel" in archive.files
    loaded = ECSCNN.load(path)
    np.testing.assert_allclose(loaded.predict_proba(frames[:50]), cnn.predict_proba(frames[:50]),
                               atol=1e-6)  # fmt: skip
    fast = NumpyCNN.load(weights)
    np.testing.assert_allclose(fast.predict_proba(frames[:50]), cnn.predict_proba(frames[:50]),
                               atol=1e-5)  # fmt: skip
    sidecar = json.loads((tmp_path / "ecs.keras.json").read_text())
    assert sidecar["parameters"] == 2985 and sidecar["metadata"] == {"seed": 0}
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(ModelFileError, match="bad.npz"):
        NumpyCNN.load(tmp_path / "bad.npz")
    with pytest.raises(ModelFileError, match="missing"):
        ECSCNN.load(tmp_path / "absent.keras")


def test_frames_of_the_wrong_shape_are_refused(cnn):
    with pytest.raises(ValueError, match=r"expected \(n, 15, W\)"):
        ECSCNN(epochs=1).fit(np.zeros((10, 14, 33)), np.zeros(10, dtype=int))
    with pytest.raises(ValueError, match="labels must be class indices"):
        ECSCNN(epochs=1).fit(np.zeros((10, 15, 33)), np.full(10, 9))
    with pytest.raises(ValueError, match="trained on 15x33"):
        cnn.predict_proba(np.zeros((2, 15, 19)))


def test_qda_handles_constant_columns_and_small_classes(data):
    frames, labels = data
    x = frames[:, :, :19]
    assert (x.reshape(len(x), -1).std(axis=0) == 0).any()  # zeroed SA-II of the little finger
    qda = ECSQDA().fit(x, labels)
    p = qda.predict_proba(x)
    assert p.shape == (len(x), 9)
    np.testing.assert_allclose(p.sum(axis=1), 1.0, atol=1e-9)
    assert qda.columns_.size < 285 and qda.settings_.get("solver") == "eigen"  # classes < columns
    assert (qda.predict(x) == labels).mean() > 0.5
    # plenty of frames per class and full-rank data: scikit-learn's defaults, untouched
    rng = np.random.default_rng(0)
    big = rng.normal(size=(9 * 600, 15, 14)) + np.repeat(np.arange(9), 600)[:, None, None]
    assert ECSQDA().fit(big, np.repeat(np.arange(9), 600)).settings_ == {}
