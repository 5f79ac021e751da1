"""The T-MPSOM chain's training step (seed 000: map1 5 x 5, map2 10 x 9, map3 46 x 23 on the
wrist, lift, hand and 45-pressure inputs) per iteration: the compiled step against vectorized
numpy and the naive loops the equations read as (`devrobot.models.tmpsom.step_loops`), as
ratios measured in the same run; and the whole `HapticChain.fit` (5000 grasps + the SOM). Each
map is fed the previous one's output in the chain's order (`HapticChain._as_input`, as `fit`).

Run: ``python benchmarks/bench_tmpsom.py [--quick] [--cpu 0]``; writes
``benchmarks/results/tmpsom.json``. Pinned to one core, BLAS on one thread, best of 3 blocks;
every path trains the same chain from the same weights on the same grasps (the compiled and
numpy weights must agree to 1e-12 after the numpy block, the loops after theirs).
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "benchmarks" / "results" / "tmpsom.json"
for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(name, "1")
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from devrobot.config import TMPSOMChainSettings  # noqa: E402
from devrobot.models import tmpsom as T  # noqa: E402
from devrobot.models.haptic_chain import (  # noqa: E402
    HapticChain,
    PopulationCode,
    explorations_from_frame,
)
from devrobot.pipeline.haptic_synthetic import synthetic_frame  # noqa: E402


def _chain_iteration(maps, inputs, g, step, feed):
    """One chain iteration with `step(model, a, b)` for each map; `feed` turns a map's
    (rows, cols) activity into the next map's input a in the chain's order
    (`HapticChain._as_input`: the pool_axis order, and the softmax where the settings pass it)."""
    wrist, lift, hand, pressure = inputs
    x1 = step(maps[0], wrist[g], lift[g])
    x2 = step(maps[1], feed(x1), hand[g])
    return step(maps[2], feed(x2), pressure[g])


def _timed(maps, inputs, iterations, step, feed, start=0) -> float:
    t0 = time.perf_counter()
    for t in range(start, start + iterations):
        _chain_iteration(maps, inputs, t % len(inputs[0]), step, feed)
    return (time.perf_counter() - t0) / iterations


def _compiled(model, a, b):
    return model.step(a, b)


def _numpy(model, a, b):
    alpha, sigma = model.schedule(model.iterations_done_)
    g_rows, g_cols = model._neighbourhood(sigma)
    x = T._step_numpy(model.weights_a_, model.weights_b_, model._arbor_a, model._arbor_b,
                      T.normalize(a), T.normalize(b), g_rows, g_cols, alpha,
                      model.variant == "multiplicative")  # fmt: skip
    model.iterations_done_ += 1
    return x


def _loops(model, a, b):
    alpha, sigma = model.schedule(model.iterations_done_)
    return T.step_loops(model, a, b, alpha, sigma)


def run(quick: bool = False, cpu: int | None = 0, variant: str = "multiplicative") -> dict:
    if cpu is not None and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {cpu})
    data = explorations_from_frame(synthetic_frame(seed=1))
    chain = HapticChain(TMPSOMChainSettings(variant=variant), seed=1)
    chain.code = PopulationCode.fit(data)
    inputs = chain.code.encode(data, chain.settings)
    rngs = chain._streams()
    base = chain._build_maps(inputs[2].shape[1], inputs[3].shape[1], rngs)
    feed = chain._as_input  # the order HapticChain.fit feeds the next map
    n_fast, n_numpy, n_loops = (200, 50, 1) if quick else (1000, 200, 2)
    repeats = 1 if quick else 3
    warm = copy.deepcopy(base)
    _timed(warm, inputs, 3, _compiled, feed)  # compile (numba cache) outside the timing
    compiled, numpy_s, loops_s = [], [], []
    for _ in range(repeats):
        compiled.append(_timed(copy.deepcopy(base), inputs, n_fast, _compiled, feed))
        numpy_s.append(_timed(copy.deepcopy(base), inputs, n_numpy, _numpy, feed))
        loops_s.append(_timed(copy.deepcopy(base), inputs, n_loops, _loops, feed))
    # same result: each peer against the compiled step over the same iterations
    check = {}
    for name, step, n in (("numpy", _numpy, n_numpy), ("loops", _loops, n_loops)):
        ours, peer = copy.deepcopy(base), copy.deepcopy(base)
        _timed(ours, inputs, n, _compiled, feed)
        _timed(peer, inputs, n, step, feed)
        check[name] = float(max(np.abs(a.weights_a_ - b.weights_a_).max()
                                for a, b in zip(ours, peer)))  # fmt: skip
    fit_s = None
    if not quick:
        t0 = time.perf_counter()
        fitted = HapticChain(chain.settings, seed=1).fit(data)
        fit_s = time.perf_counter() - t0
        fit_per_iteration = fitted.train_seconds["per_iteration"]
    best = {"compiled": min(compiled), "numpy": min(numpy_s), "loops": min(loops_s)}
    return {
        "what": "one training iteration of the seed-000 chain (25 + 90 + 1058 neurons), s",
        "variant": variant,
        "numba": T.HAVE_NUMBA,
        "iterations": {"compiled": n_fast, "numpy": n_numpy, "loops": n_loops},
        "compiled_ms_per_iteration": 1e3 * best["compiled"],
        "numpy_ms_per_iteration": 1e3 * best["numpy"],
        "loops_ms_per_iteration": 1e3 * best["loops"],
        "runs_s": {"compiled": compiled, "numpy": numpy_s, "loops": loops_s},
        "speedup_vs_loops": best["loops"] / best["compiled"],
        "speedup_vs_numpy": best["numpy"] / best["compiled"],
        "numpy_vs_loops": best["loops"] / best["numpy"],
        "max_abs_weight_diff": check,
        "fit_5000_s": fit_s,
        "fit_ms_per_iteration": None if fit_s is None else 1e3 * fit_per_iteration,
        "machine": {
            "cpu": platform.processor() or platform.machine(),
            "core": cpu,
            "load_average": list(os.getloadavg()),
            "python": platform.python_version(),
            "numpy": np.__version__,
        },  # fmt: skip
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer iterations, one run")
    parser.add_argument("--cpu", type=int, default=0, help="core to pin to (-1: do not pin)")
    parser.add_argument("--variant", choices=T.VARIANTS, default="multiplicative")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="JSON result file")
    args = parser.parse_args(argv)
    result = run(args.quick, None if args.cpu < 0 else args.cpu, args.variant)
    print(f"T-MPSOM chain step ({result['variant']}): compiled "
          f"{result['compiled_ms_per_iteration']:.3f} ms, numpy "
          f"{result['numpy_ms_per_iteration']:.3f} ms, loops "
          f"{result['loops_ms_per_iteration']:.0f} ms per iteration: "
          f"{result['speedup_vs_loops']:.0f}x the loops, {result['speedup_vs_numpy']:.1f}x "
          f"numpy; fit (5000 + SOM) {result['fit_5000_s'] or float('nan'):.1f} s; load "
          f"{result['machine']['load_average'][0]:.1f}")  # fmt: skip
    if not args.quick:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=2) + "\n")
        print(f"-> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
