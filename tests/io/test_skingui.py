"""skinGui positions files: write/read round trip and tolerant parsing."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from devrobot.io.skingui import SkinPositionsError, read_positions, write_positions


def _six(a: np.ndarray) -> np.ndarray:
    """Values as they read back after ``%.6f``."""
    return np.array([[float(f"{v:.6f}") for v in row] for row in a.tolist()]).reshape(a.shape)


def test_round_trip(tmp_path: Path):
    rng = np.random.default_rng(3)
    pos = rng.uniform(-0.1, 0.1, (12, 3))
    nrm = rng.standard_normal((12, 3))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    pos[5] = 0.0  # thermal pad / empty slot
    nrm[5] = 0.0
    path = tmp_path / "left_forearm.txt"
    write_positions(path, "left_forearm", pos, nrm, extra={"taxel2Repr": "(-1 -1 -1)"})
    assert os.listdir(tmp_path) == ["left_forearm.txt"]
    lines = path.read_text().splitlines()
    assert lines[0].split() == ["name", "left_forearm"]
    assert lines[1].split() == ["spatial_sampling", "taxel"]
    assert lines[3] == "[calibration]"
    assert len(lines) == 4 + 12
    assert lines[4 + 5] == " ".join(["0.000000"] * 6)
    sp = read_positions(path)
    assert sp.name == "left_forearm" and sp.spatial_sampling == "taxel"
    assert sp.extra == {"taxel2Repr": "(-1 -1 -1)"}
    assert len(sp) == 12
    assert np.array_equal(sp.positions, _six(pos))
    assert np.array_equal(sp.normals, _six(nrm))
    assert sp.valid.tolist() == [i != 5 for i in range(12)]


def test_tolerant_parsing(tmp_path: Path):
    path = tmp_path / "torso.txt"
    path.write_text(
        "# skinGui positions for the torso\n"
        "\n"
        "name\t\ttorso   // patch name\n"
        "spatial_sampling    taxel\n"
        "taxel2Repr ( 0 1 2 )\n"
        "// a comment line\n"
        "[calibration]\n"
        "0.0123 -0.0345 0.0567 0.0 0.0 1.0\n"
        "\n"
        "  0 0 0 0 0 0   # empty slot\n"
        "1e-3 2E-3 -3.5e-3 1 0 0\n"
        "[other_section]\n"
        "this is not a row\n"
    )
    sp = read_positions(path)
    assert sp.name == "torso"
    assert sp.extra == {"taxel2Repr": "( 0 1 2 )"}
    assert sp.positions.tolist() == [[0.0123, -0.0345, 0.0567], [0, 0, 0], [1e-3, 2e-3, -3.5e-3]]
    assert sp.normals.tolist() == [[0, 0, 1], [0, 0, 0], [1, 0, 0]]


def test_defaults_when_keys_missing(tmp_path: Path):
    path = tmp_path / "patch7.txt"
    path.write_text("[calibration]\n")
    sp = read_positions(path)
    assert sp.name == "patch7" and sp.spatial_sampling == "taxel"
    assert sp.positions.shape == (0, 3) and sp.normals.shape == (0, 3)


@pytest.mark.parametrize(
    "row", ["0.1 0.2 0.3 0 0", "0.1 0.2 0.3 0 0 1 7", "0.1 0.2 zero 0 0 1", "taxel2Repr 1 2"]
)
def test_bad_row_names_file_and_line(tmp_path: Path, row: str):
    path = tmp_path / "bad.txt"
    path.write_text(f"name bad\n[calibration]\n0 0 0 0 0 1\n{row}\n")
    with pytest.raises(SkinPositionsError, match=r"bad\.txt:4: expected 6 numbers"):
        read_positions(path)


def test_missing_calibration_section(tmp_path: Path):
    path = tmp_path / "nocal.txt"
    path.write_text("name x\nspatial_sampling taxel\n")
    with pytest.raises(SkinPositionsError, match=r"nocal\.txt:1: expected a \[calibration\]"):
        read_positions(path)


def test_write_validates_and_does_not_clobber(tmp_path: Path):
    path = tmp_path / "p.txt"
    write_positions(path, "p", np.zeros((2, 3)), np.zeros((2, 3)))
    before = path.read_bytes()
    with pytest.raises(ValueError):
        write_positions(path, "p", np.zeros((2, 3)), np.zeros((3, 3)))
    with pytest.raises(ValueError):
        write_positions(path, "p", np.zeros((2, 2)), np.zeros((2, 2)))
    with pytest.raises(ValueError):
        write_positions(path, "p", np.full((1, 3), np.nan), np.zeros((1, 3)))
    with pytest.raises(ValueError):
        write_positions(path, "p", np.zeros((1, 3)), np.zeros((1, 3)), extra={"bad key": "v"})
    assert path.read_bytes() == before
    assert os.listdir(tmp_path) == ["p.txt"]
