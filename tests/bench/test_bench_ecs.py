"""`devrobot bench ecs` runs its three modes and the CNN timing, and reports them (quick; slow)."""

from __future__ import annotations

import pytest

from devrobot.bench.ecs import format_ecs_bench, run_ecs_bench


@pytest.mark.slow
def test_quick_ecs_bench_reports_every_mode():
    result = run_ecs_bench(quick=True, cpu=None)
    for mode in ("recorded", "driver", "bare"):
        assert result[mode]["rtf"] > 0 and result[mode]["steps"] > 0
    assert result["bare"]["steps"] == result["recorded"]["steps"]  # the peer steps as many
    assert result["driver"]["steps"] == result["recorded"]["steps"]  # the same session
    assert result["record_rtf"] > 0 and 0 < result["inference_ms"] < 50
    assert 0 < result["ratio_recorded"] <= 1.5
    assert "recorded session" in format_ecs_bench(result)
