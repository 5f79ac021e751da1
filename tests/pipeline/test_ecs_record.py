"""`devrobot ecs record`: one folder per gesture through `devrobot.scale.map_calls`, seeds that
do not depend on the gesture count, a second call keeping finished sessions, another seed on
the same folder refused before anything runs, bad arguments refused."""

from __future__ import annotations

import json

import pytest

from devrobot.cli import main
from devrobot.pipeline.ecs_record import record, session_seed


@pytest.mark.slow
def test_ecs_record_writes_one_session_per_gesture(tmp_path, capsys):
    out = tmp_path / "ecs"
    args = ["ecs", "record", "--gestures", "2", "--samples-per-class", "3", "--seed", "4",
            "--out", str(out), "--workers", "2", "--no-progress"]  # fmt: skip
    assert main(args) == 0
    line = capsys.readouterr().out
    assert "ecs record: 2 gesture session(s)" in line and "54 labelled (6-6 per class)" in line
    for g in (0, 1):
        run = out / f"gesture-{g}"
        saved = json.loads((run / "config.json").read_text())["config"]
        assert saved["gesture"] == g and saved["seed"] == session_seed(4, g)
        summary = json.loads((run / "summary.json").read_text())
        assert summary["frames_per_class"] == dict.fromkeys(summary["frames_per_class"], 3)
        assert (run / "gtacHand_skin_o" / "data.log").exists()
    before = (out / "gesture-1" / "gtacHand_skin_o" / "data.log").read_bytes()
    assert record(out, gestures=2, samples_per_class=3, seed=4) == [
        out / "gesture-0",
        out / "gesture-1",
    ]
    assert (out / "gesture-1" / "gtacHand_skin_o" / "data.log").read_bytes() == before
    with pytest.raises(FileExistsError, match="another ECS recording"):
        record(out, gestures=1, samples_per_class=3, seed=5)


def test_ecs_record_refuses_bad_arguments(tmp_path):
    with pytest.raises(ValueError, match="gestures must be 1..4"):
        record(tmp_path, gestures=5, samples_per_class=10)
    with pytest.raises(ValueError, match="samples_per_class"):
        record(tmp_path, gestures=1, samples_per_class=1)
    assert main(["ecs", "record", "--gestures", "0", "--out", str(tmp_path / "x")]) != 0
    assert not (tmp_path / "x").exists()
    assert session_seed(1, 0) != session_seed(1, 1) and session_seed(1, 0) == session_seed(1, 0)
