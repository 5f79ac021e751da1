"""Build a dataset from synchronized samples, and describe one (SPEC 5, 9; seed 001 §3.1, §5.4).

`build_dataset` runs the preprocessing of `devrobot.data.preprocess` on a `SyncedSamples`
table and writes the dataset directory through `devrobot.io.dataset_files`:

1. rows: every synchronized row carries its babbling move and whether the joints had settled
   (`devrobot.data.moves`: from the ground-truth sidecar, or detected from the joints);
   `rows="settled"` keeps one row per move, the settled pose's sample (SPEC 3.1: a sample
   counts once the joints settle, one per pose), `rows="all"` every row;
2. chips: each skin part's port vectors -> one value per chip (`chip_values`) -> 0/1
   (`binarize`);
3. joints: normalized to [0, 1] per joint (`normalize_joints`), clipped values counted;
4. mirror (optional): the left/right complement of every selected sample is appended;
5. duplicates: a configuration is its normalized joints rounded to `duplicate_decimals` plus
   its binary chips; later copies are flagged (or dropped with `drop_duplicates`);
6. split: train/val/test by group: a babbling move, its mirror images, every exact copy of
   their rows and every row of another move within `near_copy_radius` of one of them stay
   together (SPEC 9: no test row may have a near-copy in training; the rows of one move,
   20 ms apart, are such copies, and so are kinematic samples whose move was blocked at once
   by a contact), stratified by whether the group has a touch,
   drawn from `devrobot.rng.make_rngs(seed)["split"]`. The card records how near each test
   row's nearest train/val row is, against a random row split (`split_leakage`).

The card's `unique_fraction` is measured on the recorded samples only (mirror images
excluded), the number the thesis reports (75-80%); all other counts describe the rows of
`data.parquet`. The synchronization step is another module's: its report is passed in.
"""

from __future__ import annotations

import io
import json
import math
import platform
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow

import devrobot
from devrobot.config import to_dict
from devrobot.data.moves import (
    LEAK_RADIUS,
    MoveLabels,
    detect_moves,
    move_keys,
    moves_straddling,
    near_copy_links,
    select_settled,
    split_leakage,
)
from devrobot.data.preprocess import (
    PreprocessConfig,
    binarize,
    chip_values,
    duplicates,
    first_occurrence,
    mirror_samples,
    normalize_joints,
    row_keys,
    sample_groups,
    touched_part_combinations,
    touched_part_labels,
    train_val_test_split,
)
from devrobot.data.samples import SyncedSamples
from devrobot.icub import ARM_MOTORS, SKIN_PARTS
from devrobot.io.dataset_files import (
    CARD_FILE,
    FIGURE_FILE,
    JOINT_COLUMNS,
    NORMALIZED_COLUMNS,
    SCHEMA_VERSION,
    SPLITS,
    TOUCHED_COLUMNS,
    chip_columns,
    raw_chip_columns,
    read_dataset,
    source_hashes,
    write_dataset,
)
from devrobot.rng import make_rngs

__all__ = [
    "SYNC_REPORT_KEYS",
    "PreprocessedTable",
    "build_dataset",
    "dataset_info",
    "format_card",
    "make_card",
    "preprocess_samples",
    "software_versions",
]

SYNC_REPORT_KEYS: tuple[str, ...] = ("method", "mislabel_rate", "mislabel_rate_thesis")
THESIS_UNIQUE_FRACTION = (0.75, 0.80)  # seed 001 §3.5


@dataclass
class PreprocessedTable:
    """The sample table of a dataset and the counts only the preprocessing knows.

    `frame`: the rows of `data.parquet`; `recorded_samples`: selected synchronized rows (before
    mirroring); `unique_samples`: distinct configurations among them; `duplicates_dropped`:
    rows removed by `drop_duplicates`; `clipped`: joint column -> recorded values clipped by
    normalization; `ranges`: the (16, 2) degrees table used; `moves`: the move labels' source
    and counts (card key `moves`); `split`: the split's kind, sizes and leakage figures (card
    key `split`).
    """

    frame: pd.DataFrame
    recorded_samples: int
    unique_samples: int
    duplicates_dropped: int
    clipped: dict[str, int]
    ranges: np.ndarray
    moves: dict[str, Any] = field(default_factory=dict)
    split: dict[str, Any] = field(default_factory=dict)


def _select_rows(
    samples: SyncedSamples, moves: MoveLabels, config: PreprocessConfig
) -> tuple[np.ndarray, dict[str, Any]]:
    """Step 1: the synchronized rows that become recorded samples, and the move counts."""
    keys = move_keys(moves)
    n_moves = int(len(np.unique(keys)))
    settled_moves = int(len(np.unique(keys[moves.settled])))
    if config.rows == "settled":
        selected, dropped = select_settled(samples.time, moves)
        if selected.size == 0:
            raise ValueError(
                f"rows='settled': none of the {len(samples)} synchronized rows ({n_moves} "
                f"move(s), labels {moves.source}) is settled, so no move has a settled pose; "
                "build with rows='all' (`--rows all`) to keep every row"
            )
    else:
        selected, dropped = np.arange(len(samples), dtype=np.int64), 0
    info = {
        "source": moves.source,
        "synced_rows": len(samples),
        "settled_rows": int(moves.settled.sum()),
        "moves": n_moves,
        "moves_with_settled_row": settled_moves,
        "unsettled_moves_dropped": int(dropped),
    }
    return selected, info


def preprocess_samples(
    samples: SyncedSamples, config: PreprocessConfig, moves: MoveLabels | None = None
) -> PreprocessedTable:
    """Steps 1-6 of the module docstring: `SyncedSamples` -> the dataset's sample table.

    `moves`: the rows' move labels (`devrobot.data.moves`; from a ground-truth sidecar); None
    detects them from the joints (`detect_moves` with the config's settle parameters).
    """
    if moves is None:
        moves = detect_moves(
            samples.time,
            samples.joints,
            settle_velocity=config.settle_velocity,
            settle_hold=config.settle_hold,
            min_step=config.move_min_step,
        )
    if len(moves) != len(samples):
        raise ValueError(f"{len(moves)} move labels for {len(samples)} synchronized rows")
    selected, move_info = _select_rows(samples, moves, config)
    labels_in = moves.take(selected)
    n = len(selected)
    ranges = config.normalization_ranges()
    raw = {p: chip_values(samples.skin[p][selected], p, config.chip_reduce) for p in SKIN_PARTS}
    joints = np.asarray(samples.joints, dtype=np.float64)[selected]
    normalized, clipped = normalize_joints(joints, ranges)
    time = np.asarray(samples.time, dtype=np.float64)[selected]
    time_error = np.asarray(samples.time_error, dtype=np.float64)[selected]
    source_row = selected.astype(np.int64)
    mirrored = np.zeros(n, dtype=bool)
    session, move, settled = labels_in.session, labels_in.move, labels_in.settled
    if config.mirror:
        # Both arms share one range table, so normalize(mirror(x)) == mirror(normalize(x)).
        mirror_joints, mirror_raw = mirror_samples(joints, raw)
        mirror_normalized, _ = mirror_samples(normalized, raw)
        joints = np.concatenate([joints, mirror_joints])
        normalized = np.concatenate([normalized, mirror_normalized])
        raw = {p: np.concatenate([raw[p], mirror_raw[p]]) for p in SKIN_PARTS}
        time, time_error = np.tile(time, 2), np.tile(time_error, 2)
        source_row = np.tile(source_row, 2)
        session, move, settled = np.tile(session, 2), np.tile(move, 2), np.tile(settled, 2)
        mirrored = np.concatenate([mirrored, np.ones(n, dtype=bool)])
    chips = {p: binarize(raw[p], config.binarize_threshold) for p in SKIN_PARTS}
    all_chips = np.concatenate([chips[p] for p in SKIN_PARTS], axis=1)
    keys = row_keys(normalized, all_chips, config.duplicate_decimals)
    _, unique_recorded = duplicates(keys[:n])  # the recorded rows come first
    first = first_occurrence(keys)
    unique = first == np.arange(len(first))
    move_key = move_keys(MoveLabels(move, settled, moves.source, session))
    # A group: the rows of one move, their mirrors, and every exact copy of any of them.
    links = [(np.flatnonzero(~unique), first[~unique]), (np.arange(len(first)), move_key)]
    groups = sample_groups(len(first), links)
    # ... and rows of other moves closer than near_copy_radius (SPEC 9: no near-copy in test).
    near = near_copy_links(normalized, groups, config.near_copy_radius)
    if near[0].size:
        groups = sample_groups(len(first), [(np.arange(len(first)), groups), near])
    keep = unique if config.drop_duplicates else np.ones(len(first), dtype=bool)
    duplicate_of = np.where(unique, -1, first)[keep]
    labels = touched_part_labels({p: chips[p][keep] for p in SKIN_PARTS})
    kept_groups = groups[keep]
    # A group is stratified as touch when any of its rows touches.
    group_touch = np.zeros(len(first), dtype=bool)
    np.logical_or.at(group_touch, kept_groups, labels.any(axis=1))
    rng = make_rngs(config.seed)["split"]
    split = train_val_test_split(
        int(keep.sum()),
        config.test_fraction,
        config.val_fraction,
        rng,
        stratify=group_touch[kept_groups].astype(np.int64) if config.stratify else None,
        groups=kept_groups,
    )
    straddling = moves_straddling(move_key[keep], split)
    if straddling.size:  # the groups contain whole moves, so this is a bug
        raise RuntimeError(f"split: {straddling.size} move(s) straddle splits")
    leak = split_leakage(normalized[keep], time[keep], split, rng.spawn(1)[0])
    leak["moves_straddling"] = int(straddling.size)
    split_info: dict[str, Any] = {"kind": "move", "near_copy_radius": config.near_copy_radius}
    split_info["near_copy_links"] = int(near[0].size)
    split_info.update({name: int((split == name).sum()) for name in SPLITS})
    split_info["groups"] = {
        name: int(len(np.unique(kept_groups[split == name]))) for name in SPLITS
    }
    split_info["leak"] = leak

    columns: dict[str, Any] = {
        "time": time[keep],
        "time_error": time_error[keep],
        "source_row": source_row[keep],
        "session": session[keep],
        "move": move[keep],
        "settled": settled[keep],
    }
    columns.update(zip(JOINT_COLUMNS, joints[keep].T))
    columns.update(zip(NORMALIZED_COLUMNS, normalized[keep].T))
    for part in SKIN_PARTS:
        columns.update(zip(chip_columns(part), chips[part][keep].T))
    if config.keep_raw_chips:
        for part in SKIN_PARTS:
            columns.update(zip(raw_chip_columns(part), raw[part][keep].T))
    columns.update(zip(TOUCHED_COLUMNS, labels.T))
    columns["split"] = pd.array(split, dtype="str")
    columns["mirrored"] = mirrored[keep]
    columns["unique"] = unique[keep]
    columns["duplicate_of"] = duplicate_of.astype(np.int64)
    frame = pd.DataFrame(columns)
    return PreprocessedTable(
        frame=frame,
        recorded_samples=n,
        unique_samples=unique_recorded,
        duplicates_dropped=int((~keep).sum()),
        clipped={name: int(c) for name, c in zip(JOINT_COLUMNS, clipped)},
        ranges=ranges,
        moves=move_info,
        split=split_info,
    )


# --- the card -----------------------------------------------------------------------------------
def _check_sync_report(sync_report: Mapping[str, Any]) -> dict[str, Any]:
    missing = [k for k in SYNC_REPORT_KEYS if k not in sync_report]
    if missing:
        raise ValueError(f"sync_report is missing {missing}; expected keys {SYNC_REPORT_KEYS}")
    if not isinstance(sync_report["method"], str) or not sync_report["method"]:
        raise ValueError(f"sync_report['method'] must be a name, got {sync_report['method']!r}")
    report: dict[str, Any] = {"method": sync_report["method"]}
    for key in SYNC_REPORT_KEYS[1:]:
        rate = sync_report[key]
        if rate is not None:
            if isinstance(rate, bool) or not isinstance(rate, (int, float, np.floating)):
                raise ValueError(f"sync_report[{key!r}] must be a number or None, got {rate!r}")
            rate = float(rate)
            if math.isnan(rate):  # a rate over no rows: unknown, like a missing ground truth
                rate = None
            elif not 0.0 <= rate <= 1.0:
                raise ValueError(f"sync_report[{key!r}] must be a rate in [0, 1], got {rate}")
        report[key] = rate
    return report


def _check_rejected(rejected: Mapping[str, Mapping[str, int]]) -> dict[str, dict[str, int]]:
    clean: dict[str, dict[str, int]] = {}
    for file, kinds in sorted(rejected.items()):
        if not isinstance(kinds, Mapping):
            raise ValueError(f"rejected[{file!r}] must map kind -> count, got {kinds!r}")
        clean[str(file)] = {}
        for kind, count in sorted(kinds.items()):
            if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 0:
                raise ValueError(f"rejected[{file!r}][{kind!r}] must be a count, got {count!r}")
            clean[str(file)][str(kind)] = int(count)
    return clean


def make_card(
    table: PreprocessedTable,
    config: PreprocessConfig,
    sync_report: Mapping[str, Any],
    rejected: Mapping[str, Mapping[str, int]],
) -> dict[str, Any]:
    """The `card.json` content (stable keys; counts over the rows of the table unless named
    `recorded_`/`unique_`)."""
    frame = table.frame
    touched = frame[list(TOUCHED_COLUMNS)].to_numpy(dtype=bool)
    touch = touched.any(axis=1)
    n_recorded = table.recorded_samples
    return {
        "schema_version": SCHEMA_VERSION,
        "samples": len(frame),
        "recorded_samples": n_recorded,
        "mirrored_samples": int(frame["mirrored"].sum()),
        "touch_samples": int(touch.sum()),
        "no_touch_samples": int((~touch).sum()),
        "unique_samples": table.unique_samples,
        "unique_fraction": table.unique_samples / n_recorded if n_recorded else None,
        "duplicates_dropped": table.duplicates_dropped,
        "per_part": {part: int(touched[:, i].sum()) for i, part in enumerate(SKIN_PARTS)},
        "per_pair": touched_part_combinations(touched),
        "per_chip": {
            part: frame[list(chip_columns(part))].to_numpy(dtype=np.int64).sum(axis=0).tolist()
            for part in SKIN_PARTS
        },
        "sync": _check_sync_report(sync_report),
        "rejected": _check_rejected(rejected),
        "normalization": {
            "name": config.normalization,
            "ranges": table.ranges.tolist(),
            "clipped": dict(table.clipped),
            "clipped_total": int(sum(table.clipped.values())),
        },
        "rows": config.rows,
        "moves": dict(table.moves),
        "splits": {name: int((frame["split"] == name).sum()) for name in SPLITS},
        "split": _jsonable(table.split),
        "seed": config.seed,
    }


def _fmt_rate(rate: float | None) -> str:
    return "n/a (no ground truth)" if rate is None else f"{100.0 * rate:.2f}%"


def format_card(card: Mapping[str, Any], *, figure: bool = False) -> str:
    """The card as Markdown text (readable as plain text too); `figure` adds the touch map."""
    sync = card["sync"]
    unique = card["unique_fraction"]
    lo, hi = THESIS_UNIQUE_FRACTION
    lines = [
        "# Dataset card",
        "",
        f"Schema version {card['schema_version']}, split seed {card['seed']}, synchronization "
        f"method `{sync['method']}`.",
        "",
        "| quantity | value |",
        "| --- | --- |",
        f"| samples | {card['samples']} |",
        f"| recorded samples | {card['recorded_samples']} |",
        f"| mirrored samples | {card['mirrored_samples']} |",
        f"| touch samples | {card['touch_samples']} |",
        f"| no-touch samples | {card['no_touch_samples']} |",
        f"| unique configurations (recorded) | {card['unique_samples']} |",
        "| unique fraction (recorded; thesis "
        f"{lo:.0%}-{hi:.0%}) | {'n/a' if unique is None else f'{unique:.1%}'} |",
        f"| duplicates dropped | {card['duplicates_dropped']} |",
        f"| rows | {card['rows']} |",
        f"| train / val / test | {card['splits']['train']} / {card['splits']['val']} / "
        f"{card['splits']['test']} |",
        f"| mislabel rate ({sync['method']}) | {_fmt_rate(sync['mislabel_rate'])} |",
        f"| mislabel rate (thesis method) | {_fmt_rate(sync['mislabel_rate_thesis'])} |",
        "",
        "## Touches per part",
        "",
        "| part | samples |",
        "| --- | --- |",
        *(f"| {part} | {count} |" for part, count in card["per_part"].items()),
        "",
        "## Touched-part combinations",
        "",
        "| parts | samples |",
        "| --- | --- |",
        *(
            f"| {combo.replace('|', ' + ')} | {count} |"
            for combo, count in card["per_pair"].items()
        ),
    ]
    if not card["per_pair"]:
        lines.append("| (no touch) | 0 |")
    lines += _split_lines(card)
    norm = card["normalization"]
    lines += [
        "",
        f"## Joint normalization: `{norm['name']}`",
        "",
        f"Every joint to [0, 1] with its own range (degrees); {norm['clipped_total']} recorded "
        "values fell outside their range and were clipped.",
        "",
        "| motor | min | max | clipped left | clipped right |",
        "| --- | --- | --- | --- | --- |",
    ]
    for motor, (low, high) in zip(ARM_MOTORS, norm["ranges"]):
        left, right = norm["clipped"][f"left_{motor}"], norm["clipped"][f"right_{motor}"]
        lines.append(f"| {motor} | {low:g} | {high:g} | {left} | {right} |")
    if card.get("sessions"):  # a build over many sessions (devrobot babble --sessions N)
        lines += ["", "## Sessions", "",
                  "| session | seed | synced rows | samples | touch | train / val / test |",
                  "| --- | --- | --- | --- | --- | --- |"]  # fmt: skip
        for s in card["sessions"]:
            split = s.get("splits", {})
            lines.append(f"| {s['id']} | {s.get('seed')} | {s['synced_rows']} | "
                         f"{s.get('samples')} | {s.get('touch_samples')} | {split.get('train')} "
                         f"/ {split.get('val')} / {split.get('test')} |")  # fmt: skip
    lines += ["", "## Rejected dump lines", ""]
    if card["rejected"]:
        lines += ["| file | kind | lines |", "| --- | --- | --- |"]
        for file, kinds in card["rejected"].items():
            lines += [f"| {file} | {kind} | {count} |" for kind, count in kinds.items()]
            if not kinds:
                lines.append(f"| {file} | (none) | 0 |")
    else:
        lines.append("None reported.")
    if figure:
        lines += [
            "",
            "## Touches per chip",
            "",
            f"![Samples in which each chip is touched, on the skin layout]({FIGURE_FILE})",
        ]
    return "\n".join(lines) + "\n"


def _fmt(value: float | None, spec: str) -> str:
    return "n/a" if value is None else format(value, spec)


def _split_lines(card: Mapping[str, Any]) -> list[str]:
    """The card's "Moves" and "Split" sections."""
    moves, split = card["moves"], card["split"]
    leak = split["leak"]
    share = f"share_within_{LEAK_RADIUS:g}"
    rows = (
        "one row per move, the settled pose's sample (middle of its settled rows)"
        if card["rows"] == "settled"
        else "every synchronized row"
    )
    groups = split["groups"]
    return [
        "",
        "## Moves",
        "",
        f"Move labels from `{moves['source']}`; rows: {rows}. {moves['synced_rows']} "
        f"synchronized rows ({moves['settled_rows']} settled) in {moves['moves']} moves, "
        f"{moves['moves_with_settled_row']} with a settled row; "
        f"{moves['unsettled_moves_dropped']} moves without one dropped.",
        "",
        "## Split",
        "",
        f"By `{split['kind']}`: {groups['train']} / {groups['val']} / {groups['test']} groups "
        "(a move with its mirror images, the exact copies of its rows and the rows of other "
        f"moves within {split['near_copy_radius']:g} of them: {split['near_copy_links']} such "
        f"links) to train / val / test, {split['train']} / {split['val']} / {split['test']} "
        f"rows; {leak['moves_straddling']} moves straddle splits.",
        "",
        "| test row's nearest train/val row (normalized joints) | this split | random row split |",
        "| --- | --- | --- |",
        f"| median distance | {_fmt(leak['median_nn_distance'], '.4f')} | "
        f"{_fmt(leak['random_split_median_nn_distance'], '.4f')} |",
        f"| median time gap (s) | {_fmt(leak['median_time_gap_s'], '.3f')} | "
        f"{_fmt(leak['random_split_median_time_gap_s'], '.3f')} |",
        f"| share within {LEAK_RADIUS:g} | {_fmt(leak[share], '.1%')} | "
        f"{_fmt(leak['random_split_' + share], '.1%')} |",
        "",
        "A test row whose nearest training row is a few thousandths away and milliseconds "
        "apart is a near-copy of it, so test figures on such a split measure recall of the "
        "training rows rather than generalization; the random row split shows how much of that "
        "holding out whole moves removes.",
    ]


def _touch_map_png(per_chip: Mapping[str, list[int]]) -> bytes:
    from devrobot.viz import FIGURE_DPI
    from devrobot.viz.skin_map import plot_skin_touch_map

    counts = {part: np.asarray(values, dtype=np.int64) for part, values in per_chip.items()}
    fig = plot_skin_touch_map(counts, title="Dataset touch map: samples with each chip touched")
    fig.axes[-1].set_ylabel("samples in which the chip is touched (count)")  # the colour bar
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=FIGURE_DPI)
    return buffer.getvalue()


def _jsonable(value: Any) -> Any:
    """`value` as plain JSON data (numpy scalars and arrays converted, other objects as text)."""

    def default(obj: Any) -> Any:
        if isinstance(obj, np.generic):
            return obj.item()
        if isinstance(obj, np.ndarray):
            return obj.tolist()
        return str(obj)

    return json.loads(json.dumps(value, default=default))


def software_versions() -> dict[str, str]:
    """The versions a dataset's build.json records."""
    return {
        "devrobot": devrobot.__version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pandas": pd.__version__,
        "pyarrow": pyarrow.__version__,
    }


def build_dataset(
    samples: SyncedSamples,
    *,
    out: Path,
    config: PreprocessConfig,
    sync_report: Mapping[str, Any],
    rejected: Mapping[str, Mapping[str, int]],
    sources: Mapping[str, Path],
    moves: MoveLabels | None = None,
    figure: bool = True,
    overwrite: bool = False,
    card_extra: Callable[[PreprocessedTable], Mapping[str, Any]] | None = None,
) -> Path:
    """Preprocess `samples` and write the dataset directory `out`; returns `out`.

    `sync_report`: {"method", "mislabel_rate", "mislabel_rate_thesis"} (rates in [0, 1], None
    without ground truth; `method` must be `samples.method`); `rejected`: dump file -> {kind of
    rejected line: count}; `sources`: name -> dump port folder (its data.log / info.log are
    hashed into build.json) or file. `moves`: the rows' move labels (None: detected from the
    joints, see `preprocess_samples`). `figure`: draw `chip_touch_map.png`. `card_extra(table)`:
    keys added to (or replacing) the card's, e.g. per-session counts of a merged build. The
    directory appears complete or not at all (see `devrobot.io.dataset_files.write_dataset`).
    """
    if len(samples) == 0:
        raise ValueError("no samples to build a dataset from (the synchronized table is empty)")
    report = _check_sync_report(sync_report)
    if report["method"] != samples.method:
        raise ValueError(
            f"sync_report is for method {report['method']!r} but the samples were synchronized "
            f"by {samples.method!r}"
        )
    hashes = source_hashes(sources)
    table = preprocess_samples(samples, config, moves)
    card = make_card(table, config, report, rejected)
    if card_extra is not None:
        card.update(_jsonable(dict(card_extra(table))))
    build = {
        "schema_version": SCHEMA_VERSION,
        "config": to_dict(config),
        "seed": config.seed,
        "sources": hashes,
        "sync": {"method": samples.method, "info": _jsonable(samples.info)},
        "moves": {"source": table.moves["source"]},
        "software": software_versions(),
    }
    return write_dataset(
        out,
        table.frame,
        card=card,
        build=build,
        card_markdown=format_card(card, figure=figure),
        figure_png=_touch_map_png(card["per_chip"]) if figure else None,
        overwrite=overwrite,
    )


def dataset_info(path: str | Path) -> str:
    """The card of the dataset at `path` as text (checks the dataset like `read_dataset`)."""
    dataset = read_dataset(path)
    if dataset.kind == "grasp":
        from devrobot.data.grasp_dataset import format_grasp_card

        return f"{Path(path) / CARD_FILE}\n\n" + format_grasp_card(dataset.card)
    return f"{Path(path) / CARD_FILE}\n\n" + format_card(dataset.card)
