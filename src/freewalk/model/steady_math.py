"""NumPy's two-argument transcendental functions with results that do not depend on where
NumPy places their output.

NumPy (1.26, on a CPU with AVX512_SKX, as this project's machines) computes ``arctan2``,
``hypot`` and the other SVML-backed float64 functions with vector code only when it can prove
that input and output do not overlap. Its test compares address *ranges*: a strided input
``m[..., 0, 0]`` of n values with stride s is taken to cover ``[start, start + n s)``, which
runs past the end of its array by up to one row. When the fresh output array happens to be
allocated just there (it depends on the heap's layout, so on the process), NumPy falls back to
the scalar C library, whose last bit differs from the vector code's for a few values in a
hundred: the same walk then differs by 1e-16 from one process to another (about one process in
twenty for a 30-frame clip's leg angles; found through a dataset shard computed again by
another Dask worker). A C-contiguous input covers exactly its own memory, so the vector code
always runs; these wrappers copy a strided operand before the call, which gives the bits of
the usual case, every time.
"""

from __future__ import annotations

import numpy as np

from freewalk.checks import FloatArray


def _dense(x: FloatArray) -> FloatArray:
    return x if x.flags.c_contiguous else np.ascontiguousarray(x)


def arctan2(y: FloatArray, x: FloatArray) -> FloatArray:
    """``np.arctan2(y, x)`` of float64 arrays, computed on C-contiguous copies."""
    return np.asarray(np.arctan2(_dense(y), _dense(x)))


def hypot(a: FloatArray, b: FloatArray) -> FloatArray:
    """``np.hypot(a, b)`` of float64 arrays, computed on C-contiguous copies."""
    return np.asarray(np.hypot(_dense(a), _dense(b)))
