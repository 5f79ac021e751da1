"""`devrobot grasp learn / evolve` and the grasp recording through `dataset build --kind grasp`."""

from __future__ import annotations

import json

import pytest

from devrobot.cli import main

pytestmark = pytest.mark.physics


def test_learn_records_a_run_that_the_dataset_builder_reads(tmp_path, capsys):
    out = tmp_path / "grasp1"
    args = ["grasp", "learn", "--object", "cylinder-50", "--cycles", "40", "--seed", "2",
            "--out", str(out), "--no-progress"]  # fmt: skip
    assert main(args) == 0
    line = capsys.readouterr().out
    assert "no holding test in this run" in line and "learning.json" in line
    result = json.loads((out / "learning.json").read_text())
    assert result["object"] == "cylinder-50" and len(result["records"]) == 40
    assert "0" in result["weights_hidden_motor"]  # Fig. 7 / 10 snapshots
    assert (out / "figures" / "firing_per_cycle.png").stat().st_size > 0
    for port in ("tendonHand_bend_o", "tendonHand_pressure_o", "tendonHand_motors_state_o"):
        assert (out / port / "data.log").stat().st_size > 0
    assert main(args) == 2  # a finished run is not overwritten
    assert "finished run" in capsys.readouterr().err
    assert main(["dataset", "build", str(out), "--kind", "grasp", "--out",
                 str(tmp_path / "ds")]) == 0  # fmt: skip
    assert "40 control steps" in capsys.readouterr().out


def test_learn_refuses_an_unknown_object_before_writing(tmp_path, capsys):
    out = tmp_path / "bad"
    assert main(["grasp", "learn", "--object", "sphere-9x", "--out", str(out)]) == 2
    assert "unknown object 'sphere-9x'" in capsys.readouterr().err
    assert not out.exists()


def test_evolve_writes_best_and_resumes(tmp_path, capsys):
    config = tmp_path / "small.toml"
    config.write_text(
        'kind = "grasp_ligand"\nfitness_objects = ["cylinder-50"]\nworkers = 1\n'
        "[fitness_schedule]\ncycles = 60\ntilt_cycle = 10\nremove_cycle = 60\n"
        "snapshot_cycles = []\n"
    )
    args = ["grasp", "evolve", "--generations", "1", "--population", "2", "--config",
            str(config), "--out", str(tmp_path / "evo"), "--no-progress"]  # fmt: skip
    assert main(args) == 0
    assert "1 generations x 2" in capsys.readouterr().out
    best = json.loads((tmp_path / "evo" / "best.json").read_text())
    assert best["generation"] == 0 and "theta2" in best["spec"]
    saved = (tmp_path / "evo" / "checkpoint.json").read_text()
    assert main(args) == 0  # the same command again: replayed from the checkpoint, nothing re-run
    assert (tmp_path / "evo" / "checkpoint.json").read_text() == saved
