"""`devrobot dataset regenerate --workers 2`: the recipe's seeds run as devrobot.scale tasks in
two processes and reproduce the lock written by the one-process run, byte for byte."""

from __future__ import annotations

import pytest

from devrobot.cli import main
from devrobot.pipeline.recipes import lock_path_for

RECIPE = """\
name = "tiny-parallel"
seeds = [4, 5]
[session]
mode = "kinematic"
samples = 60
[build]
sync = "interpolate"
seed = 2
"""


@pytest.mark.slow  # ~20 s of CPU: 4 sessions, 4 datasets, 2 worker start-ups
def test_parallel_regeneration_reproduces_the_lock(tmp_path, capsys):
    recipe = tmp_path / "tiny.toml"
    recipe.write_text(RECIPE)
    args = ["dataset", "regenerate", str(recipe)]
    assert main([*args, "--out", str(tmp_path / "one"), "--write-lock"]) == 0
    capsys.readouterr()
    assert main([*args, "--out", str(tmp_path / "two"), "--workers", "2"]) == 0
    captured = capsys.readouterr()
    assert "identical to" in captured.out and "on 2 local processes" in captured.err
    assert (tmp_path / "two" / "lock.json").read_bytes() == lock_path_for(recipe).read_bytes()
    assert (tmp_path / "two" / "seed-5" / "dataset" / "data.parquet").is_file()
