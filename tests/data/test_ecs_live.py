"""`LiveFeatures` (Algorithm 1 + SWF one frame at a time) equals `recording_features` on the
same frames, bit for bit, with and without SWF, and survives a JSON round trip mid-stream."""

from __future__ import annotations

import json

import numpy as np
import pytest

from devrobot.data.ecs_features import LiveFeatures, recording_features


def _frames(seed: int = 3, n: int = 420) -> np.ndarray:
    rng = np.random.default_rng(seed)
    raw = rng.integers(50, 250, size=(n, 285)).astype(np.int64)
    raw[340:] += rng.integers(0, 300, size=(n - 340, 285))  # contacts after the baseline
    raw[360:380, 16:19] -= 90  # SA-II swings of the first unit
    return raw


@pytest.mark.parametrize("swf", [True, False])
def test_live_features_equal_the_batch_ones(swf):
    raw = _frames()
    batch = recording_features(raw, swf=swf)
    live = LiveFeatures(swf=swf)
    out = [live.feed(frame) for frame in raw]
    assert all(o is None for o in out[:300]) and live.ready
    np.testing.assert_array_equal(np.stack(out[300:]), batch.frames)
    np.testing.assert_array_equal(live.baseline, batch.baseline)
    np.testing.assert_array_equal(live.contact, batch.contact[-1])


def test_live_features_resume_from_their_state():
    raw = _frames(5)
    whole = LiveFeatures()
    expected = [whole.feed(f) for f in raw]
    first = LiveFeatures()
    for f in raw[:350]:
        first.feed(f)
    second = LiveFeatures()
    second.load_state(json.loads(json.dumps(first.state())))
    rest = [second.feed(f) for f in raw[350:]]
    np.testing.assert_array_equal(np.stack(rest), np.stack(expected[350:]))
    second.reset()
    assert not second.ready and second.feed(raw[0]) is None
