"""Kohonen self-organizing map (SPEC 6.1, seed 001 section 4.1) as a scikit-learn transformer.

Thesis rule (SPEC 6.1), per epoch e = 1..e_max, every sample once in random order:

    winner   i* = argmin_i ||x - w_i||
    update   w_i += alpha(e) h(i*, i) (x - w_i)
    h        = exp(-d^2(i*, i) / lambda^2(e))        (no factor 2 in the exponent, as in the SPEC)
    alpha(e) = alpha_s (alpha_f / alpha_s)^((e - 1) / e_max), the same form for lambda (sigma)

``d`` is the Euclidean distance between unit positions on the map (``grid_positions_``).

``minisom_compatible=True`` instead reproduces ``MiniSom.train(data, epochs, use_epochs=True)``
of minisom 2.3.6 (per-epoch decay, with e0 = e - 1 counted from 0):

    alpha(e0) = alpha_s / (1 + e0 / (e_max / 2))          ("asymptotic_decay", ends at ~alpha_s/3)
    sigma(e0) = sigma_s / (1 + e0 / (e_max / 2))          (alpha_end, sigma_end, schedule unused)
    gaussian  h = exp(-dx^2 / (2 sigma^2)) * exp(-dy^2 / (2 sigma^2))   (factor 2, separable)
    discrete  h = 1 where |i - i*| < sigma and |j - j*| < sigma on the integer grid indices
             (minisom's "bubble", open box even on a hexagonal map)

The learning-rate and radius therefore differ from the thesis schedule in form (hyperbolic, not
geometric), in their end values (one third of the start, not alpha_end / sigma_end) and the
Gaussian is twice as wide for the same sigma. minisom draws one permutation for all epochs;
``fit_with`` takes any order, so the comparison feeds both the same one.

The online loop runs in a numba kernel when numba is importable, otherwise in a numpy loop with
the same float64 operations in the same order (sequential sum over features for the squared
distance, first minimum wins, ``w += (h * alpha) * (x - w)``), so both give identical weights.
The neighbourhood table of an epoch is computed once in numpy and shared by both paths.
"""

from __future__ import annotations

import numbers

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import check_is_fitted, validate_data

try:  # optional accelerator; the numpy loop below gives identical results
    from numba import njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised only without numba
    HAVE_NUMBA = False

__all__ = ["SOM", "HAVE_NUMBA", "grid_positions"]

_HEX_ROW_HEIGHT = np.sqrt(3.0) / 2.0
_TOPOLOGIES = ("rectangular", "hexagonal")
_NEIGHBORHOODS = ("gaussian", "discrete")
_SCHEDULES = ("exponential", "linear", "inverse")
_ALGORITHMS = ("online", "batch")
_INITS = ("sample", "pca")


def grid_positions(grid: tuple[int, int], topology: str = "rectangular") -> np.ndarray:
    """(n_units, 2) map coordinates of unit ``u = i * grid[1] + j``, in unit spacings.

    Rectangular: (i, j). Hexagonal (minisom's convention, so both maps agree): rows j are
    sqrt(3)/2 apart and every other row counted from the last one is shifted by -0.5 in i,
    so each interior unit has 6 neighbours at distance 1.
    """
    n_rows, n_cols = grid
    i_index, j_index = np.meshgrid(np.arange(n_rows), np.arange(n_cols), indexing="ij")
    x = i_index.astype(float)
    y = j_index.astype(float)
    if topology == "hexagonal":
        x = x - 0.5 * ((n_cols - 1 - j_index) % 2 == 0)
        y = y * _HEX_ROW_HEIGHT
    return np.column_stack([x.ravel(), y.ravel()])


def grid_adjacency(positions: np.ndarray, topology: str = "rectangular") -> np.ndarray:
    """(n_units, n_units) bool map neighbours of units at `positions` (rectangular: the 8
    around, hexagonal: the 6 at distance 1)."""
    distance = np.sqrt(np.sum((positions[:, None] - positions[None]) ** 2, axis=-1))
    limit = np.sqrt(2.0) if topology == "rectangular" else 1.0
    return (distance > 0) & (distance <= limit + 1e-9)


def _online_epoch_numpy(weights, data, order, alpha, neighbourhood):
    """One online epoch in numpy, in place; same arithmetic order as ``_online_epoch_kernel``.

    Returns the sum over the visited samples of ||x - w_i*|| at the time x was visited.
    """
    n_features = weights.shape[1]
    error_sum = 0.0
    for sample_index in order:
        x = data[sample_index]
        # i* = argmin_i ||x - w_i||^2, summed feature by feature (sequential order)
        squared = np.zeros(weights.shape[0])
        for k in range(n_features):
            diff = x[k] - weights[:, k]
            squared += diff * diff
        winner = int(np.argmin(squared))
        error_sum += np.sqrt(squared[winner])
        # w_i += alpha h(i*, i) (x - w_i)
        gain = neighbourhood[winner] * alpha
        weights += gain[:, None] * (x - weights)
    return error_sum


if HAVE_NUMBA:

    @njit(cache=True)
    def _online_epoch_kernel(weights, data, order, alpha, neighbourhood):  # pragma: no cover
        n_units, n_features = weights.shape
        # feature-major working copy: the loops over units are independent and vectorize,
        # while each unit still sums its features sequentially (same order as the numpy loop)
        columns = np.ascontiguousarray(weights.T)
        squared = np.empty(n_units)
        gain = np.empty(n_units)
        error_sum = 0.0
        for t in range(order.shape[0]):
            s = order[t]
            # i* = argmin_i ||x - w_i||^2 (first minimum wins, as np.argmin)
            squared[:] = 0.0
            for k in range(n_features):
                xk = data[s, k]
                for i in range(n_units):
                    diff = xk - columns[k, i]
                    squared[i] += diff * diff
            best = 0
            for i in range(1, n_units):
                if squared[i] < squared[best]:
                    best = i
            error_sum += np.sqrt(squared[best])
            # w_i += alpha h(i*, i) (x - w_i)
            for i in range(n_units):
                gain[i] = neighbourhood[best, i] * alpha
            for k in range(n_features):
                xk = data[s, k]
                for i in range(n_units):
                    columns[k, i] += gain[i] * (xk - columns[k, i])
        weights[:, :] = columns.T
        return error_sum

    _online_epoch = _online_epoch_kernel
else:  # pragma: no cover
    _online_epoch = _online_epoch_numpy


def _pairwise_distances(X: np.ndarray, weights: np.ndarray, chunk: int = 2048) -> np.ndarray:
    """(n_samples, n_units) exact ||x - w_i|| (differences, not the dot-product expansion)."""
    out = np.empty((X.shape[0], weights.shape[0]))
    for start in range(0, X.shape[0], chunk):
        block = X[start : start + chunk]
        diff = block[:, None, :] - weights[None, :, :]
        out[start : start + chunk] = np.sqrt(np.einsum("nuk,nuk->nu", diff, diff))
    return out


class SOM(TransformerMixin, BaseEstimator):
    """Self-organizing map on a 2-D grid of ``grid[0] * grid[1]`` units.

    Parameters
    ----------
    grid : (rows, cols); unit ``u = i * cols + j`` sits at ``grid_positions_[u]``.
    topology : "rectangular" or "hexagonal" (6 neighbours, minisom's row offsets).
    neighborhood : "gaussian" (h = exp(-d^2 / lambda^2)) or "discrete" (h = 1 for d <= lambda).
    alpha_start, alpha_end : learning rate at the first epoch and the schedule's end value.
    sigma_start, sigma_end : neighbourhood radius lambda; ``sigma_start=None`` -> max(grid) / 2.
    schedule : per-epoch decay from start to end value, x = (e - 1) / e_max:
        "exponential" p_s (p_f / p_s)^x (SPEC 6.1), "linear" p_s + (p_f - p_s) x,
        "inverse" p_s / (1 + x (p_s / p_f - 1)).
    epochs : passes over the data.
    algorithm : "online" (SPEC 6.1) or "batch" (per epoch: all winners, then every weight is the
        neighbourhood-weighted mean of the data, w_i = sum_j h(c_j, i) x_j / sum_j h(c_j, i)).
    init : "sample" (random training samples, SPEC 6.1) or "pca" (grid on the first two
        principal components, +-1 standard deviation).
    minisom_compatible : reproduce minisom 2.3.6 ``train(..., use_epochs=True)`` (see module doc).
    random_state : int or None; the Generator is built in ``fit``.

    Attributes
    ----------
    weights_ : (n_units, n_features_in_) codebook.
    grid_positions_ : (n_units, 2) unit coordinates on the map.
    quantization_errors_ : (epochs,) mean distance of the samples to their winner during each
        epoch (online: measured when the sample is visited, before its update; batch: with
        the weights the epoch starts from). Free to record; ``quantization_error(X)`` gives
        the value for the final weights.
    alphas_, sigmas_ : (epochs,) the schedule that was used.
    n_features_in_ : number of input features.
    """

    def __init__(
        self,
        grid=(9, 12),
        topology="rectangular",
        neighborhood="gaussian",
        alpha_start=0.5,
        alpha_end=0.01,
        sigma_start=None,
        sigma_end=0.5,
        schedule="exponential",
        epochs=100,
        algorithm="online",
        init="sample",
        minisom_compatible=False,
        random_state=None,
    ):
        self.grid = grid
        self.topology = topology
        self.neighborhood = neighborhood
        self.alpha_start = alpha_start
        self.alpha_end = alpha_end
        self.sigma_start = sigma_start
        self.sigma_end = sigma_end
        self.schedule = schedule
        self.epochs = epochs
        self.algorithm = algorithm
        self.init = init
        self.minisom_compatible = minisom_compatible
        self.random_state = random_state

    # ------------------------------------------------------------------ validation
    def _check_params(self) -> tuple[int, int]:
        grid = tuple(self.grid) if not isinstance(self.grid, str) else ()
        if len(grid) != 2 or not all(
            isinstance(g, numbers.Integral) and not isinstance(g, bool) and g >= 1 for g in grid
        ):
            raise ValueError(f"grid must be two positive ints (rows, cols), got {self.grid!r}")
        for name, value, allowed in (
            ("topology", self.topology, _TOPOLOGIES),
            ("neighborhood", self.neighborhood, _NEIGHBORHOODS),
            ("schedule", self.schedule, _SCHEDULES),
            ("algorithm", self.algorithm, _ALGORITHMS),
            ("init", self.init, _INITS),
        ):
            if value not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, got {value!r}")
        if not isinstance(self.epochs, numbers.Integral) or self.epochs < 1:
            raise ValueError(f"epochs must be a positive int, got {self.epochs!r}")
        for name in ("alpha_start", "alpha_end", "sigma_end"):
            value = getattr(self, name)
            if not isinstance(value, numbers.Real) or not value > 0:
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        if self.sigma_start is not None and (
            not isinstance(self.sigma_start, numbers.Real) or not self.sigma_start > 0
        ):
            raise ValueError(f"sigma_start must be None or positive, got {self.sigma_start!r}")
        if self.minisom_compatible and self.algorithm != "online":
            raise ValueError("minisom_compatible applies to algorithm='online' only")
        return int(grid[0]), int(grid[1])

    # ------------------------------------------------------------------ schedule
    def _decay(self, start: float, end: float) -> np.ndarray:
        """Per-epoch values, epoch e = 1..e_max."""
        e_max = self.epochs
        e = np.arange(1, e_max + 1, dtype=float)
        if self.minisom_compatible:
            # minisom asymptotic_decay: p / (1 + t / (T / 2)), t = e - 1
            return start / (1.0 + (e - 1.0) / (e_max / 2.0))
        x = (e - 1.0) / e_max
        if self.schedule == "exponential":
            # alpha(e) = alpha_s (alpha_f / alpha_s)^((e - 1) / e_max)   (SPEC 6.1)
            return start * (end / start) ** x
        if self.schedule == "linear":
            return start + (end - start) * x
        return start / (1.0 + x * (start / end - 1.0))

    def _neighbourhood_table(self, sigma: float) -> np.ndarray:
        """(n_units, n_units) h(i*, i) for radius ``sigma``."""
        positions = self.grid_positions_
        if self.minisom_compatible:
            if self.neighborhood == "gaussian":
                d = 2.0 * sigma * sigma
                dx = positions[:, None, 0] - positions[None, :, 0]
                dy = positions[:, None, 1] - positions[None, :, 1]
                # h = exp(-dx^2 / 2 sigma^2) exp(-dy^2 / 2 sigma^2)   (minisom _gaussian)
                return np.exp(-np.power(dx, 2) / d) * np.exp(-np.power(dy, 2) / d)
            n_cols = self._grid_shape[1]
            units = np.arange(positions.shape[0])
            i_index, j_index = units // n_cols, units % n_cols
            # h = 1 on the open box |i - i*| < sigma, |j - j*| < sigma   (minisom _bubble)
            inside_i = np.abs(i_index[:, None] - i_index[None, :]) < sigma
            inside_j = np.abs(j_index[:, None] - j_index[None, :]) < sigma
            return (inside_i & inside_j).astype(float)
        squared = np.sum((positions[:, None, :] - positions[None, :, :]) ** 2, axis=-1)
        if self.neighborhood == "gaussian":
            # h = exp(-d^2(i*, i) / lambda^2)   (SPEC 6.1, no factor 2)
            return np.exp(-squared / (sigma * sigma))
        # discrete: h = 1 for d(i*, i) <= lambda   (bubble)
        return (squared <= sigma * sigma + 1e-12).astype(float)

    # ------------------------------------------------------------------ fitting
    def _initial_weights(self, X: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        n_units = self._grid_shape[0] * self._grid_shape[1]
        if self.init == "sample":
            replace = X.shape[0] < n_units
            return X[rng.choice(X.shape[0], size=n_units, replace=replace)].copy()
        mean = X.mean(axis=0)
        centred = X - mean
        _, singular, components = np.linalg.svd(centred, full_matrices=False)
        scale = singular / np.sqrt(max(X.shape[0] - 1, 1))
        n_rows, n_cols = self._grid_shape
        c1, c2 = np.meshgrid(
            np.linspace(-1.0, 1.0, n_rows), np.linspace(-1.0, 1.0, n_cols), indexing="ij"
        )
        weights = np.tile(mean, (n_units, 1))
        if components.shape[0] >= 1:
            weights += c1.reshape(-1, 1) * scale[0] * components[0]
        if components.shape[0] >= 2:
            weights += c2.reshape(-1, 1) * scale[1] * components[1]
        # tiny jitter breaks ties between units on degenerate (e.g. constant) data
        return weights + 1e-9 * rng.standard_normal(weights.shape)

    def fit(self, X, y=None):
        """Initialize the weights (``init``) and train for ``epochs``; returns self."""
        self._grid_shape = self._check_params()
        X = validate_data(self, X, dtype=np.float64, ensure_min_samples=1)
        rng = np.random.default_rng(self.random_state)
        return self._train(X, self._initial_weights(X, rng), None, rng)

    def fit_with(self, X, initial_weights, order=None):
        """Train from given ``initial_weights`` (n_units, n_features) and sample ``order``.

        ``order``: (n_samples,) indices reused every epoch, or (epochs, n_steps) one row per
        epoch; None draws a fresh permutation per epoch from ``random_state``. Batch training
        takes ``order=None``.
        """
        self._grid_shape = self._check_params()
        X = validate_data(self, X, dtype=np.float64, ensure_min_samples=1)
        n_units = self._grid_shape[0] * self._grid_shape[1]
        weights = np.array(initial_weights, dtype=np.float64, copy=True)
        if weights.shape != (n_units, X.shape[1]):
            raise ValueError(
                f"initial_weights must have shape {(n_units, X.shape[1])}, got {weights.shape}"
            )
        if order is not None:
            if self.algorithm != "online":
                raise ValueError("order applies to algorithm='online' only")
            order = np.asarray(order, dtype=np.int64)
            if order.ndim == 1:
                order = np.tile(order, (self.epochs, 1))
            if order.ndim != 2 or order.shape[0] != self.epochs:
                raise ValueError(
                    f"order must be (n_steps,) or ({self.epochs}, n_steps), got {order.shape}"
                )
            if order.size and (order.min() < 0 or order.max() >= X.shape[0]):
                raise ValueError("order holds indices outside 0..n_samples-1")
            order = np.ascontiguousarray(order)
        return self._train(X, weights, order, np.random.default_rng(self.random_state))

    def _train(self, X, weights, order, rng):
        self.grid_positions_ = grid_positions(self._grid_shape, self.topology)
        sigma_start = (
            max(self._grid_shape) / 2.0 if self.sigma_start is None else float(self.sigma_start)
        )
        self.alphas_ = self._decay(float(self.alpha_start), float(self.alpha_end))
        self.sigmas_ = self._decay(sigma_start, float(self.sigma_end))
        X = np.ascontiguousarray(X)
        if self.algorithm == "batch":
            weights, errors = self._train_batch(X, weights)
        else:
            errors = np.empty(self.epochs)
            for epoch in range(self.epochs):
                table = self._neighbourhood_table(self.sigmas_[epoch])
                epoch_order = rng.permutation(X.shape[0]) if order is None else order[epoch]
                error_sum = _online_epoch(
                    weights, X, epoch_order, float(self.alphas_[epoch]), table
                )
                errors[epoch] = error_sum / max(len(epoch_order), 1)
        self.weights_ = weights
        self.quantization_errors_ = errors
        return self

    def _train_batch(self, X, weights):
        """All batch epochs; returns the final weights and the per-epoch errors.

        Per epoch, with the weights w the epoch starts from:

            c_j = argmin_i ||x_j - w_i||^2 = argmin_i (||w_i||^2 - 2 x_j.w_i)
            w_i = sum_j h(c_j, i) x_j / sum_j h(c_j, i)
                = sum_u h(u, i) S_u / sum_u h(u, i) n_u

        with S_u the sum and n_u the number of the samples won by unit u. The winner search is
        one matrix product of [x_j, 1] with [-2 w_i, ||w_i||^2] (no temporaries of the size of
        the distance matrix besides the product itself); S_u is one weighted bincount over the
        flattened (unit, feature) index; the neighbourhood is applied on the (units x units)
        level. The squared map distances between units are computed once per fit.
        """
        n_samples, n_features = X.shape
        n_units = weights.shape[0]
        positions = self.grid_positions_
        map_squared = np.sum((positions[:, None, :] - positions[None, :, :]) ** 2, axis=-1)
        x_squared = np.einsum("nk,nk->n", X, X)
        augmented = np.empty((n_samples, n_features + 1))
        augmented[:, :n_features] = X
        augmented[:, n_features] = 1.0
        codebook = np.empty((n_units, n_features + 1))
        rows = np.arange(n_samples)
        cell = np.arange(n_features)
        flat_X = X.ravel()
        errors = np.empty(self.epochs)
        for epoch in range(self.epochs):
            sigma = float(self.sigmas_[epoch])
            if self.neighborhood == "gaussian":
                # h = exp(-d^2(i*, i) / lambda^2)   (SPEC 6.1, no factor 2)
                table = np.exp(-map_squared / (sigma * sigma))
            else:  # discrete: h = 1 for d(i*, i) <= lambda
                table = (map_squared <= sigma * sigma + 1e-12).astype(float)
            np.multiply(weights, -2.0, out=codebook[:, :n_features])
            codebook[:, n_features] = np.einsum("uk,uk->u", weights, weights)
            partial = augmented @ codebook.T  # ||w_i||^2 - 2 x_j.w_i
            winners = np.argmin(partial, axis=1)
            squared = partial[rows, winners] + x_squared
            errors[epoch] = float(np.mean(np.sqrt(np.maximum(squared, 0.0))))
            counts = np.bincount(winners, minlength=n_units).astype(float)
            index = (winners[:, None] * n_features + cell).ravel()
            sums = np.bincount(index, weights=flat_X, minlength=n_units * n_features)
            sums = sums.reshape(n_units, n_features)
            numerator = table.T @ sums
            denominator = table.T @ counts
            covered = denominator > 0
            updated = weights.copy()
            updated[covered] = numerator[covered] / denominator[covered, None]
            weights = updated
        return weights, errors

    def _restore_after_load(self) -> None:
        """Called by ``load_model`` once the fitted attributes are set."""
        self._grid_shape = self._check_params()

    # ------------------------------------------------------------------ inference
    def transform(self, X):
        """(n_samples, n_units) Euclidean distances ||x - w_i|| to every unit."""
        check_is_fitted(self)
        X = validate_data(self, X, dtype=np.float64, reset=False)
        return _pairwise_distances(X, self.weights_)

    def predict(self, X):
        """Winner (best-matching unit) index per sample, ``u = i * cols + j``."""
        return np.argmin(self.transform(X), axis=1)

    def transform_onehot(self, X):
        """(n_samples, n_units) one-hot code of the winner."""
        winners = self.predict(X)
        onehot = np.zeros((winners.shape[0], self.weights_.shape[0]))
        onehot[np.arange(winners.shape[0]), winners] = 1.0
        return onehot

    def quantization_error(self, X) -> float:
        """Mean distance of the samples to their winner."""
        return float(np.mean(np.min(self.transform(X), axis=1)))

    def adjacency(self) -> np.ndarray:
        """(n_units, n_units) bool: map neighbours (rectangular: 8 around, hexagonal: 6)."""
        check_is_fitted(self)
        return grid_adjacency(self.grid_positions_, self.topology)

    def topographic_error(self, X) -> float:
        """Fraction of samples whose first and second winners are not map neighbours."""
        distances = self.transform(X)
        if distances.shape[1] < 2:
            return 0.0
        best_two = np.argsort(distances, axis=1, kind="stable")[:, :2]
        adjacent = self.adjacency()[best_two[:, 0], best_two[:, 1]]
        return float(np.mean(~adjacent))

    def umatrix(self) -> np.ndarray:
        """grid-shaped mean distance from each unit's weights to its map neighbours' weights."""
        adjacent = self.adjacency()
        weight_distance = _pairwise_distances(self.weights_, self.weights_)
        counts = np.maximum(adjacent.sum(axis=1), 1)
        mean = np.where(adjacent, weight_distance, 0.0).sum(axis=1) / counts
        return mean.reshape(tuple(int(g) for g in self.grid))
