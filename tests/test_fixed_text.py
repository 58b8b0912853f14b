"""The compiled fixed-point formatter (:mod:`freewalk.io.fixed_text`) against Python's own
``"%.{d}f" % x``, the independent reference: every character the same, for any float64
(negative, zero, subnormal, huge), exact binary ties (k / 2**m) and the values one ulp beside
them, every count of decimals from 0 to 9."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from freewalk.checks import FloatArray
from freewalk.errors import ParameterError
from freewalk.io.fixed_text import LIMIT, format_rows, format_table


def python_rows(values: FloatArray, decimals: int = 6, sep: str = " ") -> str:
    """The reference: each value through Python's ``%`` formatting, rows joined by hand."""
    fmt = f"%.{decimals}f"
    return "".join(sep.join(fmt % float(v) for v in row) + "\n" for row in values)


def assert_same(values: list[float] | FloatArray, decimals: int = 6, sep: str = " ") -> None:
    block = np.asarray(values, dtype=np.float64).reshape(1, -1)
    got = format_rows(block, decimals, sep)
    want = python_rows(block, decimals, sep)
    if got != want:  # name the first value that differs
        for v in block.ravel():
            one = format_rows(np.array([[v]]), decimals, sep)
            assert one == python_rows(np.array([[v]]), decimals, sep), repr(float(v))
    assert got == want


@pytest.mark.parametrize(("value", "text"), [
    (0.0078125, "0.007812"),       # 1/128: an exact tie, to the even digit
    (0.0234375, "0.023438"),       # 3/128: a tie, up to the even digit
    (2.5e-7, "0.000000"),
    (1e-7, "0.000000"),
    (-1e-7, "-0.000000"),          # rounds to zero and keeps its sign, as Python prints it
    (-0.0, "-0.000000"),
    (0.0, "0.000000"),
    (5e-7, "0.000000"),            # the double below 5e-7 exactly
    (5.000000000000001e-07, "0.000001"),
    (0.9999994999999999, "0.999999"),  # the double just below 0.9999995 (which is above)
    (0.9999995, "1.000000"),
    (-0.9999996, "-1.000000"),     # rounding carries into the integer part
    (123456789.0000005, "123456789.000001"),
    (999999999999999.9, "999999999999999.875000"),
    (5e-324, "0.000000"),          # the smallest subnormal
    (-5e-324, "-0.000000"),
    (1e16 + 2.0, "10000000000000002.000000"),  # beyond the compiled range: Python's text
])
def test_named_cases(value: float, text: str) -> None:
    # The expectation is Python's behaviour: its % operator is this module's reference.
    assert "%.6f" % value == text  # noqa: UP031
    assert format_rows(np.array([[value]])) == text + "\n"


def test_rounding_at_every_count_of_decimals() -> None:
    # 2.5 and 3.5 at 0 decimals (the integer part's parity), 0.125 at 2, k/2**d at d.
    for d in range(10):
        ties = [(2 * k + 1) / 2 ** (d + 1) for k in range(40)]
        assert_same(ties + [-t for t in ties] + [2.5, 3.5, -0.5, 1.5], d)


@settings(max_examples=400, deadline=None)
@given(st.lists(st.floats(allow_nan=False, allow_infinity=False, allow_subnormal=True),
                min_size=1, max_size=12),
       st.integers(0, 9))
def test_any_finite_float(values: list[float], decimals: int) -> None:
    assert_same(values, decimals)


@settings(max_examples=400, deadline=None)
@given(st.lists(st.floats(min_value=-LIMIT, max_value=LIMIT, exclude_max=True,
                          exclude_min=True, allow_subnormal=True), min_size=1, max_size=12),
       st.integers(0, 9))
@example([1e15 - 0.125, -(1e15 - 0.125), 1e-300, 2.0 ** -1074], 6)
def test_compiled_range(values: list[float], decimals: int) -> None:
    assert_same(values, decimals)


@settings(max_examples=400, deadline=None)
@given(st.lists(st.tuples(st.integers(-(2 ** 40), 2 ** 40), st.integers(0, 60),
                          st.integers(-2, 2)), min_size=1, max_size=12),
       st.integers(0, 9))
def test_dyadic_ties_and_their_neighbours(parts: list[tuple[int, int, int]],
                                          decimals: int) -> None:
    # k / 2**m: for m = d + 1 and k odd an exact tie at d decimals; ulps beside it.
    values = []
    for k, m, ulps in parts:
        x = math.ldexp(float(k), -m)
        for _ in range(abs(ulps)):
            x = math.nextafter(x, math.copysign(math.inf, ulps))
        values.append(x)
    assert_same(values, decimals)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.integers(-(10 ** 12), 10 ** 12), st.integers(-3, 3)),
                min_size=1, max_size=12))
def test_decimal_halves(parts: list[tuple[int, int]]) -> None:
    # The doubles nearest n + 1/2 units of the sixth decimal, and a few ulps either side.
    values = []
    for n, ulps in parts:
        x = (n + 0.5) / 1e6
        for _ in range(abs(ulps)):
            x = math.nextafter(x, math.copysign(math.inf, ulps))
        values.append(x)
    assert_same(values)


def test_blocks_of_rows() -> None:
    rng = np.random.default_rng(12)
    block = rng.normal(scale=200.0, size=(257, 66))
    block[::7, 3] = -0.0
    block[::5, 4] = rng.normal(scale=1e-7, size=block[::5, 4].shape)
    assert format_rows(block) == python_rows(block)
    assert format_rows(block[:, :1], 5, ",") == python_rows(block[:, :1], 5, ",")
    assert format_rows(block[:0]) == ""
    assert format_rows(np.zeros((3, 0))) == "\n\n\n"


def test_not_finite_or_too_large_is_python() -> None:
    assert_same([1.0, math.inf, -math.inf, math.nan, 2.0])
    assert_same([1e15, -1e15, 1e22, 1.7976931348623157e308, 0.5])


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"decimals": 10}, "decimals"), ({"decimals": -1}, "decimals"),
    ({"decimals": 2.0}, "decimals"), ({"sep": ""}, "sep"), ({"sep": ", "}, "sep"),
    ({"sep": "\n"}, "sep"), ({"sep": "é"}, "sep"),
])
def test_bad_options(kwargs: dict[str, object], name: str) -> None:
    with pytest.raises(ParameterError, match=name):
        format_rows(np.zeros((1, 2)), **kwargs)  # type: ignore[arg-type]


def test_bad_shape() -> None:
    with pytest.raises(ParameterError, match="values"):
        format_rows(np.zeros(3))


def python_table(values: FloatArray, decimals: list[int], words: list[str], codes: list[int],
                 at: int) -> str:
    """The reference for tables: each field through Python's ``%``, the word inserted."""
    lines = []
    for row, code in zip(values.tolist(), codes, strict=True):
        fields = [f"%.{d}f" % v for d, v in zip(decimals, row, strict=True)]
        fields.insert(at, words[code])
        lines.append(",".join(fields) + "\n")
    return "".join(lines)


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 6), st.integers(0, 5), st.data())
def test_tables_with_a_word_field(m: int, n: int, data: st.DataObject) -> None:
    decimals = data.draw(st.lists(st.integers(0, 9), min_size=m, max_size=m))
    values = np.array(data.draw(st.lists(
        st.lists(st.floats(-1e6, 1e6, allow_subnormal=True), min_size=m, max_size=m),
        min_size=n, max_size=n)), dtype=np.float64).reshape(n, m)
    words = data.draw(st.lists(st.text("abcXYZ_09 -", max_size=8), min_size=1, max_size=4))
    codes = data.draw(st.lists(st.integers(0, len(words) - 1), min_size=n, max_size=n))
    at = data.draw(st.integers(0, m))
    got = format_table(values, decimals, ",", words, np.array(codes, dtype=np.int64), at)
    assert got == python_table(values, decimals, words, codes, at)


def test_table_as_the_csv_writes_it() -> None:
    # frame (%d), time (%.6f), a joint's name, x y z (%.5f), two supports (%d)
    values = np.array([[0.0, 0.0, -0.000004, 0.5, 1.234565, 1.0, 0.0],
                       [1.0, 1 / 60, -1.000005, 2.0 ** -20, 1e5 / 3, 0.0, 1.0]])
    text = format_table(values, (0, 6, 5, 5, 5, 0, 0), ",", ["Hips", "LeftFoot"],
                        np.array([1, 0]), 2)
    assert text == ("0,0.000000,LeftFoot,-0.00000,0.50000,1.23456,1,0\n"
                    "1,0.016667,Hips,-1.00001,0.00000,33333.33333,0,1\n")
    assert text == python_table(values, [0, 6, 5, 5, 5, 0, 0], ["Hips", "LeftFoot"], [1, 0], 2)
    values[1, 3] = math.nan  # beyond the compiled path: Python's text, the same layout
    assert format_table(values, (0, 6, 5, 5, 5, 0, 0), ",", ["Hips", "LeftFoot"],
                        np.array([1, 0]), 2) == python_table(
        values, [0, 6, 5, 5, 5, 0, 0], ["Hips", "LeftFoot"], [1, 0], 2)


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"decimals": (1, 2, 3)}, "decimals"), ({"decimals": (1, True)}, "decimals"),
    ({"word_at": 3, "words": ["a"], "codes": np.zeros(1, dtype=np.int64)}, "word_at"),
    ({"word_at": -1, "words": ["a"], "codes": np.zeros(1, dtype=np.int64)}, "word_at"),
    ({"word_at": 0, "words": ["a"], "codes": np.ones(1, dtype=np.int64)}, "codes"),
    ({"word_at": 0, "words": ["a"], "codes": np.zeros(2, dtype=np.int64)}, "codes"),
    ({"word_at": 0, "words": ["é"], "codes": np.zeros(1, dtype=np.int64)}, "words"),
])
def test_bad_table_options(kwargs: dict[str, object], name: str) -> None:
    with pytest.raises(ParameterError, match=name):
        format_table(np.zeros((1, 2)), **kwargs)  # type: ignore[arg-type]


def test_near_and_beyond_the_reach_of_the_products_error() -> None:
    # Within 10**d * 2**-52 of a tie the product's error term decides the last digit; farther
    # out the float product alone does. Decimal halves (k + 1/2) / 10**d at every count of
    # decimals, with integer parts of 1 to 13 digits, and every double up to 40 ulps either
    # side, so both paths and their border are crossed.
    rng = np.random.default_rng(12)
    for d in range(10):
        for whole in (0, 7, 123, 98765, 10 ** 9 + 3, 3 * 10 ** 12):
            k = rng.integers(0, 10 ** d, 8)
            values = []
            for x0 in (whole + (k + 0.5) / 10.0 ** d).tolist():
                up = down = x0
                values.append(x0)
                for _ in range(40):
                    up, down = math.nextafter(up, math.inf), math.nextafter(down, -math.inf)
                    values += [up, down]
            assert_same(values + [-v for v in values], d)
