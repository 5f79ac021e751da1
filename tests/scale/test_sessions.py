"""`devrobot babble --sessions N`: seeded sessions whose dumps do not depend on the worker
count, skipped when done, and `devrobot dataset build` over the run folder merging them with
per-session counts on the card."""

from __future__ import annotations

import json

import numpy as np
import pytest

from devrobot.cli import main
from devrobot.icub import SKIN_PARTS
from devrobot.io.dataset_files import JOINT_COLUMNS, TOUCHED_COLUMNS, chip_columns, read_dataset
from devrobot.scale import spawn_seeds

ARGS = ["babble", "--mode", "kinematic", "--samples", "80", "--seed", "3", "--sessions", "2",
        "--no-progress"]  # fmt: skip


def _dumps(session_dir):
    return {p.relative_to(session_dir).as_posix(): p.read_bytes()
            for p in sorted(session_dir.rglob("data.log"))}  # fmt: skip


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("sessions")
    assert main([*ARGS, "--out", str(root / "one")]) == 0
    assert main([*ARGS, "--workers", "2", "--out", str(root / "two")]) == 0
    return root


def test_sessions_are_seeded_from_the_run_seed_and_independent_of_workers(runs, capsys):
    seeds = spawn_seeds(3, 2)
    for k in range(2):
        one, two = runs / "one" / f"session-00{k}", runs / "two" / f"session-00{k}"
        assert json.loads((one / "config.json").read_text())["seed"] == seeds[k]
        assert _dumps(one) and _dumps(one) == _dumps(two)
        assert json.loads((two / "summary.json").read_text())["out_dir"] == str(two)
    assert _dumps(runs / "one" / "session-000") != _dumps(runs / "one" / "session-001")
    manifest = json.loads((runs / "two" / "manifest.json").read_text())
    assert [t["status"] for t in manifest["tasks"]] == ["done", "done"]
    assert [t["seed"] for t in manifest["tasks"]] == seeds
    capsys.readouterr()
    assert main([*ARGS, "--out", str(runs / "two")]) == 0  # done: nothing runs again
    assert "2 done (2 earlier)" in capsys.readouterr().out
    other_seed = [a if a != "3" else "4" for a in ARGS]
    assert main([*other_seed, "--out", str(runs / "two")]) == 2
    assert "another config or seed" in capsys.readouterr().err


def test_dataset_build_merges_the_sessions_with_counts_per_session(runs, tmp_path, capsys):
    assert main(["dataset", "build", str(runs / "one"), "--out", str(tmp_path / "d")]) == 0
    dataset = read_dataset(tmp_path / "d")
    card = dataset.card
    assert [s["id"] for s in card["sessions"]] == ["session-000", "session-001"]
    assert sum(s["samples"] for s in card["sessions"]) == card["samples"] == len(dataset.frame)
    assert sum(s["touch_samples"] for s in card["sessions"]) == card["touch_samples"]
    assert card["moves"]["moves"] == sum(s["moves"] for s in card["sessions"]) == 160
    assert set(dataset.frame["session"]) == {0, 1}
    assert "## Sessions" in (tmp_path / "d" / "card.md").read_text()
    # a session's rows are those of that session built alone (the split is drawn over all)
    assert main(["dataset", "build", str(runs / "one" / "session-001"), "--out",
                 str(tmp_path / "alone")]) == 0  # fmt: skip
    alone = read_dataset(tmp_path / "alone").frame
    mine = dataset.frame[dataset.frame["session"] == 1]
    columns = [*JOINT_COLUMNS, *TOUCHED_COLUMNS, *(c for p in SKIN_PARTS for c in chip_columns(p))]
    np.testing.assert_array_equal(mine[columns].to_numpy(), alone[columns].to_numpy())
