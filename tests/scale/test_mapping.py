"""map_calls: the pipeline stages' parallel jobs through devrobot.scale, results in order and
equal to the inline ones; failures raise naming the call; only module-level functions run."""

from __future__ import annotations

import math

import pytest

from devrobot.scale import InlineExecutor, TaskFailed
from devrobot.scale.mapping import function_name, map_calls


def test_two_local_workers_give_the_inline_results_in_order():
    items = [0.1 * k for k in range(5)]
    inline = map_calls(math.sin, items)
    assert map_calls(math.sin, items, workers=2) == inline == [math.sin(x) for x in items]


def test_star_unpacks_argument_tuples_and_an_explicit_executor_is_used():
    pairs = [(2.0, 3.0), (5.0, 0.5)]
    assert map_calls(math.pow, pairs, star=True, executor=InlineExecutor()) == [8.0, 5.0**0.5]


def test_a_failed_call_raises_its_error_inline_and_task_failed_from_workers():
    with pytest.raises(ValueError, match="math domain"):
        map_calls(math.sqrt, [4.0, -1.0], executor=InlineExecutor())
    with pytest.raises(TaskFailed, match="math domain"):
        map_calls(math.sqrt, [4.0, -1.0], workers=2)


def test_only_module_level_functions_can_run_as_tasks():
    with pytest.raises(ValueError, match="module-level"):
        map_calls(lambda x: x, [1, 2], workers=2)
    assert function_name(math.sin) == "math:sin"
