"""The replay check's pass rule (`devrobot dataset validate --replay`), on hand-made results:
no physics (importing devrobot.sim.replay does not import pybullet)."""

from __future__ import annotations

import numpy as np
import pytest

from devrobot.sim.replay import PART_TOLERANCE, TOUCH_TOLERANCE, ReplayResult

HAND, FOREARM = 0, 9  # a left_hand chip and a left_forearm chip (SKIN_PARTS order)


def _result(n: int, touch_flips: int, part_flips: int, chip_flips: int) -> ReplayResult:
    """n touch samples on the left hand; the replay feels no touch on the first `touch_flips`,
    the forearm instead of the hand on the next `part_flips`, one more hand chip on the next
    `chip_flips`."""
    label = np.zeros((n, 64), dtype=bool)
    label[:, HAND] = True
    replay = label.copy()
    replay[:touch_flips] = False
    rows = slice(touch_flips, touch_flips + part_flips)
    replay[rows, HAND], replay[rows, FOREARM] = False, True
    replay[touch_flips + part_flips : touch_flips + part_flips + chip_flips, HAND + 1] = True
    return ReplayResult(np.arange(n), label, replay)


def test_rates_and_verdict_follow_the_stated_rule():
    result = _result(200, touch_flips=2, part_flips=6, chip_flips=100)
    assert result.touch_disagreement_rate == pytest.approx(0.01)
    assert result.part_disagreement_rate == pytest.approx(0.04)  # no touch counts too
    assert result.chip_disagreement_rate == pytest.approx(0.54)
    assert result.passes()  # chip-level differences alone never fail a dataset
    line = result.verdict()
    assert line.startswith("PASS: the replay contradicts the touch label of 1.00% of 200 samples")
    assert f"(pass <= {TOUCH_TOLERANCE:.0%})" in line and f"(pass <= {PART_TOLERANCE:.0%})" in line
    assert "some chip differs on 54.00%" in line and "not a label error" in line
    assert not _result(200, touch_flips=5, part_flips=0, chip_flips=0).passes()  # 2.5 % touch
    assert not _result(200, touch_flips=0, part_flips=11, chip_flips=0).passes()  # 5.5 % parts
    assert _result(200, 0, 11, 0).passes(part_tolerance=0.06)
    assert _result(200, 5, 0, 0).verdict().startswith("FAIL: ")
