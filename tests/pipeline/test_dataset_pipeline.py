"""Dumps -> dataset end to end: `devrobot dataset build/info/validate/export` on a real
recording, the card's measured rates, the thesis JSON export, the offline part running
without pybullet, and the rows and split by babbling move on real dynamic and kinematic
babbling (SPEC 3.1, 9)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from devrobot.cli import main
from devrobot.config import SessionConfig
from devrobot.data.moves import detect_moves, moves_from_groundtruth, select_settled
from devrobot.data.sync import streams_from_dumps, sync_interpolate
from devrobot.icub import SKIN_PARTS
from devrobot.io.dataset_files import read_dataset
from devrobot.io.groundtruth import read_groundtruth
from devrobot.session import BabbleSession

pytestmark = pytest.mark.physics


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """25 s of random-step babbling (about 35 moves), default torso."""
    out = tmp_path_factory.mktemp("pipeline") / "run"
    BabbleSession(SessionConfig(duration=25.0, seed=5), out, progress=False).run()
    return out


@pytest.fixture(scope="module")
def dataset_dir(run_dir, tmp_path_factory) -> Path:
    """The default build: one row per move (its settled pose) + mirrors."""
    out = tmp_path_factory.mktemp("pipeline") / "dataset"
    assert main(["dataset", "build", str(run_dir), "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def all_rows_dir(run_dir, tmp_path_factory) -> Path:
    """Every synchronized row (every skin sample) + mirrors."""
    out = tmp_path_factory.mktemp("pipeline") / "all"
    assert main(["dataset", "build", str(run_dir), "--out", str(out), "--rows", "all"]) == 0
    return out


def test_build_writes_a_card_with_both_measured_rates(dataset_dir, capsys):
    card = json.loads((dataset_dir / "card.json").read_text())
    for key in ("samples", "touch_samples", "unique_fraction", "rejected", "per_part"):
        assert key in card
    sync = card["sync"]
    assert sync["method"].startswith("interpolate")
    assert sync["mislabel_rate"] is not None and sync["mislabel_rate"] < 0.01
    assert sync["mislabel_rate_thesis"] is not None
    assert card["samples"] > 40 and 0 < card["touch_samples"] < card["samples"]
    assert card["moves"]["source"] == "groundtruth" and card["rows"] == "settled"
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


def test_replay_validation_agrees_with_the_labels(all_rows_dir, tmp_path, capsys):
    out = tmp_path / "validate"
    argv = ["dataset", "validate", str(all_rows_dir), "--replay", "--limit", "400", "--out"]
    assert main([*argv, str(out), "--no-progress"]) == 0
    verdict = capsys.readouterr().out.strip().splitlines()[-1]
    assert verdict.startswith("PASS"), verdict
    record = json.loads((out / "replay.json").read_text())
    assert record["touch_disagreement_rate"] < 0.02  # touch / no-touch labels are re-felt
    worst = (out / "replay_worst.csv").read_text().splitlines()
    assert worst[0] == "row,time,label_touch,replay_touch,chips_disagreeing"
    assert not (all_rows_dir / "replay_worst.csv").exists()  # never written into the dataset


def test_replay_of_a_sample_does_not_depend_on_the_samples_before_it(all_rows_dir):
    """PyBullet keeps contact points across teleports: each sample must be replayed as in a
    fresh world, whatever configuration came before."""
    from devrobot.sim.replay import replay_labels

    dataset = read_dataset(all_rows_dir)
    chips = np.hstack([dataset.chips(p) for p in SKIN_PARTS])
    rows = np.arange(len(dataset))  # consecutive samples: close configurations
    in_order = replay_labels(dataset.joints[rows], chips[rows]).replay_chips
    backwards = replay_labels(dataset.joints[rows[::-1]], chips[rows[::-1]]).replay_chips[::-1]
    np.testing.assert_array_equal(in_order, backwards)
    for k in (0, len(rows) // 2, len(rows) - 1):
        alone = replay_labels(dataset.joints[rows[[k]]], chips[rows[[k]]]).replay_chips[0]
        np.testing.assert_array_equal(in_order[k], alone)


def test_replay_catches_labels_paired_with_the_wrong_joints(all_rows_dir):
    from devrobot.sim.replay import replay_labels

    dataset = read_dataset(all_rows_dir)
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


# --- rows and split by babbling move ------------------------------------------------------------
def _epoch(run: Path) -> float:
    return float(json.loads((run / "config.json").read_text())["config"]["ports"]["epoch_offset"])


def _straddling(frame) -> int:
    return int((frame.groupby(["session", "move"])["split"].nunique() > 1).sum())


@pytest.fixture(scope="module")
def kinematic_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("pipeline") / "kinematic"
    BabbleSession(SessionConfig(mode="kinematic", samples=300, seed=2), out, progress=False).run()
    return out


@pytest.fixture(scope="module")
def kinematic_dir(kinematic_run, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("pipeline") / "kinematic-ds"
    assert main(["dataset", "build", str(kinematic_run), "--out", str(out)]) == 0
    return out


def test_no_move_straddles_the_split(dataset_dir, all_rows_dir, kinematic_dir):
    for path in (dataset_dir, all_rows_dir, kinematic_dir):
        dataset = read_dataset(path)
        assert set(dataset.frame["split"]) == {"train", "val", "test"}, path
        assert _straddling(dataset.frame) == 0, path
        assert dataset.card["split"]["kind"] == "move"
        assert dataset.card["split"]["leak"]["moves_straddling"] == 0
        assert dataset.card["splits"] == {
            k: dataset.card["split"][k] for k in dataset.card["splits"]
        }


def test_rows_settled_is_one_settled_pose_per_move(run_dir, dataset_dir):
    dataset = read_dataset(dataset_dir)
    frame = dataset.frame
    recorded = frame[~frame["mirrored"]]
    moves = dataset.card["moves"]
    assert recorded["move"].is_unique and recorded["settled"].all()
    assert len(recorded) == moves["moves_with_settled_row"] >= 25
    assert moves["unsettled_moves_dropped"] == moves["moves"] - moves["moves_with_settled_row"]
    mirrored = frame[frame["mirrored"]]
    assert sorted(mirrored["move"]) == sorted(recorded["move"])  # mirrors added after selection
    # Every selected row lies in its move's settled period in the sidecar, at its pose.
    gt = read_groundtruth(run_dir)
    control_dt = float(np.median(np.diff(gt["time"])))
    sim_time = recorded["time"].to_numpy() - _epoch(run_dir)
    joints = dataset.joints[~frame["mirrored"].to_numpy()]
    for t, move, q in zip(sim_time, recorded["move"], joints):
        steps = np.flatnonzero((gt["move"] == move) & gt["settled"])
        assert steps.size, move
        assert gt["time"][steps[0]] - control_dt < t <= gt["time"][steps[-1]] + 1e-6, move
        nearest = steps[np.argmin(np.abs(gt["time"][steps] - t))]
        assert np.abs(gt["motors_deg"][nearest, 3:35] - q).max() < 0.5, move
    settled_moves = np.unique(gt["move"][gt["settled"]])
    assert len(recorded) >= 0.9 * len(settled_moves)  # only moves the sync left no row of miss


def test_rows_all_keeps_every_synchronized_row(run_dir, all_rows_dir):
    synced = sync_interpolate(streams_from_dumps(run_dir))
    dataset = read_dataset(all_rows_dir)
    recorded = dataset.frame[~dataset.frame["mirrored"]]
    assert len(recorded) == len(synced) == dataset.card["moves"]["synced_rows"]
    assert len(dataset) == 2 * len(synced)
    np.testing.assert_array_equal(recorded["source_row"], np.arange(len(synced)))
    truth = moves_from_groundtruth(
        synced.time, read_groundtruth(run_dir), epoch_offset=_epoch(run_dir)
    )
    np.testing.assert_array_equal(recorded["move"], truth.move)
    np.testing.assert_array_equal(recorded["settled"], truth.settled)
    assert 0.1 < truth.settled.mean() < 0.7  # the dwell at each settled pose


def test_detected_moves_agree_with_the_sidecar(run_dir, tmp_path):
    """A sidecar move is found when exactly one detected move's selected row lies in it.
    Measured: this 25 s run 32 of 33 (97 %), none found twice; a 90 s run (seed 1) 122 of 127
    (96 %), none twice; 3 of its 5 misses (and this run's one) are moves the controller
    ended by its 2 s settle timeout with the arm still moving; in the other 2 the rows'
    joint speed never stayed under 2 deg/s for 50 ms, so they joined the next move."""
    import shutil
    from collections import Counter

    synced = sync_interpolate(streams_from_dumps(run_dir))
    truth = moves_from_groundtruth(
        synced.time, read_groundtruth(run_dir), epoch_offset=_epoch(run_dir)
    )
    found = detect_moves(synced.time, synced.joints)
    chosen, _ = select_settled(synced.time, found)
    truth_moves = np.unique(truth.move[truth.settled])
    hits = Counter(truth.move[chosen].tolist())
    once = sum(hits.get(int(m), 0) == 1 for m in truth_moves)
    twice = sum(n > 1 for n in hits.values())
    assert once >= 0.9 * len(truth_moves) and twice <= 0.05 * len(truth_moves), (once, twice)
    # Without the sidecar (a real robot's dumps) the build detects the moves itself.
    dumps = tmp_path / "dumps"
    shutil.copytree(run_dir, dumps, ignore=shutil.ignore_patterns("groundtruth", "*.bullet"))
    out = tmp_path / "detected"
    assert main(["dataset", "build", str(dumps), "--out", str(out)]) == 0
    dataset = read_dataset(out)
    assert dataset.card["moves"]["source"] == "detected" and _straddling(dataset.frame) == 0
    assert dataset.card["sync"]["mislabel_rate"] is None
    assert dataset.card["recorded_samples"] == len(chosen)


def test_move_split_leaks_far_less_than_a_random_row_split(all_rows_dir, dataset_dir):
    leak = read_dataset(all_rows_dir).card["split"]["leak"]
    # A random row split puts a row 20 ms away from almost every test row into training.
    assert leak["random_split_median_nn_distance"] < 0.002
    assert leak["random_split_share_within_0.005"] > 0.5
    assert leak["random_split_median_time_gap_s"] < 0.05
    assert leak["median_nn_distance"] > 20 * leak["random_split_median_nn_distance"]
    assert leak["share_within_0.005"] == 0.0 and leak["median_time_gap_s"] > 0.1
    settled = read_dataset(dataset_dir).card["split"]["leak"]
    assert settled["share_within_0.005"] == 0.0 and settled["median_nn_distance"] > 0.02


def test_build_is_deterministic(run_dir, all_rows_dir, tmp_path):
    again = tmp_path / "again"
    assert main(["dataset", "build", str(run_dir), "--out", str(again), "--rows", "all"]) == 0
    assert (again / "data.parquet").read_bytes() == (all_rows_dir / "data.parquet").read_bytes()
    assert (again / "card.json").read_bytes() == (all_rows_dir / "card.json").read_bytes()
    other = tmp_path / "other"
    args = ["--rows", "all", "--seed", "1", "--test-fraction", "0.3", "--val-fraction", "0"]
    assert main(["dataset", "build", str(run_dir), "--out", str(other), *args]) == 0
    dataset = read_dataset(other)
    assert dataset.card["splits"]["val"] == 0 and _straddling(dataset.frame) == 0
    groups = dataset.card["split"]["groups"]
    assert abs(groups["test"] / (groups["train"] + groups["test"]) - 0.3) < 0.05


def test_kinematic_samples_are_each_a_settled_move(kinematic_run, kinematic_dir, tmp_path):
    dataset = read_dataset(kinematic_dir)
    recorded = dataset.frame[~dataset.frame["mirrored"]]
    np.testing.assert_array_equal(recorded["move"], np.arange(300))  # sidecar move = sample k
    assert recorded["settled"].all() and dataset.card["moves"]["source"] == "groundtruth"
    every = tmp_path / "all"
    assert main(["dataset", "build", str(kinematic_run), "--out", str(every), "--rows", "all"]) == 0
    assert (every / "data.parquet").read_bytes() == (kinematic_dir / "data.parquet").read_bytes()
    assert dataset.card["split"]["leak"]["share_within_0.005"] == 0.0


@pytest.mark.slow
def test_ten_minute_session_to_a_validated_dataset(tmp_path):
    run = tmp_path / "run"
    BabbleSession(SessionConfig(duration=600.0, seed=1), run, progress=False).run()
    out = tmp_path / "dataset"
    assert main(["dataset", "build", str(run), "--out", str(out), "--rows", "all"]) == 0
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
