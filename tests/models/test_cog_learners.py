"""Cog's hand learners (seed 002 ch. 4): features, competitive net, backprop, RPN."""

from __future__ import annotations

import numpy as np
import pytest

from devrobot.models import backprop
from devrobot.models.backprop import MomentumMLP, sum_squared_error
from devrobot.models.cog_features import (
    curl_features,
    input_difference,
    quantize,
    seven_bit,
    slip_inputs,
)
from devrobot.models.competitive import CompetitiveNet, mexican_hat
from devrobot.models.persist import load_model
from devrobot.models.rpn import ClassifiedRPN, reward_from_slip


# --- features ---------------------------------------------------------------------------------
def test_quantization_bins_of_eq_4_15():
    levels = quantize(np.array([0, 1, 20, 21, 40, 41, 60, 61, 80, 81, 127]))
    assert levels.tolist() == [0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5]
    with pytest.raises(ValueError, match="0..127"):
        quantize(np.array([128]))


def test_force_is_seven_bit():
    assert seven_bit(np.array([0, 1, 2, 255, 200])).tolist() == [0, 0, 1, 127, 100]
    with pytest.raises(ValueError, match="0..255"):
        seven_bit(np.array([256]))


def _curl(free: int, yielding: list[int], hold: int, rate: int = 10) -> np.ndarray:
    """pot trace: `free` samples at `rate` counts/sample, the yielding differences, a hold."""
    diffs = [rate] * free + yielding + [0] * hold + [-rate] * 5
    return np.concatenate([[20], 20 + np.cumsum(diffs)])


def _touch(pot, at: int) -> np.ndarray:
    """(T, 2) 8-bit FSR readings: the finger feels the object from sample `at` on."""
    force = np.zeros((len(pot), 2))
    force[at:, 0] = 60
    return force


def test_delta_t_counts_the_moving_samples_after_the_contact():
    pot = _curl(6, [7, 5, 4, 3], 6)  # 6 free samples, 4 yielding, then held
    force = np.zeros((len(pot), 2))
    force[4:, 1] = 201  # 8-bit -> 7-bit 100; contact at sample 4
    assert curl_features(pot, force) == (6, 100)  # dp[4], dp[5] free + 4 yielding
    hard = _curl(6, [], 8)  # stops at once at contact: no yielding phase
    assert curl_features(hard, _touch(hard, 6))[0] == 0
    soft = _curl(4, [8, 7, 6, 5, 4, 3, 3, 3], 4)
    assert curl_features(soft, _touch(soft, 4))[0] == 8
    # no FSR contact: nothing yields (the object never pushed back)
    assert curl_features(soft, np.zeros((len(soft), 2)))[0] == 0


def test_delta_t_ignores_the_stalled_motors_creep():
    """After the finger stops, the stalled motor creeps 1-2 counts per sample while its PID
    duty and the cable tension rise: at most ZERO_TOLERANCE x C1 is not motion (Δt would
    otherwise grow with how long the creep lasts, not with the object's compliance)."""
    from devrobot.models.cog_features import ZERO_TOLERANCE

    assert 0.2 <= ZERO_TOLERANCE <= 0.3
    held = _curl(6, [7, 5], 8)
    creep = _curl(6, [7, 5, 2, 2, 1, 2, 1, 2], 0)
    touch = _touch(held, 6)
    assert curl_features(creep, _touch(creep, 6))[0] == curl_features(held, touch)[0] == 2
    assert curl_features(creep, _touch(creep, 6), zero_tolerance=0.1)[0] == 4  # 1 count


def test_delta_t_ignores_the_start_up_and_the_contact_dip():
    """The PID's start-up (accelerating to C1, before the contact) and the dip right after the
    proximal phalanx touches (the distal spring preload lags the motor loop; dp/dt recovers)
    leave Δt as it is: only how long the finger goes on moving after the contact counts. (The
    span between the first and the last non-constant sample flipped with the dip.)"""
    start = [2, 3, 4, 7, 9, 11, 12, 12]  # start-up, then free curl at 12 counts/sample
    distal = [9, 10, 10, 10, 10, 10]  # after the contact at sample 8: the distal joint curls

    def curl(after: list[int]) -> np.ndarray:
        return np.concatenate([[0], np.cumsum(start + after + [0] * 6 + [-10] * 5)])

    plain = curl([10, 10] + distal)
    for dip in ([8, 7], [5, 4], [10, 7]):  # a dip to at most ZERO_TOLERANCE x C1 is a stop
        hard = curl(dip + distal)
        assert curl_features(hard, _touch(hard, 8))[0] == curl_features(plain, _touch(plain, 8))[0]
    assert curl_features(plain, _touch(plain, 8))[0] == 8
    soft = curl([8, 7] + distal + [7, 5, 4])  # the object yields 3 samples more
    assert curl_features(soft, _touch(soft, 8))[0] == 11
    # a partial last sample (the finger stops within a 0.14 s sample) is one sample at most
    stop = curl([8, 7] + distal + [4])
    assert curl_features(stop, _touch(stop, 8))[0] == 9
    no_startup = np.concatenate([[0], np.cumsum([12] * 8 + [8, 7] + distal + [0] * 6)])
    assert curl_features(no_startup, _touch(no_startup, 8))[0] == 8


def test_slip_inputs_pair_readings_0_28_s_apart():
    sensors = np.array([[0, 40, 255], [10, 40, 255], [42, 0, 160], [42, 0, 160]])
    x = slip_inputs(sensors)  # 7-bit: [0,20,127] -> [21,0,80]
    assert x.tolist() == [[0, 1, 5, 2, 0, 4], [1, 1, 5, 2, 0, 4]]
    assert input_difference(x).tolist() == [2, 1]
    assert slip_inputs(sensors[:2]).shape == (0, 6)


# --- competitive network ----------------------------------------------------------------------
def test_mexican_hat_excites_near_and_inhibits_the_penumbra():
    c = mexican_hat(3, 2.0)
    assert c[3] == 1.0 and np.allclose(c, c[::-1]) and c[2] > 0
    assert c[1] == pytest.approx(0.0) and np.all(c[[0, 6]] < 0)  # |k| = 3 inhibitory
    narrow = mexican_hat(3, 0.5)
    assert np.all(narrow[[2, 4]] < 0)  # at the end of training only the winner is excited


def test_relaxation_follows_eq_4_5():
    net = CompetitiveNet(n_neurons=3, beta=0.5, relax_steps=1, gain=1.0)
    net.weights_ = np.eye(3)
    lateral = np.array([-0.5, 1.0, -0.5])
    x = np.array([1.0, 0.0, 0.0])
    drive = 1.0 - (1.0 - net.weights_ @ x)  # the best neuron's drive is 1
    y0 = np.maximum(drive, 0.0)
    expected = np.maximum(drive + 0.5 * np.array([y0[0] - 0.5 * y0[1], y0[1] - 0.5 * (y0[0] +
                          y0[2]), y0[2] - 0.5 * y0[1]]), 0.0)  # fmt: skip
    assert np.allclose(net.relax(x, lateral), expected)


def test_competitive_net_finds_six_clusters_of_a_toy_2d_case():
    rng = np.random.default_rng(0)
    centres = np.array([[2, 20], [5, 40], [9, 60], [14, 80], [20, 100], [3, 110]], float)
    X = np.concatenate([c + rng.normal(0, [0.7, 3.0], (10, 2)) for c in centres])
    labels = np.repeat(np.arange(6), 10)
    net = CompetitiveNet(epochs=150, random_state=3).fit(X)
    assert sorted(net.assign_classes(X, labels).tolist()) == [0, 1, 2, 3, 4, 5]
    assert np.mean(net.predict_class(X) == labels) == 1.0
    # every neuron sits on its cluster's centre in input units
    for neuron, cls in enumerate(net.neuron_class_):
        assert np.allclose(net.prototypes_[neuron], centres[cls], atol=[1.0, 4.0])
    test = centres + rng.normal(0, [0.7, 3.0], centres.shape)
    assert net.predict_class(test).tolist() == [0, 1, 2, 3, 4, 5]
    again = CompetitiveNet(epochs=150, random_state=3).fit(X)
    assert np.array_equal(again.weights_, net.weights_)


# --- back-propagation with momentum -----------------------------------------------------------
def _loss(weights, x, d):
    return sum_squared_error(MomentumMLP.forward(weights, x)[-1], d)


def test_backprop_correction_is_the_negative_gradient_by_finite_differences():
    rng = np.random.default_rng(1)
    net = MomentumMLP(hidden=(6, 2), init_scale=1.0)
    weights = net.init_weights(6, 1, rng)
    x, d = rng.integers(0, 6, 6).astype(float) / 5, np.array([1.0])
    corrections = MomentumMLP.corrections(weights, MomentumMLP.forward(weights, x), d)
    eps = 1e-6
    for layer, w in enumerate(weights):
        for index in np.ndindex(w.shape):
            plus = [v.copy() for v in weights]
            minus = [v.copy() for v in weights]
            plus[layer][index] += eps
            minus[layer][index] -= eps
            numeric = (_loss(plus, x, d) - _loss(minus, x, d)) / (2 * eps)
            assert corrections[layer][index] == pytest.approx(-numeric, abs=1e-8)


def test_momentum_term_of_eq_4_10():
    w = [np.array([[1.0, 2.0]])]
    prev = [np.array([[0.5, 2.5]])]
    corr = [np.array([[0.1, -0.2]])]
    new, old = MomentumMLP.step(w, prev, corr, eta=2.0, alpha=0.9)
    assert np.allclose(new[0], [[1.0 + 0.9 * 0.5 + 0.2, 2.0 - 0.9 * 0.5 - 0.4]])
    assert old is w


def test_compiled_epoch_equals_the_numpy_loop():
    rng = np.random.default_rng(2)
    X = rng.integers(0, 6, (40, 6)).astype(float)
    y = (X[:, 3:].sum(axis=1) < X[:, :3].sum(axis=1)).astype(float)
    a = MomentumMLP(epochs=3, learning_rate=0.8, use_numba=False).fit(X, y)
    b = MomentumMLP(epochs=3, learning_rate=0.8, use_numba=True).fit(X, y)
    for wa, wb in zip(a.weights_, b.weights_):
        assert np.allclose(wa, wb, atol=1e-10)


def test_stops_at_the_target_error_or_the_epoch_limit(tmp_path):
    X = np.array([[0, 0, 0, 5, 5, 5], [5, 5, 5, 0, 0, 0]] * 3, dtype=float)
    y = np.array([1, 0] * 3, dtype=float)
    net = MomentumMLP(learning_rate=1.0, momentum=0.5, epochs=500, random_state=0).fit(X, y)
    assert net.converged_ and net.history_[-1] <= 0.006 < net.history_[-2]
    assert net.epochs_run_ == len(net.history_) < 500
    short = MomentumMLP(epochs=3, target_sse=0.0).fit(X, y)
    assert short.epochs_run_ == 3 and not short.converged_
    path = short.save(tmp_path / "slip.npz", {"seed": 0})
    loaded, meta = load_model(path, MomentumMLP)
    assert meta == {"seed": 0} and loaded.history_ == short.history_
    assert np.array_equal(loaded.predict_proba(X), short.predict_proba(X))
    assert backprop.HAVE_NUMBA in (True, False)


# --- reinforced probability net ---------------------------------------------------------------
def test_rpn_update_by_hand():
    rpn = ClassifiedRPN(n_classes=2, n_actions=4, learning_rate=2.0, damping=0.5)
    assert np.allclose(rpn.probabilities(1), 0.25)
    change = rpn.update(1, 2, reward_from_slip(0.1))  # r = 0.8
    # Δw = η ξ r M (1 - M) = 2 * 0.5 * 0.8 * 0.25 on action 2 only
    assert np.allclose(change, [0, 0, 0.2, 0]) and np.allclose(rpn.weights[0], 0)
    m = 1 / (1 + np.exp(-0.2))
    assert rpn.probabilities(1)[2] == pytest.approx(m / (m + 1.5))
    rpn.update(1, 0, reward_from_slip(1.0))  # r = -1
    assert rpn.weights[1, 0] == pytest.approx(-0.25)
    with pytest.raises(ValueError, match="class"):
        rpn.update(2, 0, 1.0)


def test_rpn_learns_the_stable_action():
    rpn = ClassifiedRPN(n_classes=1, n_actions=8, learning_rate=1.0, damping=1.0)
    rng = np.random.default_rng(0)
    run = rpn.learn(0, 200, lambda a, t: 1.0 if a == 5 else -1.0, rng)
    assert rpn.best(0) == 5 and rpn.probabilities(0)[5] > 0.5
    assert run["weights"].shape == (201, 8)
