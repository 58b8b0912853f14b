"""The project's sine and cosine (freewalk.model.trig_kernel) against libm's and NumPy's: cost
per value and error (issue 12).

Cost, ns per value (a sine and a cosine of it), the best of ``--repeat`` runs over
``--n`` values uniform in [-10, 10] rad (the model's angles are a few radians):

* ``math.sin + math.cos`` in a numba loop (LLVM merges them into one call of glibc's sincos);
* ``np.sin + np.cos`` on the array (NumPy's own loops);
* ``sin_cos_near`` in a numba loop: inlined and vectorized (LLVM's vector types);
* ``sin_cos`` in a numba loop: the kernels' function, its range branch keeps the loop scalar;
* ``sin_cos`` and ``math.sin + math.cos`` in a dependent chain (each angle from the previous
  sine): latency, as a kernel's row sees it.

Error, ULP of the float64 result against 80-bit long double (``np.sin`` of ``np.longdouble``),
the largest and the mean, on the same values and on [-pi/4, pi/4] and [-1e5, 1e5], beside
libm's (NumPy's np.sin/np.cos in float64) on the same points.

    PYTHONPATH=src python bench/bench_trig.py [--n 1000000] [--repeat 15]
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import time
from collections.abc import Callable
from functools import partial

import numba
import numpy as np

from freewalk.checks import FloatArray
from freewalk.model.pose_kernel import set_axis, set_axis_cs
from freewalk.model.trig_kernel import NEAR, sin_cos, sin_cos_near


@numba.njit(cache=True)
def libm_loop(x: FloatArray, s: FloatArray, c: FloatArray) -> None:
    for i in range(x.size):
        s[i] = math.sin(x[i])
        c[i] = math.cos(x[i])


@numba.njit(cache=True)
def near_loop(x: FloatArray, s: FloatArray, c: FloatArray) -> None:
    for i in range(x.size):
        s[i], c[i] = sin_cos_near(x[i])


@numba.njit(cache=True)
def any_loop(x: FloatArray, s: FloatArray, c: FloatArray) -> None:
    for i in range(x.size):
        s[i], c[i] = sin_cos(x[i])


@numba.njit(cache=True)
def chain_ours(x0: float, n: int) -> float:
    x, total = x0, 0.0
    for _ in range(n):
        s, c = sin_cos(x)
        total += c
        x = x0 + s
    return total + x


@numba.njit(cache=True)
def chain_libm(x0: float, n: int) -> float:
    x, total = x0, 0.0
    for _ in range(n):
        s, c = math.sin(x), math.cos(x)
        total += c
        x = x0 + s
    return total + x


@numba.njit(cache=True)
def rotations_libm(angles: FloatArray, out: FloatArray) -> None:
    for i in range(angles.size):
        set_axis(1, angles[i], out[i])


@numba.njit(cache=True)
def rotations_scalar(angles: FloatArray, out: FloatArray) -> None:
    for i in range(angles.size):
        s, c = sin_cos(angles[i])
        set_axis_cs(1, c, s, out[i])


@numba.njit(cache=True)
def rotations_batched(angles: FloatArray, out: FloatArray, s: FloatArray, c: FloatArray
                      ) -> None:
    for i in range(angles.size):
        s[i], c[i] = sin_cos_near(angles[i])
    for i in range(angles.size):
        set_axis_cs(1, c[i], s[i], out[i])


def numpy_loop(x: FloatArray, s: FloatArray, c: FloatArray) -> None:
    np.sin(x, out=s)
    np.cos(x, out=c)


def best_ns(run: Callable[[], object], n: int, repeat: int) -> float:
    run()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    return min(times) / n * 1e9


def ulp(v: FloatArray, exact: np.ndarray) -> tuple[float, float]:  # type: ignore[type-arg]
    unit = np.spacing(np.abs(exact.astype(np.float64))).astype(np.longdouble)
    e = np.asarray(np.abs((v.astype(np.longdouble) - exact) / unit), dtype=np.float64)
    return float(e.max()), float(e.mean())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--n", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=15)
    args = parser.parse_args()
    n = args.n
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} logical "
          f"cores; numba {numba.__version__}, NumPy {np.__version__}; "
          f"load average {os.getloadavg()[0]:.2f}")
    x = np.random.default_rng(0).uniform(-10.0, 10.0, n)
    s, c = np.empty_like(x), np.empty_like(x)
    print(f"{'case':44s} {'ns/value':>9s}")
    for label, loop in (("math.sin + math.cos, numba loop", libm_loop),
                        ("np.sin + np.cos", numpy_loop),
                        ("sin_cos_near, numba loop (vectorized)", near_loop),
                        ("sin_cos, numba loop (scalar)", any_loop)):
        print(f"{label:44s} {best_ns(partial(loop, x, s, c), n, args.repeat):9.2f}")
    for label, chain in (("math.sin + math.cos, dependent chain", chain_libm),
                         ("sin_cos, dependent chain", chain_ours)):
        print(f"{label:44s} {best_ns(partial(chain, 0.3, n), n, args.repeat):9.2f}")

    print("\nrotations about one axis (pose_kernel.set_axis), ns per rotation:")
    m = min(n, 140_000)  # a crowd of 10,000's 14 leg angles
    angles, out = x[:m].copy(), np.empty((m, 3, 3))
    sm, cm = np.empty(m), np.empty(m)
    for label, run in (("set_axis (libm's sincos)", partial(rotations_libm, angles, out)),
                       ("sin_cos then set_axis_cs, per angle",
                        partial(rotations_scalar, angles, out)),
                       ("sin_cos_near over the batch, then set_axis_cs",
                        partial(rotations_batched, angles, out, sm, cm))):
        print(f"{label:44s} {best_ns(run, m, args.repeat):9.2f}")

    print(f"\n{'error, ULP (max / mean)':28s} {'sin ours':>15s} {'sin libm':>15s} "
          f"{'cos ours':>15s} {'cos libm':>15s}")
    rng = np.random.default_rng(1)
    for label, xs in (("[-10, 10], the values above", x),
                      ("[-pi/4, pi/4]", rng.uniform(-math.pi / 4, math.pi / 4, n)),
                      ("[-1e5, 1e5]", rng.uniform(-NEAR, NEAR, n))):
        any_loop(xs, s, c)
        xl = xs.astype(np.longdouble)
        es, ec = np.sin(xl), np.cos(xl)
        cells = [ulp(s, es), ulp(np.sin(xs), es), ulp(c, ec), ulp(np.cos(xs), ec)]
        print(f"{label:28s} " + " ".join(f"{m:7.3f} /{a:6.3f}" for m, a in cells))


if __name__ == "__main__":
    main()
