"""Why the T-MPSOM chain's final 15 x 15 SOM puts explorations of different objects side by side
(issue 12): diagnostics of the SOM stage on the TRAINING explorations only (SPEC 9).

For a trained chain and its training explorations, on the vectors the SOM is trained on (the
STM outputs, unit length when `stm_normalize`):

- ``cosine_within`` / ``cosine_between``: mean cosine of pairs of explorations of the same /
  of different objects; ``centred_*`` the same after subtracting the training mean (a large
  common component makes every distance small; Euclidean distances do not change with it).
- ``pc1_variance``: fraction of the variance between explorations along the first principal
  component (near 1: the vectors lie almost on a line, a 2-D map folds it).
- ``margin_min`` / ``margin_median`` / ``thin_margins``: per exploration the distance to the
  nearest exploration of another object over the distance to the nearest one of its own
  (> 1: its 1-NN is right; ``thin_margins`` counts those below 1.5): how much room a
  2-D projection has.
- ``pca<k>_loo``: leave-one-out 1-NN accuracy by object on the first k principal components
  (what a linear k-D view keeps; the SOM is a non-linear 2-D one), ``stm_loo`` on all.
- ``units_per_object`` and ``distinct_units``: SOM units won by each object's explorations and
  by all of them; ``quantization_error`` (mean distance to the winner, the final weights),
  ``topographic_error`` (first and second winners not map neighbours), ``qe_last_epochs``
  (the error during the last two epochs of training: equal when training has converged),
  ``som_loo`` (the fraction of `loo_placed` explorations on the map).

Run::

    python -m devrobot.pipeline.haptic_som_diagnostics runs/haptic_tmpsom/datasets/train \\
        runs/haptic_tmpsom/models/multiplicative-seed1 [more model directories]

prints one line per model directory.
"""

from __future__ import annotations

import argparse

import numpy as np

from devrobot.models.haptic_chain import Explorations, HapticChain, loo_placed

__all__ = ["input_geometry", "som_diagnostics", "som_stage_diagnostics"]

PCA_DIMENSIONS = (2, 3, 5, 10)


def _pair_means(similarity: np.ndarray, labels: np.ndarray) -> tuple[float, float]:
    same = labels[:, None] == labels[None, :]
    off = ~np.eye(len(labels), dtype=bool)
    within = similarity[same & off]
    between = similarity[~same]
    return (float(within.mean()) if within.size else float("nan"),
            float(between.mean()) if between.size else float("nan"))  # fmt: skip


def _loo_1nn(X: np.ndarray, labels: np.ndarray) -> float:
    d = np.sqrt(np.sum((X[:, None] - X[None]) ** 2, axis=-1))
    np.fill_diagonal(d, np.inf)
    return float(np.mean(labels[d.argmin(axis=1)] == labels))


def input_geometry(X: np.ndarray, labels) -> dict:
    """The geometry of the SOM's input vectors X (E, n) by label (module doc)."""
    X = np.asarray(X, dtype=np.float64)
    labels = np.asarray(labels)
    if X.ndim != 2 or X.shape[0] != labels.shape[0] or X.shape[0] < 3:
        raise ValueError(
            f"expected (E >= 3, n) vectors and E labels, got {X.shape}, {labels.shape}"
        )

    def cosines(V):
        unit = V / np.maximum(np.linalg.norm(V, axis=1, keepdims=True), 1e-300)
        return unit @ unit.T

    out = {}
    out["cosine_within"], out["cosine_between"] = _pair_means(cosines(X), labels)
    centred = X - X.mean(axis=0)
    out["centred_cosine_within"], out["centred_cosine_between"] = _pair_means(
        cosines(centred), labels
    )
    _, singular, components = np.linalg.svd(centred, full_matrices=False)
    variance = singular**2
    out["pc1_variance"] = float(variance[0] / variance.sum()) if variance.sum() > 0 else 1.0
    d = np.sqrt(np.sum((X[:, None] - X[None]) ** 2, axis=-1))
    np.fill_diagonal(d, np.inf)
    same = labels[:, None] == labels[None, :]
    # margin_e = min_{j: other label} d(e, j) / min_{j != e: same label} d(e, j)
    margin = np.where(~same, d, np.inf).min(axis=1) / np.maximum(
        np.where(same, d, np.inf).min(axis=1), 1e-300
    )
    finite = margin[np.isfinite(margin)]
    out["margin_min"] = float(finite.min()) if finite.size else float("nan")
    out["margin_median"] = float(np.median(finite)) if finite.size else float("nan")
    out["thin_margins"] = int(np.sum(finite < 1.5))
    out["stm_loo"] = _loo_1nn(X, labels)
    for k in PCA_DIMENSIONS:
        if k < min(X.shape):
            out[f"pca{k}_loo"] = _loo_1nn(centred @ components[:k].T, labels)
    return out


def som_diagnostics(som, X: np.ndarray, labels) -> dict:
    """How a fitted `devrobot.models.SOM` places the vectors X (E, n) labelled `labels`."""
    labels = np.asarray(labels)
    units = som.predict(X)
    positions = som.grid_positions_[units]
    per_object = {str(c): int(len(set(units[labels == c].tolist())))
                  for c in dict.fromkeys(labels.tolist())}  # fmt: skip
    errors = np.asarray(som.quantization_errors_, dtype=float)
    return {
        "units_per_object": per_object,
        "distinct_units": int(len(set(units.tolist()))),
        "quantization_error": som.quantization_error(X),
        "topographic_error": som.topographic_error(X),
        "qe_last_epochs": [float(e) for e in errors[-2:]],
        "som_loo": float(np.mean(loo_placed(positions, labels))),
    }


def som_stage_diagnostics(chain: HapticChain, data: Explorations) -> dict:
    """`input_geometry` and `som_diagnostics` of a trained chain on its training
    explorations `data` (by object)."""
    X = chain.som_input(data)
    return {**input_geometry(X, data.objects), **som_diagnostics(chain.som, X, data.objects)}


def format_line(name: str, d: dict) -> str:
    pcas = " ".join(f"{k}-D {d[f'pca{k}_loo']:.2f}" for k in PCA_DIMENSIONS if f"pca{k}_loo" in d)
    return (
        f"{name}: cosine within {d['cosine_within']:.3f} between {d['cosine_between']:.3f} "
        f"(centred {d['centred_cosine_within']:.3f} / {d['centred_cosine_between']:.3f}); "
        f"PC1 {100 * d['pc1_variance']:.0f} % of the variance; margin min "
        f"{d['margin_min']:.2f} median {d['margin_median']:.2f} ({d['thin_margins']} < 1.5); "
        f"1-NN all {d['stm_loo']:.2f}, PCA {pcas}; SOM units per object "
        f"{list(d['units_per_object'].values())} ({d['distinct_units']} distinct), QE "
        f"{d['quantization_error']:.4f}, TE {d['topographic_error']:.2f}, last epochs "
        f"{d['qe_last_epochs'][0]:.4f} / {d['qe_last_epochs'][-1]:.4f}, "
        f"on-map LOO {d['som_loo']:.2f}"
    )


def main(argv=None) -> int:
    from devrobot.pipeline.haptic_experiment import read_haptic

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("dataset", help="the training explorations' haptic dataset")
    parser.add_argument("models", nargs="+", help="model directories (devrobot train tmpsom)")
    args = parser.parse_args(argv)
    data = read_haptic(args.dataset)
    for directory in args.models:
        print(format_line(directory, som_stage_diagnostics(HapticChain.load(directory), data)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
