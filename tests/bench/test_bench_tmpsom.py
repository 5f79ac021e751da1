"""benchmarks/bench_tmpsom.py times the chain's own step: each map is fed the previous one's
output in the order `HapticChain` feeds it (pool_axis, softmax), not row-major."""

from __future__ import annotations

import copy
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from devrobot.config import TMPSOMChainSettings
from devrobot.models.haptic_chain import HapticChain, PopulationCode, explorations_from_frame
from devrobot.pipeline.haptic_synthetic import synthetic_frame

ROOT = Path(__file__).resolve().parents[2]


def _bench():
    spec = importlib.util.spec_from_file_location(
        "bench_tmpsom", ROOT / "benchmarks/bench_tmpsom.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("variant", ["multiplicative", "additive"])
def test_bench_iteration_is_the_chains_forward_pass(variant):
    bench = _bench()
    data = explorations_from_frame(synthetic_frame(explorations=1, seed=0))
    chain = HapticChain(TMPSOMChainSettings(variant=variant), seed=1)
    chain.code = PopulationCode.fit(data)
    inputs = chain.code.encode(data, chain.settings)
    chain.maps = chain._build_maps(inputs[2].shape[1], inputs[3].shape[1], chain._streams())
    expected = chain.map_outputs(data)[2][3]  # map3's activity for grasp 3, weights as built
    for step in (bench._compiled, bench._numpy):  # the step returns x before its update
        got = bench._chain_iteration(copy.deepcopy(chain.maps), inputs, 3, step, chain._as_input)
        np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-14)
    # the row-major order the benchmark used before gives another map3 input
    row_major = bench._chain_iteration(
        copy.deepcopy(chain.maps), inputs, 3, bench._compiled, lambda x: np.ravel(chain._passed(x))
    )
    assert not np.allclose(row_major, expected)
