"""The haptic chain of seed 000: shapes and neuron counts, the STM, the reused SOM, the model
directory round trip, the population code and the separation scores."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from devrobot.config import TMPSOMChainSettings
from devrobot.models.haptic_chain import (
    HapticChain,
    classify_by_region,
    explorations_from_frame,
    loo_placed,
    population_code,
    scaled_settings,
    separated,
    separation_score,
)
from devrobot.models.persist import ModelFileError
from devrobot.models.som import SOM
from devrobot.models.tmpsom import TMPSOM, arbor
from devrobot.pipeline.haptic_synthetic import synthetic_frame


@pytest.fixture(scope="module")
def data():
    return explorations_from_frame(synthetic_frame(explorations=3, seed=1))


@pytest.fixture(scope="module")
def chain(data):
    settings = replace(TMPSOMChainSettings(), iterations=300, som_samples=200, som_epochs=4)
    return HapticChain(settings, seed=2).fit(data)


def test_explorations_group_the_grasps(data):
    assert len(data) == 18 and data.joints.shape == (162, 6) and data.pressure.shape == (162, 45)
    assert np.bincount(data.index).tolist() == [9] * 18
    assert data.objects.tolist()[:4] == ["boccia"] * 3 + ["boule"]
    assert data.subset([4, 0]).objects.tolist() == ["boule", "boccia"]


def test_frame_errors_name_the_source():
    frame = synthetic_frame(explorations=1, seed=0)
    with pytest.raises(ValueError, match="here.parquet: not a haptic dataset: missing columns"):
        explorations_from_frame(frame.drop(columns=["wrist_deg"]), "here.parquet")
    bad = frame.copy()
    bad.loc[3, "lift_m"] = np.nan
    with pytest.raises(ValueError, match="row 3 holds a non-finite value"):
        explorations_from_frame(bad, "here.parquet")
    mixed = frame.copy()
    mixed.loc[mixed["exploration"] == 1, "exploration"] = 0
    with pytest.raises(ValueError, match="more than one object"):
        explorations_from_frame(mixed, "here.parquet")


def test_population_code():
    code = population_code([0.0, 5.0, 10.0, 20.0], 0.0, 10.0, 3)
    assert code.shape == (4, 3)
    assert np.allclose(code[0], np.exp(-np.array([0.0, 25.0, 100.0]) / 50.0))
    assert np.argmax(code[1]) == 1 and np.allclose(code[3], code[2])  # clipped to the range


def test_chain_shapes_neuron_counts_and_the_reused_som(chain, data):
    assert chain.n_neurons == (25, 90, 1058, 225)
    m1, m2, m3 = chain.maps
    assert all(isinstance(m, TMPSOM) for m in chain.maps)
    assert (m1.shape, m1.n_a, m1.n_b) == ((5, 5), 5, 5)  # wrist, lift codes
    assert (m2.shape, m2.n_a, m2.n_b) == ((10, 9), 25, 24)  # map1 output, 6 joints x 4
    assert (m3.shape, m3.n_a, m3.n_b) == ((46, 23), 90, 45)  # map2 output, 45 pressures
    assert type(chain.som) is SOM and chain.som.weights_.shape == (225, 1058)
    assert all(m.iterations_done_ == 300 for m in chain.maps)
    # the STM sums map3's activity over each exploration's grasps
    stm = chain.stm(data)
    grasps = chain.grasp_activity(data)
    assert stm.shape == (18, 1058)
    assert np.allclose(stm[5], grasps[data.index == 5].sum(axis=0))
    assert chain.winners(data).shape == (18, 2)


def test_scaled_settings_keep_the_side_ratios():
    s = scaled_settings(TMPSOMChainSettings(), 2.0)
    assert (s.map1, s.map2, s.map3) == ((10, 10), (20, 18), (92, 46))


def test_model_directory_round_trip(chain, data, tmp_path):
    chain.save(tmp_path / "m")
    again = HapticChain.load(tmp_path / "m")
    assert again.settings == chain.settings and again.n_neurons == chain.n_neurons
    for a, b in zip(chain.maps, again.maps):
        assert np.array_equal(a.weights_a_, b.weights_a_)
        assert np.array_equal(a.weights_b_, b.weights_b_)
    assert np.array_equal(again.stm(data), chain.stm(data))
    assert np.array_equal(again.winners(data), chain.winners(data))
    assert again.classify(data).tolist() == chain.classify(data).tolist()
    (tmp_path / "m" / "chain.json").write_text("{}")
    with pytest.raises(ModelFileError, match="chain.json: not a T-MPSOM chain file"):
        HapticChain.load(tmp_path / "m")
    with pytest.raises(ModelFileError, match="missing"):
        HapticChain.load(tmp_path / "nothing")


def test_training_is_reproducible_from_the_seed(data):
    settings = replace(TMPSOMChainSettings(), iterations=50, som_samples=40, som_epochs=2,
                       map3=(10, 5))  # fmt: skip
    one, two = (HapticChain(settings, seed=7).fit(data) for _ in range(2))
    assert np.array_equal(one.maps[2].weights_b_, two.maps[2].weights_b_)
    assert np.array_equal(one.som.weights_, two.som.weights_)
    other = HapticChain(settings, seed=8).fit(data)
    assert not np.array_equal(one.maps[2].weights_b_, other.maps[2].weights_b_)


def test_separation_scores_on_hand_made_maps():
    positions = np.array([[0, 0], [0, 1], [5, 5], [5, 6], [9, 0], [9, 0]], dtype=float)
    labels = ["a", "a", "b", "b", "c", "d"]  # c and d share a unit: both misplaced
    assert loo_placed(positions, labels).tolist() == [True, True, True, True, False, False]
    assert separated(positions, labels) == (2, ["a", "b"])
    assert separated(positions, ["a", "a", "b", "b", "c", "c"]) == (3, ["a", "b", "c"])
    # a tie between a same-label and an other-label neighbour counts as misplaced
    tie = np.array([[0, 0], [0, 1], [0, -1]], dtype=float)
    assert loo_placed(tie, ["a", "a", "b"]).tolist() == [False, True, False]
    assert separation_score(positions, ["a", "a", "b", "b", "c", "c"]) > 0.8
    assert separation_score(np.zeros((4, 2)), ["a", "a", "b", "b"]) == 0.0
    # held-out: the nearest training winner's label; ties by count, then training order
    ref = np.array([[0, 0], [0, 4], [0, 4], [9, 9]], dtype=float)
    new = np.array([[0, 1], [0, 3], [0, 2], [8, 8]], dtype=float)
    assert classify_by_region(ref, ["a", "b", "b", "c"], new).tolist() == ["a", "b", "b", "c"]
    assert classify_by_region(ref, ["a", "b", "a", "c"], new[2:3]).tolist() == ["a"]


# --- what a map passes on (issue 12) ------------------------------------------------------------
def test_pool_axis_orders_a_maps_output_for_the_next_arbor():
    x = np.arange(6.0).reshape(2, 3)  # 2 rows (over input a) x 3 cols (over input b)
    by_a = HapticChain(replace(TMPSOMChainSettings(), pool_axis="a", softmax="none"))
    by_b = HapticChain(replace(TMPSOMChainSettings(), pool_axis="b", softmax="none"))
    assert by_a._as_input(x).tolist() == [0, 3, 1, 4, 2, 5]  # rows are the fast index
    assert by_b._as_input(x).tolist() == [0, 1, 2, 3, 4, 5]  # row-major
    batch = np.stack([x, 10 * x])
    assert by_a._as_input(batch).tolist() == [[0, 3, 1, 4, 2, 5], [0, 30, 10, 40, 20, 50]]


def test_pooling_along_the_earlier_input_keeps_the_added_modality():
    # a map output u (x) v: the rows (input a) uniform, the cols (the added input b) carry
    # the difference between two grasps; the next map's arbor pools ~2 neighbouring inputs
    u = np.ones(4)
    v1, v2 = np.array([1.0, 0, 1, 0]), np.array([0, 1.0, 0, 1])
    pool = arbor(8, 16, 0.5)  # 8 rows over 16 inputs, as map3's 46 over map2's 90

    def pooled_cosine(axis):
        chain = HapticChain(replace(TMPSOMChainSettings(), pool_axis=axis, softmax="none"))
        p1, p2 = (pool @ chain._as_input(np.outer(u, v)) for v in (v1, v2))
        return float(p1 @ p2 / np.linalg.norm(p1) / np.linalg.norm(p2))

    assert pooled_cosine("b") > 0.9  # row-major: the arbor averages neighbouring columns
    assert pooled_cosine("a") < 0.3  # rows fast: the columns stay apart


def test_softmax_of_the_additive_variant_by_hand():
    x = np.array([[0.0, 1.0], [2.0, 3.0]])
    # z = (x - 1.5) / sqrt(1.25) = -1.342, -0.447, 0.447, 1.342; exp: 0.2614 0.6394 1.5639
    # 3.8254, sum 6.2901
    expected = np.array([[0.04156, 0.10165], [0.24863, 0.60816]])
    add = HapticChain(replace(TMPSOMChainSettings(), variant="additive", softmax_tau=1.0))
    np.testing.assert_allclose(add._passed(x), expected, rtol=1e-3)
    assert add._passed(np.stack([x, x + 5])).sum(axis=(1, 2)) == pytest.approx([1, 1])
    hot = HapticChain(replace(TMPSOMChainSettings(), variant="additive", softmax_tau=0.5))
    assert hot._passed(x)[1, 1] / hot._passed(x)[1, 0] == pytest.approx(
        np.exp(1 / np.sqrt(1.25) / 0.5)
    )
    mul = HapticChain(replace(TMPSOMChainSettings(), variant="multiplicative"))
    assert mul._passed(x) is x  # softmax "additive": the product is passed as it is
    both = HapticChain(
        replace(TMPSOMChainSettings(), variant="multiplicative", softmax="both", softmax_tau=1.0)
    )
    np.testing.assert_allclose(both._passed(x), expected, rtol=1e-3)


def test_a_version_1_model_directory_loads_with_its_own_order(chain, data, tmp_path):
    import json

    directory = chain.save(tmp_path / "old")
    header = json.loads((directory / "chain.json").read_text())
    header["format_version"] = 1
    del header["settings"]["pool_axis"], header["settings"]["softmax"]
    (directory / "chain.json").write_text(json.dumps(header))
    old = HapticChain.load(directory)
    assert (old.settings.pool_axis, old.settings.softmax) == ("b", "none")
    header["format_version"] = 7
    (directory / "chain.json").write_text(json.dumps(header))
    with pytest.raises(ModelFileError, match=r"chain.json: chain format version 7, .*\[1, 2\]"):
        HapticChain.load(directory)
