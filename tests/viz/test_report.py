"""`devrobot.report.write_report` on a tiny real babbling run.

The run (8 s simulated, about half a second of wall time) is recorded once per module; the
offline report is checked against counts recomputed here from the raw data.log text with the
iCub port layout of `devrobot.icub` (not the skin layout the report uses), on the intact run and
on a copy with a truncated last line. The no-pybullet path runs in a subprocess that blocks the
import; only the render test needs pybullet itself.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from matplotlib import image as mpimg

from devrobot.icub import (
    CHIP_SLOTS,
    SKIN_PARTS,
    SLOTS_PER_CHIP,
    TAXEL_OFFSETS,
    arm_port_name,
    part_kind,
    skin_port_name,
    torso_port_name,
)
from devrobot.io.dump_writer import dump_folder_name
from devrobot.report import select_touch_rows, write_report
from devrobot.viz.session_plots import touch_spans
from devrobot.viz.skin_map import convex_hull

ALL_PORTS = [skin_port_name(p) for p in SKIN_PARTS] + [
    arm_port_name("left"),
    arm_port_name("right"),
    torso_port_name(),
]
OFFLINE_FIGURES = ("skin_touch_map.png", "joint_trajectories.png", "touch_timeline.png")


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    pytest.importorskip("pybullet")
    from devrobot.config import SessionConfig
    from devrobot.session import BabbleSession

    out = tmp_path_factory.mktemp("babble") / "run"
    BabbleSession(SessionConfig(duration=8, seed=3), out, progress=False).run()
    return out


@pytest.fixture(scope="module")
def report(run_dir: Path) -> Path:
    return write_report(run_dir, renders=0)


def chip_counts_from_text(data_log: Path, part: str) -> np.ndarray:
    """Per chip, complete lines (`<seq> <tx> <values>`) in which any of its taxels is non-zero."""
    width = 2 + SLOTS_PER_CHIP * (max(CHIP_SLOTS[part_kind(part)]) + 1)
    counts = np.zeros(len(CHIP_SLOTS[part_kind(part)]), dtype=np.int64)
    for line in data_log.read_text().split("\n"):
        tokens = line.split()
        if len(tokens) < width:
            continue  # a truncated line is not a message
        values = [float(v) for v in tokens[2:]]
        for chip, slot in enumerate(CHIP_SLOTS[part_kind(part)]):
            if any(values[slot * SLOTS_PER_CHIP + o] != 0.0 for o in TAXEL_OFFSETS):
                counts[chip] += 1
    return counts


def table_row(markdown: str, first_cell: str) -> list[str]:
    for line in markdown.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and cells[0] == first_cell:
            return cells
    raise AssertionError(f"no table row starting with {first_cell!r}")


def assert_valid_image(path: Path) -> None:
    assert path.is_file(), path
    pixels = mpimg.imread(path)
    assert pixels.ndim == 3 and pixels.shape[0] > 200 and pixels.shape[1] > 200, pixels.shape
    assert float(pixels[..., :3].std()) > 0.01, f"{path.name} is uniform"


def test_report_names_every_port_and_skin_part(run_dir: Path, report: Path) -> None:
    assert report == run_dir / "report" / "report.md"
    text = report.read_text()
    for port in ALL_PORTS:
        row = table_row(text, f"`{port}`")
        assert int(row[1]) > 0  # messages
        assert row[6] == "0"  # rejected lines: the fresh dump is clean
    for part in SKIN_PARTS:
        assert table_row(text, part)[0] == part
    assert "All 7 dumps are clean" in text
    assert "finished (summary.json present)" in text
    assert "Renders disabled" in text
    assert not (run_dir / "report" / "renders.png").exists()


def test_figures_exist_and_are_images(report: Path) -> None:
    text = report.read_text()
    for name in OFFLINE_FIGURES:
        assert f"]({name})" in text  # relative link next to report.md
        assert_valid_image(report.parent / name)


def test_skin_map_counts_match_the_dump(run_dir: Path, report: Path) -> None:
    stats = json.loads((report.parent / "report.json").read_text())
    touched_somewhere = 0
    for part in SKIN_PARTS:
        data_log = run_dir / dump_folder_name(skin_port_name(part)) / "data.log"
        expected = chip_counts_from_text(data_log, part)
        got = np.array(stats["skin"][part]["chip_counts"])
        np.testing.assert_array_equal(got, expected, err_msg=part)
        assert stats["skin"][part]["chips_touched"] == int((expected > 0).sum())
        touched_somewhere += int(expected.sum())
    assert touched_somewhere > 0, "the test run should contain self-touch"
    pairs = stats["groundtruth"]["pairs"]
    assert pairs and all(p["control_steps"] >= p["events"] >= 1 for p in pairs)


def test_truncated_line_is_counted_and_reported(run_dir: Path, tmp_path: Path) -> None:
    broken = tmp_path / "broken"
    shutil.copytree(run_dir, broken, ignore=shutil.ignore_patterns("report"))
    (broken / "summary.json").unlink()  # as if killed while writing
    port = skin_port_name("right_hand")
    data_log = broken / dump_folder_name(port) / "data.log"
    data = data_log.read_bytes()
    data_log.write_bytes(data[: data.rstrip(b"\n").rfind(b" ")])  # cut the last line mid-value

    path = write_report(broken, tmp_path / "out", renders=0)
    text = path.read_text()
    row = table_row(text, f"`{port}`")
    assert row[6] == "1" and "truncated_line" in row[7]
    assert "1 line(s) rejected" in text and "**partial**" in text
    stats = json.loads((path.parent / "report.json").read_text())
    entry = next(p for p in stats["ports"] if p["port"] == port)
    assert entry["rejected"] == 1 and entry["rejected_kinds"] == {"truncated_line": 1}
    np.testing.assert_array_equal(
        stats["skin"]["right_hand"]["chip_counts"], chip_counts_from_text(data_log, "right_hand")
    )
    for name in OFFLINE_FIGURES:
        assert_valid_image(path.parent / name)


def test_report_without_pybullet_skips_renders(run_dir: Path, tmp_path: Path) -> None:
    script = textwrap.dedent(
        f"""
        import sys
        from pathlib import Path
        import devrobot.report, devrobot.viz.skin_map, devrobot.viz.session_plots
        assert "pybullet" not in sys.modules, "offline modules imported pybullet"
        sys.modules["pybullet"] = None  # any later `import pybullet` fails
        path = devrobot.report.write_report(Path({str(run_dir)!r}), Path({str(tmp_path)!r}),
                                            renders=2)
        print(path)
        """
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    text = (tmp_path / "report.md").read_text()
    assert "Renders skipped: pybullet is not available" in text
    assert not (tmp_path / "renders.png").exists()
    for name in OFFLINE_FIGURES:
        assert_valid_image(tmp_path / name)


@pytest.mark.physics
def test_renders_of_touch_configurations(run_dir: Path, tmp_path: Path) -> None:
    from devrobot.sim.scene import SelfTouchScene
    from devrobot.viz.render import DEFAULT_CAMERA, render_configuration

    path = write_report(run_dir, tmp_path, renders=2)
    assert "](renders.png)" in path.read_text()
    assert_valid_image(tmp_path / "renders.png")

    scene = SelfTouchScene()
    try:
        rest = scene.motor_state()[0]
        image = render_configuration(scene, rest)
    finally:
        scene.close()
    assert image.shape == (DEFAULT_CAMERA.height, DEFAULT_CAMERA.width, 3)
    assert image.dtype == np.uint8 and image.std() > 1.0


def test_touch_spans_merge_consecutive_steps() -> None:
    time = np.arange(1, 9) * 0.5
    touched = np.array([0, 1, 1, 0, 0, 1, 0, 1], dtype=bool)
    np.testing.assert_allclose(touch_spans(time, touched), [[0.5, 1.0], [2.5, 0.5], [3.5, 0.5]])
    assert touch_spans(time, np.zeros(8, dtype=bool)).shape == (0, 2)


def test_convex_hull_drops_interior_points() -> None:
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    points = np.vstack([square, [[0.5, 0.5], [0.2, 0.7], [0.5, 0.0]]])
    hull = convex_hull(points)
    assert {tuple(p) for p in hull} == {tuple(p) for p in square}


def test_select_touch_rows_one_per_move_spread_over_time() -> None:
    n = 40
    chips = np.zeros((n, 64), dtype=bool)
    chips[5:15, 0] = chips[20:24, 3] = chips[30:38, 10] = True
    gt = {
        "settled": np.ones(n, dtype=bool),
        "chips_touched": chips,
        "move": np.repeat(np.arange(4), 10),  # moves 0..3, 10 steps each
    }
    rows = select_touch_rows(gt, 6)
    assert list(np.asarray(gt["move"])[rows]) == [0, 1, 2, 3]  # one per touching move
    assert len(select_touch_rows(gt, 2)) == 2 and len(select_touch_rows(gt, 0)) == 0


def test_viz_does_not_import_the_report_or_the_pipeline_above_it() -> None:
    """Layers: the report and the pipeline draw with viz/; viz/ imports neither, and the
    report's statistics (chip counts, chip names) come from below both (sim/, icub)."""
    import ast

    import devrobot.viz

    above = ("devrobot.report", "devrobot.pipeline", "devrobot.cli", "devrobot.session")
    for path in sorted(Path(devrobot.viz.__file__).parent.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            for name in names:
                assert not name.startswith(above), f"{path.name} imports {name}"
    report = Path(devrobot.viz.__file__).parent.parent / "report.py"
    from_viz = {
        alias.name
        for node in ast.walk(ast.parse(report.read_text()))
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("devrobot.viz")
        for alias in node.names
    }
    assert from_viz <= {"render", "save_figure", "plot_joint_trajectories",
                        "plot_touch_timeline", "plot_skin_touch_map"}, from_viz  # fmt: skip
