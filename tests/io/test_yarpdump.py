"""yarpdatadumper writer/reader and atomic file helpers."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from devrobot.io import atomic
from devrobot.io.atomic import (
    atomic_save_npz,
    atomic_write_bytes,
    atomic_write_json,
    atomic_write_text,
)
from devrobot.io.dump_parts import PARTS, PortMappingError, map_ports_to_parts, part_of_port
from devrobot.io.dump_problems import DumpFormatError, DumpWarning
from devrobot.io.dump_reader import (
    find_port_dumps,
    parse_data_log,
    parse_info_log,
    read_info_log,
    read_port_dump,
)
from devrobot.io.dump_writer import (
    DumpSet,
    PortDumpWriter,
    dump_folder_name,
    format_floats,
    unique_dump_folder,
)

PORT = "/icubSim/skin/left_hand_comp"


def bits(a: np.ndarray) -> np.ndarray:
    """Bit pattern of a float64 array, for exact comparisons (-0.0 != 0.0)."""
    return np.ascontiguousarray(a, dtype=np.float64).view(np.int64)


def six(t: float) -> float:
    """A time as it reads back after ``%.6f``."""
    return float(f"{t:.6f}")


# ----------------------------------------------------------------------------- folder names


def test_dump_folder_name_follows_yarpdatadumper():
    assert dump_folder_name(PORT) == "icubSim_skin_left_hand_comp"
    assert dump_folder_name('/a:b*c?d|e>f<g"h\\i/j') == "a_b_c_d_e_f_g_h_i_j"
    assert dump_folder_name("noslash") == "noslash"
    with pytest.raises(ValueError):
        dump_folder_name("/")


def test_unique_dump_folder_appends_numeric_suffix(tmp_path: Path):
    names = [unique_dump_folder(tmp_path, PORT).name for _ in range(3)]
    assert names == [
        "icubSim_skin_left_hand_comp",
        "icubSim_skin_left_hand_comp_00001",
        "icubSim_skin_left_hand_comp_00002",
    ]
    assert all((tmp_path / n).is_dir() for n in names)
    free = unique_dump_folder(tmp_path, PORT, create=False)
    assert free.name == "icubSim_skin_left_hand_comp_00003" and not free.exists()


def test_writer_uses_unique_folder_and_writes_info_log(tmp_path: Path):
    w1 = PortDumpWriter(tmp_path, PORT)
    w2 = PortDumpWriter(tmp_path, PORT, stamp="tx+rx", remote="/sim/skin")
    assert w1.path.name == "icubSim_skin_left_hand_comp"
    assert w2.path.name == "icubSim_skin_left_hand_comp_00001"
    w2.connect_event(1.5)
    w2.close(time_s=3.25)
    text = (w2.path / "info.log").read_text()
    assert text == (
        "Type: Bottle;\nStamp: tx+rx;\n"
        "[1.500000] /sim/skin [connected]\n"
        "[3.250000] /sim/skin [disconnected]\n"
    )
    info = read_info_log(w2.path / "info.log")
    assert info.type == "Bottle" and info.stamp == "tx+rx"
    assert info.port_name == "/sim/skin"
    assert info.events == [(1.5, "/sim/skin", True), (3.25, "/sim/skin", False)]
    assert (w1.path / "data.log").exists()


def test_read_info_log_without_stamp_line(tmp_path: Path):
    p = tmp_path / "info.log"
    p.write_text("Type: Bottle;\n[1614.183] /icub/skin/torso_comp [connected]\ngarbage here\n")
    info = read_info_log(p)
    assert info.stamp is None
    assert info.port_name == "/icub/skin/torso_comp"
    assert info.events == [(1614.183, "/icub/skin/torso_comp", True)]
    assert info.unparsed == [(3, "garbage here")]


# ----------------------------------------------------------------------------- round trips


def _awkward_values(rng: np.random.Generator, n: int, width: int) -> np.ndarray:
    vals = rng.standard_normal((n, width)) * 10.0 ** rng.integers(-300, 300, (n, width))
    vals[0, :6] = [-0.0, 0.0, 5e-324, np.inf, -np.inf, 0.1 + 0.2]
    return vals


@pytest.mark.parametrize("stamp", ["tx", "rx", "tx+rx"])
def test_repr_round_trip_is_bit_exact(tmp_path: Path, stamp: str):
    rng = np.random.default_rng(1)
    n, width = 50, 12
    values = _awkward_values(rng, n, width)
    tx = 1000.0 + np.cumsum(rng.random(n))
    rx = tx + 0.001
    with PortDumpWriter(tmp_path, PORT, stamp=stamp) as w:
        w.connect_event(999.0)
        for i in range(n):
            w.write(i, tx[i], values[i], rx=rx[i] if stamp == "tx+rx" else None)
    dump = read_port_dump(w.path)
    d = dump.data
    assert dump.port_name == PORT
    assert d.problems.ok, d.problems.summary()
    assert d.stamp_mode == stamp
    assert np.array_equal(bits(d.values), bits(values))
    assert d.seq.dtype == np.int64 and d.seq.tolist() == list(range(n))
    expect_tx = np.array([six(t) for t in tx])
    expect_rx = np.array([six(t) for t in rx])
    if stamp == "tx":
        assert d.rx is None and np.array_equal(d.tx, expect_tx)
        assert np.array_equal(d.stamp, expect_tx)
    elif stamp == "rx":
        assert d.tx is None and np.array_equal(d.rx, expect_tx)
        assert np.array_equal(d.stamp, expect_tx)
    else:
        assert np.array_equal(d.tx, expect_tx) and np.array_equal(d.rx, expect_rx)
        assert np.array_equal(d.stamp, expect_tx)
    assert d.line_numbers.tolist() == list(range(1, n + 1))


def test_tx_rx_is_detected_without_stamp_hint(tmp_path: Path):
    w = PortDumpWriter(tmp_path, PORT, stamp="tx+rx")
    for i in range(5):
        w.write(i, 10.0 + i, [1.0, 2.0], rx=10.0005 + i)
    w.close()
    text = (w.path / "data.log").read_text()
    assert text.splitlines()[0] == "0 10.000000 10.000500 1.0 2.0"
    d = parse_data_log(text)
    assert d.stamp_mode == "tx+rx" and d.width == 2
    assert np.allclose(d.rx - d.tx, 0.0005)
    one = parse_data_log("0 10.000000 1.0 2.0\n1 10.010000 1.0 2.0\n")
    assert one.stamp_mode is None and one.tx is None and one.rx is None
    assert one.stamp.tolist() == [10.0, 10.01] and one.width == 2


def test_writer_float_styles_text(tmp_path: Path):
    vals = [59.0, 0.7286, -0.0, 1e-05, 1e20, 0.1 + 0.2, 3.0]
    assert format_floats(vals, "repr") == "59.0 0.7286 -0.0 1e-05 1e+20 0.30000000000000004 3.0"
    assert format_floats(vals, "g15") == "59.0 0.7286 -0.0 1e-05 1e+20 0.3 3.0"
    assert format_floats(vals, "yarp2") == (
        "59.0 0.7286 -0.0 0.00001 100000000000000000000.0 0.3 3.0"
    )
    assert format_floats([np.nan, np.inf], "g15") == "nan inf"
    w = PortDumpWriter(tmp_path, PORT, float_style="yarp2")
    w.write(7, 1.5, [59.0, 0.7286, -0.0])
    w.write(-1, 2.0, [])
    w.flush()
    assert (w.path / "data.log").read_text() == "7 1.500000 59.0 0.7286 -0.0\n-1 2.000000\n"
    with pytest.raises(ValueError):
        format_floats([[1.0]], "repr")
    with pytest.raises(ValueError):
        format_floats([1.0], "fancy")


def test_every_float_style_parses_to_expected_values():
    text = (
        "0 1.000000 59.0 0.7286 -0.0 1e-05 5.9000000000000003553 59 nan inf -inf\n"
        "1 1.100000 59.000000 0.728600 -0.000000 0.000010 5.9 +59 NaN Infinity -1E+2\n"
    )
    d = parse_data_log(text, stamp="tx")
    assert d.problems.ok
    row = [59.0, 0.7286, -0.0, 1e-05, 5.9, 59.0]
    assert d.values[0, :6].tolist() == row
    assert d.values[1, :6].tolist() == row
    assert np.signbit(d.values[:, 2]).all()
    assert np.isnan(d.values[:, 6]).all()
    assert d.values[:, 7].tolist() == [np.inf, np.inf]
    assert d.values[:, 8].tolist() == [-np.inf, -100.0]


@pytest.mark.parametrize("style", ["g15", "yarp2"])
def test_other_styles_round_trip_their_precision(tmp_path: Path, style: str):
    values = np.array([[0.5, 123.25, -7.0, 0.125, 0.0]])
    w = PortDumpWriter(tmp_path, PORT, float_style=style)
    w.write(0, 0.0, values[0])
    w.close()
    assert np.array_equal(read_port_dump(w.path).data.values, values)


def test_nested_bottle_fallback_flattens_numbers():
    text = '0 1.000000 (1.0 2.0) "label" 3.0\n1 2.000000 (4.0 (5.0)) 6.0\n2 3.000000 (7 8\n'
    d = parse_data_log(text, stamp="tx")
    assert d.values.tolist() == [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]
    assert d.problems["string_leaf"] == 1 and d.problems.first_line["string_leaf"] == 1
    assert d.problems["non_numeric"] == 1 and d.problems.first_line["non_numeric"] == 3


# ----------------------------------------------------------------------------- bad input


def _good(seq: int, t: float, width: int = 3) -> str:
    return f"{seq} {t:.6f} " + " ".join(f"{seq + k}.5" for k in range(width))


def test_each_bad_input_kind_is_counted_with_first_line():
    lines = [
        _good(0, 1.0),  # 1
        _good(1, 2.0),  # 2
        "2 3.000000 1.0 2.0",  # 3 wrong width
        _good(3, 4.0),  # 4
        "4 5.000000 1.0 oops 2.0",  # 5 non-numeric
        _good(5, 6.0),  # 6
        _good(5, 7.0),  # 7 seq duplicate
        "",  # 8 blank
        _good(4, 8.0),  # 9 seq decreasing
        _good(9, 7.5),  # 10 time backwards
        "10 9.000000 1.0 2.0 3.0 4.0",  # 11 wrong width
        "11.5 10.000000 1.0 2.0 3.0",  # 12 non-integer seq -> non_numeric
        _good(12, 11.0),  # 13
        "13 12.0000",  # 14 truncated (no newline)
    ]
    d = parse_data_log("\n".join(lines), stamp="tx", source="data.log")
    p = d.problems
    expected = {
        "wrong_width": (2, 3),
        "non_numeric": (2, 5),
        "blank_line": (1, 8),
        "truncated_line": (1, 14),
        "seq_duplicate": (1, 7),
        "seq_decreasing": (1, 9),
        "time_backwards": (1, 10),
    }
    for kind, (count, line) in expected.items():
        assert p[kind] == count, kind
        assert p.first_line[kind] == line, kind
    assert p["empty_stream"] == 0 and p["string_leaf"] == 0
    assert p.total_rejected == 6
    assert p.total_flagged == 3
    assert p.n_lines == 14 and p.n_accepted == 8
    assert d.line_numbers.tolist() == [1, 2, 4, 6, 7, 9, 10, 13]
    assert d.seq.tolist() == [0, 1, 3, 5, 5, 4, 9, 12]
    assert d.values.shape == (8, 3)
    assert p.summary() == (
        "data.log: 6 lines rejected: wrong_width x2 (first at line 3), non_numeric x2 (first at "
        "line 5), blank_line x1 (first at line 8), truncated_line x1 (first at line 14); "
        "3 anomalies kept: seq_duplicate x1 (first at line 7), seq_decreasing x1 (first at "
        "line 9), time_backwards x1 (first at line 10)"
    )
    as_dict = p.to_dict()
    json.dumps(as_dict)
    assert as_dict["counts"]["wrong_width"] == 2 and as_dict["first_line"]["non_numeric"] == 5
    assert p.first_message["wrong_width"] == "expected 5 fields, got 4"


def test_bad_lines_need_not_be_last_for_truncation_and_terminated_short_line_is_wrong_width():
    d = parse_data_log(_good(0, 1.0) + "\n0 1.0\n", stamp="tx")
    assert d.problems["wrong_width"] == 1 and d.problems["truncated_line"] == 0
    # yarpdatadumper ends every line with a newline: a last line without one was cut
    # mid-write even when it still looks complete (its last number may be cut short).
    d = parse_data_log(_good(0, 1.0) + "\n" + _good(1, 2.0), stamp="tx")
    assert d.problems["truncated_line"] == 1 and d.problems.first_line["truncated_line"] == 2
    assert len(d) == 1 and d.seq.tolist() == [0]
    assert d.problems.first_message["truncated_line"] == (
        "expected 5 fields ending in a newline, got 5 fields and no newline (cut mid-write)"
    )
    d = parse_data_log(_good(0, 1.0) + "\n   ", stamp="tx")  # trailing blanks: not a message
    assert d.problems["blank_line"] == 1 and d.problems["truncated_line"] == 0 and len(d) == 1


def test_unterminated_last_line_cut_mid_token_is_truncated():
    d = parse_data_log(_good(0, 1.0) + "\n" + "1 2.000000 1.5 2.5 3.5e", stamp="tx")
    assert d.problems["truncated_line"] == 1 and d.problems["non_numeric"] == 0
    assert d.problems.first_line["truncated_line"] == 2 and len(d) == 1
    d = parse_data_log(_good(0, 1.0) + "\n" + "1 2.000000 1.5 2.5 3.5e\n", stamp="tx")
    assert d.problems["truncated_line"] == 0 and d.problems["non_numeric"] == 1


def test_minus_one_seq_is_not_a_sequence_error():
    text = "".join(f"-1 {t:.6f} 1.0\n" for t in (1.0, 2.0, 3.0))
    d = parse_data_log(text, stamp="rx")
    assert d.problems.ok and d.seq.tolist() == [-1, -1, -1]
    assert d.rx.tolist() == [1.0, 2.0, 3.0] and d.tx is None


@pytest.mark.parametrize("blob", ["", b"", "\n\n", " \n"])
def test_empty_stream(blob):
    d = parse_data_log(blob, source="data.log")
    assert d.problems["empty_stream"] == 1
    assert len(d) == 0 and d.values.shape[0] == 0 and d.stamp.shape == (0,)
    assert d.problems.summary().startswith("data.log: empty stream")
    with pytest.raises(DumpFormatError, match=r"^data.log:1: expected"):
        parse_data_log(blob, source="data.log", strict=True)


def test_all_garbage_does_not_crash():
    d = parse_data_log("hello world\nfoo\n\x00\xff\n", stamp="tx")
    assert len(d) == 0
    assert d.problems.total_rejected == 3
    d = parse_data_log(b"\xff\xfe 1 2\n")
    assert d.problems.total_rejected == 1


def test_strict_raises_with_file_and_line():
    text = _good(0, 1.0) + "\n" + _good(1, 2.0) + "\n" + "2 3.000000 1.0 x 2.0\n"
    with pytest.raises(DumpFormatError, match=r"^data.log:3: expected a number, got 'x'$"):
        parse_data_log(text, stamp="tx", source="data.log", strict=True)
    text = _good(0, 1.0) + "\n" + _good(0, 2.0) + "\n"
    with pytest.raises(DumpFormatError, match=r"^d:2: expected sequence number > 0, got 0"):
        parse_data_log(text, stamp="tx", source="d", strict=True)
    parse_data_log(_good(0, 1.0) + "\n", stamp="tx", strict=True)  # clean input: no raise


def test_irregular_whitespace_is_parsed_exactly():
    text = "0  1.000000 1.0\t2.0 \n 1 2.000000 3.0   4.0\r\n2 3.000000 5.0 6.0\n"
    d = parse_data_log(text, stamp="tx")
    assert d.problems.ok, d.problems.summary()
    assert d.values.tolist() == [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]
    # Mostly doubled spaces: the cheap token count would pick the wrong majority.
    text = "".join(f"{i}  {i}.000000  1.0  2.0\n" for i in range(5)) + "5 5.000000 1.0\n"
    d = parse_data_log(text, stamp="tx")
    assert len(d) == 5 and d.width == 2 and d.problems["wrong_width"] == 1


_number = st.floats(allow_nan=False, allow_infinity=True, width=64)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    data=st.data(),
    width=st.integers(min_value=0, max_value=6),
    two_stamps=st.booleans(),
)
def test_property_valid_lines_round_trip(data, width: int, two_stamps: bool):
    rows = data.draw(st.lists(st.lists(_number, min_size=width, max_size=width), max_size=20))
    times = data.draw(
        st.lists(st.floats(min_value=0, max_value=1e9), min_size=len(rows), max_size=len(rows))
    )
    times = sorted(times)
    lines = []
    for i, (row, t) in enumerate(zip(rows, times, strict=True)):
        head = f"{i} {t:.6f} {t:.6f}" if two_stamps else f"{i} {t:.6f}"
        payload = format_floats(np.array(row, dtype=np.float64), "repr")
        lines.append(f"{head} {payload}\n" if payload else f"{head}\n")
    d = parse_data_log("".join(lines), stamp="tx+rx" if two_stamps else "tx")
    if not rows:
        assert d.problems["empty_stream"] == 1
        return
    assert d.problems.ok, d.problems.summary()
    values = np.array(rows, dtype=np.float64).reshape(len(rows), width)
    assert np.array_equal(bits(d.values), bits(values))
    assert d.tx.tolist() == [six(t) for t in times]
    assert d.seq.tolist() == list(range(len(rows)))


@settings(max_examples=150, deadline=None)
@given(
    garbage=st.lists(st.text(max_size=30), min_size=1, max_size=8),
    positions=st.lists(st.integers(min_value=0, max_value=12), min_size=1, max_size=8),
    stamp=st.sampled_from([None, "tx", "tx+rx"]),
    terminated=st.booleans(),
)
def test_property_garbage_never_crashes_and_is_counted(garbage, positions, stamp, terminated):
    lines = [_good(i, float(i)) for i in range(12)]
    for g, pos in zip(garbage, positions, strict=False):
        lines.insert(pos, g)
    text = "\n".join(lines) + ("\n" if terminated else "")
    d = parse_data_log(text, stamp=stamp)
    p = d.problems
    assert len(d) == p.n_accepted == d.values.shape[0] == d.seq.shape[0] == d.stamp.shape[0]
    if p["empty_stream"] == 0:
        assert p.n_accepted + p.total_rejected + p.n_metadata == p.n_lines
    assert isinstance(p.summary(), str)
    json.dumps(p.to_dict())


# ----------------------------------------------------------------------------- resume


def test_reopen_truncates_to_checkpoint(tmp_path: Path):
    w = PortDumpWriter(tmp_path, PORT, stamp="tx+rx")
    for i in range(5):
        w.write(i, float(i), [i, i + 0.5], rx=i + 0.001)
    size = w.flush()
    assert size == (w.path / "data.log").stat().st_size
    kept = (w.path / "data.log").read_bytes()
    for i in range(5, 9):  # written after the checkpoint, lost on "crash"
        w.write(i, float(i), [99.0, 99.0], rx=i + 0.001)
    w.flush()
    w2 = PortDumpWriter.reopen(w.path, truncate_to=size)
    assert w2.stamp_mode == "tx+rx" and w2.path == w.path and w2.size == size
    assert (w.path / "data.log").read_bytes() == kept
    for i in range(5, 7):
        w2.write(i, float(i), [i, i + 0.5], rx=i + 0.001)
    w2.close()
    d = read_port_dump(w.path).data
    assert d.problems.ok
    assert d.seq.tolist() == list(range(7))
    assert d.values[:, 0].tolist() == list(map(float, range(7)))
    with pytest.raises(DumpFormatError, match="not at the end of a line"):
        PortDumpWriter.reopen(w.path, truncate_to=size - 3)
    with pytest.raises(DumpFormatError, match="exceeds"):
        PortDumpWriter.reopen(w.path, truncate_to=10**9)


def test_dump_set_checkpoint_and_resume(tmp_path: Path):
    ports = ["/icubSim/skin/left_hand_comp", "/icubSim/skin/torso_comp"]
    ds = DumpSet(tmp_path, stamp="tx")
    for port in ports:
        ds.add(port)
    ds.connect_all(0.0)
    for i in range(3):
        for k, port in enumerate(ports):
            ds.write(port, i, 0.1 * i, np.full(4, float(k)))
    state = ds.checkpoint()
    assert set(state) == set(ports)
    assert state[ports[0]]["folder"] == "icubSim_skin_left_hand_comp"
    json.dumps(state)
    ds.write(ports[0], 3, 0.3, np.zeros(4))
    ds.flush_all()
    ds2 = DumpSet.resume(tmp_path, state)
    sizes = ds2.flush_all()
    assert sizes == {p: state[p]["size"] for p in ports}
    ds2.close_all(1.0)
    found = find_port_dumps(tmp_path)
    assert set(found) == set(ports)
    for k, port in enumerate(ports):
        d = read_port_dump(found[port]).data
        assert d.seq.tolist() == [0, 1, 2] and np.all(d.values == k)


def test_writer_argument_checks(tmp_path: Path):
    with pytest.raises(ValueError):
        PortDumpWriter(tmp_path, PORT, stamp="both")
    w = PortDumpWriter(tmp_path, PORT, stamp="tx+rx")
    with pytest.raises(ValueError):
        w.write(0, 1.0, [1.0])  # rx missing
    with pytest.raises(ValueError):
        w.write(0, float("nan"), [1.0], rx=1.0)
    with pytest.raises(TypeError):
        w.write(1.5, 1.0, [1.0], rx=1.0)  # type: ignore[arg-type]
    w.close()
    with pytest.raises(ValueError):
        w.write(0, 1.0, [1.0], rx=1.0)
    with pytest.raises(ValueError, match="Stamp"):
        PortDumpWriter(tmp_path, PORT, stamp="tx", folder=w.path.name)


# ----------------------------------------------------------------------------- folders


def test_find_port_dumps_uses_info_log_port_names(tmp_path: Path):
    w = PortDumpWriter(tmp_path / "run", "/dumper/left", remote=PORT)
    w.connect_event(0.5)
    w.close()
    lonely = tmp_path / "run" / "orphan"
    lonely.mkdir()
    (lonely / "data.log").write_text("0 1.000000 1.0\n")
    (tmp_path / "run" / "not_a_dump").mkdir()
    notes: list[str] = []
    found = find_port_dumps(tmp_path, warnings_out=notes)
    assert found == {PORT: w.path, "orphan": lonely}
    assert len(notes) == 1 and "orphan" in notes[0]
    with pytest.warns(DumpWarning, match="no info.log"):
        find_port_dumps(tmp_path)


def test_read_port_dump_names_the_real_file(tmp_path: Path):
    w = PortDumpWriter(tmp_path, PORT)
    w.connect_event(0.0)
    w.write(0, 1.0, [1.0, 2.0])
    w.close()
    with open(w.path / "data.log", "a") as fh:
        fh.write("1 2.000000 1.0\n")
    dump = read_port_dump(w.path)
    source = str(w.path / "data.log")
    assert dump.data.problems.source == source
    assert dump.data.problems.summary().startswith(f"{source}: 1 line rejected: wrong_width")
    with pytest.raises(
        DumpFormatError, match=rf"^{re.escape(source)}:2: expected 4 fields, got 3$"
    ):
        read_port_dump(w.path, strict=True)
    os.remove(w.path / "info.log")
    dump = read_port_dump(w.path)
    assert dump.port_name == w.path.name and dump.warnings
    assert dump.data.stamp_mode is None and len(dump.data) == 1


# ----------------------------------------------------------------------------- atomic


def _listing(d: Path) -> list[str]:
    return sorted(os.listdir(d))


def test_atomic_writes_leave_only_the_target(tmp_path: Path):
    atomic_write_text(tmp_path / "a.txt", "hello\n")
    atomic_write_bytes(tmp_path / "b.bin", b"\x00\x01")
    atomic_write_json(tmp_path / "c.json", {"b": np.int64(2), "a": np.arange(2), "p": tmp_path})
    atomic_save_npz(tmp_path / "d.state", x=np.arange(3.0), y=np.eye(2))
    assert _listing(tmp_path) == ["a.txt", "b.bin", "c.json", "d.state"]
    assert (tmp_path / "a.txt").read_text() == "hello\n"
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
    text = (tmp_path / "c.json").read_text()
    assert text == json.dumps({"a": [0, 1], "b": 2, "p": str(tmp_path)}, indent=2) + "\n"
    with np.load(tmp_path / "d.state", allow_pickle=False) as z:
        assert z["x"].tolist() == [0.0, 1.0, 2.0] and z["y"].shape == (2, 2)


def test_atomic_write_failure_keeps_old_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    target = tmp_path / "state.json"
    atomic_write_json(target, {"v": 1})
    with pytest.raises(TypeError):
        atomic_write_bytes(target, "not bytes")  # type: ignore[arg-type]
    assert json.loads(target.read_text()) == {"v": 1}
    assert _listing(tmp_path) == ["state.json"]

    def broken_replace(src, dst):
        raise OSError("disk on fire")

    monkeypatch.setattr(atomic.os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk on fire"):
        atomic_write_json(target, {"v": 2})
    monkeypatch.undo()
    assert json.loads(target.read_text()) == {"v": 1}
    assert _listing(tmp_path) == ["state.json"]
    with pytest.raises(TypeError, match="pickle"):
        atomic_save_npz(tmp_path / "o.npz", o=np.array([object()]))
    assert _listing(tmp_path) == ["state.json"]
    assert atomic.temp_path_for(target).name == f".state.json.tmp-{os.getpid()}"


# ----------------------------------------------------------------------------- YARP variants


def write_dump(folder: Path, data: str, info: str | None) -> Path:
    """A port folder as yarpdatadumper leaves it: ``info`` (None: no info.log) and data.log."""
    folder.mkdir(parents=True, exist_ok=True)
    if info is not None:
        (folder / "info.log").write_text(info)
    (folder / "data.log").write_text(data)
    return folder


def test_info_log_type_items_and_untimed_source_lines():
    info = parse_info_log("Type: Image; Video:mkv(huffyuv);\nStamp: rx;\n")
    assert info.type == "Image" and info.type_extras == ["Video:mkv(huffyuv)"]
    assert not info.is_bottle and info.stamp == "rx" and not info.unparsed
    info = parse_info_log("Type: Bottle;\nSource: /icub/torso/state:o [connected]\n")
    assert info.is_bottle and info.port_name == "/icub/torso/state:o" and info.stamp is None
    assert (
        len(info.events) == 1
        and np.isnan(info.events[0][0])
        and info.events[0][1:]
        == (
            "/icub/torso/state:o",
            True,
        )
    )
    assert parse_info_log("").is_bottle  # no Type: line: Bottle, as yarpdatadumper defaults


IMAGE_TYPES = ["Image;", "Image:ppm;", "Image:jpg;", "Image:png;", "Depth;", "DepthCompressed;",
               "Image; Video:mkv(huffyuv);", "Image:ppm; Video:avi(huffyuv);"]  # fmt: skip


@pytest.mark.parametrize("type_line", IMAGE_TYPES)
def test_image_dumps_are_skipped_with_a_message_naming_the_folder(tmp_path: Path, type_line):
    folder = write_dump(
        tmp_path / "cam",
        "0 1.000000 00000000.ppm [rgb]\n1 1.033000 00000001.ppm [rgb]\n",
        f"Type: {type_line}\nStamp: tx;\n[1.000000] /icub/cam/left [connected]\n",
    )
    dump = read_port_dump(folder, strict=True)  # a legitimate skip, not an error
    assert dump.skipped is not None and str(folder) in dump.skipped
    assert f"'Type: {type_line}'" in dump.skipped and "not a Bottle dump" in dump.skipped
    assert dump.skipped in dump.warnings and dump.skipped in dump.data.problems.notes
    assert dump.port_name == "/icub/cam/left"
    assert len(dump.data) == 0 and dump.data.problems.ok  # not parsed as numbers
    write_dump(
        tmp_path / "arm", "0 1.000000 1.0 2.0\n", "Type: Bottle;\n[1.0] /icub/torso [connected]\n"
    )
    notes: list[str] = []
    assert find_port_dumps(tmp_path, warnings_out=notes) == {"/icub/torso": tmp_path / "arm"}
    assert len(notes) == 1 and str(folder) in notes[0] and "skipped" in notes[0]
    everything = find_port_dumps(tmp_path, warnings_out=[], include_skipped=True)
    assert everything["/icub/cam/left"] == folder


def test_early_dumper_header_lines_inside_data_log(tmp_path: Path):
    data = (
        "Type: Bottle;\n"
        "Source: /icub/skin/right_hand_comp [connected]\n"
        "0 12.500000 1.0 2.0\n"
        "1 12.510000 3.0 4.0\n"
        "Source: /icub/skin/right_hand_comp [disconnected]\n"
    )
    folder = write_dump(tmp_path / "whatever", data, None)
    dump = read_port_dump(folder, strict=True)  # no info.log needed: data.log says it all
    d = dump.data
    assert d.problems.ok and d.problems.n_metadata == 3
    assert d.values.tolist() == [[1.0, 2.0], [3.0, 4.0]] and d.line_numbers.tolist() == [3, 4]
    assert d.metadata[0] == (1, "Type: Bottle;")
    assert dump.port_name == "/icub/skin/right_hand_comp" and dump.info.type == "Bottle"
    assert [e[2] for e in dump.info.events] == [True, False]
    assert any("early yarpdatadumper" in w for w in dump.warnings)
    assert any("metadata line" in n for n in d.problems.notes)
    notes: list[str] = []
    assert find_port_dumps(tmp_path, warnings_out=notes) == {"/icub/skin/right_hand_comp": folder}
    assert "Source:" in notes[0]
    legacy_image = write_dump(tmp_path / "cam", "Type: Image:ppm;\n0 1.000000 00000000.ppm\n", None)
    assert read_port_dump(legacy_image).skipped is not None


def test_missing_info_log_is_reported_and_strict_raises(tmp_path: Path):
    folder = write_dump(tmp_path / "icub_torso", "0 1.000000 1.0\n1 2.000000 2.0\n", None)
    dump = read_port_dump(folder)
    info_path = folder / "info.log"
    assert dump.warnings == [f"{info_path}: missing; port name taken from the folder name"]
    assert dump.port_name == "icub_torso" and len(dump.data) == 2
    with pytest.raises(DumpFormatError, match=rf"^{re.escape(str(info_path))}:1: expected an info"):
        read_port_dump(folder, strict=True)


def test_info_log_with_and_without_stamp_line(tmp_path: Path):
    rows = "".join(f"{i} {10 + i:.6f} {10 + i + 0.0004:.6f} 1.5 2.5\n" for i in range(4))
    with_stamp = write_dump(tmp_path / "a", rows, "Type: Bottle;\nStamp: tx+rx;\n")
    without = write_dump(tmp_path / "b", rows, "Type: Bottle;\n")
    for folder in (with_stamp, without):
        d = read_port_dump(folder).data
        assert d.problems.ok and d.stamp_mode == "tx+rx" and d.width == 2
        assert d.tx.tolist() == [10.0, 11.0, 12.0, 13.0]
        assert np.allclose(d.rx - d.tx, 0.0004)


def test_every_float_style_yarp_writes_from_files(tmp_path: Path):
    styles = [
        "59.0 0.7286 -0.0 1e-05",  # shortest repr (YARP 3)
        "59 0.7286 -0 1e-05",  # %.15g / %g: integers and -0 without a point
        "59.000000000000000000 0.72860000000000002984 -0.0000000000000000000000 "
        "1.0000000000000000818e-05",  # 21 significant digits
        "59.0 0.7286 -0.0 0.00001",  # %f with trailing zeros stripped (YARP 2)
    ]
    data = "".join(f"{i} {1.0 + i:.6f} {payload}\n" for i, payload in enumerate(styles))
    folder = write_dump(tmp_path / "p", data, "Type: Bottle;\nStamp: tx;\n")
    d = read_port_dump(folder, strict=True).data
    assert d.values.shape == (4, 4)
    for row in d.values:
        assert row.tolist() == [59.0, 0.7286, -0.0, 1e-05]
        assert np.signbit(row[2])


def test_minus_one_seq_among_enveloped_lines_from_files(tmp_path: Path):
    data = (
        "4 1.000000 1.0 2.0\n"
        "-1 1.010000 3.0 4.0\n"  # no envelope: neither a duplicate nor a decrease
        "5 1.020000 5.0 6.0\n"
        "-1 1.030000 7.0 8.0\n"
        "-1 1.040000 9.0 10.0\n"
        "6 1.050000 11.0 12.0\n"
    )
    folder = write_dump(tmp_path / "p", data, "Type: Bottle;\nStamp: rx;\n")
    d = read_port_dump(folder, strict=True).data
    assert d.problems.ok
    assert d.seq.tolist() == [4, -1, 5, -1, -1, 6] and d.values[:, 0].tolist() == [
        1,
        3,
        5,
        7,
        9,
        11,
    ]
    # Still a real duplicate when the envelopes around -1 repeat.
    d = parse_data_log("4 1.0 1.0\n-1 1.1 1.0\n4 1.2 1.0\n", stamp="rx")
    assert d.problems["seq_duplicate"] == 1 and d.problems.first_line["seq_duplicate"] == 3


def test_minus_one_seq_with_tx_and_rx_times_of_a_txtime_dumper(tmp_path: Path):
    # --txTime: an envelope-less message gets the empty envelope's tx (0) and the rx time.
    data = "7 5.000000 1.0 2.0\n-1 0.000000 5.010000 3.0 4.0\n8 5.020000 5.0 6.0\n"
    folder = write_dump(tmp_path / "p", data, "Type: Bottle;\nStamp: tx;\n")
    d = read_port_dump(folder, strict=True).data
    assert d.problems.ok and len(d) == 3
    assert d.seq.tolist() == [7, -1, 8] and d.stamp.tolist() == [5.0, 5.01, 5.02]
    assert d.values.tolist() == [[1, 2], [3, 4], [5, 6]]
    assert any("envelope-less" in n and "line 2" in n for n in d.problems.notes)
    # tx+rx: the -1 line's tx is 0; only its rx is checked for going back.
    data = "7 5.000000 5.000100 1.0\n-1 0.000000 5.010000 2.0\n8 5.020000 5.020100 3.0\n"
    d = read_port_dump(write_dump(tmp_path / "q", data, "Stamp: tx+rx;\n"), strict=True).data
    assert d.problems.ok and d.tx.tolist() == [5.0, 0.0, 5.02]
    d = parse_data_log(data.replace("5.010000", "4.000000"), stamp="tx+rx")
    assert d.problems["time_backwards"] == 1 and d.problems.first_line["time_backwards"] == 2


def test_empty_stream_summary_still_names_rejected_lines():
    d = parse_data_log("   \n1 2.0 x", stamp="tx", source="d.log")
    assert d.problems["empty_stream"] == 1 and d.problems["truncated_line"] == 1
    assert d.problems.summary() == (
        "d.log: empty stream (no messages); 2 lines rejected: blank_line x1 (first at line 1), "
        "truncated_line x1 (first at line 2)"
    )


# ----------------------------------------------------------------------------- parts


@pytest.mark.parametrize(
    ("port", "part"),
    [
        ("/icubSim/torso/state:o", "torso"),
        ("/icub/torso/state:o", "torso"),
        ("/icub/torso", "torso"),
        ("/icubSim/left_arm/state:o", "left_arm"),
        ("/icub/right_arm", "right_arm"),
        ("/icubSim/skin/left_hand_comp", "left_hand"),
        ("/icub/skin/left_hand", "left_hand"),
        ("/icub/skin/left_forearm_comp", "left_forearm"),
        ("/icubSim/skin/right_hand_comp", "right_hand"),
        ("/icub/skin/right_forearm", "right_forearm"),
        ("/icub/skin/torso_comp", None),  # torso skin is not one of the parts
        ("/icub/head/state:o", None),
        ("/icub/left_arm/stateExt:o", None),
        ("/icub/left_leg/state:o", None),
        ("/icub/skin/left_hand_comp/extra", None),
        ("icub_skin_left_hand_comp", None),  # a folder name, not a port name
        ("/left_arm", None),
    ],
)
def test_part_of_port(port: str, part: str | None):
    assert part_of_port(port) == part


def _robot_dump(tmp_path: Path, robot: str, folder_prefix: str) -> dict[str, Path]:
    """One folder per port, named unlike the ports, identified only by info.log."""
    ports = [f"/{robot}/torso/state:o", f"/{robot}/left_arm/state:o",
             f"/{robot}/right_arm/state:o"] + [
        f"/{robot}/skin/{p}_comp" for p in ("left_hand", "left_forearm", "right_hand",
                                             "right_forearm")]  # fmt: skip
    for k, port in enumerate(ports):
        write_dump(
            tmp_path / f"{folder_prefix}{k:02d}",
            "0 1.000000 1.0\n",
            f"Type: Bottle;\nStamp: tx;\n[0.500000] {port} [connected]\n",
        )
    return find_port_dumps(tmp_path, warnings_out=[])


@pytest.mark.parametrize("robot", ["icub", "icubSim"])
def test_map_ports_to_parts_from_info_log_names(tmp_path: Path, robot: str):
    found = _robot_dump(tmp_path, robot, "dump_")
    write_dump(
        tmp_path / "zz_skin", "0 1.000000 1.0\n", f"[0.5] /{robot}/skin/torso_comp [connected]\n"
    )
    write_dump(
        tmp_path / "zz_raw", "0 1.000000 1.0\n", f"[0.5] /{robot}/skin/left_hand [connected]\n"
    )
    found = find_port_dumps(tmp_path, warnings_out=[])
    notes: list[str] = []
    parts = map_ports_to_parts(found, warnings_out=notes)
    assert list(parts) == list(PARTS)
    assert parts["torso"] == found[f"/{robot}/torso/state:o"]
    assert parts["left_hand"] == found[f"/{robot}/skin/left_hand_comp"]  # _comp beats raw
    assert all(path.name.startswith("dump_") for path in parts.values())
    assert len(notes) == 2
    assert any(
        f"/{robot}/skin/torso_comp" in n and "not the port of a known part" in n for n in notes
    )
    assert any(f"/{robot}/skin/left_hand'" in n and "already streamed" in n for n in notes)
    with pytest.warns(DumpWarning) as caught:
        map_ports_to_parts(found)
    assert sorted(str(w.message) for w in caught) == sorted(notes)


def test_explicit_mapping_overrides_and_is_validated(tmp_path: Path):
    found = _robot_dump(tmp_path, "icub", "d")
    write_dump(tmp_path / "mine", "0 1.000000 1.0\n", "[0.5] /my/dumper/hand [connected]\n")
    found = find_port_dumps(tmp_path, warnings_out=[])
    notes: list[str] = []
    parts = map_ports_to_parts(found, {"left_hand": "/my/dumper/hand"}, warnings_out=notes)
    assert parts["left_hand"] == tmp_path / "mine"
    assert parts["right_hand"] == found["/icub/skin/right_hand_comp"]  # the rest still automatic
    assert len(notes) == 1 and "/icub/skin/left_hand_comp" in notes[0] and "explicitly" in notes[0]
    # {port: part} entries and folder names are accepted too.
    same = map_ports_to_parts(found, {"/my/dumper/hand": "left_hand"}, warnings_out=[])
    assert same == parts
    assert map_ports_to_parts(found, {"left_hand": "mine"}, warnings_out=[]) == parts
    with pytest.raises(PortMappingError, match=r"'left_elbow'.*names no part; parts are torso"):
        map_ports_to_parts(found, {"left_elbow": "/my/dumper/hand"})
    with pytest.raises(PortMappingError, match=r"left_hand='/nope': no such port among the dumps"):
        map_ports_to_parts(found, {"left_hand": "/nope"})
    with pytest.raises(PortMappingError, match="part left_hand twice"):
        map_ports_to_parts(
            found, {"left_hand": "/my/dumper/hand", "/icub/torso/state:o": "left_hand"}
        )
    with pytest.raises(PortMappingError, match="to two parts"):
        map_ports_to_parts(found, {"left_hand": "/my/dumper/hand", "right_hand": "/my/dumper/hand"})
    with pytest.raises(PortMappingError, match="expected a mapping"):
        map_ports_to_parts(found, [("left_hand", "/my/dumper/hand")])  # type: ignore[arg-type]
    assert issubclass(PortMappingError, ValueError)


def test_connection_events_from_several_ports_are_noted(tmp_path: Path):
    info = (
        "Type: Bottle;\nStamp: tx;\n[1.000000] /icub/torso/state:o [connected]\n"
        "[2.000000] /icub/torso/state:o [disconnected]\n[3.000000] /other/torso [connected]\n"
    )
    dump = read_port_dump(write_dump(tmp_path / "t", "0 1.500000 1.0\n", info))
    assert dump.port_name == "/icub/torso/state:o" and len(dump.info.events) == 3
    assert any("2 ports" in w and "/other/torso" in w for w in dump.warnings)
