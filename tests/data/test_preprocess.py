"""Preprocessing: always-zero slots, chip compression, normalization, mirror, duplicates, split."""

from __future__ import annotations

import numpy as np
import pytest

from devrobot.config import ConfigError
from devrobot.data.preprocess import (
    PreprocessConfig,
    binarize,
    chip_values,
    denormalize_joints,
    duplicates,
    first_occurrence,
    live_slot_indices,
    live_values,
    mirror_part,
    mirror_samples,
    normalization_ranges,
    normalize_joints,
    row_keys,
    sample_groups,
    split_by_touched_part,
    touched_part_combinations,
    touched_part_labels,
    train_test_split_indices,
    train_val_test_split,
    unique_fraction,
)
from devrobot.icub import ARM_MOTORS, FOREARM_ALWAYS_ZERO_1BASED, SKIN_PARTS

J = {name: i for i, name in enumerate(ARM_MOTORS)}


def _ports(n: int = 1) -> dict[str, np.ndarray]:
    return {p: np.zeros((n, 192 if p.endswith("hand") else 384)) for p in SKIN_PARTS}


# --- always-zero slots --------------------------------------------------------------------------
def test_live_values_keep_12_slots_per_real_chip():
    hand = np.arange(192, dtype=float)[None, :]
    forearm = np.arange(384, dtype=float)[None, :]
    assert live_values(hand, "left_hand").shape == (1, 108)
    assert live_values(forearm, "right_forearm").shape == (1, 276)
    assert live_values(hand, "hand", taxels_only=True).shape == (1, 90)
    assert live_values(forearm, "forearm", taxels_only=True).shape == (1, 230)
    # Hand: exactly slots 0-59 (fingertips) and 96-143 (palm).
    expected_hand = np.r_[0:60, 96:144]
    np.testing.assert_array_equal(live_values(hand, "left_hand")[0], expected_hand)
    # Forearm: everything but the thesis' 1-based always-zero ranges.
    dead = np.zeros(384, dtype=bool)
    for first, last in FOREARM_ALWAYS_ZERO_1BASED:
        dead[first - 1 : last] = True
    np.testing.assert_array_equal(live_values(forearm, "left_forearm")[0], np.flatnonzero(~dead))
    # taxels_only also drops the thermal pads at chip offsets 6 and 10.
    taxel_slots = live_slot_indices("hand", taxels_only=True)
    assert not np.isin(taxel_slots % 12, (6, 10)).any()
    assert 6 not in taxel_slots and 10 not in taxel_slots and 3 in taxel_slots


def test_live_values_drop_marked_dead_slots():
    ports = _ports(2)
    hand = ports["right_hand"]
    hand[:, 60:96] = 99.0  # slots that are always 0 on a real port
    hand[:, 144:] = 99.0
    hand[:, 0:60] = 1.0
    hand[:, 96:144] = 2.0
    live = live_values(hand, "right_hand")
    assert not (live == 99.0).any()
    assert (live[:, :60] == 1.0).all() and (live[:, 60:] == 2.0).all()


def test_wrong_port_shape_is_an_error():
    with pytest.raises(ValueError, match="left_hand: expected \\(n, 192\\)"):
        live_values(np.zeros((3, 384)), "left_hand")
    with pytest.raises(ValueError, match="unknown skin part"):
        chip_values(np.zeros((3, 192)), "left_foot")


# --- chip compression ---------------------------------------------------------------------------
def test_chip_values_from_specific_port_slots():
    hand = np.zeros((1, 192))
    hand[0, 12 * 1 + 3] = 200.0  # middle fingertip (chip 1), centre taxel
    hand[0, 12 * 1 + 0] = 50.0  # middle fingertip, taxel 0
    hand[0, 6] = 255.0  # index fingertip thermal pad: never a taxel
    hand[0, 96 + 11] = 30.0  # palm triangle 0 (port chip slot 8 -> chip 5), taxel 11
    hand[0, 143] = 40.0  # palm triangle 3 (chip 8), taxel 11
    hand[0, 70] = 255.0  # an always-zero slot between fingertips and palm
    np.testing.assert_array_equal(chip_values(hand, "left_hand"), [[0, 200, 0, 0, 0, 30, 0, 0, 40]])
    np.testing.assert_allclose(
        chip_values(hand, "left_hand", reduce="mean"), [[0, 25, 0, 0, 0, 3, 0, 0, 4]]
    )
    np.testing.assert_array_equal(
        chip_values(hand, "left_hand", reduce="centre"), [[0, 200, 0, 0, 0, 0, 0, 0, 0]]
    )

    forearm = np.zeros((1, 384))
    forearm[0, 0] = 10.0  # chip 0 (port slots 0-11)
    forearm[0, 204 + 3] = 100.0  # 1-based 205-216: the live chip between two dead ranges -> 16
    forearm[0, 200] = 255.0  # inside the always-zero range 193-204
    forearm[0, 372 - 1] = 77.0  # 1-based 372 is in the dead range 361-384
    chips = chip_values(forearm, "right_forearm")
    assert chips.shape == (1, 23)
    expected = np.zeros(23)
    expected[0], expected[16] = 10.0, 100.0
    np.testing.assert_array_equal(chips[0], expected)
    # 1-based 337-348 (0-based 336-347, port chip slot 28) is the forearm's 22nd chip (21).
    forearm[0, 336 + 5] = 5.0
    assert chip_values(forearm, "forearm")[0, 21] == 5.0
    with pytest.raises(ValueError, match="reduce must be one of"):
        chip_values(forearm, "forearm", reduce="median")


def test_icubsim_style_chip_keeps_all_information():
    # iCub_SIM: a touched chip reads 255 on all of its taxels, so max/mean/centre agree.
    hand = np.zeros((1, 192))
    for offset in (0, 1, 2, 3, 4, 5, 7, 8, 9, 11):
        hand[0, 12 * 9 + offset] = 255.0  # palm triangle 1 -> chip 6
    for reduce in ("max", "mean", "centre"):
        assert chip_values(hand, "right_hand", reduce=reduce)[0, 6] == 255.0


def test_binarize():
    values = np.array([[0.0, 0.5, 1.0, 255.0]])
    np.testing.assert_array_equal(binarize(values), [[0, 1, 1, 1]])
    np.testing.assert_array_equal(binarize(values, threshold=1.0), [[0, 0, 0, 1]])
    assert binarize(values).dtype == np.uint8
    with pytest.raises(ValueError, match="NaN"):
        binarize(np.array([np.nan]))


# --- normalization ------------------------------------------------------------------------------
def test_normalize_thesis_table_exact_values():
    joints = np.zeros((1, 32))
    joints[0, J["shoulder_pitch"]] = -40.0  # Table 3.1 [-90, 10] -> 0.5
    joints[0, J["elbow"]] = 60.0  # [15, 105] -> 0.5
    joints[0, J["shoulder_roll"]] = 160.0  # [0, 160] -> 1
    joints[0, J["pinky"]] = 67.5  # [0, 270] -> 0.25
    joints[0, J["thumb_oppose"]] = 30.0  # [10, 90] -> 0.25
    joints[0, 16 + J["wrist_yaw"]] = 10.0  # right arm, [-20, 40] -> 0.5
    values, clipped = normalize_joints(joints, "thesis")
    assert values[0, J["shoulder_pitch"]] == pytest.approx(0.5)
    assert values[0, J["elbow"]] == pytest.approx(0.5)
    assert values[0, J["shoulder_roll"]] == pytest.approx(1.0)
    assert values[0, J["pinky"]] == pytest.approx(0.25)
    assert values[0, J["thumb_oppose"]] == pytest.approx(0.25)
    assert values[0, 16 + J["wrist_yaw"]] == pytest.approx(0.5)
    # thumb_oppose is 0 deg on the right arm: below the table's 10 -> clipped to 0, counted.
    assert values[0, 16 + J["thumb_oppose"]] == 0.0
    assert clipped[16 + J["thumb_oppose"]] == 1 and clipped[J["thumb_oppose"]] == 0
    assert clipped.shape == (32,) and clipped.dtype == np.int64


def test_normalize_icubsim_table_exact_values():
    joints = np.zeros((2, 16))
    joints[:, J["shoulder_roll"]] = (80.4, 160.8)  # [0, 160.8]
    joints[:, J["elbow"]] = (15.5, 60.75)  # [15.5, 106]
    joints[:, J["shoulder_pitch"]] = (-95.0, -42.5)  # [-95, 10]
    joints[:, J["thumb_oppose"]] = 10.0
    values, clipped = normalize_joints(joints, "icubsim")
    np.testing.assert_allclose(values[:, J["shoulder_roll"]], (0.5, 1.0))
    np.testing.assert_allclose(values[:, J["elbow"]], (0.0, 0.5))
    np.testing.assert_allclose(values[:, J["shoulder_pitch"]], (0.0, 0.5))
    assert clipped.sum() == 0
    # The same angles with the thesis table: 160.8 > 160 and -95 < -90 are clipped.
    values, clipped = normalize_joints(joints, "thesis")
    assert clipped[J["shoulder_roll"]] == 1 and clipped[J["shoulder_pitch"]] == 1
    assert clipped[J["elbow"]] == 0  # 15.5 is inside [15, 105]
    assert values[1, J["shoulder_roll"]] == 1.0 and values[0, J["shoulder_pitch"]] == 0.0


def test_clipped_counts_and_tolerance():
    joints = np.full((5, 16), 5.0)
    joints[:, J["elbow"]] = (10.0, 200.0, 15.0 - 1e-9, 50.0, -3.0)  # [15, 105]
    values, clipped = normalize_joints(joints, "thesis")
    assert clipped[J["elbow"]] == 3  # 10, 200, -3; float noise at the limit is not counted
    assert values.min() >= 0.0 and values.max() <= 1.0
    with pytest.raises(ValueError, match="non-finite angles in joint columns \\[3\\]"):
        normalize_joints(np.where(np.arange(16) == 3, np.nan, 0.0)[None, :])


def test_denormalize_inverts_normalize_and_custom_ranges():
    rng = np.random.default_rng(3)
    table = normalization_ranges("thesis")
    joints = rng.uniform(table[:, 0], table[:, 1], size=(50, 2, 16)).reshape(50, 32)
    values, clipped = normalize_joints(joints, "thesis")
    assert clipped.sum() == 0
    np.testing.assert_allclose(denormalize_joints(values, "thesis"), joints)
    custom = np.tile([[-10.0, 10.0]], (16, 1))
    values, _ = normalize_joints(np.zeros((1, 16)), custom)
    np.testing.assert_allclose(values, 0.5)
    with pytest.raises(ValueError, match="min < max"):
        normalization_ranges(np.tile([[1.0, 1.0]], (16, 1)))
    with pytest.raises(ValueError, match="unknown normalization ranges"):
        normalize_joints(np.zeros((1, 16)), "global")
    with pytest.raises(ValueError, match="\\(n, 16\\) or \\(n, 32\\)"):
        normalize_joints(np.zeros((1, 15)))


# --- mirror -------------------------------------------------------------------------------------
def test_mirror_swaps_arms_and_parts_and_is_an_involution():
    rng = np.random.default_rng(0)
    joints = rng.normal(size=(6, 32))
    chips = {p: rng.integers(0, 2, size=(6, 9 if p.endswith("hand") else 23)) for p in SKIN_PARTS}
    m_joints, m_chips = mirror_samples(joints, chips)
    np.testing.assert_array_equal(m_joints[:, :16], joints[:, 16:])
    np.testing.assert_array_equal(m_joints[:, 16:], joints[:, :16])
    for part in SKIN_PARTS:
        np.testing.assert_array_equal(m_chips[part], chips[mirror_part(part)])
    back_joints, back_chips = mirror_samples(m_joints, m_chips)
    np.testing.assert_array_equal(back_joints, joints)
    for part in SKIN_PARTS:
        np.testing.assert_array_equal(back_chips[part], chips[part])
    m_chips["left_hand"][0, 0] = 7  # copies, not views
    assert chips["right_hand"][0, 0] != 7
    assert mirror_part("left_forearm") == "right_forearm"
    with pytest.raises(ValueError, match="missing skin parts"):
        mirror_samples(joints, {"left_hand": chips["left_hand"]})


# --- duplicates ---------------------------------------------------------------------------------
def test_duplicates_and_unique_fraction():
    keys = np.array([[1, 0], [2, 0], [1, 0], [3, 1], [2, 0], [1, 0]])
    unique_mask, n_unique = duplicates(keys)
    np.testing.assert_array_equal(unique_mask, [True, True, False, True, False, False])
    assert n_unique == 3
    np.testing.assert_array_equal(first_occurrence(keys), [0, 1, 0, 3, 1, 0])
    assert unique_fraction(keys) == pytest.approx(0.5)
    assert unique_fraction(np.zeros((0, 2))) is None


def test_row_keys_round_joints_and_include_touch():
    joints = np.array([[0.1231], [0.1234], [0.1236], [0.1231]])
    chips = np.array([[0], [0], [0], [1]], dtype=np.uint8)
    keys = row_keys(joints, chips, decimals=3)
    assert keys.dtype == np.int64
    # 0.1231 and 0.1234 round to the same pose; 0.1236 does not; row 3 differs by touch.
    np.testing.assert_array_equal(duplicates(keys)[0], [True, False, True, True])


# --- body parts ---------------------------------------------------------------------------------
def test_touched_parts_and_split_by_part():
    chips = {p: np.zeros((4, 9 if p.endswith("hand") else 23), np.uint8) for p in SKIN_PARTS}
    chips["left_hand"][0, 2] = 1
    chips["right_forearm"][0, 20] = 1
    chips["right_hand"][1, 5] = 1
    chips["left_hand"][3, 0] = 1
    labels = touched_part_labels(chips)
    np.testing.assert_array_equal(
        labels,
        [[True, False, False, True], [False, False, True, False], [False] * 4,
         [True, False, False, False]],
    )  # fmt: skip
    by_part = split_by_touched_part(labels)
    np.testing.assert_array_equal(by_part["left_hand"], [0, 3])
    np.testing.assert_array_equal(by_part["right_forearm"], [0])
    assert by_part["left_forearm"].size == 0
    assert touched_part_combinations(labels) == {
        "left_hand": 1,
        "left_hand|right_forearm": 1,
        "right_hand": 1,
    }


# --- split --------------------------------------------------------------------------------------
def test_split_is_seeded_and_reproducible():
    train_a, test_a = train_test_split_indices(100, 0.2, np.random.default_rng(5))
    train_b, test_b = train_test_split_indices(100, 0.2, np.random.default_rng(5))
    _, test_c = train_test_split_indices(100, 0.2, np.random.default_rng(6))
    np.testing.assert_array_equal(test_a, test_b)
    np.testing.assert_array_equal(train_a, train_b)
    assert not np.array_equal(test_a, test_c)
    assert len(test_a) == 20 and len(train_a) == 80
    assert np.union1d(train_a, test_a).tolist() == list(range(100))
    with pytest.raises(TypeError, match="Generator"):
        train_test_split_indices(10, 0.2, 5)  # type: ignore[arg-type]


def test_split_is_stratified():
    touch = np.r_[np.ones(30, np.int64), np.zeros(170, np.int64)]
    for seed in range(10):
        _, test = train_test_split_indices(200, 0.2, np.random.default_rng(seed), stratify=touch)
        assert touch[test].sum() == 6 and (touch[test] == 0).sum() == 34


def test_groups_stay_together():
    # Row i and its mirror i + 50; rows 40-49 are copies of rows 0-9.
    groups = sample_groups(
        100, [(np.arange(50), np.arange(50, 100)), (np.arange(40, 50), np.arange(10))]
    )
    assert len(np.unique(groups)) == 40
    assert groups[49] == groups[9] == groups[59] == groups[99] == 9
    for seed in range(5):
        _, test = train_test_split_indices(100, 0.25, np.random.default_rng(seed), groups=groups)
        is_test = np.isin(np.arange(100), test)
        for g in np.unique(groups):
            assert len(set(is_test[groups == g])) == 1
        assert len(np.unique(groups[test])) == 10


def test_train_val_test_split_is_grouped_stratified_and_seeded():
    groups = np.repeat(np.arange(100), 3)  # 100 moves of 3 rows
    touch = np.repeat(np.arange(100) < 40, 3).astype(np.int64)  # 40 touch moves
    split = train_val_test_split(300, 0.2, 0.25, np.random.default_rng(2), stratify=touch,
                                 groups=groups)  # fmt: skip
    assert set(split) == {"train", "val", "test"}
    for name, touch_moves, other_moves in (("test", 8, 12), ("val", 8, 12), ("train", 24, 36)):
        moves = np.unique(groups[split == name])
        assert (moves < 40).sum() == touch_moves and (moves >= 40).sum() == other_moves, name
    for g in range(100):
        assert len(set(split[groups == g])) == 1
    again = train_val_test_split(300, 0.2, 0.25, np.random.default_rng(2), stratify=touch,
                                 groups=groups)  # fmt: skip
    np.testing.assert_array_equal(split, again)
    no_val = train_val_test_split(300, 0.2, 0.0, np.random.default_rng(2), groups=groups)
    assert "val" not in set(no_val) and (no_val == "test").sum() == 60
    with pytest.raises(ValueError, match="val_fraction"):
        train_val_test_split(10, 0.2, 1.0, np.random.default_rng(0))


def test_sample_groups_follow_chains():
    groups = sample_groups(6, [(np.array([5, 4, 3]), np.array([4, 3, 2]))])
    np.testing.assert_array_equal(groups, [0, 1, 2, 2, 2, 2])


# --- config -------------------------------------------------------------------------------------
def test_preprocess_config_validates_with_clear_messages():
    config = PreprocessConfig()
    assert config.test_fraction == 0.2 and config.mirror and config.normalization == "thesis"
    np.testing.assert_array_equal(config.normalization_ranges(), normalization_ranges("thesis"))
    with pytest.raises(ConfigError, match="normalization must be one of"):
        PreprocessConfig(normalization="global")
    with pytest.raises(ConfigError, match="test_fraction must be in \\[0, 1\\)"):
        PreprocessConfig(test_fraction=1.0)
    with pytest.raises(ConfigError, match="chip_reduce"):
        PreprocessConfig(chip_reduce="sum")
    with pytest.raises(ConfigError, match="needs 16 \\(min, max\\) pairs"):
        PreprocessConfig(normalization="custom")
    with pytest.raises(ConfigError, match="only used with normalization 'custom'"):
        PreprocessConfig(ranges=((0.0, 1.0),) * 16)
    with pytest.raises(ConfigError, match="seed"):
        PreprocessConfig(seed=-1)
    assert config.rows == "settled" and config.val_fraction == 0.2
    with pytest.raises(ConfigError, match="rows must be one of \\('settled', 'all'\\)"):
        PreprocessConfig(rows="every")
    with pytest.raises(ConfigError, match="val_fraction must be in \\[0, 1\\)"):
        PreprocessConfig(val_fraction=-0.1)
    with pytest.raises(ConfigError, match="settle_velocity must be > 0"):
        PreprocessConfig(settle_velocity=0.0)
    with pytest.raises(ConfigError, match="near_copy_radius"):
        PreprocessConfig(near_copy_radius=-1.0)
    custom = PreprocessConfig.from_dict(
        {"normalization": "custom", "ranges": [[0, 10]] * 16, "mirror": False}
    )
    assert custom.ranges[0] == (0.0, 10.0) and not custom.mirror
    with pytest.raises(ConfigError, match="preprocess: unknown key"):
        PreprocessConfig.from_dict({"mirorr": True})
    with pytest.raises(ConfigError, match="preprocess, key mirror: expected true or false"):
        PreprocessConfig.from_dict({"mirror": "yes"})
