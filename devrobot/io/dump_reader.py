"""yarpdatadumper-format dumps, reader side: ``info.log`` and ``data.log`` into arrays.

:func:`read_info_log`, :func:`parse_data_log`, :func:`read_port_dump`, :func:`find_port_dumps`
(the writer is :mod:`devrobot.io.dump_writer`, ports -> parts :mod:`devrobot.io.dump_parts`).
The reader never crashes on bad input and never drops a line silently: every rejected line or
anomaly is counted in a :class:`~devrobot.io.dump_problems.ProblemReport` (per file, first
line of each kind), and ``strict`` turns any of them into a
:class:`~devrobot.io.dump_problems.DumpFormatError` ``"file:line: ..."``.

Two paths, one result: large ``data.log`` files go first to pandas' C parser
(:mod:`devrobot.io.dump_fastpath`), which takes the lines that are plainly clean numbers; only
the other lines (and everything when pandas is missing or refuses) take the careful path
here, line by line. Arrays, line numbers, problem counts and messages are the same either way.

What YARP versions write, and how it is read:

- ``info.log``: ``Type: Bottle;`` (``Image;``, ``Image:jpg;``, ``Image:ppm; Video:avi(...);``,
  ``Depth;`` ... are not numbers: such folders are skipped with a message naming them), an
  optional ``Stamp: tx|rx|tx+rx;`` line (older versions have none: 1 or 2 times per line are
  then guessed), ``[<time>] <source port> [connected|disconnected]`` events. The port name is
  the source port of the first event, never our folder name.
- Early yarpdatadumpers wrote no info.log but put ``Type:`` and ``Source: /port [connected]``
  lines into data.log; they are read as metadata.
- ``data.log``: ``<seq> <tx|rx> <payload>`` or ``<seq> <tx> <rx> <payload>``; ``seq`` is -1
  for a message without envelope (never a sequence error); the payload is a bottle printed
  with any float style (``%f`` with zeros stripped, ``%.15g``, 17-21 significant digits,
  ``-0.0``, integers, ``nan``/``inf``), possibly nested ``( )`` with quoted strings.
"""

from __future__ import annotations

import math
import os
import re
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

from devrobot.io.dump_problems import DumpFormatError, ProblemReport, note

__all__ = [
    "DATA_LOG",
    "ENGINES",
    "INFO_LOG",
    "STAMP_MODES",
    "InfoLog",
    "ParsedLog",
    "PortDump",
    "check_stamp",
    "find_port_dumps",
    "parse_data_log",
    "parse_info_log",
    "read_info_log",
    "read_port_dump",
]

INFO_LOG = "info.log"
DATA_LOG = "data.log"
STAMP_MODES = ("tx", "rx", "tx+rx")


def check_stamp(stamp: str) -> str:
    """``stamp`` if it is one of :data:`STAMP_MODES`, else ValueError."""
    if stamp not in STAMP_MODES:
        raise ValueError(f"stamp must be one of {STAMP_MODES}, got {stamp!r}")
    return stamp


# --------------------------------------------------------------------------------------------
# info.log
# --------------------------------------------------------------------------------------------

_INFO_TYPE = re.compile(r"^\s*Type:\s*(.*?)\s*;?\s*$")
_INFO_STAMP = re.compile(r"^\s*Stamp:\s*(.*?)\s*;?\s*$")
_INFO_EVENT = re.compile(r"^\s*\[\s*([^\]\s]+)\s*\]\s+(\S+)\s+\[(connected|disconnected)\]\s*$")
# Early yarpdatadumper (no info.log yet): "Source: /port [connected]" lines inside data.log.
_INFO_SOURCE = re.compile(r"^\s*Source:\s*(\S+)\s+\[(connected|disconnected)\]\s*$")
#: Metadata lines an early yarpdatadumper wrote into data.log itself (see :func:`parse_data_log`).
_HEADER_LINE = re.compile(
    r"^\s*(?:Type:[^\n]*;|Stamp:[^\n]*;|Source:\s*\S+\s+\[(?:dis)?connected\]"
    r"|\[[^\]\n]*\]\s+\S+\s+\[(?:dis)?connected\])\s*$"
)
_STAMP_ALIASES = {"tx": "tx", "rx": "rx", "tx+rx": "tx+rx", "rx+tx": "tx+rx"}


@dataclass
class InfoLog:
    """Contents of an ``info.log``.

    ``type`` is the first item of the ``Type:`` line (``"Bottle"``, ``"Image"``,
    ``"Image:jpg"``, ``"Depth"``, ...; None when the line is missing) and ``type_extras`` the
    items after it (``Type: Image; Video:mkv(huffyuv);`` -> ``["Video:mkv(huffyuv)"]``).
    ``events`` holds ``(time_s, remote_port, connected)`` (``time_s`` NaN for the untimed
    ``Source: /port [connected]`` lines of early dumpers); ``unparsed`` holds
    ``(line_number, text)`` for lines that matched nothing.
    """

    type: str | None = None
    stamp: str | None = None
    port_name: str | None = None
    events: list[tuple[float, str, bool]] = field(default_factory=list)
    unparsed: list[tuple[int, str]] = field(default_factory=list)
    path: Path | None = None
    type_extras: list[str] = field(default_factory=list)

    @property
    def is_bottle(self) -> bool:
        """True for a Bottle dump (numbers per line); a missing ``Type:`` line counts as Bottle."""
        return self.type is None or self.type.strip().lower() == "bottle"


def parse_info_log(text: str, *, path: Path | None = None) -> InfoLog:
    """Parse ``info.log`` text (see :func:`read_info_log`)."""
    info = InfoLog(path=path)
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        m = _INFO_EVENT.match(line)
        if m:
            try:
                time_s = float(m.group(1))
            except ValueError:
                info.unparsed.append((number, raw))
                continue
            info.events.append((time_s, m.group(2), m.group(3) == "connected"))
            if info.port_name is None:
                info.port_name = m.group(2)
            continue
        m = _INFO_SOURCE.match(line)
        if m:
            info.events.append((math.nan, m.group(1), m.group(2) == "connected"))
            if info.port_name is None:
                info.port_name = m.group(1)
            continue
        m = _INFO_TYPE.match(line)
        if m and info.type is None:
            items = [item.strip() for item in m.group(1).split(";") if item.strip()]
            if items:
                info.type, info.type_extras = items[0], items[1:]
                continue
        m = _INFO_STAMP.match(line)
        if m and info.stamp is None and m.group(1).replace(" ", "") in _STAMP_ALIASES:
            info.stamp = _STAMP_ALIASES[m.group(1).replace(" ", "")]
            continue
        info.unparsed.append((number, raw))
    return info


def read_info_log(path: str | os.PathLike[str]) -> InfoLog:
    """Read ``info.log``: data type, stamp mode (None if the line is missing), connection events.

    ``port_name`` is the remote port of the first connection event (None when there is none).
    """
    p = Path(path)
    text = p.read_bytes().decode("utf-8", errors="replace")
    return parse_info_log(text, path=p)


# --------------------------------------------------------------------------------------------
# data.log parsing
# --------------------------------------------------------------------------------------------


@dataclass
class ParsedLog:
    """Arrays parsed from one ``data.log``; row ``i`` came from line ``line_numbers[i]``.

    ``stamp`` is ``tx`` when present, else ``rx``, else the single stamp of unknown kind
    (``stamp_mode`` None). Times are seconds; ``values`` has shape ``(n, width)``, float64 in
    column-major order (each value's time series contiguous, as the C parser delivers its
    columns; ``np.ascontiguousarray(values)`` gives rows contiguous), whichever engine parsed.
    """

    seq: np.ndarray
    tx: np.ndarray | None
    rx: np.ndarray | None
    stamp: np.ndarray
    values: np.ndarray
    problems: ProblemReport
    line_numbers: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    stamp_mode: str | None = None
    source: str = "<data.log>"
    #: ``(line_number, text)`` of metadata lines (early dumpers wrote ``Type:`` / ``Source:``
    #: lines into data.log); they are not data and not problems.
    metadata: list[tuple[int, str]] = field(default_factory=list)
    #: How the lines were read: ``"c"`` (pandas' C parser took the clean lines) or
    #: ``"careful"`` (every line here); ``careful_lines`` lines took the careful path.
    engine: str = "careful"
    careful_lines: int = 0

    def __len__(self) -> int:
        return int(self.seq.shape[0])

    @property
    def width(self) -> int:
        """Payload values per message."""
        return int(self.values.shape[1])


_IRREGULAR_WS = "\t\r\x0b\x0c\x1c\x1d\x1e\x1f"
_FIXED6 = re.compile(r"[+-]?\d+\.\d{6}\Z")
_BOTTLE_TOKEN = re.compile(r'\s*(?:(\()|(\))|"((?:[^"\\]|\\.)*)"|(")|([^\s()"]+))')
_CHUNK_LINES = 256
_MIN_BULK_LINES = 8
_STAMP_SAMPLE = 64
_STAMP_MAX_GAP_S = 1.0


def _to_float(token: str) -> float:
    """``float(token)`` restricted to what the bulk parser accepts (ASCII, no underscores)."""
    if not token.isascii() or "_" in token:
        raise ValueError(token)
    return float(token)


def _first_bad_token(tokens: Sequence[str]) -> str | None:
    for tok in tokens:
        try:
            _to_float(tok)
        except ValueError:
            return tok
    return None


def _convert_line(line: str, width: int) -> tuple[list[float] | None, int, str]:
    """Per-line fallback: ``(values, width, "")`` or ``(None, true_token_count, message)``."""
    tokens = line.split()
    if len(tokens) != width:
        return None, len(tokens), f"expected {width} fields, got {len(tokens)}"
    try:
        return [_to_float(t) for t in tokens], width, ""
    except ValueError:
        return None, width, f"expected a number, got {_first_bad_token(tokens)!r}"


def _convert_rows(
    lines: list[str], width: int
) -> tuple[np.ndarray, np.ndarray, dict[int, int], dict[int, str]]:
    """Convert lines expected to hold ``width`` tokens, in bulk with ``np.loadtxt``.

    Blocks that fail are bisected down to a few lines, which are converted one by one.
    Returns ``(out, ok, widths, messages)``: ``out`` has a row per line (garbage where not
    ``ok``); ``widths`` maps lines whose true token count is not ``width`` to that count;
    ``messages`` maps non-numeric lines to an ``expected ..., got ...`` description.
    """
    n = len(lines)
    ok = np.ones(n, dtype=bool)
    widths: dict[int, int] = {}
    messages: dict[int, str] = {}

    def load(lo: int, hi: int) -> np.ndarray | None:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                block = np.loadtxt(lines[lo:hi], dtype=np.float64, comments=None, ndmin=2)
        except ValueError:
            return None
        return block if block.shape == (hi - lo, width) else None

    whole = load(0, n) if n else np.zeros((0, width), dtype=np.float64)
    if whole is not None:
        return whole, ok, widths, messages
    out = np.empty((n, width), dtype=np.float64)

    def bulk(lo: int, hi: int) -> bool:
        block = load(lo, hi)
        if block is None:
            return False
        out[lo:hi] = block
        return True

    def one_by_one(lo: int, hi: int) -> None:
        for i in range(lo, hi):
            vals, true_width, msg = _convert_line(lines[i], width)
            if vals is not None:
                out[i] = vals
                continue
            ok[i] = False
            if true_width != width:
                widths[i] = true_width
            else:
                messages[i] = msg

    def bisect(lo: int, hi: int) -> None:
        if hi - lo <= _MIN_BULK_LINES:
            one_by_one(lo, hi)
        elif not bulk(lo, hi):
            mid = (lo + hi) // 2
            bisect(lo, mid)
            bisect(mid, hi)

    for lo in range(0, n, _CHUNK_LINES):
        bisect(lo, min(n, lo + _CHUNK_LINES))
    return out, ok, widths, messages


def _flatten_bottle(line: str) -> tuple[list[float] | None, int, str]:
    """Slow fallback for lines with nested lists ``( )`` or quoted strings.

    Numeric leaves are flattened in order; quoted strings are dropped and counted. Returns
    ``(numbers, n_strings, "")`` or ``(None, 0, message)`` for a malformed line or a bare
    non-numeric word. Vocabs ``[..]`` and blobs ``{..}`` are not understood yet.
    """
    numbers: list[float] = []
    n_strings = 0
    depth = 0
    pos = 0
    end = len(line.rstrip())
    while pos < end:
        m = _BOTTLE_TOKEN.match(line, pos)
        if m is None:  # pragma: no cover - the pattern matches any non-space character
            return None, 0, f"expected a bottle token, got {line[pos : pos + 20]!r}"
        pos = m.end()
        if m.group(1):
            depth += 1
        elif m.group(2):
            depth -= 1
            if depth < 0:
                return None, 0, "expected balanced parentheses, got an unmatched ')'"
        elif m.group(3) is not None:
            n_strings += 1
        elif m.group(4):
            return None, 0, "expected a closing '\"', got an unterminated string"
        else:
            tok = m.group(5)
            try:
                numbers.append(_to_float(tok))
            except ValueError:
                return None, 0, f"expected a number, got {tok!r}"
    if depth:
        return None, 0, f"expected balanced parentheses, got {depth} unclosed '('"
    return numbers, n_strings, ""


def _guess_n_stamps(lines: Sequence[str]) -> int:
    """2 when tokens 1 and 2 of every sampled line are ``%.6f`` times within 1 s, rising; else 1."""
    second: list[float] = []
    for line in lines:
        tokens = line.split(None, 3)
        if len(tokens) < 3 or not (_FIXED6.match(tokens[1]) and _FIXED6.match(tokens[2])):
            return 1
        t1, t2 = float(tokens[1]), float(tokens[2])
        if not abs(t2 - t1) <= _STAMP_MAX_GAP_S:
            return 1
        second.append(t2)
    if not second or any(b < a for a, b in zip(second[:-1], second[1:], strict=True)):
        return 1
    return 2


def _majority(widths: np.ndarray) -> int:
    """Most common width; ties go to the width that appears first."""
    if widths.size and widths.min() == widths.max():
        return int(widths[0])
    uniq, first, counts = np.unique(widths, return_index=True, return_counts=True)
    order = np.lexsort((first, -counts))
    return int(uniq[order[0]])


@dataclass
class _Rows:
    """Accepted rows: 0-based line ``idx``, ``head`` (seq and stamps), ``values`` (payload)."""

    idx: np.ndarray
    head: np.ndarray
    values: np.ndarray

    @classmethod
    def empty(cls, header: int, width: int) -> _Rows:
        return cls(
            np.zeros(0, dtype=np.int64),
            np.zeros((0, header), dtype=np.float64),
            np.zeros((0, width), dtype=np.float64),
        )

    @classmethod
    def from_table(cls, idx: np.ndarray, table: np.ndarray, header: int) -> _Rows:
        """Rows of a ``(n, header + width)`` float table."""
        return cls(np.asarray(idx, dtype=np.int64), table[:, :header], table[:, header:])

    def take(self, keep: np.ndarray) -> _Rows:
        return _Rows(self.idx[keep], self.head[keep], self.values[keep])

    @staticmethod
    def merge(parts: list[_Rows]) -> _Rows:
        """All rows of ``parts`` in line order."""
        parts = [p for p in parts if p.idx.size] or parts[:1]
        if len(parts) == 1:
            return parts[0]
        idx = np.concatenate([p.idx for p in parts])
        order = np.argsort(idx, kind="stable")
        head = np.concatenate([p.head for p in parts])[order]
        values = np.concatenate([p.values for p in parts])[order]
        return _Rows(idx[order], head, values)


class _CleanLines(Protocol):
    """Lines already converted by a C parser (see :mod:`devrobot.io.dump_fastpath`).

    Every one of them holds exactly ``width`` plain numbers separated by single spaces (or
    whitespace the careful path also splits on), no metadata, no nested bottle: the careful path
    would count and convert them the same way. The interface the parser needs: ``idx``
    (sorted 0-based line indices), ``width``, ``head(k)`` (the first ``k`` columns as a
    float64 ``(m, k)`` array), ``values(k)`` (the other columns, ``(m, width - k)``) and
    ``text(j)`` (the text of the ``j``-th of these lines).
    """

    idx: np.ndarray
    width: int

    def head(self, k: int) -> np.ndarray: ...

    def values(self, k: int) -> np.ndarray: ...

    def text(self, j: int) -> str: ...


class _CleanWidthMismatch(Exception):
    """The C-parsed lines do not have the majority width: parse everything carefully."""


@dataclass
class _Lines:
    """The lines of one data.log: ``dirty`` ones as text for the careful path, ``clean`` ones
    already converted (``clean`` None: every line is dirty, the careful path alone).

    ``dirty_text`` is the dirty lines' text (any joining: it only answers "is there a tab,
    ``(``, ``:`` ... anywhere"); ``terminated`` tells whether the file ended with a newline
    (if not, the last line is dirty).
    """

    n: int
    terminated: bool
    dirty_idx: np.ndarray
    dirty: list[str]
    dirty_text: str
    clean: _CleanLines | None = None

    def __post_init__(self) -> None:
        self.dirty_pos = np.full(self.n, -1, dtype=np.int64)
        self.dirty_pos[self.dirty_idx] = np.arange(self.dirty_idx.size)
        self.clean_pos = None
        if self.clean is not None:
            self.clean_pos = np.full(self.n, -1, dtype=np.int64)
            self.clean_pos[self.clean.idx] = np.arange(self.clean.idx.size)

    @classmethod
    def from_text(cls, text: str) -> _Lines:
        """All lines of ``text`` (already ``\\r\\n`` -> ``\\n``) for the careful path."""
        lines = text.split("\n")
        terminated = lines[-1] == ""
        if terminated:
            lines.pop()
        return cls(len(lines), terminated, np.arange(len(lines)), lines, text)

    def text(self, i: int) -> str:
        j = int(self.dirty_pos[i])
        if j >= 0:
            return self.dirty[j]
        assert self.clean is not None and self.clean_pos is not None
        return self.clean.text(int(self.clean_pos[i]))


def _empty_parsed(
    report: ProblemReport, n_stamps: int, stamp_mode: str | None, width: int, source: str
) -> ParsedLog:
    rows = _Rows.empty(1 + n_stamps, width)
    return _assemble(rows, n_stamps, stamp_mode, report, source)


def _assemble(
    rows: _Rows, n_stamps: int, stamp_mode: str | None, report: ProblemReport, source: str
) -> ParsedLog:
    seq = rows.head[:, 0].astype(np.int64)
    stamps = [np.ascontiguousarray(rows.head[:, 1 + k]) for k in range(n_stamps)]
    values = np.asfortranarray(rows.values, dtype=np.float64)
    tx = rx = None
    if stamp_mode == "tx+rx":
        tx, rx = stamps
    elif stamp_mode == "tx":
        tx = stamps[0]
    elif stamp_mode == "rx":
        rx = stamps[0]
    main = tx if tx is not None else rx if rx is not None else stamps[0]
    report.n_accepted = int(rows.idx.size)
    return ParsedLog(
        seq=seq,
        tx=tx,
        rx=rx,
        stamp=main,
        values=values,
        problems=report,
        line_numbers=rows.idx.astype(np.int64) + 1,
        stamp_mode=stamp_mode,
        source=source,
    )


#: ``engine`` values of :func:`parse_data_log`.
ENGINES = ("auto", "c", "careful")


def parse_data_log(
    data: str | bytes,
    *,
    stamp: str | None = None,
    source: str = "<data.log>",
    strict: bool = False,
    engine: str = "auto",
) -> ParsedLog:
    """Parse ``data.log`` text into arrays, counting every bad line in ``problems``.

    ``stamp``: ``"tx"``, ``"rx"`` or ``"tx+rx"`` (two times per line); None guesses 1 or 2
    stamps from the first lines (:func:`_guess_n_stamps`), reporting ``stamp_mode`` None for a
    single stamp. The payload width is the majority token count; lines of another width,
    non-numeric lines and an unterminated last line (yarpdatadumper ends every line with a
    newline, so it was cut mid-write: ``truncated_line``) are removed; duplicated/decreasing
    ``seq`` and backwards times are counted but kept.

    ``seq = -1`` marks a message without envelope: it is never checked against its
    neighbours. Such a line may carry one time more than the others (a ``--txTime`` dumper
    writes the empty envelope's ``0.000000`` tx time and then the rx time); it is kept, with
    the rx time as its stamp, and noted. With two stamps the tx column of ``-1`` lines (the
    empty envelope's time) is not checked for going back.

    ``Type:`` / ``Stamp:`` / ``Source: /port [connected]`` / ``[t] /port [connected]`` lines
    (early yarpdatadumpers wrote them into data.log) are metadata: kept in ``metadata``,
    counted in ``problems.n_metadata`` and noted, not parsed as data.
    With ``strict`` the first problem raises :class:`DumpFormatError` ``"source:line: ..."``.

    ``engine``: ``"c"`` hands the plainly clean lines to pandas' C parser and only the other
    lines to the careful path (:mod:`devrobot.io.dump_fastpath`), ``"careful"`` parses every
    line here (flat numeric lines in bulk with ``np.loadtxt``, lines with ``(`` or ``"`` with a
    tokenizer that flattens numeric leaves, see :func:`_flatten_bottle`), ``"auto"`` (default)
    is ``"c"`` for inputs large enough to repay pandas' fixed cost. All give the same arrays,
    line numbers and problem report; the C route falls back to the careful one whenever it
    cannot vouch for that (pandas missing, its float conversion not exact, too few clean
    lines of the majority width).
    """
    if stamp is not None:
        check_stamp(stamp)
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
    parsed = None
    if engine != "careful":
        from devrobot.io import dump_fastpath

        blob = dump_fastpath.as_bytes(data)
        if blob is not None and (engine == "c" or dump_fastpath.worth_it(blob)):
            lines = dump_fastpath.split_lines(blob)
            if lines is not None:
                parsed = _parse_lines(lines, stamp, source)
            if parsed is not None:
                parsed.engine, parsed.careful_lines = "c", len(lines.dirty)
    if parsed is None:
        if isinstance(data, (bytes, bytearray, memoryview)):
            text = bytes(data).decode("utf-8", errors="replace")
        else:
            text = data
        if "\r" in text:
            text = text.replace("\r\n", "\n")
        parsed = _parse_lines(_Lines.from_text(text), stamp, source)
        assert parsed is not None
        parsed.careful_lines = parsed.problems.n_lines
    if strict:
        parsed.problems.raise_first()
    return parsed


def _parse_lines(lines: _Lines, stamp: str | None, source: str) -> ParsedLog | None:
    """:func:`_parse`, rerun with exact token counts when the cheap ones misled it; None when
    C-parsed lines cannot be used (the caller then parses everything carefully)."""
    try:
        parsed = _parse(lines, stamp, source, exact=False)
        if parsed is None:  # the cheap token counts were misleading: count tokens exactly
            parsed = _parse(lines, stamp, source, exact=True)
            assert parsed is not None
    except _CleanWidthMismatch:
        return None
    return parsed


def _token_counts(lines: _Lines, exact: bool) -> np.ndarray:
    """Tokens per line. Cheap path (single spaces assumed) unless ``exact`` or odd whitespace.

    The cheap count overestimates lines with doubled or edge spaces; lines that disagree with
    the majority are recounted here, and the bulk converter catches the rest. C-parsed lines
    hold exactly ``clean.width`` tokens (their cheap count is exact).
    """
    n = lines.n
    dirty, idx, text = lines.dirty, lines.dirty_idx, lines.dirty_text
    m = len(dirty)
    counts = np.zeros(n, dtype=np.int64)
    if lines.clean is not None:
        counts[lines.clean.idx] = lines.clean.width
    if exact or not text.isascii() or any(ch in text for ch in _IRREGULAR_WS):
        counts[idx] = np.fromiter((len(ln.split()) for ln in dirty), dtype=np.int64, count=m)
        return counts
    cheap = np.fromiter((ln.count(" ") for ln in dirty), dtype=np.int64, count=m) + 1
    cheap[np.fromiter(map(len, dirty), dtype=np.int64, count=m) == 0] = 0
    counts[idx] = cheap
    nonzero = counts > 0
    if nonzero.any():
        w0 = _majority(counts[nonzero])
        for j in np.flatnonzero(cheap != w0):
            counts[idx[j]] = len(dirty[j].split())
    return counts


def _metadata_lines(lines: _Lines) -> dict[int, str]:
    """``{0-based line: text}`` of the metadata lines early yarpdatadumpers put in data.log."""
    # Every metadata line holds ':' or ']', numbers never do; one-character searches are fast.
    text = lines.dirty_text
    if ":" not in text and "]" not in text:
        return {}
    return {
        int(lines.dirty_idx[j]): ln.strip()
        for j, ln in enumerate(lines.dirty)
        if (":" in ln or "]" in ln) and _HEADER_LINE.match(ln)
    }


def _rescue_unenveloped(
    lines: _Lines, candidates: np.ndarray, width: int
) -> tuple[list[int], list[list[float]]]:
    """Lines ``-1 0.000000 <rx> <payload>`` among ``candidates`` (one time too many).

    A ``--txTime`` yarpdatadumper writes both the (empty) envelope's tx time, 0, and the rx
    time for a message without envelope. Returns the line indices and the rows
    ``[-1, rx, payload...]`` (``width`` fields).
    """
    kept: list[int] = []
    rows: list[list[float]] = []
    for i in candidates:
        tokens = lines.text(int(i)).split()
        if len(tokens) != width + 1 or tokens[0] != "-1":
            continue
        try:
            numbers = [_to_float(t) for t in tokens]
        except ValueError:
            continue
        if numbers[1] != 0.0:
            continue
        kept.append(int(i))
        rows.append([numbers[0], *numbers[2:]])
    return kept, rows


def _parse(lines: _Lines, stamp: str | None, source: str, exact: bool) -> ParsedLog | None:
    """Body of :func:`parse_data_log`; None asks for a rerun with ``exact`` token counts.

    Raises :class:`_CleanWidthMismatch` when C-parsed lines are not of the majority width.
    """
    stamp_mode = stamp
    report = ProblemReport(source=source)
    n = lines.n
    report.n_lines = n
    counts = _token_counts(lines, exact)
    clean = lines.clean
    dirty_mask = lines.dirty_pos >= 0

    # Lines that are neither data nor candidates for the width vote.
    metadata = _metadata_lines(lines)
    cut = n - 1 if not lines.terminated and lines.text(n - 1).strip() else None
    excluded = np.zeros(n, dtype=bool)
    if metadata:
        excluded[list(metadata)] = True
        report.n_metadata = len(metadata)
        i0 = min(metadata)
        report.notes.append(
            f"{len(metadata)} metadata line{'' if len(metadata) == 1 else 's'} "
            f"(Type:/Stamp:/Source: lines of an early yarpdatadumper) in data.log, first at "
            f"line {i0 + 1}: {metadata[i0]!r}; not data"
        )
    if cut is not None:
        excluded[cut] = True

    # Nested bottles / quoted strings: tokenized one by one (never among C-parsed lines).
    special: dict[int, tuple[list[float], int]] = {}
    bad_special: dict[int, str] = {}
    if "(" in lines.dirty_text or '"' in lines.dirty_text:
        for j, ln in enumerate(lines.dirty):
            i = int(lines.dirty_idx[j])
            if ("(" in ln or '"' in ln) and not excluded[i]:
                numbers, n_strings, msg = _flatten_bottle(ln)
                if numbers is None:
                    bad_special[i] = msg
                else:
                    special[i] = (numbers, n_strings)
                    counts[i] = len(numbers)
    is_special = np.zeros(n, dtype=bool)
    if special or bad_special:
        is_special[list(special) + list(bad_special)] = True
    bad_mask = np.zeros(n, dtype=bool)
    if bad_special:
        bad_mask[list(bad_special)] = True
    # Lines that take part in the width vote: not blank, not malformed, not excluded.
    voting = ((counts > 0) | is_special) & ~bad_mask & ~excluded

    n_stamps = 2 if stamp == "tx+rx" else 1
    if not voting.any():
        _report_blank(report, counts, is_special | excluded)
        _report_dict(report, "non_numeric", bad_special)
        _report_cut(report, lines, cut, None)
        if not bad_special:
            report.add("empty_stream", 1, "expected at least one message, got an empty stream")
        parsed = _empty_parsed(report, n_stamps, stamp_mode, 0, source)
        parsed.metadata = [(i + 1, metadata[i]) for i in sorted(metadata)]
        return parsed

    width = _majority(counts[voting])
    fast_idx = np.flatnonzero(voting & (counts == width) & ~is_special)
    if stamp is None:
        n_stamps = _guess_n_stamps([lines.text(int(i)) for i in fast_idx[:_STAMP_SAMPLE]])
        stamp_mode = "tx+rx" if n_stamps == 2 else None
    header = 1 + n_stamps

    bad_lines: dict[int, str] = {}
    rescued: list[int] = []
    rows = _Rows.empty(header, max(width - header, 0))
    if width >= header:
        if clean is not None and clean.width != width:
            raise _CleanWidthMismatch
        parts: list[_Rows] = []
        if clean is not None and clean.idx.size:
            parts.append(_Rows(clean.idx, clean.head(header), clean.values(header)))
        # Bulk conversion of the flat dirty lines.
        fast_dirty = fast_idx[dirty_mask[fast_idx]]
        if fast_dirty.size or not parts:
            if fast_dirty.size == len(lines.dirty):
                fast_lines = lines.dirty
            else:
                fast_lines = [lines.dirty[j] for j in lines.dirty_pos[fast_dirty]]
            fast_rows, fast_ok, true_widths, messages = _convert_rows(fast_lines, width)
            for j, msg in messages.items():
                bad_lines[int(fast_dirty[j])] = msg
            if true_widths:
                for j, w in true_widths.items():
                    counts[fast_dirty[j]] = w
                voting = ((counts > 0) | is_special) & ~bad_mask & ~excluded
                if not exact and (not voting.any() or _majority(counts[voting]) != width):
                    return None
            converted = _Rows.from_table(fast_dirty, fast_rows, header)
            parts.append(converted if fast_ok.all() else converted.take(fast_ok))
        # Nested lines of the right width.
        special_idx = np.array(sorted(i for i in special if counts[i] == width), dtype=np.int64)
        if special_idx.size:
            special_rows = np.array([special[int(i)][0] for i in special_idx], dtype=np.float64)
            parts.append(_Rows.from_table(special_idx, special_rows.reshape(-1, width), header))
            with_strings = [int(i) for i in special_idx if special[int(i)][1]]
            if with_strings:
                report.add(
                    "string_leaf",
                    with_strings[0] + 1,
                    "expected numeric leaves, got quoted strings (dropped)",
                    len(with_strings),
                )
        # Envelope-less lines of a --txTime dumper: one time more than the others.
        if n_stamps == 1 and stamp in (None, "tx"):
            candidates = np.flatnonzero(voting & (counts == width + 1) & ~is_special)
            if candidates.size:
                rescued, rescued_rows = _rescue_unenveloped(lines, candidates, width)
            if rescued:
                table = np.array(rescued_rows, dtype=np.float64).reshape(-1, width)
                parts.append(_Rows.from_table(np.array(rescued, dtype=np.int64), table, header))
                report.notes.append(
                    f"{len(rescued)} envelope-less line{'' if len(rescued) == 1 else 's'} "
                    f"(seq -1) with tx 0 and an rx time (yarpdatadumper --txTime), first at "
                    f"line {rescued[0] + 1}: kept with the rx time as stamp"
                )
        rows = _Rows.merge(parts)
        # Header fields: integral sequence number and finite timestamps.
        seq_col = rows.head[:, 0]
        bad_seq = ~np.isfinite(seq_col) | (seq_col != np.round(seq_col)) | (np.abs(seq_col) > 2**62)
        bad_time = ~np.isfinite(rows.head[:, 1:header]).all(axis=1)
        bad_head = bad_seq | bad_time
        if bad_head.any():
            for j in np.flatnonzero(bad_head):
                tokens = lines.text(int(rows.idx[j])).split()
                if bad_seq[j]:
                    msg = f"expected an integer sequence number, got {tokens[0]!r}"
                else:
                    msg = f"expected finite timestamps, got {' '.join(tokens[1:header])!r}"
                bad_lines[int(rows.idx[j])] = msg
            rows = rows.take(~bad_head)
    else:
        report.notes.append(f"majority width {width} is below the {header} header fields")

    # Everything not accepted, by kind.
    _report_blank(report, counts, is_special | excluded)
    bad_lines.update(bad_special)
    wrong = voting & (counts != width) if width >= header else voting.copy()
    if rescued:
        wrong[rescued] = False
    _report_cut(report, lines, cut, width)
    _report_dict(report, "non_numeric", bad_lines)
    wrong_idx = np.flatnonzero(wrong)
    if wrong_idx.size:
        i0 = int(wrong_idx[0])
        report.add(
            "wrong_width",
            i0 + 1,
            f"expected {width} fields, got {int(counts[i0])}",
            int(wrong_idx.size),
        )
    if width < header:
        parsed = _empty_parsed(report, n_stamps, stamp_mode, 0, source)
    else:
        parsed = _assemble(rows, n_stamps, stamp_mode, report, source)
        _check_order(parsed, [rows.head[:, 1 + k] for k in range(n_stamps)], report)
    parsed.metadata = [(i + 1, metadata[i]) for i in sorted(metadata)]
    return parsed


def _report_cut(report: ProblemReport, lines: _Lines, cut: int | None, width: int | None) -> None:
    """Report the unterminated last line (0-based ``cut``) as ``truncated_line``."""
    if cut is None:
        return
    got = len(lines.text(cut).split())
    expected = "a complete line" if width is None else f"{width} fields"
    report.add(
        "truncated_line",
        cut + 1,
        f"expected {expected} ending in a newline, got {got} field{'' if got == 1 else 's'} "
        "and no newline (cut mid-write)",
    )


def _report_blank(report: ProblemReport, counts: np.ndarray, not_blank: np.ndarray) -> None:
    blank_idx = np.flatnonzero((counts == 0) & ~not_blank)
    if blank_idx.size:
        report.add(
            "blank_line",
            int(blank_idx[0]) + 1,
            "expected a message, got a blank line",
            int(blank_idx.size),
        )


def _report_dict(report: ProblemReport, kind: str, by_line: Mapping[int, str]) -> None:
    """Report ``{0-based line: message}`` as one ``kind`` entry (first line, total count)."""
    if by_line:
        i0 = min(by_line)
        report.add(kind, i0 + 1, by_line[i0], len(by_line))


def _check_order(parsed: ParsedLog, stamp_cols: list[np.ndarray], report: ProblemReport) -> None:
    """Count duplicated/decreasing sequence numbers and timestamps that go back.

    Rows with ``seq == -1`` (no envelope) take no part in the sequence checks, nor in the tx
    check of a two-stamp log (their tx is the empty envelope's time).
    """
    seq = parsed.seq
    lines = parsed.line_numbers
    enveloped = np.flatnonzero(seq != -1)
    s = seq[enveloped]
    if s.size > 1:
        d = np.diff(s)
        for kind, hits in (
            ("seq_duplicate", np.flatnonzero(d == 0) + 1),
            ("seq_decreasing", np.flatnonzero(d < 0) + 1),
        ):
            if hits.size:
                j = int(hits[0])
                report.add(
                    kind,
                    int(lines[enveloped[j]]),
                    f"expected sequence number > {s[j - 1]}, got {s[j]}",
                    int(hits.size),
                )
    if seq.size < 2 or not stamp_cols:
        return
    back = np.zeros(seq.size, dtype=bool)
    first: tuple[int, float, float] | None = None  # (row, previous time, time)
    for k, col in enumerate(stamp_cols):
        use = enveloped if (k == 0 and len(stamp_cols) == 2) else np.arange(seq.size)
        if use.size < 2:
            continue
        sub = col[use]
        hit_pos = np.flatnonzero(np.diff(sub) < 0) + 1
        if not hit_pos.size:
            continue
        back[use[hit_pos]] = True
        j = int(hit_pos[0])
        if first is None or int(use[j]) < first[0]:
            first = (int(use[j]), float(sub[j - 1]), float(sub[j]))
    if first is not None:
        row, before, now = first
        report.add(
            "time_backwards",
            int(lines[row]),
            f"expected timestamp >= {before:.6f}, got {now:.6f}",
            int(back.sum()),
        )


# --------------------------------------------------------------------------------------------
# Folders
# --------------------------------------------------------------------------------------------


@dataclass
class PortDump:
    """One port folder read back: ``info.log`` contents and the parsed ``data.log``.

    ``skipped`` is the message (naming the folder) when the folder was not parsed because it
    holds no numeric bottles (``Type: Image;`` and the like); ``data`` is then empty.
    """

    folder: Path
    port_name: str
    info: InfoLog
    data: ParsedLog
    warnings: list[str] = field(default_factory=list)
    skipped: str | None = None


#: Bytes at the top of a data.log searched for an early dumper's Type:/Source: lines.
_HEAD_BYTES = 1 << 16


def _info_from_data_head(data_path: Path, head: bytes | None = None) -> InfoLog:
    """``Type:`` / ``Source:`` metadata at the top of ``data.log`` (early yarpdatadumper).

    Returns an empty :class:`InfoLog` when there is none (or no readable data.log).
    """
    if head is None:
        try:
            with open(data_path, "rb") as fh:
                head = fh.read(_HEAD_BYTES)
        except OSError:
            return InfoLog()
    lines = head[:_HEAD_BYTES].decode("utf-8", errors="replace").split("\n")
    if len(head) >= _HEAD_BYTES:
        lines.pop()  # may be cut
    found = [ln for ln in lines if _HEADER_LINE.match(ln)]
    return parse_info_log("\n".join(found)) if found else InfoLog()


def _skip_message(folder: Path, info: InfoLog) -> str:
    type_text = "; ".join([str(info.type), *info.type_extras])
    return (
        f"{folder}: skipped: 'Type: {type_text};' is not a Bottle dump "
        "(image/depth files, not numbers)"
    )


def read_port_dump(
    folder: str | os.PathLike[str], *, stamp: str | None = None, strict: bool = False
) -> PortDump:
    """Read ``<folder>/info.log`` and ``<folder>/data.log``.

    The stamp mode comes from ``stamp`` or else ``info.log``; problem reports name the real
    ``data.log`` path. A missing ``info.log`` or ``data.log`` gives a warning in
    ``PortDump.warnings`` (and an ``empty_stream`` for a missing ``data.log``), not an
    exception; ``strict`` raises :class:`DumpFormatError` ``"path:1: ..."`` instead (an early
    dumper's data.log with its own ``Type:`` line needs no info.log). A folder whose
    ``Type:`` is not ``Bottle`` (images, depth) is not parsed: ``PortDump.skipped`` and a
    warning name the folder, ``data`` is empty. The whole ``data.log`` is read into memory.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"{folder}: no such dump folder")
    notes: list[str] = []
    info_path = folder / INFO_LOG
    data_path = folder / DATA_LOG
    payload = data_path.read_bytes() if data_path.is_file() else None
    legacy = False
    if info_path.exists():
        info = read_info_log(info_path)
    else:
        info = _info_from_data_head(data_path, payload) if payload else InfoLog()
        legacy = info.type is not None or bool(info.events)
        if legacy:
            notes.append(
                f"{info_path}: missing; type and port read from the Type:/Source: lines in "
                f"{data_path} (early yarpdatadumper format)"
            )
        elif strict:
            raise DumpFormatError(f"{info_path}:1: expected an info.log file, got none")
        else:
            notes.append(f"{info_path}: missing; port name taken from the folder name")
    for number, raw in info.unparsed:
        notes.append(f"{info_path}:{number}: unrecognised line {raw.strip()!r}")
    if not info.is_bottle:
        message = _skip_message(folder, info)
        notes.append(message)
        report = ProblemReport(source=str(data_path), notes=[message])
        n_stamps = 2 if info.stamp == "tx+rx" else 1
        empty = _empty_parsed(report, n_stamps, info.stamp, 0, str(data_path))
        port = info.port_name or folder.name
        return PortDump(folder, port, info, empty, warnings=notes, skipped=message)
    if payload is None:
        if strict:
            raise DumpFormatError(f"{data_path}:1: expected a data.log file, got none")
        notes.append(f"{data_path}: missing")
        payload = b""
    parsed = parse_data_log(
        payload, stamp=stamp or info.stamp, source=str(data_path), strict=strict
    )
    if legacy and parsed.metadata:  # every Source: line, not only those near the top
        info = parse_info_log("\n".join(text for _, text in parsed.metadata))
    if info.port_name is None and info_path.exists():
        notes.append(f"{info_path}: no connection event; port name taken from the folder name")
    sources = sorted({remote for _, remote, _ in info.events})
    if len(sources) > 1:
        notes.append(
            f"{info.path or data_path}: connection events from {len(sources)} ports "
            f"({', '.join(sources)}); the port name is the first one, {info.port_name}"
        )
    port = info.port_name or folder.name
    return PortDump(folder=folder, port_name=port, info=info, data=parsed, warnings=notes)


def find_port_dumps(
    root: str | os.PathLike[str],
    *,
    warnings_out: list[str] | None = None,
    include_skipped: bool = False,
) -> dict[str, Path]:
    """Map the port name in each dump folder's ``info.log`` to the folder, searching ``root``.

    A folder is any directory (``root`` included) holding ``info.log`` or ``data.log``; its
    name plays no part unless nothing else names the port. Folders without ``info.log`` use
    an early dumper's ``Source:`` line at the top of ``data.log``, else the folder name, as
    do folders whose ``info.log`` has no connection event. Folders that are not Bottle dumps
    (``Type: Image;``, ...) are left out unless ``include_skipped``. Each of these cases and
    duplicate port names (the first folder in sorted order wins) is reported as a
    :class:`DumpWarning` or, when ``warnings_out`` is given, appended to it.
    """
    root = Path(root)
    folders = sorted(
        {p.parent for p in root.rglob(INFO_LOG)} | {p.parent for p in root.rglob(DATA_LOG)}
    )
    found: dict[str, Path] = {}
    for folder in folders:
        info_path = folder / INFO_LOG
        info: InfoLog | None = None
        if info_path.is_file():
            try:
                info = read_info_log(info_path)
            except OSError as exc:
                note(f"{info_path}: unreadable ({exc}); using the folder name", warnings_out)
            else:
                if info.port_name is None:
                    note(f"{info_path}: no connection event; using the folder name", warnings_out)
        else:
            info = _info_from_data_head(folder / DATA_LOG)
            if info.port_name is not None:
                note(
                    f"{folder}: no info.log; port name from the Source: line in data.log "
                    "(early yarpdatadumper format)",
                    warnings_out,
                )
            else:
                note(f"{folder}: no info.log; using the folder name", warnings_out)
        if info is not None and not info.is_bottle and not include_skipped:
            note(_skip_message(folder, info), warnings_out)
            continue
        key = (info.port_name if info is not None else None) or folder.name
        if key in found:
            note(f"{folder}: port {key!r} already dumped in {found[key]}; ignored", warnings_out)
            continue
        found[key] = folder
    return found
