"""SOM training speed side by side with the peers (minisom 2.3.6, somoclu 1.7.6, our MRF-SOM
reference loop), as ratios.

Run: ``python benchmarks/bench_som.py [--json] [--quick] [--no-peer]``.

A thin wrapper: the measurement is `devrobot.bench.som.run_som_bench` (the same figures as
``devrobot bench som``), the table `format_som_bench`; the whole result is written to
``benchmarks/results/som.json``. Pinned to one core, BLAS on one thread, best of 3:

- online: 5000 x 16 uniform data, 9 x 12 map, 100 epochs (500,000 updates), ours in
  ``minisom_compatible`` mode against ``MiniSom.train`` (in this process) from the same
  initial weights and sample order; the weights must agree to 1e-10. Target: >= 20x faster.
- batch: ``SOM(algorithm="batch")`` against somoclu's batch training on the same data, map,
  epochs, initial codebook and radius schedule, somoclu on 1 OpenMP thread in a subprocess
  (``--somoclu-python``, else $DEVROBOT_SOMOCLU_PYTHON, else this interpreter if it has
  somoclu, else ``.venv-peer-som/bin/python``; see benchmarks/README.md for that venv).
  Same result: comparable quantization errors. Target: >= 10x faster.
- mrf: ``MRFSOM.fit`` (numba kernel) on a 400-input skin (20 x 20 taxels, 3 x 3 touches,
  quadrant masks), 8 x 8 hexagonal map, 100,000 samples x 24 epochs (2.4 M updates), against
  the numpy reference loop on a 1-epoch fit of the same data in the same run (bit-identical
  weights required). Target: the whole workload <= 10 s.

A peer that cannot run is replaced by its recorded figure, labelled "recorded, not measured".
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "benchmarks" / "results" / "som.json"

try:
    from devrobot.bench.som import format_som_bench, run_som_bench
except ImportError:  # run from a checkout without installing the package
    sys.path.insert(0, str(ROOT))
    from devrobot.bench.som import format_som_bench, run_som_bench


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--quick", action="store_true",
                        help="1000 samples, 10/20 epochs, MRF-SOM 5000 x 2, 1 run")  # fmt: skip
    parser.add_argument("--no-peer", action="store_true", help="skip minisom and somoclu")
    parser.add_argument("--cpu", type=int, default=0, help="core to pin to (-1: do not pin)")
    parser.add_argument("--repeats", type=int, default=None, help="runs per figure (best counts)")
    parser.add_argument("--somoclu-python", type=Path, default=None,
                        help="interpreter that has somoclu (default: see above)")  # fmt: skip
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="JSON result file")
    args = parser.parse_args(argv)
    result = run_som_bench(
        quick=args.quick,
        peer=not args.no_peer,
        cpu=None if args.cpu < 0 else args.cpu,
        repeats=args.repeats,
        somoclu_python=args.somoclu_python,
    )
    print(json.dumps(result, indent=2) if args.json else format_som_bench(result))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    if not args.json:
        print(f"\nwrote {args.out}")
    # a different result from minisom or from the MRF-SOM reference loop is a failure; missed
    # speed targets are only reported
    different = result["online"]["same_result"] is False or not result["mrf"]["same_result"]
    return 1 if different else 0


if __name__ == "__main__":
    raise SystemExit(main())
