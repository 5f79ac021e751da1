"""Grasp recordings -> `dataset build --kind grasp`: real sessions, the grouped split, rejected
dump lines counted and located."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from devrobot.cli import main
from devrobot.config import GraspSessionConfig
from devrobot.control.grasp_script import ScriptedGrasp
from devrobot.data.grasp_dataset import GraspDatasetConfig
from devrobot.grasp_session import GraspSession
from devrobot.io.dataset_files import read_dataset
from devrobot.io.dump_problems import DumpFormatError
from devrobot.io.dump_reader import find_port_dumps, read_port_dump
from devrobot.io.groundtruth import read_groundtruth
from devrobot.pipeline.datasets import build_grasp_from_dumps

pytestmark = pytest.mark.physics

SESSIONS = [(1, "sphere-60"), (2, "sphere-60"), (3, "box-50x50x80"), (4, "cylinder-50"),
            (5, "box-50x50x80")]  # fmt: skip
PRESSURE = "tendonHand_pressure_o"


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> Path:
    """Five short scripted grasps (17 cycles, 1.36 s of sim each), one folder per session."""
    root = tmp_path_factory.mktemp("grasp-runs")
    for seed, obj in SESSIONS:
        driver = ScriptedGrasp(obj, close_cycles=8, hold_cycles=2, settle_cycles=2,
                               release_cycles=2)  # fmt: skip
        GraspSession(GraspSessionConfig(seed=seed), root / f"seed-{seed}", driver,
                     progress=False).run()  # fmt: skip
    return root


def test_recordings_become_one_row_per_control_step(runs, tmp_path):
    result = build_grasp_from_dumps(runs, tmp_path / "ds")
    dataset = read_dataset(tmp_path / "ds")
    frame = dataset.frame
    assert dataset.kind == "grasp" and result.card["sessions"] == 5
    assert len(frame) == 5 * 17 and result.card["sync"]["dropped_no_sample"] == 0
    assert set(frame["object"]) == {"", "sphere-60", "box-50x50x80", "cylinder-50"}
    assert (frame.loc[frame["object_present"], "contacts"] > 0).all()
    for session, (seed, _) in enumerate(SESSIONS):
        rows = frame[frame["session"] == session]
        run = runs / f"seed-{seed}"
        assert (rows["session_id"] == run.name).all() and (rows["seed"] == seed).all()
        gt = read_groundtruth(run)
        np.testing.assert_array_equal(rows["step"], gt["step"])
        assert list(rows["record:phase"]) == list(gt["record.phase"])
        # each row holds the latest pressure message at or before its control step
        data = read_port_dump(find_port_dumps(run)["/tendonHand/pressure:o"]).data
        pressure = rows[[c for c in frame.columns if c.startswith("pressure:")]].to_numpy()
        for k, t in enumerate(rows["time"]):
            latest = np.flatnonzero(data.tx <= t + 1e-5)[-1]
            np.testing.assert_array_equal(pressure[k], data.values[latest])
        assert (rows["age:pressure"] < 0.031).all()
    # the split unit is the session: none on two sides, and each side has sessions
    assert (frame.groupby("session")["split"].nunique() == 1).all()
    assert set(frame["split"]) == {"train", "val", "test"}
    assert all(len(s["splits"]) == 1 for s in result.card["per_session"])
    assert "grasp dataset: 85 control steps from 5 session(s)" in result.line()


def test_malformed_dump_line_is_counted_and_located(runs, tmp_path):
    run = tmp_path / "broken"
    shutil.copytree(runs / "seed-1", run)
    log = run / PRESSURE / "data.log"
    lines = log.read_text().splitlines(keepends=True)
    tokens = lines[4].split()
    lines[4] = " ".join(tokens[:5] + ["oops"] + tokens[6:]) + "\n"  # line 5, one bad value
    log.write_text("".join(lines))
    result = build_grasp_from_dumps(run, tmp_path / "ds")
    assert result.card["rejected"][str(log)] == {"non_numeric": 1}
    line, message = result.card["rejected_first"][str(log)]["non_numeric"]
    assert line == 5 and "oops" in message
    assert f"{log}:5:" in (tmp_path / "ds" / "card.md").read_text()
    assert "1 rejected dump lines" in result.line() and len(result.card) > 0
    assert len(read_dataset(tmp_path / "ds")) == 17  # the step takes the message before it
    with pytest.raises(DumpFormatError, match=rf"{log}:5:"):
        build_grasp_from_dumps(run, tmp_path / "strict", strict=True)


def test_cli_builds_with_kind_grasp_and_keeps_selftouch_the_default(runs, tmp_path, capsys):
    out = tmp_path / "cli"
    argv = ["dataset", "build", str(runs / "seed-3"), "--kind", "grasp", "--out", str(out)]
    assert main(argv) == 0
    assert "grasp dataset: 17 control steps from 1 session(s)" in capsys.readouterr().out
    assert main(["dataset", "info", str(out)]) == 0
    assert "Dataset card: grasp recordings" in capsys.readouterr().out
    assert main(argv) == 2 and "--overwrite" in capsys.readouterr().err
    assert main(["dataset", "build", str(runs / "seed-3"), "--out", str(tmp_path / "st")]) == 2
    assert "no dump found" in capsys.readouterr().err  # the self-touch build, as before
    assert main(["dataset", "build", str(tmp_path), "--kind", "grasp", "--out", "x"]) == 2
    assert "no grasp recording here" in capsys.readouterr().err


def test_split_by_object_groups_each_trial(runs, tmp_path):
    config = GraspDatasetConfig(split_by="object", seed=3)
    build_grasp_from_dumps(runs, tmp_path / "ds", config=config)
    frame = read_dataset(tmp_path / "ds").frame
    assert (frame.groupby("group")["split"].nunique() == 1).all()
    assert frame["group"].nunique() == 5  # one object per session here
