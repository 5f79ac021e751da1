"""Fault injection: real dump folders, each with one kind of bad input at a known line.

Every case writes ``info.log`` and ``data.log`` as yarpdatadumper does, damages the data at a
known line, reads the folder with ``read_port_dump`` and checks the count and first line of the
problem, that the summary names the file and the line, that the rows kept are exactly the good
ones (seq, stamp and values compared bit for bit, so a shifted row cannot pass) and that
``strict=True`` raises ``DumpFormatError`` naming ``file:line``. A hypothesis test interleaves
random garbage lines into a valid log.
"""

from __future__ import annotations

import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from devrobot.io.dump_problems import DumpFormatError
from devrobot.io.dump_reader import read_port_dump

PORT = "/icub/skin/left_hand_comp"
WIDTH = 4
N_GOOD = 20
INFO = f"Type: Bottle;\nStamp: tx;\n[999.500000] {PORT} [connected]\n"


def bits(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.int64)


@dataclass
class Msg:
    """One message: what is written and what must be read back."""

    seq: int
    stamp: float
    values: list[float]

    def line(self) -> str:
        return f"{self.seq} {self.stamp:.6f} " + " ".join(map(repr, self.values))


def good_messages() -> list[Msg]:
    """Distinct values in every row, so a row read from the wrong line is always noticed."""
    return [
        Msg(i, 1000.0 + 0.01 * i, [i + 0.25, -(i + 0.5), 1e-3 * (i + 1), 100.0 * i + 0.125])
        for i in range(N_GOOD)
    ]


def write_folder(root: Path, data: str | None, info: str | None = INFO) -> Path:
    folder = root / "some_dump_folder"  # deliberately unlike the port name
    folder.mkdir()
    if info is not None:
        (folder / "info.log").write_text(info)
    if data is not None:
        (folder / "data.log").write_text(data)
    return folder


def assert_rows(d, expected: list[Msg], line_numbers: list[int]) -> None:
    assert len(d) == len(expected) == len(line_numbers)
    assert d.seq.tolist() == [m.seq for m in expected]
    assert d.line_numbers.tolist() == line_numbers
    assert np.array_equal(bits(d.stamp), bits([float(f"{m.stamp:.6f}") for m in expected]))
    values = np.array([m.values for m in expected], dtype=np.float64).reshape(-1, WIDTH)
    assert np.array_equal(bits(d.values), bits(values))


@dataclass
class Fault:
    """Replace or insert data.log lines; ``kept`` lists the good messages that must survive."""

    kind: str
    line: int  # 1-based line of the first occurrence in the damaged file
    count: int = 1
    replace: dict[int, str] = field(default_factory=dict)  # 0-based message index -> text
    insert: dict[int, str] = field(default_factory=dict)  # 0-based position -> text
    cut_last: str | None = None  # unterminated text replacing the last message
    flagged: dict[int, Msg] = field(default_factory=dict)  # rows kept with odd header fields
    message: str = "expected"

    def build(self) -> tuple[str, list[Msg], list[int]]:
        """``(data.log text, kept messages, their line numbers)``."""
        msgs = good_messages()
        entries: list[tuple[str, Msg | None]] = []
        for i, m in enumerate(msgs):
            if i in self.flagged:
                entries.append((self.flagged[i].line(), self.flagged[i]))
            elif i in self.replace:
                entries.append((self.replace[i], None))
            else:
                entries.append((m.line(), m))
        for pos in sorted(self.insert, reverse=True):
            entries.insert(pos, (self.insert[pos], None))
        text = "".join(t + "\n" for t, _ in entries)
        if self.cut_last is not None:
            entries[-1] = (self.cut_last, None)
            text = "".join(t + "\n" for t, _ in entries[:-1]) + self.cut_last
        kept = [(m, k + 1) for k, (_, m) in enumerate(entries) if m is not None]
        return text, [m for m, _ in kept], [k for _, k in kept]


def _shifted(i: int, **changes) -> Msg:
    m = good_messages()[i]
    return Msg(changes.get("seq", m.seq), changes.get("stamp", m.stamp), m.values)


FAULTS = {
    # truncated last line: cut mid-number, and cut where it still looks complete
    "truncated_mid_token": Fault(
        "truncated_line", 20, cut_last="19 1000.190000 19.25 -19.5 0.02 19", message="expected 6"
    ),
    "truncated_looks_complete": Fault(
        "truncated_line", 20, cut_last="19 1000.190000 19.25 -19.5 0.02 1900.1"
    ),
    "truncated_in_header": Fault("truncated_line", 20, cut_last="19 1000.19"),
    # a line with the wrong number of values
    "one_value_missing": Fault(
        "wrong_width", 6, replace={5: "5 1000.050000 5.25 -5.5 0.006"}, message="expected 6 fields"
    ),
    "one_value_too_many": Fault("wrong_width", 8, replace={7: good_messages()[7].line() + " 1.0"}),
    "three_short_lines": Fault(
        "wrong_width",
        3,
        count=3,
        replace={2: "2 1000.020000", 9: "9 1000.090000 1.0", 15: "15"},
    ),
    # seq -1 with one field too many is a --txTime line only when its tx is the empty 0
    "minus_one_one_too_many": Fault(
        "wrong_width", 6, replace={5: "-1 1000.050000 5.25 -5.5 0.006 500.125 7.0"}
    ),
    "inserted_short_line": Fault("wrong_width", 11, insert={10: "10 1000.095 1.0 2.0"}),
    # non-numeric tokens
    "word_in_payload": Fault(
        "non_numeric",
        4,
        replace={3: "3 1000.030000 3.25 abc 0.004 300.125"},
        message="expected a number, got 'abc'",
    ),
    "two_dots": Fault("non_numeric", 10, replace={9: "9 1000.090000 9.25 -9.5 0.0.1 900.125"}),
    "hex_number": Fault("non_numeric", 10, replace={9: "9 1000.090000 0x10 -9.5 0.01 900.125"}),
    "underscore_number": Fault(
        "non_numeric", 12, replace={11: "11 1000.110000 1_000 -11.5 0.012 1100.125"}
    ),
    "non_integer_seq": Fault(
        "non_numeric",
        13,
        replace={12: "12.5 1000.120000 12.25 -12.5 0.013 1200.125"},
        message="expected an integer sequence number, got '12.5'",
    ),
    "word_seq": Fault("non_numeric", 2, replace={1: "x1 1000.010000 1.25 -1.5 0.002 100.125"}),
    "nan_stamp": Fault(
        "non_numeric",
        7,
        replace={6: "6 nan 6.25 -6.5 0.007 600.125"},
        message="expected finite timestamps, got 'nan'",
    ),
    "unbalanced_bottle": Fault(
        "non_numeric",
        9,
        replace={8: "8 1000.080000 (8.25 -8.5 0.009 800.125"},
        message="expected balanced parentheses",
    ),
    "unterminated_string": Fault(
        "non_numeric", 9, replace={8: '8 1000.080000 "8.25 -8.5 0.009 800.125'}
    ),
    "binary_junk": Fault("non_numeric", 5, insert={4: "\x00\x01\x02 \x7f ? ? ? ?"}),
    "blank_line": Fault(
        "blank_line", 6, insert={5: ""}, message="expected a message, got a blank line"
    ),
    # sequence numbers and timestamps: the rows are kept, the anomaly counted
    "duplicated_seq": Fault(
        "seq_duplicate",
        9,
        flagged={8: _shifted(8, seq=7)},
        message="expected sequence number > 7, got 7",
    ),
    "decreasing_seq": Fault(
        "seq_decreasing",
        12,
        flagged={11: _shifted(11, seq=4)},
        message="expected sequence number > 10, got 4",
    ),
    "time_jumps_back": Fault(
        "time_backwards",
        15,
        flagged={14: _shifted(14, stamp=999.0)},
        message="expected timestamp >= 1000.130000, got 999.000000",
    ),
    "time_jumps_back_twice": Fault(
        "time_backwards",
        5,
        count=2,
        flagged={4: _shifted(4, stamp=1000.0), 17: _shifted(17, stamp=1000.15)},
    ),
}


@pytest.mark.parametrize("name", sorted(FAULTS))
def test_fault_is_counted_located_and_rows_stay_aligned(tmp_path: Path, name: str):
    fault = FAULTS[name]
    text, kept, kept_lines = fault.build()
    folder = write_folder(tmp_path, text)
    data_path = str(folder / "data.log")

    dump = read_port_dump(folder)
    p = dump.data.problems
    assert dump.port_name == PORT
    assert p.source == data_path
    assert p[fault.kind] == fault.count, p.summary()
    assert p.first_line[fault.kind] == fault.line
    assert p.first_message[fault.kind].startswith(fault.message)
    others = {k: v for k, v in p.counts.items() if v and k != fault.kind}
    assert not others, f"unexpected problems: {others}"
    summary = p.summary()
    assert summary.startswith(f"{data_path}: ")
    assert f"{fault.kind} x{fault.count} (first at line {fault.line})" in summary
    assert p.n_accepted == len(kept)
    assert_rows(dump.data, kept, kept_lines)

    with pytest.raises(DumpFormatError) as excinfo:
        read_port_dump(folder, strict=True)
    assert str(excinfo.value).startswith(f"{data_path}:{fault.line}: {fault.message}")


def test_clean_folder_has_no_problem_and_strict_passes(tmp_path: Path):
    msgs = good_messages()
    folder = write_folder(tmp_path, "".join(m.line() + "\n" for m in msgs))
    dump = read_port_dump(folder, strict=True)
    assert dump.data.problems.ok and not dump.warnings
    assert_rows(dump.data, msgs, list(range(1, N_GOOD + 1)))


def test_several_kinds_in_one_file_are_each_counted_with_their_first_line(tmp_path: Path):
    lines = [m.line() for m in good_messages()]
    lines[2] = "2 1000.020000 1.0"  # wrong_width, line 3
    lines[5] = "5 1000.050000 a b c d"  # non_numeric, line 6
    lines[8] = "7" + lines[8][1:]  # seq_duplicate, line 9 (seq 7 after 7)
    lines[12] = "12 1000.120000 1.0"  # wrong_width again, line 13
    text = "\n".join(lines[:-1]) + "\n" + lines[-1][:-3]  # truncated_line, line 20
    folder = write_folder(tmp_path, text)
    data_path = str(folder / "data.log")
    p = read_port_dump(folder).data.problems
    expected = {
        "wrong_width": (2, 3),
        "non_numeric": (1, 6),
        "seq_duplicate": (1, 9),
        "truncated_line": (1, 20),
    }
    assert {k: (p[k], p.first_line[k]) for k in expected} == expected
    assert p.total_rejected == 4 and p.total_flagged == 1 and p.n_accepted == 16
    assert p.summary() == (
        f"{data_path}: 4 lines rejected: wrong_width x2 (first at line 3), non_numeric x1 "
        "(first at line 6), truncated_line x1 (first at line 20); 1 anomaly kept: "
        "seq_duplicate x1 (first at line 9)"
    )
    with pytest.raises(DumpFormatError, match=rf"^{re.escape(data_path)}:3: expected 6 fields"):
        read_port_dump(folder, strict=True)


@pytest.mark.parametrize(
    ("data", "blank"),
    [("", 0), ("\n\n\n", 3), ("   \n\t\n", 2)],
    ids=["empty_file", "newlines_only", "whitespace_only"],
)
def test_empty_stream(tmp_path: Path, data: str, blank: int):
    folder = write_folder(tmp_path, data)
    data_path = str(folder / "data.log")
    d = read_port_dump(folder).data
    p = d.problems
    assert p["empty_stream"] == 1 and p.first_line["empty_stream"] == 1
    assert p["blank_line"] == blank and p.total_rejected == blank
    assert len(d) == 0 and d.values.shape == (0, 0) and d.stamp.shape == (0,)
    assert p.summary().startswith(f"{data_path}: empty stream (no messages)")
    with pytest.raises(DumpFormatError, match=rf"^{re.escape(data_path)}:1: expected"):
        read_port_dump(folder, strict=True)


def test_missing_data_log_is_an_empty_stream(tmp_path: Path):
    folder = write_folder(tmp_path, None)
    data_path = folder / "data.log"
    dump = read_port_dump(folder)
    assert dump.data.problems["empty_stream"] == 1 and len(dump.data) == 0
    assert f"{data_path}: missing" in dump.warnings
    with pytest.raises(DumpFormatError, match=rf"^{re.escape(str(data_path))}:1: expected a data"):
        read_port_dump(folder, strict=True)


def test_missing_info_log(tmp_path: Path):
    msgs = good_messages()
    folder = write_folder(tmp_path, "".join(m.line() + "\n" for m in msgs), info=None)
    info_path = folder / "info.log"
    dump = read_port_dump(folder)
    assert dump.warnings == [f"{info_path}: missing; port name taken from the folder name"]
    assert dump.port_name == folder.name and dump.data.problems.ok
    assert dump.data.stamp_mode is None  # no Stamp: line to read: one time, kind unknown
    assert_rows(dump.data, msgs, list(range(1, N_GOOD + 1)))
    with pytest.raises(DumpFormatError, match=rf"^{re.escape(str(info_path))}:1: expected an info"):
        read_port_dump(folder, strict=True)


# ----------------------------------------------------------------------------- property


def _fmt(x: float, style: str) -> str:
    """One number as some YARP version prints it."""
    if style == "repr":
        return repr(x)
    if style == "g15":
        return f"{x:.15g}"
    if style == "g21":
        return f"{x:.21g}"
    if style == "f_stripped":
        text = f"{x:f}".rstrip("0")  # YARP 2: "%f", trailing zeros stripped, ".0" kept
        return text + "0" if text.endswith(".") else text
    return str(int(x)) if abs(x) < 2**53 and x == int(x) else repr(x)  # "int"


_STYLES = ["repr", "g15", "g21", "f_stripped", "int"]
_WORD = st.text(alphabet="ghjkmqwxyz@#%&", min_size=1, max_size=6)  # never a number


@st.composite
def valid_log(draw):
    """``(width, stamp mode, lines, expected (seq, stamps, values) per line)``."""
    width = draw(st.integers(min_value=1, max_value=6))
    mode = draw(st.sampled_from(["tx", "rx", "tx+rx"]))
    n = draw(st.integers(min_value=2, max_value=25))
    t = draw(st.floats(min_value=0.0, max_value=1e6))
    seq = draw(st.integers(min_value=0, max_value=1000))
    lines, expected = [], []
    for _ in range(n):
        t += draw(st.sampled_from([0.0, 0.001, 0.01, 0.5]))
        t6 = float(f"{t:.6f}")
        no_envelope = draw(st.integers(min_value=0, max_value=7)) == 0
        if no_envelope:
            s = -1
        else:
            seq += draw(st.integers(min_value=1, max_value=3))
            s = seq
        if mode == "tx+rx":
            tx = 0.0 if no_envelope else t6  # an empty envelope's tx time
            stamps = [tx, t6]
            head = f"{s} {tx:.6f} {t6:.6f}"
        else:
            stamps = [t6]
            head = f"{s} {t6:.6f}"
        numbers = draw(
            st.lists(
                st.floats(allow_nan=False, allow_infinity=False, width=64),
                min_size=width,
                max_size=width,
            )
        )
        tokens = [_fmt(x, draw(st.sampled_from(_STYLES))) for x in numbers]
        if width >= 2 and draw(st.booleans()):  # a nested bottle: flattened in order
            k = draw(st.integers(min_value=1, max_value=width - 1))
            tokens = ["(" + " ".join(tokens[:k]) + ")", *tokens[k:]]
            values = [float(x) for tok in tokens for x in tok.strip("()").split()]
        else:
            values = [float(tok) for tok in tokens]
        lines.append(f"{head} {' '.join(tokens)}")
        expected.append((s, stamps, values))
    return width, mode, lines, expected


@st.composite
def garbage_line(draw, width: int, header: int):
    """``(line, problem kind)`` for a line that can never be a valid message."""
    kind = draw(st.sampled_from(["blank", "short", "long", "word", "paren", "text"]))
    number = st.floats(allow_nan=False, allow_infinity=False).map(repr)
    total = width + header
    if kind == "blank":
        return draw(st.sampled_from(["", " ", "  \t "])), "blank_line"
    if kind in ("short", "long"):
        if kind == "short":
            k = draw(st.integers(min_value=1, max_value=total - 1))
        else:
            k = draw(st.integers(min_value=total + 1, max_value=total + 4))
        seq = str(draw(st.integers(min_value=0, max_value=10**6)))  # never -1 (see parser)
        return " ".join([seq] + draw(st.lists(number, min_size=k - 1, max_size=k - 1))), (
            "wrong_width"
        )
    if kind == "word":
        tokens = draw(st.lists(number, min_size=total, max_size=total))
        tokens[draw(st.integers(min_value=0, max_value=total - 1))] = draw(_WORD)
        return " ".join(tokens), "non_numeric"
    if kind == "paren":
        tokens = draw(st.lists(number, min_size=total, max_size=total))
        return "(" + " ".join(tokens), "non_numeric"
    # random printable text, made non-numeric by a trailing word
    chars = st.characters(min_codepoint=9, max_codepoint=126, exclude_characters="\n\r")
    line = draw(st.text(alphabet=chars, max_size=40)) + " " + draw(_WORD)
    if "(" in line or '"' in line or len(line.split()) == total:
        return line, "non_numeric"
    return line, "wrong_width"


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_property_garbage_interleaved_with_a_valid_log(data):
    width, mode, lines, expected = data.draw(valid_log())
    header = 3 if mode == "tx+rx" else 2
    n_garbage = data.draw(st.integers(min_value=1, max_value=len(lines) - 1))
    garbage = [data.draw(garbage_line(width, header)) for _ in range(n_garbage)]
    slots = data.draw(
        st.lists(
            st.integers(min_value=0, max_value=len(lines)),
            min_size=n_garbage,
            max_size=n_garbage,
        )
    )
    merged: list[tuple[str, object]] = [(ln, exp) for ln, exp in zip(lines, expected, strict=True)]
    for (text, kind), slot in sorted(zip(garbage, slots, strict=True), key=lambda g: -g[1]):
        merged.insert(slot, (text, kind))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "p"
        folder.mkdir()
        (folder / "info.log").write_text(
            f"Type: Bottle;\nStamp: {mode};\n[0.0] {PORT} [connected]\n"
        )
        (folder / "data.log").write_text("".join(text + "\n" for text, _ in merged))
        d = read_port_dump(folder).data
    p = d.problems
    # Every valid line kept, with its exact values, at its own line number.
    valid_at = [k + 1 for k, (_, what) in enumerate(merged) if not isinstance(what, str)]
    assert d.line_numbers.tolist() == valid_at, p.summary()
    assert d.seq.tolist() == [e[0] for e in expected]
    stamps = [d.tx, d.rx] if mode == "tx+rx" else [d.stamp]
    for k, col in enumerate(stamps):
        assert np.array_equal(bits(col), bits([e[1][k] for e in expected]))
    assert d.width == width
    assert np.array_equal(bits(d.values), bits([e[2] for e in expected]))
    # Every garbage line counted exactly once, under its kind, first line right.
    kinds = [(k + 1, what) for k, (_, what) in enumerate(merged) if isinstance(what, str)]
    for kind in {what for _, what in kinds}:
        at = [line for line, what in kinds if what == kind]
        assert p[kind] == len(at), (kind, p.summary())
        assert p.first_line[kind] == at[0]
    assert p.total_rejected == n_garbage and p.total_flagged == 0
    assert p.n_accepted == len(lines) and p.n_lines == len(merged)
