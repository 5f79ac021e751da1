"""Dataset recipes: how a published dataset is made, and the lock of what it must produce.

A recipe (`datasets/<name>.toml`) is the babbling config, the seeds and the build options of
one dataset; its lock (`datasets/<name>.lock.json`, beside it) records what the recipe
produced when a maintainer last made it: per seed the sha256 of `data.parquet`, of the dumps,
and the card's figures, plus the software versions. `devrobot dataset regenerate RECIPE`
re-runs every seed (`regenerate`) and compares the result with the lock (`compare_locks`);
`--write-lock` writes the lock from the result instead. Recipe layout::

    name = "selftouch-v1"           # optional; default: the file name without .toml
    description = "..."             # optional
    seeds = [1, 2, 3, 4, 5]         # one babbling session and one dataset per seed
    [session]                       # a SessionConfig, as for `devrobot babble --config`
    mode = "kinematic"              # (its `seed` is set from `seeds`, never here)
    samples = 10000
    [session.torso]
    hand_joints = "spread"
    [build]                         # `sync` + any field of data.preprocess.PreprocessConfig
    sync = "interpolate"
    normalization = "thesis"

Output directory of `regenerate`::

    <out>/recipe.json               the recipe as resolved (a rerun with another recipe refuses)
    <out>/seed-<s>/babble/          that seed's session (yarpdatadumper dumps + ground truth)
    <out>/seed-<s>/dataset/         its dataset (`devrobot.pipeline.datasets.build_from_dumps`)
    <out>/lock.json                 the lock of this result (what `--write-lock` would write)

Resumable: a seed whose session finished and whose dataset exists is skipped, a killed session
continues from its checkpoint (same bytes as an uninterrupted one), a dataset is built again if
its session was (re)run. The card figures in a lock are taken generically (`card_figures`: the
card's scalar entries and those of its tables one level down), so a build that adds or drops
a card figure only needs `--write-lock` again, not a code change. Pure functions here (recipe
parsing, figures, comparison); file and process I/O only in `load_recipe`, `regenerate`,
`read_lock` / `save_lock`.
"""

from __future__ import annotations

import hashlib
import json
import math
import platform
import shutil
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

from devrobot import __version__
from devrobot.config import ConfigError, SessionConfig, from_dict, read_toml, replace, to_dict
from devrobot.data.preprocess import PreprocessConfig
from devrobot.io.atomic import atomic_write_json

__all__ = [
    "LOCK_VERSION",
    "BuildOptions",
    "Difference",
    "LockMismatchError",
    "Recipe",
    "RecipeRun",
    "Regeneration",
    "SeedResult",
    "card_figures",
    "check_against_lock",
    "compare_locks",
    "default_out",
    "dumps_digest",
    "load_recipe",
    "lock_path_for",
    "make_lock",
    "print_progress",
    "read_lock",
    "recipe_digest",
    "regenerate",
    "run_recipe",
    "save_lock",
    "software_note",
    "software_versions",
]

LOCK_VERSION = 1
"""Layout version of the lock file (bumped when its keys change meaning)."""

SYNC_METHODS = ("interpolate", "thesis")  # as devrobot.pipeline.datasets.SYNC_METHODS
SOFTWARE_PACKAGES = ("numpy", "pandas", "pyarrow", "pybullet")
MAX_LISTED_DIFFERENCES = 25  # lines of a mismatch message before "... and N more"

Progress = Callable[[str], None]


def print_progress(message: str) -> None:
    """Progress lines go to stderr, so that stdout holds only the summary line."""
    print(message, file=sys.stderr, flush=True)


# --- the recipe ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class BuildOptions:
    """How each seed's dumps become its dataset: `sync` ("interpolate" or "thesis", as
    `devrobot dataset build --sync`) and `preprocess` (every dataset of the recipe uses the
    same config, split seed included). In TOML both are one flat `[build]` table: `sync` plus
    any `PreprocessConfig` field, passed on to `PreprocessConfig.from_dict` as they are."""

    sync: str = "interpolate"
    preprocess: PreprocessConfig = PreprocessConfig()

    def __post_init__(self) -> None:
        if self.sync not in SYNC_METHODS:
            raise ConfigError(f"sync must be one of {SYNC_METHODS}, got {self.sync!r}")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "build") -> BuildOptions:
        """Build from the flat `[build]` table; errors name `where.key`."""
        fields = dict(data)
        sync = fields.pop("sync", cls.sync)
        if not isinstance(sync, str):
            raise ConfigError(f"{where}.sync: expected a string, got {sync!r}")
        preprocess = PreprocessConfig.from_dict(fields, where)
        try:
            return cls(sync=sync, preprocess=preprocess)
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None

    def to_dict(self) -> dict[str, Any]:
        """The flat `[build]` table (sync + every PreprocessConfig field)."""
        return {"sync": self.sync, **to_dict(self.preprocess)}


@dataclass(frozen=True)
class Recipe:
    """One published dataset: `seeds` (one babbling session each: `session` with its seed
    replaced), `build` (dumps -> dataset), `name` (the lock's and default output's name)."""

    name: str
    seeds: tuple[int, ...]
    session: SessionConfig = SessionConfig()
    build: BuildOptions = BuildOptions()
    description: str = ""

    def __post_init__(self) -> None:
        if not self.name or "/" in self.name or self.name.startswith("."):
            raise ConfigError(f"name must be a plain file name, got {self.name!r}")
        if not self.seeds or len(set(self.seeds)) != len(self.seeds):
            raise ConfigError(f"seeds must be a non-empty list of distinct integers: {self.seeds}")
        if any(s < 0 for s in self.seeds):
            raise ConfigError(f"seeds must be >= 0, got {list(self.seeds)}")

    @classmethod
    def from_dict(
        cls, data: Mapping[str, Any], where: str = "recipe", default_name: str = ""
    ) -> Recipe:
        """Build from a parsed recipe (TOML tables); errors name `where` and the key."""
        known = ("name", "description", "seeds", "session", "build")
        unknown = sorted(set(data) - set(known))
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {unknown}; expected some of {list(known)}")
        if "seeds" not in data:
            raise ConfigError(f"{where}: missing key 'seeds' (a list of babbling seeds)")
        session = data.get("session", {})
        build = data.get("build", {})
        for key, table in (("session", session), ("build", build)):
            if not isinstance(table, Mapping):
                raise ConfigError(f"{where}.{key}: expected a table, got {table!r}")
        if "seed" in session:
            raise ConfigError(
                f"{where}.session.seed: the seeds are set by the top-level `seeds` list"
            )
        top = {k: data[k] for k in ("name", "description", "seeds") if k in data}
        top.setdefault("name", default_name)
        # the scalar keys through the project's checker (types named with file and key)
        checked = from_dict(_RecipeTop, top, where)
        try:
            return cls(
                name=checked.name,
                seeds=checked.seeds,
                session=from_dict(SessionConfig, dict(session), where, table=("session",)),
                build=BuildOptions.from_dict(build, f"{where}.build"),
                description=checked.description,
            )
        except ConfigError as exc:
            message = str(exc)
            raise ConfigError(
                message if message.startswith(where) else f"{where}: {message}"
            ) from None

    def to_dict(self) -> dict[str, Any]:
        """The recipe as JSON-ready tables (the layout `from_dict` reads)."""
        session = to_dict(self.session)
        session.pop("seed")
        return {
            "name": self.name,
            "description": self.description,
            "seeds": list(self.seeds),
            "session": session,
            "build": self.build.to_dict(),
        }

    def session_for(self, seed: int) -> SessionConfig:
        """The babbling config of one seed."""
        return replace(self.session, seed=seed)

    def same_production(self, other: Recipe) -> bool:
        """Whether `other` makes each seed the same way (seeds and description aside)."""
        return (self.name, self.session, self.build) == (other.name, other.session, other.build)


@dataclass(frozen=True)
class _RecipeTop:
    """The recipe's top-level scalar keys, checked by `devrobot.config.from_dict`."""

    name: str = ""
    seeds: tuple[int, ...] = ()
    description: str = ""


def recipe_digest(data: Mapping[str, Any]) -> str:
    """sha256 of a parsed recipe (canonical JSON: sorted keys), so comments and layout of the
    TOML file do not count, and a default added to a config later does not either."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def load_recipe(path: str | Path) -> tuple[Recipe, str]:
    """Read a recipe TOML file: (the recipe, `recipe_digest` of its content). Errors
    (`ConfigError`) name the file and the key."""
    path = Path(path)
    data = read_toml(path, "recipe")
    stem = path.name.removesuffix(".toml")
    return Recipe.from_dict(data, str(path), default_name=stem), recipe_digest(data)


def lock_path_for(recipe_path: str | Path) -> Path:
    """`datasets/selftouch-v1.toml` -> `datasets/selftouch-v1.lock.json`."""
    path = Path(recipe_path)
    return path.with_name(path.name.removesuffix(".toml") + ".lock.json")


def default_out(recipe: Recipe) -> Path:
    """Where `regenerate` writes without `--out`: `runs/datasets/<name>` (git-ignored)."""
    return Path("runs") / "datasets" / recipe.name


# --- the lock (pure) ----------------------------------------------------------------------------
def _is_scalar(value: Any) -> bool:
    return value is None or isinstance(value, (bool, int, float, str))


def card_figures(card: Mapping[str, Any]) -> dict[str, Any]:
    """The card's figures a lock holds: every scalar entry (number, string, bool, null) at the
    top level and in the tables one level down (`per_part`, `splits`, `sync`, ...), as a
    nested dict with the card's own keys. Lists (`per_chip`, normalization ranges) and deeper
    tables (`rejected` per file) are left out: `data.parquet`'s hash covers them."""
    figures: dict[str, Any] = {}
    for key, value in card.items():
        if _is_scalar(value):
            figures[key] = value
        elif isinstance(value, Mapping):
            table = {k: v for k, v in value.items() if _is_scalar(v)}
            if table or not value:
                figures[key] = table
    return json.loads(json.dumps(figures))  # plain JSON values, as read back from a lock


def software_versions() -> dict[str, str | None]:
    """Versions of what made the data: devrobot, Python, numpy, pandas, pyarrow, pybullet."""
    versions: dict[str, str | None] = {
        "devrobot": __version__,
        "python": platform.python_version(),
        "machine": platform.machine(),
    }
    for package in SOFTWARE_PACKAGES:
        try:
            versions[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            versions[package] = None
    return versions


@dataclass
class SeedResult:
    """One seed's regenerated outputs: hashes, card figures, where, and how it went."""

    seed: int
    data_sha256: str
    dumps_sha256: str
    card: dict[str, Any]
    dataset: Path
    skipped: bool = False
    wall_s: float = 0.0

    def lock_entry(self) -> dict[str, Any]:
        return {
            "data_sha256": self.data_sha256,
            "dumps_sha256": self.dumps_sha256,
            "card": card_figures(self.card),
        }


def make_lock(
    recipe: Recipe,
    digest: str,
    results: Mapping[int, SeedResult],
    software: Mapping[str, str | None],
) -> dict[str, Any]:
    """The lock of a regeneration (the JSON written beside the recipe)."""
    return {
        "lock_version": LOCK_VERSION,
        "recipe": recipe.name,
        "recipe_sha256": digest,
        "seeds": {str(seed): results[seed].lock_entry() for seed in recipe.seeds},
        "software": dict(software),
    }


@dataclass(frozen=True)
class Difference:
    """One thing the regenerated result and the lock disagree on; `seed` None: the whole
    lock (format, recipe)."""

    figure: str
    expected: Any
    got: Any
    seed: int | None = None
    note: str = ""  # said instead of "expected ..., got ..."

    def line(self) -> str:
        where = f"seed {self.seed}: " if self.seed is not None else ""
        if self.note:
            return f"{where}{self.note}"
        return f"{where}{self.figure}: expected {_show(self.expected)}, got {_show(self.got)}"


_ABSENT = "(absent)"


def _show(value: Any) -> str:
    return value if value is _ABSENT else json.dumps(value)


def _flatten(table: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping) and value:
            flat.update(_flatten(value, f"{name}."))
        else:
            flat[name] = value
    return flat


def _same(a: Any, b: Any) -> bool:
    """Exactly equal JSON values (a lock is about identical bytes: 1 is not 1.0 or true)."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def _seed_order(name: str) -> tuple[int, str]:
    return (int(name), "") if name.isdigit() else (sys.maxsize, name)


def compare_locks(expected: Mapping[str, Any], got: Mapping[str, Any]) -> list[Difference]:
    """Every difference between a lock (`expected`) and a regeneration's (`got`), in seed
    order, hashes before card figures; an empty list means identical. Software versions are not
    compared (other versions that give the same bytes are fine)."""
    diffs: list[Difference] = []
    for key in ("lock_version", "recipe", "recipe_sha256"):
        if expected.get(key, _ABSENT) != got.get(key, _ABSENT):
            diffs.append(Difference(key, expected.get(key, _ABSENT), got.get(key, _ABSENT)))
    if expected.get("lock_version") != got.get("lock_version"):
        return diffs  # another layout: its seeds cannot be compared key by key
    want, have = expected.get("seeds", {}), got.get("seeds", {})
    for name in sorted(set(want) | set(have), key=_seed_order):
        seed = int(name) if name.isdigit() else None
        if name not in have:
            diffs.append(Difference("seed", want[name], _ABSENT, seed, "in the lock, not made"))
            continue
        if name not in want:
            diffs.append(Difference("seed", _ABSENT, have[name], seed, "made, not in the lock"))
            continue
        a, b = _flatten(want[name]), _flatten(have[name])
        # the hashes first (dumps: the babbling; data: the build), then the card's figures
        figures = sorted({*a, *b}, key=lambda k: ("." in k, k))
        for figure in figures:
            va, vb = a.get(figure, _ABSENT), b.get(figure, _ABSENT)
            if va is _ABSENT or vb is _ABSENT or not _same(va, vb):
                diffs.append(Difference(figure, va, vb, seed))
    return diffs


class LockMismatchError(ValueError):
    """The regenerated datasets differ from the lock; the message names every difference."""

    def __init__(self, lock_path: Path, differences: list[Difference], note: str = "") -> None:
        self.lock_path = lock_path
        self.differences = differences
        lines = [d.line() for d in differences[:MAX_LISTED_DIFFERENCES]]
        more = len(differences) - len(lines)
        if more > 0:
            lines.append(f"... and {more} more")
        n = len(differences)
        text = (
            f"{lock_path}: the regenerated result differs from the lock "
            f"({n} difference{'s' * (n != 1)}):\n  " + "\n  ".join(lines)
        )
        super().__init__(text + (f"\n{note}" if note else ""))


def software_note(locked: Mapping[str, Any], here: Mapping[str, Any]) -> str:
    """A line naming the software versions that differ from the lock's ('' if none)."""
    changed = [
        f"{name} {locked.get(name)} -> {here.get(name)}"
        for name in sorted(set(locked) | set(here))
        if locked.get(name) != here.get(name)
    ]
    return ("software differs from the lock's: " + ", ".join(changed)) if changed else ""


def read_lock(path: str | Path) -> dict[str, Any]:
    """Read a lock file; a missing or unreadable one is a `ConfigError` naming it."""
    path = Path(path)
    try:
        lock = json.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(
            f"{path}: no lock file beside the recipe; `devrobot dataset regenerate RECIPE "
            "--write-lock` makes one"
        ) from None
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{path}: invalid JSON at line {exc.lineno}: {exc.msg}") from None
    if not isinstance(lock, dict) or not isinstance(lock.get("seeds"), dict):
        raise ConfigError(f"{path}: not a dataset lock (expected an object with 'seeds')")
    return lock


def save_lock(path: str | Path, lock: Mapping[str, Any]) -> Path:
    """Write a lock file atomically (sorted keys, so equal locks are equal bytes)."""
    return atomic_write_json(path, dict(lock))


# --- regenerating (I/O) -------------------------------------------------------------------------
@dataclass
class Regeneration:
    """What `regenerate` produced: per-seed results and the lock they make."""

    out: Path
    recipe: Recipe
    results: dict[int, SeedResult]
    lock: dict[str, Any]
    wall_s: float
    skipped: list[int] = field(default_factory=list)

    def totals(self) -> tuple[int, int]:
        """(samples, touch samples) over every seed's dataset."""
        samples = sum(int(r.card.get("samples", 0)) for r in self.results.values())
        touch = sum(int(r.card.get("touch_samples", 0)) for r in self.results.values())
        return samples, touch


def _sha256_file(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        while chunk := fh.read(1 << 20):
            digest.update(chunk)
    return digest.hexdigest()


def dumps_digest(babble_dir: Path) -> str:
    """sha256 over every dump folder's `data.log` (folder name + file hash, sorted): whether
    the babbling itself reproduced, independent of where it was written."""
    logs = sorted(babble_dir.glob("*/data.log"))
    if not logs:
        raise FileNotFoundError(f"{babble_dir}: no dump folders (*/data.log)")
    record = {log.parent.name: _sha256_file(log) for log in logs}
    return hashlib.sha256(json.dumps(record, sort_keys=True).encode()).hexdigest()


def _claim_out(recipe: Recipe, out: Path) -> None:
    """Write `<out>/recipe.json`, or check that the one there makes the seeds the same way."""
    saved = out / "recipe.json"
    if saved.exists():
        try:
            record = json.loads(saved.read_text())
            before = Recipe.from_dict(record, str(saved))
        except (json.JSONDecodeError, ConfigError) as exc:
            raise ConfigError(
                f"{saved}: unreadable ({exc}); delete it or choose another --out"
            ) from None
        if not before.same_production(recipe):
            raise ValueError(
                f"{saved}: this directory holds a regeneration of another recipe "
                f"({before.name!r}, made differently); choose another --out or delete it"
            )
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(saved, recipe.to_dict())


def _babble(recipe: Recipe, seed: int, babble: Path, bars: bool) -> str:
    """Run (or resume) the seed's session; returns its summary line."""
    from devrobot.session import BabbleSession

    expected = recipe.session_for(seed)
    if (babble / "checkpoint.json").exists():
        saved = json.loads((babble / "config.json").read_text())
        config = from_dict(SessionConfig, saved["config"], str(babble / "config.json"))
        if config != expected:
            raise ValueError(
                f"{babble}: holds a session with another config than the recipe's seed {seed}; "
                "delete it or choose another --out"
            )
        session = BabbleSession.resume(babble, progress=bars)
    else:
        shutil.rmtree(babble, ignore_errors=True)  # killed before its first checkpoint
        session = BabbleSession(expected, babble, progress=bars)
    return session.run().line()


def _regenerate_seed(
    recipe: Recipe, seed: int, seed_dir: Path, progress: Progress, bars: bool
) -> SeedResult:
    from devrobot.io.dataset_files import DATA_FILE, SCHEMA_FILE, read_dataset
    from devrobot.pipeline.datasets import build_from_dumps

    started = time.perf_counter()
    babble, dataset = seed_dir / "babble", seed_dir / "dataset"
    finished = (babble / "summary.json").exists()
    built = (dataset / SCHEMA_FILE).is_file()
    skipped = finished and built
    if skipped:
        progress(f"seed {seed}: done before ({dataset})")
    else:
        if not finished:
            if (babble / "checkpoint.json").exists():
                progress(f"seed {seed}: resuming the killed session in {babble}")
            progress(f"seed {seed}: {_babble(recipe, seed, babble, bars)}")
        result = build_from_dumps(
            babble,
            dataset,
            method=recipe.build.sync,
            preprocess=recipe.build.preprocess,
            overwrite=True,  # a dataset of an earlier (killed) session is stale
        )
        progress(f"seed {seed}: {result.line()}")
    card = read_dataset(dataset).card
    return SeedResult(
        seed=seed,
        data_sha256=_sha256_file(dataset / DATA_FILE),
        dumps_sha256=dumps_digest(babble),
        card=dict(card),
        dataset=dataset,
        skipped=skipped,
        wall_s=time.perf_counter() - started,
    )


def seed_task(out: Path, seed: int, recipe: Recipe, seed_dir: str, progress) -> SeedResult:
    """`_regenerate_seed` as a `devrobot.scale` task: it works in `seed_dir` (the layout and the
    resume rules above), not in its own task folder `out`."""
    return _regenerate_seed(recipe, seed, Path(seed_dir), progress, bars=False)


def regenerate(
    recipe: Recipe,
    out: str | Path,
    *,
    digest: str,
    progress: Progress = print_progress,
    bars: bool = False,
) -> Regeneration:
    """Babble and build every seed of `recipe` under `out` (resuming what is there) and write
    `<out>/lock.json`. `digest`: the recipe's `recipe_digest` (from `load_recipe`); `bars`:
    show the sessions' tqdm bars (stderr). Inside a `devrobot.scale.using` block (`--workers N`,
    `--ray`) the seeds run in parallel on its executor (the same lock: seeds are independent)."""
    from devrobot.scale import Task, current, run_tasks

    out = Path(out)
    _claim_out(recipe, out)
    started = time.perf_counter()
    results: dict[int, SeedResult] = {}
    executor = current(None)  # --workers N / --ray: the seeds as devrobot.scale tasks
    if executor is None:
        for k, seed in enumerate(recipe.seeds):
            progress(f"[{k + 1}/{len(recipe.seeds)}] seed {seed}")
            results[seed] = _regenerate_seed(recipe, seed, out / f"seed-{seed}", progress, bars)
    else:
        tasks = [Task(f"seed-{seed}", "devrobot.pipeline.recipes:seed_task",
                      {"recipe": recipe, "seed_dir": str(out / f"seed-{seed}")}, seed)
                 for seed in recipe.seeds]  # fmt: skip
        run = run_tasks(tasks, executor, None, progress=progress, name=f"regenerate {recipe.name}")
        run.raise_failures()
        results = {seed: run.results[f"seed-{seed}"] for seed in recipe.seeds}
    lock = make_lock(recipe, digest, results, software_versions())
    save_lock(out / "lock.json", lock)
    skipped = [seed for seed, r in results.items() if r.skipped]
    return Regeneration(out, recipe, results, lock, time.perf_counter() - started, skipped)


def check_against_lock(regeneration: Regeneration, lock_path: Path, lock: Mapping) -> None:
    """Raise `LockMismatchError` naming every difference between the result and `lock`."""
    differences = compare_locks(lock, regeneration.lock)
    if differences:
        note = software_note(lock.get("software", {}), regeneration.lock["software"])
        raise LockMismatchError(lock_path, differences, note)


@dataclass
class RecipeRun:
    """What `run_recipe` did; `line()` is the CLI's one-line summary."""

    regeneration: Regeneration
    lock_path: Path
    wrote_lock: bool

    def line(self) -> str:
        regen = self.regeneration
        samples, touch = regen.totals()
        n = len(regen.results)
        before = f", {len(regen.skipped)} done before" if regen.skipped else ""
        verdict = (
            f"lock written -> {self.lock_path}"
            if self.wrote_lock
            else f"identical to {self.lock_path}"
        )
        return (
            f"regenerate {regen.recipe.name}: {n} seed{'s' * (n != 1)}{before}, "
            f"{samples:,} samples ({touch:,} touch); {verdict}; {regen.wall_s:.0f} s -> {regen.out}"
        )


def run_recipe(
    recipe_path: str | Path,
    out: str | Path | None = None,
    *,
    write_lock: bool = False,
    progress: Progress = print_progress,
    bars: bool = False,
) -> RecipeRun:
    """`devrobot dataset regenerate`: regenerate the recipe's seeds under `out` (default
    `default_out`), then check them against the lock beside the recipe (`LockMismatchError`
    naming every difference) or, with `write_lock`, (re)write that lock from the result. The
    lock is read before anything runs, so a missing or broken one fails at once."""
    recipe, digest = load_recipe(recipe_path)
    lock_path = lock_path_for(recipe_path)
    lock = None if write_lock else read_lock(lock_path)
    target = Path(out) if out is not None else default_out(recipe)
    regeneration = regenerate(recipe, target, digest=digest, progress=progress, bars=bars)
    if lock is None:
        save_lock(lock_path, regeneration.lock)
        if regeneration.skipped:
            progress(
                f"note: the lock holds seeds {regeneration.skipped} as an earlier run left them "
                f"in {target}; to remake them with this code, use a fresh --out"
            )
    else:
        check_against_lock(regeneration, lock_path, lock)
    return RecipeRun(regeneration, lock_path, write_lock)
