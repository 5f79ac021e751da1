"""Dumps -> dataset end to end: `devrobot dataset build/info/validate/export` on a real
recording, the card's measured rates, the thesis JSON export, and the offline part running
without pybullet."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from devrobot.cli import main
from devrobot.config import SessionConfig
from devrobot.icub import SKIN_PARTS
from devrobot.io.dataset_files import read_dataset
from devrobot.session import BabbleSession

pytestmark = pytest.mark.physics


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("pipeline") / "run"
    BabbleSession(SessionConfig(duration=12.0, seed=5), out, progress=False).run()
    return out


@pytest.fixture(scope="module")
def dataset_dir(run_dir, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("pipeline") / "dataset"
    assert main(["dataset", "build", str(run_dir), "--out", str(out)]) == 0
    return out


def test_build_writes_a_card_with_both_measured_rates(dataset_dir, capsys):
    card = json.loads((dataset_dir / "card.json").read_text())
    for key in ("samples", "touch_samples", "unique_fraction", "rejected", "per_part"):
        assert key in card
    sync = card["sync"]
    assert sync["method"].startswith("interpolate")
    assert sync["mislabel_rate"] is not None and sync["mislabel_rate"] < 0.01
    assert sync["mislabel_rate_thesis"] is not None
    assert card["samples"] > 200 and 0 < card["touch_samples"] < card["samples"]
    assert all(not kinds for kinds in card["rejected"].values())  # our dumps are clean
    assert (dataset_dir / "chip_touch_map.png").stat().st_size > 10_000
    assert main(["dataset", "info", str(dataset_dir)]) == 0
    assert "mislabel rate" in capsys.readouterr().out


def test_thesis_sync_builds_too(run_dir, tmp_path):
    out = tmp_path / "thesis"
    assert main(["dataset", "build", str(run_dir), "--out", str(out), "--sync", "thesis"]) == 0
    card = read_dataset(out).card
    assert card["sync"]["method"] == "thesis"
    assert card["sync"]["mislabel_rate"] == card["sync"]["mislabel_rate_thesis"]


def test_replay_validation_agrees_with_the_labels(dataset_dir, capsys):
    assert main(["dataset", "validate", str(dataset_dir), "--replay", "--limit", "400"]) == 0
    out = capsys.readouterr().out
    touch = float(out.split("touch ")[1].split("%")[0])
    assert touch < 2.0, out  # touch / no-touch labels are re-felt in simulation
    worst = (dataset_dir / "replay_worst.csv").read_text().splitlines()
    assert worst[0] == "row,time,label_touch,replay_touch,chips_disagreeing"


def test_replay_catches_labels_paired_with_the_wrong_joints(dataset_dir):
    from devrobot.sim.replay import replay_labels

    dataset = read_dataset(dataset_dir)
    chips = np.hstack([dataset.chips(p) for p in SKIN_PARTS])
    touch_rows = np.flatnonzero(chips.any(axis=1))[:150]
    joints = dataset.joints[touch_rows]
    honest = replay_labels(joints, chips[touch_rows])
    rest = np.tile(dataset.joints[np.flatnonzero(~chips.any(axis=1))[0]], (len(touch_rows), 1))
    shuffled = replay_labels(rest, chips[touch_rows])  # touch labels on a no-touch pose
    assert honest.touch_disagreement_rate < 0.05
    assert shuffled.touch_disagreement_rate > 0.9


def test_export_thesis_json(dataset_dir, tmp_path):
    out = tmp_path / "thesis.json"
    assert main(["dataset", "export", str(dataset_dir), "--format", "thesis-json",
                 "--out", str(out)]) == 0  # fmt: skip
    payload = json.loads(out.read_text())
    dataset = read_dataset(dataset_dir)
    assert len(payload["samples"]) == len(dataset)
    first = payload["samples"][0]
    assert len(first["left-arm"]) == 16 and len(first["right-forearm"]) == 23
    np.testing.assert_allclose(first["left-arm"], dataset.joints[0, :16])


def test_build_runs_without_pybullet(run_dir, tmp_path):
    """The offline pipeline never imports pybullet (only --replay needs it)."""
    code = (
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('pybullet', 'pybullet_utils'):\n"
        "            raise ImportError('pybullet blocked')\n"
        "sys.meta_path.insert(0, Block())\n"
        "from devrobot.cli import main\n"
        f"sys.exit(main(['dataset', 'build', {str(run_dir)!r}, '--out', "
        f"{str(tmp_path / 'nopb')!r}]))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert read_dataset(tmp_path / "nopb").card["samples"] > 0


def test_strict_build_refuses_a_damaged_dump(run_dir, tmp_path):
    import shutil

    damaged = tmp_path / "damaged"
    shutil.copytree(run_dir, damaged)
    log = damaged / "icubSim_skin_left_hand_comp" / "data.log"
    lines = log.read_text().splitlines(keepends=True)
    lines[5] = "5 1700000000.1 0.0 0.0\n"  # wrong number of values
    log.write_text("".join(lines))
    assert main(["dataset", "build", str(damaged), "--out", str(tmp_path / "lenient")]) == 0
    card = read_dataset(tmp_path / "lenient").card
    assert sum(card["rejected"][str(log)].values()) == 1
    assert main(["dataset", "build", str(damaged), "--out", str(tmp_path / "s"), "--strict"]) == 2
    assert not (tmp_path / "s").exists()


@pytest.mark.slow
def test_ten_minute_session_to_a_validated_dataset(tmp_path):
    run = tmp_path / "run"
    BabbleSession(SessionConfig(duration=600.0, seed=1), run, progress=False).run()
    out = tmp_path / "dataset"
    assert main(["dataset", "build", str(run), "--out", str(out)]) == 0
    card = read_dataset(out).card
    assert card["sync"]["mislabel_rate"] < 0.001  # the goal for the default method
    assert card["sync"]["mislabel_rate_thesis"] is not None
    assert all(card["per_part"][part] > 0 for part in SKIN_PARTS)
    assert main(["dataset", "validate", str(out), "--replay", "--limit", "2000"]) == 0
    from devrobot.sim.replay import replay_labels

    dataset = read_dataset(out)
    rows = np.random.default_rng(1).choice(len(dataset), size=2000, replace=False)
    chips = np.hstack([dataset.chips(p) for p in SKIN_PARTS])[rows]
    result = replay_labels(dataset.joints[rows], chips, rows=rows)
    assert result.touch_disagreement_rate < 0.01  # measured 0.4 %
    assert result.part_disagreement_rate < 0.03  # measured 0.9 %
