"""yarpdatadumper-format dumps, writer side: one folder per port with ``info.log``/``data.log``.

Layout (as written by YARP's ``yarpdatadumper``)::

    <root>/icubSim_skin_left_hand_comp/info.log   Type: Bottle;  Stamp: tx;  [t] /port [connected]
    <root>/icubSim_skin_left_hand_comp/data.log   <seq> <tx> [<rx>] <bottle payload>

Times are seconds (``%.6f``); ``seq`` is the envelope count (-1 when a message had no envelope).
:func:`dump_folder_name`, :func:`unique_dump_folder`, :func:`format_floats` (the float styles
of :data:`FLOAT_STYLES`), :class:`PortDumpWriter`, :class:`DumpSet`. The reader is
:mod:`devrobot.io.dump_reader`.
"""

from __future__ import annotations

import functools
import math
import operator
import os
import re
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from devrobot.io.atomic import atomic_write_text
from devrobot.io.dump_problems import DumpFormatError
from devrobot.io.dump_reader import DATA_LOG, INFO_LOG, check_stamp, read_info_log

__all__ = [
    "FLOAT_STYLES",
    "DumpSet",
    "PortDumpWriter",
    "dump_folder_name",
    "format_floats",
    "unique_dump_folder",
]

#: Float styles of :func:`format_floats` (``PortsConfig.float_style``), one per YARP printer.
FLOAT_STYLES = ("repr", "g15", "yarp2", "yarp3")


def _check_style(style: str) -> str:
    if style not in FLOAT_STYLES:
        raise ValueError(f"float_style must be one of {FLOAT_STYLES}, got {style!r}")
    return style


# --------------------------------------------------------------------------------------------
# Folder names
# --------------------------------------------------------------------------------------------

_FOLDER_BAD_CHARS = re.compile(r'[/\\:*?|<>"]')


def dump_folder_name(port_name: str) -> str:
    """Folder name yarpdatadumper uses for ``port_name``.

    The leading ``/`` is dropped; remaining ``/`` and any of ``\\ : * ? | < > "`` become ``_``:
    ``/icubSim/skin/left_hand_comp`` -> ``icubSim_skin_left_hand_comp``.
    """
    name = port_name[1:] if port_name.startswith("/") else port_name
    name = _FOLDER_BAD_CHARS.sub("_", name)
    if not name.strip() or name in (".", ".."):
        raise ValueError(f"port name {port_name!r} gives no usable folder name")
    return name


def unique_dump_folder(
    root: str | os.PathLike[str], port_name: str, *, create: bool = True
) -> Path:
    """First free folder ``<root>/<name>``, ``<name>_00001``, ``<name>_00002``, ...

    With ``create`` (default) the folder is created here, so two writers can never get the
    same folder; without it only a currently free path is returned.
    """
    root = Path(root)
    base = dump_folder_name(port_name)
    if create:
        root.mkdir(parents=True, exist_ok=True)
    for i in range(100_000):
        candidate = root / (base if i == 0 else f"{base}_{i:05d}")
        if create:
            try:
                candidate.mkdir()
            except FileExistsError:
                continue
            return candidate
        if not candidate.exists():
            return candidate
    raise FileExistsError(f"no free dump folder name for {port_name!r} under {root}")


# --------------------------------------------------------------------------------------------
# Float formatting
# --------------------------------------------------------------------------------------------

_INTLIKE_TOKEN = re.compile(r"(?<!\S)([+-]?\d+)(?!\S)")
_TRAILING_ZEROS = re.compile(r"(\.\d)(\d*?)0+(?!\S)")


_SMALL_INT_TEXT = np.array([f"{i}.0" for i in range(256)], dtype=object)


@functools.lru_cache(maxsize=16)
def _zeros_text(n: int) -> str:
    return " ".join(["0.0"] * n)


def format_floats(values: Any, style: str = "repr") -> str:
    """Bottle text for a 1-D float array: values separated by single spaces.

    ``style``: ``"repr"`` shortest round-trip repr (bit-exact on reading back), ``"g15"``
    ``%.15g`` always with a ``.`` or exponent (``59.0``), ``"yarp2"`` ``%f`` with trailing
    zeros stripped but ``.0`` kept (``59.0``, ``0.7286``, ``-0.0``; lossy below 1e-6),
    ``"yarp3"`` what YARP >= 3.3.3 writes: ``%.21g`` (``DECIMAL_DIG`` significant digits on
    x86-64) with ``.0`` added to a number printed without point or exponent
    (``0.728600000000000029843``, ``59.0``, ``-0.0``, ``1.00000000000000000818e-05``; 21 >= 17
    digits, so bit-exact on reading back).
    """
    arr = np.asarray(values, dtype=np.float64)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    elif arr.ndim != 1:
        raise ValueError(f"expected a 1-D array of values, got shape {arr.shape}")
    if style not in FLOAT_STYLES:
        raise ValueError(f"float_style must be one of {FLOAT_STYLES}, got {style!r}")
    if arr.size and not arr.any() and not np.signbit(arr).any():
        return _zeros_text(arr.size)  # an idle skin port: "0.0" in every style
    if arr.size and 0.0 <= arr.min() and arr.max() <= 255.0:
        # Skin ports: small non-negative integers read "12.0" in every style; a table is 4x
        # faster than formatting each float.
        ints = arr.astype(np.int64)
        if np.array_equal(ints, arr) and not np.signbit(arr).any():
            return " ".join(_SMALL_INT_TEXT[ints].tolist())
    items = arr.tolist()
    if style == "repr":
        return " ".join(map(float.__repr__, items))
    if style == "g15":
        return _INTLIKE_TOKEN.sub(r"\1.0", " ".join(map("%.15g".__mod__, items)))
    if style == "yarp2":
        return _TRAILING_ZEROS.sub(r"\1\2", " ".join(map("%f".__mod__, items)))
    if style == "yarp3":
        return _INTLIKE_TOKEN.sub(r"\1.0", " ".join(map("%.21g".__mod__, items)))
    raise ValueError(f"float_style must be one of {FLOAT_STYLES}, got {style!r}")


# --------------------------------------------------------------------------------------------
# Writer
# --------------------------------------------------------------------------------------------


def _append_fsync(path: Path, data: bytes) -> int:
    """Append ``data`` to ``path`` durably; on failure cut the file back. Returns the new size."""
    with open(path, "ab") as fh:
        start = os.fstat(fh.fileno()).st_size
        try:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        except BaseException:
            try:
                fh.truncate(start)
            except OSError:
                pass
            raise
        return os.fstat(fh.fileno()).st_size


def _truncate_at_line_boundary(path: Path, size: int) -> None:
    """Cut ``path`` to ``size`` bytes, which must be 0 or just after a newline."""
    if size < 0:
        raise ValueError(f"{path}: cannot truncate to a negative size ({size})")
    if not path.exists():
        if size == 0:
            path.touch()
            return
        raise DumpFormatError(f"{path}: missing, cannot resume at byte {size}")
    with open(path, "r+b") as fh:
        actual = os.fstat(fh.fileno()).st_size
        if size > actual:
            raise DumpFormatError(
                f"{path}: checkpoint size {size} bytes exceeds the file size {actual} bytes"
            )
        if size > 0:
            fh.seek(size - 1)
            if fh.read(1) != b"\n":
                raise DumpFormatError(f"{path}: byte {size} is not at the end of a line")
        fh.truncate(size)
        fh.flush()
        os.fsync(fh.fileno())


class PortDumpWriter:
    """Appends one port's messages to ``<root>/<folder>/data.log`` in yarpdatadumper format.

    Lines are buffered in memory by :meth:`write` and reach the disk (fsync'ed) on
    :meth:`flush`, whose returned byte size is what a checkpoint records for :meth:`reopen`.
    """

    def __init__(
        self,
        root: str | os.PathLike[str],
        port_name: str,
        *,
        stamp: str = "tx",
        float_style: str = "repr",
        remote: str | None = None,
        folder: str | None = None,
        data_type: str = "Bottle",
    ) -> None:
        self.port_name = port_name
        self.stamp_mode = check_stamp(stamp)
        self.float_style = _check_style(float_style)
        self.remote = remote if remote is not None else port_name
        root = Path(root)
        if folder is None:
            self._path = unique_dump_folder(root, port_name)
        else:
            self._path = root / folder
            self._path.mkdir(parents=True, exist_ok=True)
        info_path = self._path / INFO_LOG
        if info_path.exists():
            existing = read_info_log(info_path).stamp
            if existing is not None and existing != stamp:
                raise ValueError(f"{info_path}: existing dump has Stamp {existing}, not {stamp}")
        else:
            atomic_write_text(info_path, f"Type: {data_type};\nStamp: {stamp};\n")
        self._data_path = self._path / DATA_LOG
        with open(self._data_path, "ab") as fh:
            self._size = os.fstat(fh.fileno()).st_size
        self._buffer: list[str] = []
        self._last_values: tuple | None = None  # (shape, bytes) of the last values written
        self._last_payload = ""
        self._closed = False

    @property
    def path(self) -> Path:
        """The port folder."""
        return self._path

    @property
    def data_path(self) -> Path:
        """``<folder>/data.log``."""
        return self._data_path

    @property
    def info_path(self) -> Path:
        """``<folder>/info.log``."""
        return self._path / INFO_LOG

    @property
    def size(self) -> int:
        """Bytes of ``data.log`` on disk as of the last flush."""
        return self._size

    @property
    def pending(self) -> int:
        """Number of buffered lines not yet flushed."""
        return len(self._buffer)

    @property
    def closed(self) -> bool:
        """True after :meth:`close`."""
        return self._closed

    def connect_event(self, time_s: float, connected: bool = True) -> None:
        """Append ``[<time_s>] <remote> [connected|disconnected]`` to ``info.log`` (time in s)."""
        state = "connected" if connected else "disconnected"
        line = f"[{float(time_s):.6f}] {self.remote} [{state}]\n"
        _append_fsync(self.info_path, line.encode("utf-8"))

    def write(self, seq: int, stamp: float, values: Any, rx: float | None = None) -> None:
        """Buffer one message: envelope count ``seq``, time ``stamp`` (s), 1-D float ``values``.

        ``stamp`` is the tx time (or the rx time for ``stamp="rx"``); ``rx`` (s) is required
        exactly when the writer stamps ``"tx+rx"``.
        """
        if self._closed:
            raise ValueError(f"write to closed dump writer for {self.port_name}")
        seq = operator.index(seq)
        if not math.isfinite(stamp):
            raise ValueError(f"timestamp must be finite, got {stamp!r}")
        if self.stamp_mode == "tx+rx":
            if rx is None or not math.isfinite(rx):
                raise ValueError(f"stamp='tx+rx' needs a finite rx time, got {rx!r}")
            head = f"{seq} {stamp:.6f} {rx:.6f}"
        else:
            if rx is not None:
                raise ValueError(f"rx given but the writer stamps {self.stamp_mode!r} only")
            head = f"{seq} {stamp:.6f}"
        # A port often repeats its last values (a held arm, an idle skin): reuse that text.
        arr = np.asarray(values, dtype=np.float64)
        key = (arr.shape, arr.tobytes())
        if key == self._last_values:
            payload = self._last_payload
        else:
            payload = format_floats(arr, self.float_style)
            self._last_values, self._last_payload = key, payload
        self._buffer.append(f"{head} {payload}\n" if payload else f"{head}\n")

    def flush(self) -> int:
        """Append buffered lines to ``data.log`` with fsync; returns its size in bytes."""
        if self._buffer:
            data = "".join(self._buffer).encode("ascii")
            self._size = _append_fsync(self._data_path, data)
            self._buffer.clear()
        return self._size

    def close(self, time_s: float | None = None) -> None:
        """Flush, then log a ``[disconnected]`` event at ``time_s`` (s) when given."""
        if self._closed:
            return
        self.flush()
        if time_s is not None:
            self.connect_event(time_s, connected=False)
        self._closed = True

    def __enter__(self) -> PortDumpWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"PortDumpWriter({self.port_name!r}, path={str(self._path)!r}, size={self._size})"

    @classmethod
    def reopen(
        cls,
        folder: str | os.PathLike[str],
        *,
        truncate_to: int,
        float_style: str = "repr",
        port_name: str | None = None,
        remote: str | None = None,
    ) -> PortDumpWriter:
        """Resume an existing dump: cut ``data.log`` back to ``truncate_to`` bytes and append.

        ``truncate_to`` is the size :meth:`flush` returned at the last checkpoint; it must be 0
        or fall just after a newline. Stamp mode, data type and port come from ``info.log``.
        """
        folder = Path(folder)
        info = read_info_log(folder / INFO_LOG)
        _truncate_at_line_boundary(folder / DATA_LOG, int(truncate_to))
        name = port_name or info.port_name or "/" + folder.name
        return cls(
            folder.parent,
            name,
            stamp=info.stamp or "tx",
            float_style=float_style,
            remote=remote if remote is not None else (info.port_name or name),
            folder=folder.name,
            data_type=info.type or "Bottle",
        )


class DumpSet:
    """Several :class:`PortDumpWriter` under one root, keyed by port name."""

    def __init__(
        self, root: str | os.PathLike[str], *, stamp: str = "tx", float_style: str = "repr"
    ) -> None:
        self.root = Path(root)
        self.stamp = check_stamp(stamp)
        self.float_style = _check_style(float_style)
        self._writers: dict[str, PortDumpWriter] = {}

    def add(
        self,
        port_name: str,
        *,
        remote: str | None = None,
        folder: str | None = None,
        stamp: str | None = None,
        float_style: str | None = None,
    ) -> PortDumpWriter:
        """Create the writer for ``port_name`` (a new unique folder unless ``folder`` is given)."""
        if port_name in self._writers:
            raise KeyError(f"port {port_name!r} already has a writer")
        writer = PortDumpWriter(
            self.root,
            port_name,
            stamp=stamp or self.stamp,
            float_style=float_style or self.float_style,
            remote=remote,
            folder=folder,
        )
        self._writers[port_name] = writer
        return writer

    def __getitem__(self, port_name: str) -> PortDumpWriter:
        return self._writers[port_name]

    def __contains__(self, port_name: object) -> bool:
        return port_name in self._writers

    def __iter__(self) -> Iterator[str]:
        return iter(self._writers)

    def __len__(self) -> int:
        return len(self._writers)

    def write(
        self, port_name: str, seq: int, stamp: float, values: Any, rx: float | None = None
    ) -> None:
        """Buffer one message on ``port_name`` (see :meth:`PortDumpWriter.write`)."""
        self._writers[port_name].write(seq, stamp, values, rx)

    def connect_all(self, time_s: float, connected: bool = True) -> None:
        """Log a connection event at ``time_s`` (s) on every port."""
        for writer in self._writers.values():
            writer.connect_event(time_s, connected)

    def flush_all(self) -> dict[str, int]:
        """Flush every writer; returns ``{port: data.log size in bytes}``."""
        return {port: writer.flush() for port, writer in self._writers.items()}

    def checkpoint(self) -> dict[str, dict[str, Any]]:
        """Flush all and return JSON-able ``{port: {"folder": name, "size": bytes}}`` for resume."""
        sizes = self.flush_all()
        return {
            port: {"folder": self._writers[port].path.name, "size": size}
            for port, size in sizes.items()
        }

    def close_all(self, time_s: float | None = None) -> None:
        """Close every writer (``[disconnected]`` events at ``time_s`` s when given)."""
        for writer in self._writers.values():
            writer.close(time_s)

    def __enter__(self) -> DumpSet:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close_all()

    @classmethod
    def resume(
        cls,
        root: str | os.PathLike[str],
        state: Mapping[str, Mapping[str, Any]],
        *,
        float_style: str = "repr",
    ) -> DumpSet:
        """Reopen every writer recorded by :meth:`checkpoint`, truncating to the recorded sizes."""
        dumps = cls(root, float_style=float_style)
        for port, entry in state.items():
            writer = PortDumpWriter.reopen(
                dumps.root / str(entry["folder"]),
                truncate_to=int(entry["size"]),
                float_style=float_style,
                port_name=port,
            )
            dumps._writers[port] = writer
        return dumps
