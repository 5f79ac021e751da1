"""One haptic exploration's speed on one core: `run_haptic_bench()` (`devrobot bench haptic`).

- `recorded`: one exploration of block-1 as `devrobot haptic explore` records it (a
  `HapticSession`: the Commander, the Grasping Module, the 45 sensors and 8 servo angles
  dumped, ground truth, snapshots, checkpoints) into a temporary folder; its wall time is the
  session's `run()` (set-up and imports not counted).
- `driver`: the same exploration without the recording (the driver stepping the scene).
- `bare` (the peer): the same scene (hand, clamped object, 300 Hz, 30 solver iterations)
  stepped the same number of physics steps with nothing else: what the physics alone costs.
- `rtf` = simulated s / wall s, the fastest of `repeats` runs (alternating the three);
  `rtf_cpu` the same in process CPU time (less disturbed on a shared core); `ratio_*` =
  the bare peer's wall time over the mode's (how much of a real-time budget the rest takes).

Target: the recorded exploration >= 10x real time on one core (`met`), reported, not asserted.
"""

from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from devrobot.bench.sim import _jsonable, machine_info, pinned_to_cpu

TARGET_RTF = 10.0
OBJECT = "block-1"
SEED = 3
FULL = {"grasps": 9, "repeats": 3}
QUICK = {"grasps": 3, "repeats": 1}


def _config(grasps: int):
    from devrobot.config import HapticCommanderConfig, HapticSessionConfig

    return HapticSessionConfig(object=OBJECT, seed=SEED,
                               commander=HapticCommanderConfig(grasps=grasps))  # fmt: skip


def _recorded(grasps: int) -> dict:
    from devrobot.haptic_session import HapticSession

    folder = Path(tempfile.mkdtemp(prefix="devrobot-bench-haptic-"))
    try:
        session = HapticSession(_config(grasps), folder / "run")
        cpu0, t0 = time.process_time(), time.perf_counter()
        summary = session.run()
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        return {"sim_s": summary.sim_time, "wall_s": wall, "cpu_s": cpu,
                "steps": int(round(summary.sim_time * 300)),
                "grasps": summary.grasps_completed}  # fmt: skip
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _driver(grasps: int) -> dict:
    from devrobot.haptic_session import explorer_for
    from devrobot.sim.haptic_scene import HapticScene

    config = _config(grasps)
    with HapticScene(config.physics, config.control_dt,
                     sensor_rng=np.random.default_rng(SEED)) as scene:  # fmt: skip
        driver = explorer_for(config)
        driver.reset(scene)
        cpu0, t0 = time.process_time(), time.perf_counter()
        while not driver.done:
            driver.cycle(scene, None, None)
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        return {"sim_s": scene.time, "wall_s": wall, "cpu_s": cpu,
                "steps": scene.backend.step_count, "grasps": driver.completed}  # fmt: skip


def _bare(steps: int) -> dict:
    from devrobot.sim.haptic_scene import HapticScene

    config = _config(1)
    with HapticScene(config.physics, config.control_dt) as scene:
        scene.place_object(OBJECT)
        backend = scene.backend
        cpu0, t0 = time.process_time(), time.perf_counter()
        backend.step(steps)
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        return {"sim_s": scene.time, "wall_s": wall, "cpu_s": cpu, "steps": steps}


def run_haptic_bench(quick: bool = False, cpu: int | None = 0) -> dict[str, Any]:
    """The three modes of the module docstring, pinned to `cpu`; a JSON-ready dict."""
    sizes = dict(QUICK if quick else FULL)
    runs: dict[str, list[dict]] = {"recorded": [], "driver": [], "bare": []}
    with pinned_to_cpu(cpu) as pin:
        for _ in range(sizes["repeats"]):
            runs["recorded"].append(_recorded(sizes["grasps"]))
            runs["driver"].append(_driver(sizes["grasps"]))
            runs["bare"].append(_bare(runs["recorded"][-1]["steps"]))
    best = {mode: min(r, key=lambda x: x["wall_s"]) for mode, r in runs.items()}
    result: dict[str, Any] = {"sizes": sizes, "pin": pin, "machine": machine_info()}
    for mode, r in best.items():
        result[mode] = {
            **r,
            "rtf": r["sim_s"] / r["wall_s"],
            "rtf_cpu": r["sim_s"] / r["cpu_s"] if r["cpu_s"] > 0 else None,
            "us_per_physics_step": 1e6 * r["wall_s"] / r["steps"],
        }
    bare_rate = best["bare"]["wall_s"] / best["bare"]["steps"]
    for mode in ("recorded", "driver"):
        rate = best[mode]["wall_s"] / best[mode]["steps"]
        result[f"ratio_{mode}"] = bare_rate / rate  # share of the time that is physics
    result["target_rtf"] = TARGET_RTF
    result["met"] = result["recorded"]["rtf"] >= TARGET_RTF
    return _jsonable(result)


def format_haptic_bench(result: dict) -> str:
    rec, drv, bare = result["recorded"], result["driver"], result["bare"]
    return "\n".join([
        f"haptic exploration ({result['sizes']['grasps']} grasps of {OBJECT}, "
        f"{rec['sim_s']:.1f} s simulated), best of {result['sizes']['repeats']}:",
        f"  recorded session  RTF {rec['rtf']:6.1f} (cpu {rec['rtf_cpu'] or 0:6.1f}), "
        f"{rec['us_per_physics_step']:.0f} us per physics step",
        f"  driver only       RTF {drv['rtf']:6.1f} (cpu {drv['rtf_cpu'] or 0:6.1f}), "
        f"{drv['us_per_physics_step']:.0f} us per physics step",
        f"  bare scene (peer) RTF {bare['rtf']:6.1f} (cpu {bare['rtf_cpu'] or 0:6.1f}), "
        f"{bare['us_per_physics_step']:.0f} us per physics step",
        f"  physics share of the time: recorded {result['ratio_recorded']:.2f}, driver "
        f"{result['ratio_driver']:.2f}; target RTF >= {result['target_rtf']:g}: "
        f"{'met' if result['met'] else 'NOT met'}",
    ])  # fmt: skip


__all__ = ["TARGET_RTF", "format_haptic_bench", "run_haptic_bench"]
