"""The walk's bits do not depend on where NumPy puts a result (freewalk.model.steady_math).

NumPy's vector float64 ``arctan2``/``hypot``/... run only when input and output provably do
not overlap, by address ranges; a strided input's range runs past its array, and a fresh
output allocated there sends the call to the scalar C library, whose last bit differs. So no
transcendental NumPy call of the walk, the angles or the exports may take a strided float64
input: the guard below records every such call while a representative set of walks runs.
"""

from __future__ import annotations

import traceback
from collections import Counter
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from freewalk.model import steady_math
from freewalk.model.floor import ramp_and_bumps
from freewalk.paths import parse_path
from freewalk.walking.clip import walk_clip
from freewalk.walking.crowd import Walker
from freewalk.walking.metrics import _leg_angles
from freewalk.walking.schedule import Schedule

# NumPy's float64 functions with vector code chosen at run time (1.26: SVML on AVX512_SKX,
# its own AVX512F exp/log), all guarded by an overlap test of address ranges.
GUARDED = ("arctan2", "hypot", "arcsin", "arccos", "arctan", "tanh", "sinh", "cosh", "tan",
           "sin", "cos", "exp", "exp2", "expm1", "log", "log2", "log10", "log1p", "cbrt",
           "power", "arcsinh", "arccosh", "arctanh")


@pytest.fixture
def strided_calls(monkeypatch: pytest.MonkeyPatch) -> Iterator[Counter[tuple[str, str, int]]]:
    """Every call of a guarded NumPy function with a strided float64 array input (more than
    one value), by function, caller's file and line."""
    walk_clip(0.5, 30, constraint=3)  # numba's ufunc registry reads the real ufuncs once
    calls: Counter[tuple[str, str, int]] = Counter()

    def guard(name: str, f: Callable[..., Any]) -> Callable[..., Any]:
        def call(*args: Any, **kwargs: Any) -> Any:
            for a in args:
                if (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.size > 1
                        and not a.flags.c_contiguous):
                    where = traceback.extract_stack(limit=2)[0]
                    calls[(name, where.filename.rsplit("src/", 1)[-1], where.lineno or 0)] += 1
            return f(*args, **kwargs)
        return call

    for name in GUARDED:
        monkeypatch.setattr(np, name, guard(name, getattr(np, name)))
    yield calls


def test_no_strided_input_reaches_numpys_vector_math(strided_calls: Counter[tuple[str, str, int]],
                                                     tmp_path: Path) -> None:
    from freewalk.io.bvh import write_bvh
    from freewalk.io.gltf import write_glb

    np.arctan2(np.zeros((4, 3))[:, 0], np.ones(4))  # the guard sees a strided call
    assert [k[0] for k in strided_calls] == ["arctan2"]
    strided_calls.clear()
    motions = [walk_clip(2.0, 60, vr=Schedule.constant(1.4), constraint=c,
                         path=parse_path(path), style="tired")
               for c in (0, 3, 4) for path in ("line", "circle:3")]
    motions.append(walk_clip(2.0, 60, constraint=5, floor=ramp_and_bumps()))
    for m in motions:
        _leg_angles(m)
    write_bvh(motions[1], tmp_path / "a.bvh")
    write_glb(motions[3], tmp_path / "a.glb")
    walker = Walker(path=parse_path("circle:3"))
    for _ in range(90):
        walker.step(1 / 60)
    assert not strided_calls, sorted(strided_calls.items())


def test_the_wrappers_are_numpys_functions() -> None:
    rng = np.random.default_rng(3)
    m = rng.normal(size=(50, 7, 3))
    y, x = m[:, 2, 0], m[:, 4, 1]  # strided views
    np.testing.assert_array_equal(steady_math.arctan2(y, x), np.arctan2(y.copy(), x.copy()))
    np.testing.assert_array_equal(steady_math.hypot(y, x), np.hypot(y.copy(), x.copy()))
    assert steady_math.arctan2(np.array(0.5), np.array(-1.0)) == np.arctan2(0.5, -1.0)


def test_numpys_result_depends_on_where_the_output_lies() -> None:
    """Why the guard exists: the same strided input and values, the output placed once just
    past the input's range (inside one buffer) and once elsewhere. Skipped where NumPy has no
    run-time vector path for arctan2 (its two paths then agree)."""
    rng = np.random.default_rng(0)
    n, width = 4000, 21 * 9
    buf = np.zeros(n * width + n)
    rows = buf[:n * width].reshape(n, width)
    rows[...] = rng.normal(size=(n, width))
    y, x = -rows[:, 20], rows[:, 18]  # x strided: its range ends 18 values past the array
    beside = buf[n * width:]
    np.arctan2(y, x, out=beside)
    apart = np.arctan2(y, x)
    if np.array_equal(beside, apart):
        pytest.skip("NumPy takes the same path either way here")
    assert np.array_equal(steady_math.arctan2(y, x), apart)
