"""Grasp learning on the physical tendon hand: before / after learning over objects x seeds.

Runs `devrobot.pipeline.grasp.map_trials` on the hand-designed network (`default_spec`) with
learning on and off (learning rate 0: the "before learning" baseline of exploration alone),
the config defaults of `GraspSchedule` and `ActuationSettings`, and prints per object: the
share of successful holds (tilt 30 deg for 2 s, object moved <= 2 cm in the palm frame, >= 3
fingers on it), the mean finger force during the hold (N), and the Fig. 8 shares of randomly
firing motor neurons at the start, before removal and after removal (10-cycle windows,
`devrobot.pipeline.grasp.SHARE_WINDOW`), plus the self-firing share before removal.

    python experiments/grasp_tuning.py                      # 5 objects x seeds 1-10, on + off
    python experiments/grasp_tuning.py --heldout            # held-out objects x seeds 201-210
    python experiments/grasp_tuning.py --objects sphere-60 --seeds 1 2 --modes on
    python experiments/grasp_tuning.py --out experiments/results/grasp_tuning.json

Tune on the experiment's objects and seeds only; `--heldout` is the final check (never tune on
it). One 300-cycle trial takes about 1.5-3 s of one core; the default run is 100 trials on 2
workers.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from dataclasses import asdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this checkout's devrobot, not an installed one

import numpy as np  # noqa: E402

from devrobot.config import GraspExperimentConfig  # noqa: E402
from devrobot.pipeline.grasp import Trial, map_trials  # noqa: E402

COLUMNS = (
    ("success", "success"),
    ("hold_force", "force N"),
    ("firing.random_share_start", "rand start"),
    ("firing.random_share_before_removal", "rand before"),
    ("firing.random_share_after_removal", "rand after"),
    ("firing.self_share_before_removal", "self before"),
)


def run(objects, seeds, modes, workers: int) -> dict[str, list[dict]]:
    """{mode: trial results} for learning "on" / "off" over objects x seeds."""
    config = GraspExperimentConfig()
    out = {}
    for mode in modes:
        trials = [
            Trial(obj, seed, None, config.schedule, config.actuation, learning=mode == "on")
            for obj in objects
            for seed in seeds
        ]
        out[mode] = map_trials(trials, workers)
    return out


def summary(results: list[dict], objects) -> dict[str, dict[str, float]]:
    """Mean of every column per object and over all trials ("all")."""
    table = {}
    for name in [*objects, "all"]:
        rows = [r for r in results if name == "all" or r["object"] == name]
        table[name] = {key: float(np.mean([r[key] for r in rows])) for key, _ in COLUMNS}
        table[name]["trials"] = len(rows)
    return table


def format_table(tables: dict[str, dict]) -> str:
    lines = []
    head = f"{'learning':8s} {'object':16s} " + " ".join(f"{label:>11s}" for _, label in COLUMNS)
    lines.append(head)
    for mode, table in tables.items():
        for name, row in table.items():
            cells = " ".join(f"{row[key]:11.3f}" for key, _ in COLUMNS)
            lines.append(f"{mode:8s} {name:16s} {cells}")
    return "\n".join(lines)


def main(argv=None) -> int:
    config = GraspExperimentConfig()
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--objects", nargs="+", default=None)
    p.add_argument("--seeds", nargs="+", type=int, default=None)
    p.add_argument("--heldout", action="store_true", help="held-out objects and seeds")
    p.add_argument("--modes", nargs="+", choices=("on", "off"), default=["on", "off"])
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", type=Path, default=None, help="write the tables and trials (JSON)")
    a = p.parse_args(argv)
    objects = a.objects or list(config.heldout_objects if a.heldout else config.objects)
    seeds = a.seeds or list(config.heldout_seeds if a.heldout else config.seeds)
    started = time.perf_counter()
    results = run(objects, seeds, a.modes, a.workers)
    wall = time.perf_counter() - started
    tables = {mode: summary(r, objects) for mode, r in results.items()}
    print(format_table(tables))
    n = sum(len(r) for r in results.values())
    print(f"{n} trials on {a.workers} workers in {wall:.0f} s ({wall * a.workers / n:.1f} s per "
          f"trial and worker)")  # fmt: skip
    for mode, r in results.items():
        fails = [f"{x['object']}/{x['seed']}" for x in r if not x["success"]]
        print(f"learning {mode}: {len(fails)} failed: {' '.join(fails)}")
    if a.out:
        a.out.parent.mkdir(parents=True, exist_ok=True)
        a.out.write_text(
            json.dumps(
                {
                    "command": "python experiments/grasp_tuning.py "
                    + " ".join(argv or sys.argv[1:]),
                    "objects": objects,
                    "seeds": seeds,
                    "actuation": asdict(config.actuation),
                    "tables": tables,
                    "trials": results,
                    "wall_s": wall,
                    "workers": a.workers,
                    "machine": platform.processor() or platform.machine(),
                },
                indent=1,
            )
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
