"""Compiled (numba) kernel of :class:`freewalk.io.bvh.AngleStream`'s steps (2) and (3): of the
two equivalent Euler triples, the one continuous with the frame before, then the unwrapping
of every channel over the frames, in one pass over a chunk's frames.

:mod:`freewalk.io.bvh` holds the stream (the principal angles by NumPy's ``arctan2``, the
gimbal-locked frames, the chunks held back); this module holds only the loop. Its arithmetic
is NumPy's, operation for operation, so the angles are the same bits as the vectorized
formulas (kept as the reference in ``tests/test_bvh.py``):

* the remainder modulo 360 degrees is ``numpy.mod``'s (C's ``fmod``, then the divisor added
  when the signs differ, a zero made +0); for t in [-360, 720), where the angles are, it is
  t, t - 360 (exact) or t + 360 (rounded alike), taken by two comparisons on t;
* the distance of two triples is the sum, in channel order, of the absolute wrapped
  differences ``(d + 180) mod 360 - 180``;
* the unwrapping step is :func:`numpy.unwrap`'s (period 360): ``(d + 180) mod 360 - 180``,
  +180 for a positive jump that lands on -180, minus ``d``, 0 where ``|d| < 180``; the steps
  are summed frame after frame (as ``cumsum``) from the correction carried in.

Layouts: ``angles`` (N, J, 3) float64 C-contiguous (principal triples, degrees, finite);
state (J, 3) / (J,) arrays updated in place; ``out`` (N, J, 3) float64.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from freewalk.compiled import jit


@jit
def mod360(t: float) -> float:
    """``numpy.mod(t, 360.0)`` (up to the sign of a zero result, which the callers' next
    addition of -180 or +180 removes)."""
    if -360.0 <= t < 720.0:
        if t < 0.0:
            return t + 360.0
        if t >= 360.0:
            return t - 360.0
        return t
    m = float(np.fmod(t, 360.0))
    if m != 0.0:
        if m < 0.0:
            m += 360.0
    else:
        m = 0.0
    return m


@jit
def wrapped(d: float) -> float:
    """``d`` wrapped to [-180, 180): ``(d + 180) mod 360 - 180``."""
    return mod360(d + 180.0) - 180.0


@jit
def unwrap_step(d: float) -> float:
    """What :func:`numpy.unwrap` (period 360) adds at a step ``d`` of a channel."""
    if abs(d) < 180.0:
        return 0.0
    m = mod360(d - -180.0) + -180.0
    if m == -180.0 and d > 0.0:
        m = 180.0
    return m - d


@jit
def distance(a0: float, a1: float, a2: float, b0: float, b1: float, b2: float) -> float:
    """Sum over the three channels of the absolute wrapped differences, in channel order."""
    return abs(wrapped(a0 - b0)) + abs(wrapped(a1 - b1)) + abs(wrapped(a2 - b2))


@jit
def continue_angles(angles: Any, started: bool, principal: Any, parity: Any, chosen: Any,
                    correction: Any, out: Any) -> None:
    """Continuous angles of a chunk's principal triples ``angles`` into ``out``.

    Frame t takes the other triple (a + 180, 180 - b, c + 180) when the count of branch
    switches so far is odd; a switch happens between frames t - 1 and t when the other
    triple of frame t is nearer (:func:`distance`) than its principal one to the principal
    triple of frame t - 1. Each channel is then unwrapped (:func:`unwrap_step`, summed over
    the frames). ``started``: frames came before this chunk, and the state holds, per joint,
    the last ``principal`` triple, the switch ``parity``, the last ``chosen`` triple and the
    unwrapping's ``correction``; all four are updated for the next chunk."""
    n, joints, _ = angles.shape
    for j in range(joints):
        par = parity[j] if started else 0
        q0, q1, q2 = principal[j, 0], principal[j, 1], principal[j, 2]
        c0, c1, c2 = chosen[j, 0], chosen[j, 1], chosen[j, 2]
        f0, f1, f2 = correction[j, 0], correction[j, 1], correction[j, 2]
        for t in range(n):
            a0, a1, a2 = angles[t, j, 0], angles[t, j, 1], angles[t, j, 2]
            b0, b1, b2 = a0 + 180.0, 180.0 - a1, a2 + 180.0
            if (t > 0 or started) and (distance(b0, b1, b2, q0, q1, q2)
                                       < distance(a0, a1, a2, q0, q1, q2)):
                par ^= 1
            p0, p1, p2 = (b0, b1, b2) if par else (a0, a1, a2)
            if t > 0 or started:
                f0 += unwrap_step(p0 - c0)
                f1 += unwrap_step(p1 - c1)
                f2 += unwrap_step(p2 - c2)
                out[t, j, 0], out[t, j, 1], out[t, j, 2] = p0 + f0, p1 + f1, p2 + f2
            else:
                f0 = f1 = f2 = 0.0
                out[t, j, 0], out[t, j, 1], out[t, j, 2] = p0, p1, p2
            q0, q1, q2 = a0, a1, a2
            c0, c1, c2 = p0, p1, p2
        parity[j] = par
        principal[j, 0], principal[j, 1], principal[j, 2] = q0, q1, q2
        chosen[j, 0], chosen[j, 1], chosen[j, 2] = c0, c1, c2
        correction[j, 0], correction[j, 1], correction[j, 2] = f0, f1, f2


@jit
def file_rotations(local: Any, joints: Any, perm: Any, sign: Any, out: Any) -> None:
    """``out[f, n] = C @ local[f, joints[n]] @ C.T`` for a signed permutation ``C`` (row a
    has ``sign[a]`` in column ``perm[a]``): each entry one entry of ``local`` times
    ``sign[a] * sign[b]``, plus 0.0 (every zero +0, as the matrix product's sums give).
    ``local`` (F, J, 3, 3) float64, ``out`` (F, len(joints), 3, 3)."""
    for f in range(local.shape[0]):
        for n in range(joints.shape[0]):
            j = joints[n]
            for a in range(3):
                for b in range(3):
                    out[f, n, a, b] = local[f, j, perm[a], perm[b]] * (sign[a] * sign[b]) + 0.0


DEGREES = 180.0 / math.pi
"""What :func:`numpy.degrees` multiplies by (its result, the same bits: ``x * (180 / pi)``)."""


@jit
def euler_terms(rot: Any, i: int, j: int, k: int, e: float, terms: Any) -> None:
    """The entries of the rotations ``rot`` (N, 3, 3) that the Euler angles of order
    (i, j, k) and parity ``e`` read, one C-contiguous row each of ``terms`` (6, N):
    ``r_ii``, ``r_ij``, ``e r_ik``, ``-e r_jk``, ``r_kk``, ``-e r_ij`` (the products by
    +-1 exact, as NumPy's)."""
    for n in range(rot.shape[0]):
        terms[0, n] = rot[n, i, i]
        terms[1, n] = rot[n, i, j]
        terms[2, n] = e * rot[n, i, k]
        terms[3, n] = -e * rot[n, j, k]
        terms[4, n] = rot[n, k, k]
        terms[5, n] = -e * rot[n, i, j]


@jit
def degree_triples(angles: Any, out: Any) -> None:
    """``out[n, m] = angles[m, n] * (180 / pi)``: the rows (3, N) of radians as triples (N, 3)
    of degrees, :func:`numpy.degrees` of their stack."""
    for n in range(angles.shape[1]):
        for m in range(3):
            out[n, m] = angles[m, n] * DEGREES
