"""Grasp trials (the evolution's fitness evaluations) through devrobot.scale: two spawned
processes return the numbers of the calling process, in order."""

from __future__ import annotations

import math

import pytest

from devrobot.config import GraspSchedule
from devrobot.pipeline.grasp import Trial, map_trials
from devrobot.scale import LocalExecutor, using

SCHEDULE = GraspSchedule(cycles=12, place_cycle=2, tilt_cycle=4, tilt_cycles=2, hold_cycles=2,
                         remove_cycle=10, snapshot_cycles=(0,))  # fmt: skip


def _same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        (isinstance(a[k], float) and math.isnan(a[k]) and math.isnan(b[k])) or a[k] == b[k]
        for k in a
    )


@pytest.mark.slow  # ~15 s on a loaded 2-core machine: 6 grasp scenes, 2 worker start-ups
def test_trials_on_two_processes_give_the_numbers_of_one():
    trials = [Trial("sphere-60", seed, schedule=SCHEDULE) for seed in (1, 2, 3)]
    inline = map_trials(trials)
    executor = LocalExecutor(2)
    try:
        with using(executor):  # what `grasp evolve --ray` does with a Ray executor
            parallel = map_trials(trials)
    finally:
        executor.close()
    assert [r["seed"] for r in parallel] == [1, 2, 3]
    assert all(_same(a, b) for a, b in zip(inline, parallel))
