"""Fast path of the data.log reader: the plainly clean lines go to pandas' C parser.

:func:`devrobot.io.dump_reader.parse_data_log` (``engine="c"``, or ``"auto"`` on large
inputs) calls :func:`split_lines`, which sorts the lines of one ``data.log`` into

- *clean* lines, converted by ``pandas.read_csv(engine="c")`` in one call: every token a
  number, single spaces, one field count for all of them;
- *dirty* lines (everything else: blank, short or long, words, nested bottles, metadata, the
  unterminated last line, ...), returned as text for the careful path.

The careful path then treats the clean lines exactly as it would have (their token count is
exact, their values are those ``float(token)`` gives) and reports every dirty line as before,
so arrays, line numbers and problem counts do not depend on the route. How clean lines are
found cheaply:

1. The whole file (without an unterminated last line) goes to pandas as is. pandas refuses
   (raises, or gives a non-numeric column) whenever a line has more fields than the first,
   an empty field (blank line, doubled or edge space, short line), or a token that is not a
   number (words, ``nan``, ``(``, ``"``, ``Type:``, non-ASCII bytes, ``1_000``, ``0x10``,
   ``True`` ...). A numeric frame therefore means: every line is clean, no byte scan needed.
   The leftovers: a UTF-8 byte-order mark (pandas drops it, the careful path does not) sends
   the file to step 2; pandas guesses integer or float per chunk of lines, and an integer
   loses the sign of ``-0``, so a text with ``-0`` and a +0.0 in the table is read again with
   one dtype per column, integer columns holding a zero as floats (:func:`_read_table`).
2. Otherwise a vectorised scan over the bytes (numpy) marks the lines that hold only
   ``0-9 . + - e E`` and single inner spaces, takes those with the most common field count and
   hands them, joined, to pandas again; the rest are dirty. Lines whose plain characters are
   still no number (``1-2``, ``0.0.1``, ``.``) are found in pandas' text columns and made
   dirty for one more try; if pandas refuses again, or fewer than half of the lines are
   clean, everything goes to the careful path.

When the clean lines are not of the majority width of the whole file, the reader parses the
whole file carefully (:class:`devrobot.io.dump_reader._CleanWidthMismatch`).

Exactness: pandas >= 3.1 converts with ``fast_float`` (correctly rounded, the same double as
``float()``). A self-check on hard cases (subnormals, halfway cases, 20+ digits) runs once
(:func:`converter`): pandas' default converter if it passes, else
``float_precision="round_trip"`` (Python's own conversion, for older pandas) if that passes,
else no C route: :func:`split_lines` returns None and the careful path parses everything, as
it does without pandas.
"""

from __future__ import annotations

import csv
import io
import re
import warnings
from functools import lru_cache
from typing import Any

import numpy as np

from devrobot.io.dump_reader import _Lines, _majority

__all__ = ["MIN_BYTES", "MIN_BYTES_PER_FIELD", "as_bytes", "converter", "split_lines", "worth_it"]

#: ``engine="auto"`` takes the C route from this many bytes of data.log on ...
MIN_BYTES = 1 << 16
#: ... and from this many bytes per field of the first line (pandas' fixed cost per column;
#: measured break-even: ~55 kB for 18 fields, ~2 MB for a 386-field skin log).
MIN_BYTES_PER_FIELD = 4096
#: Step 2 is tried only when at least this fraction of the lines looks clean.
MIN_CLEAN_FRACTION = 0.5

_BOM = b"\xef\xbb\xbf"
#: A ``-0``, ``-00`` ... number token (``-0.5``, ``-01``, ``-0e3`` are not).
_MINUS_ZERO = re.compile(rb"-0+(?![0-9.eE])")
#: Bytes a clean line may hold (besides the newline): digits, ``. + - e E`` and spaces.
_PLAIN = np.zeros(256, dtype=bool)
_PLAIN[[ord(c) for c in "0123456789.+-eE "]] = True
_NOT_PLAIN = ~_PLAIN
_NOT_PLAIN[ord("\n")] = False

#: Numbers a converter must turn into the same doubles as ``float()`` (halfway cases,
#: subnormals, overflow, more digits than a double holds).
_HARD_NUMBERS = (
    "0.1",
    "0.3000000000000000444089209850062616169452667236328125",
    "1.700000000000000177635684",
    "1.0000000000000002220446049250313080847263336181640625",
    "0.72860000000000002984",
    "1.00000000000000000818e-05",
    "59.000000000000000000",
    "2.2250738585072011e-308",
    "2.2250738585072012e-308",
    "2.4703282292062328e-324",
    "4.9406564584124654e-324",
    "1.7976931348623157e308",
    "1.7976931348623158e308",
    "8.98846567431158e307",
    "7.0385307e-26",
    "9007199254740993.0",
    "123456789012345678901234567890.0",
    "1e23",
    "-0.0",
    "1e-400",
    "1e400",
    "-1.5e+300",
)


def _read_csv_kwargs() -> dict[str, Any]:
    """Options that make pandas read a data.log as yarpdatadumper wrote it, and nothing else."""
    return {
        "sep": " ",
        "header": None,
        "index_col": False,
        "engine": "c",
        "na_filter": False,  # "nan", "NA", "" ... are not numbers: such lines are dirty
        "quoting": csv.QUOTE_NONE,  # '"' is a quoted-string leaf: dirty
        "lineterminator": "\n",  # a lone '\r' is whitespace inside a line, as str.split() says
        "skip_blank_lines": False,  # blank lines give empty fields: dirty
        "compression": None,
    }


def _self_check(options: dict[str, Any]) -> bool:
    """Does pandas with ``options`` turn :data:`_HARD_NUMBERS` into ``float()``'s doubles?"""
    import pandas as pd

    text = "".join(f"{i} {x} {i}\n" for i, x in enumerate(_HARD_NUMBERS)).encode("ascii")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            frame = pd.read_csv(io.BytesIO(text), **_read_csv_kwargs(), **options)
        got = frame.to_numpy(dtype=np.float64)[:, 1]
    except (ValueError, TypeError, OverflowError):
        return False
    want = np.array([float(x) for x in _HARD_NUMBERS])
    return bool(np.array_equal(got.view(np.int64), want.view(np.int64)))


@lru_cache(maxsize=1)
def converter() -> dict[str, Any] | None:
    """Extra ``read_csv`` options for exact float conversion, or None (no pandas, or none
    exact): pandas' default converter when it passes the self-check, else ``round_trip``."""
    try:
        import pandas  # noqa: F401
    except ImportError:
        return None
    for options in ({}, {"float_precision": "round_trip"}):
        if _self_check(options):
            return options
    return None


def as_bytes(data: str | bytes | bytearray | memoryview) -> bytes | None:
    """``data`` as bytes (a str is UTF-8 encoded; None when it cannot be)."""
    if isinstance(data, bytes):
        return data
    if isinstance(data, (bytearray, memoryview)):
        return bytes(data)
    try:
        return data.encode("utf-8")
    except UnicodeEncodeError:
        return None


def worth_it(blob: bytes) -> bool:
    """True when ``blob`` is large enough for the C route to beat the careful one."""
    first = blob.find(b"\n", 0, 1 << 20)
    fields = blob.count(b" ", 0, first) + 1 if first > 0 else 1
    return len(blob) >= max(MIN_BYTES, MIN_BYTES_PER_FIELD * fields)


def _read_csv(
    body: bytes, options: dict[str, Any], *, chunked: bool, float_columns: list[int] | None = None
) -> Any:
    """``pandas.read_csv`` of ``body`` with :func:`_read_csv_kwargs`, or None if it raises."""
    import pandas as pd

    kwargs = {**_read_csv_kwargs(), **options, "low_memory": chunked}
    if float_columns:
        kwargs["dtype"] = dict.fromkeys(float_columns, np.float64)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return pd.read_csv(io.BytesIO(body), **kwargs)
    except (ValueError, TypeError, OverflowError, UnicodeError, IndexError):
        return None


def _numeric_table(frame: Any, refused: list[np.ndarray] | None) -> np.ndarray | None:
    """All columns of ``frame`` as one float64 column-major table; None if one is not numeric
    (then, with ``refused``, the rows whose text column holds a non-number are appended)."""
    if frame is None:
        return None
    kinds = [getattr(dt, "kind", "O") for dt in frame.dtypes]
    if not kinds:
        return None
    if any(k not in "iuf" for k in kinds):
        if refused is not None:
            refused.append(_unfloatable_rows(frame, [c for c, k in enumerate(kinds) if k == "O"]))
        return None
    return np.asfortranarray(frame.to_numpy(dtype=np.float64))


def _read_table(
    body: bytes, options: dict[str, Any], refused: list[np.ndarray] | None = None
) -> np.ndarray | None:
    """``body`` converted by pandas into a float64 ``(lines, fields)`` column-major table, or
    None when pandas refuses it or a column is not numeric.

    The fast read converts the columns chunk by chunk (``low_memory=True``), guessing integer
    or float per chunk. An integer reads ``"-0"`` as 0 where ``float()`` (the careful path)
    gives -0.0, so when the text has a ``-0`` and the table a +0.0 after the sequence numbers
    (column 0, an integer either way), the body is read again with one dtype per whole column
    and the integer columns holding a zero read as floats.
    """
    table = _numeric_table(_read_csv(body, options, chunked=True), refused)
    if table is None or b"-" not in body:  # one memchr; "-0" is slower to search for
        return table
    rest = table[:, 1:]
    zeros = rest == 0
    if not zeros.any() or np.signbit(rest[zeros]).all() or not _MINUS_ZERO.search(body):
        return table
    frame = _read_csv(body, options, chunked=False)
    if frame is None:
        return None
    ints = [c for c, dt in enumerate(frame.dtypes) if c > 0 and getattr(dt, "kind", "O") in "iu"]
    zero_ints = [c for c in ints if (frame.iloc[:, c].to_numpy() == 0).any()]
    if zero_ints:
        frame = _read_csv(body, options, chunked=False, float_columns=zero_ints)
        if frame is None or any(frame.dtypes.iloc[c].kind != "f" for c in zero_ints):
            return None
    return _numeric_table(frame, None)


def _unfloatable_rows(frame: Any, columns: list[int]) -> np.ndarray:
    """Rows of ``frame`` with a token ``float()`` refuses in one of the text ``columns``."""
    bad: set[int] = set()
    for c in columns:
        for r, token in enumerate(frame.iloc[:, c].tolist()):
            try:
                float(token)
            except (TypeError, ValueError):
                bad.add(r)
    return np.array(sorted(bad), dtype=np.int64)


class _BodyText:
    """Text of the lines of a newline-terminated ``body``, found when asked."""

    def __init__(
        self, body: bytes, starts: np.ndarray | None = None, ends: np.ndarray | None = None
    ) -> None:
        self.body = body
        self.starts, self.ends = starts, ends
        self._found: list[int] = []  # ends of the first lines, found with bytes.find

    def _bounds(self, i: int) -> tuple[int, int]:
        if self.ends is None and i < 1024:
            while len(self._found) <= i:
                start = self._found[-1] + 1 if self._found else 0
                self._found.append(self.body.index(b"\n", start))
            return (self._found[i - 1] + 1 if i else 0), self._found[i]
        if self.ends is None:
            self.ends = np.flatnonzero(np.frombuffer(self.body, dtype=np.uint8) == 10)
            self.starts = np.concatenate(([0], self.ends[:-1] + 1))
        assert self.starts is not None
        return int(self.starts[i]), int(self.ends[i])

    def line(self, i: int) -> str:
        """Line ``i`` (0-based) as the careful path sees it: decoded, ``\\r\\n`` -> ``\\n``."""
        start, end = self._bounds(i)
        text = self.body[start:end].decode("utf-8", errors="replace")
        return text[:-1] if text.endswith("\r") else text


class _TableLines:
    """Clean lines ``idx`` and the float64 table pandas converted them into (a row per line)."""

    def __init__(
        self, table: np.ndarray, idx: np.ndarray, text: _BodyText, body_line: np.ndarray | None
    ) -> None:
        self.idx = np.asarray(idx, dtype=np.int64)
        self.width = int(table.shape[1])
        self._table = table
        self._text = text
        self._body_line = body_line  # line of the body for each clean line (None: the same)

    def head(self, k: int) -> np.ndarray:
        return self._table[:, :k]

    def values(self, k: int) -> np.ndarray:
        return self._table[:, k:]

    def text(self, j: int) -> str:
        return self._text.line(j if self._body_line is None else int(self._body_line[j]))


def _tail_text(tail: bytes) -> list[str]:
    """The unterminated last line (kept as is: it has no ``\\n`` after a ``\\r``)."""
    return [tail.decode("utf-8", errors="replace")] if tail else []


def _join_lines(body: bytes, starts: np.ndarray, ends: np.ndarray, keep: np.ndarray) -> bytes:
    """The lines ``keep`` (a mask) of ``body``, newline-terminated, in order."""
    edges = np.flatnonzero(np.diff(np.concatenate(([0], keep.view(np.int8), [0]))))
    pieces = [body[starts[a] : ends[b - 1] + 1] for a, b in zip(edges[0::2], edges[1::2])]
    return pieces[0] if len(pieces) == 1 else b"".join(pieces)


def split_lines(blob: bytes) -> _Lines | None:
    """Clean lines converted by pandas, dirty ones as text; None: parse it all carefully."""
    options = converter()
    if options is None:
        return None
    k = blob.rfind(b"\n")
    if k < 0:
        return None
    body, tail = (blob, b"") if k == len(blob) - 1 else (blob[: k + 1], blob[k + 1 :])
    table = None if body.startswith(_BOM) else _read_table(body, options)
    if table is not None:  # step 1: every line clean
        m = len(table)
        n = m + (1 if tail else 0)
        dirty = _tail_text(tail)
        clean = _TableLines(table, np.arange(m), _BodyText(body), None)
        return _Lines(n, not tail, np.arange(m, n), dirty, "\n".join(dirty), clean)
    return _split_mixed(body, tail, options)


def _split_mixed(body: bytes, tail: bytes, options: dict[str, Any]) -> _Lines | None:
    """Step 2: find the plainly clean lines with a byte scan, convert them with pandas."""
    arr = np.frombuffer(body, dtype=np.uint8)
    ends = np.flatnonzero(arr == 10)
    n = int(ends.size)
    starts = np.concatenate(([0], ends[:-1] + 1))
    blank = ends == starts
    dirty = blank.copy()
    bad = np.flatnonzero(_NOT_PLAIN[arr])
    if bad.size:
        dirty[np.searchsorted(ends, bad)] = True
    spaces = np.flatnonzero(arr == 32)
    if spaces.size:
        doubled = spaces[1:][np.diff(spaces) == 1]
        if doubled.size:
            dirty[np.searchsorted(ends, doubled)] = True
    dirty |= ~blank & ((arr[starts] == 32) | (arr[ends - 1] == 32))  # edge spaces
    fields = np.diff(np.searchsorted(spaces, ends), prepend=0) + 1
    clean = ~dirty
    if not clean.any():
        return None
    clean &= fields == _majority(fields[clean])
    n_clean = int(clean.sum())
    if n_clean < MIN_CLEAN_FRACTION * n:
        return None
    refused: list[np.ndarray] = []
    table = _read_table(_join_lines(body, starts, ends, clean), options, refused)
    if table is None and refused and 0 < refused[0].size < n_clean:
        # Tokens of plain characters that are still no numbers ("1-2", "0.0.1", "."): those
        # lines are dirty too; one more try without them.
        clean[np.flatnonzero(clean)[refused[0]]] = False
        n_clean = int(clean.sum())
        table = _read_table(_join_lines(body, starts, ends, clean), options)
    if table is None or len(table) != n_clean:
        return None
    text = _BodyText(body, starts, ends)
    clean_idx = np.flatnonzero(clean)
    dirty_idx = np.flatnonzero(~clean)
    dirty_lines = [text.line(int(i)) for i in dirty_idx] + _tail_text(tail)
    total = n + (1 if tail else 0)
    if tail:
        dirty_idx = np.append(dirty_idx, n)
    return _Lines(
        total,
        not tail,
        dirty_idx,
        dirty_lines,
        "\n".join(dirty_lines),
        _TableLines(table, clean_idx, text, clean_idx),
    )
