"""Tensor-Multiple Peak Self-Organizing Map, T-MPSOM (SPEC 6.6, seed 000 section 4).

An ``rows x cols`` grid of neurons n_ij; every iteration each neuron receives two input vectors
a (m elements) and b (n elements) and has one weight vector for each, w_a^ij (m) and w_b^ij (n).
With both inputs and every weight vector normalized to unit length (L2) each iteration:

    (eq. 1, multiplicative)  x_ij = (sum_m A(i, m) w_a^ij_m a_m) * (sum_n A(j, n) w_b^ij_n b_n)
    (eq. 2, additive)        x_ij = (sum_m A(i, m) w_a^ij_m a_m) + (sum_n A(j, n) w_b^ij_n b_n)
    (eq. 3, arbor)           A(alpha, beta) = exp(-(alpha - (max alpha / max beta) beta)^2 / 2 s^2)
    (eq. 4, 5, learning)     w_a^ij += alpha(t) beta_ij(t) (a - w_a^ij),  the same for w_b
    (eq. 6)                  beta_ij = beta'_ij / max_kl beta'_kl
    (eq. 7)                  beta'_ij = sum_kl x_kl G(n_kl, n_ij)

In the arbor, alpha is the neuron's row index i (for input a; its column j for b) and beta the
input element's index: row i looks at the a-elements around m = i (m_max / i_max), so the rows
spread evenly over a and the columns over b, with a receptive field of width s (in neuron
spacings). The arbor is the unnormalized Gaussian (peak 1; the paper writes "proportional to"):
a row that falls between input elements when the map is much taller than a is long sees less,
which is the paper's observation that the map's side ratio should follow the input sizes.
G is the Gaussian exp(-d^2 / 2 sigma_G^2) of the grid distance d between two neurons; it is
separable, G = G_rows (x) G_cols, so eq. 7 is the matrix product G_rows X G_cols.

Sign of the update: the paper prints eq. 4 and 5 with a minus, w(t+1) = w(t) - alpha beta
(a - w), which moves the weights away from the input (and, with the normalization, away from
every input ever seen); a self-organizing map moves them towards it. This implementation reads
the minus as a typo and uses +, the form of every SOM the paper cites.

Schedules: alpha(t) = alpha_s (alpha_e / alpha_s)^(t / T) and the same for sigma_G (the
paper only says 0 <= alpha(t) <= 1 and alpha(t) -> 0); t = 0..T-1 the iteration.

The training step (`TMPSOM.step`) runs in a numba kernel when numba is importable
(`_step_kernel`, one pass over the weights for the activity and one for the update), else in
vectorized numpy (`_step_numpy`; the same arithmetic up to rounding order); `step_loops` is
the same step written as the loops the equations read as, for the tests and the benchmark.
The weights stay non-negative when the inputs are (the update is a convex combination), so
the activity is too.
"""

from __future__ import annotations

import math
import numbers

import numpy as np
from sklearn.base import BaseEstimator

try:  # optional accelerator; the numpy step gives the same numbers up to rounding
    from numba import njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised only without numba
    HAVE_NUMBA = False

__all__ = ["EPS", "HAVE_NUMBA", "VARIANTS", "TMPSOM", "arbor", "normalize", "step_loops"]

VARIANTS = ("multiplicative", "additive")
EPS = 1e-12  # a vector shorter than this is left as it is by the normalization (all zeros)


def arbor(n_neurons: int, n_inputs: int, sigma: float) -> np.ndarray:
    """(n_neurons, n_inputs) arbor A(alpha, beta) of eq. 3 (peak 1).

    A[alpha, beta] = exp(-(alpha - (max alpha / max beta) beta)^2 / (2 sigma^2)), alpha the
    neuron index 0..n_neurons-1, beta the input index 0..n_inputs-1; with one input element
    (max beta = 0) the ratio is taken as 0 (every neuron is centred on that element).
    """
    if n_neurons < 1 or n_inputs < 1:
        raise ValueError(f"arbor needs >= 1 neuron and input, got {n_neurons}, {n_inputs}")
    if not sigma > 0:
        raise ValueError(f"arbor sigma must be > 0, got {sigma!r}")
    alpha = np.arange(n_neurons, dtype=float)[:, None]
    beta = np.arange(n_inputs, dtype=float)[None, :]
    ratio = (n_neurons - 1) / (n_inputs - 1) if n_inputs > 1 else 0.0
    # A(alpha, beta) = exp(-(alpha - (max alpha / max beta) beta)^2 / 2 sigma^2)   (eq. 3)
    return np.exp(-((alpha - ratio * beta) ** 2) / (2.0 * sigma * sigma))


def normalize(v: np.ndarray, axis: int = -1) -> np.ndarray:
    """`v` scaled to unit L2 length along `axis` (vectors shorter than EPS are left alone)."""
    v = np.asarray(v, dtype=np.float64)
    norm = np.sqrt(np.sum(v * v, axis=axis, keepdims=True))
    return v / np.where(norm > EPS, norm, 1.0)


_OFFSETS: dict[int, np.ndarray] = {}


def _gaussian_1d(n: int, sigma: float) -> np.ndarray:
    """(n, n) exp(-(k - i)^2 / 2 sigma^2): n exponentials gathered by |k - i|."""
    if n not in _OFFSETS:
        d = np.arange(n)
        _OFFSETS[n] = np.abs(d[:, None] - d[None, :])
    d = np.arange(n, dtype=float)
    return np.exp(-(d * d) / (2.0 * sigma * sigma))[_OFFSETS[n]]


def decay(start: float, end: float, t: int, total: int) -> float:
    """p(t) = p_s (p_e / p_s)^(t / T), t = 0..T-1."""
    return float(start * (end / start) ** (t / max(total, 1)))


def _step_numpy(wa, wb, arbor_a, arbor_b, a, b, g_rows, g_cols, alpha, multiplicative):
    """One training step in numpy, weights updated in place; returns x (rows, cols)."""
    # s_a[ij] = sum_m A(i, m) w_a^ij_m a_m ; s_b[ij] = sum_n A(j, n) w_b^ij_n b_n
    s_a = np.einsum("ijm,im->ij", wa, arbor_a * a)
    s_b = np.einsum("ijn,jn->ij", wb, arbor_b * b)
    x = s_a * s_b if multiplicative else s_a + s_b  # eq. 1 / eq. 2
    beta_prime = g_rows @ x @ g_cols  # beta'_ij = sum_kl x_kl G(n_kl, n_ij)   (eq. 7)
    peak = float(beta_prime.max())
    if peak > EPS:
        gain = (alpha / peak) * beta_prime  # alpha(t) beta_ij, beta = beta' / max   (eq. 6)
        for w, v in ((wa, a), (wb, b)):
            # w += alpha beta (input - w)   (eq. 4, 5; + sign, see module doc), in place
            w *= (1.0 - gain)[:, :, None]
            w += gain[:, :, None] * v
            # weights normalized every iteration
            norm = np.sqrt(np.einsum("ijk,ijk->ij", w, w))
            w /= np.where(norm > EPS, norm, 1.0)[:, :, None]
    return x


if HAVE_NUMBA:

    @njit(cache=True)
    def _update_kernel(w, v, gain):  # pragma: no cover - compiled
        rows, cols, k = w.shape
        for i in range(rows):
            for j in range(cols):
                g = gain[i, j]
                total = 0.0
                for e in range(k):
                    value = w[i, j, e] * (1.0 - g) + g * v[e]  # w += g (v - w)
                    w[i, j, e] = value
                    total += value * value
                if total > EPS * EPS:
                    scale = 1.0 / np.sqrt(total)
                    for e in range(k):
                        w[i, j, e] *= scale

    @njit(cache=True)
    def _step_kernel(wa, wb, arbor_a, arbor_b, a, b, g_rows, g_cols, alpha, multiplicative):
        rows, cols, m = wa.shape  # pragma: no cover - compiled
        n = wb.shape[2]
        pa = np.empty((rows, m))
        for i in range(rows):
            for e in range(m):
                pa[i, e] = arbor_a[i, e] * a[e]
        pb = np.empty((cols, n))
        for j in range(cols):
            for e in range(n):
                pb[j, e] = arbor_b[j, e] * b[e]
        x = np.empty((rows, cols))
        for i in range(rows):
            for j in range(cols):
                sa = 0.0
                for e in range(m):
                    sa += wa[i, j, e] * pa[i, e]
                sb = 0.0
                for e in range(n):
                    sb += wb[i, j, e] * pb[j, e]
                x[i, j] = sa * sb if multiplicative else sa + sb
        beta_prime = g_rows @ x @ g_cols
        peak = beta_prime.max()
        if peak > EPS:
            gain = beta_prime * (alpha / peak)
            _update_kernel(wa, a, gain)
            _update_kernel(wb, b, gain)
        return x

    _step = _step_kernel
else:  # pragma: no cover
    _step = _step_numpy


class TMPSOM(BaseEstimator):
    """One T-MPSOM (module doc): ``shape`` = (rows, cols) neurons, inputs of ``n_a`` / ``n_b``.

    Parameters
    ----------
    shape : (rows, cols); rows spread over input a, cols over input b (eq. 3).
    n_a, n_b : input sizes m and n.
    variant : "multiplicative" (eq. 1) or "additive" (eq. 2).
    arbor_sigma : s of eq. 3, in neuron spacings (the paper: "kept small").
    alpha_start, alpha_end : learning rate alpha(t), geometric decay over ``iterations``.
    sigma_start, sigma_end : width of G (neuron spacings); ``sigma_start=None`` -> max(shape)/4.
    iterations : T, the length of the schedule.
    random_state : seed of the initial weights (uniform in [0, 1), then normalized).

    Fitted attributes: ``weights_a_`` (rows, cols, n_a), ``weights_b_`` (rows, cols, n_b),
    ``iterations_done_``.
    """

    def __init__(
        self,
        shape=(5, 5),
        n_a=5,
        n_b=5,
        variant="multiplicative",
        arbor_sigma=0.5,
        alpha_start=0.3,
        alpha_end=0.01,
        sigma_start=None,
        sigma_end=0.5,
        iterations=5000,
        random_state=None,
    ):
        self.shape = shape
        self.n_a = n_a
        self.n_b = n_b
        self.variant = variant
        self.arbor_sigma = arbor_sigma
        self.alpha_start = alpha_start
        self.alpha_end = alpha_end
        self.sigma_start = sigma_start
        self.sigma_end = sigma_end
        self.iterations = iterations
        self.random_state = random_state

    # ------------------------------------------------------------------ setup
    def _check_params(self) -> tuple[int, int]:
        shape = tuple(self.shape) if not isinstance(self.shape, str) else ()
        if len(shape) != 2 or not all(
            isinstance(s, numbers.Integral) and not isinstance(s, bool) and s >= 1 for s in shape
        ):
            raise ValueError(f"shape must be two positive ints (rows, cols), got {self.shape!r}")
        for name in ("n_a", "n_b", "iterations"):
            value = getattr(self, name)
            if not isinstance(value, numbers.Integral) or value < 1:
                raise ValueError(f"{name} must be a positive int, got {value!r}")
        if self.variant not in VARIANTS:
            raise ValueError(f"variant must be one of {VARIANTS}, got {self.variant!r}")
        for name in ("arbor_sigma", "alpha_start", "alpha_end", "sigma_end"):
            value = getattr(self, name)
            if not isinstance(value, numbers.Real) or not value > 0:
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        if self.alpha_start > 1:
            raise ValueError(
                f"alpha_start must be <= 1 (0 <= alpha(t) <= 1), got {self.alpha_start}"
            )
        if self.sigma_start is not None and not self.sigma_start > 0:
            raise ValueError(f"sigma_start must be None or > 0, got {self.sigma_start!r}")
        return int(shape[0]), int(shape[1])

    def initialize(self) -> TMPSOM:
        """Random non-negative weights, normalized; returns self (ready for `step`)."""
        rows, cols = self._check_params()
        rng = np.random.default_rng(self.random_state)
        self.weights_a_ = normalize(rng.random((rows, cols, self.n_a)))
        self.weights_b_ = normalize(rng.random((rows, cols, self.n_b)))
        self.iterations_done_ = 0
        self._prepare()
        return self

    def _prepare(self) -> None:
        rows, cols = self._check_params()
        self._arbor_a = arbor(rows, self.n_a, float(self.arbor_sigma))  # (rows, m)
        self._arbor_b = arbor(cols, self.n_b, float(self.arbor_sigma))  # (cols, n)
        self._g_cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    def _restore_after_load(self) -> None:
        """Called by `devrobot.models.persist.load_model` once the weights are set."""
        self._prepare()

    @property
    def n_neurons(self) -> int:
        rows, cols = self._check_params()
        return rows * cols

    @property
    def neighbourhood_start(self) -> float:
        return float(max(self._check_params()) / 4.0 if self.sigma_start is None
                     else self.sigma_start)  # fmt: skip

    def schedule(self, t: int) -> tuple[float, float]:
        """(alpha(t), sigma_G(t)) at iteration t."""
        total = int(self.iterations)
        return (
            decay(float(self.alpha_start), float(self.alpha_end), t, total),
            decay(self.neighbourhood_start, float(self.sigma_end), t, total),
        )

    def _neighbourhood(self, sigma: float) -> tuple[np.ndarray, np.ndarray]:
        key = round(sigma, 6)
        if key not in self._g_cache:
            if len(self._g_cache) > 4:
                self._g_cache.clear()
            rows, cols = self._check_params()
            self._g_cache[key] = (_gaussian_1d(rows, sigma), _gaussian_1d(cols, sigma))
        return self._g_cache[key]

    # ------------------------------------------------------------------ activity
    def _check_inputs(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a = np.asarray(a, dtype=np.float64)
        b = np.asarray(b, dtype=np.float64)
        if a.shape[-1] != self.n_a or b.shape[-1] != self.n_b:
            raise ValueError(
                f"T-MPSOM {tuple(self.shape)} takes inputs of {self.n_a} and {self.n_b} "
                f"elements, got {a.shape[-1]} and {b.shape[-1]}"
            )
        if a.shape[:-1] != b.shape[:-1]:
            raise ValueError(f"inputs a {a.shape} and b {b.shape} differ in their leading shape")
        return a, b

    def partial_sums(self, a, b) -> tuple[np.ndarray, np.ndarray]:
        """The two sums of eq. 1/2 for already normalized inputs a (..., m), b (..., n):
        (..., rows, cols) each."""
        a, b = self._check_inputs(a, b)
        # s_a[ij] = sum_m A(i, m) w_a^ij_m a_m ; s_b[ij] = sum_n A(j, n) w_b^ij_n b_n
        eff_a = self._arbor_a[:, None, :] * self.weights_a_
        eff_b = self._arbor_b[None, :, :] * self.weights_b_
        s_a = np.einsum("ijm,...m->...ij", eff_a, a)
        s_b = np.einsum("ijn,...n->...ij", eff_b, b)
        return s_a, s_b

    def activity(self, a, b) -> np.ndarray:
        """(..., rows, cols) activity x of eq. 1 / 2; a and b are normalized first."""
        s_a, s_b = self.partial_sums(normalize(a), normalize(b))
        return s_a * s_b if self.variant == "multiplicative" else s_a + s_b

    def transform(self, a, b) -> np.ndarray:
        """(n_samples, rows * cols) activity of each sample (rows of a, b), flattened."""
        x = self.activity(np.atleast_2d(a), np.atleast_2d(b))
        return x.reshape(x.shape[0], -1)

    # ------------------------------------------------------------------ learning
    def step(self, a, b, alpha: float | None = None, sigma: float | None = None) -> np.ndarray:
        """One training iteration on one input pair; returns the (rows, cols) activity x it
        computed (before the update). ``alpha`` / ``sigma``: override the schedule."""
        if not hasattr(self, "weights_a_"):
            self.initialize()
        a, b = self._check_inputs(a, b)
        a = normalize(a)  # inputs normalized every iteration
        b = normalize(b)
        t = int(self.iterations_done_)
        scheduled = self.schedule(min(t, int(self.iterations) - 1))
        alpha = scheduled[0] if alpha is None else float(alpha)
        sigma = scheduled[1] if sigma is None else float(sigma)
        g_rows, g_cols = self._neighbourhood(sigma)
        x = _step(self.weights_a_, self.weights_b_, self._arbor_a, self._arbor_b, a, b, g_rows,
                  g_cols, alpha, self.variant == "multiplicative")  # fmt: skip
        self.iterations_done_ = t + 1
        return x

    def fit(self, A, B, y=None):
        """Standalone training: ``iterations`` steps on rows of A (samples, m) / B (samples,
        n) drawn uniformly at random (``random_state``); returns self."""
        A, B = self._check_inputs(np.atleast_2d(A), np.atleast_2d(B))
        self.initialize()
        rng = np.random.default_rng(None if self.random_state is None else self.random_state + 1)
        for index in rng.integers(0, A.shape[0], size=int(self.iterations)):
            self.step(A[index], B[index])
        return self


def step_loops(model: TMPSOM, a, b, alpha: float, sigma: float) -> np.ndarray:
    """`TMPSOM.step` written as plain loops over neurons and input elements (the reference the
    vectorized step is tested against, and the benchmark's naive peer); updates `model`."""
    rows, cols = model._check_params()
    a = [float(v) for v in np.asarray(a, dtype=float)]
    b = [float(v) for v in np.asarray(b, dtype=float)]
    norm_a = math.sqrt(sum(v * v for v in a))
    norm_b = math.sqrt(sum(v * v for v in b))
    a = [v / norm_a for v in a] if norm_a > EPS else a
    b = [v / norm_b for v in b] if norm_b > EPS else b
    ratio_a = (rows - 1) / (len(a) - 1) if len(a) > 1 else 0.0
    ratio_b = (cols - 1) / (len(b) - 1) if len(b) > 1 else 0.0
    s2 = 2.0 * model.arbor_sigma**2
    wa, wb = model.weights_a_, model.weights_b_
    x = [[0.0] * cols for _ in range(rows)]
    for i in range(rows):
        for j in range(cols):
            sum_a = 0.0
            for m in range(len(a)):
                sum_a += math.exp(-((i - ratio_a * m) ** 2) / s2) * wa[i, j, m] * a[m]
            sum_b = 0.0
            for n in range(len(b)):
                sum_b += math.exp(-((j - ratio_b * n) ** 2) / s2) * wb[i, j, n] * b[n]
            x[i][j] = sum_a * sum_b if model.variant == "multiplicative" else sum_a + sum_b
    beta = [[0.0] * cols for _ in range(rows)]
    for i in range(rows):
        for j in range(cols):
            total = 0.0
            for k in range(rows):
                for m in range(cols):
                    d2 = (k - i) ** 2 + (m - j) ** 2
                    total += x[k][m] * math.exp(-d2 / (2.0 * sigma * sigma))
            beta[i][j] = total
    peak = max(max(row) for row in beta)
    if peak > EPS:
        for i in range(rows):
            for j in range(cols):
                gain = alpha * beta[i][j] / peak
                for w, v in ((wa, a), (wb, b)):
                    for k in range(len(v)):
                        w[i, j, k] += gain * (v[k] - w[i, j, k])
                    norm = math.sqrt(sum(w[i, j, k] ** 2 for k in range(len(v))))
                    if norm > EPS:
                        for k in range(len(v)):
                            w[i, j, k] /= norm
    model.iterations_done_ = int(getattr(model, "iterations_done_", 0)) + 1
    return np.array(x)
