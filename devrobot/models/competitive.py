"""Competitive network with lateral Mexican-hat feedback (seed 002 §4.2.1, eq. 4.5).

Two layers: the p inputs and N neurons on a line (index i). For an input x the neurons relax
for `relax_steps` steps of eq. 4.5,

    y_i(n+1) = ψ( Σ_j w_ij x_j + β Σ_{k=-K..K} c_k y_{i+k}(n) ),   ψ(f) = max(f, 0)

with y(0) = ψ(Σ_j w_ij x_j), a lateral kernel c_k of Mexican-hat shape (excitatory for small
|k|, inhibitory in the penumbra; the Ricker wavelet c_k = (1 - k²/s²) exp(-k²/(2 s²)), its
width s shrinking over training from `width_start` to `width_end`) and `radius` K.

Inputs are scaled to [0, 1] per feature with the training data's range and put on the unit
sphere with one extra component (x̂ = [x, sqrt(p - |x|²)] / sqrt(p)); the weight rows are unit
vectors too, so the feedforward term w_i · x̂ = 1 - |x̂ - w_i|² / 2 is largest for the nearest
neuron, which is why the neurons can be drawn as points of the input map (Figs. 4-8..4-10).
The feedforward term enters relative to the best one and scaled by `gain`,
1 - gain (max_i Σ_j w_ij x_j - Σ_j w_ij x_j): a uniform shift of all neurons' inputs (a global
inhibition) and a scale of the weights, so that the best neuron's drive is 1 and one at
distance d on the sphere gets 1 - gain d² / 2.

Learning, online, every sample once per epoch in a seeded random order: after relaxation the
active neurons move towards the input in proportion to their activity, then are renormalized,

    w_i <- normalize(w_i + η(e) y_i (x̂ - w_i)),   η(e) linear from `learning_rate` to
    `learning_rate_end`,

gated by the excitatory lobe of the kernel around the winner i* (the neuron most active after
relaxation): y_i <- y_i c⁺_{i-i*} / c_0, so that early on the winner drags its excited
neighbours along, less than itself (which also parts neurons that lie on top of each other),
and at the end (narrow kernel: c_{±1} < 0) only the winner learns. Weights start at random
training inputs (`init="samples"`) or uniform over the scaled input box (`init="uniform"`).
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted

__all__ = ["CompetitiveNet", "mexican_hat"]


def mexican_hat(radius: int, width: float) -> np.ndarray:
    """(2 K + 1,) lateral weights c_k, k = -K..K, of the Ricker wavelet of width `width`."""
    k = np.arange(-radius, radius + 1, dtype=float)
    return (1.0 - k**2 / width**2) * np.exp(-(k**2) / (2.0 * width**2))


class CompetitiveNet(BaseEstimator):
    """N-neuron competitive network with Mexican-hat lateral feedback (eq. 4.5).

    `fit(X)` (n, p) learns unsupervised; `predict(X)` gives the winning neuron per row;
    `prototypes_` (N, p) are the neurons in input units; `history_` the prototypes after selected
    epochs (for Fig. 4-8).
    """

    def __init__(
        self,
        n_neurons: int = 6,
        epochs: int = 500,
        learning_rate: float = 0.3,
        learning_rate_end: float = 0.01,
        beta: float = 0.5,
        radius: int = 3,
        width_start: float = 3.0,
        width_end: float = 0.5,
        relax_steps: int = 5,
        gain: float = 20.0,
        init: str = "samples",
        history_epochs: tuple[int, ...] = (0, 5, 20, 100, 500),
        random_state: int | None = 0,
    ) -> None:
        self.n_neurons = n_neurons
        self.epochs = epochs
        self.learning_rate = learning_rate
        self.learning_rate_end = learning_rate_end
        self.beta = beta
        self.radius = radius
        self.width_start = width_start
        self.width_end = width_end
        self.relax_steps = relax_steps
        self.gain = gain
        self.init = init
        self.history_epochs = history_epochs
        self.random_state = random_state

    # --- the network -------------------------------------------------------------------------
    def _sphere(self, X: np.ndarray) -> np.ndarray:
        scaled = (np.asarray(X, dtype=float) - self.low_) / self.span_
        p = scaled.shape[1]
        extra = np.sqrt(np.maximum(p - np.sum(scaled**2, axis=1), 0.0))
        return np.column_stack([scaled, extra]) / np.sqrt(p)

    def relax(self, x_hat: np.ndarray, lateral: np.ndarray, weights=None) -> np.ndarray:
        """(N,) activities after `relax_steps` steps of eq. 4.5 for one input on the sphere."""
        w = self.weights_ if weights is None else weights
        drive = w @ x_hat  # Σ_j w_ij x_j
        drive = 1.0 - self.gain * (drive.max() - drive)  # shift and scale: the best drive is 1
        y = np.maximum(drive, 0.0)
        radius = (len(lateral) - 1) // 2
        for _ in range(self.relax_steps):
            padded = np.concatenate([np.zeros(radius), y, np.zeros(radius)])
            feedback = np.correlate(padded, lateral, mode="valid")  # Σ_k c_k y_{i+k}(n)
            y = np.maximum(drive + self.beta * feedback, 0.0)  # eq. 4.5, ψ(f) = max(f, 0)
        return y

    def _bubble(self, winner: int, lateral: np.ndarray) -> np.ndarray:
        """(N,) excitatory lobe of the lateral kernel centred on the winner: c_{i-i*}⁺ / c_0."""
        radius = (len(lateral) - 1) // 2
        offsets = np.arange(self.n_neurons) - winner
        out = np.zeros(self.n_neurons)
        inside = np.abs(offsets) <= radius
        out[inside] = np.maximum(lateral[offsets[inside] + radius], 0.0) / lateral[radius]
        return out

    def fit(self, X, y=None):
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or len(X) < 2:
            raise ValueError(f"X must be (n >= 2, p), got shape {X.shape}")
        if not np.all(np.isfinite(X)):
            raise ValueError("X holds NaN or infinite values")
        rng = np.random.default_rng(self.random_state)
        self.low_ = X.min(axis=0)
        span = X.max(axis=0) - self.low_
        self.span_ = np.where(span > 0, span, 1.0)
        p = X.shape[1]
        if self.init == "samples":  # random distinct training inputs
            start = X[rng.choice(len(X), size=self.n_neurons, replace=len(X) < self.n_neurons)]
        else:  # uniform over the scaled input box
            start = rng.uniform(0.0, 1.0, (self.n_neurons, p)) * self.span_ + self.low_
        w = self._sphere(start)
        data = self._sphere(X)
        history: dict[str, list] = {}
        if 0 in self.history_epochs:
            history["0"] = self._to_input(w).tolist()
        for epoch in range(1, self.epochs + 1):
            frac = (epoch - 1) / max(1, self.epochs - 1)
            eta = self.learning_rate + (self.learning_rate_end - self.learning_rate) * frac
            width = self.width_start + (self.width_end - self.width_start) * frac
            lateral = mexican_hat(self.radius, width)
            for k in rng.permutation(len(data)):
                x = data[k]
                act = self.relax(x, lateral, w)
                gate = self._bubble(int(np.argmax(act)), lateral) * act / act.max()
                w = w + eta * gate[:, None] * (x - w)  # the bubble around the winner learns
                w /= np.linalg.norm(w, axis=1, keepdims=True)
            if epoch in self.history_epochs:
                history[str(epoch)] = self._to_input(w).tolist()
        self.weights_ = w
        self.prototypes_ = self._to_input(w)
        self.history_ = history
        return self

    def _to_input(self, w: np.ndarray) -> np.ndarray:
        """Neurons in input units: the sphere point's first p components, unscaled."""
        p = w.shape[1] - 1
        return w[:, :p] * np.sqrt(p) * self.span_ + self.low_

    def predict(self, X) -> np.ndarray:
        """Winning neuron (largest activity after relaxation with the final kernel) per row."""
        check_is_fitted(self, "weights_")
        lateral = mexican_hat(self.radius, self.width_end)
        return np.array(
            [int(np.argmax(self.relax(x, lateral))) for x in self._sphere(X)], dtype=np.int64
        )

    # --- neurons as classes -------------------------------------------------------------------
    def assign_classes(self, X, labels) -> np.ndarray:
        """(N,) class of each neuron: the most frequent label among the training rows it wins
        (-1 for a neuron that wins none); stored as `neuron_class_`."""
        winners = self.predict(X)
        labels = np.asarray(labels)
        out = np.full(self.n_neurons, -1, dtype=np.int64)
        for neuron in range(self.n_neurons):
            won = labels[winners == neuron]
            if len(won):
                values, counts = np.unique(won, return_counts=True)
                out[neuron] = int(values[np.argmax(counts)])
        self.neuron_class_ = out
        return out

    def predict_class(self, X) -> np.ndarray:
        check_is_fitted(self, "neuron_class_")
        return self.neuron_class_[self.predict(X)]
