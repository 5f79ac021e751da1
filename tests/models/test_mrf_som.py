"""MRF-SOM (SPEC 6.2) and the synthetic touch generator it trains on."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import sparse

from devrobot.data.synthetic_touch import (
    chip_adjacency,
    chip_islands,
    chip_patches,
    region_of_chip,
    synthetic_touches,
)
from devrobot.icub import CHIP_SLOTS
from devrobot.models.mrf_som import (
    HAVE_NUMBA,
    MRFSOM,
    _neuron_blocks,
    active_scores,
    touches_to_csr,
    winner_scores,
)

PARTS = [("forearm", "quadrants"), ("hand", "fingers_palm")]


@pytest.fixture(scope="module")
def fitted():
    return {
        kind: MRFSOM(regions=regions, epochs=30, random_state=0).fit(synthetic_touches(kind))
        for kind, regions in PARTS
    }


# ------------------------------------------------------------------ synthetic touches
@pytest.mark.parametrize("kind", ["forearm", "hand"])
def test_touches_cover_every_chip_and_size_one_is_identity(kind):
    n_chips = len(CHIP_SLOTS[kind])
    single = synthetic_touches(kind, sizes=(1,))
    assert single.dtype == np.uint8 and single.shape == (n_chips, n_chips)
    assert np.array_equal(single, np.eye(n_chips, dtype=np.uint8))
    touches = synthetic_touches(kind)
    assert touches.sum(axis=0).min() >= 1
    assert len(np.unique(touches, axis=0)) == len(touches)  # deduplicated


@pytest.mark.parametrize("kind", ["forearm", "hand"])
def test_patch_counts(kind):
    adjacency = chip_adjacency(kind)
    assert np.array_equal(adjacency, adjacency.T) and not adjacency.diagonal().any()
    n_edges = int(adjacency.sum()) // 2
    # size 2: one patch per neighbour pair; size 3: paths a-b-c plus triangles counted once
    assert len(chip_patches(kind, 2)) == n_edges
    degree = adjacency.sum(axis=1)
    n_triangles = int(np.trace(np.linalg.matrix_power(adjacency.astype(int), 3))) // 6
    paths = int(np.sum(degree * (degree - 1) // 2)) - 3 * n_triangles
    assert len(chip_patches(kind, 3)) == paths + n_triangles
    n = len(synthetic_touches(kind))
    assert n == len(CHIP_SLOTS[kind]) + n_edges + paths + n_triangles
    for size in (1, 2, 3):
        rows = synthetic_touches(kind, sizes=(size,))
        assert np.all(rows.sum(axis=1) == size)


def test_hand_counts_and_fingertips_are_islands():
    # palm: 2 x 2 block, 4 side pairs -> 4 pairs and 4 L-shaped triples; fingertips alone
    assert [len(chip_patches("hand", s)) for s in (1, 2, 3)] == [9, 4, 4]
    islands = chip_islands("hand")
    touches = synthetic_touches("hand", sizes=(1, 2, 3, 4))
    for row in touches:
        active = np.flatnonzero(row)
        fingertips = active[active < 5]
        assert len(fingertips) == 0 or len(active) == 1  # never spans two fingers nor the palm
        assert len(set(islands[active])) == 1


def test_forearm_neighbours_are_near_and_every_chip_has_some():
    adjacency = chip_adjacency("forearm")
    assert adjacency.sum(axis=1).min() >= 2


def test_regions():
    hand = region_of_chip("hand")
    assert hand == ["fingers"] * 5 + ["palm"] * 4
    forearm = region_of_chip("forearm")
    assert len(forearm) == 23 and set(forearm) == {f"quadrant_{q}" for q in range(4)}
    counts = sorted(forearm.count(f"quadrant_{q}") for q in range(4))
    assert counts == [5, 6, 6, 6]


def test_shuffle_keeps_rows():
    plain = synthetic_touches("forearm")
    shuffled = synthetic_touches("forearm", rng=3)
    assert not np.array_equal(plain, shuffled)
    assert np.array_equal(np.unique(plain, axis=0), np.unique(shuffled, axis=0))


# ------------------------------------------------------------------ MRF-SOM
@pytest.mark.parametrize("kind, regions", PARTS)
def test_winners_stay_inside_masks(fitted, kind, regions):
    model = fitted[kind]
    touches = synthetic_touches(kind)
    winners = model.predict(touches)
    for row, winner in zip(touches, winners):
        assert model.masks_[winner, row.astype(bool)].all()
    assert model.covers(touches).all()
    # forearm: touches of one quadrant are mostly won by that quadrant's block (the overlap
    # lets a neighbouring block that covers them win a few); hand: fingertips can only be won
    # by the fingers block, the distal palm chips (seen by both blocks) by either
    labels = np.array(region_of_chip(kind))
    if kind == "forearm":
        own = []
        for row, winner in zip(touches, winners):
            names = set(labels[row.astype(bool)])
            if len(names) == 1:
                own.append(model.region_names_[model.neuron_region_[winner]] in names)
        assert np.mean(own) >= 0.9
    else:
        tips = model.predict(np.eye(9)[:5])
        assert all(model.region_names_[model.neuron_region_[w]] == "fingers" for w in tips)
        back = model.predict(np.eye(9)[7:])  # proximal palm chips: palm block only
        assert all(model.region_names_[model.neuron_region_[w]] == "palm" for w in back)


def test_masks_shape_and_overlap(fitted):
    forearm = fitted["forearm"]
    assert forearm.weights_.shape == (108, 23) and forearm.masks_.shape == (108, 23)
    assert forearm.n_features_in_ == 23
    # weights live on the masks and have unit norm
    assert np.all(forearm.weights_[~forearm.masks_] == 0)
    np.testing.assert_allclose(np.linalg.norm(forearm.weights_, axis=1), 1.0)
    adjacency = chip_adjacency("forearm")
    for r, inputs in enumerate(forearm.region_inputs_):
        field = forearm.masks_[forearm.neuron_region_ == r][0]
        expected = np.zeros(23, dtype=bool)
        expected[inputs] = True
        expected |= adjacency[inputs].any(axis=0)
        assert np.array_equal(field, expected)
        assert field.sum() > len(inputs)  # overlap at the borders
    hand = fitted["hand"]
    assert hand.masks_.shape == (49, 9)
    fingers = hand.masks_[hand.neuron_region_ == hand.region_names_.index("fingers")][0]
    palm = hand.masks_[hand.neuron_region_ == hand.region_names_.index("palm")][0]
    assert fingers[:5].all() and fingers[5:7].all() and not fingers[7:].any()
    assert palm[5:].all() and not palm[:5].any()
    disjoint = MRFSOM(regions="fingers_palm", overlap=0, epochs=1, random_state=0)
    disjoint.fit(synthetic_touches("hand"))
    assert not (disjoint.masks_[:, :5].any(axis=1) & disjoint.masks_[:, 5:].any(axis=1)).any()


def test_blocks_partition_the_map():
    blocks = _neuron_blocks((12, 9), 4)
    units = np.concatenate(blocks)
    assert sorted(units.tolist()) == list(range(108))
    # snake order: consecutive blocks (cyclically, for 2 x 2) share a border
    assert [len(b) for b in blocks] == [30, 24, 24, 30]


def test_topography_neighbouring_chips_have_nearby_winners(fitted):
    model = fitted["forearm"]
    winners = model.predict(np.eye(23))
    positions = model.grid_positions_[winners]
    distance = np.linalg.norm(positions[:, None] - positions[None], axis=-1)
    adjacency = chip_adjacency("forearm")
    far = ~adjacency & ~np.eye(23, dtype=bool)
    assert distance[adjacency].mean() < 0.75 * distance[far].mean()


def test_deterministic_for_fixed_random_state():
    touches = synthetic_touches("hand")
    a = MRFSOM(regions="fingers_palm", epochs=10, random_state=7).fit(touches)
    b = MRFSOM(regions="fingers_palm", epochs=10, random_state=7).fit(touches)
    c = MRFSOM(regions="fingers_palm", epochs=10, random_state=8).fit(touches)
    assert np.array_equal(a.weights_, b.weights_)
    assert not np.array_equal(a.weights_, c.weights_)


def test_scores_from_dense_sparse_and_indices_agree(fitted):
    model = fitted["forearm"]
    touches = synthetic_touches("forearm")
    active = [np.flatnonzero(row) for row in touches]
    dense = winner_scores(model.weights_, touches)
    from_indices = winner_scores(model.weights_, touches_to_csr(active, 23))
    from_sparse = winner_scores(model.weights_, sparse.csr_matrix(touches))
    assert np.array_equal(dense, from_indices) and np.array_equal(dense, from_sparse)
    for s in (0, 50, 150):
        row = active_scores(model.weights_, active[s], np.ones(len(active[s])))
        np.testing.assert_allclose(row, model.weights_[:, active[s]].sum(axis=1))
        np.testing.assert_allclose(row, model.weights_ @ touches[s])
    np.testing.assert_array_equal(model.transform(touches), dense)
    np.testing.assert_array_equal(model.predict(sparse.csr_matrix(touches)), model.predict(touches))


def test_scoring_visits_only_active_inputs():
    rng = np.random.default_rng(0)
    weights = rng.random((6, 10))
    poisoned = weights.copy()
    poisoned[:, [1, 3, 5, 7, 9]] = np.nan  # never read for touches of even inputs only
    touches = touches_to_csr([[0, 2], [4], [6, 8, 2]], 10)
    scores = winner_scores(poisoned, touches)
    assert np.isfinite(scores).all()
    np.testing.assert_allclose(scores, winner_scores(weights, touches.toarray()))


def test_plain_rule_and_custom_regions():
    touches = synthetic_touches("hand")
    plain = MRFSOM(regions="fingers_palm", epochs=10, strict_masks=False, random_state=0)
    assert plain.fit(touches).predict(touches).shape == (len(touches),)
    custom = MRFSOM(grid=(4, 4), regions={"a": range(5), "b": range(5, 9)}, epochs=10,
                    random_state=0).fit(touches)  # fmt: skip
    # co-activation graph: palm chips only touch palm chips, so no overlap with the fingertips
    assert not (custom.masks_[:, :5].any(axis=1) & custom.masks_[:, 5:].any(axis=1)).any()
    assert custom.covers(touches).all()


def test_invalid_inputs():
    with pytest.raises(ValueError):
        MRFSOM(regions="quadrants", epochs=1).fit(synthetic_touches("hand"))
    with pytest.raises(ValueError):
        MRFSOM(regions="nope", epochs=1).fit(synthetic_touches("hand"))
    with pytest.raises(ValueError):
        MRFSOM(regions={"a": [0]}, epochs=1).fit(synthetic_touches("hand"))  # no grid
    with pytest.raises(ValueError):
        MRFSOM(regions="fingers_palm", epochs=1).fit(-synthetic_touches("hand").astype(float))
    with pytest.raises(ValueError):
        synthetic_touches("foot")


# ------------------------------------------------------------------ compiled training kernel
def _grid_skin(side: int, n: int, seed: int, touch: int = 3, values: str = "binary"):
    """n random touch x touch squares on a side x side taxel grid (CSR), its 4 quadrant
    regions and its 8-neighbour taxel graph; ``values="graded"``: activations in (0, 2]."""
    rng = np.random.default_rng(seed)
    r = rng.integers(0, side - touch + 1, n)
    c = rng.integers(0, side - touch + 1, n)
    dr, dc = np.divmod(np.arange(touch * touch), touch)
    cols = ((r[:, None] + dr) * side + c[:, None] + dc).ravel()
    data = np.ones(cols.size) if values == "binary" else rng.uniform(0.05, 2.0, cols.size)
    X = sparse.csr_matrix((data, cols, np.arange(0, cols.size + 1, touch * touch)),
                          shape=(n, side * side))  # fmt: skip
    g = np.arange(side * side).reshape(side, side)
    h = side // 2
    regions = {"a": g[:h, :h].ravel(), "b": g[:h, h:].ravel(), "c": g[h:, h:].ravel(),
               "d": g[h:, :h].ravel()}  # fmt: skip
    i, j = np.divmod(np.arange(side * side), side)
    adjacency = (np.abs(i[:, None] - i[None]) <= 1) & (np.abs(j[:, None] - j[None]) <= 1)
    np.fill_diagonal(adjacency, False)
    return X, regions, adjacency


def _both(X, **params):
    """(compiled, reference) fits of the same estimator on the same data."""
    compiled = MRFSOM(**params)._fit(X, compiled=True)
    reference = MRFSOM(**params)._fit(X, compiled=False)
    return compiled, reference


def _assert_identical(compiled, reference, X):
    assert np.array_equal(compiled.weights_, reference.weights_)  # bit for bit
    assert np.array_equal(compiled.predict(X), reference.predict(X))
    assert np.array_equal(compiled.masks_, reference.masks_)


needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not importable")


@needs_numba
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("topology", ["rectangular", "hexagonal"])
@pytest.mark.parametrize("kind, regions", PARTS)
def test_compiled_kernel_is_bit_identical_to_the_reference_loop(kind, regions, topology, seed):
    touches = synthetic_touches(kind, sizes=(1, 2, 3, 4))
    for X in (touches, sparse.csr_matrix(touches)):  # dense and sparse input
        compiled, reference = _both(X, regions=regions, topology=topology, epochs=6,
                                    random_state=seed)  # fmt: skip
        _assert_identical(compiled, reference, touches)


@needs_numba
@pytest.mark.parametrize(
    "side, topology, options",
    [
        (20, "hexagonal", {}),  # 400 inputs: 4 pairwise blocks, no tails
        (11, "rectangular", {"neighborhood": "discrete"}),  # 121 inputs: one block, a tail
        (13, "hexagonal", {"strict_masks": False, "schedule": "linear"}),  # 169: 2 blocks
    ],
)
def test_compiled_kernel_on_taxel_grids(side, topology, options):
    X, regions, adjacency = _grid_skin(side, 400, seed=side)
    compiled, reference = _both(X, grid=(6, 6), regions=regions, adjacency=adjacency,
                                topology=topology, epochs=3, random_state=4, **options)  # fmt: skip
    _assert_identical(compiled, reference, X)
    # graded (non-binary) activations, dense input
    Xg, _, _ = _grid_skin(side, 300, seed=side + 1, values="graded")
    compiled, reference = _both(Xg.toarray(), grid=(6, 6), regions=regions, adjacency=adjacency,
                                topology=topology, epochs=2, random_state=5, **options)  # fmt: skip
    _assert_identical(compiled, reference, Xg)


@needs_numba
@pytest.mark.parametrize("n_features", [5, 9, 23, 130])
def test_compiled_kernel_any_width(n_features):
    # random sparse activations, two overlapping regions, some inputs never active
    rng = np.random.default_rng(n_features)
    X = (rng.random((150, n_features)) < 3.0 / n_features) * rng.uniform(
        0.1, 1.0, (150, n_features)
    )
    X[:, -1] = 0.0
    half = n_features // 2
    regions = {"low": range(0, half + 1), "high": range(half, n_features)}
    compiled, reference = _both(X, grid=(3, 4), regions=regions, overlap=0, epochs=4,
                                random_state=1)  # fmt: skip
    _assert_identical(compiled, reference, X)


@needs_numba
def test_multiply_add_division_is_correctly_rounded():
    from numba import njit

    from devrobot.models.mrf_som import _divide_block_lanes

    @njit
    def divide(rows, norms, lanes):
        for u in range(rows.shape[0]):
            _divide_block_lanes(rows, u, lanes, 0, 0, rows.shape[1], norms[u], 1.0 / norms[u])

    rng = np.random.default_rng(0)
    rows = rng.random((4000, 64)) * 2.0 ** rng.integers(-40, 3, (4000, 64))
    rows[::7] = np.nextafter(1.0, 0.0) * 2.0 ** rng.integers(-5, 5, (1, 64))  # just below 2^k
    norms = np.concatenate([
        1.0 + rng.integers(-8, 9, 2000) * 2.0**-52,  # a few ulps from 1 (the usual case)
        rng.uniform(0.5, 4.0, 1000), 2.0 ** rng.uniform(-19, 19, 1000),
    ])  # fmt: skip
    expected = rows / norms[:, None]
    got = rows.copy()
    divide(got, norms, np.zeros((4000, 1, 8)))
    assert np.array_equal(got, expected)


@needs_numba
def test_rows_with_tiny_values_use_true_division():
    # weights near 2^-1000 (far below the multiply-add division's range): one epoch of the
    # kernel from such a state equals the reference loop from the same state
    from devrobot.models import mrf_som

    X, regions, adjacency = _grid_skin(8, 60, seed=3)
    model = MRFSOM(grid=(4, 4), regions=regions, adjacency=adjacency, epochs=1, random_state=0)
    model._fit(X, compiled=False)
    weights = model.weights_.copy()
    weights[model.masks_ & (np.arange(64) % 5 == 0)] = 2.0**-1000
    weights /= np.linalg.norm(weights, axis=1, keepdims=True)
    csr = mrf_som._as_csr(X)
    indptr, indices, data = mrf_som._csr_arrays(csr)
    order = np.random.default_rng(1).permutation(csr.shape[0])
    table = MRFSOM(grid=(4, 4))._som_helper()._neighbourhood_table(1.0)
    reference = weights.copy()
    mrf_som._mrf_epoch_reference(reference, model.masks_, indptr, indices, data, order, 0.3,
                                 table, True)  # fmt: skip
    layout = mrf_som._compact_layout(model.masks_)
    source = layout["source"][layout["mask_id"]]
    used = source >= 0
    rows = np.arange(16)[:, None]
    compact = np.where(used, weights[rows, np.maximum(source, 0)], 0.0)
    lanes = np.zeros((16, layout["bounds"].shape[1], 8))
    norms, floors = np.zeros(16), np.zeros(16)
    mrf_som._mrf_init_kernel(compact, lanes, norms, floors, layout["mask_id"], layout["bounds"],
                             layout["length"])  # fmt: skip
    assert (floors < mrf_som._TINY).any()  # below the multiply-add division's range
    failed = mrf_som._mrf_epoch_kernel(
        compact, lanes, norms, floors, layout["mask_id"], layout["slot_of"], layout["block_of"],
        layout["bounds"], layout["length"], mrf_som._combine_plan(layout["program"]), indptr,
        indices, data, order, 0.3, table, True,
    )  # fmt: skip
    assert failed == -1
    got = np.zeros_like(weights)
    got[np.broadcast_to(rows, source.shape)[used], source[used]] = compact[used]
    assert np.array_equal(got, reference)


def test_pairwise_program_matches_numpy_sums():
    from devrobot.models.mrf_som import _combine_plan, _pairwise_program

    rng = np.random.default_rng(0)
    for n in (1, 7, 8, 9, 23, 128, 129, 300, 400, 1000, 5000):
        program = _pairwise_program(n)
        leaves = program[program[:, 0] >= 0]
        assert leaves[:, 1].sum() == n and (leaves[:, 1] <= 128).all()
        x = rng.random(n) * (rng.random(n) < 0.5)
        sums = []
        for lo, length in leaves:  # numpy's block sum: 8 lanes, combined, then the tail
            block = x[lo : lo + length]
            if length < 8:
                total = 0.0
                for v in block:
                    total += v
            else:
                lanes = list(block[:8])
                stop = length - length % 8
                for i in range(8, stop, 8):
                    lanes = [lanes[j] + block[i + j] for j in range(8)]
                total = ((lanes[0] + lanes[1]) + (lanes[2] + lanes[3])) + (
                    (lanes[4] + lanes[5]) + (lanes[6] + lanes[7])
                )
                for v in block[stop:]:
                    total += v
            sums.append(total)
        for dst, left, right in _combine_plan(program):
            sums.append(sums[left] + sums[right])
            assert dst == len(sums) - 1
        assert sums[-1] == np.add.reduce(x)  # bit for bit


def test_progress_hook_per_epoch_and_result_unchanged():
    touches = synthetic_touches("hand")
    calls = []
    with_hook = MRFSOM(regions="fingers_palm", epochs=4, random_state=3).fit(
        touches, progress=lambda epoch, epochs: calls.append((epoch, epochs))
    )
    without = MRFSOM(regions="fingers_palm", epochs=4, random_state=3).fit(touches)
    assert calls == [(1, 4), (2, 4), (3, 4), (4, 4)]
    assert np.array_equal(with_hook.weights_, without.weights_)
    with pytest.raises(TypeError, match="progress"):
        MRFSOM(regions="fingers_palm", epochs=1).fit(touches, progress="yes")


def test_parameters_and_model_file_unchanged(tmp_path):
    from devrobot.models import load_model, save_model

    # the constructor's parameters (and so the model file's "params") are the same as before
    assert set(MRFSOM().get_params()) == {
        "grid", "regions", "overlap", "adjacency", "topology", "neighborhood", "alpha_start",
        "alpha_end", "sigma_start", "sigma_end", "schedule", "epochs", "strict_masks",
        "random_state",
    }  # fmt: skip
    touches = synthetic_touches("forearm")
    model = MRFSOM(regions="quadrants", grid=(4, 3), epochs=3, random_state=0).fit(touches)
    path = save_model(tmp_path / "mrf.npz", model, {"seed": 0})
    loaded, metadata = load_model(path, MRFSOM)
    assert metadata["seed"] == 0
    assert np.array_equal(loaded.weights_, model.weights_)
    assert np.array_equal(loaded.predict(touches), model.predict(touches))
    assert loaded.region_names_ == model.region_names_


def test_reference_scores_are_the_blas_product_up_to_rounding():
    rng = np.random.default_rng(5)
    weights = rng.random((30, 40))
    active = np.array([3, 7, 8, 20, 39])
    values = rng.random(5)
    np.testing.assert_allclose(active_scores(weights, active, values),
                               weights[:, active] @ values, rtol=1e-14)  # fmt: skip
    expected = np.zeros(30)
    for a, v in zip(active, values):
        expected = expected + weights[:, a] * v
    assert np.array_equal(active_scores(weights, active, values), expected)


def test_duplicate_sparse_entries_are_summed():
    X = sparse.csr_matrix((np.array([0.5, 0.5, 1.0]), np.array([2, 2, 4]), np.array([0, 2, 3])),
                          shape=(2, 9))  # fmt: skip
    model = MRFSOM(regions="fingers_palm", epochs=2, random_state=0).fit(synthetic_touches("hand"))
    np.testing.assert_array_equal(model.transform(X), model.transform(X.toarray()))
