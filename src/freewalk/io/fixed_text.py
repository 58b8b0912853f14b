"""Fixed-point text of float64 blocks, byte for byte Python's ``"%.6f"`` (compiled).

The exports print millions of numbers with a fixed count of decimals (a 10-minute BVH at 60
fps: 2.4 million ``%.6f`` values), and Python's ``%`` formatting of them took most of the
writer's time. :func:`format_rows` writes the same characters from a compiled loop
(:mod:`freewalk.io.fixed_text_kernel`, numba, cached on disk).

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

import numpy as np

from freewalk.checks import FloatArray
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
    ``"\\n"``: the characters Python's formatting gives (module docstring)."""
    arr = np.ascontiguousarray(values, dtype=np.float64)
    if arr.ndim != 2:
        raise ParameterError("values", arr.shape, "a 2-D block (rows, values)")
    if isinstance(decimals, bool) or not isinstance(decimals, int | np.integer) \
            or not 0 <= decimals <= MAX_DECIMALS:
        raise ParameterError("decimals", decimals, f"an integer from 0 to {MAX_DECIMALS}")
    if not isinstance(sep, str) or len(sep) != 1 or not sep.isascii() or sep == "\n":
        raise ParameterError("sep", sep, "one ASCII character other than a newline")
    if arr.shape[1] == 0:
        return "\n" * arr.shape[0]
    if not bool(np.all(np.abs(arr) < LIMIT)):  # False for NaN and the infinities too
        row = sep.join([f"%.{decimals}f"] * arr.shape[1]) + "\n"
        return (row * arr.shape[0]) % tuple(arr.ravel().tolist())
    from freewalk.io.fixed_text_kernel import fill_rows

    out = np.empty(arr.size * (_WIDTH + decimals), dtype=np.uint8)
    length = fill_rows(arr, int(decimals), ord(sep), out)
    return out[:length].tobytes().decode("ascii")
