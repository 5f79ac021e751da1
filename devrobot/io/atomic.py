"""Crash-safe file writes: write a temp file in the target directory, fsync, then ``os.replace``.

Temp files are named ``.<name>.tmp-<pid>`` next to the target and are removed if anything fails,
so an interrupted write leaves either the old file or the new one, never a partial file.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

import numpy as np

__all__ = [
    "atomic_save_npz",
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "fsync_dir",
    "temp_path_for",
]


def temp_path_for(path: str | os.PathLike[str]) -> Path:
    """Return the temp-file path used while atomically writing ``path``."""
    p = Path(path)
    return p.with_name(f".{p.name}.tmp-{os.getpid()}")


def fsync_dir(directory: str | os.PathLike[str]) -> None:
    """fsync a directory so a rename inside it is durable (no-op where unsupported)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextmanager
def _atomic_file(path: str | os.PathLike[str]) -> Iterator[IO[bytes]]:
    """Yield a binary file handle on the temp file; on success fsync it and move it to ``path``."""
    target = Path(path)
    tmp = temp_path_for(target)
    try:
        with open(tmp, "wb") as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
        fsync_dir(target.parent)
    finally:
        # After a successful os.replace the temp file no longer exists.
        tmp.unlink(missing_ok=True)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Atomically replace ``path`` with ``data``; returns the path."""
    with _atomic_file(path) as fh:
        fh.write(data)
    return Path(path)


def atomic_write_text(path: str | os.PathLike[str], text: str, encoding: str = "utf-8") -> Path:
    """Atomically replace ``path`` with ``text`` (no newline translation); returns the path."""
    return atomic_write_bytes(path, text.encode(encoding))


def _json_default(obj: Any) -> Any:
    """Convert numpy scalars/arrays and paths, which ``json`` cannot encode by itself."""
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    raise TypeError(f"object of type {type(obj).__name__} is not JSON serializable")


def atomic_write_json(
    path: str | os.PathLike[str],
    obj: Any,
    *,
    default: Callable[[Any], Any] | None = None,
    indent: int | None = 2,
) -> Path:
    """Atomically write ``obj`` as JSON (sorted keys, `indent` (None: one line), trailing
    newline).

    numpy scalars and arrays are converted to plain Python values; ``default`` overrides that.
    """
    text = json.dumps(obj, sort_keys=True, indent=indent, default=default or _json_default)
    text += "\n"
    return atomic_write_text(path, text)


def atomic_save_npz(path: str | os.PathLike[str], **arrays: Any) -> Path:
    """Atomically write ``arrays`` with ``np.savez_compressed`` to exactly ``path``.

    Unlike ``np.savez_compressed(str)``, no ``.npz`` suffix is appended to ``path``. Object
    arrays are refused (they would need pickle).
    """
    converted = {key: np.asarray(value) for key, value in arrays.items()}
    for key, arr in converted.items():
        if arr.dtype.hasobject:
            raise TypeError(f"array {key!r} has object dtype; refusing to pickle it")
    with _atomic_file(path) as fh:
        np.savez_compressed(fh, **converted)
    return Path(path)
