"""The grasp ground-truth sidecar: rows, driver records, chunks, resume."""

from __future__ import annotations

import json

import numpy as np
import pytest

from devrobot.io.groundtruth import GraspGroundTruthWriter, read_groundtruth

PADS, TENDONS, SERVOS = ["palm", "tip"], ["flexor"], ["s1", "s2", "s3"]


def writer(tmp_path, n_chunks: int = 0) -> GraspGroundTruthWriter:
    return GraspGroundTruthWriter(tmp_path, hand="toy", pads=PADS, tendons=TENDONS,
                                  servos=SERVOS, n_chunks=n_chunks)  # fmt: skip


def add(w: GraspGroundTruthWriter, k: int, obj: str | None, record: dict) -> None:
    pose = None if obj is None else np.arange(7.0) + k
    w.add(24 * k, 0.08 * k, obj, pose, k, np.full(2, k), np.full(1, 0.5), np.arange(3.0),
          record)  # fmt: skip


def test_rows_and_records_read_back(tmp_path):
    w = writer(tmp_path)
    add(w, 1, None, {"phase": "open", "closing": 0, "flex": [0.0, 0.0]})
    add(w, 2, "sphere-60", {"phase": "close", "closing": 5, "flex": [10.0, 20.0]})
    assert w.flush() == 1
    add(w, 3, "sphere-60", {"phase": "hold", "closing": 0, "flex": [160.0, 160.0]})
    assert w.flush() == 2 and w.flush() == 2  # nothing pending: no empty chunk
    gt = read_groundtruth(tmp_path)
    assert gt["meta"]["kind"] == "grasp" and gt["meta"]["pads"] == PADS
    np.testing.assert_array_equal(gt["step"], [24, 48, 72])
    assert list(gt["object"]) == ["", "sphere-60", "sphere-60"]
    assert np.isnan(gt["object_pose"][0]).all()
    np.testing.assert_array_equal(gt["object_pose"][2], np.arange(7.0) + 3)
    assert gt["pad_force"].shape == (3, 2) and gt["servo_deg"].shape == (3, 3)
    assert list(gt["record.phase"]) == ["open", "close", "hold"]
    np.testing.assert_array_equal(gt["record.closing"], [0, 5, 0])
    np.testing.assert_array_equal(gt["record.flex"][1], [10.0, 20.0])
    json.loads((tmp_path / "groundtruth" / "meta.json").read_text())


def test_resumed_writer_drops_chunks_after_its_checkpoint(tmp_path):
    w = writer(tmp_path)
    for k in range(3):
        add(w, k, None, {})
        w.flush()
    again = writer(tmp_path, n_chunks=1)
    add(again, 9, None, {})
    assert again.flush() == 2
    np.testing.assert_array_equal(read_groundtruth(tmp_path)["step"], [0, 24 * 9])


def test_bad_rows_name_the_step_and_what_is_wrong(tmp_path):
    w = writer(tmp_path)
    add(w, 1, None, {"phase": "open"})
    with pytest.raises(ValueError, match=r"step 48: keys/shapes .* differ"):
        add(w, 2, None, {"phase": "open", "extra": 1})
    with pytest.raises(ValueError, match=r"'nested' must be a number"):
        add(w, 3, None, {"nested": {"a": 1}})
    with pytest.raises(ValueError, match=r"pad_force has shape \(3,\), expected \(2,\)"):
        w.add(0, 0.0, None, None, 0, np.zeros(3), np.zeros(1), np.zeros(3))
    with pytest.raises(ValueError, match="object_pose needs 7 values"):
        w.add(0, 0.0, "x", np.zeros(3), 0, np.zeros(2), np.zeros(1), np.zeros(3))
