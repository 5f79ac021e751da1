"""Back-propagation with momentum (seed 002 §4.2.2, eqs. 4.7-4.12, 4.16), in numpy.

A feedforward network of sigmoid layers (inputs -> hidden layers -> outputs). Per sample n,

    v_i^(l)(n) = Σ_{j=0..p} w_ij^(l)(n) y_j^(l-1)(n)          (4.7; y_0 = 1 is the bias)
    y_i^(l)(n) = 1 / (1 + exp(-v_i^(l)(n)))                    (4.8)
    e_i(n)     = d_i(n) - y_i^(L)(n)                           (4.9)
    w(n+1)     = w(n) + α (w(n) - w(n-1)) + η δ_i^(l)(n) y_j^(l-1)(n)      (4.10)
    δ_i^(L)(n) = e_i(n) y_i^(L)(n) (1 - y_i^(L)(n))            (4.11)
    δ_i^(l)(n) = y_i^(l)(n) (1 - y_i^(l)(n)) Σ_k δ_k^(l+1)(n) w_ki^(l+1)(n)   (4.12)

so η δ y is -η ∂E(n)/∂w for E(n) = ½ Σ_i e_i²(n) (4.16; checked against finite differences in
the tests). Training is online: every sample once per epoch in a seeded random order, one
update (4.10) per sample. The epoch's error is Σ_n E(n) over the training set with the weights
at the end of the epoch; training stops when it is <= `target_sse` (0.006) or after `epochs`
(500). Deterministic for a fixed `random_state`; weights start uniform in ±`init_scale`.
"""

from __future__ import annotations

import numpy as np
from scipy.special import expit
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted

try:  # optional accelerator: the same online loop compiled (the tests compare both)
    from numba import njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised only without numba
    HAVE_NUMBA = False

__all__ = ["MomentumMLP", "sum_squared_error"]


def sum_squared_error(outputs: np.ndarray, targets: np.ndarray) -> float:
    """Σ_n ½ Σ_i e_i²(n) (eq. 4.16 summed over the samples)."""
    return float(0.5 * np.sum((np.asarray(targets) - np.asarray(outputs)) ** 2))


class MomentumMLP(BaseEstimator):
    """Sigmoid MLP trained by online back-propagation with momentum (eqs. 4.7-4.12).

    `hidden`: sizes of the hidden layers ((6, 6): the thesis' choice). After `fit`,
    `weights_` is the list of (n_out, n_in + 1) matrices (column 0 multiplies the bias input),
    `history_` the epoch errors, `converged_` whether `target_sse` was reached, `epochs_run_`.
    """

    def __init__(
        self,
        hidden: tuple[int, ...] = (6, 6),
        learning_rate: float = 1.0,
        momentum: float = 0.5,
        epochs: int = 500,
        target_sse: float = 0.006,
        init_scale: float = 0.5,
        random_state: int | None = 0,
        use_numba: bool = True,
    ) -> None:
        self.hidden = hidden
        self.learning_rate = learning_rate
        self.momentum = momentum
        self.epochs = epochs
        self.target_sse = target_sse
        self.init_scale = init_scale
        self.random_state = random_state
        self.use_numba = use_numba

    # --- network -----------------------------------------------------------------------------
    def init_weights(self, n_inputs: int, n_outputs: int, rng: np.random.Generator) -> list:
        sizes = [n_inputs, *self.hidden, n_outputs]
        return [
            rng.uniform(-self.init_scale, self.init_scale, (sizes[k + 1], sizes[k] + 1))
            for k in range(len(sizes) - 1)
        ]

    @staticmethod
    def forward(weights: list, x: np.ndarray) -> list[np.ndarray]:
        """Activities of every layer for one input `x` (inputs first, outputs last)."""
        ys = [np.asarray(x, dtype=float)]
        for w in weights:
            v = w[:, 0] + w[:, 1:] @ ys[-1]  # eq. 4.7 (y_0 = 1)
            ys.append(expit(v))  # eq. 4.8
        return ys

    @staticmethod
    def corrections(weights: list, ys: list[np.ndarray], d: np.ndarray) -> list[np.ndarray]:
        """δ_i^(l) y_j^(l-1) per layer (the η-free term of eq. 4.10), bias column first."""
        delta = (d - ys[-1]) * ys[-1] * (1.0 - ys[-1])  # eqs. 4.9, 4.11
        out = [None] * len(weights)
        for layer in range(len(weights) - 1, -1, -1):
            below = ys[layer]
            out[layer] = np.outer(delta, np.concatenate(([1.0], below)))
            if layer:
                delta = below * (1.0 - below) * (weights[layer][:, 1:].T @ delta)  # eq. 4.12
        return out

    @staticmethod
    def step(weights: list, previous: list, corrections: list, eta: float, alpha: float):
        """One update of eq. 4.10; returns (new weights, the weights before it)."""
        new = [w + alpha * (w - p) + eta * c for w, p, c in zip(weights, previous, corrections)]
        return new, weights

    def _outputs(self, weights: list, X: np.ndarray) -> np.ndarray:
        y = X
        for w in weights:
            y = expit(y @ w[:, 1:].T + w[:, 0])
        return y

    # --- training ----------------------------------------------------------------------------
    def fit(self, X, y):
        X = np.asarray(X, dtype=float)
        d = np.asarray(y, dtype=float)
        if d.ndim == 1:
            d = d[:, None]
        if X.ndim != 2 or len(X) != len(d) or len(X) == 0:
            raise ValueError(f"X must be (n, p) and y (n,) or (n, k), got {X.shape} and {d.shape}")
        if not (np.all(np.isfinite(X)) and np.all(np.isfinite(d))):
            raise ValueError("X or y holds NaN or infinite values")
        rng = np.random.default_rng(self.random_state)
        weights = self.init_weights(X.shape[1], d.shape[1], rng)
        previous = [w.copy() for w in weights]
        history = []
        converged = False
        compiled = HAVE_NUMBA and self.use_numba
        sizes = np.array([X.shape[1], *self.hidden, d.shape[1]], dtype=np.int64)
        for _ in range(self.epochs):
            order = rng.permutation(len(X))
            if compiled:
                packed, packed_prev = _pack(weights, sizes), _pack(previous, sizes)
                _epoch_kernel(packed, packed_prev, sizes, X, d, order,
                              float(self.learning_rate), float(self.momentum))  # fmt: skip
                weights, previous = _unpack(packed, sizes), _unpack(packed_prev, sizes)
            else:
                for n in order:
                    ys = self.forward(weights, X[n])
                    weights, previous = self.step(
                        weights, previous, self.corrections(weights, ys, d[n]),
                        self.learning_rate, self.momentum,
                    )  # fmt: skip
            sse = sum_squared_error(self._outputs(weights, X), d)
            if not np.isfinite(sse):
                raise FloatingPointError(f"back-propagation diverged (error {sse})")
            history.append(sse)
            if sse <= self.target_sse:
                converged = True
                break
        self.weights_ = weights
        self.history_ = history
        self.converged_ = converged
        self.epochs_run_ = len(history)
        self.n_outputs_ = d.shape[1]
        return self

    def predict_proba(self, X) -> np.ndarray:
        """Network outputs (n,) for one output neuron, else (n, k)."""
        check_is_fitted(self, "weights_")
        out = self._outputs(self.weights_, np.asarray(X, dtype=float))
        return out[:, 0] if out.shape[1] == 1 else out

    def predict(self, X) -> np.ndarray:
        return (self.predict_proba(X) >= 0.5).astype(np.int64)

    # --- persistence (devrobot.models.persist stores arrays, not lists of them) ---------------
    def save(self, path, metadata: dict | None = None):
        """Write the fitted network with `devrobot.models.persist.save_model` (no pickle)."""
        from devrobot.models.persist import save_model

        for k, w in enumerate(self.weights_):
            setattr(self, f"layer{k}_", w)
        try:
            return save_model(path, self, metadata)
        finally:
            for k in range(len(self.weights_)):
                delattr(self, f"layer{k}_")

    def _restore_after_load(self) -> None:
        layers = sorted(
            (name for name in vars(self) if name.startswith("layer") and name.endswith("_")),
            key=lambda name: int(name[5:-1]),
        )
        self.weights_ = [np.asarray(getattr(self, name), dtype=float) for name in layers]
        for name in layers:
            delattr(self, name)


def _pack(weights: list, sizes: np.ndarray) -> np.ndarray:
    """Layers as one (L, max out, max in + 1) array (zero padded) for the compiled loop."""
    out = np.zeros((len(weights), int(sizes[1:].max()), int(sizes[:-1].max()) + 1))
    for k, w in enumerate(weights):
        out[k, : w.shape[0], : w.shape[1]] = w
    return out


def _unpack(packed: np.ndarray, sizes: np.ndarray) -> list:
    return [packed[k, : sizes[k + 1], : sizes[k] + 1].copy() for k in range(len(sizes) - 1)]


def _epoch_python(w, prev, sizes, X, d, order, eta, alpha):  # pragma: no cover - compiled
    """One online epoch of eqs. 4.7-4.12 on packed weights, in place (compiled by numba)."""
    n_layers = len(sizes) - 1
    width = 0
    for k in range(len(sizes)):
        width = max(width, sizes[k])
    ys = np.zeros((n_layers + 1, width))
    delta = np.zeros(width)
    below_delta = np.zeros(width)
    for n in order:
        for j in range(sizes[0]):
            ys[0, j] = X[n, j]
        for layer in range(n_layers):  # eqs. 4.7, 4.8
            for i in range(sizes[layer + 1]):
                v = w[layer, i, 0]
                for j in range(sizes[layer]):
                    v += w[layer, i, j + 1] * ys[layer, j]
                ys[layer + 1, i] = 1.0 / (1.0 + np.exp(-v))
        top = n_layers
        for i in range(sizes[top]):  # eqs. 4.9, 4.11
            y = ys[top, i]
            delta[i] = (d[n, i] - y) * y * (1.0 - y)
        for layer in range(n_layers - 1, -1, -1):
            if layer:  # eq. 4.12 with the weights before this sample's update
                for j in range(sizes[layer]):
                    acc = 0.0
                    for i in range(sizes[layer + 1]):
                        acc += delta[i] * w[layer, i, j + 1]
                    y = ys[layer, j]
                    below_delta[j] = y * (1.0 - y) * acc
            for i in range(sizes[layer + 1]):  # eq. 4.10
                for j in range(sizes[layer] + 1):
                    y = 1.0 if j == 0 else ys[layer, j - 1]
                    old = w[layer, i, j]
                    w[layer, i, j] = old + alpha * (old - prev[layer, i, j]) + eta * delta[i] * y
                    prev[layer, i, j] = old
            if layer:
                for j in range(sizes[layer]):
                    delta[j] = below_delta[j]


_epoch_kernel = njit(cache=True)(_epoch_python) if HAVE_NUMBA else _epoch_python
