"""ECS recording speed and live CNN inference on one core: `run_ecs_bench()` (`devrobot bench ecs`).

- `recorded`: one ECS session as `devrobot ecs record` records it (`EcsSession`: rest, the
  eq. 6 grasp, settle, the 9 stimuli, skin + motor dumps at 150 Hz, ground truth, snapshots,
  checkpoints) into a temporary folder; timed over `run()` (set-up, imports and the numba
  kernel's load not counted).
- `driver`: the same session's driver stepping the scene and reading the skin every frame,
  nothing recorded.
- `bare` (the peer): the same scene with the bar grasped (the grasp is not timed) stepped the
  same number of physics steps with a constant stimulus and no skin model: the physics and
  the tendons alone.
- `record_rtf` = simulated s / process CPU s of `recorded` (one core, pinned; CPU time is less
  disturbed than wall time on a shared machine), `rtf` the same in wall time; `ratio_*` =
  the bare peer's time per physics step over the mode's.
- `inference_ms`: `devrobot.models.ecs.NumpyCNN.predict_proba` on one 15 x 33 frame (weights of
  the right shapes drawn at random: the cost does not depend on their values), the median of
  `calls` calls.

Target (issue 11): recording >= 3x real time at 150 Hz on one core (`met`), reported.
"""

from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from devrobot.bench.sim import _jsonable, machine_info, pinned_to_cpu

TARGET_RTF = 3.0
SEED = 3
FULL = {"samples_per_class": 150, "repeats": 2, "calls": 2000}
QUICK = {"samples_per_class": 30, "repeats": 1, "calls": 300}


def _config(samples_per_class: int):
    from devrobot.config import EcsSessionConfig

    return EcsSessionConfig(samples_per_class=samples_per_class, seed=SEED)


def _warm_up() -> None:
    """Load the tendon kernel (numba's cache) and PyBullet once, untimed."""
    from devrobot.sim.ecs_scene import EcsScene

    with EcsScene() as scene:
        scene.advance(2)


def _recorded(samples_per_class: int) -> dict:
    from devrobot.ecs_session import EcsSession

    folder = Path(tempfile.mkdtemp(prefix="devrobot-bench-ecs-"))
    try:
        session = EcsSession(_config(samples_per_class), folder / "run")
        cpu0, t0 = time.process_time(), time.perf_counter()
        summary = session.run()
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        return {"sim_s": summary.sim_time, "wall_s": wall, "cpu_s": cpu,
                "frames": summary.cycles, "steps": 2 * summary.cycles,
                "blowups": summary.blowups}  # fmt: skip
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _driver(samples_per_class: int) -> dict:
    from devrobot.ecs_session import EcsDriver
    from devrobot.sim.ecs_scene import EcsScene

    config = _config(samples_per_class)
    with EcsScene(config.physics, config.control_dt, sensor_rng=np.random.default_rng(SEED),
                  skin_seed=SEED) as scene:  # fmt: skip
        driver = EcsDriver(config)
        driver.reset(scene)
        cpu0, t0 = time.process_time(), time.perf_counter()
        while not driver.done:
            driver.cycle(scene, None, None)  # it reads the skin once per frame
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        steps = scene.backend.step_count
        return {"sim_s": scene.time, "wall_s": wall, "cpu_s": cpu, "frames": steps // 2,
                "steps": steps}  # fmt: skip


def _bare(steps: int) -> dict:
    from devrobot.control.ecs_grasp import run_grasp
    from devrobot.sim.ecs_scene import EcsScene

    with EcsScene(sensor_rng=np.random.default_rng(SEED)) as scene:
        scene.place_object("gtac-bar")
        run_grasp(scene, 0)
        scene.release_fixture()
        scene.apply_stimulus([0.5, 0.0, 0.0], [0.0, 0.0, 0.0])
        start = scene.time
        cpu0, t0 = time.process_time(), time.perf_counter()
        scene.step_physics(steps)
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        return {"sim_s": scene.time - start, "wall_s": wall, "cpu_s": cpu, "steps": steps}


def _inference(calls: int) -> dict:
    from devrobot.models.ecs import NumpyCNN

    rng = np.random.default_rng(SEED)
    weights = {
        "conv1_kernel": rng.normal(size=(3, 3, 1, 8)), "conv1_bias": rng.normal(size=8),
        "conv2_kernel": rng.normal(size=(3, 3, 8, 16)), "conv2_bias": rng.normal(size=16),
        "dense_kernel": rng.normal(size=(192, 9)), "dense_bias": rng.normal(size=9),
        "mean": rng.normal(size=(15, 33)), "scale": rng.uniform(0.5, 2.0, size=(15, 33)),
    }  # fmt: skip
    model = NumpyCNN(weights)
    frames = rng.normal(size=(calls, 15, 33))
    times = np.empty(calls)
    for k in range(calls):
        t0 = time.perf_counter()
        model.predict_proba(frames[k])
        times[k] = time.perf_counter() - t0
    return {"calls": calls, "median_us": 1e6 * float(np.median(times)),
            "p10_p90_us": [1e6 * float(v) for v in np.percentile(times, [10, 90])]}  # fmt: skip


def run_ecs_bench(quick: bool = False, cpu: int | None = 0) -> dict[str, Any]:
    """The modes of the module docstring, pinned to `cpu`; a JSON-ready dict."""
    sizes = dict(QUICK if quick else FULL)
    runs: dict[str, list[dict]] = {"recorded": [], "driver": [], "bare": []}
    with pinned_to_cpu(cpu) as pin:
        _warm_up()
        for _ in range(sizes["repeats"]):
            runs["recorded"].append(_recorded(sizes["samples_per_class"]))
            runs["driver"].append(_driver(sizes["samples_per_class"]))
            runs["bare"].append(_bare(runs["recorded"][-1]["steps"]))
        inference = _inference(sizes["calls"])
    best = {mode: min(r, key=lambda x: x["cpu_s"]) for mode, r in runs.items()}
    result: dict[str, Any] = {"sizes": sizes, "pin": pin, "machine": machine_info()}
    for mode, r in best.items():
        result[mode] = {
            **r,
            "rtf": r["sim_s"] / r["wall_s"],
            "rtf_cpu": r["sim_s"] / r["cpu_s"] if r["cpu_s"] > 0 else None,
            "us_per_physics_step": 1e6 * r["cpu_s"] / r["steps"],
        }
    bare_rate = best["bare"]["cpu_s"] / best["bare"]["steps"]
    for mode in ("recorded", "driver"):
        result[f"ratio_{mode}"] = bare_rate / (best[mode]["cpu_s"] / best[mode]["steps"])
    result["record_rtf"] = result["recorded"]["rtf_cpu"]
    result["inference"] = inference
    result["inference_ms"] = inference["median_us"] / 1000.0
    result["target_rtf"] = TARGET_RTF
    result["met"] = bool(result["record_rtf"] and result["record_rtf"] >= TARGET_RTF)
    return _jsonable(result)


def format_ecs_bench(result: dict) -> str:
    rec, drv, bare = result["recorded"], result["driver"], result["bare"]
    inf = result["inference"]
    return "\n".join([
        f"ECS recording ({result['sizes']['samples_per_class']} frames per class, "
        f"{rec['sim_s']:.1f} s simulated, {rec['frames']:,} frames), best of "
        f"{result['sizes']['repeats']}, one core, CPU time:",
        f"  recorded session  RTF {rec['rtf_cpu'] or 0:6.1f} (wall {rec['rtf']:6.1f}), "
        f"{rec['us_per_physics_step']:.0f} us per physics step",
        f"  driver only       RTF {drv['rtf_cpu'] or 0:6.1f} (wall {drv['rtf']:6.1f}), "
        f"{drv['us_per_physics_step']:.0f} us per physics step",
        f"  bare scene (peer) RTF {bare['rtf_cpu'] or 0:6.1f} (wall {bare['rtf']:6.1f}), "
        f"{bare['us_per_physics_step']:.0f} us per physics step",
        f"  physics share of the time: recorded {result['ratio_recorded']:.2f}, driver "
        f"{result['ratio_driver']:.2f}; target RTF >= {result['target_rtf']:g}: "
        f"{'met' if result['met'] else 'NOT met'}",
        f"CNN single frame (numpy, 15 x 33): median {inf['median_us']:.0f} us over "
        f"{inf['calls']} calls ({result['inference_ms']:.3f} ms)",
    ])  # fmt: skip


__all__ = ["TARGET_RTF", "format_ecs_bench", "run_ecs_bench"]
