"""Stepped walkers through the public API (``freewalk.Crowd``, ``freewalk.Walker``,
``freewalk.paths.Path``, ``freewalk.model.floor``), held against expectations computed here:
the clock's integrals (5.1 B: dR = integral of VR, t% = integral of fc, the arc length
dP Tj + start, Tj = 0.53 H), the geometry of the paths (4.3, 5.1 D), symmetries of the line
and the circle, and a second computation of the same motion (a twin walker, two half steps
taken by hand, a walker alone instead of in a crowd)."""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from freewalk import Crowd, FreewalkError, Walker
from freewalk.checks import FloatArray
from freewalk.model.floor import GridFloor
from freewalk.paths import Path

DT = 1.0 / 60.0
"""The designer's step, seconds."""
LEG_FRACTION = 0.53
"""Tj = 0.53 H (the paper's leg length, 3.1)."""
SAME = 1e-9
"""Two computations of the same motion agree to this, metres."""
POSE_FIELDS = ("time", "positions", "rotations", "local", "sites", "phase", "support",
               "double_support", "contact", "active_support", "residual", "coach", "progress")
"""The array fields of a pose."""
GAIT_FIELDS = ("vr", "lcr", "fc", "stance_fraction")
"""The walk motor's values a pose carries (3.2, 3.3)."""


Floats = FloatArray
Height = Callable[[Floats, Floats], Floats]
"""A floor's height z = h(x, y), metres."""


def assert_same_pose(a: Any, b: Any, atol: float = 0.0) -> None:
    """Every field of two poses equal (to ``atol``: metres, radians), their gaits too."""
    pairs = [(name, getattr(a, name), getattr(b, name)) for name in POSE_FIELDS]
    pairs += [(f"gait.{name}", getattr(a.gait, name), getattr(b.gait, name))
              for name in GAIT_FIELDS]
    for name, x, y in pairs:
        np.testing.assert_allclose(np.asarray(x, dtype=np.float64),
                                   np.asarray(y, dtype=np.float64),
                                   atol=atol, rtol=0.0, err_msg=name)


def circle_point(radius: float, s: Floats | float) -> Floats:
    """(x, y) of arc length ``s`` on the circle that starts at the origin heading +x and
    turns left (centre (0, R))."""
    a = np.asarray(s) / radius
    return np.stack([radius * np.sin(a), radius * (1.0 - np.cos(a))], axis=-1)


def rotate_about(points: Floats, centre: Floats, angle: float) -> Floats:
    c, s = np.cos(angle), np.sin(angle)
    out = np.array(points, dtype=np.float64)
    xy = out[..., :2] - centre
    out[..., 0] = centre[0] + c * xy[..., 0] - s * xy[..., 1]
    out[..., 1] = centre[1] + s * xy[..., 0] + c * xy[..., 1]
    return out


def ramp_grid(slope: float = 0.08, bump: float = 0.02, wavelength: float = 1.2,
              ramp_start: float = 1.5) -> tuple[GridFloor, Height]:
    """A GridFloor sampled every 2.5 cm from a ramp with smooth bumps (flat before
    ``ramp_start``), and the exact height function it samples (the grid's bilinear error is
    under 0.1 mm for these bumps)."""

    def height(x: Floats, y: Floats) -> Floats:
        u = np.maximum(np.asarray(x) - ramp_start, 0.0)
        bumps = bump * 0.5 * (1.0 - np.cos(2.0 * np.pi * u / wavelength))
        return np.asarray(slope * u + bumps + 0.0 * y)

    spacing = 0.025
    xs = np.arange(-2.0, 12.0 + spacing / 2, spacing)
    ys = np.arange(-2.0, 2.0 + spacing / 2, spacing)
    grid = GridFloor(float(xs[0]), float(ys[0]), spacing, height(xs[None, :], ys[:, None]))
    return grid, height


# -- pose() -----------------------------------------------------------------------------------

def test_pose_between_steps_is_the_last_step_of_a_walker_and_of_a_crowd() -> None:
    w = Walker(vr=1.1, style="tired", seed=3)
    crowd = Crowd(3, height=[1.5, 1.75, 1.9], vr=[0.6, 1.2, 2.0], path=Path.circle(3.0))
    steps = [DT, 0.5 * DT, 2.0 * DT, DT]
    for k in range(40):
        last = w.step(steps[k % 4])
        last_crowd = crowd.step(steps[k % 4])
    assert float(last.time) == pytest.approx(sum(steps) * 10, abs=1e-12)
    assert_same_pose(w.pose(), last)
    assert_same_pose(w.pose(), last)  # asking twice changes nothing
    assert_same_pose(crowd.pose(), last_crowd)
    # the pose is of the walker's present state: the next step goes on from it
    nxt = w.step(DT)
    assert float(nxt.time) == pytest.approx(float(last.time) + DT, abs=1e-12)
    assert 0.0 < float(np.abs(nxt.positions - last.positions).max()) < 0.05


def test_pose_after_set_constraint_is_computed_again_at_the_same_state() -> None:
    # a walker that changes its constraint to 0 mid-walk and a twin that walked with 0 all
    # along have the same clock and gait; with no correction the pose depends on nothing else
    w = Walker(vr=1.3, constraint=3)
    twin = Walker(vr=1.3, constraint=0)
    for k in range(50):
        w.set_vr(1.3 + 0.01 * k)
        twin.set_vr(1.3 + 0.01 * k)
        planted = w.step(DT)
        free = twin.step(DT)
    # the correction did something: the constraint-3 pose is not the coach's
    assert float(np.abs(planted.positions - free.positions).max()) > 1e-3
    w.set_constraint(0)
    again = w.pose()
    assert float(again.time) == float(planted.time)
    assert_same_pose(again, free, atol=SAME)
    for _ in range(10):
        assert_same_pose(w.step(DT), twin.step(DT), atol=SAME)


def test_pose_after_with_path_is_computed_again_at_the_same_state() -> None:
    w = Walker(vr=1.0, constraint=0)
    twin = Walker(vr=1.0, constraint=0, path=Path.circle(2.5))
    for _ in range(45):
        before = w.step(DT)
        on_circle = twin.step(DT)
    w.with_path(Path.circle(2.5))
    again = w.pose()
    assert float(again.time) == float(before.time)
    assert float(again.progress) == pytest.approx(float(before.progress), abs=1e-12)
    assert_same_pose(again, on_circle, atol=SAME)
    # the pose computed before the change is not what pose() returns now
    assert float(np.abs(again.positions - before.positions).max()) > 0.01


# -- the clock: dR, t% and the arc length -------------------------------------------------------

def test_the_clock_integrates_vr_and_fc_and_the_arc_length_is_dr_tj() -> None:
    h, start = 1.6, 0.7
    tj = LEG_FRACTION * h
    crowd = Crowd(1, height=h, vr=0.8, start=start, response=0.4)
    p = crowd.pose()
    assert float(p.progress[0]) == pytest.approx(start, abs=1e-12)
    assert p.phase[0].tolist() == [0.0, 0.5]  # left heel strike, the right leg half a cycle on
    d_rel, t_pct, prev = 0.0, 0.0, p
    for k in range(150):
        if k == 30:
            crowd.set_vr(2.1)
        if k == 90:
            crowd.set_dc(1.4)
        dt = DT if k % 3 else 0.5 * DT
        p = crowd.step(dt)
        # trapezoid rule on the rates at both ends of the step (5.1 B)
        d_rel += 0.5 * dt * float(prev.gait.vr[0] + p.gait.vr[0])
        t_pct += 0.5 * dt * float(prev.gait.fc[0] + p.gait.fc[0])
        prev = p
        assert float(p.progress[0]) == pytest.approx(start + d_rel * tj, abs=1e-9)
        np.testing.assert_allclose(p.phase[0], np.mod([t_pct, t_pct + 0.5], 1.0), atol=1e-9)
    # the gait the walk motor gave is one of the motor: VR = LcR fc
    np.testing.assert_allclose(p.gait.vr, p.gait.lcr * p.gait.fc, rtol=1e-12)
    assert d_rel > 2.0 and t_pct > 1.5


def test_set_speed_sets_vr_to_speed_over_the_leg_length() -> None:
    h = 1.6
    tj = LEG_FRACTION * h
    w = Walker(height=h, vr=1.0, response=0.0)
    w.step(DT)
    w.set_speed(1.1)
    p1 = w.step(DT)
    assert float(p1.gait.vr) == pytest.approx(1.1 / tj, rel=1e-12)
    p2 = w.step(DT)
    # at a constant VR the path is covered at VR Tj m/s: the speed asked for
    assert float(p2.progress) - float(p1.progress) == pytest.approx(1.1 * DT, abs=1e-12)
    # faster than VR = 3 allows for this body: refused at the call, naming the speed and
    # the limit in m/s; the walker walks on as if the call had not been made
    twin = copy.deepcopy(w)
    top = 3.0 * tj
    with pytest.raises(FreewalkError, match=r"speed") as err:
        w.set_speed(top + 0.05)
    assert f"{top:.3g}" in str(err.value)
    assert isinstance(err.value, ValueError)
    assert_same_pose(w.step(DT), twin.step(DT))
    w.set_speed(top)  # the limit itself is a speed the motor accepts
    assert float(w.step(DT).gait.vr) == pytest.approx(3.0, rel=1e-12)


def test_set_dc_sets_fc_to_one_over_dc_and_holds_lcr() -> None:
    w = Walker(vr=1.3, response=0.0)
    before = w.step(DT)
    lcr = float(before.gait.lcr)
    w.set_dc(1.25)
    p = w.step(DT)
    assert float(p.gait.fc) == pytest.approx(1.0 / 1.25, rel=1e-12)
    assert float(p.gait.lcr) == pytest.approx(lcr, rel=1e-12)
    assert float(p.gait.vr) == pytest.approx(lcr / 1.25, rel=1e-12)  # VR = LcR fc
    # t% advances by fc dt per step
    q = w.step(DT)
    assert float(np.mod(q.phase[0] - p.phase[0], 1.0)) == pytest.approx(DT / 1.25, abs=1e-12)
    # with the default response the gait moves towards Dc = 0.9 s and reaches it, LcR held
    s = Walker(vr=1.3)
    lcr, fc = float(s.pose().gait.lcr), float(s.pose().gait.fc)
    s.set_dc(0.9)
    first = s.step(DT)
    assert fc < float(first.gait.fc) < 1.0 / 0.9  # on its way, no jump
    for _ in range(240):
        last = s.step(DT)
    assert float(last.gait.fc) == pytest.approx(1.0 / 0.9, rel=1e-3)
    assert float(last.gait.lcr) == pytest.approx(lcr, rel=1e-3)


# -- start and lane ---------------------------------------------------------------------------

def test_start_and_lane_on_a_line_are_a_translation() -> None:
    # the line and its flat floor are the same everywhere: a walker that starts 2.5 m on,
    # or walks 0.7 m to the right of the path, walks the same motion translated
    crowd = Crowd(3, start=[0.0, 2.5, 0.0], lane=[0.0, 0.0, -0.7], vr=1.4)
    p = crowd.pose()
    np.testing.assert_allclose(p.progress, [0.0, 2.5, 0.0], atol=1e-12)
    for k in range(60):
        if k:
            p = crowd.step(DT)
        np.testing.assert_allclose(p.positions[1], p.positions[0] + [2.5, 0.0, 0.0], atol=SAME)
        np.testing.assert_allclose(p.positions[2], p.positions[0] + [0.0, -0.7, 0.0], atol=SAME)
        np.testing.assert_allclose(p.sites[2], p.sites[0] + [0.0, -0.7, 0.0], atol=SAME)
    assert float(p.progress[1] - p.progress[0]) == pytest.approx(2.5, abs=1e-12)


def test_start_on_a_circle_is_a_rotation_about_its_centre() -> None:
    r, s0 = 2.5, 3.0
    centre = np.array([0.0, r])
    crowd = Crowd(2, start=[0.0, s0], vr=1.2, path=Path.circle(r))
    p = crowd.pose()
    np.testing.assert_allclose(p.progress, [0.0, s0], atol=1e-12)  # it begins at ``start``
    for k in range(60):
        if k:
            p = crowd.step(DT)
        turned = rotate_about(p.positions[0], centre, s0 / r)
        np.testing.assert_allclose(p.positions[1], turned, atol=SAME)
    # ... and the body is on the circle at arc length start + dR Tj
    hips = p.positions[1, 0, :2]
    ahead = circle_point(r, float(p.progress[1]))
    assert float(np.linalg.norm(hips - ahead)) < 0.1


def test_a_lane_on_a_circle_keeps_the_arc_length_at_another_radius() -> None:
    r, lane = 3.0, 0.6
    centre = np.array([0.0, r])
    crowd = Crowd(2, lane=[0.0, lane], vr=1.2, path=Path.circle(r), start=[0.0, 1.0])
    # it begins at its start, ``lane`` to the left of the path (towards the centre)
    first = crowd.pose().positions[:, 0, :2]
    inward = centre - circle_point(r, 1.0)
    expected = circle_point(r, 1.0) + lane * inward / np.linalg.norm(inward)
    assert float(np.linalg.norm(first[1] - expected)) < 0.06
    assert float(np.linalg.norm(first[0])) < 0.06
    radius, angle, progress = [], [], []
    for _ in range(90):
        p = crowd.step(DT)
        progress.append(p.progress)
        rel = p.positions[:, 0, :2] - centre
        radius.append(np.linalg.norm(rel, axis=-1))
        angle.append(np.arctan2(rel[:, 0], -rel[:, 1]))  # 0 at the start, counterclockwise
    rad, ang = np.array(radius), np.unwrap(np.array(angle), axis=0)
    # the lane is to the left of the path, towards the centre (a sway of a few cm aside)
    assert np.abs(rad[:, 0] - r).max() < 0.06
    assert np.abs(rad[:, 1] - (r - lane)).max() < 0.06
    # both walkers are where the arc length puts them on the path: angle = progress / R
    # (the sway moves the body a few cm along and across)
    np.testing.assert_allclose(ang, np.array(progress) / r, atol=0.05 / (r - lane))
    np.testing.assert_allclose(p.progress[1] - p.progress[0], 1.0, atol=1e-12)


# -- with_path, private paths -------------------------------------------------------------------

def test_with_path_keeps_the_distance_and_follows_the_new_path_from_there() -> None:
    r = 2.0
    w = Walker(vr=1.2)
    for _ in range(60):
        w.step(DT)
    covered = float(w.pose().progress)
    w.with_path(Path.circle(r))
    assert float(w.pose().progress) == pytest.approx(covered, abs=1e-12)
    hips, arcs = [], []
    for _ in range(120):
        p = w.step(DT)
        hips.append(p.positions[0, :2])
        arcs.append(float(p.progress))
    arc = np.array(arcs)
    # the arc length goes on from the distance covered, at VR Tj m/s
    assert arc[0] == pytest.approx(covered + 1.2 * LEG_FRACTION * 1.75 * DT, abs=1e-9)
    np.testing.assert_allclose(np.diff(arc), 1.2 * LEG_FRACTION * 1.75 * DT, atol=1e-12)
    # the body is on the circle where that arc length puts it (a few cm of sway aside)
    gap = np.linalg.norm(np.array(hips) - circle_point(r, arc), axis=-1)
    assert gap.max() < 0.08
    # ... with planted feet: no site under the floor
    assert float(p.sites[:, 2].min()) > -0.002


def test_a_private_path_carries_the_body_and_the_floor_is_tcp_below_it() -> None:
    r = 3.0
    public = Walker(vr=1.1, path=Path.circle(r), public_path=True)
    private = Walker(vr=1.1, path=Path.circle(r), public_path=False)
    hips_pub, hips_priv, low_priv, contact_low = [], [], [], []
    for _ in range(2 * 70):  # about two cycles at VR 1.1 (Dc = 1.1 s)
        a, b = public.step(DT), private.step(DT)
        hips_pub.append(a.positions[0])
        hips_priv.append(b.positions[0])
        low_priv.append(float(b.sites[:, 2].min()))
        if b.contact.any():
            contact_low.append(float(b.sites[:, 2].min()))
        # the private walker is the public one lowered by TcP: the same motion on a floor
        # TcP below the path
        shift = b.positions - a.positions
        np.testing.assert_allclose(shift[..., :2], 0.0, atol=SAME)
        np.testing.assert_allclose(shift[..., 2], shift[0, 2], atol=SAME)
    pub, priv = np.array(hips_pub), np.array(hips_priv)
    tcp = float(pub[:, 2].mean() - priv[:, 2].mean())
    # TcP is the height of the body's average position above the floor: about Tj
    assert 0.8 * LEG_FRACTION * 1.75 < tcp < 1.2 * LEG_FRACTION * 1.75
    # the body's average position follows the path: the pelvis on the circle, and at the
    # path's height but for the vertical translation (Appendix A: 0 at its top, about 3 cm
    # below it in double support)
    dist = np.linalg.norm(priv[:, :2] - [0.0, r], axis=-1)
    assert abs(float(dist.mean()) - r) < 0.01
    assert float(priv[:, 2].min()) > -0.045 and float(priv[:, 2].max()) < 0.01
    assert float(priv[:, 2].max() - priv[:, 2].min()) > 0.01  # the body does move up and down
    # the floor is TcP below the path: the planted feet stand on z = -TcP
    assert float(np.median(contact_low)) == pytest.approx(-tcp, abs=0.01)
    assert min(low_priv) > -tcp - 0.003


# -- a crowd is its walkers -------------------------------------------------------------------

def test_a_crowd_with_the_correction_on_is_its_walkers_walked_alone() -> None:
    heights, vrs = [1.5, 1.75, 1.9], [0.8, 1.4, 2.2]
    path = Path.circle(2.5)
    crowd = Crowd(3, height=heights, style="tired", path=path, constraint=3)
    alone = [Walker(height=h, style="tired", path=path, constraint=3, seed=i)
             for i, h in enumerate(heights)]
    for k in range(90):
        if k == 10:
            crowd.set_vr(vrs)
            for w, v in zip(alone, vrs, strict=True):
                w.set_vr(v)
        pc = crowd.step(DT)
        for i, w in enumerate(alone):
            pa = w.step(DT)
            np.testing.assert_allclose(pc.positions[i], pa.positions, atol=SAME, rtol=0.0)
            np.testing.assert_allclose(pc.sites[i], pa.sites, atol=SAME, rtol=0.0)
    assert pc.contact.any()  # the correction was at work
    # the walkers differ from each other (the noise of each is its own)
    assert float(np.abs(pc.positions[0, 0] - pc.positions[1, 0]).max()) > 0.1


def test_a_crowd_on_a_height_field_is_its_walkers_walked_alone() -> None:
    grid, _ = ramp_grid()
    heights, vrs = [1.6, 1.8], [1.0, 1.7]
    crowd = Crowd(2, height=heights, vr=vrs, constraint=5, floor=grid, start=[1.0, 1.0])
    alone = [Crowd(1, height=h, vr=v, constraint=5, floor=grid, start=1.0, seed=i)
             for i, (h, v) in enumerate(zip(heights, vrs, strict=True))]
    for _ in range(90):
        pc = crowd.step(DT)
        for i, w in enumerate(alone):
            pa = w.step(DT)
            np.testing.assert_allclose(pc.positions[i], pa.positions[0], atol=SAME, rtol=0.0)
            np.testing.assert_allclose(pc.sites[i], pa.sites[0], atol=SAME, rtol=0.0)
    assert float(pc.positions[:, 0, 2].min()) > 0.9  # on the ramp, above the flat part


# -- the adaptive sub-step (5.2) --------------------------------------------------------------

def test_a_step_with_a_large_correction_error_is_taken_again_in_halves_for_that_walker() -> None:
    # on a 0.6 m circle the fast walker's correction cannot hold its feet for a while; the
    # two others walk on easily. The step is 1/240 s so that a half step (1/480 s) by hand is
    # never divided again.
    path = Path.circle(0.6)
    params: list[dict[str, Any]] = [dict(height=1.75, vr=2.0), dict(height=1.2, vr=0.6),
                                    dict(height=1.5, vr=1.0)]
    crowd = Crowd(3, height=[p["height"] for p in params], vr=[p["vr"] for p in params],
                  path=path)
    alone = [Walker(path=path, seed=i, **p) for i, p in enumerate(params)]
    for _ in range(56):
        crowd.step(DT)
        for w in alone:
            w.step(DT)
    halved: list[list[bool]] = [[], [], []]
    residual: list[float] = []
    for _ in range(30):
        twins = [copy.deepcopy(w) for w in alone]
        pc = crowd.step(DT / 4)
        for i, (w, twin) in enumerate(zip(alone, twins, strict=True)):
            full = w.step(DT / 4)
            twin.step(DT / 8)
            halves = twin.step(DT / 8)
            # in the crowd each walker moves as it does alone, whatever the others needed
            np.testing.assert_allclose(pc.positions[i], full.positions, atol=SAME, rtol=0.0)
            gap = float(np.abs(full.positions - halves.positions).max())
            assert gap < SAME or gap > 1e-6, gap  # either the same computation, or another
            halved[i].append(gap < SAME)
        residual.append(float(pc.residual[0]))
    again = np.array(halved[0])
    # the fast walker took some of these steps in two halves, not all of them ...
    assert 5 <= again.sum() < again.size
    # ... exactly those where its correction error stayed large
    res = np.array(residual)
    assert res[again].min() > 2.0 * res[~again].max()
    assert res[again].min() > 0.003
    # the others were never divided
    assert not any(halved[1]) and not any(halved[2])


# -- constraint 5 on a height field -------------------------------------------------------------

def test_constraint_5_stands_the_feet_on_the_height_field() -> None:
    grid, height = ramp_grid()
    w = Walker(vr=1.2, constraint=5, floor=grid)
    coach = Walker(vr=1.2, constraint=0, floor=grid)
    sites, coach_sites, support, phase, hips = [], [], [], [], []
    for _ in range(330):  # 5.5 s: the flat start, then about 4 m of the ramp
        p = w.step(DT)
        sites.append(p.sites.reshape(2, 4, 3))
        coach_sites.append(coach.step(DT).sites.reshape(2, 4, 3))
        support.append(p.support)
        phase.append(p.phase)
        hips.append(p.positions[0])
    s, sc, sup, ph, hp = map(np.array, (sites, coach_sites, support, phase, hips))
    above = s[..., 2] - height(s[..., 0], s[..., 1])  # (frames, 2, 4), the exact field
    assert s[..., 0].max() > 5.0  # well up the ramp, over its bumps
    # no point of a foot under the field (its coach's feet go 3-5 cm into it)
    assert above.min() > -0.001
    assert (sc[..., 2] - height(sc[..., 0], sc[..., 1])).min() < -0.03
    # the foot that bears the weight alone (single support, up to mid-way through it) stands
    # on the field: its lowest point at the field's height. Measured: median 0.3 mm, at most
    # 7 mm (on a flat floor at most 1.4 mm); since session 15 (the body rides on each point's
    # depth, plan._ride_depth) median 0.87 mm, at most 8.3 mm (7.5 before): a foot rolling
    # onto its toes at t% 0.23-0.35 whose leg runs out of reach
    low = above.min(axis=-1)
    bearing = sup & ~sup[:, ::-1] & (ph < 0.35)
    assert bearing.sum() > 100
    assert np.median(low[bearing]) < 0.001 and low[bearing].max() < 0.009
    # the body rides over the ground: the pelvis keeps its height above the field
    x = hp[:, 0]
    up, flat = x > 3.5, x < 1.2
    assert up.sum() > 30 and flat.sum() > 30
    rise = float(np.mean(hp[up, 2] - height(x[up], np.zeros(up.sum()))) - np.mean(hp[flat, 2]))
    assert abs(rise) < 0.02


# -- constraint 4 (4.3) -------------------------------------------------------------------------

def test_constraint_4_fixes_the_orientation_of_the_support_basis_in_the_world() -> None:
    # 4.3: "4. the position and the orientation of the support basis are constrained in the
    # world coordinate system" (3 constrains its position only)
    feet = [15, 19]  # LeftFoot, RightFoot in the exports' joint order (DESIGN.md)
    w = Walker(vr=1.2, constraint=4)
    rot, flat = [], []
    for _ in range(180):
        p = w.step(DT)
        rot.append(p.rotations[feet])
        flat.append(p.contact & (p.active_support == 2))
    r, on = np.array(rot), np.array(flat)
    held = on[:-1] & on[1:]
    rel = np.einsum("fkji,fkjl->fkil", r[:-1], r[1:])
    turn = np.degrees(np.arccos(np.clip((np.trace(rel, axis1=-2, axis2=-1) - 1.0) / 2.0,
                                        -1.0, 1.0)))
    assert held.sum() > 50
    # (measured: median 0.033 deg a frame, 0.005 before session 8 rounded the dead zone's
    # heel-rising edge (plan.FLAT_LEAVE_ROUNDING); under constraint 3 0.34, the foot pitching and
    # rolling with its coach on its base; the landing's first frame on the base turns by
    # 2-3 deg, as the coach's foot is still coming down onto it)
    assert float(np.median(turn[held])) < 0.05
