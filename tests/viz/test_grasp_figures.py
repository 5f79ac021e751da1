"""The grasp-learning figures (`devrobot.viz.grasp_plots`) on synthetic trials, and one physics
replay of a real trial rendered (`devrobot.viz.grasp_renders`).

The figures are checked by what they draw (line data, bar heights, panel order, colour
scale), not only by being written.
"""

from __future__ import annotations

import numpy as np
import pytest

from devrobot.config import GraspSchedule
from devrobot.viz import save_figure
from devrobot.viz.grasp_plots import (
    firing_counts,
    plot_evolution_curve,
    plot_firing_per_cycle,
    plot_initial_weights,
    plot_object_bars,
    plot_robustness,
    plot_weight_snapshots,
    schedule_phase,
)
from devrobot.viz.grasp_renders import hold_frames

SCHEDULE = GraspSchedule(cycles=40, place_cycle=3, tilt_cycle=15, tilt_cycles=3, hold_cycles=5,
                         remove_cycle=30, snapshot_cycles=(0, 20, 39))  # fmt: skip


def records(n_cycles: int, random: int, self_: int, n_motor: int = 16) -> list[dict]:
    return [{"cycle": k, "fired_random": random + k % 2, "fired_self": self_, "n_motor": n_motor}
            for k in range(n_cycles)]  # fmt: skip


def test_firing_counts_places_cycles_and_pads_short_trials():
    trials = [{"records": records(40, 5, 1)}, {"records": records(30, 9, 3)}, {"records": []}]
    fired_random, fired_self, n_motor = firing_counts(trials)
    assert n_motor == 16 and fired_random.shape == (2, 40)
    assert fired_random[0, :4].tolist() == [5, 6, 5, 6]
    assert np.isnan(fired_random[1, 30:]).all() and fired_self[1, 29] == 3
    with pytest.raises(ValueError, match="different motor fields"):
        firing_counts([{"records": records(5, 1, 0)}, {"records": records(5, 1, 0, n_motor=9)}])
    with pytest.raises(ValueError, match="keep_records"):
        firing_counts([{"records": []}])


def test_firing_figure_draws_means_and_schedule(tmp_path):
    fired_random, fired_self, n = firing_counts(
        [{"records": records(40, 5, 1)}, {"records": records(40, 9, 3)}]
    )
    fig = plot_firing_per_cycle([("a", fired_random, fired_self, n),
                                 ("b", fired_random, fired_self, n)], SCHEDULE)  # fmt: skip
    axes = fig.axes
    assert len(axes) == 2
    lines = [line for line in axes[0].lines if len(line.get_xdata()) == 40]
    solid, dashed = lines
    assert solid.get_linestyle() == "-" and dashed.get_linestyle() == "--"
    np.testing.assert_allclose(solid.get_ydata(), np.mean(fired_random, axis=0))
    np.testing.assert_allclose(dashed.get_ydata(), 2.0)
    marks = {float(line.get_xdata()[0]) for line in axes[0].lines if len(line.get_xdata()) == 2}
    assert marks == {SCHEDULE.place_cycle, SCHEDULE.remove_cycle}
    span = axes[0].patches[0]  # the tilted holding test
    assert (span.get_x(), span.get_x() + span.get_width()) == (
        SCHEDULE.tilt_cycle,
        SCHEDULE.tilt_end,
    )
    assert save_figure(fig, tmp_path / "f.png").stat().st_size > 10_000


def test_weight_snapshots_in_cycle_order_on_one_scale():
    rng = np.random.default_rng(0)
    snapshots = {120: rng.uniform(-1, 1, (8, 6)), 0: np.zeros((8, 6)), 40: np.ones((8, 6))}
    fig = plot_weight_snapshots(snapshots, captions={0: "start"})
    panels = [ax for ax in fig.axes if ax.images]
    assert [ax.get_title().split("\n")[0] for ax in panels] == ["cycle 0", "cycle 40", "cycle 120"]
    assert panels[0].get_title() == "cycle 0\nstart"
    for ax in panels:
        assert ax.images[0].get_clim() == (-1.0, 1.0)
    np.testing.assert_array_equal(panels[2].images[0].get_array(), snapshots[120])
    initial = plot_initial_weights(np.where(rng.random((8, 6)) < 0.5, 1e-4, 0.0))
    assert "pairs connected" in initial.axes[0].get_title()


def test_object_bars_heights_and_missing_stages():
    per_object = {
        "before": {"a": {"success": 0.0, "hold_force": 0.2, "trials": 2},
                   "b": {"success": 0.5, "hold_force": 0.4, "trials": 2}},
        "after": {"a": {"success": 1.0, "hold_force": 1.5, "trials": 2}},
        "evolved_heldout": {"c": {"success": 0.25, "hold_force": 0.7, "trials": 4}},
    }  # fmt: skip
    stages = [("before", "before"), ("after", "after"), ("evolved", "evolved"),
              ("evolved_heldout", "held out")]  # fmt: skip
    fig = plot_object_bars(per_object, stages, target=0.9, force_reference=2.0, order=["b"])
    success_ax, force_ax = fig.axes[:2]
    heights = [round(p.get_height(), 6) for p in success_ax.patches]
    assert heights == [0.5, 0.0, 1.0, 0.25]  # b, a before; a after; c held out
    assert [round(p.get_height(), 6) for p in force_ax.patches] == [0.4, 0.2, 1.5, 0.7]
    assert [t.get_text() for t in force_ax.get_xticklabels()] == ["b", "a", "c"]
    assert any(line.get_ydata()[0] == 0.9 for line in success_ax.lines)


def test_evolution_and_robustness_figures():
    fig = plot_evolution_curve([0.1, 0.05, 0.3], [0.05, 0.02, 0.1], population=4)
    so_far = [line for line in fig.axes[0].lines if line.get_label() == "best so far"][0]
    assert so_far.get_ydata().tolist() == [0.1, 0.1, 0.3]
    with pytest.raises(ValueError):
        plot_evolution_curve([0.1], [0.1, 0.2])
    nan = float("nan")
    fig = plot_robustness([
        {"label": "intact", "success": {"mean": 0.5, "std": 0.5, "values": [0.0, 1.0]},
         "cycles": {"mean": 12.0, "std": 0.0, "values": [12.0, nan]}},
        {"label": "weak", "success": {"mean": 0.0, "std": 0.0, "values": [0.0, 0.0]},
         "cycles": {"mean": nan, "std": 0.0, "values": [nan, nan]}},
    ], max_cycles=40)  # fmt: skip
    success_ax, cycles_ax = fig.axes
    assert [round(p.get_height(), 6) for p in success_ax.patches] == [0.5, 0.0]
    texts = [t.get_text() for t in cycles_ax.texts]
    assert "never" in texts and "12\n1/2 seeds" in texts


def test_hold_frames_follow_the_schedule():
    frames = hold_frames(SCHEDULE)
    assert list(frames.values()) == sorted(frames.values())
    assert frames["end of the holding test"] == SCHEDULE.hold_end - 1
    assert frames["explored, before the test"] == SCHEDULE.tilt_cycle - 1
    assert schedule_phase(SCHEDULE, frames["end of the holding test"]) == "holding test"
    no_test = GraspSchedule(cycles=40, place_cycle=3, tilt_cycle=0, remove_cycle=30)
    assert max(hold_frames(no_test).values()) == 29


@pytest.mark.physics
def test_replay_reproduces_a_trial_and_renders_it():
    pytest.importorskip("pybullet")
    from devrobot.pipeline.grasp import Trial, run_trial
    from devrobot.pipeline.grasp_report import replay_frames

    schedule = GraspSchedule(cycles=24, place_cycle=2, tilt_cycle=10, tilt_cycles=2,
                             hold_cycles=4, remove_cycle=24, snapshot_cycles=())  # fmt: skip
    trial = Trial("sphere-60", 3, schedule=schedule, keep_records=True)
    stored = run_trial(trial)["records"]
    frames = hold_frames(schedule)
    replay = replay_frames(trial, frames, stored, size=96)
    assert replay.diverged is None
    assert replay.records == stored[: max(frames.values()) + 1]
    images = [image for _, image in replay.images.values()]
    assert all(image.shape == (96, 96, 3) and image.dtype == np.uint8 for image in images)
    assert all(image.std() > 5 for image in images)
    assert np.abs(images[0].astype(int) - images[1].astype(int)).sum() > 0  # object placed
    tampered = [dict(r) for r in stored]
    tampered[5]["fingers"] += 1
    assert replay_frames(trial, {"x": 6}, tampered, size=32).diverged == 5
