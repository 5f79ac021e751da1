"""Synchronization methods on hand-built streams whose right answer is known, reading streams
from dumps, speed on a 10-minute recording, and one real recording read back."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from devrobot.data.samples import SyncedSamples
from devrobot.data.sync import (
    ARM_PARTS,
    STREAM_PARTS,
    Streams,
    chip_activity,
    streams_from_dumps,
    sync_interpolate,
    sync_thesis,
    thesis_ms_keys,
)
from devrobot.icub import (
    CENTRE_TAXEL_OFFSET,
    CHIP_SLOTS,
    PORT_SIZE,
    SKIN_PARTS,
    SLOTS_PER_CHIP,
    part_kind,
)
from devrobot.io.dump_parts import part_of_port
from devrobot.io.dump_writer import PortDumpWriter

EPOCH = 1_700_000_000.0


def width(part: str) -> int:
    return 16 if part in ARM_PARTS else PORT_SIZE[part_kind(part)]


def stamp(ms: float) -> float:
    """Epoch time of ``ms`` milliseconds (one expression everywhere: equal ms compare equal)."""
    return EPOCH + ms / 1000.0


def make_streams(spec: dict[str, list[tuple[float, float]]]) -> Streams:
    """part -> [(ms, value)]: each message fills its whole vector with ``value``."""
    stamps, values = {}, {}
    for part in STREAM_PARTS:
        rows = spec.get(part, [])
        stamps[part] = np.array([stamp(ms) for ms, _ in rows], dtype=np.float64)
        values[part] = np.array(
            [np.full(width(part), v, dtype=np.float64) for _, v in rows]
        ).reshape(len(rows), width(part))
    return Streams(stamps, values)


def skin_vector(part: str, chips: list[int], level: float = 80.0) -> np.ndarray:
    """A port vector with the centre taxel of the given chip numbers (CHIP_SLOTS order) on."""
    v = np.zeros(width(part))
    for chip in chips:
        v[CHIP_SLOTS[part_kind(part)][chip] * SLOTS_PER_CHIP + CENTRE_TAXEL_OFFSET] = level
    return v


# --------------------------------------------------------------------------------------------
# Streams, ports, chips
# --------------------------------------------------------------------------------------------


def test_streams_validate_parts_shapes_and_sort_by_stamp():
    base = make_streams({p: [(0, 1.0)] for p in STREAM_PARTS})
    stamps, values = dict(base.stamps), dict(base.values)
    with pytest.raises(ValueError, match="missing"):
        Streams({k: v for k, v in stamps.items() if k != "left_hand"}, values)
    with pytest.raises(ValueError, match=r"left_arm: values must be \(1, 16\)"):
        Streams(stamps, {**values, "left_arm": np.zeros((1, 15))})
    with pytest.raises(ValueError, match="finite"):
        Streams({**stamps, "right_arm": np.array([np.nan])}, values)
    unsorted = Streams(
        {**stamps, "left_arm": np.array([stamp(20), stamp(10)])},
        {**values, "left_arm": np.array([np.full(16, 2.0), np.full(16, 1.0)])},
    )
    assert np.all(np.diff(unsorted.stamps["left_arm"]) > 0)
    assert unsorted.values["left_arm"][0, 0] == 1.0
    assert unsorted.notes["resorted"] == {"left_arm": 2}
    shifted = base.shifted({"left_hand": 0.1})
    assert shifted.stamps["left_hand"][0] == pytest.approx(stamp(100))
    assert shifted.stamps["right_hand"][0] == base.stamps["right_hand"][0]


def test_chip_activity_reads_taxels_not_thermal_pads():
    v = np.zeros((3, 192))
    v[0, 0 * 12 + 6] = 50.0  # chip 0's thermal pad: never a touch
    v[1, 0 * 12 + 0] = 1.0  # chip 0, first taxel
    v[2, 8 * 12 + 11] = 9.0  # chip slot 8 = the hand's chip 5 (first palm chip)
    act = chip_activity("left_hand", v)
    assert act.shape == (3, 9)
    assert not act[0].any()
    assert act[1].tolist() == [True] + [False] * 8
    assert np.flatnonzero(act[2]).tolist() == [5]
    assert not chip_activity("left_hand", v, threshold=1.0)[1].any()


def write_dumps(root: Path, ports: list[str], stamp_mode: str = "tx+rx") -> None:
    for port in ports:
        part = part_of_port(port)
        n = 3 if part == "torso" else width(part)
        with PortDumpWriter(root, port, stamp=stamp_mode) as w:
            w.connect_event(EPOCH)
            for k in range(4):
                tx = EPOCH + 0.05 * k
                rx = tx + 0.002 if stamp_mode == "tx+rx" else None
                w.write(k, tx, np.full(n, float(k)), rx=rx)


def test_streams_from_dumps_maps_ports_by_name_and_records_stamp_kind(tmp_path):
    ports = [
        "/icub/left_arm/state:o",
        "/icub/right_arm/state:o",
        "/icub/skin/left_hand",
        "/icub/skin/left_forearm_comp",
        "/icub/skin/right_hand_comp",
        "/icub/skin/right_forearm_comp",
        "/icub/torso/state:o",
    ]
    write_dumps(tmp_path, ports)
    streams = streams_from_dumps(tmp_path)
    assert streams.ports["left_hand"] == "/icub/skin/left_hand"
    assert streams.notes["ignored_ports"] == ["/icub/torso/state:o"]
    assert set(streams.stamp_kind.values()) == {"tx"}
    assert streams.stamps["left_arm"] == pytest.approx(EPOCH + 0.05 * np.arange(4), abs=1e-6)
    assert streams.values["right_forearm"].shape == (4, 384)
    assert all(streams.problems[p].ok for p in STREAM_PARTS)
    rx = streams_from_dumps(tmp_path, prefer="rx")
    assert set(rx.stamp_kind.values()) == {"rx"}
    assert rx.stamps["left_arm"] - streams.stamps["left_arm"] == pytest.approx(0.002, abs=1e-6)
    # An explicit {port: part} (or {part: port}) mapping, and the same from a mapping of folders.
    swapped = streams_from_dumps(
        tmp_path,
        mapping={"/icub/skin/left_hand": "right_hand", "left_hand": "/icub/skin/right_hand_comp"},
    )
    assert swapped.ports["right_hand"] == "/icub/skin/left_hand"
    assert swapped.ports["left_hand"] == "/icub/skin/right_hand_comp"


def test_streams_from_dumps_reports_ambiguous_and_refuses_missing_ports(tmp_path):
    ports = [
        "/icubSim/left_arm/state:o",
        "/icubSim/right_arm/state:o",
        "/icubSim/skin/left_hand",
        "/icubSim/skin/left_hand_comp",
        "/icubSim/skin/left_forearm_comp",
        "/icubSim/skin/right_hand_comp",
    ]
    write_dumps(tmp_path, ports, stamp_mode="tx")
    with pytest.raises(ValueError, match="right_forearm"):
        streams_from_dumps(tmp_path)
    write_dumps(tmp_path, ["/icubSim/skin/right_forearm_comp"], stamp_mode="tx")
    streams = streams_from_dumps(tmp_path)  # the _comp port wins, the other is reported
    assert streams.ports["left_hand"] == "/icubSim/skin/left_hand_comp"
    assert "/icubSim/skin/left_hand" in streams.notes["ignored_ports"]
    assert any("/icubSim/skin/left_hand'" in n for n in streams.notes["reader_warnings"])
    chosen = streams_from_dumps(tmp_path, mapping={"left_hand": "/icubSim/skin/left_hand"})
    assert chosen.ports["left_hand"] == "/icubSim/skin/left_hand"
    with pytest.raises(ValueError, match="nose"):
        streams_from_dumps(tmp_path, mapping={"left_hand": "/icubSim/skin/nose"})
    with pytest.raises(ValueError, match="nose"):
        streams_from_dumps(tmp_path, mapping={"nose": "/icubSim/skin/left_hand"})


# --------------------------------------------------------------------------------------------
# Thesis method
# --------------------------------------------------------------------------------------------


def test_thesis_rounds_to_milliseconds_ties_to_even():
    ms = np.array([12.5, 13.5, 12.49, 12.501, 0.4, -0.6])
    keys = thesis_ms_keys(np.array([stamp(m) for m in ms])) - int(EPOCH * 1000)
    assert keys.tolist() == [12, 14, 12, 13, 0, -1]


def test_thesis_averages_duplicates_and_keeps_complete_rows():
    spec = {p: [(1000.2, 5.0)] for p in STREAM_PARTS}
    spec["left_arm"] = [(1000.2, 1.0), (1000.4, 3.0)]  # both round to 1000 ms
    spec["right_hand"] = [(1000.3, 4.0), (1012.0, 7.0)]  # a second, lonely row
    out = sync_thesis(make_streams(spec))
    assert isinstance(out, SyncedSamples) and len(out) == 1
    assert out.time[0] == pytest.approx(stamp(1000))
    assert np.all(out.joints[0, :16] == 2.0) and np.all(out.joints[0, 16:] == 5.0)
    assert np.all(out.skin["right_hand"][0] == 4.0)
    assert out.time_error[0] == pytest.approx(0.0002, abs=2e-6)  # 1000.4 - 1000.2 ms
    assert out.info["complete"] == 1 and out.info["filled"] == 0
    assert out.info["dropped"] == 1 and out.info["dropped_few"] == 1
    assert out.info["averaged"]["left_arm"] == 1 and out.info["averaged"]["right_hand"] == 0


def test_thesis_fills_three_of_six_from_above_first_then_below():
    spec = {
        # row 998 ms: 2 streams (dropped itself, but it can fill its neighbour)
        "right_arm": [(998, 1.0), (1000, 6.0)],
        "right_forearm": [(998, 2.0)],
        # row 999 ms: 3 streams; missing right_arm (above and below: above wins),
        # right_forearm (above only) and right_hand (below only)
        "left_arm": [(999, 3.0)],
        "left_hand": [(999, 4.0)],
        "left_forearm": [(999, 5.0)],
        # row 1000 ms: 2 streams
        "right_hand": [(1000, 7.0)],
    }
    out = sync_thesis(make_streams(spec))
    assert len(out) == 1 and out.time[0] == pytest.approx(stamp(999))
    assert np.all(out.joints[0, :16] == 3.0)
    assert np.all(out.joints[0, 16:] == 1.0)  # from the row above, not 6.0 from below
    assert np.all(out.skin["right_forearm"][0] == 2.0)
    assert np.all(out.skin["right_hand"][0] == 7.0)
    assert out.time_error[0] == pytest.approx(0.002, abs=2e-6)
    info = out.info
    assert (info["merged_rows"], info["complete"], info["filled"], info["dropped"]) == (3, 0, 1, 2)
    assert info["fills"] == {
        "left_arm": 0,
        "right_arm": 1,
        "left_hand": 0,
        "left_forearm": 0,
        "right_hand": 1,
        "right_forearm": 1,
    }


def test_thesis_drops_unfillable_rows_and_never_fills_from_a_fill():
    five = ["left_arm", "right_arm", "left_hand", "left_forearm", "right_forearm"]
    spec: dict[str, list[tuple[float, float]]] = {p: [(1001, 2.0)] for p in five}
    spec["right_hand"] = [(1000, 1.0)]  # fills row 1001 from above
    for p in ("left_arm", "right_arm", "left_hand"):  # row 1002: 3 streams
        spec[p].append((1002, 3.0))
    spec["left_arm"].append((1003, 4.0))  # row 1003: 1 stream
    out = sync_thesis(make_streams(spec))
    # Row 1002 lacks right_hand: row 1001 has it only as a fill, row 1003 not at all.
    assert len(out) == 1 and out.time[0] == pytest.approx(stamp(1001))
    assert np.all(out.skin["right_hand"][0] == 1.0)
    assert out.info["dropped_unfillable"] == 1 and out.info["dropped_few"] == 2


def test_thesis_with_rows_under_three_streams_only_gives_an_empty_table():
    out = sync_thesis(make_streams({"left_arm": [(1, 1.0)], "left_hand": [(1, 1.0)]}))
    assert (
        len(out) == 0
        and out.joints.shape == (0, 32)
        and out.skin["right_forearm"].shape == (0, 384)
    )


# --------------------------------------------------------------------------------------------
# Default method
# --------------------------------------------------------------------------------------------


def linear_arm_streams(rng: np.random.Generator, skin_ms: dict[str, np.ndarray]) -> Streams:
    """Arms on straight lines in time: joint j = j + 5 t (left), -j + 3 t (right), t after epoch."""
    stamps, values = {}, {}
    for side, (sign, slope) in zip(ARM_PARTS, [(1.0, 5.0), (-1.0, 3.0)]):
        ms = np.cumsum(rng.uniform(10.0, 30.0, size=120)) - 20.0
        t = np.array([stamp(m) for m in ms])
        stamps[side] = t
        values[side] = sign * np.arange(16)[None, :] + slope * (t - EPOCH)[:, None]
    for part in SKIN_PARTS:
        stamps[part] = np.array([stamp(m) for m in skin_ms[part]])
        values[part] = np.zeros((len(skin_ms[part]), width(part)))
    return Streams(stamps, values)


def test_interpolation_is_exact_on_linear_joint_trajectories():
    rng = np.random.default_rng(3)
    skin_ms = {p: 50.0 + np.cumsum(rng.uniform(30.0, 70.0, size=35)) for p in SKIN_PARTS}
    streams = linear_arm_streams(rng, skin_ms)
    out = sync_interpolate(streams)
    all_ms = np.unique(np.concatenate(list(skin_ms.values())))
    assert out.info["candidate_rows"] == all_ms.size
    # Only rows before a skin part's first sample or after its last lack a bracket.
    assert out.info["dropped"] == out.info["dropped_skin_gap"] <= 12
    assert out.info["dropped_joints"] == 0
    t = out.time - EPOCH
    expected_left = np.arange(16)[None, :] + 5.0 * t[:, None]
    expected_right = -np.arange(16)[None, :] + 3.0 * t[:, None]
    np.testing.assert_allclose(out.joints[:, :16], expected_left, atol=1e-5)
    np.testing.assert_allclose(out.joints[:, 16:], expected_right, atol=1e-5)
    assert np.all(out.time_error <= 0.05) and np.all(out.time_error > 0)
    assert out.method == "interpolate:interpolate:bracket"


def same_time_skin(ms: list[float]) -> dict[str, list[tuple[float, float]]]:
    return {p: [(m, 0.0) for m in ms] for p in SKIN_PARTS}


def test_nearest_mode_takes_the_nearer_arm_sample():
    spec = same_time_skin([0, 6, 15, 20])
    spec["left_arm"] = spec["right_arm"] = [(0, 0.0), (20, 1.0)]
    streams = make_streams(spec)
    near = sync_interpolate(streams, mode="nearest")
    assert near.joints[:, 0].tolist() == [0.0, 0.0, 1.0, 1.0]
    assert near.time_error == pytest.approx([0.0, 0.006, 0.005, 0.0], abs=2e-6)
    assert near.info["shared_instants"] == 4
    lin = sync_interpolate(streams)
    assert lin.joints[:, 0] == pytest.approx([0.0, 0.3, 0.75, 1.0], abs=1e-5)
    assert lin.time_error == pytest.approx([0.0, 0.014, 0.015, 0.0], abs=2e-6)


def test_rows_without_arm_samples_within_tolerance_are_dropped():
    spec = same_time_skin([0, 25, 40, 80, 125])
    spec["left_arm"] = spec["right_arm"] = [(0, 0.0), (80, 1.0)]
    streams = make_streams(spec)
    out = sync_interpolate(streams, tolerance=0.05)
    # 25 ms is 55 ms from the next arm sample; 125 ms has no arm sample after it.
    assert (out.time - EPOCH) == pytest.approx([0.0, 0.04, 0.08], abs=2e-6)
    assert out.info["dropped_joints"] == 2 and out.info["dropped"] == 2
    wide = sync_interpolate(streams, tolerance=0.08)
    assert len(wide) == 4 and wide.joints[1, 0] == pytest.approx(25 / 80, abs=1e-5)
    near = sync_interpolate(streams, tolerance=0.05, mode="nearest")
    assert len(near) == 5  # 125 ms is 45 ms from the last sample


def test_held_skin_parts_bracket_rule_and_zero_order_hold():
    touched = skin_vector("left_hand", [0])
    ms = [0, 20, 50, 70, 100]
    spec = same_time_skin(ms)
    arm = [(float(m), float(m)) for m in range(-10, 120, 10)]
    spec["left_arm"] = spec["right_arm"] = arm
    streams = make_streams(spec)
    hand_ms = [0, 50, 100]  # touched, touched, released
    streams.stamps["left_hand"] = np.array([stamp(m) for m in hand_ms])
    streams.values["left_hand"] = np.stack([touched, touched, np.zeros(192)])
    out = sync_interpolate(streams)
    # 20 ms: held between two touched samples -> kept, nearest (0 ms) used;
    # 70 ms: a release between 50 and 100 ms -> its left_hand label is unknowable -> dropped.
    assert (out.time - EPOCH) * 1000 == pytest.approx([0, 20, 50, 100], abs=2e-3)
    assert out.info["dropped_skin_transition"] == 1
    assert chip_activity("left_hand", out.skin["left_hand"])[:, 0].tolist() == [
        True,
        True,
        True,
        False,
    ]
    assert out.time_error[1] == pytest.approx(0.020, abs=2e-6)
    assert out.joints[1, 0] == pytest.approx(20.0, abs=1e-5)
    zoh = sync_interpolate(streams, hold="previous")
    assert len(zoh) == 5 and zoh.info["dropped_skin_transition"] == 0
    assert chip_activity("left_hand", zoh.skin["left_hand"])[3, 0]  # stale: held from 50 ms
    assert zoh.time_error[3] == pytest.approx(0.020, abs=2e-6)
    short = sync_interpolate(streams, hold="previous", tolerance=0.015)
    assert short.info["dropped_skin_gap"] == 2  # rows at 20 and 70 ms hold a 20 ms old sample


def test_latency_correction_shifts_the_pairing():
    spec = same_time_skin([12])  # skin stamped on receipt, sensed at 0 ms
    spec["left_arm"] = spec["right_arm"] = [(0, 0.0), (20, 1.0)]
    streams = make_streams(spec)
    raw = sync_interpolate(streams, mode="nearest")
    assert raw.joints[0, 0] == 1.0 and raw.time[0] == pytest.approx(stamp(12))
    latency = {p: 0.012 for p in SKIN_PARTS}
    fixed = sync_interpolate(streams, mode="nearest", latency=latency)
    assert fixed.joints[0, 0] == 0.0 and fixed.time[0] == pytest.approx(stamp(0), abs=2e-6)
    assert fixed.info["latency"]["left_hand"] == 0.012
    # Arm latency moves the arm samples the same way.
    arms_late = sync_interpolate(streams, latency={"left_arm": -0.010, "right_arm": -0.010})
    assert arms_late.joints[0, 0] == pytest.approx(0.1, abs=1e-5)  # arm samples at 10, 30 ms


def test_sync_interpolate_rejects_bad_arguments():
    streams = make_streams(same_time_skin([0]))
    with pytest.raises(ValueError, match="mode"):
        sync_interpolate(streams, mode="cubic")
    with pytest.raises(ValueError, match="hold"):
        sync_interpolate(streams, hold="forever")
    with pytest.raises(ValueError, match="tolerance"):
        sync_interpolate(streams, tolerance=0)
    with pytest.raises(ValueError, match="latency"):
        sync_interpolate(streams, latency={"nose": 0.01})
    empty = sync_interpolate(streams)  # no arm samples at all: every row dropped, no crash
    assert len(empty) == 0 and empty.info["dropped_joints"] == 1


# --------------------------------------------------------------------------------------------
# Speed
# --------------------------------------------------------------------------------------------


def ten_minute_streams(seed: int = 0) -> Streams:
    rng = np.random.default_rng(seed)
    stamps, values = {}, {}
    for part in STREAM_PARTS:
        lo, hi = (0.010, 0.030) if part in ARM_PARTS else (0.030, 0.070)
        n = int(600.0 / ((lo + hi) / 2))
        t = EPOCH + np.round(np.cumsum(rng.uniform(lo, hi, size=n)) * 240) / 240
        stamps[part] = np.round(t, 6)
        if part in ARM_PARTS:
            values[part] = rng.uniform(-90, 90, size=(n, 16))
        else:
            v = np.zeros((n, width(part)))
            on = rng.random(n) < 0.3
            v[on, :12] = 40.0
            values[part] = v
    return Streams(stamps, values)


def best_time(fn, repeat: int = 2) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def test_ten_minute_recording_syncs_in_well_under_a_second():
    streams = ten_minute_streams()
    assert len(streams.stamps["left_arm"]) == 30_000 and len(streams.stamps["left_hand"]) == 12_000
    assert best_time(lambda: sync_interpolate(streams)) < 1.0
    assert best_time(lambda: sync_thesis(streams)) < 1.0


# --------------------------------------------------------------------------------------------
# A real recording
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> Path:
    from devrobot.config import SessionConfig
    from devrobot.session import BabbleSession

    out = tmp_path_factory.mktemp("sync") / "run"
    BabbleSession(SessionConfig(duration=6.0, seed=2), out, progress=False).run()
    return out


@pytest.mark.physics
def test_real_recording_reads_and_syncs(recording):
    import json

    streams = streams_from_dumps(recording)
    summary = json.loads((recording / "summary.json").read_text())
    for part in STREAM_PARTS:
        assert len(streams.stamps[part]) == summary["samples_per_port"][streams.ports[part]]
        assert streams.stamp_kind[part] == "tx"
    default = sync_interpolate(streams)
    thesis = sync_thesis(streams)
    assert len(default) > 10 * len(thesis)
    # Every skin instant is a candidate row; nearly all survive.
    n_instants = np.unique(np.concatenate([streams.stamps[p] for p in SKIN_PARTS])).size
    assert default.info["candidate_rows"] == n_instants
    assert len(default) > 0.8 * n_instants
    for out in (default, thesis):
        assert np.all(np.diff(out.time) > 0) and np.all(out.time_error >= 0)
        assert np.all(out.time_error <= 0.05)
