"""Dataset recipes (`devrobot dataset regenerate`): a tiny kinematic recipe regenerates to the
same lock twice, a tampered lock is an error naming the figure, a killed seed resumes to the
same bytes, bad recipe keys name the file and the key, and the committed recipe matches its
lock."""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import pytest
import tomllib

from devrobot.cli import main
from devrobot.config import ConfigError
from devrobot.data.preprocess import PreprocessConfig
from devrobot.pipeline.recipes import (
    BuildOptions,
    Recipe,
    card_figures,
    compare_locks,
    load_recipe,
    lock_path_for,
    read_lock,
    recipe_digest,
    run_recipe,
)

REPO = Path(__file__).resolve().parents[2]

TINY = """\
name = "tiny"
seeds = [1, 2]

[session]
mode = "kinematic"
samples = 150

[session.torso]
hand_joints = "spread"

[build]
sync = "interpolate"
normalization = "thesis"
seed = 3
"""


def write_recipe(folder: Path, text: str = TINY, name: str = "tiny") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.toml"
    path.write_text(text)
    return path


# --- pure: recipe parsing, figures, comparison --------------------------------------------------
def test_recipe_round_trips_and_takes_every_preprocess_field(tmp_path):
    recipe, digest = load_recipe(write_recipe(tmp_path))
    assert recipe.name == "tiny" and recipe.seeds == (1, 2)
    assert recipe.session.mode == "kinematic" and recipe.session.torso.hand_joints == "spread"
    assert recipe.session_for(2).seed == 2 and recipe.build.preprocess.seed == 3
    assert Recipe.from_dict(recipe.to_dict()) == recipe
    assert digest == recipe_digest(tomllib.loads(TINY))
    edited = write_recipe(
        tmp_path / "edited", "# a comment\n" + TINY.replace("[build]", "\n[build]")
    )
    assert load_recipe(edited)[1] == digest  # comments and layout do not count
    # the build table passes any PreprocessConfig field on (new fields need no code here)
    table = {"sync": "thesis", **dataclasses.asdict(PreprocessConfig(mirror=False, seed=7))}
    options = BuildOptions.from_dict(table)
    assert options.sync == "thesis" and options.preprocess == PreprocessConfig(mirror=False, seed=7)
    assert options.to_dict() == table


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('hand_joints = "spread"', 'hand_jionts = "spread"',
         r"bad\.toml, table \[session\.torso\]: unknown key.*hand_jionts"),
        ('normalization = "thesis"', 'normalisation = "thesis"',
         r"bad\.toml\.build.*normalisation"),
        ('sync = "interpolate"', 'sync = "cubic"', r"bad\.toml\.build.*sync must be one of"),
        ("samples = 150", 'samples = "many"',
         r"bad\.toml, table \[session\], key samples: expected an integer"),
        ('mode = "kinematic"', 'mode = "kinematic"\nseed = 4', r"bad\.toml\.session\.seed"),
        ("seeds = [1, 2]", "seeds = [1, 1]", r"bad\.toml: seeds must be .*distinct"),
        ("seeds = [1, 2]", "seeds = [1, 2]\ncolour = 1", r"bad\.toml: unknown key.*colour"),
        ("seeds = [1, 2]\n", "", r"bad\.toml: missing key 'seeds'"),
    ],
)  # fmt: skip
def test_bad_recipe_key_names_file_and_key(tmp_path, old, new, message):
    assert old in TINY
    path = write_recipe(tmp_path, TINY.replace(old, new), name="bad")
    with pytest.raises(ConfigError, match=message):
        load_recipe(path)


def test_bad_recipe_fails_before_anything_runs(tmp_path, capsys):
    path = write_recipe(tmp_path, TINY.replace("normalization", "normalisation"), name="bad")
    out = tmp_path / "out"
    assert main(["dataset", "regenerate", str(path), "--out", str(out), "--write-lock"]) == 2
    assert "bad.toml.build" in capsys.readouterr().err and not out.exists()
    good = write_recipe(tmp_path)  # no lock beside it: checking fails at once, naming the lock
    assert main(["dataset", "regenerate", str(good), "--out", str(out)]) == 2
    assert "tiny.lock.json: no lock file" in capsys.readouterr().err and not out.exists()


def test_card_figures_are_generic():
    card = {
        "samples": 10, "touch_samples": 4, "new_figure": 0.5, "schema_version": 2,
        "per_part": {"left_hand": 3}, "splits": {"train": 6, "val": 2, "test": 2},
        "per_chip": {"left_hand": [1, 2]}, "rejected": {"/abs/path/data.log": {}},
        "normalization": {"name": "thesis", "ranges": [[0, 1]], "clipped": {"a": 0}},
    }  # fmt: skip
    figures = card_figures(card)
    assert figures == {
        "samples": 10, "touch_samples": 4, "new_figure": 0.5, "schema_version": 2,
        "per_part": {"left_hand": 3}, "splits": {"train": 6, "val": 2, "test": 2},
        "normalization": {"name": "thesis"},
    }  # fmt: skip


def test_compare_names_seed_figure_expected_and_got():
    entry = {"data_sha256": "aa", "dumps_sha256": "bb", "card": {"samples": 10, "splits": {}}}
    lock = {"lock_version": 1, "recipe": "r", "recipe_sha256": "x", "seeds": {"1": entry}}
    assert compare_locks(lock, json.loads(json.dumps(lock))) == []
    got = json.loads(json.dumps(lock))
    got["seeds"]["1"]["card"]["samples"] = 11
    got["seeds"]["1"]["card"]["leakage"] = 0.0  # a figure the build added since
    got["seeds"]["1"]["card"]["samples_float"] = 1.0
    lock["seeds"]["1"]["card"]["samples_float"] = 1  # 1 is not 1.0: the card's types changed
    got["seeds"]["2"] = entry
    lines = [d.line() for d in compare_locks(lock, got)]
    assert lines == [
        "seed 1: card.leakage: expected (absent), got 0.0",
        "seed 1: card.samples: expected 10, got 11",
        "seed 1: card.samples_float: expected 1, got 1.0",
        "seed 2: made, not in the lock",
    ]
    got["recipe_sha256"] = "y"
    assert compare_locks(lock, got)[0].line() == 'recipe_sha256: expected "x", got "y"'


def test_committed_recipe_matches_its_lock():
    path = REPO / "datasets" / "selftouch-v1.toml"
    recipe, digest = load_recipe(path)
    assert recipe.session.mode == "kinematic" and recipe.session.samples == 10_000
    assert recipe.session.torso.hand_joints == "spread" and recipe.seeds == (1, 2, 3, 4, 5)
    lock = read_lock(lock_path_for(path))
    assert lock["recipe"] == recipe.name == "selftouch-v1"
    assert lock["recipe_sha256"] == digest, "recipe edited without --write-lock"
    assert sorted(lock["seeds"], key=int) == [str(s) for s in recipe.seeds]
    for entry in lock["seeds"].values():
        assert len(entry["data_sha256"]) == 64 and entry["card"]["samples"] > 0


# --- regenerating (real babbling + build) -------------------------------------------------------
@pytest.fixture(scope="module")
def made(tmp_path_factory) -> tuple[Path, Path]:
    """The tiny recipe regenerated once with --write-lock: (recipe path, output dir)."""
    folder = tmp_path_factory.mktemp("recipes")
    recipe = write_recipe(folder)
    out = folder / "first"
    assert main(["dataset", "regenerate", str(recipe), "--out", str(out), "--write-lock"]) == 0
    return recipe, out


@pytest.mark.physics
def test_regenerates_twice_to_the_same_lock(made, tmp_path, capsys):
    recipe, first = made
    lock = json.loads(lock_path_for(recipe).read_text())
    assert set(lock["seeds"]) == {"1", "2"}
    one, two = lock["seeds"]["1"], lock["seeds"]["2"]
    assert one["data_sha256"] != two["data_sha256"] and one["dumps_sha256"] != two["dumps_sha256"]
    assert one["card"]["recorded_samples"] == 150 and one["card"]["seed"] == 3
    assert sum(one["card"]["splits"].values()) == one["card"]["samples"]
    capsys.readouterr()
    second = tmp_path / "second"
    assert main(["dataset", "regenerate", str(recipe), "--out", str(second)]) == 0
    captured = capsys.readouterr()
    assert captured.out.count("\n") == 1 and "identical to" in captured.out
    assert "seed 2: dataset:" in captured.err  # progress on stderr
    assert (second / "lock.json").read_bytes() == (first / "lock.json").read_bytes()
    assert (second / "lock.json").read_bytes() == lock_path_for(recipe).read_bytes()


@pytest.mark.physics
def test_tampered_lock_is_an_error_naming_the_figure(made, tmp_path, capsys):
    recipe, out = made
    copy = write_recipe(tmp_path, recipe.read_text())
    lock = json.loads(lock_path_for(recipe).read_text())
    touched = lock["seeds"]["2"]["card"]["per_part"]["left_hand"]
    lock["seeds"]["2"]["card"]["per_part"]["left_hand"] = touched + 1
    lock_path_for(copy).write_text(json.dumps(lock))
    capsys.readouterr()
    assert main(["dataset", "regenerate", str(copy), "--out", str(out)]) == 1  # seeds done before
    err = capsys.readouterr().err
    assert "seed 1: done before" in err and "1 difference)" in err
    assert f"seed 2: card.per_part.left_hand: expected {touched + 1}, got {touched}" in err
    # --write-lock repairs it from the result
    assert main(["dataset", "regenerate", str(copy), "--out", str(out), "--write-lock"]) == 0
    assert "seeds [1, 2] as an earlier run left them" in capsys.readouterr().err
    assert lock_path_for(copy).read_bytes() == lock_path_for(recipe).read_bytes()


@pytest.mark.physics
def test_killed_seed_resumes_to_the_same_lock(made, tmp_path, monkeypatch):
    import devrobot.session as session_module
    from devrobot.session import BabbleSession

    recipe, _ = made
    monkeypatch.setattr(session_module, "KINEMATIC_FLUSH_EVERY", 50)
    original = BabbleSession._checkpoint

    def killed_in_seed_2(self):
        original(self)
        if self.config.seed == 2 and self.configurations >= 100:
            raise KeyboardInterrupt

    monkeypatch.setattr(BabbleSession, "_checkpoint", killed_in_seed_2)
    out = tmp_path / "killed"
    with pytest.raises(KeyboardInterrupt):
        run_recipe(recipe, out, progress=lambda line: None)
    assert (out / "seed-1" / "dataset" / "data.parquet").exists()
    assert not (out / "seed-2" / "babble" / "summary.json").exists()
    monkeypatch.setattr(BabbleSession, "_checkpoint", original)
    lines: list[str] = []
    run = run_recipe(recipe, out, progress=lines.append)  # checks against the lock
    assert run.regeneration.skipped == [1]
    assert "seed 1: done before" in lines[1] and "seed 2: resuming" in lines[3]
    assert (out / "lock.json").read_bytes() == lock_path_for(recipe).read_bytes()


@pytest.mark.physics
def test_another_recipe_refuses_the_output_dir(made, tmp_path):
    recipe, out = made
    other = write_recipe(tmp_path, recipe.read_text().replace("samples = 150", "samples = 160"))
    shutil.copy(lock_path_for(recipe), lock_path_for(other))
    with pytest.raises(ValueError, match="holds a regeneration of another recipe"):
        run_recipe(other, out, progress=lambda line: None)
