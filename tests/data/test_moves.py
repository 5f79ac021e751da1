"""Move labels of synchronized rows: the sidecar's time mapping, detection from the joints,
the one-row-per-move selection, straddling moves, near-copy links and the leakage figure."""

from __future__ import annotations

import numpy as np
import pytest

from devrobot.data.moves import (
    MoveLabels,
    detect_moves,
    joint_speed,
    move_keys,
    moves_from_groundtruth,
    moves_straddling,
    near_copy_links,
    select_settled,
    split_leakage,
)

EPOCH = 1_700_000_000.0
CONTROL_DT = 1.0 / 80.0
PHYSICS_DT = 1.0 / 240.0


def _sidecar(n_steps: int) -> dict:
    """Control steps at k/80 s; move k // 10; settled on the last 4 steps of each move."""
    k = np.arange(1, n_steps + 1)
    return {
        "time": k * CONTROL_DT,
        "move": (k - 1) // 10,
        "settled": (k - 1) % 10 >= 6,
    }


def test_groundtruth_labels_are_those_of_the_step_a_row_was_sensed_in():
    gt = _sidecar(40)
    # Physics steps 1..120: step s is sensed during control step ceil(s / 3) (1-based).
    physics = np.arange(1, 121)
    sim_time = physics * PHYSICS_DT
    labels = moves_from_groundtruth(EPOCH + sim_time, gt, epoch_offset=EPOCH)
    step = (physics + 2) // 3 - 1  # 0-based index of the control step
    np.testing.assert_array_equal(labels.move, gt["move"][step])
    np.testing.assert_array_equal(labels.settled, gt["settled"][step])
    assert labels.source == "groundtruth" and (labels.session == 0).all()
    # A stamp rounded to the ms (thesis method) or kept to the us stays in its step.
    t = np.array([gt["time"][9] + 4e-4 - 1e-7, gt["time"][9] - 1e-6, gt["time"][9] + 1e-6])
    assert (moves_from_groundtruth(EPOCH + t, gt, epoch_offset=EPOCH).move == 0).all()
    # Rows outside the sidecar take its first / last step.
    edge = moves_from_groundtruth(EPOCH + np.array([-5.0, 99.0]), gt, epoch_offset=EPOCH)
    np.testing.assert_array_equal(edge.move, [0, 3])
    with pytest.raises(ValueError, match="no 'move' array"):
        moves_from_groundtruth(sim_time, {"time": gt["time"], "settled": gt["settled"]},
                               epoch_offset=0.0)  # fmt: skip


def _steps(holds: list[tuple[float, float]], rate: float = 60.0, ramp: float = 0.3):
    """A 3-joint trajectory at `rate` Hz: ramp to each (pose, hold seconds) in `ramp` s at
    constant speed, then hold still. Returns time, joints and the (start, end) hold times."""
    t, q, pose, now, spans = [], [], 0.0, 0.0, []
    dt = 1.0 / rate
    for target, hold in holds:
        for s in np.arange(dt, ramp + 1e-9, dt):
            t.append(now + s)
            q.append(pose + (target - pose) * s / ramp)
        now, pose = now + ramp, target
        spans.append((now, now + hold))
        for s in np.arange(dt, hold + 1e-9, dt):
            t.append(now + s)
            q.append(pose)
        now += hold
    joints = np.repeat(np.asarray(q)[:, None], 3, axis=1)
    joints[:, 2] = 7.0  # a joint that never moves
    return np.asarray(t), joints, spans


def test_detection_settles_after_the_hold_and_starts_a_move_after_each_settled_period():
    t, q, spans = _steps([(10.0, 0.3), (25.0, 0.3), (5.0, 0.3)])
    labels = detect_moves(t, q, settle_velocity=2.0, settle_hold=0.05)
    assert labels.source == "detected"
    for k, (start, end) in enumerate(spans):
        hold = (t > start + 1e-9) & (t <= end + 1e-9)
        inside = hold & (t >= start + 1 / 60 + 0.05 - 1e-9)  # calm from the first still row
        assert labels.settled[inside].all() and not labels.settled[hold & ~inside].any()
        assert (labels.move[hold] == k).all()
    assert not labels.settled[q[:, 0] != np.round(q[:, 0])].any()  # ramps: 33+ deg/s
    np.testing.assert_array_equal(np.unique(labels.move), [0, 1, 2])
    # The move changes right after each settled period, not before.
    first_of_move = np.flatnonzero(np.diff(labels.move)) + 1
    assert labels.settled[first_of_move - 1].all() and not labels.settled[first_of_move].any()


def test_detection_joins_settled_periods_at_one_pose():
    # Pressed against the body: still, a slip of 0.3 deg, still again; then a real move.
    t, q, _ = _steps([(10.0, 0.3), (10.3, 0.3), (30.0, 0.3)], ramp=0.1)
    joined = detect_moves(t, q)
    assert len(np.unique(joined.move)) == 2
    apart = detect_moves(t, q, min_step=0.0)
    assert len(np.unique(apart.move)) == 3
    np.testing.assert_array_equal(joined.settled, apart.settled)
    with pytest.raises(ValueError, match="settle_velocity must be > 0"):
        detect_moves(t, q, settle_velocity=0.0)


def test_joint_speed_edge_cases():
    t = np.array([0.0, 0.1, 0.1, 0.3])
    q = np.array([[0.0], [1.0], [1.0], [0.0]])
    np.testing.assert_allclose(joint_speed(t, q), [10.0, 10.0, 0.0, 5.0])
    assert joint_speed(np.array([0.0, 0.0]), np.array([[0.0], [1.0]]))[1] == np.inf
    assert joint_speed(np.zeros(1), np.zeros((1, 2))).tolist() == [0.0]
    with pytest.raises(ValueError, match="sorted"):
        joint_speed(np.array([1.0, 0.0]), np.zeros((2, 1)))


def test_select_settled_takes_the_middle_settled_row_of_each_move():
    move = np.repeat([0, 1, 2, 3], 6)
    settled = np.zeros(24, dtype=bool)
    settled[3:6] = True  # move 0: rows 3, 4, 5 -> 4
    settled[8:12] = True  # move 1: rows 8-11 -> 9 (even count: the earlier middle)
    settled[[19, 23]] = True  # move 3: rows 19, 23 -> 19; move 2: none -> dropped
    time = np.arange(24) * 0.02
    order = np.random.default_rng(0).permutation(24)  # row order must not matter
    labels = MoveLabels(move[order], settled[order], "given")
    rows, dropped = select_settled(time[order], labels)
    np.testing.assert_array_equal(np.sort(order[rows]), [4, 9, 19])
    assert dropped == 1
    # Sessions keep equal move numbers apart.
    two = MoveLabels(np.zeros(4), np.ones(4, dtype=bool), "given", np.array([0, 0, 1, 1]))
    assert select_settled(np.arange(4.0), two)[0].tolist() == [0, 2]
    np.testing.assert_array_equal(move_keys(two), [0, 0, 2, 2])


def test_move_labels_check_their_arrays():
    with pytest.raises(ValueError, match="equal-length"):
        MoveLabels(np.zeros(3), np.zeros(2, dtype=bool), "given")
    with pytest.raises(ValueError, match="source must be one of"):
        MoveLabels(np.zeros(2), np.zeros(2, dtype=bool), "guessed")
    labels = MoveLabels.one_per_row(4)
    assert labels.move.dtype == np.int64 and labels.settled.all() and len(labels) == 4


def test_moves_straddling_names_the_moves_split_across():
    keys = np.array([0, 0, 1, 1, 2, 2, 5])
    split = np.array(["train", "train", "train", "test", "val", "val", "test"])
    np.testing.assert_array_equal(moves_straddling(keys, split), [1])
    assert moves_straddling(keys[:2], split[:2]).size == 0


def test_near_copy_links_cross_groups_only():
    x = np.array([[0.0, 0.0], [0.003, 0.0], [0.0, 0.004], [0.5, 0.5], [0.5, 0.504]])
    groups = np.array([0, 0, 2, 3, 4])
    a, b = near_copy_links(x, groups, radius=0.005, chunk=2)
    pairs = sorted(zip(a.tolist(), b.tolist()))
    assert pairs == [(0, 2), (1, 2), (3, 4)]  # (0, 1) share a group
    assert near_copy_links(x, groups, radius=0.0)[0].size == 0


def test_split_leakage_sees_near_copies_that_a_move_split_avoids():
    rng = np.random.default_rng(3)
    poses = rng.uniform(size=(60, 32))
    x = np.repeat(poses, 10, axis=0) + rng.normal(scale=1e-4, size=(600, 32))
    time = np.arange(600) * 0.02
    move = np.repeat(np.arange(60), 10)
    split = np.where(move % 5 == 0, "test", np.where(move % 5 == 1, "val", "train"))
    leak = split_leakage(x, time, split, np.random.default_rng(1))
    assert leak["median_nn_distance"] > 0.5 and leak["share_within_0.005"] == 0.0
    assert leak["random_split_median_nn_distance"] < 0.005
    assert leak["random_split_share_within_0.005"] > 0.9
    assert leak["random_split_median_time_gap_s"] < 0.1 < leak["median_time_gap_s"]
    assert leak == split_leakage(x, time, split, np.random.default_rng(1))  # deterministic
    none = split_leakage(x, time, np.full(600, "train"), np.random.default_rng(1))
    assert none["median_nn_distance"] is None and none["random_split_median_nn_distance"] is None
