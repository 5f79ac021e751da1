"""Cog's hand (Hands, part 4), the Python API: recorded trials, the cog dataset, and the
unrecorded grasp trial the learning loop runs.

    record_hardness(objects, trials, seed, out, *, workers=1, progress=False) -> [out]
    record_slips(object, slips, seed, out, *, workers=1, progress=False) -> [out]
    record_grasps(objects, actions, trials, seed, out, ...) -> [out]
    build_cog_dataset(runs, out, *, seed=0) -> Path          (`dataset build --kind cog`)
    grasp_trial(object, action, seed) -> CogTrace             (in memory, not recorded)

A recording (`devrobot.cog_session`) is one folder of yarpdatadumper dumps + sidecar; running
the same call again on the same `out` resumes it after its last whole trial (a finished one
is left as it is). The columns of `CogTrace.columns` are the dataset's
(`devrobot.data.cog_dataset`): pot:<motor>, current:<motor>, fsr:<sensor>, strip:<k>, slip,
object_disp_m; `GRASP_ACTIONS` documents the 8 candidate grasps.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from devrobot.cog_session import (
    GROUNDTRUTH_DIR,
    SAMPLES_FILE,
    CogSession,
    CogSummary,
    check_objects,
    read_session,
)
from devrobot.cog_trials import GRASP_ACTIONS, SAMPLE_PERIOD, SLIP_THRESHOLD_M, CogTrace
from devrobot.cog_trials import grasp_trial as _grasp_trial
from devrobot.config import CogSessionConfig
from devrobot.data.cog_dataset import (
    PORT_COLUMNS,
    PORTS,
    CogDatasetConfig,
    assign_cog_splits,
    format_cog_card,
    make_cog_card,
    session_frame,
)

__all__ = [
    "GRASP_ACTIONS",
    "SAMPLE_PERIOD",
    "SLIP_THRESHOLD_M",
    "CogTrace",
    "build_cog_dataset",
    "find_cog_runs",
    "grasp_trial",
    "record_grasps",
    "record_hardness",
    "record_slips",
]


def _record(config: CogSessionConfig, out, workers: int, progress: bool) -> list[Path]:
    summary = record_session(config, out, workers=workers, progress=progress)
    return [Path(summary.out_dir)]


def record_session(config: CogSessionConfig, out, *, workers: int = 1,
                   progress: bool = False) -> CogSummary:  # fmt: skip
    """Record (or resume) the trials of `config` in `out`; returns its summary."""
    return CogSession(config, out, workers=workers, progress=progress).run()


def record_hardness(objects: list[str], trials: int, seed: int, out: Path, *, workers: int = 1,
                    progress: bool = False, finger: str = "middle") -> list[Path]:  # fmt: skip
    """Curl `finger` `trials` times around each of `objects` (3 s fold, 2 s hold, 3 s
    straighten); one recording in `out`. Unknown objects are refused before anything is
    written."""
    check_objects(objects)
    config = CogSessionConfig(kind="hardness", objects=tuple(objects), trials=int(trials),
                              seed=int(seed), finger=finger)  # fmt: skip
    return _record(config, out, workers, progress)


def record_slips(object: str, slips: int, seed: int, out: Path, *, workers: int = 1,
                 progress: bool = False) -> list[Path]:  # fmt: skip
    """`slips` slip trials of `object` (grasp, settle, loosen or load until it slips, grip,
    settle again); one recording in `out`."""
    check_objects([object])
    config = CogSessionConfig(kind="slip", objects=(object,), trials=int(slips), seed=int(seed))
    return _record(config, out, workers, progress)


def record_grasps(objects: list[str], action: int, trials: int, seed: int, out: Path, *,
                  workers: int = 1, progress: bool = False) -> list[Path]:  # fmt: skip
    """`trials` recorded grasp trials of action `action` on each object."""
    check_objects(objects)
    if not 0 <= int(action) < len(GRASP_ACTIONS):
        raise ValueError(f"action must be 0..{len(GRASP_ACTIONS) - 1}, got {action!r}")
    config = CogSessionConfig(kind="grasp", objects=tuple(objects), trials=int(trials),
                              seed=int(seed), action=int(action))  # fmt: skip
    return _record(config, out, workers, progress)


def grasp_trial(object: str, action: int, seed: int) -> CogTrace:
    """One grasp action (index into GRASP_ACTIONS) on `object`, then the 2 s hold test, not
    recorded: `CogTrace` with time (T,) s, columns (the dataset's names), slip (T,) bool,
    stable (held through the hold test), crushed (grip force above the object's crush force).
    A grasp succeeds when it is stable and did not crush."""
    check_objects([object])
    return _grasp_trial(object, int(action), int(seed))


# --- dataset ------------------------------------------------------------------------------------
def _is_cog_run(folder: Path) -> bool:
    try:
        meta = json.loads((folder / GROUNDTRUTH_DIR / "meta.json").read_text())
    except (OSError, ValueError):
        return False
    return isinstance(meta, dict) and meta.get("kind") == "cog"


def find_cog_runs(runs) -> list[Path]:
    """The cog recordings named by `runs` (a path or several): each path is a recording or a
    folder of recordings. FileNotFoundError naming a path that holds none."""
    paths = [runs] if isinstance(runs, (str, Path)) else list(runs)
    found: list[Path] = []
    for path in map(Path, paths):
        if _is_cog_run(path):
            found.append(path)
            continue
        inner = sorted(p for p in path.iterdir() if p.is_dir() and _is_cog_run(p)) if (
            path.is_dir()) else []  # fmt: skip
        if not inner:
            raise FileNotFoundError(
                f"{path}: no cog recording here (a folder with {GROUNDTRUTH_DIR}/meta.json of "
                "kind 'cog', as `devrobot cog hardness|slip` writes, or a folder of such)"
            )
        found += inner
    return found


def _port_values(run: Path, ports: dict[str, str]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    from devrobot.io.dump_reader import find_port_dumps, read_port_dump

    folders = find_port_dumps(run)
    out = {}
    for key in PORTS:
        port = ports[key]
        if port not in folders:
            raise FileNotFoundError(f"{run}: no dump of port {port} (found {sorted(folders)})")
        dump = read_port_dump(folders[port])
        data = dump.data
        out[key] = (np.asarray(data.seq, np.int64), np.ascontiguousarray(data.values))
    return out


def build_cog_dataset(runs, out, *, seed: int = 0, overwrite: bool = False,
                      test_fraction: float = 0.2, val_fraction: float = 0.2) -> Path:  # fmt: skip
    """The cog dataset (`devrobot.data.cog_dataset`) of one or more recordings at `out`,
    through `io.dataset_files.write_dataset` (kind "cog"); returns `out`."""
    from devrobot.io.dataset_files import source_hashes, write_dataset

    config = CogDatasetConfig(seed=seed, test_fraction=test_fraction, val_fraction=val_fraction)
    frames, sources = [], {}
    for session, run in enumerate(find_cog_runs(runs)):
        saved, meta, trials = read_session(run)
        samples_path = run / GROUNDTRUTH_DIR / SAMPLES_FILE
        samples = pd.read_csv(samples_path)
        values = _port_values(run, meta["ports"])
        frames.append(session_frame(values, samples, trials, session=session,
                                    seed=int(saved["seed"]), where=str(run)))  # fmt: skip
        sources[f"{session}:samples"] = samples_path
        sources.update({f"{session}:{p}": run / GROUNDTRUTH_DIR / "trials.jsonl"
                        for p in ("trials",)})  # fmt: skip
    frame = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
    for col in ("kind", "object", "finger"):
        frame[col] = pd.array(frame[col].astype(str).tolist(), dtype="str")
    frame, split_info = assign_cog_splits(frame, config)
    card = make_cog_card(frame, split_info=split_info, sources=[str(p) for p in
                                                               find_cog_runs(runs)])  # fmt: skip
    build = {"kind": "cog", "config": config.__dict__, "sources": source_hashes(sources),
             "columns": {port: PORT_COLUMNS[port] for port in PORTS}}  # fmt: skip
    return write_dataset(out, frame, card=card, build=build, card_markdown=format_cog_card(card),
                         overwrite=overwrite, kind="cog")  # fmt: skip
