"""The published numbers the self-touch results are compared with, as data (SPEC 7).

`THESIS`: seed 001's figures under the keys of `results.json`; `TARGETS`: what a run of
`experiments/selftouch.toml` must reach (mean over seeds, move-grouped split); `BASELINES`:
the trivial baselines the complete model must beat on every seed. Imported by the experiment
runner and by the report; holds no code that imports either.
"""

from __future__ import annotations

from typing import Any

THESIS: dict[str, Any] = {
    # seed 001 Table 5.1: SOM quantization error train / test
    "som.left_hand.qe_train": 0.0068, "som.left_hand.qe_test": 0.0112,
    "som.left_forearm.qe_train": 0.02156, "som.left_forearm.qe_test": 0.02177,
    "som.right_hand.qe_train": 0.00683, "som.right_hand.qe_test": 0.01128,
    "som.right_forearm.qe_train": 0.02174, "som.right_forearm.qe_test": 0.02130,
    # Table 5.2: BAL accuracy train / test (rows where the associator's part is touched)
    "bal.left_hand.acc_train": 0.8642, "bal.left_hand.acc_test": 0.8028,
    "bal.left_forearm.acc_train": 0.7627, "bal.left_forearm.acc_test": 0.8031,
    "bal.right_forearm.acc_train": 0.7717, "bal.right_forearm.acc_test": 0.8049,
    "bal.right_hand.acc_train": 0.8412, "bal.right_hand.acc_test": 0.8154,
    # section 6.2: filter; Tables 6.1 / 6.2 (T0-dumped.data, a random split): complete model
    "filter.acc_train": 0.985, "filter.acc_test": 0.90,
    "complete.success_strict": 0.80, "complete.success_neighbors": 0.83,
    "complete.counts.correct": 4261, "complete.counts.ghost": 823,
    "complete.counts.missed": 84, "complete.counts.other": 133,
    "complete.counts_neighbors.correct": 4383, "complete.counts_neighbors.ghost": 823,
    "complete.counts_neighbors.missed": 84, "complete.counts_neighbors.other": 11,
}  # fmt: skip
"""The thesis' numbers (SPEC 7) under the keys of `results.json`."""

TARGETS: dict[str, tuple[str, float]] = {
    "complete.success_strict": (">=", 0.80),
    "complete.touch.success_strict": (">=", 0.75),
    "bal.*.acc_test": (">=", 0.80),
    "filter.acc_test": (">=", 0.95),
}
"""Key pattern -> (comparison, value), checked on the mean over seeds: the thesis' 80 % on
its random split, 75 % on the rows with a touch, 80 % per associator, a 95 % filter."""

BASELINES: tuple[tuple[str, str], ...] = (
    ("complete.success_strict", "baseline.nearest_neighbour.success_strict"),
    ("complete.success_strict", "baseline.no_touch.success"),
    ("complete.touch.success_strict", "baseline.nearest_neighbour.touch.success_strict"),
)
"""(complete-model key, baseline key) pairs: ours must be above the baseline on every seed."""
