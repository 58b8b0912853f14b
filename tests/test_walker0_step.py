"""Session 14 (walker0): a crowd's uncorrected step (constraint 0) without a frame axis.

:func:`freewalk.walking.supports.unlaid_step` is checked against :func:`analyse` of the same
frame with a frame axis of one put first (the way every step took before), bit for bit
(NaN anchors, -0.0 rolls compared by their bits), and a Walker's poses of two steps share no
memory (a caller keeping both sees each step's own).
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import numpy as np
import pytest

from freewalk.paths import Path
from freewalk.walking.correct import LEG_GEOMETRY
from freewalk.walking.crowd import Crowd, Walker
from freewalk.walking.pipeline import _frames_first
from freewalk.walking.predict import predict
from freewalk.walking.supports import SupportState, analyse, unlaid_step

DT = 1.0 / 60.0


def same_bits(a: Any, b: Any) -> bool:
    """Equal shapes, dtypes and bytes (NaN equal to NaN of the same bits, -0.0 not 0.0)."""
    x, y = np.asarray(a), np.asarray(b)
    return x.shape == y.shape and x.dtype == y.dtype and x.tobytes() == y.tobytes()


def state_fields_equal(a: SupportState, b: SupportState) -> list[str]:
    """The names of the fields whose arrays differ in shape or bits (a frame axis dropped)."""
    return [f.name for f in fields(SupportState)
            if not same_bits(np.asarray(getattr(a, f.name)),
                             np.asarray(getattr(b, f.name)).reshape(
                                 np.shape(getattr(a, f.name))))]


@pytest.mark.parametrize("phases", [False, True])
@pytest.mark.parametrize("path", [Path.line(), Path.circle(3.0)])
def test_unlaid_step_is_the_analysis_of_its_frame(phases: bool, path: Path) -> None:
    n = 5
    crowd = Crowd(n, vr=np.linspace(0.4, 2.6, n), lane=np.arange(n) * 0.8, constraint=0,
                  path=path, phases=phases)
    for k in range(40):  # every foot through contacts starting and ending
        crowd.step(DT)
        st = crowd.state
        pred = predict(crowd.model, st.options, crowd._moment(False))
        contact, active, carried = unlaid_step(pred, st.support, phases)
        sup = analyse(LEG_GEOMETRY, _frames_first(pred), st.support, 0, phases)
        assert same_bits(contact, sup.contact[0]), k
        assert same_bits(active, sup.support[0]), k
        expected = SupportState(**{**sup.carried.__dict__, "last_q": pred.q_coach})
        assert state_fields_equal(carried, expected) == [], k
        assert not np.shares_memory(contact, st.support.contact)


def test_unlaid_step_carries_nan_anchors_from_a_contact_start() -> None:
    # constraint 0 lays no anchors: a foot whose contact starts carries NaN (a new walker's
    # anchors are zeros until its first contact)
    crowd = Crowd(2, vr=[1.0, 2.0], constraint=0)
    starts = 0
    for _ in range(160):
        before = crowd.state.support.contact.copy()
        crowd.step(DT)
        now = crowd.state.support
        began = now.contact & ~before
        starts += int(began.sum())
        assert np.isnan(now.anchors[began]).all()
        assert np.isnan(now.heading[began]).all()
    assert starts >= 4


def test_walker_poses_of_two_steps_share_no_memory() -> None:
    w = Walker(1.2, constraint=0)
    first = w.step(DT)
    second = w.step(DT)
    for f in fields(first):
        a, b = getattr(first, f.name), getattr(second, f.name)
        if isinstance(a, np.ndarray) and a.size:
            assert not np.shares_memory(a, b), f.name
    # and the first is still the first step's: a pose taken again at that time differs
    assert not np.array_equal(first.positions, second.positions)
