"""The mislabel measurement on a hand-built ground truth, end to end on synthetic streams, and on a
short real recording: the default synchronization beats the thesis' and the naive hold, and a
100 ms desynchronization of one skin stream is caught."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from devrobot.data.mislabel import label_rows, measure_against_groundtruth
from devrobot.data.samples import SyncedSamples
from devrobot.data.sync import ARM_PARTS, STREAM_PARTS, Streams, sync_interpolate, sync_thesis
from devrobot.icub import (
    CENTRE_TAXEL_OFFSET,
    CHIP_SLOTS,
    PORT_SIZE,
    SKIN_PARTS,
    SLOTS_PER_CHIP,
    part_kind,
)

EPOCH = 1_700_000_000.0
DT = 0.0125
N_CHIPS = [len(CHIP_SLOTS[part_kind(p)]) for p in SKIN_PARTS]
EDGES = np.cumsum([0] + N_CHIPS)


def synthetic_groundtruth(duration: float = 4.0, still: bool = False) -> dict:
    """Control steps every 12.5 ms; arms on distinct smooth paths (or still); touches:
    left_hand chip 0 during [1.0, 2.0) s, left_forearm chip 5 during [1.5, 3.0) s."""
    n = int(round(duration / DT))
    t = np.arange(n) * DT
    motors = np.zeros((n, 35))
    if not still:
        phase = np.arange(32) * 0.3
        motors[:, 3:] = 20.0 * np.sin(2 * np.pi * 0.3 * t[:, None] + phase[None, :])
    chips = np.zeros((n, 64), dtype=bool)
    chips[(t >= 1.0) & (t < 2.0), EDGES[0] + 0] = True
    chips[(t >= 1.5) & (t < 3.0), EDGES[1] + 5] = True
    return {
        "step": np.arange(n) * 3,
        "time": t,
        "motors_deg": motors,
        "chips_touched": chips,
        "meta": {"skin_parts": list(SKIN_PARTS)},
    }


def ports_from_chips(chips: np.ndarray) -> dict[str, np.ndarray]:
    """(n, 64) chip activity -> the four port vectors (centre taxel of each active chip at 80)."""
    out = {}
    for j, part in enumerate(SKIN_PARTS):
        kind = part_kind(part)
        v = np.zeros((chips.shape[0], PORT_SIZE[kind]))
        for c, slot in enumerate(CHIP_SLOTS[kind]):
            v[chips[:, EDGES[j] + c], slot * SLOTS_PER_CHIP + CENTRE_TAXEL_OFFSET] = 80.0
        out[part] = v
    return out


def rows(gt: dict, joint_steps, skin_steps, time_steps=None, time_error=None) -> SyncedSamples:
    """A table pairing the joints of ``joint_steps`` with the skin of ``skin_steps``."""
    joint_steps = np.asarray(joint_steps, dtype=np.int64)
    skin_steps = np.asarray(skin_steps, dtype=np.int64)
    time_steps = joint_steps if time_steps is None else np.asarray(time_steps, dtype=np.int64)
    n = joint_steps.size
    return SyncedSamples(
        time=EPOCH + gt["time"][time_steps],
        joints=gt["motors_deg"][joint_steps, 3:],
        skin=ports_from_chips(gt["chips_touched"][skin_steps]),
        time_error=np.zeros(n) if time_error is None else np.asarray(time_error, dtype=float),
        method="hand",
    )


def test_perfect_rows_have_no_mislabels():
    gt = synthetic_groundtruth()
    steps = np.arange(len(gt["time"]))
    m = measure_against_groundtruth(rows(gt, steps, steps), gt, epoch_offset=EPOCH)
    assert m["n_samples"] == steps.size == m["matched"]
    assert m["mislabel_rate"] == 0.0 and m["chip_mislabel_rate"] == 0.0
    assert m["chip_disagreement_rate"] == 0.0 and m["unmatched"] == 0 and m["ambiguous"] == 0
    assert m["on_grid"] == steps.size
    assert set(m["mislabel_rate_per_part"].values()) == {0.0}
    assert m["touch_fraction"] == pytest.approx(2.0 / 4.0, abs=0.01)  # touching 1.0-3.0 s


def test_skin_from_another_time_is_counted_against_the_joints_time():
    gt = synthetic_groundtruth()
    chips = gt["chips_touched"]
    steps = np.arange(8, len(gt["time"]) - 8)
    for lag in (8, -8):  # skin 100 ms later / earlier than the joints
        skin = steps + lag
        for time_steps in (steps, skin):  # the row time may claim either instant
            lab = label_rows(rows(gt, steps, skin, time_steps), gt, epoch_offset=EPOCH)
            assert np.array_equal(lab["step"], steps)  # the joints decide, not the row time
            expected = chips[steps].any(axis=1) != chips[skin].any(axis=1)
            assert np.array_equal(lab["touch_mislabeled"], expected)
            for j in range(4):
                part = slice(EDGES[j], EDGES[j + 1])
                exp = chips[steps, part].any(axis=1) != chips[skin, part].any(axis=1)
                assert np.array_equal(lab["part_mislabeled"][:, j], exp)
        m = measure_against_groundtruth(rows(gt, steps, skin), gt, epoch_offset=EPOCH)
        assert m["mislabeled"] == expected.sum() == 16  # 8 rows at each of the two edges
        assert m["mislabel_rate_per_part"]["left_hand"] == pytest.approx(16 / steps.size)
        assert m["mislabel_rate_per_part"]["right_hand"] == 0.0
        # Chip level: also the rows where a second chip starts/stops (1.5 s and 3.0 s).
        assert m["chip_mislabel_rate"] == pytest.approx(32 / steps.size)
        assert m["chip_disagreement_rate"] == pytest.approx(32 / (64 * steps.size))


def test_joints_between_steps_are_unmatched_and_ambiguous_at_a_touch_edge():
    gt = synthetic_groundtruth()
    k = np.array([40, 79, 120])  # 79 -> 80 is the left-hand onset (t = 1.0 s)
    table = rows(gt, k, k)
    table.joints[:] = 0.5 * (gt["motors_deg"][k, 3:] + gt["motors_deg"][k + 1, 3:])
    table.time[:] += DT / 2
    lab = label_rows(table, gt, epoch_offset=EPOCH)
    assert not lab["matched"].any()
    assert lab["ambiguous"].tolist() == [False, True, False]
    assert set(lab["step"] - k) <= {0, 1}
    assert not lab["on_grid"].any()
    assert lab["joint_distance"].min() > 0.05
    m = measure_against_groundtruth(table, gt, epoch_offset=EPOCH)
    assert (m["unmatched"], m["ambiguous"]) == (3, 1)


def test_still_arms_are_labelled_by_the_nearest_time_among_equal_joints():
    gt = synthetic_groundtruth(still=True)  # the joints never move; the touches still happen
    steps = np.array([70, 79, 80, 100, 160, 239, 240])
    lab = label_rows(rows(gt, steps, steps), gt, epoch_offset=EPOCH)
    assert np.array_equal(lab["step"], steps) and lab["matched"].all()
    assert not lab["touch_mislabeled"].any()
    # With the wrong epoch the row times say nothing; the search still labels every row.
    lab = label_rows(rows(gt, steps, steps), gt, epoch_offset=EPOCH + 100.0)
    assert lab["step"].shape == steps.shape and lab["matched"].all()


def test_time_error_statistics_and_empty_tables():
    gt = synthetic_groundtruth()
    steps = np.arange(100)
    te = np.linspace(0.0, 0.099, 100)
    m = measure_against_groundtruth(rows(gt, steps, steps, time_error=te), gt, epoch_offset=EPOCH)
    assert m["time_error_mean"] == pytest.approx(te.mean())
    assert m["time_error_p95"] == pytest.approx(np.percentile(te, 95))
    assert m["time_error_max"] == pytest.approx(0.099)
    empty = measure_against_groundtruth(rows(gt, [], []), gt, epoch_offset=EPOCH)
    assert empty["n_samples"] == 0 and np.isnan(empty["mislabel_rate"])
    assert np.isnan(empty["time_error_mean"])


def test_ground_truth_is_checked():
    gt = synthetic_groundtruth()
    table = rows(gt, [1], [1])
    with pytest.raises(ValueError, match="chips_touched"):
        measure_against_groundtruth(
            table, {**gt, "chips_touched": gt["chips_touched"][:, :10]}, epoch_offset=EPOCH
        )
    with pytest.raises(ValueError, match="skin parts"):
        measure_against_groundtruth(
            table, {**gt, "meta": {"skin_parts": ["left_hand"]}}, epoch_offset=EPOCH
        )
    with pytest.raises(ValueError, match="no 'motors_deg'"):
        measure_against_groundtruth(
            table, {k: v for k, v in gt.items() if k != "motors_deg"}, epoch_offset=EPOCH
        )


# --------------------------------------------------------------------------------------------
# End to end on synthetic streams (no physics)
# --------------------------------------------------------------------------------------------


def streams_sampled_from(gt: dict, seed: int = 0) -> Streams:
    """Every stream samples the ground truth at control steps with its own jittered period."""
    rng = np.random.default_rng(seed)
    n = len(gt["time"])
    stamps, values = {}, {}
    ports = ports_from_chips(gt["chips_touched"])
    for part in STREAM_PARTS:
        lo, hi = (1, 2) if part in ARM_PARTS else (3, 5)  # control steps between samples
        steps = np.cumsum(rng.integers(lo, hi + 1, size=n))
        steps = steps[steps < n]
        stamps[part] = EPOCH + gt["time"][steps]
        if part == "left_arm":
            values[part] = gt["motors_deg"][steps, 3:19]
        elif part == "right_arm":
            values[part] = gt["motors_deg"][steps, 19:35]
        else:
            values[part] = ports[part][steps]
    return Streams(stamps, values)


def test_default_sync_is_clean_and_a_shifted_stream_is_caught():
    gt = synthetic_groundtruth()
    streams = streams_sampled_from(gt)
    good = measure_against_groundtruth(sync_interpolate(streams), gt, epoch_offset=EPOCH)
    assert good["mislabeled"] == 0 and good["chip_mislabel_rate"] == 0.0
    assert good["n_samples"] > 150
    for shift in (0.1, -0.1):
        bad = sync_interpolate(streams.shifted({"left_hand": shift}))
        m = measure_against_groundtruth(bad, gt, epoch_offset=EPOCH)
        assert m["mislabeled"] > 0 and m["mislabel_rate_per_part"]["left_hand"] > 0.01


# --------------------------------------------------------------------------------------------
# A short real recording
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> tuple[Path, Streams, dict, float]:
    from devrobot.config import SessionConfig
    from devrobot.data.sync import streams_from_dumps
    from devrobot.io.groundtruth import read_groundtruth
    from devrobot.session import BabbleSession

    config = SessionConfig(duration=8.0, seed=2)
    out = tmp_path_factory.mktemp("mislabel") / "run"
    BabbleSession(config, out, progress=False).run()
    return out, streams_from_dumps(out), read_groundtruth(out), config.ports.epoch_offset


def measure(samples: SyncedSamples, recording) -> dict:
    _, _, gt, epoch = recording
    return measure_against_groundtruth(samples, gt, epoch_offset=epoch)


@pytest.mark.physics
def test_default_method_beats_the_thesis_and_the_naive_hold(recording):
    streams = recording[1]
    default = measure(sync_interpolate(streams), recording)
    thesis = measure(sync_thesis(streams), recording)
    naive = measure(sync_interpolate(streams, hold="previous"), recording)
    assert default["mislabel_rate"] < 0.001
    assert default["mislabel_rate"] <= thesis["mislabel_rate"]
    assert default["mislabel_rate"] < naive["mislabel_rate"]
    assert default["chip_mislabel_rate"] < naive["chip_mislabel_rate"]
    assert default["n_samples"] > 20 * thesis["n_samples"]
    assert default["time_error_max"] <= 0.05


@pytest.mark.physics
def test_a_100_ms_desynchronized_skin_stream_is_caught(recording):
    _, streams, gt, _ = recording
    chips = gt["chips_touched"]
    # The part whose touch state changes most often in this recording.
    changes = [
        int(np.count_nonzero(np.diff(chips[:, EDGES[j] : EDGES[j + 1]].any(axis=1))))
        for j in range(4)
    ]
    part = SKIN_PARTS[int(np.argmax(changes))]
    assert max(changes) >= 4
    default = measure(sync_interpolate(streams), recording)
    for shift in (0.1, -0.1):
        m = measure(sync_interpolate(streams.shifted({part: shift})), recording)
        assert m["mislabel_rate"] > max(0.005, 5 * default["mislabel_rate"])
        assert m["mislabel_rate_per_part"][part] > default["mislabel_rate_per_part"][part]
