"""Compiled (numba) kernel of :func:`freewalk.io.fixed_text.format_rows`: a float64 block
written as fixed-point ASCII, each value correctly rounded as Python's ``"%.{d}f"``.

:mod:`freewalk.io.fixed_text` holds the typed entry point (it checks the block and the
options, and falls back to Python's formatting outside the covered range); this module holds
only the loop over the values. The method and why it is exact: that module's docstring.

Layouts: ``values`` (N, M) float64, C-contiguous (a value that is not finite with
|x| < 1e15 stops the loop: the caller formats the block otherwise);
``out`` uint8, at least N * M * (19 + decimals) bytes; ``0 <= decimals <= 9``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

from freewalk.checks import FloatArray
from freewalk.compiled import jit as _jit

F = TypeVar("F", bound=Callable[..., Any])

SPLIT = 134217729.0
"""2**27 + 1: Veltkamp's constant, splitting a float64 into two halves of 26 bits."""

SCALES = np.array([10.0 ** k for k in range(10)])
"""10**d for d = 0..9, each exact in float64."""

NEAR_TIE = np.array([10.0 ** k * 2.0 ** -52 for k in range(10)])
"""10**d * 2**-52 for d = 0..9: above the error of ``fl(f * 10**d)`` for a fraction f < 1
(at most half an ulp, 2**-53 of the product): farther than this from a tie, the float product
alone decides the rounding."""

PAIRS = np.frombuffer("".join(f"{k:02d}" for k in range(100)).encode("ascii"), dtype=np.uint8)
"""The ASCII digits of 00 to 99, two bytes each: digits are written two at a time."""


@_jit
def two_product(a: float, b: float) -> tuple[float, float]:
    """(p, e): p = fl(a * b) and p + e = a * b exactly (Dekker's product with Veltkamp's
    split; exact while nothing overflows or underflows)."""
    p = a * b
    t = SPLIT * a
    a_hi = t - (t - a)
    a_lo = a - a_hi
    t = SPLIT * b
    b_hi = t - (t - b)
    b_lo = b - b_hi
    e = ((a_hi * b_hi - p) + a_hi * b_lo + a_lo * b_hi) + a_lo * b_lo
    return p, e


@_jit
def rounded(x: float, decimals: int) -> tuple[np.uint64, np.uint64]:
    """(integer part, decimals as an integer below 10**decimals) of |x| rounded to
    ``decimals`` places, half to even, exactly as the binary value of x. The product's error
    term (:func:`two_product`) is computed only within :data:`NEAR_TIE` of a tie, where it
    can decide; elsewhere its sign cannot change that of the distance to the tie."""
    scale = SCALES[decimals]
    ax = abs(x)
    ip = math.floor(ax)
    frac = ax - ip  # exact
    whole = np.uint64(ip)
    q = np.uint64(0)
    # Below 10**-(decimals + 6) the fraction cannot reach half a unit of the last place
    # (and its error term could underflow).
    if frac >= 1e-6 / scale:
        p = frac * scale
        r = math.floor(p)
        # p - r is exact (p < 2**52); minus 0.5 exact from 0.25 up (Sterbenz), and below
        # 0.25 the sign cannot change; a float sum is zero only if it is exactly zero.
        s = p - r - 0.5
        if abs(s) <= NEAR_TIE[decimals]:
            s += two_product(frac, scale)[1]
        q = np.uint64(r)
        last = q + whole if decimals == 0 else q  # 10**d is even for d >= 1
        if s > 0.0 or (s == 0.0 and (last & np.uint64(1)) == np.uint64(1)):
            q += np.uint64(1)
    if q >= np.uint64(scale):
        q -= np.uint64(scale)
        whole += np.uint64(1)
    return whole, q


@_jit
def put_digits(out: Any, end: int, value: np.uint64, count: int) -> None:
    """The ``count`` last decimal digits of ``value`` into ``out[end - count:end]``, leading
    zeros included, two at a time (unsigned: the remainders need no sign fix)."""
    at = end
    v = value
    left = count
    while left >= 2:
        pair = np.uint64(2) * (v % np.uint64(100))
        v //= np.uint64(100)
        out[at - 1] = PAIRS[pair + np.uint64(1)]
        out[at - 2] = PAIRS[pair]
        at -= 2
        left -= 2
    if left == 1:
        out[at - 1] = np.uint64(48) + v % np.uint64(10)


@_jit
def fill_rows(values: FloatArray, decimals: Any, sep: int, words: Any, starts: Any,
              codes: Any, word_at: int, limit: float, out: Any) -> int:
    """Write the rows of ``values`` into ``out``: value ``col`` as
    ``"%.{decimals[col]}f"``, the byte ``sep`` between fields, ``\\n`` after each row; with
    ``word_at >= 0`` a text field before value ``word_at`` (or last, at M): the bytes
    ``words[starts[w]:starts[w + 1]]`` of word ``w = codes[row]``. Returns the bytes
    written, or -1 at the first value not below ``limit`` in magnitude (or NaN): the block
    is then not covered, and ``out`` holds a part of it."""
    n, m = values.shape
    at = 0
    for row in range(n):
        for col in range(m + 1):
            if col == word_at:
                w = codes[row]
                for b in range(starts[w], starts[w + 1]):
                    out[at] = words[b]
                    at += 1
                out[at] = sep if col < m else 10
                at += 1
            if col == m:
                break
            x = values[row, col]
            if not abs(x) < limit:
                return -1
            places = decimals[col]
            if np.signbit(x):
                out[at] = 45  # '-', also for -0.0 and what rounds to zero
                at += 1
            whole, q = rounded(x, places)
            width = 1  # digits of the integer part (at most 16 below 1e15 + 1)
            bound = np.uint64(10)
            while whole >= bound and width < 19:
                width += 1
                bound *= np.uint64(10)
            at += width
            put_digits(out, at, whole, width)
            if places > 0:
                out[at] = 46  # '.'
                at += 1 + places
                put_digits(out, at, q, places)
            if col < m - 1 or word_at == m:
                out[at] = sep
            else:
                out[at] = 10
            at += 1
    return at
