"""Fixed-point text of float64 blocks, byte for byte Python's ``"%.6f"`` (compiled).

The exports print millions of numbers with a fixed count of decimals (a 10-minute BVH at 60
fps: 2.4 million ``%.6f`` values), and Python's ``%`` formatting of them took most of the
writer's time. :func:`format_rows` (the BVH's rows) and :func:`format_table` (the CSVs': a
count of decimals per column and a name field) write the same characters from a compiled
loop (:mod:`freewalk.io.fixed_text_kernel`, numba, cached on disk).

Exactness
---------
Python's ``"%.{d}f" % x`` prints the *exact* binary value of ``x`` rounded to ``d`` decimals,
half to even on an exact tie (``"%.6f" % 0.0078125 == "0.007812"``), with a ``-`` for every
value whose sign bit is set, including those that round to zero (``-1e-7`` and ``-0.0`` give
``"-0.000000"``). ``abs(x) * 10**d`` computed in float64 is rounded and can cross a tie, so
``|x|`` is split into its integer part ``i = floor(|x|)`` and fraction ``f = |x| - i`` (both
exact), and ``f * 10**d`` is formed exactly as ``p + e``: ``p`` the float product, ``e`` its
error, by Dekker's error-free product with Veltkamp's split (T. J. Dekker, "A floating-point
technique for extending the available precision", Numer. Math. 18, 224-242, 1971). With
``r = floor(p)``, ``(p - r - 0.5) + e`` has the sign of the exact remainder's distance to one
half (zero on an exact tie), which gives the correctly rounded last digit; on a tie the even
one (the parity of the digits after the point, ``10**d`` being even, or for ``d = 0`` of the
integer part). A fraction below ``10**-(d + 6)`` cannot reach half a unit of the last place
and is not multiplied.

Covered: finite ``|x| < 1e15`` (the integer part exact in an int64) and ``0 <= d <= 9``. A
block holding anything else (a larger value, an infinity, a NaN) is formatted by Python.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from freewalk.checks import FloatArray, IntArray
from freewalk.errors import ParameterError

LIMIT = 1e15
"""Magnitudes the compiled path covers (below it, the integer part is exact in an int64)."""

MAX_DECIMALS = 9
"""Largest count of decimals the compiled path covers (``f * 10**d`` stays below 2**52)."""

_WIDTH = 19
"""Bytes of a value besides its decimals: sign, 16 integer digits, point, separator."""


def format_rows(values: FloatArray, decimals: int = 6, sep: str = " ") -> str:
    """The rows of the float block ``values`` (rows, values), each value as
    ``"%.{decimals}f" % value``, joined by ``sep`` (one ASCII character), each row ended by
    ``"\\n"``: the characters Python's formatting gives (module docstring). The BVH's rows."""
    return format_table(values, decimals, sep)


def format_table(values: FloatArray, decimals: int | Sequence[int] = 6, sep: str = ",",
                 words: Sequence[str] = (), codes: IntArray | None = None,
                 word_at: int | None = None) -> str:
    """CSV-like rows: value ``j`` of each row of ``values`` (rows, M) as
    ``"%.{d_j}f"`` (``decimals``: one count for every column or one per column), fields
    joined by ``sep``, rows ended by ``"\\n"``. With ``word_at`` (0 to M) a text field comes
    before value ``word_at`` (after the last at M): ``words[codes[row]]``, ASCII. The CSVs'
    rows (:mod:`freewalk.io.tables`; their ``%d`` fields are integers below 2**53 at 0
    decimals, the same text)."""
    arr = np.ascontiguousarray(values, dtype=np.float64)
    if arr.ndim != 2:
        raise ParameterError("values", arr.shape, "a 2-D block (rows, values)")
    n, m = arr.shape
    places = _decimals(decimals, m)
    if not isinstance(sep, str) or len(sep) != 1 or not sep.isascii() or sep == "\n":
        raise ParameterError("sep", sep, "one ASCII character other than a newline")
    at = -1 if word_at is None else int(word_at)
    if word_at is not None and not 0 <= at <= m:
        raise ParameterError("word_at", word_at, f"a field index from 0 to {m}")
    index = np.zeros(n, dtype=np.int64)
    if at >= 0:
        if not all(isinstance(w, str) and w.isascii() and "\n" not in w for w in words):
            raise ParameterError("words", words, "ASCII strings without a newline")
        index = np.asarray(codes, dtype=np.int64) if codes is not None else index
        if index.shape != (n,) or (n and not (index.min() >= 0 and index.max() < len(words))):
            raise ParameterError("codes", index.shape,
                                 f"({n},) indices into the {len(words)} words")
    if m == 0 and at < 0:
        return "\n" * n
    from freewalk.io.fixed_text_kernel import fill_rows

    encoded = [w.encode("ascii") for w in words] if at >= 0 else []
    starts = np.cumsum([0] + [len(w) for w in encoded], dtype=np.int64)
    text = np.frombuffer(b"".join(encoded) or b"\0", dtype=np.uint8)
    size = n * (m * _WIDTH + int(places.sum()) + 1 + (int(np.diff(starts).max()) + 1
                                                      if at >= 0 and encoded else 0))
    out = np.empty(max(size, 1), dtype=np.uint8)
    length = fill_rows(arr, places, ord(sep), text, starts, index, at, LIMIT, out)
    if length < 0:  # a value beyond LIMIT, an infinity or a NaN
        return _python_table(arr, places, sep, words, index, at)
    return out[:length].tobytes().decode("ascii")


def _decimals(decimals: int | Sequence[int], m: int) -> IntArray:
    """Counts of decimals, one per column, each checked."""
    if isinstance(decimals, int | np.integer) and not isinstance(decimals, bool):
        given: list[object] = [decimals] * m
    elif isinstance(decimals, Sequence | np.ndarray) and not isinstance(decimals, str):
        given = list(decimals)
    else:
        given = [decimals]  # refused below
    if len(given) != m or not all(
            isinstance(d, int | np.integer) and not isinstance(d, bool)
            and 0 <= d <= MAX_DECIMALS for d in given):
        raise ParameterError("decimals", decimals,
                             f"an integer from 0 to {MAX_DECIMALS}, or {m} of them")
    return np.asarray(given, dtype=np.int64).reshape(m)


def _python_table(arr: FloatArray, places: IntArray, sep: str, words: Sequence[str],
                  index: IntArray, at: int) -> str:
    """:func:`format_table`'s text by Python's ``%`` (values the compiled path does not
    cover)."""
    fmts = [f"%.{d}f" for d in places.tolist()]
    lines = []
    for row, code in zip(arr.tolist(), index.tolist(), strict=True):
        fields = [f % v for f, v in zip(fmts, row, strict=True)]
        if at >= 0:
            fields.insert(at, words[code])
        lines.append(sep.join(fields) + "\n")
    return "".join(lines)
