"""A crowd's ``precision`` (issue 12's float32 option, session 22): a float32 crowd's poses
against the float64 crowd's (the same walks, a second run of the same model in float64),
walkers far from the origin included; the float64 default as without the option; the bad
values refused with typed errors naming the parameter."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from freewalk.errors import ParameterError
from freewalk.walking.crowd import Crowd, Walker
from freewalk.walking.records import Pose

N = 40
HALF_MM = 0.5e-3
FAR = 8000.0
"""Metres from the origin of the test's walkers: float32's spacing there is 0.49 mm, half
of it (0.24 mm) the largest rounding of a joint's coordinate; the bound holds to 16 km
(0.49 mm at 15.8 km, 0.98 at 31.7: docs/performance.md "Session 22")."""


def crowds(precision: str, steps: int = 45) -> list[Pose]:
    """Poses of a crowd at constraint 0: VR 0.3-2.5, lanes and starts spread to
    :data:`FAR` metres (each axis of the plane), a VR change and a style mid-walk."""
    crowd = Crowd(N, vr=np.linspace(0.3, 2.5, N), lane=np.linspace(-FAR, FAR, N) * 0.99,
                  start=np.linspace(FAR, 0.0, N) * 0.99, constraint=0, seed=4,
                  precision=precision)
    poses = []
    for k in range(steps):
        if k == 15:
            crowd.set_vr(np.linspace(2.4, 0.4, N))
        if k == 30:
            crowd.set_style("tired")
        poses.append(crowd.step(1 / 60))
    return poses


def test_float32_within_half_a_millimetre_of_float64() -> None:
    wide, narrow = crowds("float64"), crowds("float32")
    far = np.abs(wide[-1].positions[:, 0, :2]).max()
    assert far > 0.9 * FAR  # (walkers near 8 km from the origin on both axes)
    worst = 0.0
    for a, b in zip(wide, narrow, strict=True):
        for name in ("positions", "sites"):
            x, y = getattr(a, name), getattr(b, name)
            assert y.dtype == np.float32 and x.dtype == np.float64
            worst = max(worst, float(np.abs(y - x).max()))
        for name in ("rotations", "local", "coach"):
            x, y = getattr(a, name), getattr(b, name)
            assert y.dtype == np.float32
            np.testing.assert_allclose(y, x, rtol=0.0, atol=2e-6)
        # what the float32 crowd computes from its own outputs: the contacts
        assert np.array_equal(a.contact, b.contact)
        assert np.array_equal(a.active_support, b.active_support)
        assert np.array_equal(a.progress, b.progress)
    assert worst <= HALF_MM
    # (the outputs are float32: their rounding shows on walkers this far out)
    assert worst > 1e-5


def test_float64_default_unchanged() -> None:
    """The default is float64, and "float64" given is the same crowd, bit for bit."""
    default = Crowd(N, vr=np.linspace(0.3, 2.5, N), constraint=0, seed=4)
    given = Crowd(N, vr=np.linspace(0.3, 2.5, N), constraint=0, seed=4, precision="float64")
    for _ in range(10):
        a, b = default.step(1 / 60), given.step(1 / 60)
        for name in ("positions", "rotations", "local", "sites", "coach"):
            assert getattr(a, name).dtype == np.float64
            assert np.array_equal(getattr(a, name), getattr(b, name))


@pytest.mark.parametrize("bad", ["float16", "double", "FLOAT32", 32, np.float32, None])
def test_bad_precision_refused(bad: object) -> None:
    with pytest.raises(ParameterError) as err:
        Crowd(3, precision=bad)  # type: ignore[arg-type]
    assert err.value.name == "precision"
    assert "'float64'" in str(err.value) and "'float32'" in str(err.value)


def test_float32_refuses_a_correction() -> None:
    with pytest.raises(ParameterError) as err:
        Crowd(3, precision="float32")  # (the default constraint is 3)
    assert err.value.name == "constraint" and "precision='float32'" in str(err.value)
    crowd = Crowd(3, precision="float32", constraint=0)
    crowd.step(1 / 60)
    for constraint in (1, 3, 5):
        with pytest.raises(ParameterError, match="precision='float32'"):
            crowd.set_constraint(constraint)
    assert crowd.options.constraint == 0
    assert crowd.step(1 / 60).positions.dtype == np.float32
    # a Walker is float64 (no precision option)
    with pytest.raises(ParameterError) as walker:
        Walker(1.2, precision="float32", constraint=0)  # type: ignore[call-arg]
    assert walker.value.name == "precision" and "Crowd" in str(walker.value)


def test_float32_two_threads_as_one(monkeypatch: pytest.MonkeyPatch) -> None:
    """The float32 pass split between two threads (its parallel loop, every row count:
    the threshold set to 1) gives the serial pass's bits."""
    from freewalk import threads
    from freewalk.model import fused_kernel

    before = threads.get_threads()
    poses = []
    try:
        for count in (1, 2):
            threads.set_threads(count)
            monkeypatch.setattr(fused_kernel, "PARALLEL_ROWS", 1 if count == 2 else 1 << 30)
            crowd = Crowd(N, vr=np.linspace(0.3, 2.5, N), lane=np.linspace(0.0, FAR, N),
                          constraint=0, seed=4, precision="float32")
            poses.append([crowd.step(1 / 60) for _ in range(5)])
    finally:
        threads.set_threads(before)
    for a, b in zip(*poses, strict=True):
        for name in ("positions", "rotations", "local", "sites", "coach", "contact"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_float32_orientations_are_float32_sums_of_the_stored_rotations() -> None:
    """Session 23 (the float32 crowd's forward kinematics in float32 arithmetic): each joint's
    world orientation is its parent's stored orientation times its stored local rotation,
    every product and sum rounded to float32 in the order (r0 l0c + r1 l1c) + r2 l2c (NumPy
    float32 arrays, one operation at a time); the root's orientation its local rotation.
    Session 22's pass summed the same entries in float64 and rounded once, which gives other
    bits for some entries (counted below), so this fails without the float32 lanes."""
    from freewalk.model.skeleton import PARENTS

    crowd = Crowd(N, vr=np.linspace(0.3, 2.5, N), lane=np.linspace(-FAR, FAR, N),
                  constraint=0, seed=4, precision="float32")
    differ = 0
    for _ in range(3):
        pose = crowd.step(1 / 60)
        rot, local = pose.rotations, pose.local
        assert rot.dtype == local.dtype == np.float32
        assert np.array_equal(rot[:, 0], local[:, 0])
        for j in range(1, len(PARENTS)):
            parent = rot[:, PARENTS[j]]
            want = np.empty_like(rot[:, j])
            for c in range(3):
                want[:, :, c] = ((parent[:, :, 0] * local[:, j, None, 0, c]
                                  + parent[:, :, 1] * local[:, j, None, 1, c])
                                 + parent[:, :, 2] * local[:, j, None, 2, c])
            assert np.array_equal(rot[:, j].view(np.int32), want.view(np.int32)), j
            wide = np.matmul(parent.astype(np.float64), local[:, j].astype(np.float64))
            differ += int(np.count_nonzero(wide.astype(np.float32) != want))
    # (float64 sums rounded once are other bits in a few per cent of the entries)
    assert differ > 100


def test_float32_sites_are_float32_products_of_the_stored_orientations(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Session 23: a float32 crowd's site k is (rel_j + R_j o_k) * H + root with R_j o_k
    summed in float32 ((r0 o0 + r1 o1) + r2 o2, NumPy float32 arrays, the skeleton's site
    offsets rounded to float32), R_j the stored float32 orientation of the site's joint, the
    rest in float64 and rounded once (the pass's relative positions kept to read them:
    ``keep_rel``). Session 22's pass summed R_j o_k in float64, other bits for some
    entries (counted), so this fails without the float32 offsets."""
    from freewalk.model.pose import posed
    from freewalk.model.skeleton import skeleton_rows
    from freewalk.walking import predict

    held: list[tuple[Any, Any, Any]] = []

    def keeping(skeleton: Any, *args: Any, **kwargs: Any) -> Any:
        kwargs["keep_rel"] = True
        done = posed(skeleton, *args, **kwargs)
        held.append((skeleton, args[13], done))
        return done

    monkeypatch.setattr(predict, "posed", keeping)
    crowd = Crowd(N, vr=np.linspace(0.3, 2.5, N), lane=np.linspace(-FAR, FAR, N),
                  constraint=0, seed=4, precision="float32")
    differ = 0
    for _ in range(3):
        held.clear()
        pose = crowd.step(1 / 60)  # (held while its arrays are read: the crowd's blocks)
        assert len(held) == 1 and pose.sites.dtype == np.float32
        skeleton, height, done = held[0]
        _, _, site_joint, offsets = skeleton_rows(skeleton)
        o = offsets.astype(np.float32)
        sites, rel, world, root = done.sites, done.rel, done.world, done.root
        h = np.broadcast_to(np.asarray(height, dtype=np.float64), root.shape[:-1])
        assert sites.dtype == world.dtype == np.float32 and rel.dtype == np.float64
        for k, j in enumerate(site_joint):
            r = world[..., j, :, :]
            turned = (r[..., 0] * o[k, 0] + r[..., 1] * o[k, 1]) + r[..., 2] * o[k, 2]
            want = ((rel[..., j, :] + turned.astype(np.float64)) * h[..., None] + root)
            assert np.array_equal(sites[..., k, :], want.astype(np.float32)), k
            wide = np.einsum("...ab,b->...a", r.astype(np.float64), offsets[k])
            differ += int(np.count_nonzero(
                ((rel[..., j, :] + wide) * h[..., None] + root).astype(np.float32)
                != sites[..., k, :]))
    assert differ > 0
