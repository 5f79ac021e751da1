"""T-MPSOM (SPEC 6.6, seed 000 section 4): arbor, activity of both variants on hand-computed
cases, the normalized activity-gated learning rule, the compiled step against the loops, and
the paper's observation (map side ratio = input size ratio, small arbor sigma)."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from devrobot.models import tmpsom as T
from devrobot.models.haptic_chain import population_code
from devrobot.models.tmpsom import TMPSOM, arbor, normalize, step_loops


def test_arbor_follows_the_equation_by_hand():
    # 3 neurons over 5 inputs: max alpha / max beta = 2 / 4, row i centred on input 2 i
    a = arbor(3, 5, 1.0)
    assert a.shape == (3, 5)
    assert a[1, 2] == pytest.approx(1.0) and a[2, 4] == pytest.approx(1.0)
    assert a[0, 1] == pytest.approx(math.exp(-0.25 / 2.0))  # (0 - 0.5 * 1)^2 / 2
    assert a[2, 0] == pytest.approx(math.exp(-4.0 / 2.0))
    # small sigma: each row sees essentially its own element only
    assert np.allclose(arbor(4, 4, 0.05), np.eye(4), atol=1e-12)
    # one input element: every neuron is centred on it
    assert np.allclose(arbor(3, 1, 1.0)[:, 0], np.exp(-(np.arange(3.0) ** 2) / 2.0))
    with pytest.raises(ValueError, match="sigma"):
        arbor(3, 3, 0.0)


def _two_by_two(variant: str) -> TMPSOM:
    model = TMPSOM(shape=(2, 2), n_a=2, n_b=2, variant=variant, arbor_sigma=1.0).initialize()
    e = np.eye(2)
    # w_a^ij = e_i, w_b^ij = e_(1 - i)  (unit vectors, already normalized)
    model.weights_a_ = np.array([[e[0], e[0]], [e[1], e[1]]])
    model.weights_b_ = np.array([[e[1], e[1]], [e[0], e[0]]])
    return model


@pytest.mark.parametrize("variant", ["multiplicative", "additive"])
def test_activity_of_a_tiny_map_by_hand(variant):
    model = _two_by_two(variant)
    k = math.exp(-0.5)  # A(0, 1) = A(1, 0) for 2 neurons over 2 inputs, sigma 1
    # a = (3, 4) -> (0.6, 0.8), b = (2, 0) -> (1, 0): inputs are normalized first
    x = model.activity(np.array([3.0, 4.0]), np.array([2.0, 0.0]))
    sa = np.array([[0.6, 0.6], [0.8, 0.8]])  # sum_m A(i, m) w_a^ij_m a_m = A(i, i) a_i
    sb = np.array([[0.0, 0.0], [1.0, k]])  # sum_n A(j, n) w_b^ij_n b_n
    expected = sa * sb if variant == "multiplicative" else sa + sb
    assert np.allclose(x, expected)
    # neuron (1, 1): 0.8 e^-0.5 multiplied, 0.8 + e^-0.5 added
    assert x[1, 1] == pytest.approx(0.8 * k if variant == "multiplicative" else 0.8 + k)


@pytest.mark.parametrize("variant", ["multiplicative", "additive"])
def test_learning_rule_normalizes_and_is_gated_by_the_neighbourhood_activity(variant):
    model = TMPSOM(shape=(3, 4), n_a=5, n_b=3, variant=variant, random_state=3).initialize()
    before_a, before_b = model.weights_a_.copy(), model.weights_b_.copy()
    a, b = np.array([5.0, 1.0, 0.0, 2.0, 3.0]), np.array([0.0, 4.0, 1.0])
    x = model.activity(a, b)
    alpha = 0.4
    # a tiny neighbourhood: G = identity, so beta = x / max x
    model.step(10.0 * a, 0.5 * b, alpha=alpha, sigma=1e-3)  # scaled inputs: normalized away
    assert np.allclose(np.linalg.norm(model.weights_a_, axis=-1), 1.0)
    assert np.allclose(np.linalg.norm(model.weights_b_, axis=-1), 1.0)
    gain = alpha * x / x.max()
    expected_a = normalize(before_a + gain[:, :, None] * (normalize(a) - before_a))
    expected_b = normalize(before_b + gain[:, :, None] * (normalize(b) - before_b))
    assert np.allclose(model.weights_a_, expected_a)
    assert np.allclose(model.weights_b_, expected_b)
    # the most active neuron moved towards the input by alpha before the normalization
    peak = np.unravel_index(np.argmax(x), x.shape)
    moved = normalize(before_a[peak] + alpha * (normalize(a) - before_a[peak]))
    assert np.allclose(model.weights_a_[peak], moved)
    # and ends closer to the input than it was
    assert model.weights_a_[peak] @ normalize(a) > before_a[peak] @ normalize(a)


def test_neighbourhood_sum_spreads_learning_to_silent_neurons():
    model = TMPSOM(shape=(1, 3), n_a=1, n_b=3, variant="multiplicative",
                   arbor_sigma=0.05).initialize()  # fmt: skip
    model.weights_a_[:] = 1.0
    model.weights_b_[:] = normalize(np.ones(3))
    before = model.weights_b_.copy()
    # only neuron (0, 0) is active: b excites column 0 alone (tiny arbor)
    x = model.step(np.ones(1), np.array([1.0, 0.0, 0.0]), alpha=0.5, sigma=1.0)
    assert x[0, 0] > 0 and np.allclose(x[0, 1:], 0.0, atol=1e-12)
    moved = np.linalg.norm(model.weights_b_ - before, axis=-1)[0]
    # beta_01 = G(1) / G(0) = e^-0.5, beta_02 = e^-2: the update falls off with distance
    assert moved[0] > moved[1] > moved[2] > 0


@pytest.mark.parametrize("variant", ["multiplicative", "additive"])
def test_compiled_step_equals_the_loops_and_numpy(variant):
    model = TMPSOM(shape=(4, 3), n_a=6, n_b=5, variant=variant, random_state=1).initialize()
    loops, numpy_model = copy.deepcopy(model), copy.deepcopy(model)
    rng = np.random.default_rng(0)
    for t in range(6):
        a, b = rng.random(6), rng.random(5)
        alpha, sigma = model.schedule(t)
        x = model.step(a, b)
        x_loops = step_loops(loops, a, b, alpha, sigma)
        g_rows, g_cols = numpy_model._neighbourhood(sigma)
        x_numpy = T._step_numpy(numpy_model.weights_a_, numpy_model.weights_b_,
                                numpy_model._arbor_a, numpy_model._arbor_b, normalize(a),
                                normalize(b), g_rows, g_cols, alpha,
                                variant == "multiplicative")  # fmt: skip
        assert np.allclose(x, x_loops, atol=1e-13) and np.allclose(x, x_numpy, atol=1e-13)
    for other in (loops, numpy_model):
        assert np.allclose(model.weights_a_, other.weights_a_, atol=1e-13)
        assert np.allclose(model.weights_b_, other.weights_b_, atol=1e-13)


def test_parameters_are_checked():
    with pytest.raises(ValueError, match="variant"):
        TMPSOM(variant="max").initialize()
    with pytest.raises(ValueError, match="shape"):
        TMPSOM(shape=(0, 3)).initialize()
    model = TMPSOM(shape=(2, 2), n_a=3, n_b=2).initialize()
    with pytest.raises(ValueError, match="3 and 2 elements, got 4 and 2"):
        model.step(np.ones(4), np.ones(2))


# --- the paper's observation (seed 000 section 7) -----------------------------------------------
def _combos(m: int, n: int, rng, count: int = 300, noise: float = 0.2):
    """Two population-coded variables (m and n values) with additive uniform noise."""
    u, v = rng.integers(0, m, count), rng.integers(0, n, count)
    a = population_code(u, 0, m - 1, m) + noise * rng.random((count, m))
    b = population_code(v, 0, n - 1, n) + noise * rng.random((count, n))
    return a, b, u * n + v


def _decoding(shape, sigma, variant, seed, m=10, n=5) -> float:
    """Share of new noisy inputs whose peak neuron is labelled (on the training inputs, by
    majority) with their (u, v) combination: how well the map's peaks code both inputs."""
    rng = np.random.default_rng(seed)
    a, b, y = _combos(m, n, rng)
    model = TMPSOM(shape=shape, n_a=m, n_b=n, variant=variant, arbor_sigma=sigma,
                   iterations=1000, random_state=seed).fit(a, b)  # fmt: skip
    peaks = model.transform(a, b).argmax(axis=1)
    label = {}
    for unit in np.unique(peaks):
        values, counts = np.unique(y[peaks == unit], return_counts=True)
        label[unit] = values[counts.argmax()]
    a_test, b_test, y_test = _combos(m, n, np.random.default_rng(seed + 100))
    test_peaks = model.transform(a_test, b_test).argmax(axis=1)
    return float(np.mean([label.get(p, -1) == t for p, t in zip(test_peaks, y_test)]))


@pytest.mark.parametrize("variant", ["multiplicative", "additive"])
def test_best_when_the_side_ratio_matches_the_input_ratio_and_the_arbor_is_small(variant):
    # inputs of 10 and 5 elements, 50 neurons: 10 x 5 has m / rows = n / cols
    def score(shape, sigma):
        return np.mean([_decoding(shape, sigma, variant, seed) for seed in (0, 1)])

    matched = score((10, 5), 0.5)
    assert matched > 0.95
    for mismatched in ((5, 10), (25, 2), (2, 25)):
        assert score(mismatched, 0.5) < matched - 0.3, mismatched
    assert score((10, 5), 4.0) < matched - 0.15  # a wide arbor smears the activity
