"""Session 13's folds of a Walker's corrected step (issue 12: fewer Python calls a step, the
same bits): the landed foot's ease of the pivot compiled
(:func:`freewalk.walking.plan_kernel.land_ease_rows`), the rows the plan's kernels take
made in one call (:func:`freewalk.model.rows.contiguous_rows`), and the small functions of
:mod:`freewalk.walking.smooth` without their ``np.asarray`` calls.

Each is checked to the bit against the NumPy expression it replaced, written here as the
planner wrote it, on values that reach every branch (both ends of the clips, NaN, contact
and swing), and on strided and broadcast inputs where the callers pass them."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from numpy.typing import ArrayLike

from freewalk.checks import BoolArray, FloatArray
from freewalk.model.rows import contiguous_rows
from freewalk.walking import plan as planner
from freewalk.walking import plan_kernel, smooth


def _same_bits(a: FloatArray, b: FloatArray) -> bool:
    """Equal to the bit, NaN where NaN, and of one shape."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def _ease_reference(contact: BoolArray, swung: BoolArray, since: FloatArray, onset: float
                    ) -> FloatArray:
    """The pivot's ease of a landed foot, as :func:`freewalk.walking.plan._pivot` computed it
    in NumPy before session 13 (``Chunk.landed`` then the share's onset)."""
    landed = smooth.smootherstep(np.clip(since / planner.LAND_EASE, 0.0, 1.0))
    hold = smooth.smootherstep(np.clip(since / onset, 0.0, 1.0))
    return np.asarray(np.where(contact & swung, (1.0 - landed) * hold, 0.0))


def test_land_ease_rows_is_the_numpy_expression() -> None:
    rng = np.random.default_rng(13)
    n = 4000
    since = rng.uniform(-0.1, 1.5 * max(planner.LAND_EASE, planner.HEEL_HOLD), n)
    since[:8] = [0.0, -0.0, planner.LAND_EASE, planner.HEEL_HOLD, np.nan, np.inf, -np.inf,
                 1e-300]
    contact = rng.random(n) < 0.7
    swung = rng.random(n) < 0.8
    contact[:8] = swung[:8] = True
    # (the onset LAND_HEEL_TIME; HEEL_HOLD for a foot laid flat, constraint 4)
    for consts, onset in ((planner._EASE_CONSTS, planner.LAND_HEEL_TIME),
                          (planner._EASE_CONSTS_FLAT, planner.HEEL_HOLD)):
        out = np.empty(n)
        plan_kernel.land_ease_rows(contact, swung, since, consts, 0.0, np.zeros(n), out)
        assert _same_bits(out, _ease_reference(contact, swung, since, onset))
        # (a NaN since in contact after a swing stays NaN, as np.clip keeps it; elsewhere 0)
        assert np.isnan(out[4])
        assert np.all(out[~(contact & swung)] == 0.0)


def test_clip_unit_keeps_numpy_clip_bits() -> None:
    x = np.array([-1.0, -0.0, 0.0, 0.25, 1.0, 1.5, np.nan, np.inf, -np.inf, 5e-324])
    # (land_ease_rows with a unit LAND_EASE and HEEL_HOLD: (1 - s(u)) s(u) of the clipped u)
    out = np.empty(x.shape)
    ones = np.ones(x.shape, dtype=bool)
    plan_kernel.land_ease_rows(ones, ones, x, np.array([1.0, 1.0]), 0.0, np.zeros(x.shape), out)
    u = np.clip(x, 0.0, 1.0)
    s = u * u * u * (10.0 + u * (6.0 * u - 15.0))
    assert _same_bits(out, (1.0 - s) * s)


@pytest.mark.parametrize("layout", ["contiguous", "strided", "broadcast", "list", "float32"])
def test_contiguous_rows_is_contiguous_then_reshape(layout: str) -> None:
    rng = np.random.default_rng(7)
    base = rng.normal(size=(3, 2, 4, 3))
    if layout == "contiguous":
        x: ArrayLike = base
    elif layout == "strided":
        x = rng.normal(size=(3, 2, 8, 3))[:, :, ::2]
    elif layout == "broadcast":
        x = base[:1, :, :, :]
    elif layout == "list":
        x = base.tolist()
    else:
        x = base.astype(np.float32)
    shape = (3, 2, 4, 3)
    expected = np.ascontiguousarray(np.broadcast_to(np.asarray(x), shape)).reshape(-1, 4, 3)
    got, = contiguous_rows(shape, (-1, 4, 3), x)
    assert got.flags.c_contiguous and got.shape == (6, 4, 3)
    assert got.dtype == expected.dtype
    assert np.array_equal(got, expected)
    as64, = contiguous_rows(shape, (-1, 4, 3), x, dtype=np.float64)
    assert as64.dtype == np.float64
    assert np.array_equal(as64, expected.astype(np.float64))
    if layout == "contiguous":
        # (no copy: the rows are a view of the array itself)
        assert np.shares_memory(got, base)


def test_contiguous_rows_of_several() -> None:
    a, b = np.arange(6.0).reshape(3, 2), np.array([1.0, 2.0])
    ra, rb = contiguous_rows((3, 2), (-1,), a, b)
    assert np.array_equal(ra, a.reshape(-1))
    assert np.array_equal(rb, np.tile(b, 3))


@pytest.mark.parametrize("name", ["clip", "smootherstep", "softplus", "sigmoid", "length",
                                  "smooth_max", "ramp_max", "saturate", "soft_clamp"])
def test_smooth_functions_keep_array_and_scalar_results(name: str) -> None:
    """Without their ``np.asarray`` call, the functions return the very array their NumPy
    expression gives (the same bits), and an array for a scalar argument as before."""
    rng = np.random.default_rng(3)
    x = rng.normal(size=(5, 2))
    strided = rng.normal(size=(5, 4))[:, ::2]
    b, w = np.asarray(0.2), np.asarray(0.5)
    ref: Callable[[Any], FloatArray] | None = {
        "clip": lambda v: np.asarray(np.clip(v, -0.5, 0.5)),
        "smootherstep": lambda v: np.asarray(v * v * v * (10.0 + v * (6.0 * v - 15.0))),
        "softplus": lambda v: np.asarray(0.3 * np.logaddexp(0.0, v / 0.3)),
        "sigmoid": lambda v: np.asarray(0.5 * (1.0 + np.tanh(0.5 * v))),
        "length": lambda v: np.asarray(np.sqrt(np.add.reduce(v * v, axis=-1))),
        "smooth_max": lambda v: np.asarray(0.5 * (v + 0.2 + np.sqrt((v - 0.2) ** 2
                                                                    + 0.1 * 0.1))),
        "ramp_max": None,
        "saturate": None,
        "soft_clamp": lambda v: np.asarray(v + 0.05 * np.logaddexp(0.0, (-0.5 - v) / 0.05)
                                           - 0.05 * np.logaddexp(0.0, (v - 0.5) / 0.05)),
    }[name]
    call: Callable[[Any], FloatArray] = {
        "clip": lambda v: smooth.clip(v, -0.5, 0.5),
        "smootherstep": smooth.smootherstep,
        "softplus": lambda v: smooth.softplus(v, 0.3),
        "sigmoid": smooth.sigmoid,
        "length": smooth.length,
        "smooth_max": lambda v: smooth.smooth_max(v, b, 0.1),
        "ramp_max": lambda v: smooth.ramp_max(v, b, 0.1),
        "saturate": lambda v: smooth.saturate(v, np.asarray(1.0)),
        "soft_clamp": lambda v: smooth.soft_clamp(v, -w, w, 0.05),
    }[name]
    for v in (x, strided, 0.3):
        got = call(v)
        assert type(got) is np.ndarray
        if ref is not None:
            assert _same_bits(got, ref(v))
    if name == "ramp_max":
        # (b + smooth_ramp(a - b): 0.2 exactly far below, a exactly far above)
        got = smooth.ramp_max(np.array([-5.0, 5.0]), b, 0.1)
        assert got[0] == 0.2 and got[1] == 5.0
