"""`devrobot bench haptic` runs its three modes and reports them (quick sizes; slow)."""

from __future__ import annotations

import pytest

from devrobot.bench.haptic import format_haptic_bench, run_haptic_bench


@pytest.mark.slow
def test_quick_haptic_bench_reports_every_mode():
    result = run_haptic_bench(quick=True, cpu=None)
    for mode in ("recorded", "driver", "bare"):
        assert result[mode]["rtf"] > 0 and result[mode]["steps"] > 0
    assert result["bare"]["steps"] == result["recorded"]["steps"]  # the peer steps as many
    assert result["recorded"]["grasps"] == result["driver"]["grasps"] == 3
    assert 0 < result["ratio_recorded"] <= 1.5
    assert "recorded session" in format_haptic_bench(result)
