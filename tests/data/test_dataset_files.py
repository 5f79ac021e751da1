"""The dataset directory: build from synthetic synchronized samples, read back, card counts,
clear errors for damaged files, and no half-written dataset after a failed build."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import devrobot.io.dataset_files as dataset_files
from devrobot.data.dataset import build_dataset, dataset_info, preprocess_samples
from devrobot.data.moves import MoveLabels
from devrobot.data.preprocess import PreprocessConfig, normalization_ranges
from devrobot.data.samples import SyncedSamples
from devrobot.icub import ARM_MOTORS, SKIN_PARTS
from devrobot.io.dataset_files import (
    CHIP_COLUMNS,
    SCHEMA_VERSION,
    DatasetError,
    chip_columns,
    read_dataset,
)

N = 300
MOVES = MoveLabels.one_per_row(N)  # every synthetic sample its own settled move
TAXELS = (0, 1, 2, 3, 4, 5, 7, 8, 9, 11)
SYNC_REPORT = {"method": "thesis", "mislabel_rate": 0.125, "mislabel_rate_thesis": None}
REJECTED = {"left_arm/data.log": {"truncated": 1, "bad_count": 2}, "torso/data.log": {}}
CARD_KEYS = {
    "samples", "touch_samples", "no_touch_samples", "unique_fraction", "per_part", "per_pair",
    "sync", "rejected", "normalization", "splits", "rows", "moves", "split",
}  # fmt: skip


def _touch_chip(port: np.ndarray, rows: slice, chip_slot: int) -> None:
    """iCub_SIM style: every taxel of the chip reads 255, the pads stay 0."""
    for offset in TAXELS:
        port[rows, chip_slot * 12 + offset] = 255.0


def synthetic_samples() -> SyncedSamples:
    """300 rows with known touches, 20 exact duplicates and 3 out-of-range joint values.

    rows 0-59: left index fingertip (chip 0) on right forearm chip 0;
    rows 60-89: right palm triangle 0 (chip 5) on left forearm chip 16 (1-based slots 205-216);
    rows 90-99: left thumb (chip 4) alone; rows 100-299: no touch;
    rows 200-219: copies of rows 100-119.
    """
    rng = np.random.default_rng(42)
    table = normalization_ranges("thesis")
    joints = rng.uniform(table[:, 0], table[:, 1], size=(N, 2, 16)).reshape(N, 32)
    skin = {p: np.zeros((N, 192 if p.endswith("hand") else 384)) for p in SKIN_PARTS}
    _touch_chip(skin["left_hand"], slice(0, 60), 0)
    _touch_chip(skin["right_forearm"], slice(0, 60), 0)
    _touch_chip(skin["right_hand"], slice(60, 90), 8)
    _touch_chip(skin["left_forearm"], slice(60, 90), 17)
    _touch_chip(skin["left_hand"], slice(90, 100), 4)
    joints[200:220] = joints[100:120]
    roll = ARM_MOTORS.index("shoulder_roll")
    elbow = ARM_MOTORS.index("elbow")
    joints[[5, 7], roll] = 170.0  # thesis range [0, 160]
    joints[3, 16 + elbow] = 10.0  # thesis range [15, 105]
    time = 1_700_000_000.0 + 0.05 * np.arange(N)
    return SyncedSamples(time, joints, skin, np.full(N, 0.004), "thesis", {"kept": N})


@pytest.fixture(scope="module")
def samples() -> SyncedSamples:
    return synthetic_samples()


@pytest.fixture(scope="module")
def sources(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("dumps")
    out = {}
    for port in ("left_arm", "right_arm", "left_hand", "torso"):
        folder = root / port
        folder.mkdir()
        (folder / "data.log").write_text(f"0 1.0 {port} data\n")
        (folder / "info.log").write_text("Type: Bottle;\n")
        out[port] = folder
    return out


def _build(samples, sources, out: Path, figure: bool = False, **config) -> Path:
    return build_dataset(
        samples,
        out=out,
        config=PreprocessConfig(**config),
        sync_report=SYNC_REPORT,
        rejected=REJECTED,
        sources=sources,
        moves=MOVES,
        figure=figure,
    )


@pytest.fixture(scope="module")
def built(samples, sources, tmp_path_factory) -> Path:
    return _build(samples, sources, tmp_path_factory.mktemp("ds") / "dataset", figure=True)


def test_directory_layout(built):
    names = sorted(p.name for p in built.iterdir())
    assert names == [
        "build.json", "card.json", "card.md", "chip_touch_map.png", "data.parquet",
        "schema_version",
    ]  # fmt: skip
    assert (built / "schema_version").read_text().strip() == str(SCHEMA_VERSION)
    assert (built / "chip_touch_map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    card_md = (built / "card.md").read_text()
    assert "chip_touch_map.png" in card_md and "| samples | 600 |" in card_md
    assert [p.name for p in built.parent.iterdir()] == ["dataset"]  # no temp dirs left


def test_round_trip_equals_written(built, samples):
    written = preprocess_samples(samples, PreprocessConfig(), MOVES).frame
    dataset = read_dataset(built)
    pd.testing.assert_frame_equal(dataset.frame, written)
    assert dict(dataset.frame.dtypes) == dict(written.dtypes)
    assert dataset.frame["left_hand:0"].dtype == np.uint8
    assert dataset.frame["mirrored"].dtype == bool
    assert dataset.frame["duplicate_of"].dtype == np.int64
    assert len(dataset) == 600 and dataset.joints.shape == (600, 32)
    assert dataset.chips("right_forearm").shape == (600, 23)
    np.testing.assert_array_equal(dataset.joints[:N], samples.joints)


def test_columns_hold_compressed_chips_and_normalized_joints(built, samples):
    frame = read_dataset(built).frame
    assert len(CHIP_COLUMNS) == 64 and chip_columns("right_forearm")[-1] == "right_forearm:22"
    recorded = frame[~frame["mirrored"]]
    np.testing.assert_array_equal(recorded["left_hand:0"], np.r_[np.ones(60), np.zeros(240)])
    np.testing.assert_array_equal(recorded["left_forearm:16"][60:90], 1)
    assert recorded["left_forearm:16"].sum() == 30
    assert recorded["right_hand:5"].sum() == 30 and recorded["left_hand:4"].sum() == 10
    assert recorded[list(CHIP_COLUMNS)].to_numpy().sum() == 60 * 2 + 30 * 2 + 10
    assert recorded["raw_left_hand:0"].iloc[0] == 255.0
    # Normalized columns match Table 3.1, clipped to [0, 1].
    pitch = ARM_MOTORS.index("shoulder_pitch")
    expected = (samples.joints[:, pitch] + 90.0) / 100.0
    np.testing.assert_allclose(recorded["n_left_shoulder_pitch"], expected)
    assert recorded["n_left_shoulder_roll"].iloc[5] == 1.0
    # Mirror rows: left and right swapped, chip by chip.
    mirrored = frame[frame["mirrored"]]
    np.testing.assert_array_equal(mirrored["right_hand:0"], recorded["left_hand:0"])
    np.testing.assert_array_equal(mirrored["left_forearm:0"], recorded["right_forearm:0"])
    np.testing.assert_array_equal(mirrored["right_elbow"], recorded["left_elbow"])
    np.testing.assert_array_equal(mirrored["source_row"], np.arange(N))


def test_card_has_stable_keys_and_right_counts(built):
    card = json.loads((built / "card.json").read_text())
    assert CARD_KEYS <= set(card)
    assert card["samples"] == 600 and card["recorded_samples"] == N
    assert card["mirrored_samples"] == 300
    assert card["touch_samples"] == 200 and card["no_touch_samples"] == 400
    assert card["unique_samples"] == 280
    assert card["unique_fraction"] == pytest.approx(280 / 300)
    assert card["per_part"] == {
        "left_hand": 100, "left_forearm": 90, "right_hand": 100, "right_forearm": 90,
    }  # fmt: skip
    assert card["per_pair"] == {
        "left_forearm|right_hand": 90, "left_hand": 10, "left_hand|right_forearm": 90,
        "right_hand": 10,
    }  # fmt: skip
    assert card["sync"] == {
        "method": "thesis",
        "mislabel_rate": 0.125,
        "mislabel_rate_thesis": None,
    }
    assert card["rejected"] == REJECTED
    norm = card["normalization"]
    assert norm["name"] == "thesis" and norm["ranges"][0] == [-90.0, 10.0]
    assert norm["clipped"]["left_shoulder_roll"] == 2 and norm["clipped"]["right_elbow"] == 1
    assert norm["clipped_total"] == 3
    assert sum(card["splits"].values()) == 600 and set(card["splits"]) == {"train", "val", "test"}
    assert card["rows"] == "settled"
    assert card["moves"] == {
        "source": "given", "synced_rows": N, "settled_rows": N, "moves": N,
        "moves_with_settled_row": N, "unsettled_moves_dropped": 0,
    }  # fmt: skip
    split = card["split"]
    assert split["kind"] == "move" and split["leak"]["moves_straddling"] == 0
    assert {k: split[k] for k in ("train", "val", "test")} == card["splits"]
    assert card["per_chip"]["left_hand"][0] == 60 and card["per_chip"]["right_hand"][0] == 60


def test_split_stratified_and_groups_kept_together(built):
    frame = read_dataset(built).frame
    touch = frame[[f"touched_{p}" for p in SKIN_PARTS]].any(axis=1).to_numpy()
    test = (frame["split"] == "test").to_numpy()
    # 100 touch groups (sample + mirror): exactly 20 go to test.
    assert test[touch].sum() == 40
    # A sample, its mirror image and its copies share the split.
    assert (test[:N] == test[N:]).all()
    assert (test[100:120] == test[200:220]).all()
    # Duplicates are flagged and point at their first occurrence.
    assert (~frame["unique"]).sum() == 40
    np.testing.assert_array_equal(frame["duplicate_of"][200:220], np.arange(100, 120))
    assert (frame["duplicate_of"][frame["unique"]] == -1).all()


def test_build_is_reproducible(samples, sources, built, tmp_path):
    again = _build(samples, sources, tmp_path / "again")
    a, b = read_dataset(built), read_dataset(again)
    pd.testing.assert_frame_equal(a.frame, b.frame)
    assert a.card == b.card
    other = read_dataset(_build(samples, sources, tmp_path / "seed1", seed=1))
    assert not other.frame["split"].equals(a.frame["split"])


def test_build_json_records_config_and_source_hashes(built, sources):
    build = json.loads((built / "build.json").read_text())
    assert build["seed"] == 0 and build["config"]["normalization"] == "thesis"
    assert build["software"]["devrobot"]
    for name, folder in sources.items():
        files = build["sources"][name]["files"]
        for log in ("data.log", "info.log"):
            assert files[log] == hashlib.sha256((folder / log).read_bytes()).hexdigest()
    assert build["sync"] == {"method": "thesis", "info": {"kept": N}}


def test_drop_duplicates_and_no_mirror(samples, sources, tmp_path):
    dropped = read_dataset(_build(samples, sources, tmp_path / "d", drop_duplicates=True))
    assert len(dropped) == 560 and dropped.frame["unique"].all()
    assert dropped.card["duplicates_dropped"] == 40
    assert (dropped.frame["duplicate_of"] == -1).all()
    plain = read_dataset(_build(samples, sources, tmp_path / "p", mirror=False))
    assert len(plain) == N and not plain.frame["mirrored"].any()
    assert plain.card["per_part"]["left_hand"] == 70
    # Groups: 100 touch rows, 180 no-touch configurations (rows 200-219 join rows 100-119).
    test = np.flatnonzero(plain.frame["split"] == "test")
    assert (test < 100).sum() == 20
    group = np.where((test >= 200) & (test < 220), test - 100, test)
    assert len(np.unique(group[test >= 100])) == 36  # round(0.2 * 180)


def test_dataset_info_text(built):
    text = dataset_info(built)
    assert "card.json" in text and "| touch samples | 200 |" in text
    assert "| left_hand + right_forearm | 90 |" in text
    assert "12.50%" in text and "n/a (no ground truth)" in text


def _copy(built: Path, tmp_path: Path) -> Path:
    import shutil

    target = tmp_path / "copy"
    shutil.copytree(built, target)
    return target


def test_schema_version_mismatch_names_the_file(built, sources, tmp_path):
    copy = _copy(built, tmp_path)
    (copy / "schema_version").write_text("1\n")
    with pytest.raises(DatasetError, match=r"copy/schema_version: dataset schema version 1, ") as e:
        read_dataset(copy)
    message = str(e.value)
    assert f"reads version {SCHEMA_VERSION}" in message
    assert f"dataset build {next(iter(sources.values())).parent} --out {copy}" in message
    (copy / "schema_version").write_text("one\n")
    with pytest.raises(DatasetError, match=r"schema_version: expected an integer"):
        read_dataset(copy)
    (copy / "schema_version").unlink()
    with pytest.raises(DatasetError, match=r"schema_version: missing"):
        read_dataset(copy)


def test_corrupt_or_missing_files_name_the_file(built, tmp_path):
    copy = _copy(built, tmp_path)
    good = (copy / "data.parquet").read_bytes()
    (copy / "data.parquet").write_bytes(good[: len(good) // 2])
    with pytest.raises(DatasetError, match=r"copy/data.parquet: cannot read Parquet"):
        read_dataset(copy)
    (copy / "data.parquet").write_bytes(b"not a parquet file at all")
    with pytest.raises(DatasetError, match=r"data.parquet: cannot read Parquet"):
        read_dataset(copy)
    (copy / "data.parquet").write_bytes(good)
    (copy / "card.json").write_text("{ truncated")
    with pytest.raises(DatasetError, match=r"copy/card.json: not valid JSON"):
        read_dataset(copy)
    (copy / "card.json").unlink()
    with pytest.raises(DatasetError, match=r"copy/card.json: missing"):
        read_dataset(copy)
    (copy / "data.parquet").unlink()
    with pytest.raises(DatasetError, match=r"copy/data.parquet: missing"):
        read_dataset(copy)
    with pytest.raises(DatasetError, match="no dataset directory"):
        read_dataset(tmp_path / "nowhere")


def test_wrong_columns_and_card_mismatch_name_the_file(built, tmp_path):
    copy = _copy(built, tmp_path)
    frame = pd.read_parquet(copy / "data.parquet")
    frame.drop(columns=["left_hand:3"]).to_parquet(copy / "data.parquet", index=False)
    with pytest.raises(DatasetError, match=r"data.parquet: missing 1 column\(s\): left_hand:3"):
        read_dataset(copy)
    frame.astype({"left_hand:3": "float64"}).to_parquet(copy / "data.parquet", index=False)
    with pytest.raises(DatasetError, match=r"wrong column dtype\(s\): left_hand:3: float64"):
        read_dataset(copy)
    frame.iloc[:10].to_parquet(copy / "data.parquet", index=False)
    with pytest.raises(DatasetError, match=r"card.json: card says 600 samples"):
        read_dataset(copy)


def test_failed_build_leaves_no_dataset(samples, sources, tmp_path, monkeypatch):
    real = dataset_files.atomic_write_text
    written: list[str] = []

    def dies_on_card_md(path, text, encoding="utf-8"):
        if Path(path).name == "card.md":
            written.extend(sorted(p.name for p in Path(path).parent.iterdir()))
            raise KeyboardInterrupt("killed while writing card.md")
        return real(path, text, encoding)

    monkeypatch.setattr(dataset_files, "atomic_write_text", dies_on_card_md)
    with pytest.raises(KeyboardInterrupt):
        _build(samples, sources, tmp_path / "killed")
    assert {"data.parquet", "build.json", "card.json"} <= set(written)  # files were written
    assert list(tmp_path.iterdir()) == []  # neither the dataset nor its temp directory


def test_existing_dataset_is_kept_unless_overwrite(samples, sources, tmp_path, monkeypatch):
    out = _build(samples, sources, tmp_path / "ds", mirror=False)
    with pytest.raises(FileExistsError, match="already exists"):
        _build(samples, sources, out)
    # A replacing build that fails leaves the old dataset as it was.
    monkeypatch.setattr(dataset_files, "_parquet_bytes", lambda frame: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        build_dataset(samples, out=out, config=PreprocessConfig(), sync_report=SYNC_REPORT,
                      rejected={}, sources=sources, moves=MOVES, figure=False,
                      overwrite=True)  # fmt: skip
    monkeypatch.undo()
    assert len(read_dataset(out)) == N
    build_dataset(samples, out=out, config=PreprocessConfig(), sync_report=SYNC_REPORT,
                  rejected={}, sources=sources, moves=MOVES, figure=False,
                      overwrite=True)  # fmt: skip
    assert len(read_dataset(out)) == 2 * N
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ds"]


def test_bad_inputs_are_refused(samples, sources, tmp_path):
    kwargs = dict(
        out=tmp_path / "x", config=PreprocessConfig(), rejected={}, sources=sources, moves=MOVES
    )
    with pytest.raises(ValueError, match="missing \\['mislabel_rate_thesis'\\]"):
        build_dataset(samples, sync_report={"method": "thesis", "mislabel_rate": 0.1}, **kwargs)
    with pytest.raises(ValueError, match="synchronized by 'thesis'"):
        build_dataset(samples, sync_report={**SYNC_REPORT, "method": "nearest"}, **kwargs)
    with pytest.raises(ValueError, match="rate in \\[0, 1\\]"):
        build_dataset(samples, sync_report={**SYNC_REPORT, "mislabel_rate": 12.5}, **kwargs)
    with pytest.raises(ValueError, match="rate in \\[0, 1\\]"):
        build_dataset(samples, sync_report={**SYNC_REPORT, "mislabel_rate": np.inf}, **kwargs)
    with pytest.raises(FileNotFoundError, match="data.log does not exist"):
        missing = {"gone": tmp_path / "gone"}
        (tmp_path / "gone").mkdir()
        build_dataset(samples, sync_report=SYNC_REPORT, **{**kwargs, "sources": missing})
    assert not (tmp_path / "x").exists()
    # A rate measured over no rows (NaN) is recorded as unknown.
    nan_report = {**SYNC_REPORT, "mislabel_rate": float("nan")}
    out = build_dataset(samples, sync_report=nan_report, figure=False, **kwargs)
    assert read_dataset(out).card["sync"]["mislabel_rate"] is None


# --- moves, rows and the split ------------------------------------------------------------------
def _jittered(samples: SyncedSamples, rows_per_move: int = 5) -> tuple[SyncedSamples, MoveLabels]:
    """The synthetic rows as moves of `rows_per_move` rows each: every move's rows share its
    first row's pose up to 0.01 deg and its skin, like the 20 ms rows of one settled pose; the
    last 3 rows of each move are settled, except in move 7, which never settles."""
    move = np.arange(N) // rows_per_move
    first = move * rows_per_move
    jitter = np.random.default_rng(1).normal(scale=0.01, size=(N, 32))
    joints = samples.joints[first] + jitter
    skin = {p: samples.skin[p][first] for p in SKIN_PARTS}
    settled = (np.arange(N) % rows_per_move) >= rows_per_move - 3
    settled[move == 7] = False
    table = SyncedSamples(samples.time, joints, skin, samples.time_error, "thesis", {})
    return table, MoveLabels(move, settled, "given")


def test_rows_settled_keeps_the_middle_settled_row_of_each_move(samples, sources, tmp_path):
    table, moves = _jittered(samples)
    kwargs = dict(moves=moves, sync_report=SYNC_REPORT, rejected={}, sources=sources)
    out = build_dataset(
        table, out=tmp_path / "s", config=PreprocessConfig(), figure=False, **kwargs
    )
    dataset = read_dataset(out)
    recorded = dataset.frame[~dataset.frame["mirrored"]]
    expected = np.array([5 * m + 3 for m in range(60) if m != 7])  # rows 2-4 settled -> 3
    np.testing.assert_array_equal(recorded["source_row"], expected)
    np.testing.assert_array_equal(recorded["move"], expected // 5)
    assert recorded["settled"].all() and (dataset.sessions == 0).all()
    assert len(dataset) == 2 * 59  # + the mirrors, with their source's move
    mirrored = dataset.frame[dataset.frame["mirrored"]]
    np.testing.assert_array_equal(mirrored["move"], recorded["move"])
    card = dataset.card
    assert card["moves"]["moves"] == 60 and card["moves"]["unsettled_moves_dropped"] == 1
    assert card["recorded_samples"] == 59 and card["rows"] == "settled"
    every = read_dataset(
        build_dataset(table, out=tmp_path / "a", config=PreprocessConfig(rows="all"), **kwargs)
    )
    assert len(every) == 2 * N and every.card["moves"]["unsettled_moves_dropped"] == 0
    np.testing.assert_array_equal(every.moves[:N], moves.move)
    np.testing.assert_array_equal(every.settled[:N], moves.settled)
    with pytest.raises(ValueError, match="none of the 300 synchronized rows .* is settled"):
        unsettled = MoveLabels(moves.move, np.zeros(N, dtype=bool), "given")
        build_dataset(table, out=tmp_path / "n", config=PreprocessConfig(),
                      **{**kwargs, "moves": unsettled})  # fmt: skip


def test_rows_all_split_by_move_leaks_far_less_than_a_random_row_split(samples, sources, tmp_path):
    table, moves = _jittered(samples)
    out = build_dataset(table, out=tmp_path / "a", config=PreprocessConfig(rows="all"),
                        moves=moves, sync_report=SYNC_REPORT, rejected={}, sources=sources,
                        figure=True)  # fmt: skip
    dataset = read_dataset(out)
    frame = dataset.frame
    assert (frame.groupby(["session", "move"])["split"].nunique() == 1).all()
    leak = dataset.card["split"]["leak"]
    assert leak["moves_straddling"] == 0 and leak["share_within_0.005"] == 0.0
    assert leak["median_nn_distance"] > 0.5  # other poses: uniform draws in 32-D
    assert leak["random_split_median_nn_distance"] < 0.005  # a sibling row of the same move
    assert leak["random_split_share_within_0.005"] > 0.9
    text = (out / "card.md").read_text()
    assert "## Split" in text and "| median distance |" in text and "random row split" in text
    # A move split across train and test is refused when read, naming the move.
    frame.loc[frame.index[frame["move"] == 12][0], "split"] = (
        "test" if frame.loc[frame["move"] == 12, "split"].iloc[0] != "test" else "train"
    )
    frame.to_parquet(out / "data.parquet", index=False)
    with pytest.raises(DatasetError, match=r"data.parquet: move 12 of session 0 straddles"):
        read_dataset(out)


def test_near_copies_of_other_moves_join_their_group(samples, sources, tmp_path):
    joints = samples.joints.copy()
    joints[250] = joints[130]
    joints[250, 0] += 0.3  # 0.003 normalized: a near-copy of row 130, not an exact copy
    table = SyncedSamples(samples.time, joints, samples.skin, samples.time_error, "thesis", {})
    kwargs = dict(moves=MOVES, sync_report=SYNC_REPORT, rejected={}, sources=sources,
                  figure=False)  # fmt: skip
    for seed in range(4):
        out = build_dataset(table, out=tmp_path / f"n{seed}", config=PreprocessConfig(seed=seed),
                            **kwargs)  # fmt: skip
        dataset = read_dataset(out)
        split = dataset.frame["split"].to_numpy()
        assert split[250] == split[130] and split[N + 250] == split[N + 130]
        assert dataset.card["split"]["near_copy_links"] == 2  # the row and its mirror
        assert dataset.card["split"]["leak"]["share_within_0.005"] == 0.0
    apart = read_dataset(build_dataset(
        table, out=tmp_path / "off", config=PreprocessConfig(near_copy_radius=0.0), **kwargs
    ))  # fmt: skip
    assert apart.card["split"]["near_copy_links"] == 0


def test_val_split_is_drawn_from_the_remaining_groups(built):
    dataset = read_dataset(built)
    frame = dataset.frame
    touch = frame[[f"touched_{p}" for p in SKIN_PARTS]].any(axis=1).to_numpy()
    recorded = ~frame["mirrored"].to_numpy()
    # 100 touch samples (each a move with its mirror): 20 to test, 16 of the other 80 to val.
    assert (frame["split"].to_numpy()[recorded & touch] == "test").sum() == 20
    assert (frame["split"].to_numpy()[recorded & touch] == "val").sum() == 16
    assert len(dataset.split("val")) == dataset.card["splits"]["val"] > 0
    with pytest.raises(ValueError, match="split must be one of"):
        dataset.split("validation")
