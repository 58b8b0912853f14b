"""The primary adaptation (4.3, 5.1 C) of a batch is computed once per distinct row
(walking/adapt.py): every row must be what that row alone gives, bit for bit, whether the
batch's rows are all the same (a clip at a constant VR), partly the same (a crowd of a few
gaits and styles) or all different (a VR ramp)."""

from __future__ import annotations

import numpy as np
import pytest

from freewalk.checks import FloatArray
from freewalk.model.motor import Gait, free_gait
from freewalk.model.personify import load_style
from freewalk.model.trajectories import ControlTable
from freewalk.walking.adapt import Adaptation, primary_adaptation
from freewalk.walking.options import given_options
from freewalk.walking.predict import UNIT_SKELETON
from freewalk.walking.records import Personification


def _alone(table: ControlTable, gait: Gait, alpha: dict[str, FloatArray],
           beta: dict[str, FloatArray], i: int) -> Adaptation:
    """Row ``i`` of the batch computed by itself (a batch of one)."""
    one = free_gait(np.asarray(gait.vr)[i:i + 1], table.laws)
    pick = [{k: np.asarray(v)[i:i + 1] if np.ndim(v) and np.shape(v)[0] == gait.vr.shape[0]
             else v for k, v in d.items()} for d in (alpha, beta)]
    return primary_adaptation(UNIT_SKELETON, table, one, *pick)


@pytest.mark.parametrize("vrs", [
    [1.4] * 9,                                   # all the same
    [1.0, 1.4, 1.0, 1.0, 2.2, 1.4, 1.0, 2.2],    # a few distinct rows
    list(np.linspace(0.3, 2.5, 7)),              # every row its own
])
def test_each_row_is_the_row_alone(vrs: list[float]) -> None:
    table = given_options(1, None, {}).model
    gait = free_gait(np.asarray(vrs), table.laws)
    n = len(vrs)
    # per-walker styles: walkers 1 and 4 tired, the others neutral (sided arrays (n, 2))
    neutral = Personification.from_style(given_options(1, None, {}).style, n).values
    tired = Personification.from_style(load_style("tired"), n).values
    alpha = {k: np.where(np.isin(np.arange(n), [1, 4]).reshape(-1, *[1] * (v.ndim - 1)),
                         tired["alpha"][k], v) for k, v in neutral["alpha"].items()}
    beta = {k: np.where(np.isin(np.arange(n), [1, 4]).reshape(-1, *[1] * (v.ndim - 1)),
                        tired["beta"][k], v) for k, v in neutral["beta"].items()}
    batch = primary_adaptation(UNIT_SKELETON, table, gait, alpha, beta)
    assert batch.lcp_ratio.shape == (n,)
    for i in range(n):
        one = _alone(table, gait, alpha, beta, i)
        for got, want in zip(batch, one, strict=True):
            assert np.array_equal(got[i], want[0])
    # (the tired walkers differ from the neutral ones at the same VR: the rows were not
    # merged across styles)
    if vrs[1] == vrs[0]:
        assert batch.tcp[1] != batch.tcp[0]


def test_a_clip_style_shared_by_every_frame() -> None:
    # a clip's personification is one style for all frames: scalars (), sided (2,)
    table = given_options(1, None, {}).model
    values = Personification.from_style(load_style("sneaking")).values
    gait = free_gait(np.array([[1.2, 1.2, 1.2], [1.2, 0.8, 1.2]]), table.laws)
    batch = primary_adaptation(UNIT_SKELETON, table, gait, values["alpha"], values["beta"])
    assert batch.tcp.shape == (2, 3)
    for vr, (i, j) in ((1.2, (0, 0)), (0.8, (1, 1))):
        one = primary_adaptation(UNIT_SKELETON, table, free_gait(np.array([vr]), table.laws),
                                 values["alpha"], values["beta"])
        for got, want in zip(batch, one, strict=True):
            assert np.array_equal(got[i, j], want[0])
    assert batch.lcp_ratio[1, 1] != batch.lcp_ratio[1, 0]


@pytest.mark.parametrize("shared", [True, False])
def test_rows_all_alike_are_the_row_alone(shared: bool) -> None:
    # every row the same (a clip at a constant VR): the style shared (scalars (), sided (2,))
    # or given per row as equal arrays (n,) and (n, 2) that are not broadcast views
    table = given_options(1, None, {}).model
    gait = free_gait(np.full((3, 4), 1.3), table.laws)
    style = load_style("sneaking")
    values = Personification.from_style(style).values
    alpha: dict[str, FloatArray] = dict(values["alpha"])
    beta: dict[str, FloatArray] = dict(values["beta"])
    if not shared:
        alpha, beta = ({k: np.array(np.broadcast_to(v, (3, 4, *np.shape(v))))
                        for k, v in d.items()} for d in (alpha, beta))
    batch = primary_adaptation(UNIT_SKELETON, table, gait, alpha, beta)
    one = primary_adaptation(UNIT_SKELETON, table, free_gait(np.array([1.3]), table.laws),
                             values["alpha"], values["beta"])
    for got, want in zip(batch, one, strict=True):
        assert got.shape == (3, 4) and got.flags.writeable
        assert np.array_equal(got, np.full((3, 4), want[0]))
    # one row of another VR among them: that row its own, the others still the shared one
    vr = np.full((3, 4), 1.3)
    vr[2, 1] = 0.9
    mixed = primary_adaptation(UNIT_SKELETON, table, free_gait(vr, table.laws), alpha, beta)
    other = primary_adaptation(UNIT_SKELETON, table, free_gait(np.array([0.9]), table.laws),
                               values["alpha"], values["beta"])
    for got, want, odd in zip(mixed, one, other, strict=True):
        assert np.array_equal(got[2, 1], odd[0]) and np.array_equal(got[0, 0], want[0])


def test_distinct_counts_bit_patterns_as_a_unique_of_the_int64_view_does() -> None:
    from freewalk.walking.adapt import _distinct

    x = np.array([0.0, -0.0, 1.5, 1.5, np.nan, 2.0, 0.0, -1.0])
    assert _distinct(x) == np.unique(x.view(np.int64)).size == 6  # (-0 and +0 differ)
    assert _distinct(np.empty(0)) == 0
    assert _distinct(np.full(7, 3.25)) == 1
    y = np.random.default_rng(3).integers(0, 50, 400).astype(np.float64)
    assert _distinct(y) == np.unique(y).size
