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
from its active inputs only: s_i = sum over the active inputs a of w_i,a x_a, summed one
input after the other in index order (``active_scores``; for binary x the sum of
``W[:, active]``). The same rule, in numpy or compiled, serves training and
``winner_scores`` (dense array or scipy sparse matrix, read row by row as CSR; binary touches
given as active-index lists go through ``touches_to_csr``), so every input form gives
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

Training runs in a numba kernel (``_mrf_epoch_kernel``, one call per epoch) when numba is
importable, else in the numpy reference loop (``_mrf_epoch_reference``: one sample at a time,
every weight row renormalized by ``np.linalg.norm`` after every update; ``_fit(X,
compiled=False)`` runs it with numba too). Both give bit-identical weights and winners on the
same seed, because the kernel does the same float64 operations in the same order:

- score: the sequential sum above, starting from 0 (not a BLAS dot product, whose order
  depends on the CPU's kernel);
- winner: first maximum over the (covering) neurons, as ``np.argmax``;
- update: ``w + (alpha h) x`` on the active inputs of the mask (``* m`` is exact);
- norm: ``sqrt(0 + pairwise_sum(w * w))`` over the whole row, the pairwise summation of
  ``np.add.reduce`` rebuilt (``_pairwise_program``: 8 lanes per block of <= 128 values, a
  longer run split at a multiple of 8), on rows stored compactly (``_compact_layout``: only
  the mask's inputs, as vectors of the 8 lanes; outside the mask w = 0 and adding 0 is exact);
- division: ``w / norm`` correctly rounded on every stored slot (see ``_TINY``).

It skips only work whose result it knows: a row the update leaves bit-for-bit the same (gains
below half an ulp) and whose computed norm is exactly 1.0 is neither summed nor divided
(dividing by 1.0 is exact). On the 400-input skin of ``devrobot bench som`` (8 x 8 hexagonal
map, 3 x 3 touches) it does ~5 us per update against ~110 us for the reference loop.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping

import numpy as np
from scipy import sparse
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import check_is_fitted, validate_data

from devrobot.data.synthetic_touch import chip_adjacency, region_of_chip
from devrobot.models.som import HAVE_NUMBA, SOM, grid_adjacency, grid_positions

if HAVE_NUMBA:
    from numba import njit

__all__ = [
    "HAVE_NUMBA",
    "MRFSOM",
    "active_scores",
    "border_adjacency",
    "touches_to_csr",
    "winner_scores",
]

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
    """Dense array or scipy sparse matrix -> canonical CSR float64 (sorted indices, duplicate
    entries summed, explicit zeros dropped)."""
    csr = sparse.csr_matrix(X, dtype=np.float64, copy=True)
    csr.sum_duplicates()
    csr.eliminate_zeros()
    return csr


def _csr_arrays(csr: sparse.csr_matrix) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(indptr, indices, data) as int64, int64, float64 contiguous arrays (one kernel type)."""
    return (
        np.ascontiguousarray(csr.indptr, dtype=np.int64),
        np.ascontiguousarray(csr.indices, dtype=np.int64),
        np.ascontiguousarray(csr.data, dtype=np.float64),
    )


def active_scores(weights: np.ndarray, active: np.ndarray, values: np.ndarray) -> np.ndarray:
    """(n_units,) w_i . x from the active inputs of one sample.

    The one scoring rule of the module (training, ``winner_scores``, and the compiled kernels,
    which do the same operations): a sequential sum over the active inputs in the given
    order, starting from 0, ``s_i = (((0 + w_i,a0 x_a0) + w_i,a1 x_a1) + ...)``, so the result
    does not depend on the BLAS build. Cost: n_units x len(active).
    """
    weights = np.asarray(weights, dtype=np.float64)
    scores = np.zeros(weights.shape[0])
    for a, v in zip(np.asarray(active).tolist(), np.asarray(values, dtype=np.float64).tolist()):
        scores += weights[:, a] * v  # s_i += w_i,a x_a   (winner score, SPEC 6.2)
    return scores


def _restrict(scores: np.ndarray, masks_active: np.ndarray) -> np.ndarray:
    """Scores with -inf for neurons whose mask misses an active input (if any neuron covers)."""
    covering = masks_active.all(axis=-1)
    if not covering.any():
        return scores
    return np.where(covering, scores, -np.inf)


def _scores_numpy(weights, indptr, indices, data, out) -> None:
    """``winner_scores`` row by row with ``active_scores`` (the fallback of ``_scores_kernel``)."""
    for s in range(out.shape[0]):
        lo, hi = indptr[s], indptr[s + 1]
        if hi > lo:
            out[s] = active_scores(weights, indices[lo:hi], data[lo:hi])


def _mrf_epoch_reference(weights, masks, indptr, indices, data, order, alpha, table, strict):
    """One training epoch in numpy, in place: the reference loop (``_mrf_epoch_kernel`` gives
    bit-identical weights). Every update renormalizes every row (``np.linalg.norm``)."""
    mask_f = masks.astype(np.float64)
    for s in order:
        active = indices[indptr[s] : indptr[s + 1]]
        values = data[indptr[s] : indptr[s + 1]]
        if active.size == 0:
            continue  # an empty touch has no winner and teaches nothing
        # i* = argmax_i w_i . x over the active inputs (weights are stored masked)
        scores = active_scores(weights, active, values)
        if strict:
            scores = _restrict(scores, masks[:, active])
        winner = int(np.argmax(scores))
        # w_i <- normalize((w_i + alpha h(i*, i) x) * m_i); only active columns change
        gain = alpha * table[winner]
        weights[:, active] += gain[:, None] * values[None, :]
        weights[:, active] *= mask_f[:, active]
        weights /= np.linalg.norm(weights, axis=1, keepdims=True)


def _pairwise_program(n: int) -> np.ndarray:
    """numpy's pairwise summation tree of n values as a postfix program, (k, 2) int64 rows:
    (lo, length) sums a block of <= 128 values, (-1, -1) adds the two sums before it.

    numpy (``pairwise_sum`` behind ``np.add.reduce``): n <= 128 is one block; a longer run
    splits at n2 = n // 2 rounded down to a multiple of 8 and adds the two halves' sums.
    """
    program: list[tuple[int, int]] = []

    def visit(lo: int, length: int) -> None:
        if length <= 128:
            program.append((lo, length))
            return
        half = length // 2
        half -= half % 8
        visit(lo, half)
        visit(lo + half, length - half)
        program.append((-1, -1))

    visit(0, int(n))
    return np.array(program, dtype=np.int64).reshape(-1, 2)


_LANES = 8  # numpy's pairwise summation: 8 accumulators per block of <= 128 values


def _compact_layout(masks: np.ndarray) -> dict[str, np.ndarray]:
    """The kernel's storage of the weights: per row, only its mask's inputs, laid out so
    that the squared norm is summed in numpy's order, 8 lanes at a time.

    ``np.add.reduce(w * w)`` over a row (``_pairwise_program``) sums every leaf block (lo, n)
    in 8 lanes: lane j = inputs lo + j, lo + j + 8, ... below the last multiple of 8, each
    lane summed in that order; it combines the lanes as ((l0 + l1) + (l2 + l3)) + ((l4 + l5)
    + (l6 + l7)) and then adds the block's remaining inputs (its tail; n < 8: all of them,
    from 0) one by one. Inputs outside the mask hold 0 and adding 0 is exact, so a lane is the
    sum over its masked inputs only. A block is stored as vectors of 8 slots, slot j of
    vector k holding the k-th masked input of lane j (0 where the lane has fewer), so that its
    lane sums are one running vector sum; the vectors of all blocks come first, then the
    masked inputs of every block's tail.

    Keys: ``mask_id`` (n_units,) index of each row's mask among the distinct masks;
    ``slot_of`` (n_masks, n_features) slot of a masked input, -1 outside the mask;
    ``source`` (n_masks, width) input of each slot (-1: a padding zero);
    ``length`` (n_masks,) slots in use; ``bounds`` (n_masks, n_blocks, 4) per leaf block its
    vector slots [0]:[1] and tail slots [2]:[3]; ``block_of`` (n_masks, width) block of each
    vector slot (n_blocks for a tail slot: tails need no lane sums); ``program`` the pairwise
    tree.
    """
    n_features = masks.shape[1]
    program = _pairwise_program(n_features)
    leaves = program[program[:, 0] >= 0].tolist()
    distinct, mask_id = np.unique(masks, axis=0, return_inverse=True)
    n_masks = distinct.shape[0]
    bounds = np.zeros((n_masks, len(leaves), 4), dtype=np.int64)
    sources = []
    for m in range(n_masks):
        vectors: list[int] = []
        tails: list[list[int]] = []
        for b, (lo, n) in enumerate(leaves):
            stop = lo + n - n % _LANES if n >= _LANES else lo
            lanes = [[i for i in range(lo + j, stop, _LANES) if distinct[m, i]] for j in range(8)]
            bounds[m, b, 0] = len(vectors)
            for k in range(max(len(lane) for lane in lanes)):
                vectors += [lane[k] if k < len(lane) else -1 for lane in lanes]
            bounds[m, b, 1] = len(vectors)
            tails.append([i for i in range(stop, lo + n) if distinct[m, i]])
        source = list(vectors)
        for b, tail in enumerate(tails):
            bounds[m, b, 2] = len(source)
            source += tail
            bounds[m, b, 3] = len(source)
        sources.append(source)
    width = max(-(-max(len(src) for src in sources) // _LANES) * _LANES, _LANES)  # >= 8
    source_arr = np.full((n_masks, width), -1, dtype=np.int64)
    slot_of = np.full((n_masks, n_features), -1, dtype=np.int64)
    block_of = np.zeros((n_masks, width), dtype=np.int64)
    for m, src in enumerate(sources):
        source_arr[m, : len(src)] = src
        used = np.flatnonzero(source_arr[m] >= 0)
        slot_of[m, source_arr[m, used]] = used
        for b in range(len(leaves)):
            block_of[m, bounds[m, b, 0] : bounds[m, b, 1]] = b
            block_of[m, bounds[m, b, 2] : bounds[m, b, 3]] = len(leaves)
    return {
        "mask_id": np.ascontiguousarray(mask_id.ravel(), dtype=np.int64),
        "slot_of": slot_of,
        "source": source_arr,
        "length": np.array([len(src) for src in sources], dtype=np.int64),
        "bounds": bounds,
        "block_of": block_of,
        "program": program,
    }


def _combine_plan(program: np.ndarray) -> np.ndarray:
    """The adds of ``_pairwise_program`` as (n_adds, 3) rows (dst, left, right) over a
    scratch of block sums: leaves are 0..n_blocks-1 in order, add i writes n_blocks + i."""
    n_blocks = int(np.sum(program[:, 0] >= 0))
    stack: list[int] = []
    plan = []
    leaf = 0
    for lo, _ in program.tolist():
        if lo >= 0:
            stack.append(leaf)
            leaf += 1
        else:
            right, left = stack.pop(), stack.pop()
            plan.append((n_blocks + len(plan), left, right))
            stack.append(plan[-1][0])
    return np.array(plan, dtype=np.int64).reshape(-1, 3)


# The division w / n of a row by its norm is done with multiplications and fused
# multiply-adds, correctly rounded, so bit-identical to ``w / n`` and ~10 % faster than a
# vector division here (Markstein's theorem: with y = RN(1 / n) and q within 1 ulp of w / n,
# the residual w - n q is exact and RN(q + (w - n q) y) = RN(w / n)). q = RN(w y) can be 1.5
# ulp off, so one such step (2 FMAs) makes it faithful and a second one rounds it. The
# theorem needs nothing to underflow: every value 0 or >= 2^-900 and n in [2^-20, 2^20]. The
# kernel keeps per row a lower bound of its smallest positive value (``floors``: values only
# grow in an update, and RN(v / n) >= RN(floor / n) for v >= floor); a row whose bound falls
# below 2^-900 is scanned, and divided by true division if it does hold such a value. Tests
# check the division against ``/``.
_TINY = 2.0**-900
_NORM_RANGE = (2.0**-20, 2.0**20)

if HAVE_NUMBA:
    from llvmlite import ir as _ir
    from numba.core import cgutils as _cgutils
    from numba.core import types as _types
    from numba.extending import intrinsic as _intrinsic

    _F64 = _ir.DoubleType()
    _V8 = _ir.VectorType(_F64, _LANES)  # the 8 lanes of numpy's pairwise sum as one vector
    _I64 = _ir.IntType(64)

    def _splat(builder, value):
        vector = _ir.Constant(_V8, _ir.Undefined)
        for lane in range(_LANES):
            vector = builder.insert_element(vector, value, _ir.Constant(_ir.IntType(32), lane))
        return vector

    def _element_pointer(context, builder, array_type, array, indices):
        array = context.make_array(array_type)(context, builder, array)
        shape = _cgutils.unpack_tuple(builder, array.shape)
        strides = _cgutils.unpack_tuple(builder, array.strides)
        return _cgutils.get_item_pointer2(
            context, builder, array.data, shape, strides, array_type.layout, indices
        )

    def _block_ir(context, builder, signature, args, divide):
        """IR of ``_block_lanes`` / ``_divide_block_lanes``: one pass over the vectors
        first..stop of compact row u (one block), lanes[u, b] = the sum over its vectors of
        v * v (one vector add per vector, each lane summed in numpy's order). With
        ``divide`` each vector is first replaced by v / n, from y = 1 / n and 4 fused
        multiply-adds (comment above)."""
        compact_t, _, lanes_t = signature.args[:3]
        compact, u, lanes, b, first, stop = args[:6]
        zero_i = _ir.Constant(_I64, 0)
        eight = _ir.Constant(_I64, _LANES)
        row = _element_pointer(context, builder, compact_t, compact, [u, zero_i])
        if divide:
            fma = _cgutils.get_or_insert_function(
                builder.module, _ir.FunctionType(_V8, [_V8, _V8, _V8]), "llvm.fma.v8f64"
            )
            neg_norm = _splat(builder, builder.fneg(args[6]))
            inverse = _splat(builder, args[7])
        zero = _ir.Constant(_V8, [0.0] * _LANES)
        start = builder.block
        head = builder.append_basic_block("block.head")
        body = builder.append_basic_block("block.body")
        done = builder.append_basic_block("block.done")
        builder.branch(head)
        builder.position_at_end(head)
        k = builder.phi(_I64)
        acc = builder.phi(_V8)
        k.add_incoming(first, start)
        acc.add_incoming(zero, start)
        builder.cbranch(builder.icmp_signed("<", k, stop), body, done)
        builder.position_at_end(body)
        pointer = builder.bitcast(builder.gep(row, [k]), _V8.as_pointer())
        v = builder.load(pointer, align=8)
        if divide:
            q = builder.fmul(v, inverse)
            q = builder.call(fma, [builder.call(fma, [neg_norm, q, v]), inverse, q])
            q = builder.call(fma, [builder.call(fma, [neg_norm, q, v]), inverse, q])
            builder.store(q, pointer, align=8)
            v = q
        k.add_incoming(builder.add(k, eight), body)
        acc.add_incoming(builder.fadd(acc, builder.fmul(v, v)), body)
        builder.branch(head)
        builder.position_at_end(done)
        out = _element_pointer(context, builder, lanes_t, lanes, [u, b, zero_i])
        builder.store(acc, builder.bitcast(out, _V8.as_pointer()), align=8)
        return context.get_dummy_value()

    @_intrinsic
    def _block_lanes(typingctx, compact, u, lanes, b, first, stop):  # pragma: no cover
        """lanes[u, b] = lane sums of squares of the vectors compact[u, first:stop]."""
        signature = _types.none(compact, u, lanes, b, first, stop)
        return signature, lambda c, bld, sig, args: _block_ir(c, bld, sig, args, False)

    @_intrinsic
    def _divide_block_lanes(typingctx, compact, u, lanes, b, first, stop, norm, inverse):
        """compact[u, first:stop] /= norm (correctly rounded), then ``_block_lanes``."""  # noqa
        signature = _types.none(compact, u, lanes, b, first, stop, norm, inverse)
        return signature, lambda c, bld, sig, args: _block_ir(c, bld, sig, args, True)

    @njit(cache=True)
    def _smallest(compact, u, length):  # pragma: no cover - compiled
        """The smallest positive value of compact row u (inf if none)."""
        lowest = np.inf
        for k in range(length):
            if compact[u, k] > 0.0 and compact[u, k] < lowest:
                lowest = compact[u, k]
        return lowest

    @njit(cache=True)
    def _mrf_init_kernel(
        compact, lanes, norms, floors, mask_id, bounds, length
    ):  # pragma: no cover
        """Lane sums and smallest positive values of every compact row; norms -1: not known
        yet (the epoch kernel computes them when it first needs them)."""
        for u in range(compact.shape[0]):
            m = mask_id[u]
            for b in range(bounds.shape[1]):
                _block_lanes(compact, u, lanes, b, bounds[m, b, 0], bounds[m, b, 1])
            floors[u] = _smallest(compact, u, length[m])
            norms[u] = -1.0

    @njit(cache=True)
    def _scores_kernel(weights, indptr, indices, data, out):  # pragma: no cover - compiled
        n_units = weights.shape[0]
        for s in range(out.shape[0]):
            for u in range(n_units):
                acc = 0.0
                for p in range(indptr[s], indptr[s + 1]):
                    acc += weights[u, indices[p]] * data[p]  # s_i += w_i,a x_a
                out[s, u] = acc

    @njit(cache=True)
    def _mrf_epoch_kernel(
        compact,
        lanes,
        norms,
        floors,
        mask_id,
        slot_of,
        block_of,
        bounds,
        length,
        plan,
        indptr,
        indices,
        data,
        order,
        alpha,
        table,
        strict,
    ):  # pragma: no cover - compiled
        """One epoch on the compact rows (``_compact_layout``), in place, bit-identical to
        ``_mrf_epoch_reference``; returns -1, or the first row whose norm is not a positive
        finite number (training stops there).

        ``norms[u]``: the norm numpy would compute for row u as it is now (-1: not known
        yet, computed when needed), kept across epochs, so a row that did not change and
        whose norm is exactly 1.0 needs no work: dividing by 1.0 is exact. ``lanes[u, b]``:
        the 8 lane sums of block b. ``floors[u]``: a lower bound of the smallest positive value
        of row u (comment above ``_TINY``).
        """
        n_units = compact.shape[0]
        n_masks = slot_of.shape[0]
        n_blocks = bounds.shape[1]
        max_active = 1
        for s in range(indptr.shape[0] - 1):
            max_active = max(max_active, indptr[s + 1] - indptr[s])
        slots = np.empty((n_masks, max_active), dtype=np.int64)
        covers = np.empty(n_masks, dtype=np.bool_)  # mask m holds every active input
        sees = np.empty(n_masks, dtype=np.bool_)  # mask m holds some active input
        dirty = np.zeros(n_blocks + 1, dtype=np.bool_)  # a vector slot of block b changed
        sums = np.empty(n_blocks + plan.shape[0])
        tree = 0  # plan is one of the usual trees: 1 block (tree 1), 4 quarters (tree 4)
        if n_blocks == 1:
            tree = 1
        elif n_blocks == 4 and plan[0, 1] == 0 and plan[0, 2] == 1 and plan[1, 1] == 2:
            tree = 4 if plan[1, 2] == 3 and plan[2, 1] == 4 and plan[2, 2] == 5 else 0
        for t in range(order.shape[0]):
            lo = indptr[order[t]]
            n_active = indptr[order[t] + 1] - lo
            if n_active == 0:
                continue  # an empty touch has no winner and teaches nothing
            any_covering = False
            for m in range(n_masks):
                covers[m] = True
                sees[m] = False
                for k in range(n_active):
                    slots[m, k] = slot_of[m, indices[lo + k]]
                    if slots[m, k] < 0:
                        covers[m] = False
                    else:
                        sees[m] = True
                any_covering = any_covering or covers[m]
            restrict = strict and any_covering
            # i* = argmax_i w_i . x over the active inputs (first maximum, as np.argmax);
            # inputs outside a mask hold 0 and add exactly 0 to the sum
            best = -1
            best_score = 0.0
            for u in range(n_units):
                m = mask_id[u]
                if restrict and not covers[m]:
                    continue
                acc = 0.0
                for k in range(n_active):
                    if slots[m, k] >= 0:
                        acc += compact[u, slots[m, k]] * data[lo + k]
                if best < 0 or acc > best_score:
                    best = u
                    best_score = acc
            for u in range(n_units):
                m = mask_id[u]
                # w_u <- (w_u + alpha h(i*, u) x) * m_u on the active inputs of its mask
                gain = alpha * table[best, u]
                changed = False
                lowest = np.inf  # the smallest positive new value (a 0 can become tiny)
                for k in range(n_active if sees[m] else 0):
                    slot = slots[m, k]
                    if slot >= 0:  # (branch-free below: whether a weight changes is random)
                        old = compact[u, slot]
                        new = old + gain * data[lo + k]
                        compact[u, slot] = new
                        differs = new != old
                        changed |= differs
                        dirty[block_of[m, slot]] |= differs
                        if old == 0.0 and new > 0.0:  # (rare) a 0 can become tiny
                            lowest = min(lowest, new)
                floors[u] = min(floors[u], lowest)
                if changed:
                    for b in range(n_blocks):
                        if dirty[b]:
                            first, stop = bounds[m, b, 0], bounds[m, b, 1]
                            _block_lanes(compact, u, lanes, b, first, stop)
                            dirty[b] = False
                    dirty[n_blocks] = False
                # ||w_u|| = sqrt(0 + pairwise sum of w_u^2) when the row changed or was divided
                # (written out here: numba's inlining of a helper adds reference counting):
                # per block its lane sums ((l0 + l1) + (l2 + l3)) + ((l4 + l5) + (l6 + l7))
                # and its tail one by one, the blocks added as ``plan``
                if changed or norms[u] < 0.0:
                    for b in range(n_blocks):
                        res = 0.0
                        if bounds[m, b, 1] > bounds[m, b, 0]:
                            res = (
                                (lanes[u, b, 0] + lanes[u, b, 1])
                                + (lanes[u, b, 2] + lanes[u, b, 3])
                            ) + (
                                (lanes[u, b, 4] + lanes[u, b, 5])
                                + (lanes[u, b, 6] + lanes[u, b, 7])
                            )
                        for k in range(bounds[m, b, 2], bounds[m, b, 3]):
                            res += compact[u, k] * compact[u, k]
                        sums[b] = res
                    if tree == 1:
                        total = sums[0]
                    elif tree == 4:
                        total = (sums[0] + sums[1]) + (sums[2] + sums[3])
                    else:
                        top = 0
                        for q in range(plan.shape[0]):
                            top = plan[q, 0]
                            sums[top] = sums[plan[q, 1]] + sums[plan[q, 2]]
                        total = sums[top]
                    norms[u] = np.sqrt(0.0 + total)
                norm = norms[u]
                if norm == 1.0:
                    continue  # w_u / 1.0 == w_u
                if not (norm > 0.0 and norm < np.inf):
                    return u
                # w_u <- w_u / ||w_u|| (its norm is computed when next needed)
                vectors = bounds[m, -1, 1]
                exact = norm >= _NORM_RANGE[0] and norm <= _NORM_RANGE[1]
                if exact and floors[u] < _TINY:
                    floors[u] = _smallest(compact, u, length[m])
                if exact and floors[u] >= _TINY:
                    inverse = 1.0 / norm
                    for b in range(n_blocks):
                        first, stop = bounds[m, b, 0], bounds[m, b, 1]
                        _divide_block_lanes(compact, u, lanes, b, first, stop, norm, inverse)
                    for k in range(vectors, length[m]):
                        compact[u, k] = compact[u, k] / norm
                else:  # true division
                    for k in range(length[m]):
                        compact[u, k] = compact[u, k] / norm
                    for b in range(n_blocks):
                        _block_lanes(compact, u, lanes, b, bounds[m, b, 0], bounds[m, b, 1])
                floors[u] = floors[u] / norm  # RN(v / n) >= RN(floor / n) for every v >= floor
                norms[u] = -1.0
        return -1


def winner_scores(weights: np.ndarray, X) -> np.ndarray:
    """(n_samples, n_units) scores w_i . x from the active inputs only (see module doc).

    ``X``: dense (n_samples, n_features) or scipy sparse (e.g. from ``touches_to_csr``); the
    same touches give identical scores in either form, with or without numba.
    """
    weights = np.ascontiguousarray(weights, dtype=np.float64)
    csr = _as_csr(X)
    if csr.shape[1] != weights.shape[1]:
        raise ValueError(f"X has {csr.shape[1]} features, weights {weights.shape[1]}")
    out = np.zeros((csr.shape[0], weights.shape[0]))
    (_scores_kernel if HAVE_NUMBA else _scores_numpy)(weights, *_csr_arrays(csr), out)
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
    def fit(self, X, y=None, progress=None):
        """Build the masks, initialize the weights and train for ``epochs``; returns self.

        ``progress``: optional callable, called as ``progress(epoch, epochs)`` after each
        epoch (epoch = 1..epochs), between the kernel calls, never inside the sample loop; it
        does not change the result. Training runs compiled when numba is there (module doc).
        """
        from devrobot.progress import current

        return self._fit(X, current(progress), compiled=HAVE_NUMBA)

    def _fit(self, X, progress=None, compiled=True):
        """``fit`` with the loop chosen: ``compiled=True`` the numba kernel (needs numba),
        False the numpy reference loop. Both give bit-identical weights."""
        if progress is not None and not callable(progress):
            raise TypeError(
                f"progress must be a callable (epoch, epochs) or None, got {progress!r}"
            )
        if compiled and not HAVE_NUMBA:
            raise RuntimeError("compiled=True needs numba, which is not importable")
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
        indptr, indices, data = _csr_arrays(X_csr)
        strict = bool(self.strict_masks)
        if compiled:
            layout = _compact_layout(masks)
            mask_id, bounds, length = layout["mask_id"], layout["bounds"], layout["length"]
            rows = np.arange(n_units)[:, None]
            source = layout["source"][mask_id]  # (n_units, width) input of each slot
            used = source >= 0
            compact = np.where(used, weights[rows, np.maximum(source, 0)], 0.0)
            lanes = np.zeros((n_units, bounds.shape[1], _LANES))
            norms = np.zeros(n_units)
            floors = np.zeros(n_units)
            state = (compact, lanes, norms, floors)  # changed in place, epoch after epoch
            kernel_layout = (mask_id, layout["slot_of"], layout["block_of"], bounds, length,
                             _combine_plan(layout["program"]))  # fmt: skip
            _mrf_init_kernel(*state, mask_id, bounds, length)
        for epoch in range(self.epochs):
            table = np.ascontiguousarray(helper._neighbourhood_table(sigmas[epoch]))
            alpha = float(alphas[epoch])
            order = rng.permutation(X_csr.shape[0])
            if compiled:
                failed = _mrf_epoch_kernel(*state, *kernel_layout, indptr, indices, data, order,
                                           alpha, table, strict)  # fmt: skip
            else:
                _mrf_epoch_reference(weights, masks, indptr, indices, data, order, alpha, table,
                                     strict)  # fmt: skip
                bad = ~np.isfinite(weights).all(axis=1)
                failed = int(np.argmax(bad)) if bad.any() else -1
            if failed >= 0:
                raise ValueError(
                    f"MRF-SOM training diverged in epoch {epoch + 1}: weight row {failed} has no "
                    "finite positive norm (inputs too large?)"
                )
            if progress is not None:
                progress(epoch + 1, self.epochs)
        if compiled:
            weights = np.zeros((n_units, n_features))
            weights[np.broadcast_to(rows, source.shape)[used], source[used]] = compact[used]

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
