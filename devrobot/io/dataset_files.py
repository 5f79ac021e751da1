"""The dataset directory: writing it crash-safely and reading it back with clear errors.

A dataset is a directory holding

- `data.parquet`: one row per sample (columns below);
- `schema_version`: the integer `SCHEMA_VERSION` as text;
- `build.json`: how it was built (preprocess config, seed, sha256 of every source dump file,
  software versions);
- `card.json`: the counts (samples, touches per part and per touched-part combination, unique
  fraction, synchronization mislabel rates, rejected dump lines, normalization and clipping,
  move labels, split sizes and the split's leakage figures);
- `card.md`: the card for people, with `chip_touch_map.png`, the touch count per chip drawn on
  the skin layout.

Columns of `data.parquet` (`frame_columns`):

| column | dtype | meaning |
| --- | --- | --- |
| `time` | float64 | s, the instant the row describes (epoch included) |
| `time_error` | float64 | s, the sync method's joint/skin time mismatch estimate (NaN unknown) |
| `source_row` | int64 | row of the synchronized table the sample comes from |
| `session` | int64 | recording the row comes from (0 for a dataset built from one run) |
| `move` | int64 | babbling move of the row in its session (a mirror: its source's move) |
| `settled` | bool | the joints had settled at the row's instant |
| `left_shoulder_pitch` ... `right_pinky` | float64 | 32 joint angles, degrees, as recorded |
| `n_left_shoulder_pitch` ... | float64 | the same joints normalized to [0, 1] |
| `left_hand:0` ... `right_forearm:22` | uint8 | 64 binary chips (9 + 23 per side) |
| `raw_left_hand:0` ... | float64 | optional: the chip values before binarization (port units) |
| `touched_left_hand` ... | bool | 4 columns: any chip of that part touched |
| `split` | str | "train", "val" or "test"; the rows of a (session, move) share one |
| `mirrored` | bool | a left/right mirror image of a recorded sample |
| `unique` | bool | first row of its configuration |
| `duplicate_of` | int64 | row of the first identical configuration, -1 for unique rows |

A grasp dataset (`kind: "grasp"` in card.json and build.json, `GRASP_SCHEMA_VERSION` in
`schema_version`; built by `devrobot.data.grasp_dataset`) has one row per control step instead
(`grasp_frame_columns`): `time`, `step`, `cycle`, `session`, `session_id`, `seed`, `object`,
`object_present`, `contacts`, `group` (the split unit), `split`, the port values `bend:<sensor>`
(deg), `pressure:<pad>` (counts), `servo:<servo>` (deg), `age:<stream>` (s since the port's
sample) and the driver's per-cycle fields `record:<key>`; the rows of a `group` share a split.

The directory is written into a hidden temp directory beside the target (each file atomically),
fsynced, then renamed into place, so a build that fails or is killed never leaves a partial
dataset under the target name (a killed one may leave the hidden `.<name>.building-<pid>`
directory, which is not a dataset and can be deleted). No pybullet, no plotting here.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import shutil
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from devrobot.icub import ARM_MOTORS, CHIP_SLOTS, SIDES, SKIN_PARTS, part_kind
from devrobot.io.atomic import atomic_write_bytes, atomic_write_json, atomic_write_text, fsync_dir

__all__ = [
    "BUILD_FILE",
    "CARD_FILE",
    "CARD_MARKDOWN_FILE",
    "CHIP_COLUMNS",
    "DATASET_KINDS",
    "DATA_FILE",
    "FIGURE_FILE",
    "GRASP_SCHEMA_VERSION",
    "JOINT_COLUMNS",
    "NORMALIZED_COLUMNS",
    "SCHEMA_FILE",
    "SCHEMA_VERSION",
    "SPLITS",
    "TOUCHED_COLUMNS",
    "Dataset",
    "DatasetError",
    "DatasetExistsError",
    "chip_columns",
    "frame_columns",
    "grasp_frame_columns",
    "raw_chip_columns",
    "read_dataset",
    "sha256_file",
    "source_hashes",
    "validate_frame",
    "validate_grasp_frame",
    "write_dataset",
]

SCHEMA_VERSION = 2
"""2: `session`, `move`, `settled` columns, a "val" split kept whole by move (1: every skin
sample a row, train/test by row)."""
GRASP_SCHEMA_VERSION = 1
"""The grasp datasets' schema (one row per control step)."""
DATASET_KINDS: dict[str, int] = {"selftouch": SCHEMA_VERSION, "grasp": GRASP_SCHEMA_VERSION}
"""Kind of dataset -> the schema version this devrobot reads and writes."""
COG_SCHEMA_VERSION = 1  # Hands, part 4: Cog's trials, one row per 0.14 s sample
DATASET_KINDS["cog"] = COG_SCHEMA_VERSION
GRASP_VALUE_PREFIXES: tuple[str, ...] = ("bend:", "pressure:", "servo:", "age:")
RECORD_COLUMN_PREFIX = "record:"
DATA_FILE = "data.parquet"
SCHEMA_FILE = "schema_version"
BUILD_FILE = "build.json"
CARD_FILE = "card.json"
CARD_MARKDOWN_FILE = "card.md"
FIGURE_FILE = "chip_touch_map.png"

JOINT_COLUMNS: tuple[str, ...] = tuple(f"{side}_{motor}" for side in SIDES for motor in ARM_MOTORS)
"""The 32 joints of a row: left arm motors 0-15 (iCub order), then the right arm's."""
NORMALIZED_COLUMNS: tuple[str, ...] = tuple(f"n_{name}" for name in JOINT_COLUMNS)
TOUCHED_COLUMNS: tuple[str, ...] = tuple(f"touched_{part}" for part in SKIN_PARTS)


def chip_columns(part: str) -> tuple[str, ...]:
    """'left_hand' -> ('left_hand:0', ..., 'left_hand:8'), in `CHIP_SLOTS` order."""
    return tuple(f"{part}:{i}" for i in range(len(CHIP_SLOTS[part_kind(part)])))


def raw_chip_columns(part: str) -> tuple[str, ...]:
    """'left_hand' -> ('raw_left_hand:0', ...): chip values before binarization."""
    return tuple(f"raw_{name}" for name in chip_columns(part))


CHIP_COLUMNS: tuple[str, ...] = tuple(c for part in SKIN_PARTS for c in chip_columns(part))
"""The 64 binary chip columns, parts in `SKIN_PARTS` order."""

_RAW_CHIP_COLUMNS: tuple[str, ...] = tuple(c for p in SKIN_PARTS for c in raw_chip_columns(p))
SPLITS: tuple[str, ...] = ("train", "val", "test")


def frame_columns(raw_chips: bool) -> dict[str, str]:
    """Column -> dtype kind ('float64', 'int64', 'uint8', 'bool', 'str') of `data.parquet`."""
    columns = {"time": "float64", "time_error": "float64", "source_row": "int64"}
    columns.update({"session": "int64", "move": "int64", "settled": "bool"})
    columns.update({c: "float64" for c in JOINT_COLUMNS + NORMALIZED_COLUMNS})
    columns.update({c: "uint8" for c in CHIP_COLUMNS})
    if raw_chips:
        columns.update({c: "float64" for c in _RAW_CHIP_COLUMNS})
    columns.update({c: "bool" for c in TOUCHED_COLUMNS})
    columns.update({"split": "str", "mirrored": "bool", "unique": "bool", "duplicate_of": "int64"})
    return columns


GRASP_FIXED_COLUMNS: dict[str, str] = {
    "time": "float64", "step": "int64", "cycle": "int64", "session": "int64",
    "session_id": "str", "seed": "int64", "object": "str", "object_present": "bool",
    "contacts": "int64", "group": "int64",
}  # fmt: skip
_RECORD_KINDS = ("float64", "int64", "bool", "str")


def grasp_frame_columns(frame: pd.DataFrame) -> dict[str, str]:
    """Column -> dtype kind of a grasp dataset's `data.parquet` with `frame`'s value and
    record columns (those of the fixed set, `split` and the prefixed groups)."""
    columns = dict(GRASP_FIXED_COLUMNS)
    for c in frame.columns:
        if c.startswith(GRASP_VALUE_PREFIXES):
            columns[c] = "float64"
        elif c.startswith(RECORD_COLUMN_PREFIX):
            kind = _dtype_kind(frame[c])
            columns[c] = kind if kind in _RECORD_KINDS else "float64|int64|bool|str"
    columns["split"] = "str"
    return columns


class DatasetError(ValueError):
    """A dataset directory or one of its files is missing, corrupt or of another schema; the
    message names the file."""


class DatasetExistsError(FileExistsError):
    """The output folder of a dataset build already exists (and overwriting was not asked)."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        super().__init__(f"{self.path} already exists; pass overwrite=True to replace it")


@dataclass
class Dataset:
    """A dataset read back: the sample table, its card and its build record.

    `frame`: the rows of `data.parquet`; `card`: `card.json`; `build`: `build.json`;
    `path`: the directory; `kind`: "selftouch" or "grasp" (the joint and chip accessors are the
    self-touch kind's).
    """

    path: Path
    frame: pd.DataFrame
    card: dict
    build: dict
    schema_version: int = SCHEMA_VERSION
    kind: str = "selftouch"

    def __len__(self) -> int:
        return len(self.frame)

    @property
    def joints(self) -> np.ndarray:
        """(n, 32) degrees, left arm then right."""
        return self.frame[list(JOINT_COLUMNS)].to_numpy(dtype=np.float64)

    @property
    def normalized_joints(self) -> np.ndarray:
        """(n, 32) in [0, 1], left arm then right."""
        return self.frame[list(NORMALIZED_COLUMNS)].to_numpy(dtype=np.float64)

    def chips(self, part: str) -> np.ndarray:
        """(n, 9 | 23) uint8 binary chips of one skin part."""
        return self.frame[list(chip_columns(part))].to_numpy(dtype=np.uint8)

    @property
    def sessions(self) -> np.ndarray:
        """(n,) int64: the recording each row comes from (0 for a one-run dataset)."""
        return self.frame["session"].to_numpy(dtype=np.int64)

    @property
    def moves(self) -> np.ndarray:
        """(n,) int64: each row's babbling move within its session (mirrors: the source's)."""
        return self.frame["move"].to_numpy(dtype=np.int64)

    @property
    def settled(self) -> np.ndarray:
        """(n,) bool: the joints had settled at the row's instant."""
        return self.frame["settled"].to_numpy(dtype=bool)

    def split(self, name: str) -> pd.DataFrame:
        """The rows of the 'train', 'val' or 'test' split."""
        if name not in SPLITS:
            raise ValueError(f"split must be one of {SPLITS}, got {name!r}")
        return self.frame[self.frame["split"] == name]


# --- hashing sources ----------------------------------------------------------------------------
def sha256_file(path: str | os.PathLike[str], chunk_size: int = 1 << 20) -> str:
    """Hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        while chunk := fh.read(chunk_size):
            digest.update(chunk)
    return digest.hexdigest()


def source_hashes(sources: Mapping[str, str | os.PathLike[str]]) -> dict[str, dict[str, Any]]:
    """name -> {"path", "files": {file name: sha256 or None}} for each source.

    A source is a yarpdatadumper port folder (its `data.log` must exist; `info.log` is hashed
    when present, else recorded as None) or a single file (hashed itself).
    """
    record: dict[str, dict[str, Any]] = {}
    for name, source in sorted(sources.items()):
        path = Path(source)
        if path.is_dir():
            if not (path / "data.log").is_file():
                raise FileNotFoundError(f"source {name!r}: {path / 'data.log'} does not exist")
            files = {
                log: sha256_file(path / log) if (path / log).is_file() else None
                for log in ("data.log", "info.log")
            }
        elif path.is_file():
            files = {path.name: sha256_file(path)}
        else:
            raise FileNotFoundError(f"source {name!r}: {path} does not exist")
        record[name] = {"path": os.fspath(path), "files": files}
    return record


# --- validation ---------------------------------------------------------------------------------
def _dtype_kind(series: pd.Series) -> str:
    if pd.api.types.is_bool_dtype(series.dtype):
        return "bool"
    if pd.api.types.is_string_dtype(series.dtype) and not pd.api.types.is_object_dtype(
        series.dtype
    ):
        return "str"
    return str(series.dtype)


def validate_frame(frame: pd.DataFrame, where: str) -> None:
    """Check a sample table against the schema; raise DatasetError naming `where`."""
    raw = any(c in frame.columns for c in _RAW_CHIP_COLUMNS)
    _check_columns(frame, frame_columns(raw), where)
    if len(frame) and int(frame[list(CHIP_COLUMNS)].to_numpy().max()) > 1:
        raise DatasetError(f"{where}: chip columns must be 0/1")
    sides = frame.groupby(["session", "move"], sort=True)["split"].nunique()
    straddling = sides[sides > 1]
    if len(straddling):
        (session, move), *_ = straddling.index
        splits = sorted(frame.loc[(frame["session"] == session) & (frame["move"] == move), "split"]
                        .unique())  # fmt: skip
        raise DatasetError(
            f"{where}: move {move} of session {session} straddles splits {splits} "
            f"({len(straddling)} move(s) do); the rows of a move must share one split"
        )


def validate_grasp_frame(frame: pd.DataFrame, where: str) -> None:
    """Check a grasp sample table (`grasp_frame_columns`): columns, dtypes, splits, at least
    one column of each port, and the rows of a `group` in one split; DatasetError naming
    `where`."""
    _check_columns(frame, grasp_frame_columns(frame), where)
    for prefix in GRASP_VALUE_PREFIXES:
        if not any(c.startswith(prefix) for c in frame.columns):
            raise DatasetError(f"{where}: no {prefix}* column; a grasp dataset has each port's")
    sides = frame.groupby("group", sort=True)["split"].nunique()
    straddling = sides[sides > 1]
    if len(straddling):
        group = straddling.index[0]
        splits = sorted(frame.loc[frame["group"] == group, "split"].unique())
        raise DatasetError(
            f"{where}: group {group} straddles splits {splits} ({len(straddling)} group(s) "
            "do); the rows of a split unit must share one split"
        )


def _check_columns(frame: pd.DataFrame, expected: dict[str, str], where: str) -> None:
    """The columns of `frame` are exactly `expected`'s with those dtype kinds, and `split`
    holds only SPLITS; DatasetError naming `where` otherwise."""
    missing = [c for c in expected if c not in frame.columns]
    if missing:
        shown = ", ".join(missing[:5]) + (" ..." if len(missing) > 5 else "")
        raise DatasetError(f"{where}: missing {len(missing)} column(s): {shown}")
    extra = [c for c in frame.columns if c not in expected]
    if extra:
        raise DatasetError(f"{where}: unexpected column(s) {extra[:5]}")
    wrong = {c: _dtype_kind(frame[c]) for c in expected if _dtype_kind(frame[c]) != expected[c]}
    if wrong:
        details = ", ".join(
            f"{c}: {got} (want {expected[c]})" for c, got in list(wrong.items())[:5]
        )
        raise DatasetError(f"{where}: wrong column dtype(s): {details}")
    bad_split = sorted(set(frame["split"].unique()) - set(SPLITS))
    if bad_split:
        raise DatasetError(f"{where}: column 'split' holds {bad_split}; expected {SPLITS}")


def validate_cog_frame(frame: pd.DataFrame, where: str) -> None:
    """Check a cog sample table (`devrobot.data.cog_dataset.cog_frame_columns`): columns,
    dtypes, splits, and every trial in one split; DatasetError naming `where`."""
    from devrobot.data.cog_dataset import cog_frame_columns

    _check_columns(frame, cog_frame_columns(), where)
    sides = frame.groupby("trial", sort=True)["split"].nunique()
    straddling = sides[sides > 1]
    if len(straddling):
        raise DatasetError(
            f"{where}: trial {straddling.index[0]} straddles splits ({len(straddling)} trial(s) "
            "do); the rows of a trial must share one split"
        )


_VALIDATORS = {"selftouch": validate_frame, "grasp": validate_grasp_frame,
               "cog": validate_cog_frame}  # fmt: skip


def _check_kind(kind: str) -> str:
    if kind not in DATASET_KINDS:
        raise ValueError(f"dataset kind must be one of {tuple(DATASET_KINDS)}, got {kind!r}")
    return kind


# --- writing ------------------------------------------------------------------------------------
def _parquet_bytes(frame: pd.DataFrame) -> bytes:
    buffer = io.BytesIO()
    frame.to_parquet(buffer, engine="pyarrow", index=False)
    return buffer.getvalue()


def write_dataset(
    out: str | os.PathLike[str],
    frame: pd.DataFrame,
    *,
    card: Mapping[str, Any],
    build: Mapping[str, Any],
    card_markdown: str,
    figure_png: bytes | None = None,
    overwrite: bool = False,
    kind: str = "selftouch",
    extra_files: Mapping[str, bytes] | None = None,
) -> Path:
    """Write a dataset directory at `out` crash-safely; returns `out`.

    `extra_files`: file name -> bytes written beside the table, in the same crash-safe way
    (an ECS dataset's frame arrays).

    `kind`: "selftouch" (`validate_frame`, `SCHEMA_VERSION`) or "grasp"
    (`validate_grasp_frame`, `GRASP_SCHEMA_VERSION`; the card must say `kind: "grasp"`).

    The files go into a hidden temp directory next to `out`, which is renamed to `out` only
    once every file is written and fsynced; on any error the temp directory is removed and
    `out` is untouched. An existing `out` is an error unless `overwrite`, in which case it is
    replaced only after the new dataset is complete. `figure_png`: the chip touch map (PNG
    bytes) that `card.md` shows, or None to leave it out.
    """
    out = Path(out)
    _VALIDATORS[_check_kind(kind)](frame, f"{out / DATA_FILE} (about to be written)")
    if card.get("kind", "selftouch") != kind:
        raise ValueError(f"a {kind} dataset's card says kind {card.get('kind')!r}")
    if out.exists() and not overwrite:
        raise DatasetExistsError(out)
    if out.exists() and not (out / SCHEMA_FILE).is_file():
        raise FileExistsError(f"{out} exists and is not a dataset directory; not replacing it")
    out.parent.mkdir(parents=True, exist_ok=True)
    building = out.with_name(f".{out.name}.building-{os.getpid()}")
    old = out.with_name(f".{out.name}.old-{os.getpid()}")
    shutil.rmtree(building, ignore_errors=True)
    building.mkdir()
    try:
        atomic_write_bytes(building / DATA_FILE, _parquet_bytes(frame))
        atomic_write_json(building / BUILD_FILE, dict(build))
        atomic_write_json(building / CARD_FILE, dict(card))
        if figure_png is not None:
            atomic_write_bytes(building / FIGURE_FILE, figure_png)
        for name, payload in (extra_files or {}).items():
            if Path(name).name != name or name in (DATA_FILE, BUILD_FILE, CARD_FILE, SCHEMA_FILE):
                raise ValueError(f"extra dataset file {name!r} must be a plain, new file name")
            atomic_write_bytes(building / name, payload)
        atomic_write_text(building / CARD_MARKDOWN_FILE, card_markdown)
        atomic_write_text(building / SCHEMA_FILE, f"{DATASET_KINDS[kind]}\n")
        fsync_dir(building)
        if out.exists():
            os.replace(out, old)
            try:
                os.replace(building, out)
            except BaseException:
                os.replace(old, out)
                raise
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(building, out)
        fsync_dir(out.parent)
    finally:
        shutil.rmtree(building, ignore_errors=True)
    return out


# --- reading ------------------------------------------------------------------------------------
def _read_json(path: Path) -> dict:
    if not path.is_file():
        raise DatasetError(f"{path}: missing")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DatasetError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise DatasetError(f"{path}: expected a JSON object, got {type(data).__name__}")
    return data


def _rebuild_hint(root: Path) -> str:
    """The command that rebuilds the dataset at `root` (its run folder from build.json)."""
    run = "RUN_DIR"
    try:
        sources = json.loads((root / BUILD_FILE).read_text())["sources"]
        parents = {Path(entry["path"]).parent for entry in sources.values()}
        if len(parents) == 1:
            run = os.fspath(parents.pop())
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        pass
    return f"python -m devrobot.cli dataset build {run} --out {root} --overwrite"


def _dataset_kind(root: Path) -> str:
    """The kind a dataset's card.json names ("selftouch" when it names none or cannot be
    read: the reader's own checks then report what is wrong)."""
    try:
        kind = json.loads((root / CARD_FILE).read_text(encoding="utf-8")).get("kind")
    except (OSError, ValueError, AttributeError):
        return "selftouch"
    return kind if kind in DATASET_KINDS else "selftouch"


def _read_schema_version(path: Path, expected: int = SCHEMA_VERSION) -> int:
    if not path.is_file():
        raise DatasetError(f"{path}: missing (is this a dataset directory?)")
    text = path.read_text(encoding="utf-8", errors="replace").strip()
    try:
        version = int(text)
    except ValueError:
        raise DatasetError(f"{path}: expected an integer schema version, got {text!r}") from None
    if version != expected:
        raise DatasetError(
            f"{path}: dataset schema version {version}, this devrobot reads version "
            f"{expected}; rebuild the dataset from its dumps: {_rebuild_hint(path.parent)}"
        )
    return version


def read_dataset(path: str | os.PathLike[str]) -> Dataset:
    """Read a dataset directory; every check names the file that failed it.

    Checks: the directory exists, `schema_version` matches the version of the dataset's kind
    (card.json's `kind`, self-touch when it names none), `data.parquet` is readable with the
    expected columns and dtypes and no move (grasp: split unit) straddles splits,
    `card.json` and `build.json` are JSON objects, and the card's sample count matches the
    table.
    """
    root = Path(path)
    if not root.is_dir():
        raise DatasetError(f"{root}: no dataset directory here")
    kind = _dataset_kind(root)
    version = _read_schema_version(root / SCHEMA_FILE, DATASET_KINDS[kind])
    data_path = root / DATA_FILE
    if not data_path.is_file():
        raise DatasetError(f"{data_path}: missing")
    try:
        frame = pd.read_parquet(data_path, engine="pyarrow")
    except Exception as exc:  # pyarrow raises several types for damaged files
        raise DatasetError(
            f"{data_path}: cannot read Parquet ({type(exc).__name__}: {exc})"
        ) from None
    _VALIDATORS[kind](frame, str(data_path))
    card = _read_json(root / CARD_FILE)
    build = _read_json(root / BUILD_FILE)
    if card.get("samples") != len(frame):
        raise DatasetError(
            f"{root / CARD_FILE}: card says {card.get('samples')!r} samples, "
            f"{data_path} has {len(frame)} rows"
        )
    return Dataset(root, frame, card, build, version, kind)


# --- haptic datasets (issue 12, Hands part 3: the Lucs hand's explorations) ----------------------
HAPTIC_SCHEMA_VERSION = 1
"""The haptic datasets' schema: one row per completed grasp of a haptic exploration."""
HAPTIC_FIXED_COLUMNS: dict[str, str] = {
    "exploration": "int64", "session": "int64", "seed": "int64", "object": "str", "shape": "str",
    "grasp": "int64", "height": "int64", "lift_m": "float64", "wrist_deg": "float64",
}  # fmt: skip
HAPTIC_SHAPES = ("sphere", "block", "cylinder")
HAPTIC_VALUE_PREFIXES: tuple[str, ...] = ("joint:", "pressure:")


def haptic_frame_columns(frame: pd.DataFrame) -> dict[str, str]:
    """Column -> dtype kind of a haptic dataset's `data.parquet`: the fixed columns, the
    `joint:<name>` (deg) and `pressure:<sensor>` (counts) columns `frame` has, `split`."""
    columns = dict(HAPTIC_FIXED_COLUMNS)
    columns.update({c: "float64" for c in frame.columns if c.startswith(HAPTIC_VALUE_PREFIXES)})
    columns["split"] = "str"
    return columns


def validate_haptic_frame(frame: pd.DataFrame, where: str) -> None:
    """Check a haptic table: columns and dtypes, shapes, the joint and pressure columns present,
    (exploration, grasp) unique, and every exploration in one split; DatasetError naming
    `where`."""
    _check_columns(frame, haptic_frame_columns(frame), where)
    for prefix in HAPTIC_VALUE_PREFIXES:
        if not any(c.startswith(prefix) for c in frame.columns):
            raise DatasetError(f"{where}: no {prefix}* column; a haptic dataset has them")
    bad = sorted(set(frame["shape"].unique()) - set(HAPTIC_SHAPES))
    if bad:
        raise DatasetError(f"{where}: column 'shape' holds {bad}; expected {HAPTIC_SHAPES}")
    if frame.duplicated(["exploration", "grasp"]).any():
        raise DatasetError(f"{where}: an (exploration, grasp) pair occurs twice")
    sides = frame.groupby("exploration", sort=True)["split"].nunique()
    if (sides > 1).any():
        raise DatasetError(
            f"{where}: exploration {sides[sides > 1].index[0]} straddles splits; the grasps of "
            "an exploration must share one split"
        )


DATASET_KINDS["haptic"] = HAPTIC_SCHEMA_VERSION
_VALIDATORS["haptic"] = validate_haptic_frame
__all__ += ["HAPTIC_SCHEMA_VERSION", "haptic_frame_columns", "validate_haptic_frame"]


# --- ECS datasets (issue 11, Hands part 2: the GTac hand's extrinsic contact states) -----------
ECS_SCHEMA_VERSION = 1
"""The ECS datasets' schema: one row per labelled 150 Hz frame, the 15 x 33 feature frames in
`frames.npy` beside the table (`devrobot.data.ecs_dataset`)."""


def validate_ecs_frame(frame: pd.DataFrame, where: str) -> None:
    """Check an ECS table (`devrobot.data.ecs_dataset.ecs_frame_columns`): columns, dtypes,
    splits, and every trial in one recording and one split; DatasetError naming `where`."""
    from devrobot.data.ecs_dataset import ecs_frame_columns

    _check_columns(frame, ecs_frame_columns(), where)
    for column in ("recording", "split", "label"):
        sides = frame.groupby("trial", sort=True)[column].nunique()
        if (sides > 1).any():
            raise DatasetError(
                f"{where}: trial {sides[sides > 1].index[0]} has more than one {column}; the "
                f"frames of a trial share one"
            )


DATASET_KINDS["ecs"] = ECS_SCHEMA_VERSION
_VALIDATORS["ecs"] = validate_ecs_frame
__all__ += ["ECS_SCHEMA_VERSION", "validate_ecs_frame"]


def rejected_lines_section(card: dict) -> list[str]:
    """The "Rejected dump lines" section of a dataset card's markdown: one row per dump file
    and kind of bad line (`card["rejected"]`: file -> kind -> count), with the first such
    line as file:line: message where the card keeps it (`card["rejected_first"]`)."""
    lines = ["## Rejected dump lines", ""]
    if not any(card["rejected"].values()):
        return lines + ["None reported."]
    lines += ["| file | kind | lines | first at |", "| --- | --- | --- | --- |"]
    for file, kinds in card["rejected"].items():
        first = card.get("rejected_first", {}).get(file, {})
        for kind, count in kinds.items():
            line, message = first.get(kind, (None, ""))
            where = f"{file}:{line}: {message}" if line is not None else ""
            lines.append(f"| {file} | {kind} | {count} | {where} |")
    return lines
