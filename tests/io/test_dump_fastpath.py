"""The C route of the data.log reader (pandas' C parser for the clean lines) against the careful
route: same arrays (bit for bit), same line numbers, same problem report, on every float style
the writer produces, on nested bottles, tx+rx logs, envelope-less lines, metadata, CRLF, a
byte-order mark and a generated mix of garbage; the fault-injection suite and its fuzz test
rerun with the C route forced."""

from __future__ import annotations

import numpy as np
import pytest
import test_yarpdump_faults as faults
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from devrobot.config import ConfigError, PortsConfig
from devrobot.io import dump_fastpath
from devrobot.io.dump_reader import parse_data_log, read_port_dump
from devrobot.io.dump_writer import FLOAT_STYLES, PortDumpWriter, format_floats

pytestmark = pytest.mark.skipif(
    dump_fastpath.converter() is None, reason="pandas missing or its float conversion not exact"
)


def bits(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.int64)


def assert_same(c, k) -> None:
    """Two ParsedLogs hold the same result (arrays bit for bit, report, metadata)."""
    assert c.problems.to_dict() == k.problems.to_dict()
    assert c.line_numbers.tolist() == k.line_numbers.tolist()
    assert c.seq.dtype == k.seq.dtype == np.int64 and c.seq.tolist() == k.seq.tolist()
    assert c.stamp_mode == k.stamp_mode and c.metadata == k.metadata
    for name in ("tx", "rx", "stamp"):
        a, b = getattr(c, name), getattr(k, name)
        assert (a is None) == (b is None), name
        if a is not None:
            assert np.array_equal(bits(a), bits(b)), name
    assert c.values.shape == k.values.shape and c.values.dtype == np.float64
    assert np.array_equal(bits(c.values), bits(k.values))
    assert c.values.flags["F_CONTIGUOUS"] and k.values.flags["F_CONTIGUOUS"]


def both(data, **kw):
    c = parse_data_log(data, engine="c", **kw)
    k = parse_data_log(data, engine="careful", **kw)
    assert k.engine == "careful" and k.careful_lines == k.problems.n_lines
    assert_same(c, k)
    return c, k


@pytest.fixture
def c_route_always(monkeypatch):
    """``engine="auto"`` takes the C route for any size; records every split."""
    splits: list = []
    real = dump_fastpath.split_lines

    def spy(blob):
        out = real(blob)
        splits.append(out)
        return out

    monkeypatch.setattr(dump_fastpath, "MIN_BYTES", 0)
    monkeypatch.setattr(dump_fastpath, "MIN_BYTES_PER_FIELD", 0)
    monkeypatch.setattr(dump_fastpath, "MIN_CLEAN_FRACTION", 0.0)
    monkeypatch.setattr(dump_fastpath, "split_lines", spy)
    return splits


# ----------------------------------------------------------------------------- clean input


def _lines(rng: np.random.Generator, n: int, width: int, style: str, mode: str) -> tuple:
    values = rng.standard_normal((n, width)) * 10.0 ** rng.integers(-8, 8, (n, width))
    values[0, : min(width, 4)] = [-0.0, 0.0, 1e-320, 255.0][: min(width, 4)]
    tx = 1000.0 + np.cumsum(rng.random(n))
    text = []
    for i in range(n):
        head = f"{i} {tx[i]:.6f} {tx[i] + 0.0004:.6f}" if mode == "tx+rx" else f"{i} {tx[i]:.6f}"
        text.append(f"{head} {format_floats(values[i], style)}\n")
    return "".join(text), values


@pytest.mark.parametrize("style", FLOAT_STYLES)
@pytest.mark.parametrize("mode", ["tx", "rx", "tx+rx", None])
def test_clean_logs_of_every_float_style_read_the_same(style: str, mode: str | None):
    rng = np.random.default_rng(7)
    text, values = _lines(rng, 300, 7, style, mode or "tx")
    c, _ = both(text.encode("ascii"), stamp=mode)
    assert c.engine == "c" and c.careful_lines == 0  # step 1: pandas took every line
    assert c.problems.ok and c.values.shape == (300, 7)
    if style in ("repr", "yarp3"):  # round-trip styles: the written doubles come back
        assert np.array_equal(bits(c.values), bits(values))


def test_skin_like_and_joint_like_logs():
    from devrobot.bench.parse import make_joint_log, make_skin_log

    for blob in (make_skin_log(400, 96), make_joint_log(700)):
        c, _ = both(blob, stamp="tx")
        assert c.engine == "c" and c.careful_lines == 0 and c.problems.ok


def test_integer_tokens_minus_zero_and_big_integers():
    # %g-style integers make pandas infer integer columns; "-0" must stay -0.0, 2**53 + 1
    # must round as float() rounds it.
    rows = [f"{i} {10 + i}.000000 {-i} 0 {'-0' if i % 7 == 3 else '5'} 9007199254740993\n"
            for i in range(60)]  # fmt: skip
    c, _ = both("".join(rows).encode())
    assert c.careful_lines == 0 and np.signbit(c.values[3, 2]) and c.values[0, 3] == 2.0**53


def test_infinities_tabs_crlf_and_vertical_whitespace_stay_on_the_c_route():
    # whitespace at the edge of a field (pandas trims it, str.split() splits on it)
    rows = [f"{i} {i}.5\t {'inf' if i % 5 else '-Infinity'} 1e+300 \x0b2.5\r\n" for i in range(50)]
    c, _ = both("".join(rows).encode())
    assert c.engine == "c" and c.careful_lines == 0 and c.problems.ok
    assert np.isinf(c.values[:, 0]).all() and c.values.shape == (50, 3)


@pytest.mark.parametrize(
    "odd",
    [
        "\ufeff",  # byte-order mark: pandas drops it, the careful path does not
        "nan ",  # not a number for the C route: careful
        "true ",  # pandas would read a whole column of words as booleans
    ],
    ids=["bom", "nan", "bool"],
)
def test_tokens_pandas_would_read_differently_go_the_careful_way(odd: str):
    if odd == "\ufeff":
        text = odd + "".join(f"{i} {i}.000000 1.5\n" for i in range(40))
    else:
        text = "".join(f"{i} {i}.000000 {odd.strip()}\n" for i in range(40))
    both(text.encode("utf-8"))


def test_nested_bottles_metadata_and_txtime_lines_among_clean_ones():
    rows = [f"{i} {i}.000000 {i}.5 {-i}.25\n" for i in range(200)]
    rows[0] = "Type: Bottle;\n"
    rows[1] = "Source: /icub/torso [connected]\n"
    rows[20] = '20 20.000000 (20.5 "x") -20.25\n'  # nested: same width, a string leaf
    rows[30] = "-1 0.000000 30.000000 30.5 -30.25\n"  # --txTime line without envelope
    rows[40] = "40 40.000000 (40.5 -40.25\n"  # unbalanced
    rows[50] = "50 50.000000 50.5\t-50.25\n"  # tab: careful, but a good row
    rows[60] = "60  60.000000 60.5 -60.25\n"  # doubled space: careful, a good row
    c, k = both("".join(rows).encode())
    assert c.engine == "c" and 0 < c.careful_lines < 20
    p = c.problems
    assert p.n_metadata == 2 and p["string_leaf"] == 1 and p["non_numeric"] == 1
    assert 31 in c.line_numbers and 51 in c.line_numbers and 61 in c.line_numbers


def test_mostly_dirty_or_other_width_falls_back_to_careful():
    short = [f"{i} {i}.000000 1.0\n" for i in range(30)]
    wide = [f"{i} {i}.000000 1.0 2.0 3.0\n" for i in range(30, 40)]
    c, _ = both("".join(short + wide).encode())
    assert c.problems["wrong_width"] == 10
    # The plain lines are a minority of another width than the majority: careful alone.
    nested = [f'{i} {i}.000000 (1.0 "a") 2.0\n' for i in range(30)]
    c, _ = both("".join(nested + wide).encode())
    assert c.engine == "careful"


def test_without_exact_converter_everything_is_careful(monkeypatch):
    monkeypatch.setattr(dump_fastpath, "converter", lambda: None)
    d = parse_data_log(b"0 1.000000 1.0\n1 2.000000 2.0\n", engine="c")
    assert d.engine == "careful" and d.problems.ok and len(d) == 2


def test_auto_engine_uses_c_route_only_for_large_input():
    small = parse_data_log(b"0 1.000000 1.0\n1 2.000000 2.0\n")
    assert small.engine == "careful"
    rows = "".join(f"{i} {i}.000000 {i}.5 {i}.25\n" for i in range(20000)).encode()
    assert len(rows) > dump_fastpath.MIN_BYTES
    big = parse_data_log(rows)
    assert big.engine == "c" and big.careful_lines == 0
    with pytest.raises(ValueError, match="engine"):
        parse_data_log(rows, engine="turbo")


def test_config_float_styles_are_the_writers():
    for style in FLOAT_STYLES:
        assert PortsConfig(float_style=style).float_style == style


@pytest.mark.parametrize("style", FLOAT_STYLES)
def test_writer_styles_round_trip_through_folders(tmp_path, style: str):
    rng = np.random.default_rng(3)
    values = np.round(rng.uniform(-90, 90, (40, 6)), 4)  # exact in every style
    values[0, :3] = [-0.0, 59.0, 1e-3]
    with PortDumpWriter(tmp_path, "/icub/left_arm/state:o", float_style=style) as w:
        for i in range(40):
            w.write(i, 5.0 + 0.01 * i, values[i])
    for engine in ("c", "careful"):
        d = parse_data_log((w.path / "data.log").read_bytes(), stamp="tx", engine=engine)
        assert d.problems.ok and np.array_equal(bits(d.values), bits(values))


# ----------------------------------------------------------------------------- fault suite


@pytest.mark.parametrize("name", sorted(faults.FAULTS))
def test_fault_suite_with_the_c_route(tmp_path, c_route_always, name: str):
    faults.test_fault_is_counted_located_and_rows_stay_aligned(tmp_path, name)
    assert c_route_always and any(s is not None for s in c_route_always)


def test_fault_suite_several_kinds_with_the_c_route(tmp_path, c_route_always):
    faults.test_several_kinds_in_one_file_are_each_counted_with_their_first_line(tmp_path)
    assert any(s is not None for s in c_route_always)


def test_fault_fuzz_with_the_c_route(c_route_always):
    faults.test_property_garbage_interleaved_with_a_valid_log()
    used = sum(s is not None for s in c_route_always)
    assert used > len(c_route_always) // 4, (used, len(c_route_always))


# ----------------------------------------------------------------------------- differential


_NUMBER = st.floats(allow_nan=False, width=64)
_STYLE = st.sampled_from(["repr", "g15", "g21", "yarp3", "f", "int"])
_GARBAGE = st.sampled_from(
    [
        "",
        " ",
        "\t",
        "1 2",
        "x y z",
        "Type: Bottle;",
        "[1.000000] /icub/torso [connected]",
        "Source: /icub/torso [disconnected]",
        '3 4.000000 "s" 1.0',
        "3 4.000000 (1.0 2.0) (3.0)",
        "3 4.000000 (1.0",
        "3 4.000000 1_000 2",
        "3 4.000000 0x10 2",
        "3 4.000000 nan -nan",
        "3 4.000000 true false",
        "3 4.000000 1-2 .",
        "3 4.000000 e5 1e",
        "-1 0.000000 4.000000 1.0 2.0",
        "-1 4.000000 1.0 2.0",
        "3.5 4.000000 1.0 2.0",
        "3 inf 1.0 2.0",
        "3 4.000000 -0 +0",
        " 3 4.000000 1.0 2.0",
        "3 4.000000 1.0 2.0 ",
        "3  4.000000 1.0  2.0",
        "3\t4.000000\t1.0 2.0",
        "3 4.000000 1.0\x0c 2.0",
        "3 4.000000 1.0\x1c2.0",
        "3 4.000000 \u00e9 2.0",
        "3 4.000000 1.0\x00 2.0",
        "3 4.000000 1.0\xa02.0",
        "\ufeff3 4.000000 1.0 2.0",
    ]
)


def _token(x: float, style: str) -> str:
    if style == "repr":
        return repr(x)
    if style == "g15":
        return f"{x:.15g}"
    if style == "g21":
        return f"{x:.21g}"
    if style == "yarp3":
        return format_floats([x], "yarp3")
    if style == "f":
        return format_floats([x], "yarp2")
    return str(int(x)) if abs(x) < 2**63 and x == int(x) else repr(x)


@st.composite
def mixed_log(draw):
    width = draw(st.integers(min_value=1, max_value=4))
    two = draw(st.booleans())
    n = draw(st.integers(min_value=3, max_value=30))
    rows = []
    t = draw(st.floats(min_value=0, max_value=1e6))
    for i in range(n):
        t += draw(st.sampled_from([0.0, 0.01, -0.5]))
        seq = draw(st.sampled_from([i, i, i, -1, i - 2]))
        head = f"{seq} {t:.6f} {t + 0.0002:.6f}" if two else f"{seq} {t:.6f}"
        style = draw(_STYLE)
        numbers = draw(st.lists(_NUMBER, min_size=width, max_size=width))
        rows.append(f"{head} {' '.join(_token(x, style) for x in numbers)}")
    for _ in range(draw(st.integers(min_value=0, max_value=6))):
        rows.insert(draw(st.integers(min_value=0, max_value=len(rows))), draw(_GARBAGE))
    end = draw(st.sampled_from(["\n", "\r\n"]))
    text = end.join(rows) + end
    if draw(st.booleans()):
        text = text[: -draw(st.integers(min_value=1, max_value=6))]  # cut mid-write
    stamp = draw(st.sampled_from([None, "tx", "rx", "tx+rx"]))
    return text, stamp


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=mixed_log())
def test_property_c_route_equals_careful_route(case):
    text, stamp = case
    both(text.encode("utf-8"), stamp=stamp)
    both(text, stamp=stamp)  # str input too


def test_folder_read_uses_the_c_route_when_large(tmp_path):
    values = np.arange(40000 * 6, dtype=np.float64).reshape(40000, 6) / 8.0
    with PortDumpWriter(tmp_path, "/icub/right_arm/state:o") as w:
        for i in range(len(values)):
            w.write(i, 1.0 + 0.01 * i, values[i])
    dump = read_port_dump(w.path, strict=True)
    assert dump.data.engine == "c" and np.array_equal(dump.data.values, values)


def test_large_log_with_scattered_faults():
    from devrobot.bench.parse import make_joint_log

    rng = np.random.default_rng(11)
    lines = make_joint_log(30000).decode().split("\n")[:-1]
    bad = rng.choice(len(lines), 60, replace=False)
    garbage = ["", "1 2", "x", "3 4.0 (1", "Type: Bottle;", "5  6.000000 1.0", "7 8.0 nan"]
    for k, i in enumerate(bad):
        lines[i] = garbage[k % len(garbage)] if k % 3 else lines[i] + " 9.5"
    c, _ = both(("\n".join(lines) + "\n").encode())
    assert c.engine == "c" and 0 < c.careful_lines <= 60
    assert c.problems.total_rejected + c.problems.n_metadata == 60
    assert c.problems.n_accepted == len(lines) - 60


def test_minus_zero_in_integer_chunks_of_a_float_column():
    # pandas guesses int/float per chunk of lines (about 2**20 tokens): here the second half of
    # every column is written as integers, with "-0" among them; they must read as -0.0.
    width, n = 1000, 3000
    rows = []
    for i in range(n):
        if i < n // 2:
            payload = " ".join(["0.5"] * width)
        else:
            payload = " ".join(["-0" if (i + j) % 97 == 0 else "3" for j in range(width)])
        rows.append(f"{i} {i}.000000 {payload}\n")
    c, _ = both("".join(rows).encode())
    assert c.engine == "c" and c.careful_lines == 0
    neg = c.values[n // 2 :] == 0
    assert neg.any() and np.signbit(c.values[n // 2 :][neg]).all()


ODD_TOKENS = ["1.#INF", "-1.#QNAN", "INF", "iNfInItY", "+Infinity", "infinit", "nan(123)", "NaN",
              "1e", "1e+", ".e1", "1.5E-3", "0x1p-2", "\u0661", "\uff11", "1.", "-.5", "+.5e+2",
              "5e0005", "1e999999999", "-0e0", "00000.000", "1d3", "1_0", "1,0", "0.0.1", "1-2",
              "--1", "+", "-", "e"]  # fmt: skip


@pytest.mark.parametrize("token", ODD_TOKENS)
def test_odd_tokens_among_clean_lines(token: str):
    rows = [f"{i} {i}.000000 {token if i % 3 == 0 else f'{i}.25'} 1.5\n" for i in range(60)]
    c, _ = both("".join(rows).encode())
    assert c.engine == "c"


def test_yarp3_style_text_is_what_yarp_3_3_3_prints():
    # %.21g (DECIMAL_DIG on x86-64), ".0" added when there is neither point nor exponent
    vals = [59.0, 0.7286, -0.0, 1e-05, 1e20, 1e21, np.inf, np.nan, 0.1 + 0.2]
    assert format_floats(vals, "yarp3") == (
        "59.0 0.728600000000000025402 -0.0 1.0000000000000000818e-05 100000000000000000000.0 "
        "1e+21 inf nan 0.300000000000000044409"
    )
    with pytest.raises(ConfigError, match="yarp3"):
        PortsConfig(float_style="g21")
