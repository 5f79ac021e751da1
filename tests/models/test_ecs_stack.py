"""CNNs trained side by side (devrobot.models.ecs_stack): a fold's network does not depend on
the folds stacked with it, the same seeds give the same networks, the stacked weights are a
valid Keras ECSCNN, and training actually learns."""

from __future__ import annotations

import numpy as np
import pytest
from ecs_synthetic import synthetic_dataset

from devrobot.models.ecs import CNN_PARAMS, NumpyCNN, build_cnn
from devrobot.models.ecs_stack import glorot_weights, train_stack


@pytest.fixture(scope="module")
def data():
    frames, labels, trials, recordings = synthetic_dataset(seed=4, recordings=1,
                                                           trials_per_class=2)  # fmt: skip
    return frames[:600], labels[:600]


def test_a_fold_is_the_same_alone_or_stacked(data):
    frames, labels = data
    rng = np.random.default_rng(0)
    sets = [np.sort(rng.choice(600, size, replace=False)) for size in (480, 455)]  # uneven
    together = train_stack(frames, labels, sets, [11, 12], epochs=2)
    alone = train_stack(frames, labels, sets[1:], [12], epochs=2)
    for name, value in alone.weights[0].items():
        np.testing.assert_allclose(together.weights[1][name], value, rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(together.history[1]["loss"], alone.history[0]["loss"], rtol=1e-5)
    assert together.steps == [2 * 40, 2 * 38]  # ceil(480 / 12), ceil(455 / 12) per epoch
    # same seeds, same network (the graph of the first call is reused, reset to new weights)
    again = train_stack(frames, labels, sets[1:], [12], epochs=2)
    for name in alone.weights[0]:
        np.testing.assert_array_equal(again.weights[0][name], alone.weights[0][name])


def test_stacked_weights_are_the_keras_network_and_it_learns(data):
    frames, labels = data
    train, test = np.arange(0, 600, 2), np.arange(1, 600, 2)
    result = train_stack(frames, labels, [train], [3], epochs=6)
    weights = result.weights[0]
    assert sum(v.size for k, v in weights.items() if k not in ("mean", "scale")) == CNN_PARAMS[33]
    loss = result.history[0]["loss"]
    assert loss[-1] < 0.6 * loss[0]
    model = NumpyCNN(weights)
    accuracy = float((model.predict(frames[test]) == labels[test]).mean())
    majority = float((labels[test] == np.bincount(labels[train]).argmax()).mean())
    assert accuracy > majority + 0.3
    keras_model = build_cnn(33)  # the same weights in the Keras layers: the same outputs
    keras_model.set_weights([weights[n].astype(np.float32) for n in (
        "conv1_kernel", "conv1_bias", "conv2_kernel", "conv2_bias", "dense_kernel",
        "dense_bias")])  # fmt: skip
    x = ((frames[test[:64]] - weights["mean"]) / weights["scale"])[..., None].astype(np.float32)
    np.testing.assert_allclose(np.asarray(keras_model(x, training=False)),
                               model.predict_proba(frames[test[:64]]), atol=1e-5)  # fmt: skip


def test_glorot_initial_weights_and_bad_input(data):
    w = glorot_weights(19, np.random.default_rng(0))
    assert w["dense_kernel"].shape == (96, 9) and not w["conv1_bias"].any()
    assert np.abs(w["conv1_kernel"]).max() <= np.sqrt(6 / (9 + 72))
    frames, labels = data
    with pytest.raises(ValueError, match="training set 0 is empty"):
        train_stack(frames, labels, [np.array([], dtype=int)], [0], epochs=1)
    with pytest.raises(ValueError, match="1 training sets for 2 seeds"):
        train_stack(frames, labels, [np.arange(10)], [0, 1], epochs=1)
