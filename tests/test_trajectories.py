"""Level-2 trajectories against the paper's Appendix A formulas and the restored Appendix B
control points (shared/reference/boulic1990_tables.md, transcribed here independently)."""

from pathlib import Path

import numpy as np
import pytest

from freewalk.checks import FloatArray
from freewalk.model.motor import free_gait
from freewalk.model.trajectories import ALL_TRAJECTORIES, ControlTable, evaluate, load_table
from freewalk.model.trajectories.hermite import h1, h2, periodic_hermite

TAU = 2 * np.pi


@pytest.fixture(scope="module")
def paper() -> ControlTable:
    return load_table("boulic1990")


def reference_points(joint: str, vr: float) -> list[tuple[float, float]]:
    """The reference page's control points, written out per range."""
    s = (vr - 1.3) / 1.7
    rds = float(free_gait(vr).stance_fraction)
    if joint == "hip":
        if vr < 0.5:
            return [(-0.1, 50 * vr), (0.5, -30 * vr), (0.9, 50 * vr)]
        if vr < 1.3:
            return [(-0.1, 25), (0.5, -15), (0.9, 25)]
        return [(0.2 * s - 0.1, 5 * s + 25), (0.5, -15), (0.9, 6 * s + 25)]
    if joint == "knee":
        if vr < 0.5:
            return [(0.17, 3), (0.4, 3), (0.75, 140 * vr), (1.0, 3)]
        if vr < 1.3:
            return [(0.17, 3), (0.4, 3), (0.75, 70), (1.0, 3)]
        return [(0.17 - 0.05 * s, 3 + 22 * s), (0.4, 3), (0.75 - 0.05 * s, 70 - 5 * s),
                (1.0 - 0.03 * s, 3 + 3 * s)]
    if joint == "ankle":
        if vr < 0.5:
            return [(0, -3), (0.08, -30 * vr - 3), (0.5, 22 * vr - 3), (rds, -34 * vr - 3),
                    (0.85, -3)]
        if vr < 1.3:
            return [(0, -3), (0.08, -18), (0.5, 8), (rds, -20), (0.85, -3)]
        return [(0, 5 * s - 3), (0.08, 4 * s - 18), (0.5 - 0.1 * s, 8 - 3 * s),
                (rds, -20 - 8 * s), (0.85, 5 * s - 3)]
    if joint == "elbow":
        if vr < 0.5:
            return [(0.05, 6 * vr + 3), (0.5, 34 * vr + 3), (0.9, 10 * vr + 3)]
        if vr < 1.3:
            b = (vr - 0.5) / 0.8
            return [(0.05, 8 * b + 6), (0.5 + 0.01 * b, 24 * b + 20), (0.9, 9 * b + 8)]
        return [(0.05, 14 - 6 * s), (0.51 + 0.04 * s, 44 + 26 * s), (0.9 - 0.1 * s, 17 - 6 * s)]
    assert joint == "thorax"
    return [(0.1, 4 / 3 * vr), (0.4, -4.5 / 3 * vr), (0.6, -4 / 3 * vr), (0.9, 4.5 / 3 * vr)]


NAMES = {"hip": "hip_flexion", "knee": "knee_flexion", "ankle": "ankle_flexion",
         "elbow": "elbow_flexion", "thorax": "thorax_torsion"}


def _reference_curve(points: list[tuple[float, float]], t: FloatArray) -> FloatArray:
    """Independent evaluation: y[i-1] h1(s) + y[i] h2(s) between neighbouring points."""
    ts = np.array([p[0] for p in points])
    ys = np.array([p[1] for p in points])
    out = np.empty_like(t)
    for k, x in enumerate(t):
        x = ts[0] + (x - ts[0]) % 1.0
        tt = np.append(ts, ts[0] + 1)
        yy = np.append(ys, ys[0])
        i = max(j for j in range(len(ts)) if tt[j] <= x)
        s = (x - tt[i]) / (tt[i + 1] - tt[i]) if tt[i + 1] > tt[i] else 1.0
        out[k] = yy[i] * (2 * s**3 - 3 * s**2 + 1) + yy[i + 1] * (-2 * s**3 + 3 * s**2)
    return out


@pytest.mark.parametrize("joint", list(NAMES))
@pytest.mark.parametrize("vr", [0.2, 0.45, 0.5, 0.8, 1.29, 1.3, 1.9, 2.6, 3.0])
def test_paper_curves_match_reference_points(paper: ControlTable, joint: str, vr: float) -> None:
    t = np.linspace(0, 1, 97, endpoint=False)
    got = evaluate(paper, t, vr)[NAMES[joint]]
    got = got[:, 0] if got.ndim == 2 else got
    want = _reference_curve(reference_points(joint, vr), t)
    np.testing.assert_allclose(got, want, atol=1e-6)


def test_hermite_basis_and_zero_slopes() -> None:
    s = np.linspace(0, 1, 11)
    np.testing.assert_allclose(h1(s) + h2(s), 1.0)
    assert h1(np.array(0.0)) == 1 and h2(np.array(1.0)) == 1
    kt = np.array([0.1, 0.4, 0.8])
    ky = np.array([5.0, -2.0, 9.0])
    for t0, y0 in zip(kt, ky, strict=True):
        eps = 1e-6
        vals = periodic_hermite(np.array([t0 - eps, t0, t0 + eps]), kt, ky)
        assert vals[1] == pytest.approx(y0)
        assert abs(vals[2] - vals[0]) / (2 * eps) < 1e-3  # zero slope at the point
    # the midpoint of a segment is the mean of its two ends; the wrap joins last to first
    assert periodic_hermite(np.array(0.25), kt, ky) == pytest.approx(1.5)
    assert periodic_hermite(np.array(0.95), kt, ky) == pytest.approx(7.0)


def test_appendix_a_formulas(paper: ControlTable) -> None:
    # (atol: the lanes sines and cosines, freewalk.model.lanes, within 4 ulp of NumPy's; a
    # value near 0 by cancellation, -Av + Av sin, differs by ~1e-18 and no relative tolerance)
    t = np.linspace(0, 1, 50, endpoint=False)
    for vr in (0.3, 1.0, 2.2):
        tr = evaluate(paper, t, vr)
        ds = float(free_gait(vr).stance_fraction)
        av = 0.015 * vr
        np.testing.assert_allclose(tr["vertical"],
                                   -av + av * np.sin(TAU * (2 * t - 0.35)), atol=1e-15)
        a1 = 2.0 if vr >= 0.5 else -8 * vr**2 + 8 * vr
        np.testing.assert_allclose(tr["pelvis_tilt"],
                                   -a1 + a1 * np.sin(TAU * (2 * t - 0.1)), atol=1e-15)
        np.testing.assert_allclose(tr["pelvis_torsion"], -4 * vr * np.cos(TAU * t), atol=1e-15)
        a2 = 1.66 * vr
        want = np.where(t < 0.15, -a2 + a2 * np.cos(TAU * 10 / 3 * t),
               np.where(t < 0.5, -a2 - a2 * np.cos(TAU * 10 / 7 * (t - 0.15)),
               np.where(t < 0.65, a2 - a2 * np.cos(TAU * 10 / 3 * (t - 0.5)),
                        a2 + a2 * np.cos(TAU * 10 / 7 * (t - 0.65)))))
        np.testing.assert_allclose(tr["pelvis_list"], want, atol=1e-12)
        # lateral and forward: the paper's amplitudes, continuous sign below VR 0.5
        al = 0.032 if vr >= 0.5 else 0.128 * (vr - vr**2)
        np.testing.assert_allclose(tr["lateral"], al * np.sin(TAU * (t - 0.1)), atol=1e-15)
        aa = -0.021 if vr >= 0.5 else -0.084 * (vr - vr**2)
        np.testing.assert_allclose(tr["forward"],
                                   aa * np.sin(TAU * (2 * t + 2 * (0.625 - ds))), atol=1e-15)
        as_ = 9.88 * vr
        np.testing.assert_allclose(tr["shoulder_flexion"][:, 0],
                                   3 - as_ / 2 - as_ * np.cos(TAU * t), atol=1e-15)


def test_body_moves_over_the_supporting_leg(paper: ControlTable) -> None:
    # mid left stance (t% = 0.35): Oc is to the left, the pelvis is raised on the left
    tr = evaluate(paper, np.array([0.35, 0.85]), 1.2)
    assert tr["lateral"][0] > 0 > tr["lateral"][1]
    assert tr["pelvis_list"][0] < 0 < tr["pelvis_list"][1]


@pytest.mark.parametrize("model", ["boulic1990", "calibrated"])
def test_continuity_across_cycle_and_vr(model: str) -> None:
    table = load_table(model)
    eps = 1e-7
    vrs = np.concatenate([table.vr_knots[1:-1], [0.5, 1.3]])
    for vr in vrs:
        lo = evaluate(table, np.linspace(0, 1, 41), vr - eps)
        hi = evaluate(table, np.linspace(0, 1, 41), vr + eps)
        for name in ALL_TRAJECTORIES:
            np.testing.assert_allclose(lo[name], hi[name], atol=1e-4, err_msg=f"{name} at {vr}")
    for vr in (0.3, 1.0, 2.0, 3.0):
        a = evaluate(table, np.array([1.0 - eps]), vr)
        b = evaluate(table, np.array([0.0]), vr)
        for name in ALL_TRAJECTORIES:
            np.testing.assert_allclose(a[name], b[name], atol=1e-4, err_msg=f"{name} wrap {vr}")


@pytest.mark.parametrize("model", ["boulic1990", "calibrated"])
def test_right_side_is_half_a_cycle_behind(model: str) -> None:
    table = load_table(model)
    t = np.linspace(0, 1, 60, endpoint=False)
    a = evaluate(table, t, 1.5)
    b = evaluate(table, t + 0.5, 1.5)
    for name in ("hip_flexion", "knee_flexion", "ankle_flexion", "toe_flexion",
                 "shoulder_flexion", "elbow_flexion"):
        np.testing.assert_allclose(a[name][:, 1], b[name][:, 0], atol=1e-9)


@pytest.mark.parametrize("model", ["boulic1990", "calibrated"])
def test_rest_attitude_at_vr_zero(model: str) -> None:
    table = load_table(model)
    tr = evaluate(table, np.linspace(0, 1, 30), 0.0)
    for name in ("vertical", "lateral", "forward", "pelvis_tilt", "pelvis_list",
                 "pelvis_torsion", "thorax_torsion", "hip_flexion"):
        np.testing.assert_allclose(tr[name], 0.0, atol=1e-12, err_msg=name)
    assert np.all((tr["knee_flexion"] >= 0) & (tr["knee_flexion"] <= 5))  # slightly flexed


def test_batch_shapes(paper: ControlTable) -> None:
    t = np.random.default_rng(0).random((4, 7))
    tr = evaluate(paper, t, np.full((4, 7), 1.1))
    assert tr["pelvis_list"].shape == (4, 7)
    assert tr["knee_flexion"].shape == (4, 7, 2)
    big = np.random.default_rng(1).random(70_000)
    whole = evaluate(paper, big, 2.0)["knee_flexion"]
    parts = evaluate(paper, big[:100], 2.0)["knee_flexion"]
    np.testing.assert_allclose(whole[:100], parts)


def test_packed_trajectories_follow_their_entries(paper: ControlTable) -> None:
    """evaluate's table is one packed array; an entry replaced afterwards is the one the
    packed form carries (the pelvis rotation then turns by the new torsion)."""
    from freewalk.model.pose import pelvis_rotation
    from freewalk.model.rotations import rot_x, rot_y, rot_z
    from freewalk.model.trajectories import packed_array

    tr = evaluate(paper, np.array([0.1, 0.6]), np.array([1.0, 2.0]))
    full = packed_array(tr)
    assert full.shape == (2, 19)
    np.testing.assert_array_equal(full[:, 5], tr["pelvis_torsion"])
    np.testing.assert_array_equal(full[:, 7:9], tr["hip_flexion"])
    tr["pelvis_torsion"] = np.array([30.0, -45.0])
    assert packed_array(tr)[1, 5] == -45.0
    want = rot_z(-45.0) @ rot_x(-tr["pelvis_list"][1]) @ rot_y(-tr["pelvis_tilt"][1])
    np.testing.assert_allclose(pelvis_rotation(tr)[1], want, atol=1e-12)


@pytest.mark.parametrize("name", ["calibrated", "boulic1990"])
def test_a_built_in_table_is_read_once_and_cannot_be_changed_by_a_caller(
        name: str, tmp_path: Path) -> None:
    """A built-in table is shared by every caller (read once per process): writing into one
    of its arrays raises, and it holds what the same JSON read as a file holds."""
    import importlib.resources

    table = load_table(name)
    assert load_table(name) is table
    curve = table.curves["knee_flexion"]
    for a in (table.vr_knots, curve.t, curve.y, curve.stance):
        with pytest.raises(ValueError, match="read-only"):
            a[0] = 0.0
    text = importlib.resources.files("freewalk.model.trajectories").joinpath(
        f"tables/{name}.json").read_bytes()
    path = tmp_path / f"{name}.json"
    path.write_bytes(text)
    fresh = load_table(path)
    assert fresh is not table
    assert np.array_equal(fresh.vr_knots, table.vr_knots)
    for key, c in fresh.curves.items():
        for part in ("t", "y", "stance"):
            assert np.array_equal(getattr(c, part), getattr(table.curves[key], part),
                                  equal_nan=True)
