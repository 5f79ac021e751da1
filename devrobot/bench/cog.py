"""Cog's hand's simulation speed on one core: `run_cog_bench()` (`devrobot bench cog`).

The scene: `CogScene` as the trials run it (300 Hz physics, 10 solver iterations, the DC motor
law before every physics step, the PID loop every 0.01 s), the object cog-4 held in front of
the palm, all four motors closing and opening on it (PID targets along a triangle
0 -> 255 -> 0 counts in `CYCLE_S`), and every sensor (4 pots, 4 currents, 15 FSRs, 4 strips)
read every 0.14 s.

- `cable`: the hand as shipped: 4 cables through the tendon model, motors, PID.
- `position` (the peer): the same scene and commands with PyBullet's own POSITION_CONTROL
  motors on the 7 joints instead (each joint's target the share of its range the command
  asks for), set every control step: no tendon model, no motor law, no PID.
  `ratio` = rtf_cable / rtf_position: what Cog's low level costs.
- `rtf` = simulated seconds / wall seconds of the stepping loop (set-up not counted), best of
  `repeats`; `rtf_cpu` the same in CPU seconds of the process (less disturbed by others).

Target: rtf >= 20 on one core. Reported (`met`), never asserted here.
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np

from devrobot.bench.sim import _jsonable, machine_info, pinned_to_cpu, with_sizes

TARGET_RTF = 20.0
CYCLE_S = 4.0
FULL = {"sim_seconds": 16.0, "repeats": 3}
QUICK = {"sim_seconds": 4.0, "repeats": 1}


def command(t: float) -> float:
    """The PID target (counts) at time t: a triangle 0 -> 255 -> 0 per CYCLE_S."""
    phase = (t % CYCLE_S) / CYCLE_S
    return 255.0 * (1.0 - abs(1.0 - 2.0 * phase))


def cog_run(mode: str, sim_seconds: float, seed: int = 0) -> dict:
    """One timed run of `mode` ("cable" or "position")."""
    import hashlib

    from devrobot.cog_trials import HARDNESS_XYZ
    from devrobot.sim._bullet import pybullet
    from devrobot.sim.cog_scene import CogScene

    if mode not in ("cable", "position"):
        raise ValueError(f"mode must be 'cable' or 'position', got {mode!r}")
    rng = np.random.default_rng(seed)
    scene = CogScene()
    try:
        scene.place_object("cog-4", HARDNESS_XYZ)
        hand = scene.hand
        ids = hand.tendon_joint_ids
        names = hand.drive.arrays.joints
        lo = np.radians([hand.model.joint(j).limits_deg[0] for j in names])
        hi = np.radians([hand.model.joint(j).limits_deg[1] for j in names])
        if mode == "position":
            hand.apply_torques = lambda: None
            scene.motors.update = lambda drive: None
        n = int(round(sim_seconds / scene.control_dt))
        per_sample = int(round(0.14 / scene.control_dt))
        digest = hashlib.sha256()
        contacts = 0
        clock, cpu = time.perf_counter, time.process_time
        steps0 = scene.backend.step_count
        t0, c0 = clock(), cpu()
        for k in range(n):
            target = command(scene.time)
            if mode == "cable":
                scene.set_targets(np.full(4, target))
                scene.control()
            else:
                share = target / 255.0
                pybullet.setJointMotorControlArray(
                    hand.body, ids, pybullet.POSITION_CONTROL,
                    targetPositions=(lo + share * (hi - lo)).tolist(), forces=[0.15] * len(ids),
                    positionGains=[0.3] * len(ids), physicsClientId=scene.backend.client_id,
                )  # fmt: skip
            scene.step_physics(scene.control_steps)
            if (k + 1) % per_sample == 0:
                r = scene.read(rng)
                digest.update(np.concatenate([r.pot, r.current, r.fsr, r.strip]).tobytes())
                contacts += scene.object_contacts()
        wall, cpu_s = clock() - t0, cpu() - c0
        steps = scene.backend.step_count - steps0
        sim = steps * scene.backend.physics_dt
        return {
            "mode": mode, "sim_seconds": sim, "physics_steps": steps, "wall_s": wall,
            "cpu_s": cpu_s, "rtf": sim / wall, "rtf_cpu": sim / cpu_s,
            "us_per_physics_step": 1e6 * wall / steps,
            "mean_contact_points": contacts / max(1, n // per_sample),
            "healthy_at_end": scene.is_healthy() == "", "readings_sha256": digest.hexdigest(),
        }  # fmt: skip
    finally:
        scene.close()


def _best(runs: list[dict]) -> dict:
    best = max(runs, key=lambda r: r["rtf"])
    return {**best, "rtf_cpu": max(r["rtf_cpu"] for r in runs), "repeats": len(runs)}


def run_cog_bench(
    quick: bool = False,
    *,
    sim_seconds: float | None = None,
    repeats: int | None = None,
    seed: int = 0,
    cpu: int | None = 0,
) -> dict:
    """Cog's hand's real-time factor and its peer's on one core (see the module doc)."""
    sizes = with_sizes(QUICK if quick else FULL, sim_seconds=sim_seconds, repeats=repeats)
    started = time.perf_counter()
    with pinned_to_cpu(cpu) as pin:
        load = os.getloadavg() if hasattr(os, "getloadavg") else None
        cog_run("cable", 0.2, seed)  # warm-up: compiled kernels, imports
        cable, position = [], []
        for _ in range(int(sizes["repeats"])):  # interleaved: both see the same machine state
            cable.append(cog_run("cable", sizes["sim_seconds"], seed))
            position.append(cog_run("position", sizes["sim_seconds"], seed))
    c, p = _best(cable), _best(position)
    result: dict[str, Any] = {
        "rtf": c["rtf"], "rtf_cpu": c["rtf_cpu"], "rtf_position": p["rtf"],
        "rtf_position_cpu": p["rtf_cpu"], "ratio": c["rtf"] / p["rtf"],
        "ratio_cpu": c["rtf_cpu"] / p["rtf_cpu"], "us_per_physics_step": c["us_per_physics_step"],
        "target_rtf": TARGET_RTF, "met": c["rtf"] >= TARGET_RTF, "cable": c, "position": p,
        "machine": {**machine_info(), **pin, "one_core": pin["pinned_cpu"] is not None,
                    "loadavg_at_start": load},
        "sizes": sizes, "bench_wall_s": time.perf_counter() - started,
    }  # fmt: skip
    return _jsonable(result)


def format_cog_bench(r: dict) -> str:
    met = "met" if r["met"] else "NOT met"
    load = r["machine"].get("loadavg_at_start")
    return (
        f"cog hand (4 cables, 27 sensors, held object): RTF {r['rtf']:.1f} "
        f"(CPU {r['rtf_cpu']:.1f}), {r['us_per_physics_step']:.0f} us/physics step; "
        f"peer (PyBullet position motors) RTF "
        f"{r['rtf_position']:.1f} (CPU {r['rtf_position_cpu']:.1f}); ratio {r['ratio']:.2f} "
        f"(CPU {r['ratio_cpu']:.2f}); target >= {r['target_rtf']:.0f}x: {met}"
        f"{'' if load is None else f'; load {load[0]:.1f}'}"
    )
