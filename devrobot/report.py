"""A report a person can read on one babbling run folder: `report.md`, PNG figures, `report.json`.

    from devrobot.report import write_report
    write_report(Path("runs/session_01"))   # -> runs/session_01/report/report.md

The run folder may be finished or partially written (a killed or still running session): what
is on disk is read with the tolerant readers of `devrobot.io` and every rejected dump line is
counted and shown. Contents of `report.md`:

1. header: run folder, state, mode, seed, simulated time, config highlights, software version;
2. ports: messages, inter-sample periods (from the data.log stamps) and rejected lines per port;
3. touch: skin messages with touch and chips touched per skin part (dumps), control steps with
   touch per part and the touching body-part pairs (ground-truth sidecar);
4. figures: `skin_touch_map.png`, `joint_trajectories.png`, `touch_timeline.png` and
   `renders.png` (robot renders of touch configurations; skipped with a note when pybullet is
   missing).

`report.json` holds the same statistics for programs. Only the renders need pybullet, and they
import it lazily.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from devrobot import __version__
from devrobot.config import ConfigError, SessionConfig, from_dict
from devrobot.icub import CHIP_SLOTS, PORT_SIZE, SIDES, SKIN_PARTS, chip_names, part_kind
from devrobot.io.atomic import atomic_write_json, atomic_write_text
from devrobot.io.dump_problems import FLAG_KINDS, REJECT_KINDS, STREAM_KINDS
from devrobot.io.dump_reader import PortDump, find_port_dumps, read_port_dump
from devrobot.io.groundtruth import read_groundtruth
from devrobot.sim.skin_layout import chip_touch_counts

__all__ = [
    "FIGURE_FILES",
    "REPORT_FILE",
    "STATS_FILE",
    "GroundTruthStats",
    "NotARunFolderError",
    "PortStats",
    "RunData",
    "SkinStats",
    "groundtruth_stats",
    "load_run",
    "port_stats",
    "select_touch_rows",
    "skin_stats",
    "write_report",
]

REPORT_FILE = "report.md"
STATS_FILE = "report.json"
FIGURE_FILES = {
    "skin_map": "skin_touch_map.png",
    "joints": "joint_trajectories.png",
    "timeline": "touch_timeline.png",
    "renders": "renders.png",
}
_PYBULLET_MODULES = ("pybullet", "pybullet_utils", "pybullet_data")


# ----------------------------------------------------------------------------------------------
# Reading the run folder (the I/O edge)
# ----------------------------------------------------------------------------------------------


@dataclass
class RunData:
    """Everything read from one run folder; missing pieces are None with a note in `notes`."""

    run_dir: Path
    saved_config: dict | None  # config.json as written (config, seed, devrobot_version)
    config: SessionConfig | None  # parsed from it, None when absent or unreadable
    summary: dict | None  # summary.json of a finished run
    has_checkpoint: bool
    dumps: dict[str, PortDump]  # port name -> dump read back
    groundtruth: dict | None  # devrobot.io.groundtruth.read_groundtruth
    notes: list[str] = field(default_factory=list)


class NotARunFolderError(ValueError):
    """The folder holds no babbling run: no yarpdatadumper port folder and no session
    checkpoint. The message says what the folder looks like instead, when it can tell."""

    def __init__(self, run_dir: Path) -> None:
        self.run_dir = run_dir
        message = (
            f"{run_dir}: not a babbling run folder; expected one yarpdatadumper folder per port "
            f"(each with info.log and data.log) beside config.json, as `devrobot babble --out` "
            f"writes them"
        )
        if (run_dir / "schema_version").is_file() or (run_dir / "data.parquet").is_file():
            message += f"; this is a dataset folder: `devrobot dataset info {run_dir}` describes it"
        elif sorted(run_dir.glob("seed-*/babble")):
            message += f"; this is an experiment folder: its sessions are {run_dir}/seed-*/babble"
        elif not any(run_dir.iterdir()):
            message += "; the folder is empty"
        super().__init__(message)


def _read_json(path: Path, notes: list[str]) -> dict | None:
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        notes.append(f"{path.name}: unreadable ({exc}); ignored")
        return None
    if not isinstance(data, dict):
        notes.append(f"{path.name}: expected a JSON object, got {type(data).__name__}; ignored")
        return None
    return data


def load_run(run_dir: str | Path) -> RunData:
    """Read config.json, summary.json, every port dump and the ground-truth sidecar.

    Raises FileNotFoundError for a missing folder and `NotARunFolderError` for a folder with
    neither port dumps nor a session checkpoint (a dataset folder, say)."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise FileNotFoundError(f"{run_dir}: no such run folder")
    notes: list[str] = []
    saved = _read_json(run_dir / "config.json", notes)
    if saved is None and not (run_dir / "config.json").exists():
        notes.append("config.json: missing; config highlights and renders unavailable")
    config = None
    if saved is not None and isinstance(saved.get("config"), dict):
        try:
            config = from_dict(SessionConfig, saved["config"], "config.json:config")
        except ConfigError as exc:
            notes.append(f"config.json does not match this devrobot's SessionConfig: {exc}")
    summary = _read_json(run_dir / "summary.json", notes)
    dump_warnings: list[str] = []
    folders = find_port_dumps(run_dir, warnings_out=dump_warnings)
    if not folders and not (run_dir / "checkpoint.json").is_file():
        raise NotARunFolderError(run_dir)
    notes += [f"dumps: {w}" for w in dump_warnings]
    dumps = {port: read_port_dump(folder) for port, folder in sorted(folders.items())}
    groundtruth = None
    try:
        groundtruth = read_groundtruth(run_dir)
    except FileNotFoundError as exc:
        notes.append(f"ground truth: {exc}")
    except (OSError, ValueError, KeyError) as exc:
        notes.append(f"ground truth: unreadable ({exc}); touch statistics from dumps only")
    if groundtruth is not None and "time" not in groundtruth:
        notes.append("ground truth: no chunk written yet (the run was stopped before a flush)")
        groundtruth = None
    return RunData(
        run_dir=run_dir,
        saved_config=saved,
        config=config,
        summary=summary,
        has_checkpoint=(run_dir / "checkpoint.json").is_file(),
        dumps=dumps,
        groundtruth=groundtruth,
        notes=notes,
    )


# ----------------------------------------------------------------------------------------------
# Statistics (pure: dumps and arrays in, numbers out)
# ----------------------------------------------------------------------------------------------


@dataclass
class PortStats:
    """One port dump: messages, inter-sample periods (ms) and the reader's problem counts."""

    port: str
    folder: str
    messages: int
    width: int
    period_ms: tuple[float, float, float] | None  # mean, min, max; None below 2 messages
    rejected: int
    rejected_kinds: dict[str, int]
    flagged: int
    flagged_kinds: dict[str, int]
    empty: bool
    details: list[str]  # "kind xN, first at line L: message" and reader notes/warnings

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def port_stats(dump: PortDump, run_dir: Path | None = None) -> PortStats:
    """Statistics of one dump read back by `read_port_dump`."""
    data = dump.data
    problems = data.problems
    periods = np.diff(data.stamp) * 1000.0
    period = None
    if periods.size:
        period = (float(periods.mean()), float(periods.min()), float(periods.max()))
    details = []
    for kind in REJECT_KINDS + FLAG_KINDS + STREAM_KINDS:
        if problems.counts[kind]:
            details.append(
                f"{kind} x{problems.counts[kind]}, first at line {problems.first_line[kind]}: "
                f"{problems.first_message[kind]}"
            )
    details += problems.notes + dump.warnings
    folder = dump.folder
    if run_dir is not None and folder.is_relative_to(run_dir):
        folder = folder.relative_to(run_dir)
    return PortStats(
        port=dump.port_name,
        folder=str(folder),
        messages=len(data),
        width=data.width,
        period_ms=period,
        rejected=problems.total_rejected,
        rejected_kinds={k: problems.counts[k] for k in REJECT_KINDS if problems.counts[k]},
        flagged=problems.total_flagged,
        flagged_kinds={k: problems.counts[k] for k in FLAG_KINDS if problems.counts[k]},
        empty=bool(problems.counts["empty_stream"]),
        details=details,
    )


def _port_of_skin_part(dumps: dict[str, PortDump], part: str) -> str | None:
    return next((p for p in dumps if p.endswith(f"/skin/{part}_comp")), None)


def _port_of_arm(dumps: dict[str, PortDump], side: str) -> str | None:
    return next((p for p in dumps if p.endswith(f"/{side}_arm/state:o")), None)


@dataclass
class SkinStats:
    """One skin port's touch statistics from its dump (port units, any non-zero = touch)."""

    part: str
    port: str
    messages: int
    touch_messages: int  # messages with any non-zero value
    chip_counts: np.ndarray  # (n_chips,) messages in which the chip had a non-zero taxel

    @property
    def chips_touched(self) -> int:
        return int((self.chip_counts > 0).sum())

    def to_dict(self) -> dict[str, Any]:
        return {
            "part": self.part,
            "port": self.port,
            "messages": self.messages,
            "touch_messages": self.touch_messages,
            "chip_counts": self.chip_counts.tolist(),
            "chips_touched": self.chips_touched,
            "n_chips": int(self.chip_counts.size),
        }


def skin_stats(part: str, port: str, values: np.ndarray) -> SkinStats:
    """Touch statistics of (n, port_size) skin port vectors of `part`."""
    values = np.asarray(values)
    return SkinStats(
        part=part,
        port=port,
        messages=int(values.shape[0]),
        touch_messages=int((values != 0).any(axis=1).sum()),
        chip_counts=chip_touch_counts(values, part),
    )


@dataclass
class GroundTruthStats:
    """Touch per skin part and touching body-part pairs, counted in control steps."""

    steps: int
    settled_steps: int
    sim_time: float  # s, last control step
    part_chips: dict[str, np.ndarray]  # part -> (n, n_chips) bool
    touch_steps: dict[str, int]
    settled_touch_steps: dict[str, int]
    chips_touched: dict[str, int]
    any_touch: np.ndarray  # (n,) bool: any chip of any part touched
    pairs: list[tuple[str, str, int, int]]  # (part a, part b, control steps, events) by steps

    def to_dict(self) -> dict[str, Any]:
        return {
            "steps": self.steps,
            "settled_steps": self.settled_steps,
            "sim_time": self.sim_time,
            "touch_steps": self.touch_steps,
            "settled_touch_steps": self.settled_touch_steps,
            "chips_touched": self.chips_touched,
            "any_touch_steps": int(self.any_touch.sum()),
            "pairs": [
                {"parts": [a, b], "control_steps": n, "events": e} for a, b, n, e in self.pairs
            ],
        }


def _rising_edges(flags: np.ndarray) -> np.ndarray:
    """Per column of (n, k) bool: how many runs of consecutive True rows it holds."""
    padded = np.vstack([np.zeros((1, flags.shape[1]), dtype=bool), flags])
    return (padded[1:] & ~padded[:-1]).sum(axis=0)


def groundtruth_stats(gt: dict) -> GroundTruthStats:
    """Statistics of a sidecar read by `read_groundtruth` (must hold at least one chunk)."""
    meta = gt["meta"]
    chips = np.asarray(gt["chips_touched"], dtype=bool)
    settled = np.asarray(gt["settled"], dtype=bool)
    columns = list(meta["chip_columns"])
    part_chips = {}
    for part in SKIN_PARTS:
        index = [k for k, name in enumerate(columns) if name.split(":", 1)[0] == part]
        part_chips[part] = chips[:, index]
    pair_flags = np.asarray(gt["part_pairs"], dtype=bool)
    steps_per_pair = pair_flags.sum(axis=0)
    events_per_pair = _rising_edges(pair_flags)
    names = [tuple(p) for p in meta["part_pairs"]]
    pairs = sorted(
        (
            (names[k][0], names[k][1], int(steps_per_pair[k]), int(events_per_pair[k]))
            for k in np.flatnonzero(steps_per_pair)
        ),
        key=lambda row: (-row[2], row[0], row[1]),
    )
    time = np.asarray(gt["time"], dtype=float)
    return GroundTruthStats(
        steps=int(time.size),
        settled_steps=int(settled.sum()),
        sim_time=float(time[-1]) if time.size else 0.0,
        part_chips=part_chips,
        touch_steps={p: int(c.any(axis=1).sum()) for p, c in part_chips.items()},
        settled_touch_steps={
            p: int((c.any(axis=1) & settled).sum()) for p, c in part_chips.items()
        },
        chips_touched={p: int(c.any(axis=0).sum()) for p, c in part_chips.items()},
        any_touch=chips.any(axis=1),
        pairs=pairs,
    )


def select_touch_rows(gt: dict, n: int) -> np.ndarray:
    """Up to `n` ground-truth rows to render: settled steps with touch, one per move (its middle
    touching step), spread evenly over the session. Returns row indices in time order."""
    if n <= 0:
        return np.zeros(0, dtype=np.int64)
    touching = np.asarray(gt["settled"], dtype=bool) & np.asarray(gt["chips_touched"]).any(axis=1)
    rows = np.flatnonzero(touching)
    if rows.size == 0:
        return rows
    moves = np.asarray(gt["move"])[rows]
    starts = np.flatnonzero(np.r_[True, moves[1:] != moves[:-1]])
    ends = np.r_[starts[1:], rows.size]
    per_move = rows[(starts + ends - 1) // 2]
    pick = np.unique(np.round(np.linspace(0, per_move.size - 1, min(n, per_move.size))))
    return per_move[pick.astype(np.int64)]


# ----------------------------------------------------------------------------------------------
# Markdown
# ----------------------------------------------------------------------------------------------


def _table(header: list[str], rows: list[list[Any]], align: str | None = None) -> list[str]:
    align = align or "l" * len(header)
    marks = {"l": "---", "r": "---:", "c": ":---:"}
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(marks[a] for a in align) + "|"]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |" for row in rows]
    return lines + [""]


def _nested(data: dict | None, *keys: str) -> Any:
    for key in keys:
        if not isinstance(data, dict) or key not in data:
            return None
        data = data[key]
    return data


def _fmt_seconds(value: Any) -> str:
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        return "unknown"
    return f"{value:,.2f} s"


def _epoch_offset(run: RunData) -> float:
    """Seconds to subtract from dump stamps to get simulated time."""
    if run.config is not None:
        return run.config.ports.epoch_offset
    value = _nested(run.saved_config, "config", "ports", "epoch_offset")
    if isinstance(value, (int, float)):
        return float(value)
    for dump in run.dumps.values():
        connected = [t for t, _, is_connect in dump.info.events if is_connect]
        if connected:
            return float(connected[0])
    return 0.0


def _header_lines(run: RunData, gt_stats: GroundTruthStats | None) -> list[str]:
    saved, summary = run.saved_config, run.summary
    cfg = _nested(saved, "config") or {}
    if summary is not None:
        state = "finished (summary.json present)"
    elif run.has_checkpoint:
        state = (
            "**partial**: no summary.json (killed or still running); statistics cover what was "
            "on disk at its last checkpoint and after"
        )
    else:
        state = "**partial**: no summary.json and no checkpoint.json"
    sim_time, sim_source = _nested(summary, "sim_time"), "summary.json"
    if sim_time is None and gt_stats is not None:
        sim_time, sim_source = gt_stats.sim_time, "last ground-truth step"
    last_stamps = [float(d.data.stamp[-1]) for d in run.dumps.values() if len(d.data)]
    if sim_time is None and last_stamps:
        sim_time, sim_source = max(last_stamps) - _epoch_offset(run), "last dump stamp"
    sim_text = f"{_fmt_seconds(sim_time)} ({sim_source})" if sim_time is not None else "unknown"
    mode = cfg.get("mode", "unknown")
    rows = [
        ["Run folder", f"`{run.run_dir.resolve()}`"],
        ["State", state],
        ["Mode", f"`{mode}`"],
        ["Seed", _nested(saved, "seed") if saved else "unknown"],
        ["Simulated time", sim_text],
    ]
    if mode == "kinematic":
        rows.append(["Configurations asked", cfg.get("samples", "unknown")])
    else:
        rows.append(["Duration asked", _fmt_seconds(cfg.get("duration"))])
    if summary is not None:
        wall = summary.get("wall_time")
        rows += [
            [
                "Moves",
                f"{summary.get('moves', '?')} ({summary.get('settled_touch_moves', '?')} "
                f"settled with touch)",
            ],  # fmt: skip
            ["Blow-ups (restored)", summary.get("blowups", "?")],
            ["Wall time", _fmt_seconds(wall)],
            ["Resumed", summary.get("resumed", "?")],
        ]
    versions = [f"{_nested(saved, 'devrobot_version') or 'unknown'} (config.json)"]
    if _nested(summary, "devrobot_version"):
        versions.append(f"{summary['devrobot_version']} (summary.json)")
    versions.append(f"{__version__} (this report)")
    rows.append(["devrobot version", ", ".join(versions)])
    lines = _table(["Run", ""], rows)
    highlights = []
    if cfg:
        babbling = cfg.get("babbling") or {}
        sinusoidal = cfg.get("sinusoidal") or {}
        highlights = [
            f"skin mode `{_nested(cfg, 'skin', 'mode')}`",
            f"hand_joints `{_nested(cfg, 'torso', 'hand_joints')}`",
            f"torso locked `{_nested(cfg, 'torso', 'torso_locked')}`",
        ]
        if mode == "random":
            highlights.append(
                f"babbling arms `{babbling.get('arms')}` (switch every "
                f"{babbling.get('switch_every')} moves)"
            )
        elif mode == "sinusoidal":
            highlights.append(
                f"sinusoidal babbling of the `{sinusoidal.get('arm')}` {sinusoidal.get('part')}"
            )
        control_dt = cfg.get("control_dt")
        if isinstance(control_dt, (int, float)):
            highlights.append(f"control dt {control_dt * 1000:.1f} ms")
        highlights.append(f"dump stamps `{_nested(cfg, 'ports', 'stamp')}`")
    if highlights:
        lines += ["Config highlights: " + ", ".join(highlights) + ".", ""]
    return lines


def _ports_lines(stats: list[PortStats], config: SessionConfig | None) -> list[str]:
    lines = ["## Ports", ""]
    if config is not None:
        j, s = config.ports.joints, config.ports.skin
        lines += [
            f"Configured periods: joints {j.period_min * 1000:.0f}-{j.period_max * 1000:.0f} ms, "
            f"skin {s.period_min * 1000:.0f}-{s.period_max * 1000:.0f} ms. Periods below are "
            "differences of consecutive data.log stamps.",
            "",
        ]
    if not stats:
        return lines + ["No port dumps found in the run folder.", ""]
    rows = []
    for st in stats:
        if st.period_ms is None:
            mean = low = high = "-"
        else:
            mean, low, high = (f"{v:.1f}" for v in st.period_ms)
        rejected_kinds = ", ".join(f"{k} x{n}" for k, n in st.rejected_kinds.items()) or "-"
        flagged = ", ".join(f"{k} x{n}" for k, n in st.flagged_kinds.items()) or "-"
        rows.append([f"`{st.port}`", st.messages, st.width, mean, low, high, st.rejected,
                     rejected_kinds, flagged])  # fmt: skip
    header = ["Port", "Messages", "Values", "Mean period (ms)", "Min (ms)", "Max (ms)",
              "Rejected lines", "Rejected kinds", "Anomalies kept"]  # fmt: skip
    lines += _table(header, rows, "lrrrrrrll")
    rejected = sum(st.rejected for st in stats)
    flagged = sum(st.flagged for st in stats)
    empty = [st.port for st in stats if st.empty]
    if rejected == flagged == 0 and not empty:
        lines += [f"All {len(stats)} dumps are clean: no rejected lines, no anomalies.", ""]
    else:
        lines += [
            f"**{rejected} line(s) rejected, {flagged} anomal(ies) kept, {len(empty)} empty "
            f"stream(s)** across {len(stats)} dumps:",
            "",
        ]
    details = [(st, d) for st in stats for d in st.details]
    lines += [f"- `{st.port}` (`{st.folder}/data.log`): {d}" for st, d in details]
    return lines + ([""] if details else [])


def _touch_lines(
    skin: dict[str, SkinStats], gt: GroundTruthStats | None, skin_notes: list[str]
) -> list[str]:
    lines = ["## Touch", "", "### Skin ports (dumps)", ""]
    rows = []
    for part in SKIN_PARTS:
        st = skin.get(part)
        n_chips = len(CHIP_SLOTS[part_kind(part)])
        if st is None:
            rows.append([part, "-", "-", "-", "-", f"- / {n_chips}"])
            continue
        share = f"{100 * st.touch_messages / st.messages:.1f} %" if st.messages else "-"
        rows.append([part, f"`{st.port}`", st.messages, st.touch_messages, share,
                     f"{st.chips_touched} / {n_chips}"])  # fmt: skip
    header = ["Skin part", "Port", "Messages", "With any non-zero value", "Share",
              "Chips ever touched / on part"]  # fmt: skip
    lines += _table(header, rows, "llrrrr")
    lines += [f"- {note}" for note in skin_notes] + ([""] if skin_notes else [])
    lines += ["### Ground-truth sidecar", ""]
    if gt is None:
        return lines + ["No ground truth available (see notes).", ""]
    lines += [
        f"{gt.steps:,} control steps ({gt.settled_steps:,} settled, i.e. counted as samples by "
        f"the controller); {int(gt.any_touch.sum()):,} with any chip touched.",
        "",
    ]
    rows = [
        [part, gt.touch_steps[part], gt.settled_touch_steps[part],
         f"{gt.chips_touched[part]} / {gt.part_chips[part].shape[1]}"]
        for part in SKIN_PARTS
    ]  # fmt: skip
    lines += _table(
        ["Skin part", "Control steps with touch", "Settled steps with touch",
         "Chips ever touched / on part"], rows, "lrrr",
    )  # fmt: skip
    lines += ["### Touching body-part pairs (self-touch events)", ""]
    if not gt.pairs:
        return lines + ["No body parts touched each other.", ""]
    lines += _table(
        ["Body part", "Body part", "Control steps in contact", "Events (runs of steps)"],
        [[a, b, n, e] for a, b, n, e in gt.pairs],
        "llrr",
    )
    return lines


def _chip_count_lines(skin: dict[str, SkinStats]) -> list[str]:
    lines = []
    for part, st in skin.items():
        names = chip_names(part, st.chip_counts.size)
        cells = ", ".join(f"{n}: {c}" for n, c in zip(names, st.chip_counts.tolist()))
        lines.append(f"- `{part}`: {cells}")
    return lines + ([""] if lines else [])


# ----------------------------------------------------------------------------------------------
# The report
# ----------------------------------------------------------------------------------------------


def _pair_title(gt: dict, row: int) -> str:
    names = [tuple(p) for p in gt["meta"]["part_pairs"]]
    pairs = [names[k] for k in np.flatnonzero(np.asarray(gt["part_pairs"][row]))]
    text = "\n".join(f"{a} - {b}" for a, b in pairs) or "(chips touched, no pair recorded)"
    return f"t = {float(gt['time'][row]):.2f} s, move {int(gt['move'][row])}\n{text}"


def _render_figure(run: RunData, n: int, out_dir: Path) -> tuple[bool, str]:
    """renders.png; returns (written, note for the report)."""
    if n <= 0:
        return False, "Renders disabled (`renders=0`)."
    if run.config is None:
        return False, "Renders skipped: no usable config.json to rebuild the robot."
    if run.groundtruth is None:
        return False, "Renders skipped: no ground truth to take touch configurations from."
    rows = select_touch_rows(run.groundtruth, n)
    if rows.size == 0:
        return False, "Renders skipped: no settled control step with touch in the ground truth."
    try:
        from devrobot.viz import render
    except ImportError as exc:
        if (exc.name or "").split(".")[0] not in _PYBULLET_MODULES:
            raise
        return False, f"Renders skipped: pybullet is not available here ({exc})."
    from devrobot.viz import save_figure

    gt = run.groundtruth
    images = render.render_configurations(run.config, [gt["motors_deg"][r] for r in rows])
    titles = [_pair_title(gt, int(r)) for r in rows]
    fig = render.plot_render_grid(
        images,
        titles,
        title=f"Robot in {len(images)} touch configurations from the ground truth "
        f"(front view: the robot's left arm is on the right)",
    )
    save_figure(fig, out_dir / FIGURE_FILES["renders"])
    return True, ""


def write_report(run_dir: Path, out_dir: Path | None = None, *, renders: int = 6) -> Path:
    """Write `report.md`, its PNG figures and `report.json` for the run in `run_dir`.

    `out_dir` defaults to `<run_dir>/report`; `renders`: how many touch configurations to
    render (0 = none; needs pybullet, skipped with a note without it). Returns the path of
    `report.md`. Image links in it are relative to `out_dir`.
    """
    from devrobot.viz import save_figure
    from devrobot.viz.session_plots import plot_joint_trajectories, plot_touch_timeline
    from devrobot.viz.skin_map import plot_skin_touch_map

    run_dir = Path(run_dir)
    out_dir = Path(out_dir) if out_dir is not None else run_dir / "report"
    run = load_run(run_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    epoch = _epoch_offset(run)

    port_table = [port_stats(dump, run_dir) for dump in run.dumps.values()]
    skin: dict[str, SkinStats] = {}
    skin_notes: list[str] = []
    for part in SKIN_PARTS:
        port = _port_of_skin_part(run.dumps, part)
        if port is None:
            skin_notes.append(f"{part}: no skin port dump found")
            continue
        values = run.dumps[port].data.values
        if values.shape[1] != PORT_SIZE[part_kind(part)]:
            if len(values):
                skin_notes.append(
                    f"{part}: `{port}` messages hold {values.shape[1]} values, expected "
                    f"{PORT_SIZE[part_kind(part)]}; not counted"
                )
            values = np.zeros((0, PORT_SIZE[part_kind(part)]))
        skin[part] = skin_stats(part, port, values)
    gt_stats = groundtruth_stats(run.groundtruth) if run.groundtruth is not None else None

    written: dict[str, bool] = {}
    notes_by_figure: dict[str, str] = {}
    fig = plot_skin_touch_map(
        {p: s.chip_counts for p, s in skin.items()}, {p: s.messages for p, s in skin.items()}
    )
    save_figure(fig, out_dir / FIGURE_FILES["skin_map"])
    written["skin_map"] = True

    arms, arm_ports = {}, {}
    for side in SIDES:
        port = _port_of_arm(run.dumps, side)
        if port is not None and len(run.dumps[port].data):
            data = run.dumps[port].data
            arms[side] = (data.stamp - epoch, data.values)
            arm_ports[side] = port
    written["joints"] = bool(arms)
    if arms:
        if gt_stats is not None:
            touch_time, touch_any = np.asarray(run.groundtruth["time"]), gt_stats.any_touch
        else:
            touch_time = touch_any = None
        fig = plot_joint_trajectories(arms, touch_time, touch_any, port_names=arm_ports)
        save_figure(fig, out_dir / FIGURE_FILES["joints"])
    else:
        notes_by_figure["joints"] = "Joint trajectories skipped: no arm state messages."
    written["timeline"] = gt_stats is not None
    if gt_stats is not None:
        fig = plot_touch_timeline(np.asarray(run.groundtruth["time"]), gt_stats.part_chips)
        save_figure(fig, out_dir / FIGURE_FILES["timeline"])
    else:
        notes_by_figure["timeline"] = "Touch timeline skipped: no ground truth."
    written["renders"], render_note = _render_figure(run, renders, out_dir)
    if render_note:
        notes_by_figure["renders"] = render_note
    for key, name in FIGURE_FILES.items():  # no stale figure from an earlier report
        if not written[key]:
            (out_dir / name).unlink(missing_ok=True)

    lines = [f"# Babbling session report: `{run_dir.resolve().name}`", ""]
    lines += _header_lines(run, gt_stats)
    lines += _ports_lines(port_table, run.config)
    lines += _touch_lines(skin, gt_stats, skin_notes)
    lines += ["## Figures", ""]
    lines += [
        "### Skin touch map",
        "",
        f"![skin touch map]({FIGURE_FILES['skin_map']})",
        "",
        "Each chip (triangle of 10 taxels, drawn as their convex hull) is coloured by the number "
        "of skin-port messages in which any of its taxels was non-zero; grey chips were never "
        "touched. Forearms are unrolled (angle around the forearm axis against the distance "
        "from the elbow, wrist up), hands show the palm from the palmar side with the "
        "fingertips above and the thumb beside it; both sides are seen from outside the skin, "
        "so the left and right maps are mirror images. Chip counts:",
        "",
    ]
    lines += _chip_count_lines(skin)
    lines += ["### Joint trajectories", ""]
    if written["joints"]:
        lines += [
            f"![joint trajectories]({FIGURE_FILES['joints']})",
            "",
            "Arm joints 0-6 (shoulder pitch/roll/yaw, elbow, wrist prosup/pitch/yaw) from the arm "
            "state dumps, in degrees against simulated seconds; shaded: control steps in which "
            "the ground truth has any chip touched.",
            "",
        ]
    else:
        lines += [notes_by_figure["joints"], ""]
    lines += ["### Touch timeline", ""]
    if written["timeline"]:
        lines += [
            f"![touch timeline]({FIGURE_FILES['timeline']})",
            "",
            "Per skin part, which chips the noise-free skin model had touched at each control "
            "step (ground-truth sidecar).",
            "",
        ]
    else:
        lines += [notes_by_figure["timeline"], ""]
    lines += ["### Renders", ""]
    if written["renders"]:
        lines += [
            f"![robot renders]({FIGURE_FILES['renders']})",
            "",
            "Settled touch configurations (one per move, spread over the session) re-posed "
            "kinematically from the ground-truth motor angles and rendered offscreen "
            "(PyBullet ER_TINY_RENDERER); titles give the time and the touching body parts.",
            "",
        ]
    else:
        lines += [notes_by_figure["renders"], ""]
    if run.notes:
        lines += ["## Notes", ""] + [f"- {note}" for note in run.notes] + [""]

    stats = {
        "run_dir": str(run_dir.resolve()),
        "finished": run.summary is not None,
        "devrobot_version": __version__,
        "ports": [st.to_dict() for st in port_table],
        "skin": {part: st.to_dict() for part, st in skin.items()},
        "groundtruth": gt_stats.to_dict() if gt_stats is not None else None,
        "figures": {k: FIGURE_FILES[k] for k, ok in written.items() if ok},
        "notes": run.notes + skin_notes + list(notes_by_figure.values()),
    }
    atomic_write_json(out_dir / STATS_FILE, stats)
    return atomic_write_text(out_dir / REPORT_FILE, "\n".join(lines).rstrip() + "\n")
