"""The Ray executor on a real local Ray cluster (`ray start --head` on loopback, two worker
processes): the same dumps as the local executor for the same seeds, and a sweep through
`--ray` that survives a worker killed mid-run with every task finished exactly once.

Needs the optional extra (`pip install -e '.[ray]'`); `.ci/run` installs it for these tests.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

ray = pytest.importorskip("ray")

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[2]
RAY_TASK_TITLE = b"ray::_ray_execute"  # the process title of a Ray worker running a task


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def cluster():
    """A head node with 2 CPUs, started by this test (its own process group, ended by id)."""
    port = _free_port()
    temp = tempfile.mkdtemp(prefix="rt", dir="/tmp")  # short: Ray's socket paths have a limit
    env = {**os.environ, "RAY_AUTH_TOKEN": secrets.token_hex(32), "RAY_USAGE_STATS_ENABLED": "0"}
    ray_bin = str(Path(sys.executable).parent / "ray")
    log = open(Path(temp) / "head.log", "wb")
    head = subprocess.Popen(
        [ray_bin, "start", "--head", "--block", "--node-ip-address=127.0.0.1", f"--port={port}",
         "--num-cpus=2", "--include-dashboard=false", "--disable-usage-stats",
         f"--temp-dir={temp}"],
        env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
    )  # fmt: skip
    address = f"127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 120
        while True:
            status = subprocess.run([ray_bin, "status", f"--address={address}"], env=env,
                                    capture_output=True, timeout=60)  # fmt: skip
            if status.returncode == 0 and b"CPU" in status.stdout:
                break
            if head.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(
                    f"ray head did not start: {(Path(temp) / 'head.log').read_text()}"
                )
            time.sleep(2)
        yield address, env
    finally:
        for sig, wait in ((signal.SIGTERM, 30), (signal.SIGKILL, 10)):
            try:
                os.killpg(head.pid, sig)
            except ProcessLookupError:
                break
            try:
                head.wait(wait)
                break
            except subprocess.TimeoutExpired:
                continue
        log.close()
        shutil.rmtree(temp, ignore_errors=True)


def _dumps(run: Path) -> dict[str, bytes]:
    return {p.relative_to(run).as_posix(): p.read_bytes() for p in sorted(run.rglob("data.log"))}


def test_ray_babble_writes_the_dumps_of_the_local_executor(cluster, tmp_path, monkeypatch):
    from devrobot.cli import main

    address, env = cluster
    monkeypatch.setenv("RAY_AUTH_TOKEN", env["RAY_AUTH_TOKEN"])
    args = ["babble", "--mode", "kinematic", "--samples", "60", "--seed", "5", "--sessions", "3",
            "--no-progress"]  # fmt: skip
    try:
        assert main([*args, "--ray", address, "--out", str(tmp_path / "ray")]) == 0
    finally:
        ray.shutdown()
    assert main([*args, "--workers", "2", "--out", str(tmp_path / "local")]) == 0
    ray_dumps, local_dumps = _dumps(tmp_path / "ray"), _dumps(tmp_path / "local")
    assert len(ray_dumps) == 3 * 7 and ray_dumps == local_dumps
    manifest = json.loads((tmp_path / "ray" / "manifest.json").read_text())
    assert manifest["executor"].startswith("Ray") and manifest["counts"] == {"done": 3}


SWEEP = """
kind = "sweep"
name = "fault"
search = "grid"
seed = 3
[overrides]
"session.samples" = 200
"som.hand_grid" = [3, 3]
"som.forearm_grid" = [3, 4]
"som.epochs" = 40
"mrfsom.forearm_grid" = [4, 3]
"mrfsom.hand_grid" = [3, 3]
"mrfsom.forearm_sizes" = [1, 2]
"mrfsom.epochs" = 3
"bal.epochs" = 20
[grid]
"bal.hidden" = [8, 12, 16, 20, 24, 28]
"""


def _running_task_workers() -> list[int]:
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if (entry / "cmdline").read_bytes().startswith(RAY_TASK_TITLE):
                    pids.append(int(entry.name))
            except OSError:
                continue
    return pids


def test_sweep_through_ray_survives_a_killed_worker(cluster, tmp_path):
    address, env = cluster
    config = tmp_path / "fault.toml"
    config.write_text(SWEEP)
    out = tmp_path / "out"
    run = subprocess.Popen(
        [sys.executable, "-m", "devrobot.cli", "sweep", str(config), "--ray", address,
         "--out", str(out), "--retries", "2"],
        cwd=REPO, env={**env, "PYTHONPATH": str(REPO)}, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )  # fmt: skip
    killed = None
    deadline = time.monotonic() + 240
    while killed is None and run.poll() is None and time.monotonic() < deadline:
        if (out / "points" / "manifest.json").exists():  # the points are running: kill one
            workers = _running_task_workers()
            if workers:
                killed = workers[0]
                os.kill(killed, signal.SIGKILL)
                break
        time.sleep(0.2)
    stdout, stderr = run.communicate(timeout=400)
    assert killed is not None, f"no Ray task worker seen to kill; stderr: {stderr.decode()[-2000:]}"
    assert run.returncode == 0, stderr.decode()[-3000:]
    manifest = json.loads((out / "points" / "manifest.json").read_text())
    tasks = manifest["tasks"]
    assert len(tasks) == 6 and manifest["counts"] == {"done": 6}
    assert sum(t["attempts"] for t in tasks) == 7  # the killed attempt was run again, once
    retried = [t for t in tasks if t["attempts"] == 2]
    assert len(retried) == 1 and "WorkerCrashedError" in retried[0]["lost"][0]
    # every task finished exactly once: one complete directory each, nothing partial left
    done = sorted(p.parent.name for p in (out / "points").glob("*/task.json"))
    assert done == sorted(t["id"] for t in tasks)
    assert not (out / "points" / ".partial").exists()
    for t in tasks:
        record = json.loads((out / "points" / t["id"] / "task.json").read_text())
        assert record["attempts"] == t["attempts"] and (out / "points" / t["id"] /
                                                         "metrics.json").is_file()  # fmt: skip
    assert "sweep fault: 6 points" in stdout.decode()
