"""Grasp dataset rows, synchronization and the grouped split, on hand-made arrays."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from devrobot.config import ConfigError
from devrobot.data.grasp_dataset import (
    GraspDatasetConfig,
    PortStream,
    _trial_objects,
    assign_splits,
    format_grasp_card,
    latest_at_or_before,
    make_grasp_card,
    session_rows,
)

EPOCH = 1_700_000_000.0
META = {"bends": ["b0", "b1"], "pads": ["palm"], "servos": ["s0", "s1", "s2"]}


def groundtruth(objects: list[str]) -> dict:
    n = len(objects)
    return {
        "meta": META,
        "step": 24 * np.arange(1, n + 1),
        "time": 0.08 * np.arange(1, n + 1),
        "object": np.array(objects),
        "contacts": np.array([2 if o else 0 for o in objects]),
        "record.phase": np.array(["open"] * n),
        "record.closing": np.arange(n),
        "record.flex": np.tile([1.0, 2.0], (n, 1)),
    }


def streams(n: int, late: float = 0.0) -> dict[str, PortStream]:
    """Messages every 20 ms from 30 ms (+ `late`) on; value = the message's index."""
    out = {}
    for name, width in (("bend", 2), ("pressure", 1), ("motors", 3)):
        stamps = EPOCH + 0.03 + late + 0.02 * np.arange(4 * n)
        values = np.repeat(np.arange(len(stamps), dtype=float)[:, None], width, axis=1)
        # %.6f stamps: the stamp of the message sensed at a control step rounds above it
        out[name] = PortStream(f"/h/{name}", np.round(stamps, 6), values)
    return out


def rows_of(objects, session=0, late=0.0, **config):
    return session_rows(
        groundtruth(objects), streams(len(objects), late), epoch_offset=EPOCH, session=session,
        session_id=f"s{session}", seed=session, config=GraspDatasetConfig(**config),
    )  # fmt: skip


def test_latest_at_or_before_with_tolerance():
    stamps = np.array([1.0, 2.0, 3.0])
    index, age = latest_at_or_before(stamps, np.array([0.5, 1.0, 2.5, 2.999995, 9.0]), 1e-5)
    np.testing.assert_array_equal(index, [-1, 0, 1, 2, 2])
    assert age[0] == np.inf and age[1] == 0.0 and age[2] == pytest.approx(0.5)
    assert age[3] == pytest.approx(-5e-6)


def test_each_control_step_takes_the_latest_message_of_every_port():
    rows = rows_of(["", "ball", "ball", ""])
    frame = rows.frame
    # control steps at 0.08 k s; messages at 0.03 + 0.02 m s: the latest is m = (0.08 k - 0.03)
    # / 0.02 rounded down, and the message at exactly 0.08 k counts (stamp rounding absorbed)
    np.testing.assert_array_equal(frame["bend:b0"], [2, 6, 10, 14])
    np.testing.assert_allclose(frame["age:bend"], [0.01, 0.01, 0.01, 0.01], atol=1e-6)
    np.testing.assert_array_equal(frame["servo:s2"], frame["pressure:palm"])
    assert list(frame["object"]) == ["", "ball", "ball", ""]
    assert list(frame["object_present"]) == [False, True, True, False]
    assert list(frame["trial_object"]) == ["ball"] * 4
    np.testing.assert_array_equal(frame["record:closing"], [0, 1, 2, 3])
    np.testing.assert_array_equal(frame["record:flex:1"], [2.0] * 4)
    assert str(frame["record:phase"].dtype) == "str"
    np.testing.assert_allclose(frame["time"], EPOCH + 0.08 * np.arange(1, 5))
    assert rows.sync["rows"] == 4 and rows.sync["dropped_no_sample"] == 0


def test_steps_without_a_message_or_with_a_stale_one_are_dropped_and_counted():
    rows = rows_of(["", "", "", ""], late=0.06)  # the first message comes at 0.09 s
    assert rows.sync["dropped_no_sample"] == 1 and rows.sync["rows"] == 3
    np.testing.assert_array_equal(rows.frame["cycle"], [1, 2, 3])
    stale = rows_of(["", "", ""], late=0.0, max_sample_age=0.005)  # ages are 10 ms
    assert stale.sync["dropped_stale"] == 3 and stale.sync["rows"] == 0


def test_a_port_of_the_wrong_width_is_an_error_naming_it():
    gt = groundtruth(["", ""])
    bad = streams(2)
    bad["pressure"] = PortStream("/h/pressure", bad["pressure"].stamps, np.zeros((8, 4)))
    with pytest.raises(ValueError, match="/h/pressure.*the sidecar names 1"):
        session_rows(gt, bad, epoch_offset=EPOCH, session=0, session_id="s", seed=0,
                     config=GraspDatasetConfig())  # fmt: skip


def test_trial_objects_fill_the_rows_around_a_placement():
    got = _trial_objects(np.array(["", "a", "a", "", "", "b", ""]))
    assert list(got) == ["a", "a", "a", "a", "a", "b", "b"]
    assert list(_trial_objects(np.array(["", ""]))) == ["", ""]


def sessions(n_sessions: int) -> pd.DataFrame:
    frames = []
    for s in range(n_sessions):
        objects = ["", "ball", "", "box", ""] if s % 2 else ["", "cup", ""]
        frames.append(rows_of(objects, session=s).frame)
    return pd.concat(frames, ignore_index=True)


@pytest.mark.parametrize("seed", range(8))
def test_split_by_session_never_puts_a_session_on_two_sides(seed):
    frame, info = assign_splits(sessions(10), GraspDatasetConfig(seed=seed))
    assert (frame.groupby("session")["split"].nunique() == 1).all()
    assert info["sessions_straddling"] == 0 and sum(info["groups"].values()) == 10
    assert set(frame["split"]) == {"train", "val", "test"}
    np.testing.assert_array_equal(frame["group"].to_numpy(), frame["session"].to_numpy())


def test_split_by_object_keeps_each_trial_together():
    config = GraspDatasetConfig(seed=1, split_by="object", test_fraction=0.4)
    frame, info = assign_splits(sessions(10), config)
    assert (frame.groupby("group")["split"].nunique() == 1).all()
    assert frame.groupby("group")["session"].nunique().max() == 1
    assert sum(info["groups"].values()) == 5 * 1 + 5 * 2  # cup sessions 1 trial, others 2
    odd = frame[frame["session"] == 1]  # "", ball, "", box, "": the gap goes with the ball
    sizes = odd.groupby("group")["object"].agg(lambda o: "|".join(o)).tolist()
    assert sizes == ["|ball|", "box|"]


def test_card_counts_and_names_rejected_lines():
    frame, info = assign_splits(sessions(4), GraspDatasetConfig())
    syncs = [rows_of(["", "cup", ""], session=s).sync | {"session_id": f"s{s}"} for s in range(4)]
    card = make_grasp_card(
        frame, config=GraspDatasetConfig(), split_info=info, sync=syncs,
        rejected={"run/p/data.log": {"non_numeric": 2}},
        rejected_first={"run/p/data.log": {"non_numeric": (7, "expected a number, got 'x'")}},
        hand="toy",
    )  # fmt: skip
    assert card["kind"] == "grasp" and card["samples"] == len(frame) == 16
    assert card["per_object"] == {"(none)": 10, "ball": 2, "box": 2, "cup": 2}
    assert card["per_phase"] == {"open": 16}
    assert card["rejected_first"]["run/p/data.log"]["non_numeric"] == [
        7,
        "expected a number, got 'x'",
    ]
    text = format_grasp_card(card)
    assert "run/p/data.log:7: expected a number" in text and "| non_numeric | 2 |" in text
    with pytest.raises(ConfigError, match="split_by"):
        GraspDatasetConfig(split_by="row")


def test_grasp_dataset_files_check_the_split_unit(tmp_path):
    from devrobot.io.dataset_files import DatasetError, read_dataset, write_dataset

    frame, info = assign_splits(sessions(6), GraspDatasetConfig(seed=2))
    card = {"kind": "grasp", "samples": len(frame)}
    write_dataset(tmp_path / "ok", frame, card=card, build={}, card_markdown="", kind="grasp")
    back = read_dataset(tmp_path / "ok")
    assert back.kind == "grasp" and back.schema_version == 1 and len(back) == len(frame)
    broken = frame.copy()
    first = broken.index[broken["session"] == 0][0]
    broken.loc[first, "split"] = "test" if broken.loc[first, "split"] != "test" else "train"
    with pytest.raises(DatasetError, match="group 0 straddles splits"):
        write_dataset(tmp_path / "bad", broken, card=card, build={}, card_markdown="",
                      kind="grasp")  # fmt: skip
    with pytest.raises(DatasetError, match="missing"):  # a grasp table is no self-touch table
        write_dataset(tmp_path / "st", frame, card={}, build={}, card_markdown="")
