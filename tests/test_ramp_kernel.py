"""smooth_ramp's compiled path (an array and one width: freewalk.walking.ramp_kernel around
NumPy's power) gives the bits of the NumPy expression, and the ramp's defining values."""

from __future__ import annotations

import numpy as np

from freewalk.checks import FloatArray
from freewalk.walking.smooth import smooth_ramp


def _numpy_ramp(x: FloatArray, width: float) -> FloatArray:
    """The ramp as NumPy computes it: 2 w u^4 (2.5 + u (u - 3)), u = clip((x / w + 1) / 2,
    0, 1), and x itself from x >= w on."""
    w = np.asarray(width, dtype=np.float64)
    u = np.clip((x / w + 1.0) * 0.5, 0.0, 1.0)
    return np.asarray(np.where(x >= w, x, 2.0 * w * u ** 4 * (2.5 + u * (u - 3.0))))


def test_the_compiled_ramp_is_numpy_s_to_the_bit() -> None:
    rng = np.random.default_rng(12)
    for _ in range(300):
        width = float(rng.choice([1e-3, 0.002, 0.016, 0.05, 0.3]) * rng.uniform(0.5, 2.0))
        shape = (2, *(int(k) for k in rng.integers(1, 5, size=rng.integers(0, 4))))
        x = rng.normal(0.0, width * float(rng.choice([0.3, 1.0, 3.0])), size=shape)
        flat = x.reshape(-1)
        flat[::3] = rng.uniform(-width, width, size=flat[::3].shape)
        flat[:2] = (-width, width)  # (the ends of the rounding)
        got, want = smooth_ramp(x, width), _numpy_ramp(x, width)
        assert got.shape == x.shape
        assert np.array_equal(got, want)
        assert np.array_equal(np.signbit(got), np.signbit(want))


def test_the_compiled_ramp_keeps_nan_and_its_defining_values() -> None:
    width = 0.02
    x = np.array([-1.0, -width, -0.5 * width, 0.0, 0.5 * width, width, 1.0, np.nan, np.inf,
                  -np.inf])
    got = smooth_ramp(x, width)
    assert got[0] == 0.0 and got[1] == 0.0 and got[-1] == 0.0  # no tail below -width
    assert got[5] == width and got[6] == 1.0 and got[8] == np.inf  # x itself from width on
    assert np.isclose(got[3], 5.0 / 32.0 * width, rtol=0, atol=1e-15)  # 5/32 width at 0
    assert 0.0 < got[2] < got[3] < got[4] < width
    assert np.isnan(got[7])
    # a strided array takes NumPy's expression: the same values
    wide = np.repeat(x[:7], 2)[::2]
    assert np.array_equal(smooth_ramp(wide, width), got[:7])
