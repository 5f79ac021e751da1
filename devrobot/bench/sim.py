"""Simulator figures on one core: dynamic babbling speed, kinematic sampling rate, skin readout.

`run_sim_bench()` measures, pinned to one CPU (every thread of the process, restored after):

- `dynamic`: a real `BabbleSession` in random-step mode (skin and self-collision on, 240 Hz
  physics, dumps + ground truth + checkpoints written to a temp dir, progress off). `rtf` is
  simulated seconds per wall second of `session.run()`; `steps_per_s` physics steps per second.
- `kinematic`: a real `BabbleSession(mode="kinematic")`; `configs_per_s` labeled
  configurations (one per sample, written to the ports and the ground truth) per wall second.
- `kinematic_cli`: the same end to end through the CLI (`python -m devrobot.cli babble --mode
  kinematic`, fresh interpreters on the same core) for `[torso] hand_joints` "spread" (the
  experiment's) and "none": (n_big - n_small) / (T(n_big) - T(n_small)), so start-up (imports,
  the compiled kernels' cache) does not count; wall clock and CPU time (`bench_kinematic_cli`).
- `skin`: median time of `Skin.read(Torso.contacts())` (the contact query included) on a scene
  at rest and on a pose where the hands press each other and the forearms lie on the torso.
- `profile`: where the wall time of a second, instrumented copy of the dynamic run goes
  (exclusive time per category, `time.perf_counter` wrappers around the real methods);
  `kinematic.profile` the same for the kinematic run.

Profile categories (exclusive time): step_simulation (`Backend.step`), skin_readout
(`scene.read_skin`: kernel spread, noise, ports), contact_queries (`Torso.contacts`),
ground_truth (the per-control-step row: chips and part pairs, + the npz chunks),
dump_writing (formatting the port samples, flush/fsync), checkpoints (.bullet save + reload,
JSON), snapshots (in-memory states), joint_state_queries, controller, health_check,
sensor_streams (scheduling, arm/torso samples), session_open (one-off: folders, info.log).
Kinematic: probe_detect (teleport + collision detection per sweep check), sweep_bounds (the
certified walk on the collision proxies, `CollisionProxies.walk`), sweep_logic (the sweep's own
Python), contact_queries, skin_readout, ground_truth, dump_writing (the port writes), ...

Figures and their targets (SPEC): RTF >= 15, >= 2,000 configs/s (in the session and through the
CLI, both hands), <= 100 us / <= 300 us.
The figure runs are not instrumented; timing targets are reported (`met`), never asserted here.
"""

from __future__ import annotations

import json
import math
import os
import platform
import shutil
import statistics
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

TARGETS: dict[str, float] = {
    "dynamic_rtf": 15.0,  # >=, at 240 Hz physics with skin and self-collision
    "kinematic_configs_per_s": 2000.0,  # >=
    "kinematic_cli_configs_per_s": 2000.0,  # >=, through the CLI, spread and rigid hands
    "skin_read_us_no_contact": 100.0,  # <=
    "skin_read_us_contacts": 300.0,  # <=
}

# Sizes: full run, quick run.
FULL = {"sim_seconds": 60.0, "samples": 3000, "skin_reads": 2000, "repeats": 3,
        "cli_samples": (5000, 25000)}  # fmt: skip
QUICK = {"sim_seconds": 10.0, "samples": 500, "skin_reads": 500, "repeats": 1,
         "cli_samples": (500, 2500)}  # fmt: skip
CLI_HANDS = ("spread", "none")  # the experiment's hand first

# Skin-contact pose: left forearm swung onto the chest, right one a little higher, so the hands
# press each other and both forearms and hands lie on the torso (5-6 contact points, all four
# skin parts active with the default model). Shoulder pitch, roll, yaw, elbow in degrees.
CONTACT_POSE = {"left": (0.0, 0.0, 80.0, 106.0), "right": (0.0, 10.0, 80.0, 106.0)}
CONTACT_DRIVE_S = 3.0  # s of position control (60 deg/s) to reach and settle on the pose
REST_SETTLE_S = 0.5  # s of holding the rest pose before timing the idle readout

PROFILE_CATEGORIES = (
    "step_simulation",
    "skin_readout",
    "contact_queries",
    "ground_truth",
    "dump_writing",
    "checkpoints",
    "snapshots",
    "joint_state_queries",
    "controller",
    "health_check",
    "sensor_streams",
    "session_open",
)
KINEMATIC_CATEGORIES = (
    "probe_detect",
    "set_configuration",
    "collision_detection",
    "contact_queries",
    "sweep_bounds",
    "sweep_logic",
    "skin_readout",
    "ground_truth",
    "dump_writing",
    "checkpoints",
    "session_open",
)


# -- one core ------------------------------------------------------------------------------------
def _thread_ids() -> list[int]:
    try:
        return [int(t) for t in os.listdir("/proc/self/task")]
    except OSError:
        return [0]


def with_sizes(sizes: dict, **overrides: float | None) -> dict:
    """`sizes` with every override that is not None; each must be > 0 (ValueError naming it)."""
    out = dict(sizes)
    for key, value in overrides.items():
        if value is not None:
            if value <= 0:
                raise ValueError(f"{key} must be > 0, got {value}")
            out[key] = value
    return out


@contextmanager
def pinned_to_cpu(cpu: int | None = 0) -> Iterator[dict]:
    """Pin every thread of this process to `cpu` (threads started later inherit it), restore
    each thread's affinity on exit. Yields a dict describing what was done (for the report)."""
    info: dict[str, Any] = {"pinned_cpu": None, "threads_pinned": 0, "cpus_before": None}
    if cpu is None or not hasattr(os, "sched_setaffinity"):
        info["note"] = "not pinned" if cpu is None else "os.sched_setaffinity unavailable"
        yield info
        return
    before = sorted(os.sched_getaffinity(0))
    info["cpus_before"] = before
    if cpu not in before:  # e.g. a container's cpuset: take the first CPU it allows
        info["note"] = f"CPU {cpu} not allowed (allowed {before}); pinned to {before[0]}"
        cpu = before[0]
    saved: dict[int, set[int]] = {}
    for tid in _thread_ids():
        try:
            saved[tid] = os.sched_getaffinity(tid)
            os.sched_setaffinity(tid, {cpu})
        except OSError:  # the thread ended meanwhile
            continue
    info["pinned_cpu"] = cpu
    info["threads_pinned"] = len(saved)
    try:
        yield info
    finally:
        for tid, cpus in saved.items():
            try:
                os.sched_setaffinity(tid, cpus)
            except OSError:
                pass


def machine_info() -> dict:
    """CPU model, Python and library versions."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass

    def version(dist: str) -> str:
        try:
            return metadata.version(dist)
        except metadata.PackageNotFoundError:
            return "unknown"

    from devrobot import __version__

    return {
        "cpu_model": model,
        "cpu_count": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "pybullet": version("pybullet"),
        "numpy": np.__version__,
        "devrobot": __version__,
    }


# -- instrumentation -----------------------------------------------------------------------------
class _Timers:
    """Exclusive wall time per category: a timed call nested in another is charged to its own
    category and subtracted from its caller's."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)
        self.calls: dict[str, int] = defaultdict(int)
        self._children: list[float] = []
        self.missing: list[str] = []  # methods that no longer exist (the code moved on)

    def wrap(self, category: str, fn: Callable) -> Callable:
        stack = self._children
        seconds, calls = self.seconds, self.calls
        clock = time.perf_counter

        def timed(*args, **kwargs):
            t0 = clock()
            stack.append(0.0)
            try:
                return fn(*args, **kwargs)
            finally:
                inner = stack.pop()
                dt = clock() - t0
                seconds[category] += dt - inner
                calls[category] += 1
                if stack:
                    stack[-1] += dt

        return timed

    def patch(self, obj: Any, name: str, category: str) -> None:
        """Replace `obj.name` (a method) on this instance by a timed wrapper (skipped, and
        listed in the report, if the method does not exist)."""
        method = getattr(obj, name, None)
        if method is None:
            self.missing.append(f"{type(obj).__name__}.{name}")
            return
        setattr(obj, name, self.wrap(category, method))

    def report(self, wall: float, categories: tuple[str, ...]) -> dict:
        fractions = {c: self.seconds.get(c, 0.0) / wall for c in categories}
        other = max(0.0, 1.0 - sum(fractions.values()))
        rounded = {c: round(f, 4) for c, f in fractions.items()}
        return {
            "wall_s": round(wall, 4),
            "fractions": {**rounded, "other": round(other, 4)},
            "seconds": {c: round(self.seconds.get(c, 0.0), 4) for c in categories},
            "calls": {c: int(self.calls.get(c, 0)) for c in categories},
            "not_instrumented": list(self.missing),
        }


def _instrument_dynamic(session, timers: _Timers) -> None:
    scene = session.scene
    timers.patch(scene.backend, "step", "step_simulation")
    timers.patch(scene.backend, "save_state", "snapshots")
    timers.patch(scene.backend, "remove_state", "snapshots")
    timers.patch(scene.torso, "contacts", "contact_queries")
    timers.patch(scene.torso, "joint_states", "joint_state_queries")
    timers.patch(scene, "read_skin", "skin_readout")
    timers.patch(scene, "check_health", "health_check")
    timers.patch(session.controller, "update", "controller")
    timers.patch(session.streams, "sample_due", "sensor_streams")
    timers.patch(session, "_ground_truth_row", "ground_truth")
    timers.patch(session, "_commit", "dump_writing")
    timers.patch(session, "_checkpoint", "checkpoints")
    _instrument_writers(session, timers)


def _instrument_kinematic(session, timers: _Timers) -> dict:
    scene = session.scene
    sampler = session.controller
    timers.patch(scene.torso, "probe_joint_configuration", "probe_detect")
    timers.patch(scene.torso, "reset_motors", "set_configuration")
    timers.patch(scene.backend, "detect_collisions", "collision_detection")
    timers.patch(scene.torso, "contact_distances", "contact_queries")
    timers.patch(scene.torso, "contacts", "contact_queries")
    timers.patch(scene, "read_skin", "skin_readout")
    timers.patch(session, "_commit", "dump_writing")
    timers.patch(session, "_checkpoint", "checkpoints")
    if getattr(sampler, "proxies", None) is not None:
        timers.patch(sampler.proxies, "walk", "sweep_bounds")
    _instrument_writers(session, timers, port_writes=True)
    counts = {"checks": 0, "evaluations": 0, "samples": 0, "reasons": defaultdict(int)}
    next_sample = timers.wrap("sweep_logic", sampler.next_sample)

    def counted():
        result = next_sample()
        counts["checks"] += int(result.checks)
        counts["evaluations"] += int(getattr(result, "evaluations", 0))
        counts["samples"] += 1
        counts["reasons"][result.reason] += 1
        return result

    sampler.next_sample = counted
    return counts


def _instrument_writers(session, timers: _Timers, port_writes: bool = False) -> None:
    """The dump and ground-truth writers are created inside `run()`: wrap them once they exist
    (`port_writes`: each port writer's write() too, which the kinematic loop calls directly)."""
    open_dumps = session._open_dumps

    def open_and_instrument() -> None:
        open_dumps()
        for name in ("checkpoint", "close_all"):  # write() is inside _commit already
            timers.patch(session.dumps, name, "dump_writing")
        if port_writes:
            for port in session.dumps:
                timers.patch(session.dumps[port], "write", "dump_writing")
        for name in ("add", "flush"):
            timers.patch(session.groundtruth, name, "ground_truth")

    session._open_dumps = timers.wrap("session_open", open_and_instrument)


# -- the figures ---------------------------------------------------------------------------------
def _folder_bytes(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())


def _session_run(config, instrument: Callable | None = None) -> dict:
    """Construct and run one session in a fresh temp dir; returns timings and the summary."""
    from devrobot.session import BabbleSession

    with tempfile.TemporaryDirectory(prefix="devrobot-bench-") as tmp:
        t0 = time.perf_counter()
        session = BabbleSession(config, Path(tmp) / "run", progress=False)
        setup = time.perf_counter() - t0
        timers = _Timers()
        extra = instrument(session, timers) if instrument is not None else None
        t0 = time.perf_counter()
        summary = session.run()
        wall = time.perf_counter() - t0
        return {
            "session": session,
            "summary": summary,
            "setup_s": setup,
            "wall_s": wall,
            "timers": timers,
            "extra": extra,
            "bytes": _folder_bytes(Path(tmp) / "run"),
        }


def _best_of(config, repeats: int) -> tuple[dict, list[float]]:
    """Run the same session `repeats` times (same seed, same work); the fastest run and every
    run's wall time. Best-of is the figure: slower runs only add other processes' noise."""
    runs = [_session_run(config) for _ in range(max(1, int(repeats)))]
    return min(runs, key=lambda r: r["wall_s"]), [r["wall_s"] for r in runs]


def bench_dynamic(
    sim_seconds: float, seed: int = 0, profile: bool = True, repeats: int = 1
) -> dict:
    """Random-step babbling through `BabbleSession`; RTF, steps/s, blow-ups (+ profile)."""
    from devrobot.config import SessionConfig

    config = SessionConfig(mode="random", seed=seed, duration=float(sim_seconds))
    run, walls = _best_of(config, repeats)
    session, summary, wall = run["session"], run["summary"], run["wall_s"]
    steps = int(session.scene.backend.step_count)
    out = {
        "rtf": summary.sim_time / wall,
        "rtf_runs": [summary.sim_time / w for w in walls],
        "steps_per_s": steps / wall,
        "sim_seconds": float(summary.sim_time),
        "physics_steps": steps,
        "physics_hz": round(1.0 / config.physics.physics_dt, 3),
        "wall_s": wall,
        "setup_s": run["setup_s"],
        "blowups": int(summary.blowups),
        "moves": int(summary.moves),
        "samples_written": int(sum(summary.samples_per_port.values())),
        "touch_samples": {k: int(v) for k, v in summary.touch_samples_per_part.items()},
        "settled_touch_moves": int(summary.settled_touch_moves),
        "output_mb": run["bytes"] / 1e6,
        "config": {
            "seed": seed,
            "skin_mode": config.skin.mode,
            "self_collision": True,
            "hand_joints": config.torso.hand_joints,
            "torso_locked": config.torso.torso_locked,
            "control_dt": config.control_dt,
            "flush_interval": config.flush_interval,
        },
    }
    prof = None
    if profile:
        prun = _session_run(config, _instrument_dynamic)
        prof = prun["timers"].report(prun["wall_s"], PROFILE_CATEGORIES)
        prof["rtf_instrumented"] = prun["summary"].sim_time / prun["wall_s"]
        prof["method"] = (
            "exclusive time.perf_counter wall time per category in a second, instrumented run "
            "of the same session (same seed); 'other' is the rest of session.run()"
        )
    return {"figure": out, "profile": prof}


def bench_kinematic(samples: int, seed: int = 0, profile: bool = True, repeats: int = 1) -> dict:
    """Kinematic sampling through `BabbleSession(mode="kinematic")`; configs/s (+ profile)."""
    from devrobot.config import SessionConfig

    config = SessionConfig(mode="kinematic", seed=seed, samples=int(samples))
    run, walls = _best_of(config, repeats)
    summary, wall = run["summary"], run["wall_s"]
    configs = int(summary.extra.get("configurations", samples))
    out = {
        "configs_per_s": configs / wall,
        "configs_per_s_runs": [configs / w for w in walls],
        "samples": configs,
        "wall_s": wall,
        "setup_s": run["setup_s"],
        "touching_configs": int(summary.settled_touch_moves),
        "output_mb": run["bytes"] / 1e6,
    }
    if profile:
        prun = _session_run(config, _instrument_kinematic)
        prof = prun["timers"].report(prun["wall_s"], KINEMATIC_CATEGORIES)
        counts = prun["extra"]
        n = max(counts["samples"], 1)
        prof["configs_per_s_instrumented"] = configs / prun["wall_s"]
        prof["collision_checks_per_sample"] = counts["checks"] / n
        prof["bound_evaluations_per_sample"] = counts["evaluations"] / n
        prof["us_per_collision_check"] = (
            1e6 * prun["wall_s"] / counts["checks"] if counts["checks"] else None
        )
        prof["stop_reasons"] = dict(counts["reasons"])
        out["profile"] = prof
    return out


def _cli_run(checkout: Path, hand_joints: str, samples: int, seed: int, cpu: int | None,
             out: Path) -> tuple[float, float]:  # fmt: skip
    """(wall s, CPU s) of `python -m devrobot.cli babble --mode kinematic` in `checkout` (its
    code on PYTHONPATH), a fresh interpreter pinned to `cpu`; the run's folder is `out`."""
    import resource
    import subprocess
    import sys

    command = [sys.executable, "-m", "devrobot.cli", "babble", "--mode", "kinematic",
               "--samples", str(samples), "--seed", str(seed), "--hand-joints", hand_joints,
               "--out", str(out), "--no-progress"]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(checkout)}

    def pin() -> None:
        if cpu is not None and hasattr(os, "sched_setaffinity"):
            allowed = sorted(os.sched_getaffinity(0))
            os.sched_setaffinity(0, {cpu if cpu in allowed else allowed[0]})

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(command, cwd=checkout, env=env, capture_output=True, text=True,
                          preexec_fn=pin, timeout=3600)  # fmt: skip
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} (in {checkout}) failed:\n{proc.stderr[-2000:]}")
    cpu_s = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu_s


def bench_kinematic_cli(
    checkout: Path | None = None,
    hands: tuple[str, ...] = CLI_HANDS,
    samples: tuple[int, int] = FULL["cli_samples"],
    seed: int = 1,
    cpu: int | None = 0,
    repeats: int = 1,
) -> dict:
    """Labelled configurations per second end to end through the CLI, start-up excluded:
    (n_big - n_small) / (T(n_big) - T(n_small)) of `devrobot babble --mode kinematic` runs
    (fresh interpreters, dumps + ground truth + checkpoints written), per `hands` setting
    (`[torso] hand_joints`), wall clock and CPU time; each time the fastest of `repeats`.
    The big run's summary gives the touch counts (what the labels look like)."""
    checkout = Path(checkout) if checkout is not None else Path(__file__).resolve().parents[2]
    small, big = (int(n) for n in samples)
    if not 0 < small < big:
        raise ValueError(f"cli samples must be 0 < small < big, got {samples}")
    out: dict[str, Any] = {"checkout": str(checkout), "samples": [small, big], "seed": seed}
    with tempfile.TemporaryDirectory(prefix="devrobot-bench-cli-") as tmp:
        for hand in hands:
            runs = {small: [], big: []}
            summary = {}
            for _ in range(max(1, int(repeats))):
                for n in (small, big):
                    folder = Path(tmp) / f"{hand}-{n}"
                    runs[n].append(_cli_run(checkout, hand, n, seed, cpu, folder))
                    if n == big:
                        summary = json.loads((folder / "summary.json").read_text())
                    shutil.rmtree(folder)
            wall = min(w for w, _ in runs[big]) - min(w for w, _ in runs[small])
            cpu_s = min(c for _, c in runs[big]) - min(c for _, c in runs[small])
            out[hand] = {
                "configs_per_s": (big - small) / wall,
                "configs_per_cpu_s": (big - small) / cpu_s,
                "wall_s": {str(n): [w for w, _ in runs[n]] for n in runs},
                "cpu_s": {str(n): [c for _, c in runs[n]] for n in runs},
                "touch_samples_per_part": summary.get("touch_samples_per_part"),
                "touching_configs": summary.get("settled_touch_moves"),
            }
    return out


def _median_us(fn: Callable[[], Any], n: int, warmup: int = 20) -> tuple[float, float]:
    for _ in range(warmup):
        fn()
    times = []
    clock = time.perf_counter
    for _ in range(n):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    times.sort()
    return 1e6 * statistics.median(times), 1e6 * times[min(len(times) - 1, int(0.9 * len(times)))]


def _contact_summary(scene) -> dict:
    contacts = scene.torso.contacts()
    skin = scene.skin
    on_skin = 0
    for i in range(len(contacts)):
        a = contacts.body_a[i] == scene.torso.body and int(contacts.link_a[i]) in skin.link_taxels
        b = contacts.body_b[i] == scene.torso.body and int(contacts.link_b[i]) in skin.link_taxels
        on_skin += bool(a or b)
    reading = skin.read(contacts)
    return {
        "contact_points": len(contacts),
        "skin_contact_points": on_skin,
        "part_pairs": sorted(f"{a}|{b}" for a, b in reading.touched_part_pairs),
        "chips_active": {p: int(v.sum()) for p, v in reading.chips_touched.items()},
        "max_penetration_mm": 1000.0 * scene.max_penetration(),
    }


def bench_skin(reads: int, seed: int = 0) -> dict:
    """Median `Skin.read(Torso.contacts())` time at rest and with several contacts."""
    from devrobot.sim.scene import SelfTouchScene

    out: dict[str, Any] = {"reads": int(reads)}
    scene = SelfTouchScene(skin_rng=np.random.default_rng(seed))
    try:
        backend, torso, skin = scene.backend, scene.torso, scene.skin
        backend.step(int(round(REST_SETTLE_S / backend.physics_dt)))
        rest = _contact_summary(scene)
        med, p90 = _median_us(lambda: skin.read(torso.contacts()), reads)
        out["read_us_no_contact"] = med
        out["read_us_no_contact_p90"] = p90
        out["rest_contact_points"] = rest["contact_points"]

        target = torso.rest_motors_deg.copy()
        for side, offset in (("left", 3), ("right", 19)):
            values = CONTACT_POSE[side]
            target[offset : offset + len(values)] = values
        torso.set_position_targets(target, max_velocity_deg=60.0)
        backend.step(int(round(CONTACT_DRIVE_S / backend.physics_dt)))
        touch = _contact_summary(scene)
        med, p90 = _median_us(lambda: skin.read(torso.contacts()), reads)
        out["read_us_contacts"] = med
        out["read_us_contacts_p90"] = p90
        out.update(touch)
        out["contact_pose_deg"] = {k: list(v) for k, v in CONTACT_POSE.items()}
        out["skin_mode"] = skin.config.mode
    finally:
        scene.close()
    return out


# -- the whole benchmark -------------------------------------------------------------------------
def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        f = float(value)
        return round(f, 6) if math.isfinite(f) else None
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def run_sim_bench(
    quick: bool = False,
    *,
    sim_seconds: float | None = None,
    samples: int | None = None,
    skin_reads: int | None = None,
    repeats: int | None = None,
    seed: int = 0,
    cpu: int | None = 0,
    profile: bool = True,
    cli: bool = True,
    cli_samples: tuple[int, int] | None = None,
) -> dict:
    """Measure the three simulator figures on one core; a JSON-ready dict (see module doc).

    Sizes default to FULL (60 s simulated, 3000 configurations, 2000 skin reads, best of 3
    runs) or QUICK (10 s, 500, 500, 1 run); `sim_seconds`, `samples`, `skin_reads`, `repeats`
    override them. The dynamic and kinematic figures are the fastest of `repeats` identical
    runs (all runs are reported). `cpu`: the core to pin to (None: do
    not pin). The process's affinity is restored afterwards.
    """
    sizes = with_sizes(QUICK if quick else FULL, sim_seconds=sim_seconds, samples=samples,
                       skin_reads=skin_reads, repeats=repeats)  # fmt: skip
    started = time.perf_counter()
    with pinned_to_cpu(cpu) as pin:
        n = int(sizes["repeats"])
        load = os.getloadavg() if hasattr(os, "getloadavg") else None
        dynamic = bench_dynamic(sizes["sim_seconds"], seed=seed, profile=profile, repeats=n)
        kinematic = bench_kinematic(int(sizes["samples"]), seed=seed, profile=profile, repeats=n)
        skin = bench_skin(int(sizes["skin_reads"]), seed=seed)
    kinematic_cli = None
    if cli:  # fresh interpreters, pinned to the same core
        kinematic_cli = bench_kinematic_cli(
            samples=tuple(cli_samples or sizes["cli_samples"]), cpu=pin["pinned_cpu"],
            repeats=n,
        )  # fmt: skip
    fig = dynamic["figure"]
    met = {
        "dynamic_rtf": fig["rtf"] >= TARGETS["dynamic_rtf"],
        "kinematic_configs_per_s": kinematic["configs_per_s"] >= TARGETS["kinematic_configs_per_s"],
        "skin_read_us_no_contact": skin["read_us_no_contact"] <= TARGETS["skin_read_us_no_contact"],
        "skin_read_us_contacts": skin["read_us_contacts"] <= TARGETS["skin_read_us_contacts"],
        "kinematic_cli_configs_per_s": None
        if kinematic_cli is None
        else all(
            kinematic_cli[hand]["configs_per_s"] >= TARGETS["kinematic_cli_configs_per_s"]
            for hand in CLI_HANDS
        ),
    }
    result = {
        "dynamic": fig,
        "kinematic": kinematic,
        "kinematic_cli": kinematic_cli,
        "skin": skin,
        "profile": dynamic["profile"],
        "machine": {
            **machine_info(),
            **pin,
            "one_core": pin["pinned_cpu"] is not None,
            "load_average_at_start": list(load) if load else None,
        },
        "targets": dict(TARGETS),
        "met": met,
        "sizes": {"quick": quick, **sizes, "seed": seed},
        "bench_wall_s": time.perf_counter() - started,
    }
    return _jsonable(result)


# -- the table -----------------------------------------------------------------------------------
def _yes(flag: bool | None) -> str:
    return "yes" if flag else "NO"


def _profile_lines(profile: dict | None, title: str) -> list[str]:
    if not profile:
        return []
    lines = [title]
    fractions = profile["fractions"]
    calls = profile.get("calls", {})
    seconds = profile.get("seconds", {})
    for name, frac in sorted(fractions.items(), key=lambda kv: -kv[1]):
        extra = ""
        if name in calls and calls[name]:
            extra = f"{calls[name]:>8,} calls  {1e6 * seconds[name] / calls[name]:8.1f} us/call"
        lines.append(f"  {name:<22} {100 * frac:5.1f} %   {extra}")
    return lines


def format_bench(result: dict) -> str:
    """A readable table: figure, measured, target, met; then the profiles and the machine."""
    d, k, s = result["dynamic"], result["kinematic"], result["skin"]
    t, met = result["targets"], result["met"]
    rows = [
        ("dynamic babbling RTF (240 Hz, skin + self-collision)", f"{d['rtf']:.1f} x",
         f">= {t['dynamic_rtf']:g} x", _yes(met["dynamic_rtf"])),
        ("dynamic babbling physics steps/s", f"{d['steps_per_s']:,.0f}",
         f">= {t['dynamic_rtf'] * d['physics_hz']:,.0f}", _yes(met["dynamic_rtf"])),
        ("kinematic sampling configs/s", f"{k['configs_per_s']:,.0f}",
         f">= {t['kinematic_configs_per_s']:,.0f}", _yes(met["kinematic_configs_per_s"])),
    ]  # fmt: skip
    cli = result.get("kinematic_cli")
    for hand in CLI_HANDS if cli else ():
        rate, target = cli[hand]["configs_per_s"], t["kinematic_cli_configs_per_s"]
        rows.append((f"kinematic configs/s through the CLI, hand_joints={hand}", f"{rate:,.0f}",
                     f">= {target:,.0f}", _yes(rate >= target)))  # fmt: skip
    rows += [
        ("skin read, no contact (us, median)", f"{s['read_us_no_contact']:.1f}",
         f"<= {t['skin_read_us_no_contact']:g}", _yes(met["skin_read_us_no_contact"])),
        (f"skin read, {s['contact_points']} contact points (us, median)",
         f"{s['read_us_contacts']:.1f}", f"<= {t['skin_read_us_contacts']:g}",
         _yes(met["skin_read_us_contacts"])),
    ]  # fmt: skip
    w = max(len(r[0]) for r in rows)
    lines = [f"{'figure':<{w}}  {'measured':>12}  {'target':>10}  met", "-" * (w + 32)]
    lines += [f"{a:<{w}}  {b:>12}  {c:>10}  {e}" for a, b, c, e in rows]
    lines.append("")
    lines.append(
        f"dynamic: {d['sim_seconds']:.1f} s simulated ({d['physics_steps']:,} steps) in "
        f"{d['wall_s']:.2f} s wall, {d['blowups']} blow-ups, {d['moves']} moves, "
        f"{d['samples_written']:,} port samples, {d['output_mb']:.1f} MB written"
    )
    lines.append(
        f"kinematic: {k['samples']:,} configurations in {k['wall_s']:.2f} s wall, "
        f"{k['touching_configs']:,} with touch"
    )
    if len(d.get("rtf_runs", [])) > 1:
        lines.append(
            f"best of {len(d['rtf_runs'])} runs: RTF "
            f"{' / '.join(f'{v:.1f}' for v in d['rtf_runs'])}; configs/s "
            f"{' / '.join(f'{v:,.0f}' for v in k['configs_per_s_runs'])}"
        )
    lines.append(
        f"skin: at rest {s['rest_contact_points']} contact points; contact pose "
        f"{s['contact_points']} points ({s['skin_contact_points']} on skin), pairs "
        f"{', '.join(s['part_pairs']) or '-'}; p90 {s['read_us_no_contact_p90']:.1f} / "
        f"{s['read_us_contacts_p90']:.1f} us"
    )
    prof = result.get("profile")
    if prof:
        lines.append("")
        lines += _profile_lines(
            prof, f"profile of the dynamic run (instrumented: wall {prof['wall_s']:.2f} s, "
            f"RTF {prof['rtf_instrumented']:.1f}):"
        )  # fmt: skip
    kprof = k.get("profile")
    if kprof:
        lines.append("")
        lines += _profile_lines(
            kprof, f"profile of the kinematic run (instrumented: wall {kprof['wall_s']:.2f} s, "
            f"{kprof['collision_checks_per_sample']:.1f} collision checks per configuration):"
        )  # fmt: skip
    m = result["machine"]
    pin = f"pinned to CPU {m['pinned_cpu']}" if m.get("one_core") else "NOT pinned"
    lines.append("")
    lines.append(
        f"machine: {m['cpu_model']} ({m['cpu_count']} CPUs, {pin}, {m['threads_pinned']} "
        f"threads); Python {m['python']}, pybullet {m['pybullet']}, numpy {m['numpy']}"
    )
    return "\n".join(lines)
