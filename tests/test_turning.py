"""Feet that anticipate a turn (freewalk.walking.turning): on a curve the coach sets each foot down
facing the heading of its mid-support, so a planted foot does not twist while the body turns
above it, and on a straight path nothing changes."""

import numpy as np

from freewalk.model.skeleton import JOINT_INDEX
from freewalk.paths import Path
from freewalk.walking.clip import walk_clip
from freewalk.walking.schedule import parse_schedule
from freewalk.walking.turning import support_lead, turn_ahead


def test_support_lead_runs_through_the_support_and_back_smoothly() -> None:
    ds = 0.6
    phase = np.linspace(0.0, 1.0, 2001)[:-1]
    lead = support_lead(np.stack([phase, phase], axis=-1), np.float64(ds))[:, 0]
    # half a support ahead at foot strike, nothing at mid-support,
    # half a support behind at foot off, and back to half ahead at the next strike
    assert np.isclose(lead[0], ds / 2)
    assert abs(lead[np.searchsorted(phase, ds / 2)]) < 1e-3
    assert np.isclose(support_lead(np.array([[ds - 1e-9, ds - 1e-9]]), ds)[0, 0], -ds / 2)
    assert np.isclose(support_lead(np.array([[1 - 1e-9, 1 - 1e-9]]), ds)[0, 0], ds / 2,
                      atol=1e-6)
    # in support the lead falls one cycle per cycle (the foot holds its heading)
    k = phase < ds
    assert np.allclose(np.diff(lead[k]), -np.diff(phase[k]))
    # continuous, with a continuous rate (no kink where the swing begins or ends)
    step = np.diff(np.concatenate([lead, lead[:1]]))
    assert np.abs(step).max() < 2e-3
    assert np.abs(np.diff(step)).max() < 1e-5


def test_turn_ahead_is_the_heading_change_along_the_path() -> None:
    circle = Path.circle(2.0)
    arc = np.array([0.3, 1.0])
    lead = np.array([[0.5, -0.25], [1.0, 0.0]])
    # a left circle of radius R turns by lead / R radians
    assert np.allclose(turn_ahead(circle, arc, lead), lead / 2.0)
    assert np.allclose(turn_ahead(Path.line(), arc, lead), 0.0)


def _foot_yaw_change_in_support(path: Path) -> float:
    """The largest change of the left foot's heading over one of its supports, degrees."""
    m = walk_clip(6.0, 60, vr=parse_schedule(1.4), path=path, constraint=0)
    axis = m.pose.rotations[:, JOINT_INDEX["LeftFoot"], :, 0]
    yaw = np.unwrap(np.arctan2(axis[:, 1], axis[:, 0]))
    sup = m.pose.support[:, 0]
    starts = np.flatnonzero(sup[1:] & ~sup[:-1]) + 1
    ends = np.flatnonzero(~sup[1:] & sup[:-1]) + 1
    worst = 0.0
    for a in starts:
        b = ends[ends > a]
        if b.size:
            worst = max(worst, float(np.ptp(yaw[a:b[0]])))
    return float(np.degrees(worst))


def test_a_supporting_foot_keeps_its_heading_on_a_curve() -> None:
    # the coach alone (no correction). On circle:2 at VR 1.4 the body turns by
    # speed * support duration / R (about 24 deg) during a support; the supporting foot
    # turns by a fraction of that (a foot turning with the body: the whole 24 deg)
    from freewalk.model.motor import free_gait

    g = free_gait(1.4)
    turned = np.degrees(1.4 * 0.53 * 1.75 * float(g.stance_fraction / g.fc) / 2.0)
    assert turned > 20.0
    assert _foot_yaw_change_in_support(Path.circle(2.0)) < 0.25 * turned
    assert _foot_yaw_change_in_support(Path.line()) < 1.5
