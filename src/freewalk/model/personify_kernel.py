"""Compiled (numba) kernel of personification (4.2) on a packed trajectory table, one batch
row at a time: personified = alpha * reference + beta, plus the noise of the trajectories
that have some. :func:`freewalk.model.personify.personify` holds the documentation and the
typed entry point and imports this module on first use.

Layouts (float64, C-contiguous; N rows): ``reference`` and ``out`` (N, 19) in the column
order of :mod:`freewalk.model.trajectories.kernel`; ``alpha``, ``beta`` and ``noise`` (N, 19),
or (1, 19) for values the same in every row (row r takes row r % rows); ``noisy`` (19,)
int64, 1 for a column whose noise is added.
"""

from __future__ import annotations

import numba

from freewalk.checks import FloatArray, IntArray
from freewalk.compiled import jit, parallel_jit
from freewalk.threads import run

PARALLEL_ROWS = 8192
"""Rows from which the parallel kernel pays: a row is 19 multiply-adds (tens of
nanoseconds), so only large batches repay waking the second thread."""


@jit
def personify_row(reference: FloatArray, alpha: FloatArray, beta: FloatArray,
                  noise: FloatArray, noisy: IntArray, out: FloatArray) -> None:
    """One row: out = alpha * reference + beta, + noise in the ``noisy`` columns."""
    for c in range(reference.shape[0]):
        v = reference[c] * alpha[c] + beta[c]
        if noisy[c]:
            v = v + noise[c]
        out[c] = v


@jit
def _block(b: int, blocks: int, n: int) -> tuple[int, int]:
    """Rows [lo, hi) of block ``b`` when ``n`` rows are split into ``blocks`` blocks."""
    return b * n // blocks, (b + 1) * n // blocks


@jit
def _personify_serial(reference: FloatArray, alpha: FloatArray, beta: FloatArray,
                      noise: FloatArray, noisy: IntArray, out: FloatArray) -> None:
    for r in range(reference.shape[0]):
        personify_row(reference[r], alpha[r % alpha.shape[0]], beta[r % beta.shape[0]],
                      noise[r % noise.shape[0]], noisy, out[r])


@parallel_jit
def _personify_parallel(blocks: int, reference: FloatArray, alpha: FloatArray,
                        beta: FloatArray, noise: FloatArray, noisy: IntArray,
                        out: FloatArray) -> None:
    for b in numba.prange(blocks):
        lo, hi = _block(b, blocks, reference.shape[0])
        for r in range(lo, hi):
            personify_row(reference[r], alpha[r % alpha.shape[0]], beta[r % beta.shape[0]],
                      noise[r % noise.shape[0]], noisy, out[r])


def personify_rows(reference: FloatArray, alpha: FloatArray, beta: FloatArray,
                   noise: FloatArray, noisy: IntArray, out: FloatArray) -> None:
    """Every row of ``out`` (:func:`personify_row`)."""
    run(_personify_serial, _personify_parallel, reference.shape[0], PARALLEL_ROWS,
        reference, alpha, beta, noise, noisy, out)
