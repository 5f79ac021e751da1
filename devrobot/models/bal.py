"""Bidirectional Activation-based Learning (BAL; Farkaš & Rebrová 2013; seed 001 §4.4).

BAL is a three-layer network (input x, hidden h, output y) in which every connection carries
two weights: one used only when activity flows forward (x -> h -> y) and one used only when it
flows backward (y -> h -> x). All units are logistic sigmoids; each layer's bias is the weight
from an extra unit with constant activation 1.

Learning (SPEC 6.3, seed eq. 4.14). For one sample (x, y) the network is run

* forward from the input:  h^F = σ(W^IH x),   y^F = σ(W^HO h^F)      (x^F = x clamped)
* backward from the target: h^B = σ(M^OH y),  x^B = σ(M^HI h^B)      (y^B = y clamped)

all activations are remembered, and then every layer learns with the local rule

    forward weights:   w^F_ij += α   a^F_i (a^B_j − a^F_j)     (seed eq. 4.14)
    backward weights:  w^B_ij += α_B a^B_i (a^F_j − a^B_j)     (eq. 4.14 with F and B swapped)

where i is the pre-synaptic and j the post-synaptic unit. Updates are *online*: one update per
sample, samples visited in a fresh random order every epoch (as in the thesis). For speed the
online sequence is computed in blocks of samples with an exact identity (the weights after s
earlier updates are the block-start weights plus a sum of rank-1 terms, so each sample's net input
is the block-start net plus Gram-weighted earlier deltas): the result equals the plain
per-sample loop up to floating-point rounding (checked in the tests). The output layer W^HO and
the backward input layer M^HI never feed the hidden layer, so they are updated after the hidden
pass of each block, still sample by sample. BLAS is held to one thread during ``fit``: the
per-sample products are too small to gain from threads.

Enhancement (seed §5.6.2, SPEC 6.3). With ``enhancement=(sigma, high, low)`` every activation the
network *computes during training* (h^F, y^F, h^B, x^B — not the clamped x and y) is pushed away
from 0.5 before it is propagated further and used in the weight update: values >= high are raised
by sigma, values <= low lowered by sigma, and the result clipped to [0, 1]. The thesis applied it
"to both the forward and backward pass during training". The thesis calls it an enhancement of
the "weight changes", but its [0, 1] clipping only makes sense for activations, so that is the
reading implemented here. Prediction (``forward``,
``inverse_transform``, ``predict``) and the per-epoch history use plain activations.
"""

from __future__ import annotations

import numpy as np
from scipy.special import expit
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted, validate_data
from threadpoolctl import threadpool_limits

HISTORY_KEYS = (
    "train_mse_forward",
    "train_error_forward",
    "train_mse_backward",
    "train_error_backward",
)
VALIDATION_HISTORY_KEYS = tuple(key.replace("train_", "validation_") for key in HISTORY_KEYS)


def enhance(
    values: np.ndarray, sigma: float = 0.15, high: float = 0.65, low: float = 0.35
) -> np.ndarray:
    """Push activations towards 0 or 1 (seed §5.6.2): v >= high → v + σ, v <= low → v − σ.

    Values strictly between ``low`` and ``high`` are left alone; the result is clipped to [0, 1].
    Returns a new array.
    """
    values = np.asarray(values, dtype=float)
    shift = np.where(values >= high, sigma, 0.0) - np.where(values <= low, sigma, 0.0)
    return np.clip(values + shift, 0.0, 1.0)


def _sigmoid(net: np.ndarray) -> np.ndarray:
    # σ(net) = 1 / (1 + e^−net)
    return expit(net)


# Samples per block of the exact online computation below (a speed knob, not a model parameter).
_BLOCK = 32


def _online_hidden_block(X, Y, w_ih, m_oh, alpha_f, alpha_b, boost):
    """Online hidden-layer pass over a block of samples, in order; updates w_ih and m_oh in place.

    The hidden activations depend only on W^IH and M^OH, whose per-sample updates are
    x_s ⊗ δ_s and y_s ⊗ δ_s with δ_s = h^B_s − h^F_s. So after s earlier samples of the block
    W^IH_t = W^IH_0 + α Σ_{s<t} [x_s, 1] ⊗ δ_s and therefore
    [x_t, 1] W^IH_t = [x_t, 1] W^IH_0 + α Σ_{s<t} ([x_t, 1]·[x_s, 1]) δ_s  (Gram matrix),
    which gives exactly the per-sample online result with block matrix products.
    Returns h^F and h^B of every sample (as used in its own update), shape (B, hidden).
    """
    n, n_hid = len(X), w_ih.shape[1]
    # net at the block start, stacked per sample: [forward from x, backward from y]
    net_start = np.stack([X @ w_ih[:-1] + w_ih[-1], Y @ m_oh[:-1] + m_oh[-1]], axis=1)
    # coefficients of the earlier samples' δ_s in sample t's net (bias unit: +1 in the Gram)
    gram = np.stack([alpha_f * (X @ X.T + 1.0), -alpha_b * (Y @ Y.T + 1.0)], axis=1)
    deltas = np.zeros((n, n_hid))
    hidden = np.empty((n, 2, n_hid))
    for t in range(n):
        # h^F = σ(W^IH x + b),  h^B = σ(M^OH y + b)  with the weights after samples < t
        act = _sigmoid(net_start[t] + gram[t, :, :t] @ deltas[:t])
        if boost is not None:
            act = boost(act)
        hidden[t] = act
        deltas[t] = act[1] - act[0]  # a^B_j − a^F_j
    # eq. 4.14 summed over the block: W^IH_ij += α x_i (h^B_j − h^F_j)
    w_ih[:-1] += alpha_f * X.T @ deltas
    w_ih[-1] += alpha_f * deltas.sum(axis=0)
    # mirror rule: M^OH_kj += α_B y_k (h^F_j − h^B_j)
    m_oh[:-1] -= alpha_b * Y.T @ deltas
    m_oh[-1] -= alpha_b * deltas.sum(axis=0)
    return hidden[:, 0], hidden[:, 1]


def _online_outer_block(w_ho, m_hi, hidden_fwd, hidden_bwd, Y, X, alpha_f, alpha_b, boost):
    """Online updates of the two layers whose post-synaptic side is clamped in the other pass.

    Per sample t, in order (eq. 4.14 with a^B = the clamped target y, and its mirror with
    a^F = the clamped input x):
        y^F = σ([h^F_t, 1] W^HO_t),  W^HO_{t+1} = W^HO_t + α   [h^F_t, 1] ⊗ (y_t − y^F)
        x^B = σ([h^B_t, 1] M^HI_t),  M^HI_{t+1} = M^HI_t + α_B [h^B_t, 1] ⊗ (x_t − x^B)
    These layers never feed the hidden layer, so they can follow the block's hidden pass. Done
    exactly with the Gram-matrix identity of :func:`_online_hidden_block`; both layers share one
    product per sample: the error rows are interleaved (even rows: output errors, odd rows: input
    errors, each zero-padded to the other's columns). ``w_ho``, ``m_hi`` are updated in place.
    """
    n, n_out = len(Y), Y.shape[1]
    pre_fwd = np.hstack([hidden_fwd, np.ones((n, 1))])  # bias unit with activation 1
    pre_bwd = np.hstack([hidden_bwd, np.ones((n, 1))])
    net_start = np.hstack([pre_fwd @ w_ho, pre_bwd @ m_hi])
    clamped = np.hstack([Y, X])
    gram = np.empty((n, 2 * n))
    gram[:, 0::2] = alpha_f * (pre_fwd @ pre_fwd.T)
    gram[:, 1::2] = alpha_b * (pre_bwd @ pre_bwd.T)
    errors = np.zeros((2 * n, clamped.shape[1]))
    for t in range(n):
        act = _sigmoid(net_start[t] + gram[t, : 2 * t] @ errors[: 2 * t])
        if boost is not None:
            act = boost(act)
        error = clamped[t] - act  # a^B_j − a^F_j (forward) and a^F_j − a^B_j (backward)
        errors[2 * t, :n_out] = error[:n_out]
        errors[2 * t + 1, n_out:] = error[n_out:]
    # eq. 4.14 summed over the block: W^HO_jk += α h^F_j (y_k − y^F_k)
    w_ho += alpha_f * pre_fwd.T @ errors[0::2, :n_out]
    # mirror rule: M^HI_ji += α_B h^B_j (x_i − x^B_i)
    m_hi += alpha_b * pre_bwd.T @ errors[1::2, n_out:]


def _exact_match_error(activations: np.ndarray, targets: np.ndarray, threshold: float) -> float:
    """Share of samples whose thresholded activation vector differs from the target anywhere."""
    predicted = activations > threshold
    return float(np.mean(np.any(predicted != (targets > 0.5), axis=1)))


class BAL(BaseEstimator):
    """Bidirectional Activation-based Learning associator (Farkaš & Rebrová 2013).

    Parameters
    ----------
    hidden : int
        Hidden units (thesis: 300–350 for the touch associators).
    learning_rate : float
        α for the forward weights (W^IH, W^HO).
    learning_rate_backward : float or None
        α_B for the backward weights (M^OH, M^HI); ``None`` means ``learning_rate``.
    epochs : int
        Maximum passes over the training set (thesis: 800).
    weight_scale : float
        Standard deviation of the zero-mean Gaussian all initial weights and biases are drawn
        from. The thesis does not state it; small values (0.1 by default) start every unit near
        σ(0) = 0.5 and only break the symmetry between units.
    threshold : float
        Prediction rule: an output unit whose activation is above it is 1, else 0 (thesis: 0.4,
        because the sparse one-hot targets were often predicted in 0.4–0.5). Also used to
        binarize the backward reconstruction in the history's backward error.
    enhancement : tuple (sigma, high, low) or None
        Activation enhancement applied during training (see module docstring and
        :func:`enhance`). Thesis: ``(0.15, 0.65, 0.35)``.
    early_stopping : bool
        Thesis rule: after each epoch, once at least half of ``epochs`` have run and the forward
        exact-match accuracy on the validation set is >= ``early_stopping_target``, stop.
        Requires ``fit(..., validation=(X_val, Y_val))``.
    early_stopping_target : float
        Validation accuracy that stops training (thesis: 0.8).
    random_state : int or None
        Seed of the Generator built in ``fit`` (initial weights and per-epoch sample order).

    Attributes
    ----------
    weights_input_hidden_ : ndarray (n_features_in_ + 1, hidden)     forward W^IH, last row bias
    weights_hidden_output_ : ndarray (hidden + 1, n_outputs_)        forward W^HO, last row bias
    weights_output_hidden_ : ndarray (n_outputs_ + 1, hidden)        backward M^OH, last row bias
    weights_hidden_input_ : ndarray (hidden + 1, n_features_in_)     backward M^HI, last row bias
    history_ : dict of lists, one entry per epoch run: MSE (seed eq. 5.1, mean over units and
        samples) and exact-match classification error, forward (y^F vs Y) and backward
        (x^B vs X), on the training set and, if given, on the validation set.
    n_epochs_ : int, epochs actually run.
    stopped_early_ : bool
    """

    def __init__(
        self,
        hidden: int = 300,
        learning_rate: float = 0.2,
        learning_rate_backward: float | None = None,
        epochs: int = 800,
        weight_scale: float = 0.1,
        threshold: float = 0.4,
        enhancement: tuple[float, float, float] | None = None,
        early_stopping: bool = False,
        early_stopping_target: float = 0.8,
        random_state: int | None = None,
    ):
        self.hidden = hidden
        self.learning_rate = learning_rate
        self.learning_rate_backward = learning_rate_backward
        self.epochs = epochs
        self.weight_scale = weight_scale
        self.threshold = threshold
        self.enhancement = enhancement
        self.early_stopping = early_stopping
        self.early_stopping_target = early_stopping_target
        self.random_state = random_state

    # ------------------------------------------------------------------ fitting
    def _check_params(self) -> None:
        if int(self.hidden) < 1:
            raise ValueError(f"hidden must be >= 1, got {self.hidden}")
        if int(self.epochs) < 1:
            raise ValueError(f"epochs must be >= 1, got {self.epochs}")
        if self.weight_scale < 0:
            raise ValueError(f"weight_scale must be >= 0, got {self.weight_scale}")
        if self.enhancement is not None:
            if len(self.enhancement) != 3:
                raise ValueError("enhancement must be None or (sigma, high, low)")
            _, high, low = self.enhancement
            if not low < high:
                raise ValueError(f"enhancement needs low < high, got low={low}, high={high}")

    def fit(self, X, Y, validation: tuple | None = None) -> BAL:
        """Train on inputs X (n_samples, n_features) and binary targets Y (n_samples, n_outputs).

        ``validation=(X_val, Y_val)`` adds validation curves to ``history_`` and is required by
        ``early_stopping``.
        """
        self._check_params()
        X, Y = validate_data(self, X, Y, multi_output=True, dtype=np.float64)
        Y = np.asarray(Y, dtype=np.float64)
        if Y.ndim == 1:
            Y = Y[:, None]
        if not np.all((Y == 0) | (Y == 1)):
            raise ValueError("BAL targets Y must be binary (0/1)")
        if validation is not None:
            X_val, Y_val = validation
            X_val = validate_data(self, X_val, reset=False, dtype=np.float64)
            Y_val = np.asarray(Y_val, dtype=np.float64).reshape(len(X_val), -1)
            if Y_val.shape[1] != Y.shape[1]:
                raise ValueError("validation targets have the wrong number of outputs")
            validation = (X_val, Y_val)
        elif self.early_stopping:
            raise ValueError("early_stopping needs fit(..., validation=(X_val, Y_val))")

        rng = np.random.default_rng(self.random_state)
        n_in, n_out, n_hid = X.shape[1], Y.shape[1], int(self.hidden)
        self.n_outputs_ = n_out
        scale = float(self.weight_scale)
        w_ih = rng.normal(0.0, scale, (n_in + 1, n_hid))
        w_ho = rng.normal(0.0, scale, (n_hid + 1, n_out))
        m_oh = rng.normal(0.0, scale, (n_out + 1, n_hid))
        m_hi = rng.normal(0.0, scale, (n_hid + 1, n_in))

        alpha_f = float(self.learning_rate)
        alpha_b = float(
            self.learning_rate
            if self.learning_rate_backward is None
            else self.learning_rate_backward
        )
        alphas = (alpha_f, alpha_b)
        if self.enhancement is None:
            boost = None
        else:
            sigma, high, low = (float(v) for v in self.enhancement)

            def boost(values):
                return enhance(values, sigma, high, low)

        self.history_ = {key: [] for key in HISTORY_KEYS}
        if validation is not None:
            self.history_.update({key: [] for key in VALIDATION_HISTORY_KEYS})
        self.stopped_early_ = False
        self.n_epochs_ = 0
        block = max(1, int(_BLOCK))
        # the per-sample products are tiny: BLAS threads only add overhead
        with threadpool_limits(limits=1, user_api="blas"):
            self._train(X, Y, validation, rng, block, (w_ih, w_ho, m_oh, m_hi), alphas, boost)
        return self

    def _train(self, X, Y, validation, rng, block, weights, alphas, boost) -> None:
        w_ih, w_ho, m_oh, m_hi = weights
        alpha_f, alpha_b = alphas
        if validation is not None:
            X_val, Y_val = validation
        for epoch in range(int(self.epochs)):
            order = rng.permutation(len(X))
            for start in range(0, len(order), block):
                rows = order[start : start + block]
                hidden_fwd, hidden_bwd = _online_hidden_block(
                    X[rows], Y[rows], w_ih, m_oh, alpha_f, alpha_b, boost
                )
                _online_outer_block(
                    w_ho, m_hi, hidden_fwd, hidden_bwd, Y[rows], X[rows], alpha_f, alpha_b, boost
                )

            self.weights_input_hidden_, self.weights_hidden_output_ = w_ih, w_ho
            self.weights_output_hidden_, self.weights_hidden_input_ = m_oh, m_hi
            self.n_epochs_ = epoch + 1
            self._record("train", X, Y)
            if validation is not None:
                self._record("validation", X_val, Y_val)
                # thesis rule (seed §5.6.3): stop once validation accuracy >= target after at
                # least half of the epochs
                if (
                    self.early_stopping
                    and self.n_epochs_ >= self.epochs / 2
                    and 1.0 - self.history_["validation_error_forward"][-1]
                    >= self.early_stopping_target
                ):
                    self.stopped_early_ = True
                    break

    def _record(self, split: str, X: np.ndarray, Y: np.ndarray) -> None:
        y_fwd = self._forward(X)
        x_bwd = self._backward(Y)
        history = self.history_
        history[f"{split}_mse_forward"].append(float(np.mean((Y - y_fwd) ** 2)))
        history[f"{split}_error_forward"].append(_exact_match_error(y_fwd, Y, self.threshold))
        history[f"{split}_mse_backward"].append(float(np.mean((X - x_bwd) ** 2)))
        history[f"{split}_error_backward"].append(_exact_match_error(x_bwd, X, self.threshold))

    # --------------------------------------------------------------- inference
    def _forward(self, X: np.ndarray) -> np.ndarray:
        w_ih, w_ho = self.weights_input_hidden_, self.weights_hidden_output_
        hidden = _sigmoid(X @ w_ih[:-1] + w_ih[-1])  # h^F = σ(W^IH x + b)
        return _sigmoid(hidden @ w_ho[:-1] + w_ho[-1])  # y^F = σ(W^HO h^F + b)

    def _backward(self, Y: np.ndarray) -> np.ndarray:
        m_oh, m_hi = self.weights_output_hidden_, self.weights_hidden_input_
        hidden = _sigmoid(Y @ m_oh[:-1] + m_oh[-1])  # h^B = σ(M^OH y + b)
        return _sigmoid(hidden @ m_hi[:-1] + m_hi[-1])  # x^B = σ(M^HI h^B + b)

    def forward(self, X) -> np.ndarray:
        """Forward output activations y^F in [0, 1], shape (n_samples, n_outputs_)."""
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, dtype=np.float64)
        return self._forward(X)

    def predict_proba(self, X) -> np.ndarray:
        """Same as :meth:`forward`: per-unit activations (not a normalized distribution)."""
        return self.forward(X)

    def predict(self, X) -> np.ndarray:
        """Binary forward prediction: 1 where y^F > ``threshold``, shape (n_samples, n_outputs_)."""
        return (self.forward(X) > self.threshold).astype(int)

    def inverse_transform(self, Y) -> np.ndarray:
        """Backward prediction x^B of the inputs from targets Y (activations in [0, 1])."""
        check_is_fitted(self)
        Y = np.asarray(Y, dtype=np.float64)
        if Y.ndim == 1:
            Y = Y[None, :] if Y.shape[0] == self.n_outputs_ else Y[:, None]
        if Y.shape[1] != self.n_outputs_:
            raise ValueError(f"Y has {Y.shape[1]} outputs, BAL was fitted with {self.n_outputs_}")
        return self._backward(Y)

    def score(self, X, Y) -> float:
        """Exact-match accuracy: share of samples whose whole predicted vector equals Y."""
        Y = np.asarray(Y).reshape(len(X), -1)
        return float(np.mean(np.all(self.predict(X) == (Y > 0.5), axis=1)))
