"""The support analysis (5.1 E) laid only where a contact begins, none at constraint 0, and a
walker switched from constraint 0 to another starting its analysis afresh (issue 12).

The reference here is the analysis as it was written before: every foot of every frame laid
on the floor (``anchor_layout`` on the whole chunk), then the anchors of the frames where a
contact begins picked. The analysis now lays only those feet: it must give the same walk to
the bit, on a stepped crowd and on a clip's chunks, on the plane and on a height field.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from freewalk.checks import FloatArray
from freewalk.model.floor import Floor, ramp_and_bumps
from freewalk.paths import Path
from freewalk.walking import supports
from freewalk.walking.clip import walk_clip
from freewalk.walking.correct import LEG_GEOMETRY
from freewalk.walking.crowd import Crowd, Walker
from freewalk.walking.pipeline import _frames_first
from freewalk.walking.predict import predict
from freewalk.walking.schedule import Schedule
from freewalk.walking.supports import SupportState, anchor_layout, heading_of

DT = 1.0 / 60.0


def _laid_everywhere(pred: Any, state: SupportState, depth: Any, sites: Any, start: Any,
                     uneven: bool) -> tuple[Any, Any]:
    """The former analysis: every foot of every frame laid (the analysis then picks the
    frames where a contact starts)."""
    foot_x, h, fl = pred.feet_axes(0), pred.heights, pred.floor
    first = np.argmax(depth, axis=-1)
    if uneven:
        first = np.where(foot_x[..., 2] > 0.0, 0, first)
    point = np.take_along_axis(sites, first[..., None, None], axis=-2)[..., 0, :]
    heading = heading_of(foot_x)
    new_anchor = anchor_layout(first, point, heading, h[..., None], fl)
    if not np.isfinite(np.asarray(state.last_time)).any():
        ahead = (np.arange(4) >= first[0][..., None]) & (first[0] >= 2)[..., None]
        laid0 = sites[0].copy()
        laid0[..., 2] = fl.height(sites)[0]
        new_anchor[0] = np.where(ahead[..., None], laid0, new_anchor[0])
    return new_anchor, heading


def _crowd_walk(constraint: int, floor: Floor | None, steps: int) -> list[Any]:
    n = 24
    crowd = Crowd(n, vr=np.linspace(0.2, 2.6, n), lane=np.arange(n) * 0.8, style="tired",
                  constraint=constraint, floor=floor, path=Path.circle(6.0))
    poses = [crowd.pose()] + [crowd.step(DT) for _ in range(steps)]
    return [(p.positions, p.contact, p.active_support, p.residual) for p in poses] + [
        crowd.state.support.anchors]


@pytest.mark.parametrize("constraint, floor", [(3, None), (5, ramp_and_bumps())],
                         ids=["planted feet", "height field"])
def test_laying_only_the_starting_feet_is_the_former_analysis(
        constraint: int, floor: Floor | None, monkeypatch: pytest.MonkeyPatch) -> None:
    now = _crowd_walk(constraint, floor, 50)
    clip_now = walk_clip(1.5, 60.0, vr=Schedule.constant(1.4), constraint=constraint,
                         floor=floor, style="tired", path=Path.circle(4.0))
    monkeypatch.setattr(supports, "_laid", _laid_everywhere)
    before = _crowd_walk(constraint, floor, 50)
    clip_before = walk_clip(1.5, 60.0, vr=Schedule.constant(1.4), constraint=constraint,
                            floor=floor, style="tired", path=Path.circle(4.0))
    for a, b in zip(now, before, strict=True):
        for x, y in zip(a if isinstance(a, tuple) else (a,), b if isinstance(b, tuple)
                        else (b,), strict=True):
            assert np.array_equal(x, y)
    assert np.array_equal(clip_now.positions, clip_before.positions)
    assert np.array_equal(clip_now.pose.contact, clip_before.pose.contact)
    assert np.array_equal(clip_now.pose.active_support, clip_before.pose.active_support)


def test_constraint_0_reports_the_flags_of_the_full_analysis() -> None:
    # the flags a walk at constraint 0 reports (metrics, the designer) are those of the
    # analysis that lays the anchors (constraints 1 and 2 lay them, and neither changes
    # which feet are in contact: only constraints 3-5 let a foot go out of reach)
    n = 16
    crowd = Crowd(n, vr=np.linspace(0.2, 2.6, n), lane=np.arange(n) * 0.8, constraint=0)
    starts = 0
    for _ in range(70):
        before = crowd.state.support
        pose = crowd.step(DT)
        pred = _frames_first(predict(crowd.model, crowd.options, crowd.moment()))
        full = supports.analyse(LEG_GEOMETRY, pred, before, 1, False)
        assert np.array_equal(pose.contact, full.contact[0])
        assert np.array_equal(pose.active_support, full.support[0])
        starts += int((full.contact[0] & ~before.contact).sum())
    assert starts >= n  # contacts began throughout
    assert not crowd.state.support.laid().any()  # no anchors were laid


def _correction(walker: Walker, coach: Walker, steps: int, switch: int | None
                ) -> FloatArray:
    """(steps, 21) each joint's distance from its coach's (the walk at constraint 0)."""
    out = []
    for k in range(steps):
        if k == switch:
            walker.set_constraint(3)
        out.append(walker.step(DT).positions - coach.step(DT).positions)
    distance: FloatArray = np.linalg.norm(np.array(out), axis=-1)
    return distance


@pytest.mark.parametrize("vr", [0.8, 1.4, 2.2])
@pytest.mark.parametrize("switch", [40, 63])
def test_a_switch_from_constraint_0_to_3_starts_afresh_without_a_jump(vr: float,
                                                                       switch: int) -> None:
    steps = 130
    switched = _correction(Walker(vr, constraint=0), Walker(vr, constraint=0), steps, switch)
    planted = _correction(Walker(vr, constraint=3), Walker(vr, constraint=0), steps, None)
    # the switch is a fresh start of the analysis: the same as a twin whose analysis is
    # emptied there
    twin, twin_coach = Walker(vr, constraint=0), Walker(vr, constraint=0)
    for _ in range(switch):
        twin.step(DT)
        twin_coach.step(DT)
    twin.set_constraint(3)
    twin.state.support = SupportState.empty((1,))
    first = twin.step(DT).positions - twin_coach.step(DT).positions
    assert np.allclose(np.linalg.norm(first, axis=-1), switched[switch], atol=1e-12)
    # no jump beyond a fresh start: the correction the switch brings in at once (a new
    # walker's start correction) is no larger than the walk at constraint 3 makes anyway,
    # and it settles from there within twice that walk's largest change per frame. (Measured,
    # these cases: 12-45 mm at the switch, settling by at most 1.8 times the walk's own
    # change; the analysis carried from constraint 0 before, anchors where the sliding coach
    # foot had landed, jumped by 35-120 mm and settled by as much.)
    change = np.abs(np.diff(switched, axis=0)).max(axis=-1)
    own = np.abs(np.diff(planted, axis=0)).max(axis=-1)
    assert 0.0 < switched[switch].max() <= 0.6 * planted.max()
    assert change[switch:].max() <= 2.0 * own.max()
    assert switched[:switch].max() == 0.0  # constraint 0: the coach
