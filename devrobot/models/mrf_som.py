"""MRF-SOM: a SOM whose neurons have maximum receptive fields (SPEC 6.2, seed 001 section 4.2).

Every neuron i has a binary mask m_i over the inputs (its maximum receptive field). Training,
per epoch e = 1..e_max, every sample once in random order:

    winner   i* = argmax_i (w_i * m_i) . x                     (dot product, not a distance)
    update   w_i <- normalize((w_i + alpha(e) h(i*, i) x) * m_i)

With ``strict_masks=True`` (default) the argmax runs over the neurons whose mask holds every
active input of x (if there is one), so winners stay inside their receptive fields: under the
plain rule a neuron that sees part of a touch can outscore one that sees all of it.

``h``, ``alpha(e)`` and ``sigma(e)`` are those of the Kohonen SOM (``devrobot.models.som``,
reused: grid positions, Gaussian / discrete neighbourhood table, exponential / linear /
inverse schedule). Weights are stored already masked (w_i = w_i * m_i holds after
initialization and after every update), so ``(w_i * m_i) . x = w_i . x``.

Sparse inputs. Touch vectors are binary with few ones, so the score of a sample is computed
from its active inputs only: ``scores = W[:, active] @ x[active]``, which for binary x is
``W[:, active].sum(axis=1)``. ``active_scores`` is the one routine that does it, in training
and in ``winner_scores`` (dense array or scipy sparse matrix, read row by row as CSR; binary
touches given as active-index lists go through ``touches_to_csr``), so every input form gives
identical numbers at a cost proportional to the active inputs times the number of neurons.

Masks (``regions``). The map is cut into rectangular blocks of neurons, one per region, and a
block's neurons see the inputs of their region plus the inputs within ``overlap`` hops of it
in an input neighbour graph (the slight overlap at region borders of the thesis):

- "quadrants" (forearm, 23 chips, thesis map 12 x 9): the 4 angular quadrants of
  ``region_of_chip("forearm")``; blocks 2 x 2, quadrants 0..3 placed around the blocks in a
  cycle (top-left, top-right, bottom-right, bottom-left), so quadrants that touch on the skin
  are neighbours on the map. Neighbour graph: ``chip_adjacency("forearm")``.
- "fingers_palm" (hand, 9 chips, thesis map 7 x 7): "fingers" (5 fingertips) on the left
  block of columns, "palm" (4 palm chips) on the right. Fingertips are islands in
  ``chip_adjacency("hand")``, so the border graph adds one-way links from every fingertip to
  the two distal palm chips (the palm edge next to the fingers): the fingers block also sees
  the distal palm chips, which both masks then share; the palm block sees the palm only.
- a mapping {region name: input indices}: blocks from ``_neuron_blocks`` in the mapping's
  order; the neighbour graph is ``adjacency`` if given, else inputs active together in a
  training sample.

The blocks: ``b_r = round(sqrt(k))`` rows by ``ceil(k / b_r)`` columns of blocks, rows and
columns of neurons split as evenly as possible, blocks visited in snake order (left to right,
then right to left, ...), so consecutive regions get adjacent blocks.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping

import numpy as np
from scipy import sparse
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import check_is_fitted, validate_data

from devrobot.data.synthetic_touch import chip_adjacency, region_of_chip
from devrobot.models.som import SOM, grid_adjacency, grid_positions

__all__ = ["MRFSOM", "active_scores", "border_adjacency", "touches_to_csr", "winner_scores"]

_BUILTIN = {"quadrants": ("forearm", (12, 9)), "fingers_palm": ("hand", (7, 7))}
_N_FINGERTIPS = 5
_DISTAL_PALM_CHIPS = (5, 6)  # palm chips 0 and 1 of the hand: the two next to the fingers


def border_adjacency(kind: str) -> np.ndarray:
    """Input graph of the mask overlap of a built-in region set: row i lists the inputs a
    receptive field holding input i extends to, one hop.

    forearm: the (symmetric) chip neighbour graph. hand: the palm chips' neighbour graph plus
    one-way links from every fingertip to the two distal palm chips, so the fingers block
    reaches onto the palm edge while the palm block does not see the fingertips.
    """
    adjacency = chip_adjacency(kind)
    if kind == "hand":
        for palm_chip in _DISTAL_PALM_CHIPS:
            adjacency[:_N_FINGERTIPS, palm_chip] = True
    return adjacency


def touches_to_csr(active, n_features: int) -> sparse.csr_matrix:
    """CSR (n_touches, n_features) of binary touches given as collections of active indices."""
    rows = [np.unique(np.asarray(list(idx), dtype=np.int64)) for idx in active]
    for r in rows:
        if r.size and (r[0] < 0 or r[-1] >= n_features):
            raise ValueError(f"active indices must lie in 0..{n_features - 1}")
    indptr = np.concatenate([[0], np.cumsum([r.size for r in rows], dtype=np.int64)])
    indices = np.concatenate(rows) if rows else np.zeros(0, dtype=np.int64)
    return sparse.csr_matrix(
        (np.ones(indices.size), indices, indptr), shape=(len(rows), n_features)
    )


def _as_csr(X) -> sparse.csr_matrix:
    """Dense array or scipy sparse matrix -> canonical CSR float64 (explicit zeros dropped)."""
    csr = sparse.csr_matrix(X, dtype=np.float64, copy=True)
    csr.eliminate_zeros()
    csr.sort_indices()
    return csr


def active_scores(weights: np.ndarray, active: np.ndarray, values: np.ndarray) -> np.ndarray:
    """(n_units,) w_i . x from the active inputs of one sample: ``W[:, active] @ x[active]``.

    The one scoring routine of the module (training and ``winner_scores``); for a binary x it
    is ``W[:, active].sum(axis=1)`` as a product with ones. Cost: n_units x len(active).
    """
    return weights[:, active] @ values


def _restrict(scores: np.ndarray, masks_active: np.ndarray) -> np.ndarray:
    """Scores with -inf for neurons whose mask misses an active input (if any neuron covers)."""
    covering = masks_active.all(axis=-1)
    if not covering.any():
        return scores
    return np.where(covering, scores, -np.inf)


def winner_scores(weights: np.ndarray, X) -> np.ndarray:
    """(n_samples, n_units) scores w_i . x from the active inputs only (see module doc).

    ``X``: dense (n_samples, n_features) or scipy sparse (e.g. from ``touches_to_csr``); the
    same touches give identical scores in either form.
    """
    weights = np.asarray(weights, dtype=np.float64)
    csr = _as_csr(X)
    if csr.shape[1] != weights.shape[1]:
        raise ValueError(f"X has {csr.shape[1]} features, weights {weights.shape[1]}")
    out = np.zeros((csr.shape[0], weights.shape[0]))
    indptr, indices, data = csr.indptr, csr.indices, csr.data
    for s in range(csr.shape[0]):
        lo, hi = indptr[s], indptr[s + 1]
        if hi > lo:
            out[s] = active_scores(weights, indices[lo:hi], data[lo:hi])
    return out


def _neuron_blocks(grid: tuple[int, int], n_blocks: int) -> list[np.ndarray]:
    """Unit indices (u = i * cols + j) of each block, in snake order."""
    n_rows, n_cols = grid
    block_rows = max(1, int(round(np.sqrt(n_blocks))))
    block_cols = int(np.ceil(n_blocks / block_rows))
    if block_rows > n_rows or block_cols > n_cols:
        raise ValueError(f"grid {grid} too small for {n_blocks} region blocks")
    row_parts = np.array_split(np.arange(n_rows), block_rows)
    col_parts = np.array_split(np.arange(n_cols), block_cols)
    blocks = []
    for b_row, rows in enumerate(row_parts):
        cols_order = col_parts if b_row % 2 == 0 else col_parts[::-1]
        for cols in cols_order:
            blocks.append((rows[:, None] * n_cols + cols[None, :]).ravel())
    return blocks[:n_blocks]


class MRFSOM(TransformerMixin, BaseEstimator):
    """Self-organizing map with per-neuron binary input masks (SPEC 6.2).

    Parameters
    ----------
    grid : (rows, cols) or None: 12 x 9 for "quadrants", 7 x 7 for "fingers_palm"; required
        for a custom mapping.
    regions : "quadrants" (forearm, 23 inputs), "fingers_palm" (hand, 9 inputs) or a mapping
        {name: input indices} covering the inputs (module doc).
    overlap : hops in the input neighbour graph by which each block's mask extends past its
        region (0 = disjoint masks).
    adjacency : optional (n_features, n_features) bool graph for the overlap, replacing the
        built-in one / the co-activation graph; row i: the inputs a field holding input i
        grows to in one hop (it need not be symmetric).
    topology, neighborhood, alpha_start, alpha_end, sigma_start, sigma_end, schedule, epochs :
        as in ``SOM`` (h, alpha(e), sigma(e) are computed by the SOM's helpers).
    strict_masks : True: only neurons whose mask holds every active input of the sample
        compete (a neuron cannot win a touch outside its receptive field), in training and in
        ``predict``; samples that no mask covers fall back to all neurons. False: the plain
        rule argmax_i w_i . x, under which a touch can now and then be won by a neuron that
        sees only part of it (1-6 % of the forearm's synthetic touches in our runs, mostly
        across quadrant borders).
    random_state : int or None; initial weights (uniform in [0, 1) on the mask, normalized)
        and the sample order of every epoch.

    Attributes
    ----------
    weights_ : (n_units, n_features_in_) masked, unit-norm weights.
    masks_ : (n_units, n_features_in_) bool receptive fields.
    region_names_ : list of region names; ``neuron_region_`` (n_units,) index into it.
    region_inputs_ : list of the input indices of each region (before the overlap).
    grid_positions_ : (n_units, 2) unit coordinates; ``alphas_``, ``sigmas_``: the schedule.
    n_features_in_ : number of inputs.
    """

    def __init__(
        self,
        grid=None,
        regions="quadrants",
        overlap=1,
        adjacency=None,
        topology="rectangular",
        neighborhood="gaussian",
        alpha_start=0.5,
        alpha_end=0.01,
        sigma_start=None,
        sigma_end=0.5,
        schedule="exponential",
        epochs=100,
        strict_masks=True,
        random_state=None,
    ):
        self.grid = grid
        self.regions = regions
        self.overlap = overlap
        self.adjacency = adjacency
        self.topology = topology
        self.neighborhood = neighborhood
        self.alpha_start = alpha_start
        self.alpha_end = alpha_end
        self.sigma_start = sigma_start
        self.sigma_end = sigma_end
        self.schedule = schedule
        self.epochs = epochs
        self.strict_masks = strict_masks
        self.random_state = random_state

    # ------------------------------------------------------------------ set-up
    def _som_helper(self) -> SOM:
        """A SOM with the same map / schedule settings, used for its helpers."""
        if isinstance(self.regions, str):
            if self.regions not in _BUILTIN:
                raise ValueError(
                    f"regions must be one of {tuple(_BUILTIN)} or a mapping, got {self.regions!r}"
                )
            default_grid = _BUILTIN[self.regions][1]
        elif isinstance(self.regions, Mapping):
            default_grid = None
        else:
            raise ValueError(f"regions must be a name or a mapping, got {self.regions!r}")
        grid = default_grid if self.grid is None else self.grid
        if grid is None:
            raise ValueError("grid is required with a custom regions mapping")
        helper = SOM(
            grid=grid,
            topology=self.topology,
            neighborhood=self.neighborhood,
            alpha_start=self.alpha_start,
            alpha_end=self.alpha_end,
            sigma_start=self.sigma_start,
            sigma_end=self.sigma_end,
            schedule=self.schedule,
            epochs=self.epochs,
        )
        helper._grid_shape = helper._check_params()
        helper.grid_positions_ = grid_positions(helper._grid_shape, self.topology)
        return helper

    def _region_inputs(
        self, n_features: int, X_csr
    ) -> tuple[list[str], list[np.ndarray], np.ndarray]:
        if isinstance(self.regions, str):
            kind = _BUILTIN[self.regions][0]
            labels = region_of_chip(kind)
            if n_features != len(labels):
                raise ValueError(
                    f"regions={self.regions!r} expects {len(labels)} inputs ({kind} chips), "
                    f"got {n_features}"
                )
            names = sorted(set(labels), key=labels.index)
            if self.regions == "quadrants":
                names = sorted(names)
            inputs = [np.array([c for c, r in enumerate(labels) if r == n]) for n in names]
            graph = border_adjacency(kind)
        else:
            names = [str(name) for name in self.regions]
            inputs = [np.unique(np.asarray(list(v), dtype=np.int64)) for v in self.regions.values()]
            for name, idx in zip(names, inputs):
                if idx.size == 0 or idx.min() < 0 or idx.max() >= n_features:
                    raise ValueError(f"region {name!r}: indices must lie in 0..{n_features - 1}")
            covered = np.zeros(n_features, dtype=bool)
            for idx in inputs:
                covered[idx] = True
            if not covered.all():
                raise ValueError(f"inputs {np.flatnonzero(~covered).tolist()} are in no region")
            binary = X_csr.copy()
            binary.data = (binary.data != 0).astype(np.float64)
            graph = np.asarray((binary.T @ binary).todense()) > 0
            np.fill_diagonal(graph, False)
        if self.adjacency is not None:
            graph = np.asarray(self.adjacency, dtype=bool)
            if graph.shape != (n_features, n_features):
                raise ValueError(
                    f"adjacency must be ({n_features}, {n_features}), got {graph.shape}"
                )
        return names, inputs, graph

    def _build_masks(self, n_units, grid_shape, names, inputs, graph):
        if not isinstance(self.overlap, numbers.Integral) or self.overlap < 0:
            raise ValueError(f"overlap must be a non-negative int, got {self.overlap!r}")
        n_features = graph.shape[0]
        masks = np.zeros((n_units, n_features), dtype=bool)
        neuron_region = np.full(n_units, -1, dtype=np.int64)
        for r, (idx, units) in enumerate(zip(inputs, _neuron_blocks(grid_shape, len(names)))):
            field = np.zeros(n_features, dtype=bool)
            field[idx] = True
            for _ in range(int(self.overlap)):
                field = field | graph[field].any(axis=0)
            masks[units] = field
            neuron_region[units] = r
        return masks, neuron_region

    # ------------------------------------------------------------------ fitting
    def fit(self, X, y=None):
        """Build the masks, initialize the weights and train for ``epochs``; returns self."""
        helper = self._som_helper()
        X = validate_data(self, X, accept_sparse="csr", dtype=np.float64, ensure_min_samples=1)
        X_csr = _as_csr(X)
        if X_csr.data.size and X_csr.data.min() < 0:
            raise ValueError("MRF-SOM inputs must be non-negative (touch activations)")
        n_features = X_csr.shape[1]
        grid_shape = helper._grid_shape
        n_units = grid_shape[0] * grid_shape[1]
        names, inputs, graph = self._region_inputs(n_features, X_csr)
        masks, neuron_region = self._build_masks(n_units, grid_shape, names, inputs, graph)

        rng = np.random.default_rng(self.random_state)
        weights = rng.random((n_units, n_features)) * masks
        weights /= np.linalg.norm(weights, axis=1, keepdims=True)

        sigma_start = max(grid_shape) / 2.0 if self.sigma_start is None else float(self.sigma_start)
        alphas = helper._decay(float(self.alpha_start), float(self.alpha_end))
        sigmas = helper._decay(sigma_start, float(self.sigma_end))
        mask_f = masks.astype(np.float64)
        indptr, indices, data = X_csr.indptr, X_csr.indices, X_csr.data
        for epoch in range(self.epochs):
            table = helper._neighbourhood_table(sigmas[epoch])
            alpha = float(alphas[epoch])
            for s in rng.permutation(X_csr.shape[0]):
                active = indices[indptr[s] : indptr[s + 1]]
                values = data[indptr[s] : indptr[s + 1]]
                if active.size == 0:
                    continue  # an empty touch has no winner and teaches nothing
                # i* = argmax_i w_i . x over the active inputs (weights are stored masked)
                scores = active_scores(weights, active, values)
                if self.strict_masks:
                    scores = _restrict(scores, masks[:, active])
                winner = int(np.argmax(scores))
                # w_i <- normalize((w_i + alpha h(i*, i) x) * m_i); only active columns change
                gain = alpha * table[winner]
                weights[:, active] += gain[:, None] * values[None, :]
                weights[:, active] *= mask_f[:, active]
                weights /= np.linalg.norm(weights, axis=1, keepdims=True)

        self.grid_positions_ = helper.grid_positions_
        self.alphas_ = alphas
        self.sigmas_ = sigmas
        self.masks_ = masks
        self.neuron_region_ = neuron_region
        self.region_names_ = names
        self.region_inputs_ = inputs
        self.weights_ = weights
        return self

    def _restore_after_load(self) -> None:
        """Called by ``load_model``: the region names and inputs (lists, not stored in the
        file) follow from the parameters; the input graph they need is not used here."""
        n_features = int(self.n_features_in_)
        names, inputs, _ = self._region_inputs(n_features, _as_csr(np.eye(n_features)))
        self.region_names_ = names
        self.region_inputs_ = inputs

    # ------------------------------------------------------------------ inference
    def transform(self, X):
        """(n_samples, n_units) scores (w_i * m_i) . x (active inputs only)."""
        check_is_fitted(self)
        X = validate_data(self, X, accept_sparse="csr", dtype=np.float64, reset=False)
        return winner_scores(self.weights_, X)

    def predict(self, X):
        """Winner index per sample, ``u = i * cols + j`` (first maximum on ties).

        With ``strict_masks`` the maximum is taken over the neurons whose mask covers the
        sample's active inputs (``transform`` gives the unrestricted scores).
        """
        check_is_fitted(self)
        X = validate_data(self, X, accept_sparse="csr", dtype=np.float64, reset=False)
        csr = _as_csr(X)
        scores = winner_scores(self.weights_, csr)
        if self.strict_masks:
            for s in range(csr.shape[0]):
                active = csr.indices[csr.indptr[s] : csr.indptr[s + 1]]
                if active.size:
                    scores[s] = _restrict(scores[s], self.masks_[:, active])
        return np.argmax(scores, axis=1)

    def transform_onehot(self, X):
        """(n_samples, n_units) one-hot code of the winner."""
        winners = self.predict(X)
        onehot = np.zeros((winners.shape[0], self.weights_.shape[0]))
        onehot[np.arange(winners.shape[0]), winners] = 1.0
        return onehot

    def map_adjacency(self) -> np.ndarray:
        """(n_units, n_units) bool: map neighbours (rectangular: 8 around, hexagonal: 6); named
        apart from the ``adjacency`` parameter, which is the graph of the *inputs*."""
        check_is_fitted(self)
        return grid_adjacency(self.grid_positions_, self.topology)

    def covers(self, X) -> np.ndarray:
        """(n_samples,) bool: the winner's mask covers every active input of the sample."""
        csr = _as_csr(validate_data(self, X, accept_sparse="csr", dtype=np.float64, reset=False))
        winners = self.predict(csr)
        return np.array(
            [
                bool(self.masks_[w, csr.indices[csr.indptr[s] : csr.indptr[s + 1]]].all())
                for s, w in enumerate(winners)
            ],
            dtype=bool,
        )
