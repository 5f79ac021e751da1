"""Online and batch SOM training speed against minisom 2.3.6 (the peer), same result.

Run: ``python benchmarks/bench_som.py [--json] [--samples N] [--epochs E] [--no-peer]``.

Online: 5000 x 16 uniform data, 9 x 12 map, 100 epochs (500,000 updates), ours in
``minisom_compatible`` mode from the same initial weights and sample order as
``MiniSom.train(data[order], epochs, use_epochs=True)``; the weights must agree to 1e-10.
Target: ours >= 20x faster. Batch: our batch SOM, 100 epochs, next to somoclu's figure
(recorded, not re-measured: somoclu does not install easily).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

try:
    from devrobot.models.som import HAVE_NUMBA, SOM
except ImportError:  # run from a checkout without installing the package
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from devrobot.models.som import HAVE_NUMBA, SOM

SOMOCLU_BATCH_RECORDED_S = 1.8
GRID = (9, 12)


def run_som_bench(
    n_samples: int = 5000, n_features: int = 16, epochs: int = 100, peer: bool = True
) -> dict:
    rng = np.random.default_rng(0)
    data = rng.random((n_samples, n_features))
    initial = data[rng.choice(n_samples, GRID[0] * GRID[1], replace=False)].copy()
    order = rng.permutation(n_samples)
    sigma = max(GRID) / 2.0

    def ours_online() -> SOM:
        return SOM(grid=GRID, sigma_start=sigma, epochs=epochs, minisom_compatible=True).fit_with(
            data, initial, order
        )

    # warm-up on a tiny problem so numba's (cached) compilation is not timed
    SOM(grid=(2, 2), epochs=1, random_state=0).fit(data[:10])
    start = time.perf_counter()
    ours = ours_online()
    ours_s = time.perf_counter() - start
    result = {
        "updates": n_samples * epochs,
        "numba": HAVE_NUMBA,
        "online_ours_s": ours_s,
        "updates_per_s": n_samples * epochs / ours_s,
    }
    if peer:
        from minisom import MiniSom

        reference = MiniSom(*GRID, n_features, sigma=sigma, learning_rate=0.5)
        reference._weights = initial.reshape(*GRID, n_features).copy()
        start = time.perf_counter()
        reference.train(data[order], epochs, use_epochs=True)
        peer_s = time.perf_counter() - start
        difference = float(
            np.abs(reference.get_weights().reshape(-1, n_features) - ours.weights_).max()
        )
        result.update(
            online_minisom_s=peer_s,
            speedup=peer_s / ours_s,
            max_weight_difference=difference,
            same_result=difference <= 1e-10,
        )
    start = time.perf_counter()
    SOM(grid=GRID, epochs=epochs, algorithm="batch", random_state=0).fit(data)
    result["batch_ours_s"] = time.perf_counter() - start
    result["batch_somoclu_recorded_s"] = SOMOCLU_BATCH_RECORDED_S
    return result


def format_som_bench(result: dict) -> str:
    lines = [
        f"online SOM, {result['updates']:,} updates (numba: {result['numba']})",
        f"  ours      {result['online_ours_s']:8.3f} s  ({result['updates_per_s']:,.0f} updates/s)",
    ]
    if "online_minisom_s" in result:
        lines += [
            f"  minisom   {result['online_minisom_s']:8.3f} s",
            f"  ratio     {result['speedup']:8.1f} x  (target >= 20 x)",
            f"  same result: {result['same_result']} "
            f"(max |w_ours - w_minisom| = {result['max_weight_difference']:.2e})",
        ]
    lines += [
        "batch SOM",
        f"  ours      {result['batch_ours_s']:8.3f} s",
        f"  somoclu   {result['batch_somoclu_recorded_s']:8.3f} s  (recorded, not re-measured)",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--samples", type=int, default=5000)
    parser.add_argument("--epochs", type=int, default=100)
    parser.add_argument("--no-peer", action="store_true", help="skip minisom")
    args = parser.parse_args(argv)
    result = run_som_bench(n_samples=args.samples, epochs=args.epochs, peer=not args.no_peer)
    print(json.dumps(result, indent=2) if args.json else format_som_bench(result))
    return 0 if result.get("same_result", True) else 1


if __name__ == "__main__":
    raise SystemExit(main())
