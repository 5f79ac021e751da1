"""`devrobot sweep`: points of a grid / random search, each trained and scored on the
validation split only, one table with the best point, finished points skipped on a re-run."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from devrobot.cli import main
from devrobot.config import ConfigError
from devrobot.pipeline import selftouch
from devrobot.scale.sweep import load_sweep, sweep_points

TINY = """
kind = "sweep"
name = "tiny"
search = "{search}"
points = 3
seed = 2
metric = "bal.mean.acc_val"
[overrides]
"session.samples" = 300
"som.hand_grid" = [3, 3]
"som.forearm_grid" = [3, 4]
"som.epochs" = 10
"mrfsom.forearm_grid" = [4, 3]
"mrfsom.hand_grid" = [3, 3]
"mrfsom.forearm_sizes" = [1, 2]
"mrfsom.epochs" = 3
"bal.epochs" = 5
[grid]
"bal.hidden" = [8, 16]
"bal.learning_rate" = [0.02, 0.05]
[random]
"bal.hidden" = {{ int_uniform = [6, 20] }}
"bal.learning_rate" = {{ log_uniform = [0.01, 0.1] }}
"""


def _write(tmp_path, search="grid", extra=""):
    path = tmp_path / f"{search}.toml"
    path.write_text(TINY.format(search=search) + extra)
    return path


def test_grid_and_random_points(tmp_path):
    grid = sweep_points(load_sweep(_write(tmp_path)))
    assert grid == [
        {"bal.hidden": h, "bal.learning_rate": r} for h in (8, 16) for r in (0.02, 0.05)
    ]
    random = sweep_points(load_sweep(_write(tmp_path, "random")))
    assert random == sweep_points(load_sweep(_write(tmp_path, "random")))  # seeded
    assert len(random) == 3
    assert all(6 <= p["bal.hidden"] <= 20 and isinstance(p["bal.hidden"], int) for p in random)
    assert all(0.01 <= p["bal.learning_rate"] <= 0.1 for p in random)


@pytest.mark.parametrize(("text", "message"), [
    ('\n[grid]\n"bal.hiden" = [1]\n', "'bal.hiden' is not a SelfTouchConfig key"),
    ('metric = "bal.mean.acc_test"', "validation split only"),
    ('colour = 1\n', "unknown key"),
])  # fmt: skip
def test_bad_sweep_files_name_the_file_and_key(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    body = TINY.format(search="grid")
    if text.startswith("\n[grid]"):
        body = body.replace('"bal.hidden" = [8, 16]', '"bal.hiden" = [1]')
    elif text.startswith("metric"):
        body = body.replace('metric = "bal.mean.acc_val"', text)
    else:
        body = text + body
    path.write_text(body)
    with pytest.raises(ConfigError, match=message):
        load_sweep(path)


def test_sweep_scores_on_validation_only_writes_table_and_skips_done_points(
    tmp_path, monkeypatch, capsys
):
    rows = selftouch.TouchData.rows

    def no_test(self, split, **kwargs):
        assert split != "test", "the sweep read the test split"
        return rows(self, split, **kwargs)

    monkeypatch.setattr(selftouch.TouchData, "rows", no_test)
    path = _write(tmp_path)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--no-progress"]) == 0
    line = capsys.readouterr().out
    assert "sweep tiny: 4 points (grid over bal.hidden, bal.learning_rate), best" in line
    table = pd.read_parquet(out / "sweep.parquet")
    assert len(table) == 4 and table["best"].sum() == 1
    assert list(table["bal.hidden"]) == [8, 8, 16, 16]
    assert not [c for c in table.columns if "test" in c]
    best = json.loads((out / "best.json").read_text())
    assert best["score"] == table["score"].max()
    assert best["config"]["bal"]["hidden"] == best["params"]["bal.hidden"]
    assert (out / "sweep.png").stat().st_size > 10_000
    manifest = json.loads((out / "points" / "manifest.json").read_text())
    assert [t["status"] for t in manifest["tasks"]] == ["done"] * 4
    # a grid that grows: the finished points are skipped
    path.write_text(path.read_text().replace("[8, 16]", "[8, 16, 12]"))
    assert main(["sweep", str(path), "--out", str(out), "--no-progress"]) == 0
    table = pd.read_parquet(out / "sweep.parquet")
    assert len(table) == 6
    manifest = json.loads((out / "points" / "manifest.json").read_text())
    assert sum(bool(t.get("skipped")) for t in manifest["tasks"]) == 4
