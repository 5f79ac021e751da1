"""The pybullet module, imported without the build banner its C code prints on stdout."""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
from collections.abc import Iterator


def _flush_c_stdio() -> None:
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):
        pass


@contextlib.contextmanager
def quiet_stdout(stream=None) -> Iterator[None]:
    """Silence what PyBullet's C code prints to a file descriptor (stdout by default: URDF merge
    logs; the import banner goes to stderr)."""
    stream = stream or sys.stdout
    try:
        fd = stream.fileno()
    except (AttributeError, ValueError, OSError):  # no real file (captured), nothing to do
        yield
        return
    stream.flush()
    saved = os.dup(fd)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
        yield
    finally:
        _flush_c_stdio()
        os.dup2(saved, fd)
        os.close(devnull)
        os.close(saved)


with quiet_stdout(sys.stderr):
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

__all__ = ["BulletClient", "pybullet", "quiet_stdout"]
