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
def quiet_stdout() -> Iterator[None]:
    """Silence what PyBullet's C code prints to file descriptor 1 (banner, URDF merge logs)."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, ValueError, OSError):  # no real stdout (captured), nothing to do
        yield
        return
    sys.stdout.flush()
    saved = os.dup(fd)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
        yield
    finally:
        _flush_c_stdio()  # C's stdout buffer would otherwise reach the real fd at exit
        os.dup2(saved, fd)
        os.close(devnull)
        os.close(saved)


with quiet_stdout():
    import pybullet

__all__ = ["pybullet", "quiet_stdout"]
