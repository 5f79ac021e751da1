"""Haptic explorations with the Lucs Haptic Hand II, recorded, and their dataset (seed 000 §6).

`explore(objects, explorations, seed, out)` records `explorations` explorations of each object,
one haptic session each (`devrobot.haptic_session`, 9 grasps by default) in
`<out>/<object>-<k>/`; each exploration's seed is drawn from
`SeedSequence([seed, crc32(object), k])`, so a recording does not depend on `workers`, on the
other objects of the call, or on the order they run in; a folder that holds a finished
exploration is kept, a killed one is resumed (its config must be the same).

`build_haptic_dataset(runs, out)` turns recorded explorations into a haptic dataset (`kind:
"haptic"` in card.json; `devrobot.io.dataset_files.read_dataset` reads it): one row per
completed grasp, at the control step that ends the grasp's hold (the ground truth's
`record.grasp_end`), with the dumps' latest messages at or before it (their tx stamps): the 6
finger joints (`joint:<segment>`, deg, from the motors port: a position servo's angle is its
joint's) and the 45 sensors (`pressure:<sensor>`, counts), plus the Commander's `height`
index, `lift_m` and `wrist_deg` of the grasp. Explorations are numbered anew in the dataset
(`exploration`, unique; `session` = the run's index in name order) and split whole into
train / val / test. No pybullet in the dataset half.
"""

from __future__ import annotations

import json
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from devrobot.config import HapticSessionConfig
from devrobot.recording import check_same_session, run_or_resume

HAPTIC_KIND = "haptic"
SHAPE_NAMES = {"sphere": "sphere", "box": "block", "cylinder": "cylinder"}
MAX_SAMPLE_AGE = 0.25  # s: a port's latest message older than this at a grasp's end drops it
STAMP_TOLERANCE = 1e-5  # s: the dumps' stamps are rounded to microseconds

__all__ = [
    "HapticBuildResult",
    "build_haptic",
    "build_haptic_dataset",
    "exploration_seed",
    "explore",
    "find_haptic_runs",
]


# --- recording ----------------------------------------------------------------------------------
def exploration_seed(seed: int, object_name: str, k: int) -> int:
    """The session seed of exploration `k` of `object_name` in a run seeded `seed`."""
    sequence = np.random.SeedSequence([int(seed), zlib.crc32(object_name.encode()), int(k)])
    return int(sequence.generate_state(1, np.uint32)[0])


def _plan(objects: Sequence[str], explorations: int, seed: int, out: Path,
          config: HapticSessionConfig) -> list[tuple[HapticSessionConfig, Path]]:  # fmt: skip
    return [
        (
            replace(
                config,
                object=name,
                seed=exploration_seed(seed, name, k),
                explorations=1,
                exploration0=k,
            ),
            out / f"{name}-{k:02d}",
        )  # fmt: skip
        for name in objects
        for k in range(explorations)
    ]


def _record_one(job: tuple[HapticSessionConfig, Path]) -> dict[str, Any]:
    """Record (or resume, or keep) one session; its summary as a dict (a module-level
    function: `map_calls` ships it to worker processes)."""
    from devrobot.haptic_session import HapticSession

    return run_or_resume(HapticSession, *job)


def explore(
    objects: list[str],
    explorations: int,
    seed: int,
    out: Path,
    *,
    workers: int = 1,
    progress: bool = False,
    config: HapticSessionConfig | None = None,
) -> list[Path]:
    """Record `explorations` explorations of each of `objects` under `out` (see the module
    docstring); returns the run folders, objects in the given order, explorations in order.
    Unknown objects, a bad count or a folder of another recording are errors before anything
    is written. `config`: the session settings (default `HapticSessionConfig()`)."""
    from devrobot.sim.objects import object_spec

    if not objects:
        raise ValueError("explore: no objects given")
    for name in objects:
        object_spec(name)  # ValueError naming the known objects
    if len(set(objects)) != len(objects):
        raise ValueError(f"explore: objects listed twice: {sorted(objects)}")
    if explorations < 1 or workers < 1:
        raise ValueError(f"explorations and workers must be >= 1, got {explorations}, {workers}")
    out = Path(out)
    jobs = _plan(objects, explorations, seed, out, config or HapticSessionConfig())
    for job_config, run in jobs:
        check_same_session(run, job_config, "exploration")
    out.mkdir(parents=True, exist_ok=True)
    if workers == 1:
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=len(jobs), unit="exploration", dynamic_ncols=True)
        try:
            for job in jobs:
                _record_one(job)
                if bar is not None:
                    bar.update(1)
        finally:
            if bar is not None:
                bar.close()
    else:  # one progress line per finished exploration
        from devrobot.scale.executors import stderr_progress
        from devrobot.scale.mapping import map_calls

        map_calls(_record_one, jobs, workers=workers,
                  progress=stderr_progress if progress else None)  # fmt: skip
    return [run for _, run in jobs]


def explore_summary(runs: list[Path], wall_s: float) -> str:
    """One line on recorded explorations (from their summary.json files)."""
    summaries = [json.loads((run / "summary.json").read_text()) for run in runs]
    objects = sorted({s["object"] for s in summaries})
    sim = sum(s["sim_time"] for s in summaries)
    grasps = sum(s["grasps_completed"] for s in summaries)
    busy = sum(s["wall_time"] for s in summaries)
    rtf = sim / busy if busy > 0 else float("inf")
    out = runs[0].parent if runs else Path(".")
    return (
        f"haptic explore: {len(runs)} exploration(s) of {len(objects)} object(s) "
        f"({', '.join(objects)}), {grasps} grasps completed, "
        f"{sum(s['blowups'] for s in summaries)} blow-ups; {sim:.1f} s simulated, "
        f"{busy:.1f} s of recording (RTF {rtf:.1f} per exploration), wall {wall_s:.1f} s "
        f"-> {out}"
    )


# --- the dataset --------------------------------------------------------------------------------
def _is_haptic_run(folder: Path) -> bool:
    try:
        meta = json.loads((folder / "groundtruth" / "meta.json").read_text())
        saved = json.loads((folder / "config.json").read_text())
    except (OSError, ValueError):
        return False
    return meta.get("hand") == "lucs" and "commander" in saved.get("config", {})


def find_haptic_runs(path: str | Path) -> list[Path]:
    """`path` itself if it is a haptic recording, else its sub-folders that are (by name);
    FileNotFoundError naming `path` if there is none."""
    path = Path(path)
    if _is_haptic_run(path):
        return [path]
    runs = sorted(p for p in path.iterdir() if p.is_dir() and _is_haptic_run(p)) if (
        path.is_dir()
    ) else []  # fmt: skip
    if not runs:
        raise FileNotFoundError(
            f"{path}: no haptic recording here (a folder written by `devrobot haptic explore` "
            "for one exploration, with config.json and groundtruth/, or a folder of them)"
        )
    return runs


@dataclass
class HapticBuildResult:
    """What a haptic build wrote."""

    path: Path
    card: dict

    def line(self) -> str:
        c = self.card
        s = c["splits"]
        rejected = sum(sum(k.values()) for k in c["rejected"].values())
        return (
            f"haptic dataset: {c['grasps']:,} grasps from {c['explorations']} exploration(s) of "
            f"{len(c['per_object'])} object(s), train/val/test {s['train']}/{s['val']}/"
            f"{s['test']} grasps by exploration, {c['dropped_grasps']} grasps dropped, "
            f"{rejected} rejected dump lines -> {self.path}"
        )


def _run_rows(run: Path, session: int, strict: bool) -> tuple[pd.DataFrame, dict, dict, int]:
    """The grasps of one run: (rows, rejected counts per dump file, first rejected line per
    kind, grasps dropped for want of a recent message)."""
    from devrobot.data.grasp_dataset import latest_at_or_before
    from devrobot.io.dump_reader import find_port_dumps
    from devrobot.io.groundtruth import read_groundtruth
    from devrobot.pipeline.datasets import _port_stream
    from devrobot.sim.objects import object_spec

    saved = json.loads((run / "config.json").read_text())
    cfg = saved["config"]
    epoch, seed = float(cfg["ports"]["epoch_offset"]), int(saved["seed"])
    gt = read_groundtruth(run)
    meta = gt["meta"]
    folders = find_port_dumps(run)
    streams, rejected, first = {}, {}, {}
    for name in ("pressure", "motors"):
        port = meta["ports"][name]
        if port not in folders:
            raise FileNotFoundError(f"{run}: no dump of port {port} ({name}); found "
                                    f"{sorted(folders)}")  # fmt: skip
        streams[name], report = _port_stream(folders[port], port, strict)
        counts = {kind: int(n) for kind, n in report.counts.items() if n}
        rejected[str(report.source)] = counts
        first[str(report.source)] = {
            kind: [int(report.first_line[kind]), str(report.first_message[kind])] for kind in counts
        }
    ends = np.flatnonzero(np.asarray(gt["record.grasp_end"], dtype=bool))
    times = epoch + np.asarray(gt["time"], dtype=np.float64)[ends]
    picked, fresh = {}, np.ones(len(ends), dtype=bool)
    for name, stream in streams.items():
        order = np.argsort(stream.stamps, kind="stable")
        index, age = latest_at_or_before(stream.stamps[order], times, STAMP_TOLERANCE)
        fresh &= (index >= 0) & (age <= MAX_SAMPLE_AGE)
        picked[name] = stream.values[order][np.maximum(index, 0)]
    name = str(cfg["object"])
    servos, pads = list(meta["servos"]), list(meta["pads"])
    segments = [s for s in servos if s not in ("lift", "wrist")]
    frame = pd.DataFrame(
        {
            "exploration": np.asarray(gt["record.exploration"], dtype=np.int64)[ends],
            "session": np.full(len(ends), session, dtype=np.int64),
            "seed": np.full(len(ends), seed, dtype=np.int64),
            "object": pd.array([name] * len(ends), dtype="str"),
            "shape": pd.array([SHAPE_NAMES[object_spec(name).shape]] * len(ends), dtype="str"),
            "grasp": np.asarray(gt["record.grasp"], dtype=np.int64)[ends],
            "height": np.asarray(gt["record.height"], dtype=np.int64)[ends],
            "lift_m": np.asarray(gt["record.lift_m"], dtype=np.float64)[ends],
            "wrist_deg": np.asarray(gt["record.wrist_deg"], dtype=np.float64)[ends],
            **{f"joint:{s}": picked["motors"][:, servos.index(s)].astype(np.float64)
               for s in segments},
            **{f"pressure:{p}": picked["pressure"][:, k].astype(np.float64)
               for k, p in enumerate(pads)},
        }
    )  # fmt: skip
    return frame[fresh].reset_index(drop=True), rejected, first, int((~fresh).sum())


def build_haptic(
    runs: list[Path] | Path,
    out: Path,
    *,
    seed: int = 0,
    test_fraction: float = 0.2,
    val_fraction: float = 0.2,
    strict: bool = False,
    overwrite: bool = False,
) -> HapticBuildResult:
    """`build_haptic_dataset` with the card and options (see the module docstring): `runs` a
    list of run folders, or a folder (one run or a folder of runs); `strict`: a bad dump line
    is a DumpFormatError naming file and line, otherwise counted in the card."""
    from devrobot.data.dataset import software_versions
    from devrobot.data.preprocess import train_val_test_split
    from devrobot.io.dataset_files import (
        HAPTIC_SCHEMA_VERSION,
        SPLITS,
        read_dataset,
        source_hashes,
        write_dataset,
    )
    from devrobot.rng import make_rngs

    folders = find_haptic_runs(runs) if isinstance(runs, (str, Path)) else [Path(r) for r in runs]
    if not folders:
        raise FileNotFoundError("build_haptic_dataset: no run folders given")
    for run in folders:
        if not _is_haptic_run(run):
            raise FileNotFoundError(f"{run}: not a haptic recording (see find_haptic_runs)")
    frames, rejected, first, dropped = [], {}, {}, 0
    for session, run in enumerate(folders):
        frame, bad, first_bad, lost = _run_rows(run, session, strict)
        frames.append(frame)
        rejected.update(bad)
        first.update(first_bad)
        dropped += lost
    frame = pd.concat(frames, ignore_index=True)
    if len(frame) == 0:
        raise ValueError(f"{folders[0].parent}: no completed grasp in these recordings")
    keys = frame["session"].to_numpy() * 1_000_000 + frame["exploration"].to_numpy()
    frame["exploration"] = np.unique(keys, return_inverse=True)[1].astype(np.int64).reshape(-1)
    rng = make_rngs(seed)["split"]
    split = train_val_test_split(len(frame), test_fraction, val_fraction, rng,
                                 groups=frame["exploration"].to_numpy())  # fmt: skip
    frame["split"] = pd.array(split.tolist(), dtype="str")
    per_split_expl = {
        s: int(frame.loc[frame["split"] == s, "exploration"].nunique()) for s in SPLITS
    }
    card = {
        "kind": HAPTIC_KIND,
        "schema_version": HAPTIC_SCHEMA_VERSION,
        "hand": "lucs",
        "seed": int(seed),
        "samples": len(frame),
        "grasps": len(frame),
        "explorations": int(frame["exploration"].nunique()),
        "sessions": len(folders),
        "dropped_grasps": dropped,
        "max_sample_age_s": MAX_SAMPLE_AGE,
        "per_object": {str(k): int(v) for k, v in frame.groupby("object").size().items()},
        "explorations_per_object": {
            str(k): int(v) for k, v in frame.groupby("object")["exploration"].nunique().items()
        },
        "grasps_per_exploration": {
            str(k): int(v) for k, v in frame.groupby("exploration").size().items()
        },
        "per_shape": {str(k): int(v) for k, v in frame.groupby("shape").size().items()},
        "splits": {s: int((frame["split"] == s).sum()) for s in SPLITS},
        "split": {"by": "exploration", "explorations": per_split_expl,
                  "test_fraction": test_fraction, "val_fraction": val_fraction},
        "rejected": rejected,
        "rejected_first": first,
        "runs": [str(r) for r in folders],
    }  # fmt: skip
    sources = {}
    for run in folders:
        from devrobot.io.dump_reader import find_port_dumps

        for port, folder in find_port_dumps(run).items():
            sources[f"{run.name}:{port}"] = folder
    build = {
        "kind": HAPTIC_KIND,
        "schema_version": HAPTIC_SCHEMA_VERSION,
        "seed": int(seed),
        "sources": source_hashes(sources),
        "software": software_versions(),
    }
    written = write_dataset(out, frame, card=card, build=build, card_markdown=format_card(card),
                            overwrite=overwrite, kind=HAPTIC_KIND)  # fmt: skip
    return HapticBuildResult(written, read_dataset(written).card)


def build_haptic_dataset(runs: list[Path] | Path, out: Path, *, seed: int = 0) -> Path:
    """The haptic dataset of recorded explorations (see the module docstring); returns `out`.
    `seed`: the split's seed (`make_rngs(seed)["split"]`)."""
    return build_haptic(runs, Path(out), seed=seed).path


def format_card(card: dict) -> str:
    """The haptic dataset's card as Markdown."""
    from devrobot.io.dataset_files import rejected_lines_section

    s = card["splits"]
    lines = [
        "# Dataset card: haptic explorations (Lucs Haptic Hand II)",
        "",
        f"Schema version {card['schema_version']} (haptic), split seed {card['seed']}; one row "
        "per completed grasp (the end of its hold), each port's latest message at or before it.",
        "",
        "| quantity | value |",
        "| --- | --- |",
        f"| grasps | {card['grasps']} |",
        f"| explorations | {card['explorations']} |",
        f"| sessions (run folders) | {card['sessions']} |",
        f"| grasps dropped (a port's message older than {card['max_sample_age_s']:g} s) | "
        f"{card['dropped_grasps']} |",
        f"| train / val / test grasps | {s['train']} / {s['val']} / {s['test']} |",
        f"| train / val / test explorations | {card['split']['explorations']['train']} / "
        f"{card['split']['explorations']['val']} / {card['split']['explorations']['test']} |",
        "",
        "## Per object",
        "",
        "| object | explorations | grasps |",
        "| --- | --- | --- |",
        *(f"| {name} | {card['explorations_per_object'][name]} | {n} |"
          for name, n in card["per_object"].items()),
        "",
        "## Grasps per exploration",
        "",
        "| exploration | grasps |",
        "| --- | --- |",
        *(f"| {e} | {n} |" for e, n in card["grasps_per_exploration"].items()),
        "",
    ]  # fmt: skip
    lines += rejected_lines_section(card)
    return "\n".join(lines) + "\n"
