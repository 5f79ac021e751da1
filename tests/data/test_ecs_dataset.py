"""The ECS dataset from recordings in the contract's layout (synthetic frames, real dumps and
sidecar): frames per class, alignment to the ground truth, trial ids unique across
recordings, unlabelled and rejected frames counted, clear errors on bad input."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "models"))
from ecs_recording import (  # noqa: E402
    GRASP_FRAMES,
    PAUSE_FRAMES,
    SETTLE_FRAMES,
    recording_arrays,
    write_session,
)

from devrobot.data.ecs_dataset import (  # noqa: E402
    GAP_GUARD,
    build_ecs_dataset,
    find_ecs_recordings,
    read_ecs_dataset,
)
from devrobot.data.ecs_features import ECS_CLASSES, recording_features  # noqa: E402
from devrobot.io.dump_problems import DumpFormatError  # noqa: E402

TRIALS = 2


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("ecs-runs")
    write_session(out, gestures=2, seed=5, trials_per_class=TRIALS, trial_frames=(20, 30))
    return out


@pytest.fixture(scope="module")
def built(runs, tmp_path_factory):
    out = tmp_path_factory.mktemp("ecs-ds") / "dataset"
    result = build_ecs_dataset(runs, out)
    return result, read_ecs_dataset(out)


def test_frames_per_class_trials_and_card(runs, built):
    result, dataset = built
    card = dataset.card
    assert [p.name for p in find_ecs_recordings(runs)] == ["gesture-0", "gesture-1"]
    assert card["recordings"] == 2 and card["trials"] == 2 * 9 * TRIALS
    assert card["trials_per_class"] == dict.fromkeys(ECS_CLASSES, 2 * TRIALS)
    table = dataset.table
    assert dataset.frames.shape == (len(table), 15, 33) and dataset.frames.dtype == np.float32
    for name, count in card["frames_per_class"].items():
        assert count == int((table["ecs_class"] == name).sum()) > 0
    assert sum(card["frames_per_gesture"].values()) == len(table)
    assert set(table["gesture"]) == {0, 1}
    # every frame outside a trial is counted, none kept: baseline, grasp, settle, pauses
    rec = card["per_recording"]["gesture-0"]
    assert rec["unlabelled_baseline"] == 300
    assert (
        rec["unlabelled_outside_trial"] == GRASP_FRAMES + SETTLE_FRAMES + 9 * TRIALS * PAUSE_FRAMES
    )
    assert (
        rec["frames"] + rec["unlabelled_baseline"] + rec["unlabelled_outside_trial"] == rec["rows"]
    )
    assert card["rejected"] and not any(card["rejected"].values())
    assert card["thresholds"]["t1"] == 60.0 and "T1 60" in (result.path / "card.md").read_text()
    assert "ecs dataset:" in result.line() and f"{2 * 9 * TRIALS} trials" in result.line()


def test_trial_ids_unique_across_recordings_and_splits_whole(built):
    _, dataset = built
    table = dataset.table
    # both recordings number their trials from 0: the dataset's ids must keep them apart
    assert set(table.loc[table.recording == 0, "source_trial"]) == set(
        table.loc[table.recording == 1, "source_trial"]
    )
    assert table.groupby("trial")["recording"].nunique().max() == 1
    assert table["trial"].nunique() == table.groupby(["recording", "source_trial"]).ngroups
    assert table.groupby("trial")["split"].nunique().max() == 1
    assert table.groupby("trial")["label"].nunique().max() == 1


def test_frames_are_aligned_with_their_ground_truth(built):
    _, dataset = built
    table = dataset.table
    # the same frames as Algorithm 1 + SWF on the recording's own arrays, row for row
    rng = np.random.default_rng([5, 1])
    raw, phases, trials, names = recording_arrays(rng, 1, trials_per_class=TRIALS,
                                                  trial_frames=(20, 30))  # fmt: skip
    features = recording_features(raw)
    rows = table.index[table.recording == 1]
    frame_index = table.loc[rows, "frame"].to_numpy()
    np.testing.assert_allclose(dataset.frames[rows], features.frames[frame_index - 300],
                               rtol=1e-6, atol=1e-4)  # fmt: skip
    assert (table.loc[rows, "ecs_class"].to_numpy() == names[frame_index]).all()
    assert (table.loc[rows, "source_trial"].to_numpy() == trials[frame_index]).all()
    np.testing.assert_allclose(table.loc[rows, "time"], frame_index / 150.0, atol=1e-9)
    pushed = table["ecs_class"] != "none"
    assert (table.loc[pushed, "force_n:x"] == 1.0).all() and (
        table.loc[~pushed, "force_n:x"] == 0
    ).all()


def _corrupt(run: Path, line: int) -> Path:
    data = run / "gtacHand_skin_o" / "data.log"
    lines = data.read_text().splitlines(keepends=True)
    head = lines[line - 1].split(" ")
    head[5] = "abc"  # a payload value that is not a number
    lines[line - 1] = " ".join(head)
    data.write_text("".join(lines))
    return data


def test_malformed_dump_line_names_file_and_line_or_is_counted(tmp_path):
    write_session(tmp_path / "runs", gestures=1, seed=6, trials_per_class=1)
    run = tmp_path / "runs" / "gesture-0"
    line = 300 + GRASP_FRAMES + SETTLE_FRAMES + 5  # inside the first trial
    data = _corrupt(run, line)
    with pytest.raises(DumpFormatError, match=rf"{data}:{line}:"):
        build_ecs_dataset(tmp_path / "runs", tmp_path / "strict", strict=True)
    result = build_ecs_dataset(tmp_path / "runs", tmp_path / "lenient")
    card = result.card
    assert sum(card["rejected"][str(data)].values()) == 1
    first = next(iter(card["rejected_first"][str(data)].values()))
    assert first[0] == line
    assert card["unlabelled"]["no_skin_frame"] == 1
    assert card["unlabelled"]["after_gap"] == GAP_GUARD  # the filter window spans the gap
    assert f"{data}:{line}:" in (result.path / "card.md").read_text()  # file:line: message


def test_misaligned_stamps_and_bad_input_are_errors(tmp_path):
    write_session(tmp_path / "runs", gestures=1, seed=7, trials_per_class=1)
    run = tmp_path / "runs" / "gesture-0"
    config = json.loads((run / "config.json").read_text())
    config["config"]["ports"]["epoch_offset"] += 0.5  # another clock: nothing lines up
    (run / "config.json").write_text(json.dumps(config))
    with pytest.raises(ValueError, match="have no skin frame at their instant"):
        build_ecs_dataset(run, tmp_path / "ds")
    del config["config"]["ports"]
    (run / "config.json").write_text(json.dumps(config))
    with pytest.raises(ValueError, match=r"config.json: .*epoch_offset"):
        build_ecs_dataset(run, tmp_path / "ds")
    with pytest.raises(FileNotFoundError, match="no ECS recording here"):
        build_ecs_dataset(tmp_path, tmp_path / "ds")
