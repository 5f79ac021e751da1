"""The tendon hand's simulation speed on one core: `run_hand_bench()` (`devrobot bench hand`).

The scene: `GraspScene("tendon13")` as the grasp experiment runs it (300 Hz physics, 30 solver
iterations, self-collision on), sphere-60 on the palm, every finger opening and closing
(flexors along a triangle 0 -> 160 -> 0 deg in `CYCLE_STEPS` control steps, extensors at
-0.45 x, thumb opposition and spreads at the open pose), and all 20 sensors (5 bend, 15
pressure with noise) read every control step (0.08 s = 24 physics steps).

- `tendon`: the hand as shipped: the 13 tendons' torques computed before every physics step.
- `position` (the peer): the same scene and commands with the tendon model replaced by
  PyBullet's own POSITION_CONTROL motors on the 17 joints (each flexion joint's target is the
  share of its range the flexor asks for; spread and opposition hold their open angles), set
  once per control step. `ratio` = rtf_tendon / rtf_position: what the tendon model costs.
- `rtf` = simulated seconds / wall seconds of the stepping loop (set-up not counted), fastest
  of `repeats` identical runs; `rtf_cpu` the same in CPU time of the process (less disturbed
  by other processes on a shared core).
- `profile`: an instrumented copy of the tendon run: microseconds per physics step and the
  share of the wall time (exclusive) in the tendon model (`TendonDrive.step`), the joint
  state / torque calls around it (rest of `Hand.apply_torques`), PyBullet stepping
  (`Backend.step`) and sensing (`GraspScene.read_sensors`).

Target: rtf >= 20 on one core. Reported (`met`), never asserted here.
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np

from devrobot.bench.sim import _jsonable, _Timers, machine_info, pinned_to_cpu, with_sizes

TARGET_RTF = 20.0
FINGERS = ("thumb", "index", "middle", "ring", "little")
TOP_DEG = 160.0  # flexor angle at the top of the cycle (deg)
EXTENSOR_SHARE = -0.45
CYCLE_STEPS = 25  # control steps per close / open cycle (2 s)
FULL = {"sim_seconds": 20.0, "repeats": 3}
QUICK = {"sim_seconds": 4.0, "repeats": 1}
PROFILE_CATEGORIES = ("tendon_model", "joint_io", "step_simulation", "sensing")
POSITION_FORCE = 0.15  # N m: the peer's motors, as strong as a servo's stall torque
POSITION_GAIN = 0.3  # PyBullet positionGain of the peer's motors (Servo.position_gain)


def flexor_deg(k: int) -> float:
    """Flexor target (deg) at control step `k`: a triangle 0 -> TOP_DEG -> 0 per cycle."""
    phase = (k % CYCLE_STEPS) / CYCLE_STEPS
    return TOP_DEG * (1.0 - abs(1.0 - 2.0 * phase))


def _scene(seed: int):
    from devrobot.sim.grasp_scene import GraspScene

    scene = GraspScene(sensor_rng=np.random.default_rng(seed))
    scene.step_physics(30)
    scene.place_object("sphere-60")
    scene.advance(6)  # it settles on the palm
    return scene


class _PositionPeer:
    """The scene's tendon-driven joints under PyBullet position motors, no tendon model."""

    def __init__(self, scene) -> None:
        from devrobot.sim._bullet import pybullet

        self.scene = scene
        hand = scene.hand
        hand.apply_torques = lambda: None  # no tendon torques: the motors move the joints
        self.ids = hand.tendon_joint_ids
        names = hand.drive.arrays.joints
        self.upper = np.radians([hand.model.joint(j).limits_deg[1] for j in names])
        self.flexion = np.array([not j.endswith(("spread", "opposition")) for j in names])
        self.hold = hand.joint_angles(names)  # open angles of the spread / opposition joints
        self.pybullet = pybullet

    def command(self, flexor: float) -> None:
        share = flexor / TOP_DEG
        target = np.where(self.flexion, share * self.upper, self.hold)
        n = len(self.ids)
        self.pybullet.setJointMotorControlArray(
            self.scene.hand.body, self.ids, self.pybullet.POSITION_CONTROL,
            targetPositions=target.tolist(), forces=[POSITION_FORCE] * n,
            positionGains=[POSITION_GAIN] * n, physicsClientId=self.scene.backend.client_id,
        )  # fmt: skip


def _targets(flexor: float) -> dict[str, float]:
    out = {f"{f}_flexor": flexor for f in FINGERS}
    out.update({f"{f}_extensor": EXTENSOR_SHARE * flexor for f in FINGERS})
    return out


def hand_run(mode: str, sim_seconds: float, seed: int = 0, timers: _Timers | None = None) -> dict:
    """One timed run of `mode` ("tendon" or "position") for `sim_seconds` of simulated time;
    returns the wall and CPU seconds of the loop and what happened in it (contacts, readings,
    and a digest of every reading: same seed, same bytes)."""
    import hashlib

    if mode not in ("tendon", "position"):
        raise ValueError(f"mode must be 'tendon' or 'position', got {mode!r}")
    scene = _scene(seed)
    try:
        peer = _PositionPeer(scene) if mode == "position" else None
        if timers is not None:
            timers.patch(scene.hand.drive, "step", "tendon_model")
            timers.patch(scene.hand, "apply_torques", "joint_io")
            timers.patch(scene.backend, "step", "step_simulation")
            timers.patch(scene, "read_sensors", "sensing")
        n_control = round(sim_seconds / scene.control_dt)
        digest = hashlib.sha256()
        contacts = palm = 0
        steps0 = scene.backend.step_count
        clock, cpu = time.perf_counter, time.process_time
        t0, c0 = clock(), cpu()
        for k in range(n_control):
            if peer is None:
                scene.hand.set_servo_targets(_targets(flexor_deg(k)))
            else:
                peer.command(flexor_deg(k))
            scene.advance(1)
            reading = scene.read_sensors()
            digest.update(reading.bend.tobytes())
            digest.update(reading.pressure.tobytes())
            palm += int(reading.pressure[0])
            contacts += scene.object_contacts()
        wall, cpu_s = clock() - t0, cpu() - c0
        steps = scene.backend.step_count - steps0
        return {
            "mode": mode,
            "sim_seconds": steps * scene.backend.physics_dt,
            "physics_steps": steps,
            "control_steps": n_control,
            "wall_s": wall,
            "cpu_s": cpu_s,
            "rtf": steps * scene.backend.physics_dt / wall,
            "rtf_cpu": steps * scene.backend.physics_dt / cpu_s,
            "us_per_physics_step": 1e6 * wall / steps,
            "mean_hand_links_touching_object": contacts / n_control,
            "mean_palm_counts": palm / n_control,
            "object_on_hand_at_end": scene.object_contacts() > 0,
            "healthy_at_end": scene.is_healthy() == "",
            "readings_sha256": digest.hexdigest(),
        }
    finally:
        scene.close()


def run_hand_bench(
    quick: bool = False,
    *,
    sim_seconds: float | None = None,
    repeats: int | None = None,
    seed: int = 0,
    cpu: int | None = 0,
    profile: bool = True,
) -> dict:
    """Measure the tendon hand's real-time factor and its peer's on one core (see the module
    doc); a JSON-ready dict. Sizes: FULL (20 s simulated, best of 3) or QUICK (4 s, 1 run)."""
    sizes = with_sizes(QUICK if quick else FULL, sim_seconds=sim_seconds, repeats=repeats)
    started = time.perf_counter()
    with pinned_to_cpu(cpu) as pin:
        load = os.getloadavg() if hasattr(os, "getloadavg") else None
        hand_run("tendon", 0.16, seed)  # warm-up: the compiled kernel's cache, imports
        tendon_runs, position_runs = [], []
        for _ in range(int(sizes["repeats"])):  # interleaved: both see the same machine state
            tendon_runs.append(hand_run("tendon", sizes["sim_seconds"], seed))
            position_runs.append(hand_run("position", sizes["sim_seconds"], seed))
        tendon = _merge(tendon_runs)
        position = _merge(position_runs)
        prof = None
        if profile:
            timers = _Timers()
            run = hand_run("tendon", sizes["sim_seconds"], seed, timers=timers)
            prof = timers.report(run["wall_s"], PROFILE_CATEGORIES)
            prof["us_per_physics_step"] = {
                c: 1e6 * prof["seconds"][c] / run["physics_steps"] for c in PROFILE_CATEGORIES
            }
            prof["us_per_physics_step"]["total"] = run["us_per_physics_step"]
            prof["rtf_instrumented"] = run["rtf"]
    result: dict[str, Any] = {
        "rtf": tendon["rtf"],
        "rtf_cpu": tendon["rtf_cpu"],
        "rtf_position": position["rtf"],
        "rtf_position_cpu": position["rtf_cpu"],
        "ratio": tendon["rtf"] / position["rtf"],
        "ratio_cpu": tendon["rtf_cpu"] / position["rtf_cpu"],
        "us_per_physics_step": tendon["us_per_physics_step"],
        "shares": None if prof is None else prof["fractions"],
        "target_rtf": TARGET_RTF,
        "met": tendon["rtf"] >= TARGET_RTF,
        "tendon": tendon,
        "position": position,
        "profile": prof,
        "machine": {
            **machine_info(),
            **pin,
            "one_core": pin["pinned_cpu"] is not None,
            "load_average_at_start": list(load) if load else None,
        },
        "sizes": {"quick": quick, **sizes, "seed": seed},
        "bench_wall_s": time.perf_counter() - started,
    }
    return _jsonable(result)


def _merge(runs: list[dict]) -> dict:
    """The fastest of single runs, with every run's RTF and whether their readings agree."""
    best = dict(min(runs, key=lambda r: r["wall_s"]))
    best["rtf_runs"] = [r["rtf"] for r in runs]
    best["rtf_cpu"] = max(r["rtf_cpu"] for r in runs)
    best["same_readings_every_run"] = len({r["readings_sha256"] for r in runs}) == 1
    return best


def format_hand_bench(result: dict) -> str:
    """A readable table: the two RTFs, the ratio, the target, the profile, the machine."""
    t, p = result["tendon"], result["position"]
    lines = [
        f"tendon hand, {t['sim_seconds']:.1f} s simulated ({t['physics_steps']:,} physics "
        f"steps at 300 Hz), sphere-60 on the palm, fingers closing and opening, 20 sensors "
        f"read every control step",
        f"  tendon model (13 tendons)      RTF {result['rtf']:6.1f} x  (CPU time "
        f"{result['rtf_cpu']:.1f} x)   {result['us_per_physics_step']:.0f} us per physics step"
        f"   target >= {result['target_rtf']:g}: {'met' if result['met'] else 'NOT met'}",
        f"  peer: PyBullet POSITION_CONTROL RTF {result['rtf_position']:6.1f} x  (CPU time "
        f"{result['rtf_position_cpu']:.1f} x)   {p['us_per_physics_step']:.0f} us per physics "
        f"step",
        f"  ratio tendon / position: {result['ratio']:.2f} (CPU time {result['ratio_cpu']:.2f})",
        f"  runs: tendon {' / '.join(f'{v:.1f}' for v in t['rtf_runs'])}, position "
        f"{' / '.join(f'{v:.1f}' for v in p['rtf_runs'])}; same readings every run: "
        f"{'yes' if t['same_readings_every_run'] and p['same_readings_every_run'] else 'NO'}",
        f"  hand links touching the ball (mean per control step): tendon "
        f"{t['mean_hand_links_touching_object']:.1f}, position "
        f"{p['mean_hand_links_touching_object']:.1f}; ball still on the hand at the end: "
        f"{'yes' if t['object_on_hand_at_end'] else 'NO'} / "
        f"{'yes' if p['object_on_hand_at_end'] else 'NO'}",
    ]
    prof = result.get("profile")
    if prof:
        lines.append(
            f"profile of the tendon run (instrumented, RTF {prof['rtf_instrumented']:.1f}), "
            "us per physics step and share of the wall time:"
        )
        per = prof["us_per_physics_step"]
        for name in (*PROFILE_CATEGORIES, "other"):
            us = per.get(name, prof["fractions"][name] * per["total"])
            lines.append(f"  {name:<16} {us:7.1f} us  {100 * prof['fractions'][name]:5.1f} %")
    m = result["machine"]
    pin = f"pinned to CPU {m['pinned_cpu']}" if m.get("one_core") else "NOT pinned"
    load = m.get("load_average_at_start")
    lines.append(
        f"machine: {m['cpu_model']} ({m['cpu_count']} CPUs, {pin}, load average "
        f"{load[0]:.1f} at start); Python {m['python']}, pybullet {m['pybullet']}, numpy "
        f"{m['numpy']}"
        if load
        else f"machine: {m['cpu_model']} ({pin})"
    )
    return "\n".join(lines)
