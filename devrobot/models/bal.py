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
sample, samples visited in a fresh random order every epoch (as in the thesis).

Speed (the result is the plain per-sample loop up to floating-point rounding; checked in the
tests; over many epochs the online dynamics amplify rounding differences, so two exact
implementations drift apart, while one fit is deterministic for a fixed ``random_state``).
The output layer W^HO and the backward input layer M^HI never feed the hidden layer, so
each block of samples (in the epoch's order) runs the hidden layers first and then the two outer
layers, still sample by sample. When numba is importable one compiled kernel runs the epoch:

* hidden layers, per sample: the net input W^IH x + b is the bias row plus the rows of the
  non-zero inputs (4 rows for four concatenated one-hot SOM winners) and the update touches only
  those rows, so the cost follows the active units, not the 344 inputs; likewise M^OH y + b.
* outer layers, per block of samples: the nets of the block come from the block-start weights in
  one matrix product, and each sample adds the earlier samples' updates through the Gram matrix
  of the block's hidden activations (W_t = W_0 + α Σ_{s<t} h_s ⊗ e_s, so
  h_t W_t = h_t W_0 + α Σ_{s<t} (h_t·h_s) e_s). The errors e are sparse: with enhancement an
  activation is clipped to exactly 0 (or 1), so a unit whose net is safely beyond that point
  (σ(net) <= min(low, sigma) for a 0 target) has an exactly zero error, without computing σ.
  Only the non-zero errors enter the corrections and the weight updates.
* once a layer is mostly saturated that way (typically after the first epoch), its block
  product runs in float32 as a screen with a rigorous error bound; the few units the screen
  cannot settle get their net exactly in float64 from the current weights (see
  :func:`_outer_screened_kernel`), so the screen changes nothing but the cost.
* σ is evaluated in the kernel by a vectorizable exp (range reduction and a degree-13 Taylor
  polynomial, within a few ulp of scipy's expit).

The per-epoch history uses batched products on the distinct rows of X and of Y (a one-hot Y has
at most n_outputs + 1 of them), with X gathered row by row when sparse, and runs in a worker
thread on a copy of the weights while the next epoch trains (see ``BAL._train``). BLAS is held
to one thread during ``fit``: the block products are too small to gain from threads. Without
numba the same online sequence runs in numpy, blocked with the Gram identity for the hidden
layers too (about ten times slower; same results up to rounding), and the history follows each
epoch.

Enhancement (seed §5.6.2, SPEC 6.3). With ``enhancement=(sigma, high, low)`` every activation the
network *computes during training* (h^F, y^F, h^B, x^B — not the clamped x and y) is pushed away
from 0.5 before it is propagated further and used in the weight update: values >= high are raised
by sigma, values <= low lowered by sigma, and the result clipped to [0, 1]. The thesis applied it
"to both the forward and backward pass during training". The thesis calls it an enhancement of
the "weight changes", but its [0, 1] clipping only makes sense for activations, so that is the
reading implemented here. Prediction (``forward``, ``hidden_forward``, ``hidden_backward``,
``inverse_transform``, ``predict``) and the per-epoch history use plain activations.
"""

from __future__ import annotations

import math
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np
from scipy import sparse
from scipy.special import expit
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted, validate_data
from threadpoolctl import threadpool_limits

from devrobot.progress import Progress, current

try:  # optional accelerator; without it the numpy blocks below compute the same online rule
    from numba import njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised only without numba
    HAVE_NUMBA = False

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


def _skip_thresholds(enhancement) -> tuple[float, float]:
    """Nets beyond which the enhanced activation is exactly 0 (net <= tau0) or 1 (net >= tau1).

    enhance(v) is 0 when v <= low and v − sigma <= 0, i.e. v <= min(low, sigma), and 1 when
    v >= high and v + sigma >= 1, i.e. v >= max(high, 1 − sigma). The nets are moved inwards by
    a margin far above the rounding of σ, so a skipped unit is one the plain loop clips too.
    Without enhancement nothing is skipped (−inf, +inf).
    """
    if enhancement is None:
        return -math.inf, math.inf
    sigma, high, low = (float(v) for v in enhancement)
    zero_up_to = min(low, sigma)
    one_from = max(high, 1.0 - sigma)
    if zero_up_to <= 0.0:
        tau0 = -math.inf
    elif zero_up_to >= 1.0:
        tau0 = math.inf
    else:
        logit = math.log(zero_up_to / (1.0 - zero_up_to))
        tau0 = logit - 1e-9 * max(1.0, abs(logit))
    if one_from >= 1.0:
        tau1 = math.inf
    elif one_from <= 0.0:
        tau1 = -math.inf
    else:
        logit = math.log(one_from / (1.0 - one_from))
        tau1 = logit + 1e-9 * max(1.0, abs(logit))
    return tau0, tau1


def _csr(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Row pointers, column indices and values of the non-zero entries of A (row-major)."""
    mask = A != 0
    ptr = np.zeros(len(A) + 1, dtype=np.int64)
    np.cumsum(mask.sum(axis=1), out=ptr[1:])
    rows, cols = np.nonzero(mask)
    return ptr, cols.astype(np.int64), np.ascontiguousarray(A[rows, cols], dtype=np.float64)


# ---------------------------------------------------------------------- numpy online blocks
# Samples per block of the numpy online computation below (a speed knob, not a model parameter).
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


# ---------------------------------------------------------------------- numba kernel
# Samples per block of the kernel's outer layers (a speed knob, not a model parameter).
_KERNEL_BLOCK = 96

# e^z = 2^k e^r with k = round(z / ln 2), r = z − k ln 2 (ln 2 split in two so k·hi is exact)
_LOG2E = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_ROUND = 6755399441055744.0  # 1.5 * 2**52: x + _ROUND − _ROUND rounds x to an integer
_F32_EPS = 2.0**-24  # unit roundoff of float32
_TINY = 2.0**-100  # allowance for float32 underflow in the screen's bound
# outer kernel choice: -1 by the share of nets the screen leaves (see _epoch_kernel), 0 always
# the float64 Gram kernel, 1 always the float32-screened one (with enhancement only)
_SCREEN = -1

if HAVE_NUMBA:

    @njit(cache=True, nogil=True, fastmath={"contract"})
    def _sigmoid_kernel(values, bits):  # pragma: no cover - compiled
        """σ(v) = 1 / (1 + e^−v) in place on a contiguous 1-D array; ``bits`` is int64 scratch.

        A branch-free exp (the loop vectorizes): |r| <= ln2 / 2 and the Taylor polynomial of
        degree 13 leaves a truncation error below 1e-17; 2^k is built from its exponent bits.
        """
        n = values.shape[0]
        for j in range(n):
            z = -values[j]
            z = -708.0 if z < -708.0 else z
            z = 708.0 if z > 708.0 else z
            k = (z * _LOG2E + _ROUND) - _ROUND
            r = (z - k * _LN2_HI) - k * _LN2_LO
            p = 1.6059043836821613e-10  # 1 / 13!
            p = p * r + 2.08767569878681e-09
            p = p * r + 2.505210838544172e-08
            p = p * r + 2.755731922398589e-07
            p = p * r + 2.7557319223985893e-06
            p = p * r + 2.48015873015873e-05
            p = p * r + 0.0001984126984126984
            p = p * r + 0.001388888888888889
            p = p * r + 0.008333333333333333
            p = p * r + 0.041666666666666664
            p = p * r + 0.16666666666666666
            p = p * r + 0.5
            p = p * r + 1.0
            p = p * r + 1.0
            values[j] = p
            bits[j] = (np.int64(k) + 1023) << 52
        scale = bits[:n].view(np.float64)
        for j in range(n):
            values[j] = 1.0 / (1.0 + values[j] * scale[j])

    @njit(cache=True, nogil=True)
    def _enhance_kernel(values, sigma, high, low):  # pragma: no cover - compiled
        """:func:`enhance` in place (same operations: v ± sigma, then clipped to [0, 1])."""
        for j in range(values.shape[0]):
            v = values[j]
            if v >= high:
                v = v + sigma
            elif v <= low:
                v = v - sigma
            if v < 0.0:
                v = 0.0
            elif v > 1.0:
                v = 1.0
            values[j] = v

    @njit(cache=True, nogil=True)
    def _hidden_kernel(
        rows, x_ptr, x_idx, x_val, y_ptr, y_idx, y_val, w_ih, m_oh, alpha_f, alpha_b,
        boost, sigma, high, low, pre_fwd, pre_bwd, delta, bits,
    ):  # pragma: no cover - compiled  # fmt: skip
        """Online hidden layers for the samples ``rows`` in order; W^IH, M^OH in place.

        h^F = σ(b + Σ_i x_i W^IH_i) over the non-zero x_i, h^B likewise from y; then
        W^IH_i += α x_i (h^B − h^F) on those rows and the bias, M^OH_k −= α_B y_k (h^B − h^F).
        The activations go to ``pre_fwd[t, :hidden]`` and ``pre_bwd[t, :hidden]``.
        """
        n_hid = w_ih.shape[1]
        bias_f = w_ih.shape[0] - 1
        bias_b = m_oh.shape[0] - 1
        for t in range(rows.shape[0]):
            s = rows[t]
            h_f = pre_fwd[t, :n_hid]
            h_b = pre_bwd[t, :n_hid]
            for j in range(n_hid):
                h_f[j] = w_ih[bias_f, j]
                h_b[j] = m_oh[bias_b, j]
            for q in range(x_ptr[s], x_ptr[s + 1]):
                i = x_idx[q]
                v = x_val[q]
                for j in range(n_hid):
                    h_f[j] += v * w_ih[i, j]
            for q in range(y_ptr[s], y_ptr[s + 1]):
                k = y_idx[q]
                v = y_val[q]
                for j in range(n_hid):
                    h_b[j] += v * m_oh[k, j]
            _sigmoid_kernel(h_f, bits)
            _sigmoid_kernel(h_b, bits)
            if boost:
                _enhance_kernel(h_f, sigma, high, low)
                _enhance_kernel(h_b, sigma, high, low)
            for j in range(n_hid):
                delta[j] = h_b[j] - h_f[j]  # a^B_j − a^F_j
            # eq. 4.14: W^IH_ij += α x_i (h^B_j − h^F_j), bias unit x = 1
            for q in range(x_ptr[s], x_ptr[s + 1]):
                i = x_idx[q]
                coef = alpha_f * x_val[q]
                for j in range(n_hid):
                    w_ih[i, j] += coef * delta[j]
            for j in range(n_hid):
                w_ih[bias_f, j] += alpha_f * delta[j]
            # mirror rule: M^OH_kj += α_B y_k (h^F_j − h^B_j)
            for q in range(y_ptr[s], y_ptr[s + 1]):
                k = y_idx[q]
                coef = alpha_b * y_val[q]
                for j in range(n_hid):
                    m_oh[k, j] -= coef * delta[j]
            for j in range(n_hid):
                m_oh[bias_b, j] -= alpha_b * delta[j]

    @njit(cache=True, nogil=True, fastmath={"contract", "reassoc"})
    def _dot(a, b):  # pragma: no cover - compiled
        """a · b for 1-D arrays (vectorized: the summation order is the compiler's)."""
        total = 0.0
        for j in range(a.shape[0]):
            total += a[j] * b[j]
        return total

    @njit(cache=True, nogil=True, fastmath={"contract", "reassoc"})
    def _to_float32(wt, wt32, slack, kappa):  # pragma: no cover - compiled
        """wt32 = float32(wt) and the screen's slack kappa ||wt_c||_1 per row c.

        Plus 2^-100 (||wt_c||_1 + 1) for float32 underflow (at most 2^-126 per term); inf (no
        screening) for weights near the float32 range.
        """
        for c in range(wt.shape[0]):
            total = 0.0
            for j in range(wt.shape[1]):
                w = wt[c, j]
                wt32[c, j] = w
                total += abs(w)
            slack[c] = (kappa + _TINY) * total + _TINY if total < 1e30 else np.inf

    @njit(cache=True, nogil=True)
    def _outer_gram_kernel(
        pre, rows, targets, wt, alpha, boost, sigma, high, low, tau0, tau1,
        err_ptr, err_col, err_val, need, buf, bits,
    ):  # pragma: no cover - compiled  # fmt: skip
        """Online updates of a layer whose post-synaptic side is clamped, over one block.

        ``pre`` (block, hidden + 1): the block's hidden activations with the bias unit, in
        sample order; ``wt`` (units, hidden + 1): the layer's weights *transposed*, in place;
        ``targets[rows[t]]``: sample t's clamped activations. Per sample t, in order:
        a = σ(pre_t · w) (enhanced if ``boost``), e = target − a, w += α pre_t ⊗ e, computed as
        block-start nets plus Gram-weighted earlier errors; only non-zero errors are kept (a
        unit with net <= tau0 and target 0, or net >= tau1 and target 1, has e = 0 exactly).
        Returns how many activations had to be computed.
        """
        n, n_units = pre.shape[0], wt.shape[0]
        net = np.dot(pre, wt.T)
        gram = np.dot(pre, pre.T)
        nnz = 0
        computed = 0
        err_ptr[0] = 0
        for t in range(n):
            row = net[t]
            for s in range(t):  # updates of the earlier samples of the block
                g = alpha * gram[t, s]
                for q in range(err_ptr[s], err_ptr[s + 1]):
                    row[err_col[q]] += g * err_val[q]
            target = targets[rows[t]]
            m = 0
            for c in range(n_units):
                v = row[c]
                y = target[c]
                if (v <= tau0 and y == 0.0) or (v >= tau1 and y == 1.0):
                    continue  # enhanced activation == target exactly
                need[m] = c
                buf[m] = v
                m += 1
            computed += m
            act = buf[:m]
            _sigmoid_kernel(act, bits)
            if boost:
                _enhance_kernel(act, sigma, high, low)
            for i in range(m):
                c = need[i]
                e = target[c] - act[i]  # a^B_j − a^F_j (forward), a^F_j − a^B_j (backward)
                if e != 0.0:
                    err_col[nnz] = c
                    err_val[nnz] = e
                    nnz += 1
            err_ptr[t + 1] = nnz
        # eq. 4.14 summed over the block: w_jc += α pre_j e_c
        if 4 * nnz > n * n_units:
            errors = np.zeros((n, n_units))
            for s in range(n):
                for q in range(err_ptr[s], err_ptr[s + 1]):
                    errors[s, err_col[q]] = err_val[q]
            wt += alpha * np.dot(errors.T, pre)
        else:
            for s in range(n):
                for q in range(err_ptr[s], err_ptr[s + 1]):
                    coef = alpha * err_val[q]
                    w = wt[err_col[q]]
                    p = pre[s]
                    for j in range(p.shape[0]):
                        w[j] += coef * p[j]
        return computed

    @njit(cache=True, nogil=True)
    def _outer_screened_kernel(
        pre, rows, targets, wt, alpha, boost, sigma, high, low, tau0, tau1,
        err_ptr, err_col, err_val, need, buf, bits, wt32, slack, corr, spread,
    ):  # pragma: no cover - compiled  # fmt: skip
        """:func:`_outer_gram_kernel` for mostly-saturated layers: the same updates, in order.

        The block's nets are first bounded in float32 (half the cost of the float64 product):
        with p in [0, 1], |net32 − net| <= kappa ||w_c||_1 for the block-start weights and the
        Gram entries (>= 0) are within a relative kappa, kappa = 2 (hidden + 5) 2^-24, which
        covers the float32 rounding of the operands and of any summation order. A unit whose
        bounded net is beyond tau0 (target 0) or tau1 (target 1) has e = 0 exactly, as in the
        float64 kernel; every other net is computed exactly in float64 from the current weights
        (updated right after each sample). Returns how many nets were computed exactly.
        """
        n, n_units = pre.shape[0], wt.shape[0]
        kappa = 2.0 * (pre.shape[1] + 4) * _F32_EPS
        pre32 = pre.astype(np.float32)
        _to_float32(wt, wt32, slack, kappa)
        net32 = np.dot(pre32, wt32.T)
        gram32 = np.dot(pre32, pre32.T)
        nnz = 0
        computed = 0
        err_ptr[0] = 0
        for t in range(n):
            corr[:n_units] = 0.0
            spread[:n_units] = 0.0
            for s in range(t):  # earlier updates: Σ_s α G_ts e_s and Σ_s α G_ts |e_s|
                g = alpha * np.float64(gram32[t, s])
                for q in range(err_ptr[s], err_ptr[s + 1]):
                    c = err_col[q]
                    e = err_val[q]
                    corr[c] += g * e
                    spread[c] += g * abs(e)
            target = targets[rows[t]]
            p = pre[t]
            m = 0
            for c in range(n_units):
                y = target[c]
                v = np.float64(net32[t, c]) + corr[c]
                bound = slack[c] + kappa * spread[c]
                if (y == 0.0 and v + bound <= tau0) or (y == 1.0 and v - bound >= tau1):
                    continue  # enhanced activation == target exactly
                need[m] = c
                buf[m] = _dot(p, wt[c])
                m += 1
            computed += m
            act = buf[:m]
            _sigmoid_kernel(act, bits)
            if boost:
                _enhance_kernel(act, sigma, high, low)
            for i in range(m):
                c = need[i]
                e = target[c] - act[i]
                if e != 0.0:
                    err_col[nnz] = c
                    err_val[nnz] = e
                    nnz += 1
                    coef = alpha * e  # eq. 4.14: w_jc += α pre_j e_c, right away
                    w = wt[c]
                    for j in range(p.shape[0]):
                        w[j] += coef * p[j]
            err_ptr[t + 1] = nnz
        return computed

    @njit(cache=True, nogil=True)
    def _epoch_kernel(
        order, block, x_ptr, x_idx, x_val, y_ptr, y_idx, y_val, X, Y, w_ih, m_oh, wt_ho, mt_hi,
        alpha_f, alpha_b, boost, sigma, high, low, tau0, tau1, modes, screen,
    ):  # pragma: no cover - compiled  # fmt: skip
        """One online epoch over ``order``: per block, the hidden layers, then W^HO and M^HI.

        ``modes[l]`` (in/out) picks the outer kernel of layer l (0: W^HO, 1: M^HI) for the
        next block: 1 screened, 0 Gram; ``screen`` -1 switches on the share of nets computed
        in the previous block, 0 / 1 forces one kernel (1 only with enhancement).
        """
        n = order.shape[0]
        n_hid = w_ih.shape[1]
        n_units = max(X.shape[1], Y.shape[1])
        width = max(n_units, n_hid)
        pre_fwd = np.ones((block, n_hid + 1))  # last column: the bias unit
        pre_bwd = np.ones((block, n_hid + 1))
        delta = np.empty(n_hid)
        bits = np.empty(width, dtype=np.int64)
        need = np.empty(width, dtype=np.int64)
        buf = np.empty(width)
        err_ptr = np.empty(block + 1, dtype=np.int64)
        err_col = np.empty(block * n_units, dtype=np.int64)
        err_val = np.empty(block * n_units)
        slack = np.empty(n_units)
        corr = np.empty(n_units)
        spread = np.empty(n_units)
        wt32_ho = np.empty(wt_ho.shape, dtype=np.float32)
        wt32_hi = np.empty(mt_hi.shape, dtype=np.float32)
        for start in range(0, n, block):
            stop = min(start + block, n)
            rows = order[start:stop]
            b = stop - start
            _hidden_kernel(
                rows, x_ptr, x_idx, x_val, y_ptr, y_idx, y_val, w_ih, m_oh, alpha_f, alpha_b,
                boost, sigma, high, low, pre_fwd, pre_bwd, delta, bits,
            )  # fmt: skip
            for layer in range(2):
                # layer 0: forward output y^F = σ(W^HO h^F), target y (eq. 4.14)
                # layer 1: backward input x^B = σ(M^HI h^B), target x (mirror rule)
                pre = pre_fwd[:b] if layer == 0 else pre_bwd[:b]
                wt = wt_ho if layer == 0 else mt_hi
                targets = Y if layer == 0 else X
                alpha = alpha_f if layer == 0 else alpha_b
                use_screen = boost and (modes[layer] == 1 if screen < 0 else screen == 1)
                if use_screen:
                    computed = _outer_screened_kernel(
                        pre, rows, targets, wt, alpha, boost, sigma, high, low, tau0, tau1,
                        err_ptr, err_col, err_val, need, buf, bits,
                        wt32_ho if layer == 0 else wt32_hi, slack, corr, spread,
                    )  # fmt: skip
                else:
                    computed = _outer_gram_kernel(
                        pre, rows, targets, wt, alpha, boost, sigma, high, low, tau0, tau1,
                        err_ptr, err_col, err_val, need, buf, bits,
                    )  # fmt: skip
                # the screen pays while few nets need float64 (hysteresis: 1/16 on, 1/8 off)
                share = computed / (b * wt.shape[0])
                if modes[layer] == 0 and share <= 1.0 / 16.0:
                    modes[layer] = 1
                elif modes[layer] == 1 and share > 1.0 / 8.0:
                    modes[layer] = 0

    @njit(cache=True, nogil=True)
    def _rows_hidden_kernel(ptr, idx, val, w, out, bits):  # pragma: no cover - compiled
        """out[r] = σ(w[-1] + Σ_q val_q w[idx_q]) over the CSR rows (ptr, idx, val)."""
        n_hid = w.shape[1]
        bias = w.shape[0] - 1
        for r in range(out.shape[0]):
            h = out[r]
            for j in range(n_hid):
                h[j] = w[bias, j]
            for q in range(ptr[r], ptr[r + 1]):
                i = idx[q]
                v = val[q]
                for j in range(n_hid):
                    h[j] += v * w[i, j]
            _sigmoid_kernel(h, bits)

    @njit(cache=True, nogil=True)
    def _biased_sigmoid_kernel(net, bias, bits):  # pragma: no cover - compiled
        """net[r] = σ(net[r] + bias) in place, row by row."""
        for r in range(net.shape[0]):
            row = net[r]
            for j in range(row.shape[0]):
                row[j] += bias[j]
            _sigmoid_kernel(row, bits)

    @njit(cache=True, nogil=True, fastmath={"contract", "reassoc"})
    def _split_sse(act, inverse, targets):  # pragma: no cover - compiled
        """Σ_t Σ_c (targets[t, c] − act[inverse[t], c])² (any summation order)."""
        total = 0.0
        for t in range(targets.shape[0]):
            a = act[inverse[t]]
            y = targets[t]
            for c in range(y.shape[0]):
                d = y[c] - a[c]
                total += d * d
        return total

    @njit(cache=True, nogil=True)
    def _split_wrong(act, inverse, targets, threshold):  # pragma: no cover - compiled
        """Samples t with (act[inverse[t]] > threshold) != (targets[t] > 0.5) anywhere."""
        wrong = 0
        for t in range(targets.shape[0]):
            a = act[inverse[t]]
            y = targets[t]
            for c in range(y.shape[0]):
                if (a[c] > threshold) != (y[c] > 0.5):
                    wrong += 1
                    break
        return wrong


def _activate_biased(net: np.ndarray, bias: np.ndarray) -> np.ndarray:
    """σ(net + bias) in place on a fresh float64 array (compiled when numba is available)."""
    if HAVE_NUMBA and net.flags.c_contiguous:
        bias = np.ascontiguousarray(bias, dtype=np.float64)
        _biased_sigmoid_kernel(net, bias, np.empty(net.shape[1], dtype=np.int64))
        return net
    net += bias
    return expit(net, out=net)


class _Rows:
    """Rows of a matrix (inputs or targets) ready for σ(A W + b); CSR when mostly zero."""

    def __init__(self, A: np.ndarray):
        self.A = np.ascontiguousarray(A, dtype=np.float64)
        self.sparse = self.A.size > 0 and np.count_nonzero(self.A) <= 0.25 * self.A.size
        if self.sparse:
            self.csr = _csr(self.A) if HAVE_NUMBA else sparse.csr_array(self.A)

    def activations(self, w: np.ndarray) -> np.ndarray:
        """σ(A w[:-1] + w[-1]) (last row of w: the bias), shape (len(A), w.shape[1])."""
        if self.sparse and HAVE_NUMBA:
            out = np.empty((len(self.A), w.shape[1]))
            w = np.ascontiguousarray(w, dtype=np.float64)
            _rows_hidden_kernel(*self.csr, w, out, np.empty(w.shape[1], dtype=np.int64))
            return out
        return _activate_biased((self.csr if self.sparse else self.A) @ w[:-1], w[-1])


def _layer(hidden: np.ndarray, w: np.ndarray) -> np.ndarray:
    """σ(hidden w[:-1] + w[-1]) for a weight matrix whose last row is the bias."""
    return _activate_biased(hidden @ w[:-1], w[-1])


def _split_scores(act, inverse, targets, threshold) -> tuple[float, float]:
    """MSE and exact-match error of the samples' activations act[inverse] against targets."""
    n = len(targets)
    if HAVE_NUMBA:
        sse = _split_sse(act, inverse, targets)
        wrong = _split_wrong(act, inverse, targets, threshold)
    else:
        per_sample = act[inverse]
        sse = float(np.sum((targets - per_sample) ** 2))
        wrong = int(np.count_nonzero(np.any((per_sample > threshold) != (targets > 0.5), axis=1)))
    return float(sse / targets.size), float(wrong / n)


# ---------------------------------------------------------------------- epoch runners
class _NumpyEpochs:
    """Online epochs in numpy: blocks of samples with the Gram identity (see the blocks above)."""

    def __init__(self, X, Y, weights, alphas, enhancement):
        self.X, self.Y = X, Y
        self.w_ih, self.w_ho, self.m_oh, self.m_hi = weights
        self.alpha_f, self.alpha_b = alphas
        if enhancement is None:
            self.boost = None
        else:
            sigma, high, low = (float(v) for v in enhancement)

            def boost(values):
                return enhance(values, sigma, high, low)

            self.boost = boost

    def set_rates(self, alpha_f: float, alpha_b: float) -> None:
        self.alpha_f, self.alpha_b = float(alpha_f), float(alpha_b)

    def run(self, order: np.ndarray) -> None:
        X, Y, boost = self.X, self.Y, self.boost
        alpha_f, alpha_b = self.alpha_f, self.alpha_b
        for start in range(0, len(order), max(1, int(_BLOCK))):
            rows = order[start : start + max(1, int(_BLOCK))]
            hidden_fwd, hidden_bwd = _online_hidden_block(
                X[rows], Y[rows], self.w_ih, self.m_oh, alpha_f, alpha_b, boost
            )
            _online_outer_block(
                self.w_ho, self.m_hi, hidden_fwd, hidden_bwd, Y[rows], X[rows],
                alpha_f, alpha_b, boost,
            )  # fmt: skip

    def weights(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return self.w_ih, self.w_ho, self.m_oh, self.m_hi

    def snapshot(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return tuple(w.copy() for w in self.weights())


class _KernelEpochs:
    """Online epochs in the numba kernel: inputs and targets as CSR, W^HO and M^HI transposed."""

    def __init__(self, X, Y, weights, alphas, enhancement):
        w_ih, w_ho, m_oh, m_hi = weights
        self.X, self.Y = np.ascontiguousarray(X), np.ascontiguousarray(Y)
        self.x_csr, self.y_csr = _csr(self.X), _csr(self.Y)
        self.w_ih, self.m_oh = np.ascontiguousarray(w_ih), np.ascontiguousarray(m_oh)
        self.wt_ho, self.mt_hi = np.ascontiguousarray(w_ho.T), np.ascontiguousarray(m_hi.T)
        self.alphas = tuple(float(a) for a in alphas)
        self.boost = enhancement is not None
        self.enhancement = (
            (0.0, 1.0, 0.0) if enhancement is None else tuple(map(float, enhancement))
        )
        self.taus = _skip_thresholds(enhancement)
        self.modes = np.zeros(2, dtype=np.int64)  # outer kernel per layer, kept across epochs

    def set_rates(self, alpha_f: float, alpha_b: float) -> None:
        self.alphas = (float(alpha_f), float(alpha_b))

    def run(self, order: np.ndarray) -> None:
        _epoch_kernel(
            np.ascontiguousarray(order, dtype=np.int64), max(1, int(_KERNEL_BLOCK)),
            *self.x_csr, *self.y_csr, self.X, self.Y,
            self.w_ih, self.m_oh, self.wt_ho, self.mt_hi,
            *self.alphas, self.boost, *self.enhancement, *self.taus, self.modes, int(_SCREEN),
        )  # fmt: skip

    def weights(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return self.w_ih, self.wt_ho.T, self.m_oh, self.mt_hi.T

    def snapshot(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return self.w_ih.copy(), self.wt_ho.copy().T, self.m_oh.copy(), self.mt_hi.copy().T


# the online sequence of ``fit``: the compiled kernel when numba is available
_epoch_runner = _KernelEpochs if HAVE_NUMBA else _NumpyEpochs
# compute each epoch's history in a worker thread while the next epoch trains (the kernels
# release the GIL; without numba the numpy loop holds it, so there is nothing to overlap)
_HISTORY_THREAD = HAVE_NUMBA
# ... when samples x hidden x (inputs + outputs) of the history reaches this (~1 ms of work)
_HISTORY_THREAD_MIN_SIZE = 2e6


def _split_history(data: _Split, weights, threshold: float) -> tuple[float, ...]:
    """MSE and error, forward then backward, of one split (plain activations; HISTORY_KEYS order).

    Forward on the distinct input rows: h^F = σ(W^IH x + b), y^F = σ(W^HO h^F + b); backward on
    the distinct target rows: h^B = σ(M^OH y + b), x^B = σ(M^HI h^B + b).
    """
    w_ih, w_ho, m_oh, m_hi = weights
    y_fwd = _layer(data.x_rows.activations(w_ih), w_ho)
    mse_fwd, error_fwd = _split_scores(y_fwd, data.x_inverse, data.Y, threshold)
    x_bwd = _layer(data.y_rows.activations(m_oh), m_hi)
    mse_bwd, error_bwd = _split_scores(x_bwd, data.y_inverse, data.X, threshold)
    return mse_fwd, error_fwd, mse_bwd, error_bwd


class _Split:
    """A data split prepared once for the per-epoch history: its distinct rows and inverses."""

    def __init__(self, X: np.ndarray, Y: np.ndarray):
        self.X, self.Y = np.ascontiguousarray(X), np.ascontiguousarray(Y)
        x_unique, self.x_inverse = _unique_rows(self.X)
        y_unique, self.y_inverse = _unique_rows(self.Y)
        self.x_rows, self.y_rows = _Rows(x_unique), _Rows(y_unique)


def _unique_rows(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    unique, inverse = np.unique(A, axis=0, return_inverse=True)
    return unique, np.ascontiguousarray(inverse.reshape(-1), dtype=np.int64)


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
    learning_rate_decay : float
        Factor both rates reach at the last epoch, decaying exponentially per epoch like the
        SOM's α: α(e) = α (decay)^((e−1)/(epochs−1)), e = 1..epochs. 1.0 (default): constant
        rates, as in the thesis. Online BAL with a constant rate keeps oscillating once it is
        near a solution; a decay lets it settle.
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
    restore_best : bool
        Keep the weights of the epoch with the lowest validation forward error (exact-match,
        `threshold` rule) instead of the last epoch's. Online BAL with a constant rate keeps
        oscillating from epoch to epoch; this picks the best point of the run on the
        validation set. Requires ``fit(..., validation=(X_val, Y_val))``.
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
    best_epoch_ : int, the epoch (1-based) whose weights were kept.
    stopped_early_ : bool
    """

    def __init__(
        self,
        hidden: int = 300,
        learning_rate: float = 0.2,
        learning_rate_backward: float | None = None,
        learning_rate_decay: float = 1.0,
        epochs: int = 800,
        weight_scale: float = 0.1,
        threshold: float = 0.4,
        enhancement: tuple[float, float, float] | None = None,
        early_stopping: bool = False,
        early_stopping_target: float = 0.8,
        restore_best: bool = False,
        random_state: int | None = None,
    ):
        self.hidden = hidden
        self.learning_rate = learning_rate
        self.learning_rate_backward = learning_rate_backward
        self.learning_rate_decay = learning_rate_decay
        self.epochs = epochs
        self.weight_scale = weight_scale
        self.threshold = threshold
        self.enhancement = enhancement
        self.early_stopping = early_stopping
        self.early_stopping_target = early_stopping_target
        self.restore_best = restore_best
        self.random_state = random_state

    # ------------------------------------------------------------------ fitting
    def _check_params(self) -> None:
        if int(self.hidden) < 1:
            raise ValueError(f"hidden must be >= 1, got {self.hidden}")
        if int(self.epochs) < 1:
            raise ValueError(f"epochs must be >= 1, got {self.epochs}")
        if self.weight_scale < 0:
            raise ValueError(f"weight_scale must be >= 0, got {self.weight_scale}")
        if not 0 < self.learning_rate_decay <= 1:
            raise ValueError(
                f"learning_rate_decay must be in (0, 1], got {self.learning_rate_decay}"
            )
        if self.enhancement is not None:
            if len(self.enhancement) != 3:
                raise ValueError("enhancement must be None or (sigma, high, low)")
            _, high, low = self.enhancement
            if not low < high:
                raise ValueError(f"enhancement needs low < high, got low={low}, high={high}")

    def fit(self, X, Y, validation: tuple | None = None, progress: Progress | None = None) -> BAL:
        """Train on inputs X (n_samples, n_features) and binary targets Y (n_samples, n_outputs).

        ``validation=(X_val, Y_val)`` adds validation curves to ``history_`` and is required by
        ``early_stopping``. ``progress(done, epochs)`` (see ``devrobot.progress``; default: the
        enclosing ``reporting`` block's) is called once per epoch recorded in ``history_``; it
        does not change the result.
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
            validation = _Split(X_val, Y_val)
        elif self.early_stopping or self.restore_best:
            raise ValueError(
                "early_stopping and restore_best need fit(..., validation=(X_val, Y_val))"
            )

        rng = np.random.default_rng(self.random_state)
        n_in, n_out, n_hid = X.shape[1], Y.shape[1], int(self.hidden)
        self.n_outputs_ = n_out
        scale = float(self.weight_scale)
        w_ih = rng.normal(0.0, scale, (n_in + 1, n_hid))
        w_ho = rng.normal(0.0, scale, (n_hid + 1, n_out))
        m_oh = rng.normal(0.0, scale, (n_out + 1, n_hid))
        m_hi = rng.normal(0.0, scale, (n_hid + 1, n_in))

        runner = _epoch_runner(X, Y, (w_ih, w_ho, m_oh, m_hi), self._rates(), self.enhancement)

        self.history_ = {key: [] for key in HISTORY_KEYS}
        if validation is not None:
            self.history_.update({key: [] for key in VALIDATION_HISTORY_KEYS})
        self.stopped_early_ = False
        self.n_epochs_ = 0
        # the block products are small: BLAS threads only add overhead
        with threadpool_limits(limits=1, user_api="blas"):
            self._train(runner, rng, _Split(X, Y), validation, current(progress))
        return self

    def _rates(self) -> tuple[float, float]:
        """(α, α_B) at the first epoch."""
        alpha, backward = float(self.learning_rate), self.learning_rate_backward
        return alpha, alpha if backward is None else float(backward)

    def _train(
        self, runner, rng, train: _Split, validation: _Split | None, progress: Progress | None
    ) -> None:
        """Run the epochs; each epoch's history is computed while the next epoch trains.

        The history of epoch e needs only a copy of its weights, so a worker thread computes
        it during epoch e + 1 (the compiled kernels release the GIL). When it shows that the
        training should have stopped after epoch e, the extra epoch is dropped: the result is
        the same as computing every history entry before going on.
        """
        n_samples = len(train.X)
        splits = [("train", train)] + ([("validation", validation)] if validation else [])
        threshold = float(self.threshold)
        # a thread hand-over costs ~0.1 ms: worth it only for a history of some size
        size = sum(len(data.X) for _, data in splits) * int(self.hidden)
        size *= train.X.shape[1] + train.Y.shape[1]
        threaded = _HISTORY_THREAD and size >= _HISTORY_THREAD_MIN_SIZE

        def scores(weights):
            return [(name, _split_history(data, weights, threshold)) for name, data in splits]

        final = None
        best = None  # (validation forward error, weights, epoch) of the best epoch so far
        n_epochs = int(self.epochs)
        alpha_f, alpha_b = self._rates()
        # α(e) = α decay^((e−1)/(epochs−1)): the SOM's exponential schedule (SPEC 6.1)
        factors = float(self.learning_rate_decay) ** (np.arange(n_epochs) / max(n_epochs - 1, 1))
        with ThreadPoolExecutor(max_workers=1) as pool:
            pending = None  # (weights, history future) of the previous epoch
            for epoch in range(n_epochs):
                runner.set_rates(alpha_f * factors[epoch], alpha_b * factors[epoch])
                runner.run(rng.permutation(n_samples))
                weights = runner.snapshot()
                if threaded:
                    future = pool.submit(scores, weights)
                else:
                    future = Future()
                    future.set_result(scores(weights))
                if pending is not None:
                    stop = self._append_history(pending[1], progress)
                    best = self._better(best, pending[0])
                    if stop:
                        final = pending[0]
                        break
                pending = (weights, future)
            else:
                self._append_history(pending[1], progress)
                best = self._better(best, pending[0])
                final = pending[0]
        if progress is not None and self.n_epochs_ < n_epochs:  # stopped early: that is all
            progress(self.n_epochs_, self.n_epochs_)
        if self.restore_best:
            final = best[1]
            self.best_epoch_ = best[2]
        else:
            self.best_epoch_ = self.n_epochs_
        w_ih, w_ho, m_oh, m_hi = (np.ascontiguousarray(w) for w in final)
        self.weights_input_hidden_, self.weights_hidden_output_ = w_ih, w_ho
        self.weights_output_hidden_, self.weights_hidden_input_ = m_oh, m_hi

    def _better(self, best, weights):
        """The best (validation error, weights, epoch) after the epoch just recorded."""
        if not self.restore_best:
            return None
        error = self.history_["validation_error_forward"][-1]
        if best is None or error < best[0]:
            return (error, weights, self.n_epochs_)
        return best

    def _append_history(self, future, progress: Progress | None) -> bool:
        """Record one finished epoch; True if the early-stopping rule stops after it."""
        history = self.history_
        for name, values in future.result():
            for key, value in zip(HISTORY_KEYS, values):
                history[key.replace("train_", f"{name}_")].append(value)
        self.n_epochs_ += 1
        if progress is not None:
            progress(self.n_epochs_, int(self.epochs))
        # thesis rule (seed §5.6.3): stop once validation accuracy >= target after at least
        # half of the epochs
        if (
            self.early_stopping
            and self.n_epochs_ >= self.epochs / 2
            and 1.0 - history["validation_error_forward"][-1] >= self.early_stopping_target
        ):
            self.stopped_early_ = True
            return True
        return False

    # --------------------------------------------------------------- inference
    def _hidden_forward(self, X: np.ndarray) -> np.ndarray:
        return _Rows(X).activations(self.weights_input_hidden_)  # h^F = σ(W^IH x + b)

    def _hidden_backward(self, Y: np.ndarray) -> np.ndarray:
        return _Rows(Y).activations(self.weights_output_hidden_)  # h^B = σ(M^OH y + b)

    def _forward(self, X: np.ndarray) -> np.ndarray:
        # y^F = σ(W^HO h^F + b)
        return _layer(self._hidden_forward(X), self.weights_hidden_output_)

    def _backward(self, Y: np.ndarray) -> np.ndarray:
        # x^B = σ(M^HI h^B + b)
        return _layer(self._hidden_backward(Y), self.weights_hidden_input_)

    def _check_targets(self, Y) -> np.ndarray:
        check_is_fitted(self)
        Y = np.asarray(Y, dtype=np.float64)
        if Y.ndim == 1:
            Y = Y[None, :] if Y.shape[0] == self.n_outputs_ else Y[:, None]
        if Y.shape[1] != self.n_outputs_:
            raise ValueError(f"Y has {Y.shape[1]} outputs, BAL was fitted with {self.n_outputs_}")
        return Y

    def forward(self, X) -> np.ndarray:
        """Forward output activations y^F in [0, 1], shape (n_samples, n_outputs_)."""
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, dtype=np.float64)
        return self._forward(X)

    def hidden_forward(self, X) -> np.ndarray:
        """Hidden activations of the forward pass, h^F = σ(W^IH x + b).

        Plain activations (no enhancement), as used by :meth:`forward`; shape
        (n_samples, hidden).
        """
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, dtype=np.float64)
        return self._hidden_forward(X)

    def hidden_backward(self, Y) -> np.ndarray:
        """Hidden activations of the backward pass, h^B = σ(M^OH y + b).

        Plain activations (no enhancement), as used by :meth:`inverse_transform`; Y has
        ``n_outputs_`` columns (a single target vector is accepted too); shape
        (n_samples, hidden).
        """
        return self._hidden_backward(self._check_targets(Y))

    def predict_proba(self, X) -> np.ndarray:
        """Same as :meth:`forward`: per-unit activations (not a normalized distribution)."""
        return self.forward(X)

    def predict(self, X) -> np.ndarray:
        """Binary forward prediction: 1 where y^F > ``threshold``, shape (n_samples, n_outputs_)."""
        return (self.forward(X) > self.threshold).astype(int)

    def inverse_transform(self, Y) -> np.ndarray:
        """Backward prediction x^B of the inputs from targets Y (activations in [0, 1])."""
        return self._backward(self._check_targets(Y))

    def score(self, X, Y) -> float:
        """Exact-match accuracy: share of samples whose whole predicted vector equals Y."""
        Y = np.asarray(Y).reshape(len(X), -1)
        return float(np.mean(np.all(self.predict(X) == (Y > 0.5), axis=1)))
