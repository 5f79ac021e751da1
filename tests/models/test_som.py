"""SOM (SPEC 6.1): minisom agreement, topology preservation, determinism, persistence."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

import devrobot.models.som as som_module
from devrobot.models import SOM, ModelFileError, load_model, save_model
from devrobot.models.som import grid_positions


def _plane(n_side: int = 20) -> np.ndarray:
    """Points on a regular grid of the unit square (a 2-D manifold)."""
    u, v = np.meshgrid(np.linspace(0, 1, n_side), np.linspace(0, 1, n_side), indexing="ij")
    return np.column_stack([u.ravel(), v.ravel()])


def _curved_sheet(rng: np.random.Generator, n: int = 600) -> np.ndarray:
    """A curved 2-D sheet in 3-D: (u, v, sin(pi u) / 2)."""
    u, v = rng.random(n), rng.random(n)
    return np.column_stack([u, v, 0.5 * np.sin(np.pi * u)])


@pytest.mark.parametrize("topology", ["rectangular", "hexagonal"])
@pytest.mark.parametrize("neighborhood", ["gaussian", "discrete"])
def test_agrees_with_minisom(topology, neighborhood):
    minisom = pytest.importorskip("minisom")
    rng = np.random.default_rng(3)
    X = rng.random((200, 4))
    initial = rng.random((5 * 6, 4))
    order = rng.permutation(len(X))
    epochs, sigma = 8, 2.0
    peer = minisom.MiniSom(
        5,
        6,
        4,
        sigma=sigma,
        learning_rate=0.5,
        topology=topology,
        neighborhood_function="gaussian" if neighborhood == "gaussian" else "bubble",
    )
    peer._weights = initial.reshape(5, 6, 4).copy()
    # data visited sequentially, the same order each epoch, per-epoch decay
    peer.train(X[order], epochs, use_epochs=True)
    ours = SOM(
        grid=(5, 6),
        topology=topology,
        neighborhood=neighborhood,
        sigma_start=sigma,
        epochs=epochs,
        minisom_compatible=True,
    ).fit_with(X, initial, order)
    np.testing.assert_allclose(ours.weights_, peer.get_weights().reshape(-1, 4), atol=1e-10)


def test_numpy_fallback_is_identical(monkeypatch):
    rng = np.random.default_rng(0)
    X = rng.random((150, 3))
    fitted = SOM(grid=(4, 5), epochs=6, random_state=2).fit(X)
    monkeypatch.setattr(som_module, "_online_epoch", som_module._online_epoch_numpy)
    fallback = SOM(grid=(4, 5), epochs=6, random_state=2).fit(X)
    np.testing.assert_array_equal(fitted.weights_, fallback.weights_)


def test_topology_preserved_on_plane():
    X = _plane()
    model = SOM(grid=(6, 6), epochs=40, sigma_end=0.3, random_state=0).fit(X)
    assert model.topographic_error(X) < 0.05
    # neighbouring units have nearby weights: every map neighbour lies closer in data space
    # than the typical distance between two units
    positions = model.grid_positions_
    adjacent_4 = np.isclose(np.sum((positions[:, None] - positions[None]) ** 2, axis=-1), 1.0)
    weight_distance = np.linalg.norm(model.weights_[:, None] - model.weights_[None], axis=-1)
    assert weight_distance[adjacent_4].max() < 0.5 * np.median(weight_distance)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_topology_preserved_on_curved_sheet(seed):
    rng = np.random.default_rng(seed)
    X = _curved_sheet(rng)
    model = SOM(grid=(7, 7), epochs=30, sigma_end=0.3, random_state=seed).fit(X)
    assert model.topographic_error(X) < 0.05
    # neighbouring data map to neighbouring (or the same) units
    close = np.linalg.norm(X[:, None] - X[None], axis=-1) < 0.03
    i, j = np.nonzero(np.triu(close, 1))
    winners = model.predict(X)
    same_or_adjacent = (winners[i] == winners[j]) | model.adjacency()[winners[i], winners[j]]
    assert same_or_adjacent.mean() > 0.95


def test_quantization_error_decreases():
    X = _curved_sheet(np.random.default_rng(5))
    model = SOM(grid=(6, 6), epochs=30, random_state=1).fit(X)
    errors = model.quantization_errors_
    assert errors.shape == (30,)
    assert errors[-1] < 0.5 * errors[0]
    assert np.all(errors[-5:] <= errors[:5].min())
    # the record is taken during the epoch; the final weights are at least as good
    assert model.quantization_error(X) <= 1.05 * errors[-1]


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize("algorithm", ["online", "batch"])
@pytest.mark.parametrize("init", ["sample", "pca"])
def test_both_algorithms_converge(algorithm, init, seed):
    X = np.random.default_rng(seed).random((400, 2))
    model = SOM(grid=(5, 5), epochs=30, algorithm=algorithm, init=init, random_state=seed)
    model.fit(X)
    # 25 units tiling the unit square: mean distance to the cell centre ~ 0.077 on a grid
    assert model.quantization_error(X) < 0.09
    assert model.quantization_errors_[-1] < model.quantization_errors_[0]
    assert np.all(np.isfinite(model.weights_))
    # batch training from random samples can freeze a twist (seed 2: 0.125), so only the
    # ordered PCA start and the online rule are held to the tight bound
    limit = 0.2 if (algorithm, init) == ("batch", "sample") else 0.05
    assert model.topographic_error(X) < limit


def test_schedules_follow_formula():
    X = _plane(5)
    model = SOM(grid=(3, 3), epochs=10, alpha_start=0.5, alpha_end=0.01, random_state=0).fit(X)
    e = np.arange(1, 11)
    # alpha(e) = alpha_s (alpha_f / alpha_s)^((e - 1) / e_max)
    np.testing.assert_allclose(model.alphas_, 0.5 * (0.01 / 0.5) ** ((e - 1) / 10))
    np.testing.assert_allclose(model.sigmas_, 1.5 * (0.5 / 1.5) ** ((e - 1) / 10))
    for schedule in ("linear", "inverse"):
        fitted = SOM(grid=(3, 3), epochs=10, schedule=schedule, random_state=0).fit(X)
        assert fitted.alphas_[0] == 0.5
        assert np.all(np.diff(fitted.alphas_) < 0)


def test_hexagonal_neighbours():
    positions = grid_positions((5, 6), "hexagonal")
    distance = np.linalg.norm(positions[:, None] - positions[None], axis=-1)
    neighbours = (distance > 0) & (distance < 1 + 1e-9)
    counts = neighbours.sum(axis=1).reshape(5, 6)
    assert np.all(counts[1:-1, 1:-1] == 6)  # interior units have 6 neighbours
    assert counts.max() == 6 and counts.min() >= 2
    model = SOM(grid=(5, 6), topology="hexagonal", epochs=1, random_state=0).fit(_plane(5))
    np.testing.assert_array_equal(model.adjacency(), neighbours)
    # rows j are sqrt(3)/2 apart; in unit (i=2, j=3) the neighbours are 2 in-row, 4 off-row
    unit = 2 * 6 + 3
    rows = np.flatnonzero(model.adjacency()[unit]) % 6
    assert sorted(rows.tolist()) == [2, 2, 3, 3, 4, 4]


@pytest.mark.parametrize("seed", [0, 1, 7, 42])
@pytest.mark.parametrize("algorithm", ["online", "batch"])
def test_deterministic_for_fixed_seed(seed, algorithm):
    X = _curved_sheet(np.random.default_rng(100 + seed), n=200)
    first = SOM(grid=(4, 4), epochs=5, algorithm=algorithm, random_state=seed).fit(X)
    second = SOM(grid=(4, 4), epochs=5, algorithm=algorithm, random_state=seed).fit(X)
    np.testing.assert_array_equal(first.weights_, second.weights_)
    other = SOM(grid=(4, 4), epochs=5, algorithm=algorithm, random_state=seed + 1).fit(X)
    assert not np.array_equal(first.weights_, other.weights_)


def test_inference_outputs():
    X = _plane(6)
    model = SOM(grid=(3, 4), epochs=5, random_state=0).fit(X)
    distances = model.transform(X)
    assert distances.shape == (36, 12)
    np.testing.assert_array_equal(model.predict(X), distances.argmin(axis=1))
    onehot = model.transform_onehot(X)
    np.testing.assert_array_equal(onehot.sum(axis=1), 1.0)
    np.testing.assert_array_equal(onehot.argmax(axis=1), model.predict(X))
    umatrix = model.umatrix()
    assert umatrix.shape == (3, 4) and np.all(umatrix > 0)


def test_fit_with_rejects_bad_shapes():
    X = _plane(4)
    model = SOM(grid=(2, 2), epochs=2)
    with pytest.raises(ValueError, match="initial_weights"):
        model.fit_with(X, np.zeros((3, 2)))
    with pytest.raises(ValueError, match="order"):
        model.fit_with(X, np.zeros((4, 2)), np.zeros((3, 16), dtype=int))
    with pytest.raises(ValueError, match="outside"):
        model.fit_with(X, np.zeros((4, 2)), np.arange(17))
    with pytest.raises(ValueError, match="topology"):
        SOM(topology="torus").fit(X)


def test_save_load_round_trip(tmp_path):
    X = _plane(6)
    model = SOM(grid=(3, 4), topology="hexagonal", epochs=5, random_state=3).fit(X)
    path = save_model(tmp_path / "som.npz", model, {"seed": 3, "data": "plane"})
    loaded, metadata = load_model(path, expected_class=SOM)
    assert metadata == {"seed": 3, "data": "plane"}
    assert loaded.get_params() == model.get_params()
    assert loaded.grid == (3, 4)
    np.testing.assert_array_equal(loaded.weights_, model.weights_)
    np.testing.assert_array_equal(loaded.transform(X), model.transform(X))
    np.testing.assert_array_equal(loaded.umatrix(), model.umatrix())
    assert loaded.n_features_in_ == 2


def test_corrupt_or_mismatched_file_names_file(tmp_path):
    model = SOM(grid=(2, 2), epochs=2, random_state=0).fit(_plane(4))
    path = save_model(tmp_path / "som.npz", model, {})
    corrupt = tmp_path / "corrupt.npz"
    corrupt.write_bytes(path.read_bytes()[: len(path.read_bytes()) // 2])
    with pytest.raises(ModelFileError, match="corrupt.npz"):
        load_model(corrupt)
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"not a zip file at all")
    with pytest.raises(ModelFileError, match="garbage.npz"):
        load_model(garbage)
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, weights=np.zeros(3))
    with pytest.raises(ModelFileError, match="foreign.npz.*not a devrobot model"):
        load_model(foreign)
    bare = tmp_path / "bare.npy"
    np.save(bare, np.zeros(3))
    with pytest.raises(ModelFileError, match="bare.npy.*not a devrobot model"):
        load_model(bare)
    with pytest.raises(ModelFileError, match="som.npz.*expected"):
        load_model(path, expected_class=ModelFileError)
    with pytest.raises(ModelFileError, match="missing.npz"):
        load_model(tmp_path / "missing.npz")


@parametrize_with_checks([SOM(grid=(3, 3), epochs=5, random_state=0)])
def test_sklearn_compatible(estimator, check):
    check(estimator)
