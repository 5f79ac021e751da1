"""Algorithm 1 and every sectionwise-feature formula of seed 003 on small hand-computed frames,
plus a frame-by-frame reference loop that the vectorized code must equal."""

from __future__ import annotations

import numpy as np
import pytest

from devrobot.data.ecs_features import (
    DEFAULT_T1,
    DEFAULT_T2,
    ECS_CLASSES,
    FEATURE_NAMES,
    N_FEATURES,
    class_indices,
    filter_signals,
    gtac_number,
    initial_baseline,
    recording_features,
    sectionwise_features,
)


def frames(n: int, fill: float = 0.0) -> np.ndarray:
    return np.full((n, 15, 19), fill, dtype=np.float64)


def test_layout_constants():
    assert len(FEATURE_NAMES) == N_FEATURES == 33
    assert FEATURE_NAMES[:2] == ("R11", "R12") and FEATURE_NAMES[15] == "R44"
    assert FEATURE_NAMES[16:22] == ("dBx", "dBy", "dBz", "x_e", "y_e", "SR")
    assert FEATURE_NAMES[29:] == ("event_FA", "event_SAx", "event_SAy", "event_SAz")
    assert [gtac_number(k) for k in range(15)] == [
        0,
        1,
        2,
        4,
        5,
        6,
        8,
        9,
        10,
        12,
        13,
        14,
        16,
        17,
        18,
    ]
    assert len(ECS_CLASSES) == 9 and ECS_CLASSES[4] == "none"
    assert class_indices(["none", "twist_ccw"]).tolist() == [4, 8]
    with pytest.raises(ValueError, match="unknown ECS class 'sideways'"):
        class_indices(["sideways"])
    with pytest.raises(ValueError, match="outside 0..8"):
        class_indices([3, 9])


def test_baseline_is_mean_of_last_third_of_first_300():
    raw = frames(400)
    raw[:] = np.arange(400, dtype=float)[:, None, None]  # frame i holds i everywhere
    base = initial_baseline(raw)
    assert base.shape == (15, 19)
    np.testing.assert_allclose(base, np.mean(np.arange(200, 300)))  # 249.5, frames 200..299
    with pytest.raises(ValueError, match="Algorithm 1 needs the first 300"):
        initial_baseline(raw[:299])


def test_subtraction_and_moving_average_of_six():
    base = np.full((15, 19), 100.0)
    raw = frames(8, 100.0)
    raw[:, 0, 0] = 100.0 + 6.0  # a step of 6 counts from the first main-loop frame on
    raw[7, 0, 0] = 100.0  # ...and back to baseline
    filtered, _ = filter_signals(raw, base, t1=1e9, t2=1e9)
    # buffer starts with zeros: 6/6, 12/6, ..., then full windows of 6, then one 0 enters
    np.testing.assert_allclose(filtered[:, 0, 0], [1, 2, 3, 4, 5, 6, 6, 5])
    assert np.count_nonzero(filtered) == 8


def test_contact_thresholds_and_sa_zeroing():
    base = np.zeros((15, 19))
    raw = frames(6)  # constant frames: after 6 frames the moving average equals the input
    raw[:, 0, :16] = DEFAULT_T1 / 16  # section 0: summed FA-I exactly T1 -> contact
    raw[:, 0, 16:] = (1.0, 2.0, 3.0)
    raw[:, 1, :16] = -DEFAULT_T1 / 16 - 0.1  # section 1: |negative sum| > T1 -> contact
    raw[:, 1, 16:] = (4.0, 0.0, 0.0)
    raw[:, 2, 16] = DEFAULT_T2  # section 2: SA-II magnitude exactly T2 -> contact
    raw[:, 3, :16] = 0.9 * DEFAULT_T1 / 16  # section 3: below both -> SA-II zeroed
    raw[:, 3, 16:] = (3.0, 4.0, 0.0)  # |dB| = 5 < T2
    filtered, contact = filter_signals(raw, base)
    last = filtered[-1]
    assert contact[-1, :4].tolist() == [True, True, True, False]
    assert not contact[-1, 4:].any()
    np.testing.assert_allclose(last[0, 16:], (1.0, 2.0, 3.0))
    np.testing.assert_allclose(last[1, 16:], (4.0, 0.0, 0.0))
    np.testing.assert_allclose(last[2, 16:], (DEFAULT_T2, 0.0, 0.0))
    np.testing.assert_allclose(last[3, 16:], 0.0)  # zeroed without contact
    np.testing.assert_allclose(last[3, :16], 0.9 * DEFAULT_T1 / 16)  # FA-I kept
    # frame 0 sees only 1/6 of the input: section 0 not yet in contact, its SA-II zeroed
    assert not contact[0, 0] and np.all(filtered[0, 0, 16:] == 0)


def test_contact_location_eq3_and_sum_eq4():
    g = frames(1)
    g[0, 0, 4 * (2 - 1) + (3 - 1)] = 16.0  # one taxel at row r = 2, column c = 3
    g[0, 1, :16] = 1.0  # uniform pressure
    f = sectionwise_features(g)[0]
    assert f.shape == (15, 33)
    np.testing.assert_allclose(f[0, 19], 2.5 * 3 * 16 / 16)  # x_e = e c R / 16 = 7.5 mm
    np.testing.assert_allclose(f[0, 20], 2.5 * 2 * 16 / 16)  # y_e = e r R / 16 = 5 mm
    np.testing.assert_allclose(f[0, 21], 16.0)  # SR
    # uniform: x_e = y_e = 2.5 * (1+2+3+4) * 4 / 16
    np.testing.assert_allclose(f[1, 19:21], 2.5 * 10 * 4 / 16)
    np.testing.assert_allclose(f[1, 21], 16.0)
    np.testing.assert_array_equal(f[:, :19], g[0])  # the 19 signals pass through


def test_sfa_eq4_and_differences_eq5_and_events():
    g = frames(4)
    g[:, 0, 0] = [8.0, 33.0, 12.0, 32.0]  # SR: 8, 33, 12, 32 -> dFA 0, 25, -21, 20
    g[:, 0, 16:] = [[4.0, -2.0, 8.0], [4.0, 30.0, 8.0], [-17.0, 30.0, 8.0], [4.0, 30.0, 29.0]]
    g[:, 1, 16:] = (5.0, 5.0, 5.0)  # SR = 0 in section 1: SFA is 0, not a division by 0
    f = sectionwise_features(g)
    np.testing.assert_allclose(f[:, 0, 21], [8, 33, 12, 32])
    np.testing.assert_allclose(f[:, 0, 22], [0, 25, -21, 20])  # dFA = SR_n - SR_{n-1}
    np.testing.assert_allclose(f[0, 0, 23:26], [4 / 8, -2 / 8, 8 / 8])  # SFA = dB / SR
    np.testing.assert_allclose(f[1, 0, 23:26], [4 / 33, 30 / 33, 8 / 33])
    np.testing.assert_allclose(f[:, 1, 23:26], 0.0)
    dsa = [[0, 0, 0], [0, 32, 0], [-21, 0, 0], [21, 0, 21]]
    np.testing.assert_allclose(f[:, 0, 26:29], dsa)  # dSA = dB_n - dB_{n-1}
    # events: sign where |d| > 20 (20 itself is not an event)
    np.testing.assert_array_equal(f[:, 0, 29], [0, 1, -1, 0])
    np.testing.assert_array_equal(f[:, 0, 30:33], [[0, 0, 0], [0, 1, 0], [-1, 0, 0], [1, 0, 1]])
    np.testing.assert_array_equal(f[:, 1, 26:], 0.0)


def reference_features(raw: np.ndarray, t1: float, t2: float) -> np.ndarray:
    """Algorithm 1 and eqs. 3-5 written frame by frame, as the pseudocode reads."""
    raw = raw.reshape(raw.shape[0], 15, 19)
    xbar = raw[200:300].mean(axis=0)
    buffer = [np.zeros((15, 19))] * 6
    out, previous = [], None
    for g_raw in raw[300:]:
        buffer = buffer[1:] + [g_raw - xbar]
        g = sum(buffer) / 6
        for s in range(15):
            fa, sa = g[s, :16].sum(), np.linalg.norm(g[s, 16:])
            if abs(fa) < t1 and sa < t2:
                g[s, 16:] = 0.0
        row = np.zeros((15, 33))
        for s in range(15):
            R = g[s, :16].reshape(4, 4)
            sr = R.sum()
            xe = sum(2.5 * c * R[r - 1, c - 1] for r in range(1, 5) for c in range(1, 5)) / 16
            ye = sum(2.5 * r * R[r - 1, c - 1] for r in range(1, 5) for c in range(1, 5)) / 16
            dfa = 0.0 if previous is None else sr - previous[s, 21]
            dsa = np.zeros(3) if previous is None else g[s, 16:] - previous[s, 16:19]
            sfa = g[s, 16:] / sr if abs(sr) >= 1.0 else np.zeros(3)
            events = [np.sign(v) * (abs(v) > 20) for v in (dfa, *dsa)]
            row[s] = [*g[s], xe, ye, sr, dfa, *sfa, *dsa, *events]
        out.append(row)
        previous = row
    return np.array(out)


def test_vectorized_equals_frame_by_frame_reference():
    rng = np.random.default_rng(3)
    raw = 400 + rng.normal(0, 3, size=(360, 285))
    raw[300:, :57] += rng.normal(0, 30, size=(60, 57))  # three sections pressed, with shear
    result = recording_features(raw, t1=40.0, t2=15.0)
    assert result.first_frame == 300 and result.frames.shape == (60, 15, 33)
    np.testing.assert_allclose(result.frames, reference_features(raw, 40.0, 15.0), atol=1e-9)
    assert result.contact[:, :3].any() and not result.contact[:, 5:].all()
    plain = recording_features(raw, swf=False, t1=40.0, t2=15.0)
    np.testing.assert_allclose(plain.frames, result.frames[..., :19])


def test_shape_errors_say_what_was_expected():
    with pytest.raises(ValueError, match=r"expected \(n, 285\) or \(n, 15, 19\)"):
        recording_features(np.zeros((400, 284)))
    with pytest.raises(ValueError, match=r"baseline has shape \(19,\); expected \(15, 19\)"):
        filter_signals(np.zeros((5, 285)), np.zeros(19))
    bad = np.zeros((400, 285))
    bad[350, 7] = np.nan
    with pytest.raises(ValueError, match="non-finite value \\(first in frame 350\\)"):
        recording_features(bad)
