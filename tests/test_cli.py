"""The `devrobot` command as a user runs it: the main job, and clear errors for bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from devrobot.cli import main


@pytest.mark.physics
def test_demo_runs_babbling_dataset_and_report(tmp_path, capsys):
    out = tmp_path / "demo"
    demo = ["demo", "--out", str(out), "--samples", "300", "--check-duration", "5", "--no-progress"]
    assert main(demo) == 0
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
    assert main(demo) == 0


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


# --- what a new user hit (issue 9) ---------------------------------------------------------------
REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def run_and_dataset(tmp_path_factory) -> tuple[Path, Path]:
    """A 6-s babbling run and its dataset with every skin sample as a row (about 5 s)."""
    from devrobot.config import SessionConfig
    from devrobot.session import BabbleSession

    root = tmp_path_factory.mktemp("cli")
    BabbleSession(SessionConfig(duration=6.0, seed=2), root / "run", progress=False).run()
    dataset = root / "dataset"
    assert (
        main(["dataset", "build", str(root / "run"), "--out", str(dataset), "--rows", "all"]) == 0
    )
    return root / "run", dataset


def test_report_on_a_folder_that_is_not_a_run_is_an_error(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["report", str(empty)]) == 2
    err = capsys.readouterr().err
    assert "not a babbling run folder" in err and "config.json" in err
    assert "yarpdatadumper folder per port" in err and "empty" in err
    dataset = tmp_path / "dataset"
    dataset.mkdir()
    (dataset / "schema_version").write_text("1\n")
    (dataset / "data.parquet").write_bytes(b"")
    assert main(["report", str(dataset)]) == 2
    assert f"dataset folder: `devrobot dataset info {dataset}`" in capsys.readouterr().err
    assert not (empty / "report").exists() and not (dataset / "report").exists()


@pytest.mark.physics
def test_dataset_build_errors_speak_in_cli_flags(run_and_dataset, tmp_path, capsys):
    run, dataset = run_and_dataset
    assert main(["dataset", "build", str(tmp_path / "nonexistent"), "--out", "x"]) == 2
    err = capsys.readouterr().err
    assert "nonexistent does not exist" in err and "yarpdatadumper" in err
    assert main(["dataset", "build", str(run), "--out", str(dataset)]) == 2
    err = capsys.readouterr().err
    assert "pass --overwrite" in err and "overwrite=True" not in err
    assert main(["dataset", "build", str(tmp_path), "--out", str(tmp_path / "d")]) == 2
    err = capsys.readouterr().err
    assert "--map PART=PORT" in err and "mapping=" not in err
    assert main(["dataset", "build", str(run), "--out", str(tmp_path / "d"), "--map", "a=b"]) == 2
    assert capsys.readouterr().err.startswith("devrobot: error: --map: ")


def test_config_errors_name_the_file_table_and_key(tmp_path, capsys):
    bad = tmp_path / "unknown_key.toml"
    bad.write_text('[skin]\ncolour = "red"\n')
    assert main(["babble", "--config", str(bad), "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert f"{bad}, table [skin]: unknown key(s) ['colour']; expected some of [" in err
    assert "'contact_margin'" in err
    wrong = tmp_path / "wrong.toml"
    wrong.write_text('seed = 1\n[babbling]\narms = 3\n[babbling.ranges]\nelbow = [0, "x"]\n')
    assert main(["babble", "--config", str(wrong), "--out", str(tmp_path / "x")]) == 2
    assert f"{wrong}, table [babbling], key arms: expected a string, got 3" in (
        capsys.readouterr().err
    )


def _help(argv: list[str], capsys) -> str:
    with pytest.raises(SystemExit) as stop:
        main([*argv, "--help"])
    assert stop.value.code == 0
    return capsys.readouterr().out


def test_each_action_has_its_own_help_with_defaults(capsys):
    from devrobot.config import SelfTouchConfig

    top = _help([], capsys)
    assert "The `devrobot` command." not in top and "Developmental robotics in PyBullet" in top
    build = _help(["dataset", "build"], capsys)
    assert "--sync" in build and "(default: interpolate)" in build
    assert "--replay" not in build and "--worst" not in build and "--format" not in build
    validate = _help(["dataset", "validate"], capsys)
    assert "--replay" in validate and "--sync" not in validate
    assert "runs/validate-<dataset name>" in validate and "exit code 1" in validate
    som = _help(["train", "som"], capsys)
    assert "--topology" in som and "(default: all four)" in som and "(default: 500)" in som
    assert "--hidden" not in som and "--touched" not in som and "--mask" not in som
    bal = _help(["train", "bal"], capsys)
    hidden = SelfTouchConfig().bal.hidden  # the help shows the experiment's settings
    assert "--hidden" in bal and f"(default: {hidden})" in bal and "--no-progress" in bal
    assert "--grid" not in bal and "--topology" not in bal
    demo = _help(["demo"], capsys)
    assert "The main job on defaults" in demo
    assert "(default: runs/demo)" in demo and "(default: 4000)" in demo and "(default: 1)" in demo
    assert "(default: None)" not in demo + som + bal + build + validate


def test_every_command_line_of_the_readme_parses():
    import shlex

    from devrobot.cli import _attach_dash_values, build_parser

    parser = build_parser()
    blocks = (REPO / "README.md").read_text().split("```")[1::2]  # the fenced code blocks
    lines = [line.split("#")[0] for block in blocks for line in block.splitlines()]
    commands = [line[line.index("devrobot ") :] for line in lines if "devrobot " in line]
    assert len(commands) >= 20
    for command in commands:
        args = parser.parse_args(_attach_dash_values(shlex.split(command)[1:]))
        assert callable(args.func), command


def test_grid_errors_say_what_is_wrong(tmp_path, capsys):
    out = str(tmp_path / "m")
    assert main(["train", "mrfsom", "--grid", "0x5", "--out", out]) == 2
    assert "--grid 0x5: each side must be >= 1, got rows 0" in capsys.readouterr().err
    assert main(["train", "mrfsom", "--grid", "-3x5", "--out", out]) == 2
    assert "--grid -3x5: each side must be >= 1, got rows -3" in capsys.readouterr().err
    assert main(["train", "mrfsom", "--grid", "4x-1", "--out", out]) == 2
    assert "got cols -1" in capsys.readouterr().err
    assert main(["train", "mrfsom", "--grid", "nine", "--out", out]) == 2
    assert "--grid takes ROWSxCOLS (e.g. 9x12), not 'nine'" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_interrupt_names_the_run_to_resume(monkeypatch, tmp_path, capsys):
    import devrobot.cli as cli

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "cmd_babble", interrupted)
    run = tmp_path / "my run"
    assert main(["babble", "--out", str(run)]) == 130
    err = capsys.readouterr().err
    assert f"`devrobot babble --resume '{run}'` continues" in err and "DIR" not in err
    monkeypatch.setattr(cli, "cmd_demo", interrupted)
    assert main(["demo", "--out", str(tmp_path / "d")]) == 130
    assert f"`devrobot demo --out {tmp_path / 'd'}` again resumes it" in capsys.readouterr().err


@pytest.mark.physics
def test_resume_with_a_shorter_duration_names_the_recorded_one(run_and_dataset, tmp_path, capsys):
    import shutil

    run, _ = run_and_dataset
    copy = tmp_path / "run"
    shutil.copytree(run, copy)
    config = (copy / "config.json").read_text()
    assert main(["babble", "--resume", str(copy), "--duration", "2", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "6 s are already recorded" in err and "cannot shorten a session to 2 s" in err
    assert (copy / "config.json").read_text() == config  # the recorded target is kept


@pytest.mark.physics
def test_validate_replay_writes_to_its_own_folder_with_a_verdict(
    run_and_dataset, tmp_path, monkeypatch, capsys
):
    _, dataset = run_and_dataset
    before = sorted(p.name for p in dataset.iterdir())
    monkeypatch.chdir(tmp_path)
    argv = ["dataset", "validate", str(dataset), "--replay", "--limit", "120"]
    code = main([*argv, "--max-touch", "100", "--max-parts", "100"])
    captured = capsys.readouterr()
    assert code == 0
    verdict = captured.out.strip().splitlines()[-1]
    assert verdict.startswith("PASS: the replay contradicts the touch label of ")
    assert "of 120 samples (pass <= 100%)" in verdict and "not a label error" in verdict
    out = tmp_path / "runs" / f"validate-{dataset.name}"
    assert (out / "replay_worst.csv").read_text().startswith("row,time,label_touch,")
    record = json.loads((out / "replay.json").read_text())
    assert record["passed"] and record["samples"] == 120 and record["part_tolerance"] == 1.0
    assert "replay" in captured.err and "120/120" in captured.err  # the progress bar
    assert sorted(p.name for p in dataset.iterdir()) == before  # nothing written into it
    # nothing may differ at all: fails (exit 1) unless the replay agrees on every sample
    code = main([*argv, "--max-touch", "0", "--max-parts", "0", "--no-progress",
                 "--out", str(tmp_path / "strict")])  # fmt: skip
    captured = capsys.readouterr()
    record = json.loads((tmp_path / "strict" / "replay.json").read_text())
    disagreeing = record["touch_disagreement_rate"] + record["part_disagreement_rate"] > 0
    assert code == (1 if disagreeing else 0) and captured.err == ""
    assert captured.out.splitlines()[-1].startswith("FAIL" if disagreeing else "PASS")
    assert main([*argv, "--out", str(dataset / "v")]) == 2
    assert "inside the dataset" in capsys.readouterr().err


@pytest.mark.physics
def test_validate_replay_fails_labels_paired_with_the_wrong_joints(
    run_and_dataset, tmp_path, capsys
):
    import shutil

    import pandas as pd

    from devrobot.io.dataset_files import JOINT_COLUMNS, NORMALIZED_COLUMNS

    _, dataset = run_and_dataset
    broken = tmp_path / "broken"
    shutil.copytree(dataset, broken)
    frame = pd.read_parquet(broken / "data.parquet")
    joints = [*JOINT_COLUMNS, *NORMALIZED_COLUMNS]
    frame[joints] = frame[joints].iloc[::-1].to_numpy()  # every label on another sample's pose
    frame.to_parquet(broken / "data.parquet")
    argv = ["dataset", "validate", str(broken), "--replay", "--limit", "150", "--no-progress"]
    assert main([*argv, "--out", str(tmp_path / "v")]) == 1
    assert capsys.readouterr().out.splitlines()[-1].startswith("FAIL: ")


@pytest.mark.physics
def test_train_bal_and_filter_show_progress_and_no_tensorflow_chatter(
    run_and_dataset, tmp_path, capsys
):
    import subprocess
    import sys

    _, dataset = run_and_dataset
    from devrobot.config import MRFSOMSettings, SOMSettings
    from devrobot.io.dataset_files import read_dataset
    from devrobot.pipeline import selftouch as st

    models = tmp_path / "models"  # tiny maps for the associator to read
    models.mkdir()
    data = st.touch_data(read_dataset(dataset))
    for chain in st.CHAINS:
        som = st.train_som(data, chain, SOMSettings(hand_grid=(3, 3), forearm_grid=(3, 3),
                                                   epochs=3), seed=0)  # fmt: skip
        st.save_som(models / f"som-{chain}.npz", som, chain)
    for kind in st.MRF_REGIONS:
        mrf = st.train_mrfsom(
            kind,
            MRFSOMSettings(forearm_grid=(4, 3), hand_grid=(3, 3), forearm_sizes=(1, 2), epochs=1),
            seed=0,
        )
        st.save_mrfsom(models / f"mrfsom-{kind}.npz", mrf, kind)
    capsys.readouterr()
    bal = ["train", "bal", str(dataset), "--touched", "right_hand", "--hidden", "8",
           "--epochs", "4", "--out", str(models / "bal-right_hand")]  # fmt: skip
    assert main(bal) == 0
    captured = capsys.readouterr()
    epochs = int(captured.out.split(" epochs, validation accuracy")[0].rsplit(" ", 1)[1])
    assert "train bal: right_hand, encoding" in captured.out and 1 <= epochs <= 4
    assert "train bal" in captured.err and f"{epochs}/{epochs}" in captured.err
    assert main([*bal, "--no-progress"]) == 0
    assert capsys.readouterr().err == ""
    # the filter in a fresh process, as a user runs it: TensorFlow's start-up lines are gone
    done = subprocess.run(
        [sys.executable, "-m", "devrobot.cli", "train", "filter", str(dataset), "--epochs", "2",
         "--out", str(models / "filter")],
        capture_output=True, text=True, cwd=REPO, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "\ntrain filter: 2 epochs, validation accuracy" in done.stdout
    for noise in ("cuInit", "NodeDef", "oneDNN", "absl", "cpu_feature_guard"):
        assert noise not in done.stderr, done.stderr
    assert "train filter" in done.stderr and "2/2" in done.stderr  # only the progress bar


def test_the_parser_names_the_pipelines_chains_and_regions():
    """The parser keeps its own copy (building it must not import the pipeline): the same."""
    from devrobot import cli
    from devrobot.pipeline import selftouch

    assert cli._CHAINS == list(selftouch.CHAINS)
    assert cli._MRF_REGIONS == selftouch.MRF_REGIONS
