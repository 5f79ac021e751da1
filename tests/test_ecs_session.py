"""ECS recordings (seed 003) on real physics: the recording contract (one skin frame per 150 Hz
control step, aligned to its ground-truth row by tx - epoch_offset, >= 300 rest frames first,
labels and trial ids from the applied stimulus), every stimulus class moving the skin its own
way (opposite classes oppositely), the stimulus schedule, and a killed-and-resumed session
writing the same bytes as one that never stopped (which is also the same-seed check)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from devrobot.config import EcsSessionConfig
from devrobot.control.ecs_stimuli import StimulusPlayer, class_direction, schedule
from devrobot.data.ecs_features import ECS_CLASSES, recording_features
from devrobot.ecs_session import EcsDriver, EcsSession
from devrobot.io.groundtruth import read_groundtruth

CONFIG = EcsSessionConfig(samples_per_class=40, seed=5, settle_s=0.5, flush_interval=2.0)
PORTS = ("gtacHand_skin_o", "gtacHand_motors_state_o")


def _dump(run: Path, port: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(seq, tx, values) of a data.log."""
    rows = np.loadtxt(run / port / "data.log", ndmin=2)
    return rows[:, 0].astype(int), rows[:, 1], rows[:, 2:]


def _digest(run: Path) -> str:
    h = hashlib.sha256()
    for port in PORTS:
        h.update((run / port / "data.log").read_bytes())
    for chunk in sorted((run / "groundtruth").iterdir()):
        h.update(chunk.name.encode() + chunk.read_bytes())
    return h.hexdigest()


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> Path:
    run = tmp_path_factory.mktemp("ecs") / "gesture-0"
    EcsSession(CONFIG, run).run()
    return run


def test_the_recording_follows_the_contract(recorded):
    summary = json.loads((recorded / "summary.json").read_text())
    seq, tx, skin = _dump(recorded, PORTS[0])
    _, motor_tx, motors = _dump(recorded, PORTS[1])
    table = read_groundtruth(recorded)
    assert skin.shape[1] == 285 and motors.shape[1] == 6
    assert np.array_equal(skin, np.rint(skin))  # integer counts
    assert len(skin) == len(table["time"]) == summary["cycles"]
    np.testing.assert_array_equal(seq, np.arange(len(seq)))
    sim = tx - CONFIG.epoch_offset
    np.testing.assert_allclose(sim, table["time"], atol=2e-6)  # same instant
    np.testing.assert_allclose(np.diff(sim), 1 / 150, atol=2e-6)  # every 2nd step, exactly
    np.testing.assert_array_equal(motor_tx, tx)
    phase = table["record.phase"]
    assert (phase[:300] == "rest").all()
    assert list(pd.unique(phase)) == ["rest", "grasp", "settle", "stimulus"]
    trial = table["record.trial"]
    label = table["record.ecs_class"]
    assert ((trial >= 0) == (label != "")).all()
    assert ((trial >= 0) <= (phase == "stimulus")).all()
    counts = pd.Series(label[trial >= 0]).value_counts()
    assert set(counts.index) == set(ECS_CLASSES)
    assert (counts == CONFIG.samples_per_class).all()  # balanced
    assert summary["frames_per_class"] == dict.fromkeys(ECS_CLASSES, CONFIG.samples_per_class)
    # each trial is one class, contiguous
    for t in np.unique(trial[trial >= 0]):
        at = np.flatnonzero(trial == t)
        assert np.array_equal(at, np.arange(at[0], at[-1] + 1)) and len(set(label[at])) == 1
    force, torque = table["record.force_n"], table["record.torque_nm"]
    none = label == "none"
    assert not force[none].any() and not torque[none].any() and not force[trial < 0].any()
    assert summary["blowups"] == 0
    assert summary["grasp_stopped"]["thumb"] == "touch"
    assert table["object"][-1] == "gtac-bar" and table["contacts"][-1] >= 3


def test_each_stimulus_moves_the_skin_its_own_way(recorded):
    """Per trial: its frames' mean filtered signals minus the 15 frames before its onset (the
    grasp drifts a little between trials: each trial is compared with its own rest)."""
    _, _, skin = _dump(recorded, PORTS[0])
    table = read_groundtruth(recorded)
    features = recording_features(skin, swf=False)
    frames = features.frames.reshape(len(features.frames), -1)
    trial = table["record.trial"][features.first_frame :]
    label = table["record.ecs_class"][features.first_frame :]
    change = {}
    for t in np.unique(trial[trial >= 0]):
        at = np.flatnonzero(trial == t)
        before = frames[at[0] - 15 : at[0]].mean(axis=0)
        change[label[at[0]]] = (frames[at].mean(axis=0) - before).reshape(15, 19)
    still = np.abs(change["none"]).max()  # counts: holding still
    for name in ECS_CLASSES:
        if name != "none":
            assert np.abs(change[name]).max() > 4 * still, name
    for a, b in (("forward", "backward"), ("left", "right"), ("pull", "push"),
                 ("twist_cw", "twist_ccw")):  # fmt: skip
        sa_a, sa_b = change[a][:, 16:].ravel(), change[b][:, 16:].ravel()
        assert np.corrcoef(sa_a, sa_b)[0, 1] < -0.2, (a, b)  # the SA-II shift changes sign


def test_the_schedule_is_balanced_seeded_and_shaped_like_a_push():
    trials = schedule(500, np.random.default_rng(2))
    again = schedule(500, np.random.default_rng(2))
    assert trials == again
    per_class = {c: sum(t.frames for t in trials if t.ecs_class == c) for c in ECS_CLASSES}
    assert set(per_class.values()) == {500}
    assert [t.trial for t in trials] == list(range(len(trials)))
    assert len({t.ecs_class for t in trials[:9]}) > 3  # shuffled, not class by class
    player = StimulusPlayer(trials)
    frames = [player.next() for _ in range(player.total)]
    assert player.done
    ids = np.array([f[0] for f in frames])
    assert (ids[: trials[0].rest] == -1).all()
    for t in trials:
        if t.ecs_class == "none":
            continue
        at = np.flatnonzero(ids == t.trial)
        force_dir, torque_dir = class_direction(t.ecs_class)
        wrench = np.array([np.r_[frames[k][2], frames[k][3]] for k in at])
        along = wrench @ np.r_[force_dir, torque_dir]
        assert along[0] < 0.5 * along.max() and along[-1] < 0.5 * along.max()  # ramps
        assert (along > 0).all() and along.max() <= 1.15 * t.magnitude
        off = np.linalg.norm(wrench - along[:, None] * np.r_[force_dir, torque_dir], axis=1)
        assert (off <= 0.16 * along + 1e-12).all()  # a person's push: mostly on its axis


def test_a_killed_session_resumes_to_the_same_bytes(recorded, tmp_path):
    class Killed(Exception):
        pass

    driver = EcsDriver(CONFIG)
    cycle = driver.cycle
    calls = [0]

    def dying(*args):
        calls[0] += 1
        if calls[0] == 700:  # after the 4 s checkpoint, during the trials
            raise Killed
        return cycle(*args)

    driver.cycle = dying
    with pytest.raises(Killed):
        EcsSession(CONFIG, tmp_path / "killed", driver).run()
    resumed = EcsSession.resume(tmp_path / "killed").run()
    assert resumed.resumed
    assert _digest(tmp_path / "killed") == _digest(recorded)  # same seed, same bytes


def test_a_dropped_bar_ends_the_recording_and_says_so(tmp_path):
    """A push far beyond a person's (10 N along the fingers) pulls the bar out of the grasp: the
    trials after the drop are not recorded with labels the skin never felt, and the summary
    says when it dropped."""
    from dataclasses import replace

    driver = EcsDriver(CONFIG)
    driver.trials = [replace(t, magnitude=10.0, force_dir=(1.0, 0.0, 0.0), torque_dir=(0, 0, 0))
                     if t.ecs_class != "none" else t for t in driver.trials]  # fmt: skip
    driver.player = StimulusPlayer(driver.trials)
    summary = EcsSession(CONFIG, tmp_path / "gesture-0", driver).run()
    assert summary.dropped_at is not None and "BAR DROPPED" in summary.line()
    assert not driver.player.done  # trials were left unplayed
    gt = read_groundtruth(tmp_path / "gesture-0")
    after = np.asarray(gt["time"]) > summary.dropped_at
    assert after.sum() <= 2 and (np.asarray(gt["record.trial"])[after] == -1).all()
    held = np.asarray(gt["record.trial"]) >= 0
    start = np.asarray(gt["object_pose"])[held][0, :3]
    moved = np.linalg.norm(np.asarray(gt["object_pose"])[held][:, :3] - start, axis=1)
    assert moved.max() < 0.03  # labelled frames are of a bar (nearly) in the hand
