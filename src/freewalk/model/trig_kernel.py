"""Compiled (numba) sine and cosine of one float64 angle, inlined where they are called.

Why the project has its own. The fused prediction pass (:mod:`freewalk.model.fused_kernel`)
makes about 19 sine and cosine pairs a walker and frame (the pelvis, the coach legs of the
paper's section 5.1 C, the local rotations): through libm, each pair is a call to glibc's
``sincos`` (about 18 ns on this machine, issue 12), about half of the pass's time at constraint
0. numba's SVML path would give vector versions, but PyPI's llvmlite is not built with
SVML (``numba -s``: "llvmlite Using SVML Patched LLVM: False"). The functions here are plain
float arithmetic, no call: LLVM inlines :func:`sin_cos_near` into a loop over an array of
angles and vectorizes it (bench/bench_trig.py: about 3 ns a sine and cosine pair against 23 ns
for libm's in the same loop, and a batch of rotations about one axis 6.9 ns a rotation against
23 ns for :func:`freewalk.model.pose_kernel.set_axis`).

Where it pays. Only over a batch of angles. Called angle by angle in the row kernels (the
fused pass's rows), it was measured slower than libm's ``sincos`` (a crowd of 10,000 at
constraint 0, one thread: about 0.6 to 1 ms a step slower; at constraint 3 about 10 %): the
inlined arithmetic makes the small row functions (``set_axis``, ``turn_by``, the trajectories'
``*_at``) too big for LLVM to inline into the pass, and in a dependent chain its latency is
no shorter than glibc's table-driven sine (21 ns against 19 ns a pair). The kernels keep
libm's until a pass computes its rows' angles first and their sines and cosines in one loop.

The method (Cody and Waite's reduction, then polynomials):

- the angle's magnitude y = |x| (sin's sign put back at the end, so that sin is odd and cos
  even bit for bit, the sign of a zero included);
- the quadrant ``k`` = y / (pi/2) rounded to the nearest integer by adding and subtracting
  1.5 * 2**52 (no branch, no call);
- r + r_lo = y - k pi/2 with pi/2 split into :data:`HALF_PI_1` + :data:`HALF_PI_2` +
  :data:`HALF_PI_3`: the first two have at most 33 significant bits, so that k times either is
  exact for k < 2**20 and the first difference is exact (Sterbenz); the other two differences'
  rounding errors are kept in r_lo (Knuth's two-sum, :func:`two_sum`), which enters the
  polynomials' first-order terms; |r| <= pi/4 (a hair more);
- sin r = r + r z S(z) and cos r = 1 - z/2 + z**2 C(z), z = r**2, with the Taylor
  coefficients (-1)**n / (2n+1)! and (-1)**n / (2n)! (:func:`taylor`), to r**17 and r**16:
  the next terms are below 2e-19 on |r| <= pi/4; cos's 1 - z/2 carries its rounding error
  into the small terms (the split w + ((1 - w) - z/2), exact by Sterbenz for z/2 <= 1/2);
- the quadrant's swap by a select, its signs by multiplying by +-1.

Identities kept bit for bit (the kernels rely on them, :mod:`freewalk.model.pose_kernel`):
sin(-x) == -sin(x) and cos(-x) == cos(x) (the reduction works on |x|), sin(+-0) == +-0,
cos(0) == 1, and |sin|, |cos| <= 1.

Range. :func:`sin_cos_near` is valid for |x| <= :data:`NEAR` (1e5 rad: |k| < 2**17): within 1 ULP
of the exact values there (tests/test_trig_kernel.py measures it against 80-bit long double;
bench/bench_trig.py prints the table beside libm's). Beyond it, the reduction loses bits and the
result is wrong. :func:`sin_cos` is the one the kernels call: the same arithmetic for
|x| <= NEAR and libm's ``math.sin``/``math.cos`` beyond (and for inf and NaN), a branch that
the model's joint angles (a few radians) never take; the branch keeps a loop calling it from
vectorizing, so a loop over an array of angles known to be in range calls :func:`sin_cos_near`.
"""

from __future__ import annotations

import math
from decimal import Decimal, localcontext
from fractions import Fraction

from freewalk.compiled import jit


def half_pi() -> Fraction:
    """pi/2 to about 2**-200, from Machin's formula pi = 16 atan(1/5) - 4 atan(1/239) summed
    in 70-digit decimals (the reduction's split :data:`HALF_PI_1` ... needs 120 bits)."""
    with localcontext() as ctx:
        ctx.prec = 70

        def atan_inverse(n: int) -> Decimal:
            total, term, k, sign = Decimal(0), Decimal(1) / n, 1, 1
            while term > Decimal(10) ** -70:
                total += sign * term / k
                term /= n * n
                k += 2
                sign = -sign
            return total

        pi = 16 * atan_inverse(5) - 4 * atan_inverse(239)
        return Fraction(pi) / 2


def split_half_pi() -> tuple[float, float, float]:
    """pi/2 = P1 + P2 + P3 (to 2**-120): P1 pi/2 rounded to a multiple of 2**-32 (33
    significant bits), P2 the rest rounded to a multiple of 2**-65 (at most 33 bits), P3 the
    rest to the nearest float64."""
    exact = half_pi()
    p1 = Fraction(round(exact * 2**32), 2**32)
    p2 = Fraction(round((exact - p1) * 2**65), 2**65)
    return float(p1), float(p2), float(exact - p1 - p2)


def taylor(n: int) -> float:
    """The Taylor coefficient (-1)**(n // 2) / n! of sin (n odd) or cos (n even), rounded to
    float64."""
    return float(Fraction((-1) ** (n // 2), math.factorial(n)))


HALF_PI_1, HALF_PI_2, HALF_PI_3 = split_half_pi()
"""pi/2 in three parts (:func:`split_half_pi`)."""
TWO_OVER_PI = float(1 / half_pi())
"""2/pi rounded to float64 (only the quadrant's choice uses it)."""
ROUND = 1.5 * 2.0**52
"""Adding and subtracting it rounds a float below 2**51 to an integer, ties to even."""
NEAR = 1e5
"""The range |x| <= NEAR of :func:`sin_cos_near` (module docstring)."""
S3, S5, S7, S9 = taylor(3), taylor(5), taylor(7), taylor(9)
S11, S13, S15, S17 = taylor(11), taylor(13), taylor(15), taylor(17)
C4, C6, C8, C10 = taylor(4), taylor(6), taylor(8), taylor(10)
C12, C14, C16 = taylor(12), taylor(14), taylor(16)


@jit
def two_sum(a: float, b: float) -> tuple[float, float]:
    """(a + b rounded, its rounding error), exactly: Knuth's two-sum, whatever the magnitudes."""
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


@jit
def sin_cos_near(x: float) -> tuple[float, float]:
    """(sin x, cos x) for |x| <= :data:`NEAR`, branch-free (module docstring); beyond, see
    :func:`sin_cos`."""
    y = abs(x)
    k = (y * TWO_OVER_PI + ROUND) - ROUND
    # r + r_lo = y - k pi/2: the first two products and the first difference exact, the
    # other two differences' rounding errors kept in r_lo (Knuth's two-sum)
    t = y - k * HALF_PI_1
    a = k * HALF_PI_2
    u, e1 = two_sum(t, -a)
    r, e2 = two_sum(u, -(k * HALF_PI_3))
    r_lo = e1 + e2
    z = r * r
    z2 = z * z
    # Estrin's scheme on z: shorter chains than Horner's, the same terms
    s_tail = (S3 + z * S5) + z2 * (S7 + z * S9) + z2 * z2 * (
        (S11 + z * S13) + z2 * (S15 + z * S17))
    hz = 0.5 * z
    # sin(r + r_lo) = sin r + r_lo cos r, cos(r + r_lo) = cos r - r_lo sin r (to r_lo**2)
    sin_r = r + (r * z * s_tail + r_lo * (1.0 - hz))
    c_tail = (C4 + z * C6) + z2 * (C8 + z * C10) + z2 * z2 * ((C12 + z * C14) + z2 * C16)
    w = 1.0 - hz
    cos_r = w + ((((1.0 - w) - hz) + z2 * c_tail) - r * r_lo)
    q = int(k) & 3
    odd = (q & 1) == 1
    s = cos_r if odd else sin_r
    c = sin_r if odd else cos_r
    sign_s = math.copysign(1.0, x) * (1.0 - 2.0 * ((q >> 1) & 1))
    sign_c = 1.0 - 2.0 * (((q + 1) >> 1) & 1)
    return sign_s * s, sign_c * c


@jit
def sin_cos(x: float) -> tuple[float, float]:
    """(sin x, cos x) of ``x`` radians: :func:`sin_cos_near` for |x| <= :data:`NEAR`, libm's
    beyond and for inf and NaN (module docstring)."""
    if abs(x) <= NEAR:
        return sin_cos_near(x)
    return math.sin(x), math.cos(x)


@jit
def sin(x: float) -> float:
    """sin x (:func:`sin_cos`)."""
    return sin_cos(x)[0]


@jit
def cos(x: float) -> float:
    """cos x (:func:`sin_cos`)."""
    return sin_cos(x)[1]
