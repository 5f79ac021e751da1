"""The fold validation that chose the T-MPSOM chain's open settings (issue 12), on a tiny
synthetic dataset (no physics)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from devrobot.config import TMPSOMChainSettings
from devrobot.models.haptic_chain import explorations_from_frame
from devrobot.pipeline.haptic_synthetic import synthetic_frame
from devrobot.pipeline.haptic_validation import fold_of, fold_validation, parse_change

TINY = replace(TMPSOMChainSettings(), iterations=60, map3=(8, 4), som_grid=(4, 4),
               som_samples=20, som_epochs=2, som_sigma_start=2.0)  # fmt: skip


def test_folds_hold_out_one_exploration_of_every_object():
    data = explorations_from_frame(synthetic_frame(("boccia", "block-1"), 3, seed=1))
    assert fold_of(data).tolist() == [0, 1, 2, 0, 1, 2]
    one = data.subset([0, 3])
    with pytest.raises(ValueError, match=">= 2 explorations"):
        fold_validation(one, [TINY], seeds=(1,), workers=1)


def test_fold_validation_scores_each_candidate_on_every_fold_and_seed():
    data = explorations_from_frame(synthetic_frame(("boccia", "block-1"), 2, seed=1))
    candidates = [TINY, replace(TINY, pool_axis="b")]
    results = fold_validation(data, candidates, seeds=(1, 2), workers=1)
    assert len(results) == 2 and all(len(r["values"]) == 4 for r in results)
    for r in results:
        assert r["mean"] == pytest.approx(np.mean(r["values"])) and 0 <= r["mean"] <= 1
        assert all(v in (0.0, 0.5, 1.0) for v in r["values"])  # 2 held-out explorations


def test_parse_change_types_the_value_like_the_field():
    assert parse_change("softmax_tau=0.5") == {"softmax_tau": 0.5}
    assert parse_change("pool_axis=b") == {"pool_axis": "b"}
    assert parse_change("map3=10,5") == {"map3": (10, 5)}
    assert parse_change("stm_normalize=false") == {"stm_normalize": False}
    assert parse_change("iterations=7") == {"iterations": 7}
    assert parse_change("") == {}
    with pytest.raises(ValueError, match="expected key=value with key one of"):
        parse_change("colour=red")
