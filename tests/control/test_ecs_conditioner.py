"""The 4-phase loop and the task conditioners of seed 003 on hand-made class sequences."""

import numpy as np
import pytest

from devrobot.control.ecs_conditioner import (
    PHASES,
    BallHitConditioner,
    ControlLoop,
    HandoverConditioner,
    class_name,
)
from devrobot.data.ecs_features import ECS_CLASSES


def feed(conditioner, sequence):
    return [conditioner.update(c) for c in sequence]


def test_handover_releases_after_ten_cycles_of_pull_after_none():
    h = HandoverConditioner()
    out = feed(h, ["none"] * 5 + ["pull"] * 9)
    assert not any(out) and not h.released
    assert h.update("pull") is True  # the 10th consecutive pull
    assert h.released and h.release_cycle == 14
    assert h.update("pull") is False  # decided once
    assert h.released


def test_handover_push_triggers_too_and_indices_work():
    h = HandoverConditioner()
    feed(h, [ECS_CLASSES.index("none")] + [ECS_CLASSES.index("push")] * 10)
    assert h.released and h.release_cycle == 10


@pytest.mark.parametrize("flicker", [1, 5, 9])
def test_flicker_shorter_than_ten_cycles_does_not_release(flicker):
    h = HandoverConditioner()
    sequence = ["none"] * 3
    for _ in range(20):  # bursts of pull broken by none, forward or a push
        sequence += ["pull"] * flicker + ["none", "forward", "push"][_ % 3 : _ % 3 + 1]
    feed(h, sequence)
    assert not h.released


def test_pull_and_push_alternating_never_release():
    h = HandoverConditioner()
    feed(h, ["none"] + ["pull", "push"] * 20)
    assert not h.released


def test_pull_without_a_none_first_does_not_release():
    h = HandoverConditioner()
    feed(h, ["forward"] * 3 + ["pull"] * 30)
    assert not h.released
    feed(h, ["none"] + ["pull"] * 10)  # armed now
    assert h.released


def test_transitional_classes_only_restart_the_count():
    h = HandoverConditioner()
    feed(h, ["none"] * 4 + ["left", "pull", "pull", "backward"] + ["pull"] * 9)
    assert not h.released
    h.update("pull")
    assert h.released


def test_ball_hit_first_ecs_after_none_names_the_side():
    b = BallHitConditioner(refractory_cycles=150)
    seq = ["none"] * 10 + ["twist_cw"] * 3 + ["none"] * 200 + ["twist_ccw", "left"] + ["none"] * 5
    out = feed(b, seq)
    hits = [h for h in out if h is not None]
    assert [h.side for h in hits] == ["left", "right"]
    assert hits[0].cycle == 10 and hits[1].cycle == 213
    assert b.hits == hits


def test_hit_during_refractory_is_not_counted_twice():
    b = BallHitConditioner(refractory_cycles=150)
    # the racket shakes: none / twist flicker for 140 cycles after the hit
    shake = ["twist_ccw", "none", "twist_cw", "none"] * 35
    feed(b, ["none"] * 5 + ["twist_cw"] + shake)
    assert len(b.hits) == 1 and b.refractory
    # after the refractory second, a new switch from none counts
    feed(b, ["none"] * 20 + ["twist_ccw"])
    assert [h.side for h in b.hits] == ["left", "right"]


def test_after_refractory_a_new_hit_needs_none_first():
    b = BallHitConditioner(refractory_cycles=10)
    feed(b, ["none", "twist_cw"] + ["twist_cw"] * 30)  # still twisting after 1 s: no new hit
    assert len(b.hits) == 1
    feed(b, ["none", "twist_ccw"])
    assert [h.side for h in b.hits] == ["left", "right"]


def test_non_twist_first_class_is_an_other_hit():
    b = BallHitConditioner()
    feed(b, ["none", "forward", "twist_cw"])
    assert [(h.ecs, h.side) for h in b.hits] == [("forward", "other")]


def test_control_loop_phases_and_baseline_window():
    h = HandoverConditioner()
    loop = ControlLoop(h, settle_cycles=4, baseline_cycles=6)
    phases, baselining = [], []
    for cycle in range(30):
        baselining.append(loop.baselining)
        grasp_done = cycle == 2
        ecs = None
        if loop.phase == "identify":
            ecs = "none" if cycle < 15 else "pull"
        phases.append(loop.step(grasp_done=grasp_done, ecs=ecs))
        if loop.decision:
            break
    assert phases[:3] == ["grasp"] * 3
    assert phases[3:13] == ["pre_ecs"] * 10
    assert baselining[3:7] == [False] * 4 and baselining[7:13] == [True] * 6
    assert phases[13] == "identify" and loop.phase_start == {
        "grasp": 0, "pre_ecs": 3, "identify": 13,
    }  # fmt: skip
    assert h.released and cycle == 24  # pull from cycle 15, the 10th at 24
    phase_trace, class_trace = loop.trace
    assert phase_trace.tolist() == [PHASES.index(p) for p in phases]
    assert (class_trace[:13] == -1).all() and class_trace[13] == ECS_CLASSES.index("none")


def test_control_loop_identify_needs_a_class():
    loop = ControlLoop(BallHitConditioner(), settle_cycles=0, baseline_cycles=3)
    loop.step(grasp_done=True)
    for _ in range(3):
        loop.step()
    with pytest.raises(ValueError, match="needs the CNN's class"):
        loop.step()


def test_class_name_rejects_unknown():
    assert class_name(np.int64(5)) == "pull"
    with pytest.raises(ValueError, match="unknown ECS class"):
        class_name("wiggle")
    with pytest.raises(ValueError, match="outside"):
        class_name(9)
