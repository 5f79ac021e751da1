"""run_tasks on the inline and local executors: atomic outputs, skip on re-run, retries of dead
workers, failures reported, seeds independent of the worker count, manifest contents."""

from __future__ import annotations

import json

import numpy as np
import pytest

from devrobot.scale import (
    MANIFEST_FILE,
    TASK_FILE,
    InlineExecutor,
    LocalExecutor,
    Task,
    TaskFailed,
    run_tasks,
    spawn_seeds,
)

WORK = "devrobot.scale.probe:work"


def _tasks(n: int, seed: int = 7, **kwargs) -> list[Task]:
    return [Task(f"t-{k:02d}", WORK, dict(kwargs), s) for k, s in enumerate(spawn_seeds(seed, n))]


def test_spawned_seeds_depend_on_the_run_seed_and_index_only():
    assert spawn_seeds(1, 8)[:3] == spawn_seeds(1, 3)
    assert spawn_seeds(1, 3) != spawn_seeds(2, 3)
    assert len(set(spawn_seeds(1, 100))) == 100
    assert all(0 <= s < 2**63 for s in spawn_seeds(5, 10))
    first = np.random.SeedSequence(1).spawn(1)[0].generate_state(1, dtype=np.uint64)[0] >> 1
    assert spawn_seeds(1, 1) == [int(first)]


def test_inline_run_writes_each_task_dir_manifest_and_skips_done_tasks(tmp_path):
    lines: list[str] = []
    result = run_tasks(_tasks(3), InlineExecutor(), tmp_path, progress=lines.append)
    assert result.counts() == {"done": 3} and result.samples() == 3000
    for record in result.records:
        written = json.loads((tmp_path / record["id"] / TASK_FILE).read_text())
        values = np.load(tmp_path / record["id"] / "values.npz")["values"]
        assert written["result"]["sum"] == pytest.approx(values.sum())
        assert written["seed"] == record["seed"] and written["attempts"] == 1
    manifest = json.loads((tmp_path / MANIFEST_FILE).read_text())
    assert [t["status"] for t in manifest["tasks"]] == ["done"] * 3
    assert manifest["counts"] == {"done": 3}
    assert not (tmp_path / ".partial").exists()
    assert "3/3 done" in "\n".join(lines) and "t-02" in lines[-2]  # the table, then the line
    stamp = (tmp_path / "t-00" / "values.npz").stat().st_mtime_ns
    again = run_tasks(_tasks(3), InlineExecutor(), tmp_path)
    assert all(r.get("skipped") for r in again.records)
    assert again.results == result.results
    assert (tmp_path / "t-00" / "values.npz").stat().st_mtime_ns == stamp


def test_another_task_under_a_done_id_is_refused(tmp_path):
    run_tasks(_tasks(1), InlineExecutor(), tmp_path)
    with pytest.raises(ValueError, match="made by another task"):
        run_tasks(_tasks(1, seed=8), InlineExecutor(), tmp_path)


def test_two_local_workers_give_the_results_of_one_inline(tmp_path):
    one = run_tasks(_tasks(4), InlineExecutor(), tmp_path / "one")
    executor = LocalExecutor(2)
    try:
        two = run_tasks(_tasks(4), executor, tmp_path / "two")
    finally:
        executor.close()
    assert two.results == one.results
    for k in range(4):
        a = (tmp_path / "one" / f"t-{k:02d}" / "values.npz").read_bytes()
        assert a == (tmp_path / "two" / f"t-{k:02d}" / "values.npz").read_bytes()
    assert len({r["worker"] for r in two.records}) == 2  # both processes ran tasks


def test_a_dead_worker_is_retried_and_a_raising_task_fails_once(tmp_path):
    tasks = [Task("crash", "devrobot.scale.probe:crash_once", seed=3),
             Task("bug", "devrobot.scale.probe:fail", seed=4), *_tasks(2)]  # fmt: skip
    executor = LocalExecutor(2)
    try:
        result = run_tasks(tasks, executor, tmp_path, retries=1)
    finally:
        executor.close()
    by_id = {r["id"]: r for r in result.records}
    assert by_id["crash"]["status"] == "done" and by_id["crash"]["attempts"] == 2
    assert result.results["crash"] == {"samples": 1, "seed": 3}
    assert by_id["bug"]["status"] == "failed" and by_id["bug"]["attempts"] == 1
    assert "KeyError" in by_id["bug"]["error"]
    assert not (tmp_path / "bug").exists() and (tmp_path / ".partial" / "bug").is_dir()
    assert [by_id[f"t-{k:02d}"]["status"] for k in range(2)] == ["done", "done"]
    with pytest.raises(TaskFailed, match="1 of 4 task.*bug after 1 attempt.*KeyError"):
        result.raise_failures()
    manifest = json.loads((tmp_path / MANIFEST_FILE).read_text())
    assert manifest["counts"] == {"done": 3, "failed": 1}


def test_a_worker_that_keeps_dying_is_reported_after_its_retries(tmp_path):
    # retries=0: the first death is final
    executor = LocalExecutor(1)
    try:
        result = run_tasks([Task("crash", "devrobot.scale.probe:crash_once")], executor,
                           tmp_path, retries=0)  # fmt: skip
    finally:
        executor.close()
    assert result.records[0]["status"] == "failed"
    assert "died (exit code 3)" in result.records[0]["error"]


def test_inline_task_exception_propagates_unchanged(tmp_path):
    with pytest.raises(KeyError, match="probe failure"):
        run_tasks([Task("bug", "devrobot.scale.probe:fail")], InlineExecutor(), tmp_path)
    manifest = json.loads((tmp_path / MANIFEST_FILE).read_text())
    assert manifest["tasks"][0]["status"] == "failed"


def test_bad_task_descriptions_are_clear_errors():
    with pytest.raises(ValueError, match="directory name"):
        Task("../x", WORK)
    with pytest.raises(ValueError, match="module:function"):
        Task("a", "devrobot.scale.probe.work")
    with pytest.raises(ValueError, match="unique"):
        run_tasks([Task("a", WORK), Task("a", WORK)], InlineExecutor(), None)


def test_without_an_output_folder_results_are_returned_and_nothing_is_left(tmp_path):
    result = run_tasks(_tasks(2), InlineExecutor(), None)
    assert result.out is None and len(result.results) == 2
