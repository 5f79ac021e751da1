"""The `devrobot` command as a user runs it: the main job, and clear errors for bad input."""

from __future__ import annotations

import json

import pytest

from devrobot.cli import main


@pytest.mark.physics
def test_demo_runs_babbling_dataset_and_report(tmp_path, capsys):
    out = tmp_path / "demo"
    assert (
        main(
            [
                "demo",
                "--out",
                str(out),
                "--samples",
                "300",
                "--check-duration",
                "5",
                "--no-progress",
            ]
        )
        == 0
    )
    printed = capsys.readouterr().out
    assert printed.strip().splitlines()[-1].startswith("demo: 300 babbling moves")
    session = (out / "seed-1" / "babble" / "report" / "report.md").read_text()
    assert "skin" in session.lower()
    card = json.loads((out / "seed-1" / "dataset" / "card.json").read_text())
    assert card["samples"] > 0
    report = (out / "report.md").read_text()
    assert "Table 5.1" in report and "seed-1/babble/report/report.md" in report
    results = json.loads((out / "results.json").read_text())
    assert results["seeds"] == [1] and "som.left_forearm.qe_train" in results["metrics"]
    assert "baseline.nearest_neighbour.success_strict" in results["metrics"]
    assert results["config"]["session"]["torso"]["hand_joints"] == "spread"
    # running it again resumes the finished session instead of failing
    assert (
        main(
            [
                "demo",
                "--out",
                str(out),
                "--samples",
                "300",
                "--check-duration",
                "5",
                "--no-progress",
            ]
        )
        == 0
    )


def test_bad_input_gives_a_clear_error_and_exit_code_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[skin]\nmode = "icubsim"\nbogus = 1\n')
    assert main(["babble", "--config", str(bad), "--out", str(tmp_path / "x")]) == 2
    assert "bogus" in capsys.readouterr().err
    assert main(["babble", "--config", str(tmp_path / "none.toml"), "--out", "x"]) == 2
    assert "config file not found" in capsys.readouterr().err
    assert main(["babble", "--mode", "sinusoidal", "--arm", "both", "--out", "x"]) == 2
    assert "left or right" in capsys.readouterr().err
    assert main(["dataset", "build", str(tmp_path), "--out", str(tmp_path / "d")]) == 2
    assert "no dump found" in capsys.readouterr().err


def test_bench_som_prints_both_comparisons_as_json(capsys):
    assert main(["bench", "som", "--quick", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["online"]["speedup"] > 0 and result["batch"]["speedup"] > 0
    assert "somoclu_measured" in result["batch"]
