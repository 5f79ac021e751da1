"""Tests for the BAL associator (devrobot.models.bal; SPEC 6.3)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

import devrobot.models.bal as bal_module
from devrobot.models.bal import BAL, HISTORY_KEYS, VALIDATION_HISTORY_KEYS, enhance

INPUT_GROUPS = (4, 4, 3, 3)  # four "SOM" maps, one winner each
OUTPUT_GROUPS = (4, 3)  # touching part, touched part
THESIS_ENHANCEMENT = (0.15, 0.65, 0.35)
WEIGHT_NAMES = (
    "weights_input_hidden_",
    "weights_hidden_output_",
    "weights_output_hidden_",
    "weights_hidden_input_",
)
# how fit can run the online rule: the numba kernel (outer layers chosen per block, always the
# float64 Gram kernel, always the float32 screen) and the numpy blocks used without numba
PATHS = ("kernel", "kernel-gram", "kernel-screen", "numpy")
needs_numba = pytest.mark.skipif(not bal_module.HAVE_NUMBA, reason="numba is not installed")


def use_path(monkeypatch, path: str, block: int) -> None:
    """Make ``BAL.fit`` run the online rule on ``path`` with blocks of ``block`` samples."""
    if path == "numpy":
        monkeypatch.setattr(bal_module, "_epoch_runner", bal_module._NumpyEpochs)
        monkeypatch.setattr(bal_module, "_BLOCK", block)
        return
    if not bal_module.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    monkeypatch.setattr(bal_module, "_epoch_runner", bal_module._KernelEpochs)
    monkeypatch.setattr(bal_module, "_KERNEL_BLOCK", block)
    screen = {"kernel": -1, "kernel-gram": 0, "kernel-screen": 1}[path]
    monkeypatch.setattr(bal_module, "_SCREEN", screen)


def thesis_boost(values: np.ndarray) -> np.ndarray:
    return enhance(values, *THESIS_ENHANCEMENT)


def weights_of(model: BAL) -> tuple[np.ndarray, ...]:
    return tuple(getattr(model, name) for name in WEIGHT_NAMES)


def assert_weights_close(got, expected, tol=1e-9):
    for g, e in zip(got, expected, strict=True):
        np.testing.assert_allclose(g, e, rtol=tol, atol=tol)


def one_hot_groups(winners: np.ndarray, sizes: tuple[int, ...]) -> np.ndarray:
    """Concatenate one one-hot block per group; winners has shape (n_samples, n_groups)."""
    blocks = [np.eye(size)[winners[:, g]] for g, size in enumerate(sizes)]
    return np.hstack(blocks)


def one_hot_task(
    n: int, seed: int, input_groups=(6, 8, 6, 8), n_out: int = 10, zero_share: float = 0.2
) -> tuple[np.ndarray, np.ndarray]:
    """Self-touch-like data: X = one winner per input map, Y = one-hot output or all zero.

    The output is a fixed function of two winners; ``zero_share`` of the rows are "not touched"
    (no output unit on).
    """
    rng = np.random.default_rng(seed)
    winners = np.stack([rng.integers(0, size, n) for size in input_groups], axis=1)
    X = one_hot_groups(winners, input_groups)
    Y = np.eye(n_out)[(winners[:, 0] + 2 * winners[:, 1]) % n_out]
    Y[rng.random(n) < zero_share] = 0.0
    return X, Y


def touch_task() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """12 distinct SOM-winner patterns, each mapped to its own (touching, touched) pair."""
    k = np.arange(12)
    input_winners = np.stack([k % 4, (k // 4 + k) % 4, k // 4, (k + k // 4) % 3], axis=1)
    assert len({tuple(row) for row in input_winners}) == 12
    target_winners = np.stack([k % 4, k // 4], axis=1)
    X = one_hot_groups(input_winners, INPUT_GROUPS)
    Y = one_hot_groups(target_winners, OUTPUT_GROUPS)
    return X, Y, input_winners


def reference_bal(X, Y, hidden, alpha, alpha_b, epochs, scale, seed, boost=None):
    """Plain per-sample BAL loop (the thesis' online rule), for checking the fast version."""
    rng = np.random.default_rng(seed)
    n_in, n_out = X.shape[1], Y.shape[1]
    w_ih = rng.normal(0.0, scale, (n_in + 1, hidden))
    w_ho = rng.normal(0.0, scale, (hidden + 1, n_out))
    m_oh = rng.normal(0.0, scale, (n_out + 1, hidden))
    m_hi = rng.normal(0.0, scale, (hidden + 1, n_in))
    keep = boost if boost is not None else (lambda v: v)

    def sig(v):
        return 1.0 / (1.0 + np.exp(-v))

    for _ in range(epochs):
        for s in rng.permutation(len(X)):
            x = np.append(X[s], 1.0)
            y = np.append(Y[s], 1.0)
            h_f = np.append(keep(sig(x @ w_ih)), 1.0)
            y_f = keep(sig(h_f @ w_ho))
            h_b = np.append(keep(sig(y @ m_oh)), 1.0)
            x_b = keep(sig(h_b @ m_hi))
            w_ih += alpha * np.outer(x, h_b[:-1] - h_f[:-1])
            w_ho += alpha * np.outer(h_f, Y[s] - y_f)
            m_oh += alpha_b * np.outer(y, h_f[:-1] - h_b[:-1])
            m_hi += alpha_b * np.outer(h_b, X[s] - x_b)
    return w_ih, w_ho, m_oh, m_hi


# ------------------------------------------------------------------ enhancement
def test_enhance_raises_high_lowers_low_and_clips():
    values = np.array([0.0, 0.2, 0.35, 0.36, 0.5, 0.64, 0.65, 0.8, 0.95, 1.0])
    got = enhance(values, sigma=0.15, high=0.65, low=0.35)
    expected = np.array([0.0, 0.05, 0.2, 0.36, 0.5, 0.64, 0.8, 0.95, 1.0, 1.0])
    np.testing.assert_allclose(got, expected)
    assert got.min() >= 0.0 and got.max() <= 1.0
    np.testing.assert_array_equal(values[4], 0.5)  # input untouched


def test_enhance_other_parameters():
    got = enhance(np.array([0.1, 0.5, 0.9]), sigma=0.3, high=0.9, low=0.1)
    np.testing.assert_allclose(got, [0.0, 0.5, 1.0])


# ------------------------------------------------------------------ exactness of the fast loop
@pytest.mark.parametrize("path", PATHS)
@pytest.mark.parametrize("enhancement", [None, THESIS_ENHANCEMENT])
def test_matches_plain_per_sample_loop(enhancement, path, monkeypatch):
    use_path(monkeypatch, path, block=16)  # 70 samples: five blocks, the last one short
    rng = np.random.default_rng(3)
    X = (rng.random((70, 9)) < 0.3).astype(float)
    Y = (rng.random((70, 5)) < 0.4).astype(float)
    model = BAL(
        hidden=6,
        learning_rate=0.3,
        learning_rate_backward=0.1,
        epochs=3,
        weight_scale=0.5,
        enhancement=enhancement,
        random_state=11,
    ).fit(X, Y)
    boost = None if enhancement is None else (lambda v: enhance(v, *enhancement))
    expected = reference_bal(X, Y, 6, 0.3, 0.1, 3, 0.5, 11, boost)
    assert_weights_close(weights_of(model), expected)


@pytest.mark.parametrize("path", PATHS)
def test_one_hot_inputs_zero_targets_match_plain_loop(path, monkeypatch):
    """The sparse case of the self-touch experiment: four one-hot input maps, a one-hot target
    or an all-zero row, thesis enhancement (activations clipped to exactly 0 or 1)."""
    use_path(monkeypatch, path, block=32)
    X, Y = one_hot_task(150, 0)
    assert np.all(X.sum(axis=1) == 4) and np.any(Y.sum(axis=1) == 0)
    model = BAL(
        hidden=12,
        learning_rate=0.3,
        learning_rate_backward=0.2,
        epochs=4,
        weight_scale=1.5,
        enhancement=THESIS_ENHANCEMENT,
        random_state=5,
    ).fit(X, Y)
    expected = reference_bal(X, Y, 12, 0.3, 0.2, 4, 1.5, 5, thesis_boost)
    assert_weights_close(weights_of(model), expected)
    # units in the region the kernel skips (σ <= 0.15 on a 0 target: error exactly 0) are there
    reconstruction, predicted = model.inverse_transform(Y), model.forward(X)
    assert np.mean(reconstruction[X == 0] < 0.15) > 0.1
    assert np.mean(predicted[Y == 0] < 0.15) > 0.1


@pytest.mark.parametrize("path", PATHS)
def test_real_valued_dense_inputs_match_plain_loop(path, monkeypatch):
    """A dense, non-binary X goes through the same code (as input and as backward target)."""
    use_path(monkeypatch, path, block=16)
    rng = np.random.default_rng(8)
    X = rng.random((50, 7))
    X[:, 0] = 1.0  # a column of exact ones next to the real values
    Y = (rng.random((50, 3)) < 0.5).astype(float)
    model = BAL(
        hidden=5,
        learning_rate=0.4,
        epochs=3,
        weight_scale=1.0,
        enhancement=THESIS_ENHANCEMENT,
        random_state=2,
    ).fit(X, Y)
    expected = reference_bal(X, Y, 5, 0.4, 0.4, 3, 1.0, 2, thesis_boost)
    assert_weights_close(weights_of(model), expected)


@needs_numba
def test_kernel_screens_saturated_layers_on_experiment_sizes(monkeypatch):
    """On the experiment's input layout the kernel soon runs both outer layers through the
    float32 screen; the result stays that of the float64 Gram kernel."""
    X, Y = one_hot_task(400, 1, input_groups=(64, 108, 64, 108), n_out=49)
    rng = np.random.default_rng(0)
    hidden = 100  # the saturation comes with enough hidden units
    weights = (
        rng.normal(0.0, 0.3, (X.shape[1] + 1, hidden)),
        rng.normal(0.0, 0.3, (hidden + 1, Y.shape[1])),
        rng.normal(0.0, 0.3, (Y.shape[1] + 1, hidden)),
        rng.normal(0.0, 0.3, (hidden + 1, X.shape[1])),
    )
    orders = [rng.permutation(len(X)) for _ in range(4)]
    runs = {}
    for screen in (-1, 0):
        monkeypatch.setattr(bal_module, "_SCREEN", screen)
        runner = bal_module._KernelEpochs(
            X, Y, [w.copy() for w in weights], (0.2, 0.2), THESIS_ENHANCEMENT
        )
        for order in orders:
            runner.run(order)
        runs[screen] = runner
    assert list(runs[-1].modes) == [1, 1]
    assert_weights_close(runs[-1].weights(), runs[0].weights())


def test_without_numba_same_fit(monkeypatch):
    """The numpy fallback (online blocks, history) gives the kernel's fit up to rounding."""
    X, Y = one_hot_task(120, 4)
    X_val, Y_val = one_hot_task(30, 5)
    params = dict(hidden=10, epochs=4, enhancement=THESIS_ENHANCEMENT, random_state=6)
    fast = BAL(**params).fit(X, Y, validation=(X_val, Y_val))
    monkeypatch.setattr(bal_module, "HAVE_NUMBA", False)
    monkeypatch.setattr(bal_module, "_epoch_runner", bal_module._NumpyEpochs)
    monkeypatch.setattr(bal_module, "_HISTORY_THREAD", False)
    plain = BAL(**params).fit(X, Y, validation=(X_val, Y_val))
    assert_weights_close(weights_of(plain), weights_of(fast))
    for key, values in fast.history_.items():
        np.testing.assert_allclose(plain.history_[key], values, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(plain.forward(X), fast.forward(X), rtol=1e-12)


def test_backward_rate_zero_keeps_backward_weights():
    X, Y, _ = touch_task()
    init = BAL(hidden=5, epochs=1, learning_rate=0.0, random_state=0).fit(X, Y)
    model = BAL(hidden=5, epochs=5, learning_rate_backward=0.0, random_state=0).fit(X, Y)
    np.testing.assert_array_equal(model.weights_output_hidden_, init.weights_output_hidden_)
    np.testing.assert_array_equal(model.weights_hidden_input_, init.weights_hidden_input_)
    assert not np.array_equal(model.weights_hidden_output_, init.weights_hidden_output_)


# ------------------------------------------------------------------ learning
@pytest.mark.parametrize("seed", range(5))
def test_touch_association_both_directions(seed):
    X, Y, input_winners = touch_task()
    model = BAL(hidden=60, epochs=800, learning_rate=0.5, weight_scale=1.0, random_state=seed)
    model.fit(X, Y)
    assert model.score(X, Y) == 1.0
    np.testing.assert_array_equal(model.predict(X), Y.astype(int))
    reconstruction = model.inverse_transform(Y)
    assert reconstruction.shape == X.shape
    edges = np.cumsum((0,) + INPUT_GROUPS)
    for g in range(len(INPUT_GROUPS)):
        winners = reconstruction[:, edges[g] : edges[g + 1]].argmax(axis=1)
        np.testing.assert_array_equal(winners, input_winners[:, g])
    assert model.history_["train_error_forward"][-1] == 0.0


def test_encoder_424_success_rate():
    """4-2-4 encoder, counted as in the BAL papers: a run succeeds when all four patterns are
    reproduced in the forward direction (threshold 0.5) after training."""
    X = np.eye(4)
    seeds = range(50)
    successes = [
        BAL(
            hidden=2,
            learning_rate=0.9,
            weight_scale=2.3,
            epochs=1000,
            threshold=0.5,
            random_state=seed,
        )
        .fit(X, X)
        .score(X, X)
        == 1.0
        for seed in seeds
    ]
    rate = float(np.mean(successes))
    print(f"BAL 4-2-4 encoder success rate: {rate:.0%} of {len(successes)} runs")
    assert 0.05 <= rate <= 1.0


# ------------------------------------------------------------------ prediction options
def test_threshold_rule():
    X, Y, _ = touch_task()
    model = BAL(hidden=8, epochs=20, random_state=1).fit(X, Y)
    activations = model.predict_proba(X)
    np.testing.assert_array_equal(activations, model.forward(X))
    assert activations.min() >= 0.0 and activations.max() <= 1.0
    for threshold in (0.2, 0.4, 0.6):
        model.set_params(threshold=threshold)
        np.testing.assert_array_equal(model.predict(X), (activations > threshold).astype(int))
    model.set_params(threshold=-1.0)
    assert model.predict(X).all()
    model.set_params(threshold=1.0)
    assert not model.predict(X).any()


def test_enhancement_changes_training():
    X, Y, _ = touch_task()
    plain = BAL(hidden=8, epochs=30, random_state=2).fit(X, Y)
    enhanced = BAL(hidden=8, epochs=30, enhancement=(0.15, 0.65, 0.35), random_state=2)
    enhanced.fit(X, Y)
    assert not np.allclose(plain.weights_hidden_output_, enhanced.weights_hidden_output_)
    with pytest.raises(ValueError):
        BAL(enhancement=(0.15, 0.3, 0.6)).fit(X, Y)


# ------------------------------------------------------------------ bookkeeping
def test_deterministic_for_fixed_seed():
    X, Y, _ = touch_task()
    a = BAL(hidden=10, epochs=15, random_state=7).fit(X, Y)
    b = BAL(hidden=10, epochs=15, random_state=7).fit(X, Y)
    c = BAL(hidden=10, epochs=15, random_state=8).fit(X, Y)
    np.testing.assert_array_equal(a.weights_input_hidden_, b.weights_input_hidden_)
    np.testing.assert_array_equal(a.weights_hidden_input_, b.weights_hidden_input_)
    assert a.history_ == b.history_
    assert not np.array_equal(a.weights_input_hidden_, c.weights_input_hidden_)


def test_deterministic_on_one_hot_data_with_validation(monkeypatch):
    X, Y = one_hot_task(300, 2)
    X_val, Y_val = one_hot_task(80, 3)
    params = dict(hidden=20, epochs=6, enhancement=THESIS_ENHANCEMENT, random_state=3)
    monkeypatch.setattr(bal_module, "_HISTORY_THREAD_MIN_SIZE", 0)  # history in the thread
    first = BAL(**params).fit(X, Y, validation=(X_val, Y_val))
    second = BAL(**params).fit(X, Y, validation=(X_val, Y_val))
    # the history thread only moves work in time: the same numbers without it
    monkeypatch.setattr(bal_module, "_HISTORY_THREAD", False)
    inline = BAL(**params).fit(X, Y, validation=(X_val, Y_val))
    for other in (second, inline):
        for a, b in zip(weights_of(first), weights_of(other), strict=True):
            np.testing.assert_array_equal(a, b)
        assert other.history_ == first.history_
    reseeded = BAL(**{**params, "random_state": 4}).fit(X, Y)
    assert not np.array_equal(reseeded.weights_hidden_input_, first.weights_hidden_input_)


def test_history_matches_final_weights():
    """The last history entry is what the fitted model gives, also with repeated input rows
    (the history works on distinct rows) and all-zero target rows."""
    X, Y = one_hot_task(150, 6)
    X, Y = np.vstack([X, X[:60]]), np.vstack([Y, Y[:60]])
    X_val, Y_val = one_hot_task(40, 7)
    model = BAL(hidden=15, epochs=5, enhancement=THESIS_ENHANCEMENT, random_state=1)
    model.fit(X, Y, validation=(X_val, Y_val))
    for split, (inputs, targets) in {"train": (X, Y), "validation": (X_val, Y_val)}.items():
        y_fwd, x_bwd = model.forward(inputs), model.inverse_transform(targets)
        last = {key: values[-1] for key, values in model.history_.items()}
        assert last[f"{split}_mse_forward"] == pytest.approx(np.mean((targets - y_fwd) ** 2))
        assert last[f"{split}_error_forward"] == pytest.approx(1.0 - model.score(inputs, targets))
        assert last[f"{split}_mse_backward"] == pytest.approx(np.mean((inputs - x_bwd) ** 2))
        wrong = np.any((x_bwd > model.threshold) != (inputs > 0.5), axis=1)
        assert last[f"{split}_error_backward"] == pytest.approx(np.mean(wrong))


def test_restore_best_keeps_the_epoch_with_the_lowest_validation_error():
    """With a high constant rate the validation error jumps from epoch to epoch; the model
    keeps the weights of its best epoch, and scores exactly that epoch's error."""
    X, Y = one_hot_task(150, 6)
    X_val, Y_val = one_hot_task(60, 7)
    params = dict(hidden=15, epochs=12, learning_rate=0.8, weight_scale=1.0, random_state=2)
    model = BAL(restore_best=True, **params).fit(X, Y, validation=(X_val, Y_val))
    errors = model.history_["validation_error_forward"]
    assert model.best_epoch_ == int(np.argmin(errors)) + 1 and len(errors) == 12
    assert 1.0 - model.score(X_val, Y_val) == pytest.approx(min(errors))
    last = BAL(**params).fit(X, Y, validation=(X_val, Y_val))
    assert last.best_epoch_ == 12 and last.history_ == model.history_
    assert 1.0 - last.score(X_val, Y_val) == pytest.approx(errors[-1])
    with pytest.raises(ValueError, match="restore_best"):
        BAL(restore_best=True, **params).fit(X, Y)


def test_hidden_activations():
    X, Y, _ = touch_task()
    model = BAL(hidden=9, epochs=30, enhancement=THESIS_ENHANCEMENT, random_state=3).fit(X, Y)
    w_ih, w_ho = model.weights_input_hidden_, model.weights_hidden_output_
    m_oh, m_hi = model.weights_output_hidden_, model.weights_hidden_input_

    def sigmoid(v):
        return 1.0 / (1.0 + np.exp(-v))

    h_fwd = model.hidden_forward(X)
    h_bwd = model.hidden_backward(Y)
    assert h_fwd.shape == h_bwd.shape == (len(X), 9)
    np.testing.assert_allclose(h_fwd, sigmoid(X @ w_ih[:-1] + w_ih[-1]), rtol=1e-13)
    np.testing.assert_allclose(h_bwd, sigmoid(Y @ m_oh[:-1] + m_oh[-1]), rtol=1e-13)
    # the layers the predictions are made of
    np.testing.assert_allclose(model.forward(X), sigmoid(h_fwd @ w_ho[:-1] + w_ho[-1]), rtol=1e-13)
    np.testing.assert_allclose(
        model.inverse_transform(Y), sigmoid(h_bwd @ m_hi[:-1] + m_hi[-1]), rtol=1e-13
    )
    # a dense real-valued X and a single target vector work too; an all-zero target gives
    # the bias activations σ(b)
    dense = np.random.default_rng(0).random((3, X.shape[1]))
    np.testing.assert_allclose(
        model.hidden_forward(dense), sigmoid(dense @ w_ih[:-1] + w_ih[-1]), rtol=1e-13
    )
    np.testing.assert_allclose(model.hidden_backward(Y[0]), h_bwd[:1], rtol=1e-15)
    np.testing.assert_allclose(
        model.hidden_backward(np.zeros(Y.shape[1])), sigmoid(m_oh[-1])[None], rtol=1e-13
    )
    with pytest.raises(ValueError):
        model.hidden_backward(np.zeros((2, Y.shape[1] + 1)))
    with pytest.raises(ValueError):
        model.hidden_forward(np.zeros((2, X.shape[1] + 1)))
    with pytest.raises(NotFittedError):
        BAL().hidden_forward(X)
    with pytest.raises(NotFittedError):
        BAL().hidden_backward(Y)


@pytest.mark.parametrize("thread", [False, True])
def test_early_stopping_after_half_the_epochs(thread, monkeypatch):
    # with the history thread the epoch after the stop has already run: it must be dropped
    monkeypatch.setattr(bal_module, "_HISTORY_THREAD_MIN_SIZE", 0 if thread else math.inf)
    X, Y, _ = touch_task()
    stops = BAL(hidden=8, epochs=21, early_stopping=True, early_stopping_target=0.0)
    stops.fit(X, Y, validation=(X, Y))
    assert stops.stopped_early_
    assert stops.n_epochs_ == math.ceil(21 / 2)
    runs_on = BAL(hidden=8, epochs=21, early_stopping=True, early_stopping_target=1.01)
    runs_on.fit(X, Y, validation=(X, Y))
    assert not runs_on.stopped_early_ and runs_on.n_epochs_ == 21
    # learns the task, stops at the first epoch >= 200 with validation accuracy >= 80 %
    learner = BAL(hidden=40, epochs=400, weight_scale=0.5, early_stopping=True, random_state=0)
    learner.fit(X, Y, validation=(X, Y))
    accuracy = 1.0 - np.array(learner.history_["validation_error_forward"])
    assert learner.stopped_early_ and learner.n_epochs_ >= 200
    assert accuracy[-1] >= 0.8
    assert not np.any(accuracy[199 : learner.n_epochs_ - 1] >= 0.8)
    # the weights are those of the epoch it stopped after (and that the history describes)
    assert len(accuracy) == learner.n_epochs_
    assert accuracy[-1] == pytest.approx(learner.score(X, Y))
    again = BAL(hidden=40, epochs=learner.n_epochs_, weight_scale=0.5, random_state=0).fit(X, Y)
    for a, b in zip(weights_of(learner), weights_of(again), strict=True):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="validation"):
        BAL(early_stopping=True).fit(X, Y)


def test_history_keys_and_lengths():
    X, Y, _ = touch_task()
    model = BAL(hidden=6, epochs=12, random_state=0).fit(X, Y)
    assert set(model.history_) == set(HISTORY_KEYS)
    assert all(len(v) == 12 for v in model.history_.values())
    model.fit(X, Y, validation=(X[:5], Y[:5]))
    assert set(model.history_) == set(HISTORY_KEYS) | set(VALIDATION_HISTORY_KEYS)
    assert all(len(v) == model.n_epochs_ == 12 for v in model.history_.values())
    for key, values in model.history_.items():
        assert all(0.0 <= v <= 1.0 for v in values), key


def test_clone_and_not_fitted():
    model = BAL(hidden=7, learning_rate=0.3, enhancement=(0.1, 0.7, 0.3), random_state=4)
    copy = clone(model)
    assert copy.get_params() == model.get_params()
    with pytest.raises(NotFittedError):
        copy.predict(np.zeros((1, 3)))
    with pytest.raises(NotFittedError):
        copy.inverse_transform(np.zeros((1, 2)))
    X, Y, _ = touch_task()
    model.fit(X, Y)
    assert not hasattr(clone(model), "weights_input_hidden_")
    assert model.n_features_in_ == X.shape[1] and model.n_outputs_ == Y.shape[1]


def test_rejects_non_binary_targets():
    X, Y, _ = touch_task()
    with pytest.raises(ValueError, match="binary"):
        BAL(epochs=1).fit(X, Y * 0.5)


def test_learning_rate_decay_schedule():
    X = np.eye(4)
    constant = BAL(hidden=3, epochs=20, learning_rate=0.5, random_state=0).fit(X, X)
    decayed = BAL(hidden=3, epochs=20, learning_rate=0.5, learning_rate_decay=0.1, random_state=0)
    decayed.fit(X, X)
    # same first epoch (rate 0.5 both), then the decayed run moves less
    assert decayed.history_["train_mse_forward"][0] == constant.history_["train_mse_forward"][0]
    assert not np.allclose(decayed.weights_input_hidden_, constant.weights_input_hidden_)
    # a decay of 1 is the constant rate exactly
    same = BAL(hidden=3, epochs=20, learning_rate=0.5, learning_rate_decay=1.0, random_state=0)
    np.testing.assert_array_equal(
        same.fit(X, X).weights_input_hidden_, constant.weights_input_hidden_
    )
    with pytest.raises(ValueError, match="learning_rate_decay"):
        BAL(learning_rate_decay=0.0).fit(X, X)


@pytest.mark.parametrize("thread", [False, True])
def test_progress_reports_each_epoch_and_changes_nothing(thread, monkeypatch):
    monkeypatch.setattr(bal_module, "_HISTORY_THREAD_MIN_SIZE", 0 if thread else math.inf)
    X, Y, _ = touch_task()
    calls = []
    watched = BAL(hidden=10, epochs=7, random_state=2).fit(
        X, Y, progress=lambda *a: calls.append(a)
    )
    plain = BAL(hidden=10, epochs=7, random_state=2).fit(X, Y)
    assert calls == [(e, 7) for e in range(1, 8)]
    for a, b in zip(weights_of(watched), weights_of(plain), strict=True):
        np.testing.assert_array_equal(a, b)
    assert watched.history_ == plain.history_
    # early stopping: one call per recorded epoch, then (done, done)
    calls.clear()
    stops = BAL(hidden=8, epochs=21, early_stopping=True, early_stopping_target=0.0)
    stops.fit(X, Y, validation=(X, Y), progress=lambda *a: calls.append(a))
    assert calls == [(e, 21) for e in range(1, 12)] + [(11, 11)]


def test_progress_from_an_enclosing_reporting_block():
    from devrobot.progress import reporting

    X, Y, _ = touch_task()
    calls, explicit = [], []
    with reporting(lambda *a: calls.append(a)):
        BAL(hidden=6, epochs=3, random_state=0).fit(X, Y)
        BAL(hidden=6, epochs=2, random_state=0).fit(X, Y, progress=lambda *a: explicit.append(a))
    BAL(hidden=6, epochs=2, random_state=0).fit(X, Y)  # outside the block: nobody listens
    assert calls == [(1, 3), (2, 3), (3, 3)] and explicit == [(1, 2), (2, 2)]
