"""The gait's part of the trajectories kept by a crowd from step to step (issue 12): the
Appendix A amplitude scales and the Appendix B control points interpolated between the VR
knots once per walker while its gait holds, instead of at every step.

Checked against the control table's own NumPy interpolation (``ControlTable.knot_weights``,
``points``, ``scale``), and a crowd keeping them against the same crowd computing them at
every step, bit for bit, through gait changes (a changed VR, LcR, a style) that make the kept
rows stale.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from freewalk.checks import FloatArray
from freewalk.model.trajectories import GaitCurves
from freewalk.model.trajectories.table import BODY_TRAJECTORIES
from freewalk.walking import batch
from freewalk.walking.crowd import Crowd

PACKED_CURVES = ("thorax_torsion", "hip_flexion", "knee_flexion", "ankle_flexion",
                 "toe_flexion", "elbow_flexion")
TOL = 1e-12


def _arrays(obj: object, prefix: str = "") -> dict[str, FloatArray]:
    """Every float array of a record, by its field path."""
    out: dict[str, FloatArray] = {}
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            out.update(_arrays(getattr(obj, f.name), f"{prefix}.{f.name}"))
    elif isinstance(obj, np.ndarray) and obj.dtype.kind == "f":
        out[prefix] = obj
    return out


def test_kept_curves_are_the_tables_control_points_at_each_walkers_gait() -> None:
    n = 37
    crowd = Crowd(n, vr=np.linspace(0.0, 3.0, n), constraint=0, style="tired")
    crowd.response = 0.2
    crowd.set_vr(np.linspace(2.8, 0.1, n))
    for _ in range(4):
        crowd.step(1 / 60)
    curves = crowd.state.curves
    assert curves is not None and curves.table is crowd.model.table
    gait = crowd.state.gait
    assert np.array_equal(curves.key[:, 0], gait.vr_shape)
    assert np.array_equal(curves.key[:, 1], gait.stance_fraction)
    table = crowd.model.table
    i, w = table.knot_weights(gait.vr_shape)
    for c, name in enumerate(PACKED_CURVES):
        t, y = table.points(name, i, w, gait.stance_fraction)  # (points, n)
        m = t.shape[0]
        assert np.abs(curves.t[:, c, :m] - t.T).max() <= TOL, name
        assert np.abs(curves.y[:, c, :m] - y.T).max() <= TOL, name
    for b, name in enumerate(BODY_TRAJECTORIES):
        assert np.abs(curves.blend[:, b] - table.scale(name, i, w)).max() <= TOL, name


def test_a_crowd_keeping_its_curves_steps_as_one_computing_them_every_step() -> None:
    n = 25
    made = [Crowd(n, vr=np.linspace(0.2, 2.6, n), lane=np.arange(n) * 0.8, constraint=c,
                  height=np.linspace(0.7, 2.1, n)) for c in (0, 0, 3, 3)]
    for crowd in made[1::2]:
        crowd.state.curves = None  # the pass computes them again at every step
    for k in range(36):
        for crowd in made:
            if k == 4:
                crowd.response = 0.25
                crowd.set_vr(np.linspace(2.9, 0.0, n))  # every row stale for a while
            if k == 14:
                crowd.set_lcr(np.full(n, 1.1))
            if k == 24:
                crowd.set_style("brisk")
        poses = [_arrays(crowd.step(1 / 60)) for crowd in made]
        for kept, fresh in ((poses[0], poses[1]), (poses[2], poses[3])):
            assert kept.keys() == fresh.keys()
            for name in kept:
                assert np.array_equal(kept[name], fresh[name]), (k, name)


def test_a_part_of_a_crowd_takes_its_walkers_curves() -> None:
    n = 9
    crowd = Crowd(n, vr=np.linspace(0.3, 2.7, n), constraint=0)
    crowd.step(1 / 60)
    which = np.array([1, 4, 8])
    whole = crowd.state.curves
    assert whole is not None
    part = batch.take(crowd.state, which, n)
    assert isinstance(part.curves, GaitCurves)
    assert part.curves.fits(crowd.model.table, which.size)
    assert np.array_equal(part.curves.key, whole.key[which])
    assert np.array_equal(part.curves.t, whole.t[which])
    assert not part.curves.fits(crowd.model.table, n)


def test_curves_fit_only_their_table_count_and_writable_float_layout() -> None:
    """``fits`` against each of its conditions, one broken at a time: the table itself (not
    an equal copy), ``n`` rows, and every array C-contiguous, writeable float64."""
    crowd = Crowd(3, vr=1.2, constraint=0)
    table = crowd.model.table
    curves = GaitCurves.empty(table, 3)
    assert curves.fits(table, 3)
    assert not curves.fits(table, 4)
    assert not curves.fits(dataclasses.replace(table), 3)
    for name in ("key", "blend", "t", "y"):
        a = getattr(curves, name)
        strided = np.repeat(a, 2, axis=-1)[..., ::2]
        frozen = a.copy()
        frozen.flags.writeable = False
        for bad in (strided, frozen, a.astype(np.float32), a.copy()):
            field: dict[str, Any] = {name: bad}
            fit = dataclasses.replace(curves, **field).fits(table, 3)
            assert fit is (bad.flags.c_contiguous and bad.flags.writeable
                           and bad.dtype == np.float64), name
