"""iCub skinGui ``positions/*.txt`` taxel files: one ``x y z nx ny nz`` row per port slot.

Layout::

    name                left_forearm
    spatial_sampling    taxel
    [calibration]
    0.012300 -0.034500 0.056700 0.000000 0.000000 1.000000
    ...

Positions are metres and normals unit vectors, both in the skin patch's link frame; rows of
zeros mark thermal pads and empty slots. Comments start with ``#`` or ``//``.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from devrobot.io.atomic import atomic_write_text

__all__ = ["SkinPositions", "SkinPositionsError", "read_positions", "write_positions"]

_SECTION = re.compile(r"^\[\s*([^\]]*?)\s*\]$")
_KEY_WIDTH = 20


class SkinPositionsError(ValueError):
    """A skinGui positions file is malformed (message starts ``file:line:``)."""


@dataclass
class SkinPositions:
    """Taxel layout of one skin patch; ``positions`` (n, 3) m and ``normals`` (n, 3)."""

    name: str
    spatial_sampling: str
    positions: np.ndarray
    normals: np.ndarray
    extra: dict[str, str] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.positions.shape[0])

    @property
    def valid(self) -> np.ndarray:
        """Boolean mask of real taxels (rows that are not all zeros)."""
        return np.any(self.positions != 0.0, axis=1) | np.any(self.normals != 0.0, axis=1)


def _strip_comment(line: str) -> str:
    for marker in ("#", "//"):
        cut = line.find(marker)
        if cut >= 0:
            line = line[:cut]
    return line.strip()


def _as_rows(array: Any, what: str) -> np.ndarray:
    arr = np.asarray(array, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{what} must have shape (n, 3), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{what} contains non-finite values")
    return arr


def write_positions(
    path: str | os.PathLike[str],
    name: str,
    positions: Any,
    normals: Any,
    *,
    spatial_sampling: str = "taxel",
    extra: Mapping[str, str] | None = None,
) -> Path:
    """Atomically write a skinGui positions file (6 decimals; positions m, unit normals).

    ``extra`` adds further ``key value`` lines before ``[calibration]``. Returns the path.
    """
    pos = _as_rows(positions, "positions")
    nrm = _as_rows(normals, "normals")
    if pos.shape != nrm.shape:
        raise ValueError(f"positions {pos.shape} and normals {nrm.shape} differ in shape")
    header = {"name": name, "spatial_sampling": spatial_sampling, **dict(extra or {})}
    for key, value in header.items():
        if not key or any(ch.isspace() for ch in key) or "\n" in str(value):
            raise ValueError(f"bad header entry {key!r}: {value!r}")
    lines = [f"{key:<{_KEY_WIDTH - 1}} {value}" for key, value in header.items()]
    lines.append("[calibration]")
    table = np.hstack([pos, nrm])
    lines.extend(" ".join(f"{v:.6f}" for v in row) for row in table.tolist())
    return atomic_write_text(path, "\n".join(lines) + "\n")


def read_positions(path: str | os.PathLike[str]) -> SkinPositions:
    """Read a skinGui positions file.

    Tolerates blank lines, ``#`` / ``//`` comments, unknown keys (kept in ``extra``) and
    sections after ``[calibration]`` (ignored). A ``[calibration]`` row without exactly six
    numbers raises :class:`SkinPositionsError` naming the file and line.
    """
    p = Path(path)
    text = p.read_bytes().decode("utf-8", errors="replace")
    keys: dict[str, str] = {}
    rows: list[list[float]] = []
    section: str | None = None
    seen_calibration = False
    for number, raw in enumerate(text.splitlines(), start=1):
        line = _strip_comment(raw)
        if not line:
            continue
        m = _SECTION.match(line)
        if m:
            if seen_calibration:
                break  # rows end at the next section
            section = m.group(1)
            seen_calibration = section == "calibration"
            continue
        if section is None:
            parts = line.split(None, 1)
            key = parts[0]
            value = parts[1].strip() if len(parts) > 1 else ""
            keys.setdefault(key, value)
            continue
        if not seen_calibration:
            continue  # some other section before [calibration]
        tokens = line.split()
        try:
            values = [float(t) for t in tokens]
        except ValueError:
            values = []
        if len(tokens) != 6 or len(values) != 6:
            raise SkinPositionsError(
                f"{p}:{number}: expected 6 numbers (x y z nx ny nz), got {raw.strip()!r}"
            )
        rows.append(values)
    if not seen_calibration:
        raise SkinPositionsError(f"{p}:1: expected a [calibration] section, got none")
    table = np.array(rows, dtype=np.float64).reshape(-1, 6)
    name = keys.pop("name", p.stem)
    sampling = keys.pop("spatial_sampling", "taxel")
    return SkinPositions(
        name=name,
        spatial_sampling=sampling,
        positions=np.ascontiguousarray(table[:, :3]),
        normals=np.ascontiguousarray(table[:, 3:]),
        extra=keys,
    )
