"""Recorded haptic explorations and their dataset: `devrobot.pipeline.haptic.explore` records
explorations (seeds independent of workers and of the other objects), the haptic dataset has
exactly the contract's columns (one row per completed grasp, explorations whole in a split),
bad input is refused before anything is written, and a killed session resumes to the same
bytes. Tiny runs (2 grasps per exploration, a few simulated seconds)."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from devrobot.config import HapticCommanderConfig, HapticSessionConfig
from devrobot.haptic_session import HapticSession, explorer_for
from devrobot.io.dataset_files import read_dataset
from devrobot.pipeline.haptic import (
    build_haptic,
    build_haptic_dataset,
    exploration_seed,
    explore,
)
from devrobot.sim.hands.lucs import segment_names

TINY = HapticSessionConfig(commander=HapticCommanderConfig(grasps=2))


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> tuple[Path, list[Path]]:
    out = tmp_path_factory.mktemp("haptic") / "runs"
    return out, explore(["boccia", "block-1"], 1, 7, out, config=TINY)


@pytest.mark.physics
def test_explore_records_one_folder_per_exploration(recorded):
    out, runs = recorded
    assert runs == [out / "boccia-00", out / "block-1-00"]
    for run in runs:
        assert (run / "summary.json").exists()
        assert (run / "lucsHand_pressure_o" / "data.log").stat().st_size > 0
        line = (run / "lucsHand_pressure_o" / "data.log").read_text().splitlines()[0]
        assert len(line.split()) == 2 + 45  # seq, stamp, the 45 sensors
        motors = (run / "lucsHand_motors_state_o" / "data.log").read_text().splitlines()[0]
        assert len(motors.split()) == 2 + 8
    # seeds from the SeedSequence of (seed, object, k): not from the plan's order
    assert exploration_seed(7, "boccia", 0) != exploration_seed(7, "block-1", 0)
    assert exploration_seed(7, "boccia", 0) == exploration_seed(7, "boccia", 0)
    again = explore(["boccia"], 1, 7, out, config=TINY)  # finished: kept, not re-recorded
    assert again == [out / "boccia-00"]


@pytest.mark.physics
def test_haptic_dataset_has_the_contract_columns(recorded, tmp_path):
    out, runs = recorded
    path = build_haptic_dataset(runs, tmp_path / "ds", seed=0)
    dataset = read_dataset(path)
    assert dataset.kind == "haptic"
    frame = dataset.frame
    fixed = ["exploration", "session", "seed", "object", "shape", "grasp", "height", "lift_m",
             "wrist_deg"]  # fmt: skip
    joints = [f"joint:{s}" for s in segment_names()]
    assert list(frame.columns[: len(fixed)]) == fixed
    assert [c for c in frame.columns if c.startswith("joint:")] == joints
    pressure = [c for c in frame.columns if c.startswith("pressure:")]
    assert len(pressure) == 45 and pressure[0] == "pressure:f0_proximal_0"
    assert frame.columns[-1] == "split"
    assert len(frame) == 4  # 2 explorations x 2 grasps
    assert frame["exploration"].dtype == np.int64 and frame["grasp"].dtype == np.int64
    assert sorted(frame["exploration"].unique()) == [0, 1]
    assert set(frame.groupby("exploration")["object"].first()) == {"boccia", "block-1"}
    assert dict(zip(frame["object"], frame["shape"])) == {"boccia": "sphere", "block-1": "block"}
    assert frame.groupby("exploration")["split"].nunique().max() == 1
    assert (frame["grasp"].to_numpy() == [0, 1, 0, 1]).all()
    assert frame["wrist_deg"].tolist()[:2] == [-48.0, -24.0]
    assert frame[pressure].to_numpy().max() > 500  # the end of a grasp presses the sensors
    assert (frame[joints].abs().to_numpy() < 91).all()
    card = dataset.card
    assert card["per_object"] == {"block-1": 2, "boccia": 2}
    assert card["rejected"] and all(not kinds for kinds in card["rejected"].values())
    # the same from the folder, and a folder of something else is refused
    assert len(build_haptic(out, tmp_path / "ds2").card["runs"]) == 2
    with pytest.raises(FileNotFoundError, match="no haptic recording"):
        build_haptic(tmp_path / "ds", tmp_path / "ds3")


def test_unknown_object_is_refused_before_anything_is_written(tmp_path):
    out = tmp_path / "never"
    with pytest.raises(ValueError, match="unknown object 'nonsense'"):
        explore(["boccia", "nonsense"], 1, 1, out)
    assert not out.exists()
    with pytest.raises(ValueError, match="explorations"):
        explore(["boccia"], 0, 1, out)
    assert not out.exists()


class _Killed(Exception):
    pass


def _digest(run: Path) -> str:
    h = hashlib.sha256()
    for port in ("lucsHand_pressure_o", "lucsHand_motors_state_o"):
        h.update((run / port / "data.log").read_bytes())
    return h.hexdigest()


@pytest.mark.physics
def test_a_killed_session_resumes_to_the_same_bytes(tmp_path):
    config = HapticSessionConfig(object="cylinder", seed=11, flush_interval=1.0,
                                 commander=HapticCommanderConfig(grasps=1))  # fmt: skip
    whole = HapticSession(config, tmp_path / "whole").run()
    assert whole.grasps_completed == 1
    driver = explorer_for(config)
    cycle = driver.cycle
    calls = [0]

    def dying(*args):
        calls[0] += 1
        if calls[0] == 80:  # 1.6 s: after the first checkpoint, in the middle of the grasp
            raise _Killed
        return cycle(*args)

    driver.cycle = dying
    with pytest.raises(_Killed):
        HapticSession(config, tmp_path / "killed", driver).run()
    resumed = HapticSession.resume(tmp_path / "killed").run()
    assert resumed.resumed and resumed.grasps_completed == 1
    assert _digest(tmp_path / "killed") == _digest(tmp_path / "whole")


@pytest.mark.physics
def test_cli_builds_the_haptic_dataset_and_refuses_bad_objects(recorded, tmp_path, capsys):
    from devrobot.cli import main

    out, _ = recorded
    assert main(["dataset", "build", str(out), "--kind", "haptic", "--out",
                 str(tmp_path / "ds")]) == 0  # fmt: skip
    assert "haptic dataset: 4 grasps from 2 exploration(s)" in capsys.readouterr().out
    assert read_dataset(tmp_path / "ds").kind == "haptic"
    never = tmp_path / "never"
    assert main(["haptic", "explore", "--object", "nonsense", "--out", str(never),
                 "--no-progress"]) == 2  # fmt: skip
    assert "unknown object 'nonsense'" in capsys.readouterr().err and not never.exists()
    assert main(["haptic", "explore", "--out", str(never), "--no-progress"]) == 2
    assert not never.exists()
