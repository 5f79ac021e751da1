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
