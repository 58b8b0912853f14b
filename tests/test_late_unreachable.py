"""Points out of their leg's reach late in the support (5.1 E, supports.late_unreachable,
compiled in supports_kernel.unreachable_rows) against the NumPy expressions of the rule, to the
bit, and a hand-worked foot on each side of the reach."""

from __future__ import annotations

import numpy as np

from freewalk.checks import BoolArray, FloatArray
from freewalk.walking import supports
from freewalk.walking.correct import LEG_GEOMETRY
from freewalk.walking.ik import LegGeometry


def reference(geo: LegGeometry, root: FloatArray, rot: FloatArray, h: FloatArray,
              anchors: FloatArray, contact: BoolArray, phase: FloatArray) -> BoolArray:
    """The rule in NumPy: the hip placed by einsum, the distance by a sum over the axis."""
    early, late_end = supports.LATE_SUPPORT
    late = (contact & (phase > early) & (phase < late_end))[..., None]
    hip = root[..., None, :] + np.einsum("...ij,sj->...si", rot, geo.hip) * h[..., None, None]
    d = anchors - hip[..., None, :]
    dist = np.sqrt(np.add.reduce(d * d, axis=-1))
    return np.asarray((dist > supports.REACH_MARGIN * geo.site_reach * h[..., None, None])
                      & late)


def test_compiled_rule_is_the_numpy_expression_to_the_bit() -> None:
    geo = LEG_GEOMETRY
    rng = np.random.default_rng(7)
    f, n = 3, 400
    local = rng.normal(size=(f, n, 21, 3, 3))
    rot = local[..., 0, :, :]  # (strided, as the pipeline passes it)
    root = rng.normal(size=(f, n, 3)) * 0.1
    h = rng.uniform(1.5, 1.9, size=(f, n))
    hip = root[..., None, :] + np.einsum("...ij,sj->...si", rot, geo.hip) * h[..., None, None]
    # anchors around the reach's threshold
    scale = supports.REACH_MARGIN * geo.site_reach * h[..., None, None]
    direction = rng.normal(size=(f, n, 2, 4, 3))
    direction /= np.linalg.norm(direction, axis=-1, keepdims=True)
    anchors = hip[..., None, :] + direction * (scale * rng.uniform(0.9, 1.1, scale.shape))[
        ..., None]
    contact = rng.random((f, n, 2)) < 0.8
    phase = rng.random((f, n, 2))
    phase[0, 0] = np.nan
    got = supports.late_unreachable(geo, root, rot, h, anchors, contact, phase)
    want = reference(geo, root, rot, h, anchors, contact, phase)
    assert got.shape == want.shape == (f, n, 2, 4)
    assert 0.1 < want.mean() < 0.5  # both outcomes present
    np.testing.assert_array_equal(got, want)
    # one walker, one frame, no leading axes
    one = supports.late_unreachable(geo, root[1, 5], rot[1, 5], h[1, 5], anchors[1, 5],
                                    contact[1, 5], phase[1, 5])
    np.testing.assert_array_equal(one, want[1, 5])


def test_a_foot_past_mid_support_beyond_its_reach_is_lost() -> None:
    geo = LEG_GEOMETRY
    h = np.array(1.8)
    root, rot = np.zeros(3), np.eye(3)
    hip = geo.hip * 1.8  # (2, 3)
    full = geo.site_reach * 1.8  # (2, 4)
    down = np.array([0.0, 0.0, -1.0])
    # every point straight under its hip, left foot at 95 % of its reach, right at 93 %
    share = np.array([0.95, 0.93])[:, None, None]
    anchors = hip[:, None, :] + share * full[..., None] * down
    contact = np.array([True, True])
    lost = supports.late_unreachable(geo, root, rot, h, anchors, contact, np.array([0.6, 0.6]))
    assert lost.tolist() == [[True] * 4, [False] * 4]
    # the same feet early in the support, or not in contact: none lost
    early = supports.late_unreachable(geo, root, rot, h, anchors, contact,
                                      np.array([0.3, 0.3]))
    free = supports.late_unreachable(geo, root, rot, h, anchors, ~contact, np.array([0.6, 0.6]))
    assert not early.any() and not free.any()
