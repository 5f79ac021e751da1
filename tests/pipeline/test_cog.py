"""Cog's trials end to end: the slip label from ground truth, the in-memory grasp trial, a
tiny recording -> `dataset build --kind cog` (the contract's columns), resume, bad input."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import devrobot.cog_session as cog_session
from devrobot.cli import main
from devrobot.cog_trials import (
    GRASP_ACTIONS,
    RELEASE_S,
    SAMPLE_PERIOD,
    SLIP_THRESHOLD_M,
    sensor_columns,
    slip_label,
    slip_trial,
)
from devrobot.config import CogSessionConfig
from devrobot.data.cog_dataset import cog_frame_columns
from devrobot.io.dataset_files import read_dataset
from devrobot.models.cog_features import input_difference, slip_inputs
from devrobot.pipeline.cog import (
    build_cog_dataset,
    grasp_trial,
    record_grasps,
    record_hardness,
    record_session,
)
from devrobot.pipeline.cog_learning import (
    HOLD_FROM_S,
    finger_readings,
    slip_labels,
    slip_output,
    slip_rows,
)


def test_slip_label_is_the_object_moving_in_the_hand_now():
    """The cup is grasped, settles, slips (load or loosened grip) and is caught: `slip` is
    'moved more than SLIP_MOTION_M over the last 0.28 s' -- true while it moves, false once
    caught and still -- and `object_disp_m` still holds the displacement since the grip
    settled. The FSRs of the held grip read steadily (no contact chatter)."""
    tr = slip_trial("paper-cup", 4)  # a trial where the hand catches the cup
    assert not tr.info["missed"] and not tr.info["dropped"]
    assert np.allclose(np.diff(tr.time), SAMPLE_PERIOD)
    assert tr.slip.any() and (~tr.slip).sum() > 5
    assert tr.info["slipped_at"] is not None and tr.info["caught"]
    disp = tr.columns["object_disp_m"]
    # the samples where the hand saw the cup go (> 3 mm since the grip settled) and it was
    # still moving: the label is on for them, and a slipping stretch is a few samples
    first = int(np.flatnonzero(tr.slip)[0])
    assert tr.time[first] >= tr.info["slipped_at"] - 0.3
    run = first
    while run < len(tr.slip) and tr.slip[run]:
        run += 1
    assert run - first >= 2  # the slip lasts beyond one sample
    assert disp[run - 1] > SLIP_THRESHOLD_M
    caught = run + int(np.flatnonzero(disp[run:] < 1.5e-3)[0])  # the grip settled again
    assert not tr.slip[caught : caught + 3].any()  # caught: it no longer moves
    np.testing.assert_array_equal(tr.columns["slip"], tr.slip)
    # held grip before the slip: every finger FSR that touches stays within a few counts of
    # its neighbours (a chattering contact jumped 0 <-> 128 between samples)
    held = (tr.time > 2.2) & (tr.time < tr.info["slipped_at"])
    for c in [c for c in tr.columns if c.startswith("fsr:") and "palm" not in c]:
        v = tr.columns[c][held].astype(int)
        if v.max() > 20:
            assert v.min() > 0, c
            assert np.abs(np.diff(v)).max() < 25, (c, v.tolist())


def test_a_missed_slip_is_a_drop_that_the_finger_readings_show():
    """The hand misses the slip (seed 0): the cup slides out and falls. The trial records until
    it has touched nothing for 0.28 s; it is labelled slip while it goes, and the finger
    readings fall from the held grip to 0 -- the rows a too-light grasp gives in its hold test,
    which the slip network must learn as slip."""
    tr = slip_trial("paper-cup", 0)
    assert tr.info["missed"] and tr.info["dropped"] and not tr.info["caught"]
    fingers = finger_readings(tr.columns)
    X, y = slip_inputs(fingers), slip_labels(tr.slip)
    held = (tr.time > RELEASE_S + 0.6) & (tr.time < tr.info["slipped_at"])
    assert (fingers[held] > 20).all()  # the held grip reads on every finger
    assert fingers[-1].max() <= 2 and tr.slip[-3:].all()  # gone, and moving when it went
    gone = (X[:, 3:] == 0).all(axis=1) & (tr.time[: len(X)] >= HOLD_FROM_S)
    assert gone.any() and y[gone].all()  # rows of the fall: slip with zero readings
    assert input_difference(X[y]).min() <= -2  # the fall: a sensor drops two levels in 0.28 s
    assert HOLD_FROM_S == RELEASE_S


class _Net:
    """A stand-in slip network: its output is the largest later-step level over 5."""

    def predict_proba(self, X):
        return np.asarray(X)[:, 3:].max(axis=1) / 5.0


def test_slip_output_of_a_grasp_is_taken_over_its_hold_test():
    """S(x) looks at the rows from the support's release on: the fingers closing before it
    (readings rising from 0) are not a slip; the slip rows use the same window."""
    T = 20
    time = SAMPLE_PERIOD * np.arange(T)
    level = np.where(time < 1.0, 200, 30)  # a high reading while closing, low in the hold
    columns = {f"fsr:{f}_distal_a": level.copy() for f in ("index", "middle", "ring")}
    assert slip_output(_Net(), columns) == pytest.approx(1.0)  # the whole trace
    held = slip_output(_Net(), columns, time=time, start_s=RELEASE_S)
    assert held == pytest.approx(0.2)  # 30 counts -> 7-bit 15 -> level 1
    truth = np.zeros(T, bool)
    truth[3] = True  # a ground-truth "slip" while closing does not count either
    assert slip_output(None, columns, truth, time, RELEASE_S) == 0.0
    frame = pd.DataFrame({**columns, "time": time, "slip": truth})
    frame["kind"], frame["trial"] = "slip", 0
    rows = slip_rows(frame)
    assert len(rows.X) == int(np.sum(time[: T - 2] >= HOLD_FROM_S)) and not rows.y.any()
    assert len(slip_rows(frame, hold_from_s=None).X) == T - 2


def test_slip_label_window_and_settling():
    where = np.zeros((10, 3))
    where[5:, 0] = np.arange(5) * 0.002  # moves 2 mm per sample from sample 5
    where[8:, 0] = where[7, 0]  # caught at sample 7
    epochs = np.array([0, 0, 1, 1, 1, 1, 1, 1, 1, 1])
    label = slip_label(where, epochs)
    assert label.tolist() == [False] * 6 + [True, True, True, False]
    epochs[8:] = 2  # the grip settled again at sample 8: windows across it do not count
    assert not slip_label(where, epochs)[8:].any()
    assert not slip_label(where, np.zeros(10, int)).any()  # not settled yet: never a slip


def test_grasp_trial_api_and_outcomes():
    firm, light = grasp_trial("cog-8", 6, 0), grasp_trial("cog-8", 4, 0)
    assert set(firm.columns) == set(sensor_columns()) | {"slip", "object_disp_m"}
    assert firm.stable and not firm.crushed  # power-firm holds the hard object
    assert not light.stable and light.slip.any()  # power-light lets it slip out
    soft = grasp_trial("cog-1", 6, 0)
    assert soft.crushed  # power-firm crushes the softest one
    assert len(GRASP_ACTIONS) == 8
    with pytest.raises(ValueError, match="action must be 0..7"):
        grasp_trial("cog-8", 8, 0)


def test_tiny_recording_builds_the_cog_dataset(tmp_path):
    (run,) = record_grasps(["cog-8"], 6, 2, 1, tmp_path / "grasp")
    path = build_cog_dataset(run, tmp_path / "ds", seed=0)
    ds = read_dataset(path)
    assert ds.kind == "cog"
    frame = ds.frame
    assert list(frame.columns) == list(cog_frame_columns())
    assert frame["trial"].nunique() == 2 and set(frame["kind"]) == {"grasp"}
    assert (frame.groupby("trial")["split"].nunique() == 1).all()
    assert (frame["compliance"] == 5).all() and (frame["finger"] == "").all()
    # the dumps hold what the in-memory trial senses (same trial seed, same physics)
    again = grasp_trial("cog-8", 6, cog_session.trial_seed(1, 0))
    first = frame[frame["trial"] == frame["trial"].iloc[0]]
    np.testing.assert_array_equal(first[sensor_columns()].to_numpy(), again.values())
    np.testing.assert_allclose(first["time"].to_numpy(), again.time)
    np.testing.assert_array_equal(first["slip"].to_numpy(), again.slip)


def test_killed_run_resumes_to_the_same_bytes(tmp_path, monkeypatch):
    config = CogSessionConfig(kind="grasp", objects=("cog-8",), trials=2, seed=3, action=4)
    record_session(config, tmp_path / "whole")
    real = cog_session._run_plan

    def dies_on_second(p):
        if p.trial == 1:
            raise KeyboardInterrupt
        return real(p)

    monkeypatch.setattr(cog_session, "_run_plan", dies_on_second)
    with pytest.raises(KeyboardInterrupt):
        record_session(config, tmp_path / "killed")
    monkeypatch.setattr(cog_session, "_run_plan", real)
    summary = record_session(config, tmp_path / "killed")
    assert summary.resumed and summary.trials == 2
    for rel in ("cogHand_fsr_o/data.log", "cogHand_pot_o/data.log", "groundtruth/samples.csv",
                "groundtruth/trials.jsonl"):  # fmt: skip
        assert (tmp_path / "killed" / rel).read_bytes() == (tmp_path / "whole" / rel).read_bytes()


def test_bad_input_is_refused_before_anything_is_written(tmp_path, capsys):
    with pytest.raises(ValueError, match="unknown object 'nope'"):
        record_hardness(["cog-1", "nope"], 1, 1, tmp_path / "a")
    assert not (tmp_path / "a").exists()
    assert main(["cog", "hardness", "--objects", "nope", "--out", str(tmp_path / "b")]) == 2
    assert main(["cog", "hardness", "--objects", "9", "--out", str(tmp_path / "b")]) == 2
    assert main(["cog", "slip", "--slips", "0", "--out", str(tmp_path / "b")]) == 2
    assert not (tmp_path / "b").exists()
    assert "--objects" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    out = str(tmp_path / "ds")
    assert main(["dataset", "build", str(tmp_path / "empty"), "--kind", "cog", "--out", out]) == 2
    assert "no cog recording" in capsys.readouterr().err


def test_cli_records_a_hardness_curl_and_builds_its_dataset(tmp_path, capsys):
    run = str(tmp_path / "hard")
    args = ["cog", "hardness", "--objects", "cog-8", "--trials", "1", "--seed", "1",
            "--no-progress", "--out", run]  # fmt: skip
    assert main(args) == 0
    assert "cog hardness: 1 trials, 58 samples" in capsys.readouterr().out
    assert main(args) == 0  # finished: running again changes nothing
    assert "(resumed)" in capsys.readouterr().out
    ds = str(tmp_path / "ds")
    assert main(["dataset", "build", run, "--kind", "cog", "--out", ds]) == 0
    frame = read_dataset(ds).frame
    assert len(frame) == 58 and set(frame["finger"]) == {"middle"}
    assert frame["object_disp_m"].max() < 1e-3  # the experimenter held it


@pytest.mark.slow
@pytest.mark.parametrize("obj", ["cog-1", "cog-3", "cog-4", "cog-6", "cog-7", "cog-8"])
def test_every_class_has_actions_that_succeed_and_actions_that_fail(obj):
    ok = [a for a in range(8) if (t := grasp_trial(obj, a, 0)).stable and not t.crushed]
    assert 0 < len(ok) < 8


def test_two_workers_record_the_same_bytes_as_one(tmp_path):
    """Trials run through devrobot.scale (two local processes) are written in order, the same
    dumps as one process."""
    config = CogSessionConfig(kind="grasp", objects=("cog-8",), trials=2, seed=3, action=4)
    record_session(config, tmp_path / "one")
    cog_session.CogSession(config, tmp_path / "two", workers=2).run()
    for rel in ("cogHand_fsr_o/data.log", "groundtruth/samples.csv", "groundtruth/trials.jsonl"):
        assert (tmp_path / "two" / rel).read_bytes() == (tmp_path / "one" / rel).read_bytes()
