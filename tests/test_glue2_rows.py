"""freewalk.model.rows.rows_many and count_nonzero: the values of as_rows and
np.count_nonzero, in one call."""

from __future__ import annotations

import numpy as np

from freewalk.model.rows import as_rows, count_nonzero, rows_many


def test_rows_many_gives_as_rows_of_each_and_the_array_itself_when_it_is_rows() -> None:
    rng = np.random.default_rng(3)
    rows3 = rng.normal(size=(4, 3))
    wide = rng.normal(size=(4, 6))[:, ::2]  # (not C-contiguous)
    ints = np.arange(4)
    cases: list[tuple[object, tuple[int, ...]]] = [
        (rows3, (3,)), (wide, (3,)), (ints, ()), (2.5, ()), ([1.0, 2.0, 3.0], (3,)),
        (rng.normal(size=(4, 3, 3)), (3, 3))]
    for shape in [(4,), (2, 2)]:
        xs = [(np.reshape(x, (*shape, *t)) if isinstance(x, np.ndarray) and np.size(x) == 4
               * int(np.prod(t)) else x, t) for x, t in cases]
        got = rows_many(shape, *xs)  # type: ignore[arg-type]
        assert len(got) == len(xs)
        for g, (x, t) in zip(got, xs, strict=True):
            want = as_rows(x, shape, t)  # type: ignore[arg-type]
            assert g.dtype == np.float64 and g.flags.c_contiguous
            assert g.shape == want.shape == (4, *t)
            np.testing.assert_array_equal(g, np.broadcast_to(np.asarray(x, float), (*shape, *t))
                                          .reshape(4, *t))
    # rows of one axis already: the array itself, no copy
    assert rows_many((4,), (rows3, (3,)))[0] is rows3


def test_count_nonzero_is_numpys() -> None:
    a = np.array([[True, False, True], [False, False, True]])
    assert count_nonzero(a) == np.count_nonzero(a) == 3
    assert count_nonzero(np.zeros(0, dtype=bool)) == 0
    assert count_nonzero(np.array([0.0, -0.0, np.nan, 2.0])) == 2
