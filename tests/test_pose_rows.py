"""The local rotations' row function (model/pose_kernel.local_row, which the fused pass calls
with the pelvis it computed once) against the rotations of 3.1 built with NumPy: the pelvis
Rz(torsion) Rx(-list) Ry(-tilt), the Spine undoing the reference pelvis, the Chest turned by
the thorax torsion and the Neck turned back."""

from __future__ import annotations

import numpy as np

from freewalk.checks import FloatArray
from freewalk.model import pose_kernel
from freewalk.model.rotations import axis_rotation


def pelvis(row: FloatArray) -> FloatArray:
    r = np.radians
    return np.asarray(axis_rotation(2, r(row[pose_kernel.TORSION]))
                      @ axis_rotation(0, r(-row[pose_kernel.LIST]))
                      @ axis_rotation(1, r(-row[pose_kernel.TILT])))


def test_trunk_rotations_against_their_definitions() -> None:
    rng = np.random.default_rng(5)
    n = 64
    traj = rng.uniform(-30.0, 30.0, (n, 19))
    reference = traj + rng.uniform(-5.0, 5.0, (n, 19))
    q = rng.uniform(-0.5, 0.5, (n, 2, 7))
    local = np.empty((n, 21, 3, 3))
    pose_kernel.local_rows(traj, reference, q, local)
    for k in range(n):
        np.testing.assert_allclose(local[k, pose_kernel.HIPS], pelvis(traj[k]), atol=1e-15)
        np.testing.assert_allclose(local[k, pose_kernel.SPINE], pelvis(reference[k]).T,
                                   atol=1e-15)
        thorax = np.radians(traj[k, pose_kernel.THORAX])
        np.testing.assert_allclose(local[k, pose_kernel.CHEST], axis_rotation(2, thorax),
                                   atol=1e-15)
        np.testing.assert_allclose(local[k, pose_kernel.NECK], axis_rotation(2, -thorax),
                                   atol=1e-15)


def test_every_entry_written_whatever_the_memory_held() -> None:
    """local_rows writes each joint's every entry (the identity only where no rotation of its
    own goes: the head, the shoulders and the hands): rows computed into memory full of NaN
    and into memory full of 7.0 are the same bits, and those joints are the identity."""
    rng = np.random.default_rng(8)
    n = 16
    traj = rng.uniform(-30.0, 30.0, (n, 19))
    q = rng.uniform(-0.5, 0.5, (n, 2, 7))
    q[::2, :, 6] = 0.0  # (no inversion: the Foot's second turn skipped)
    into_nan, into_seven = np.full((n, 21, 3, 3), np.nan), np.full((n, 21, 3, 3), 7.0)
    for out in (into_nan, into_seven):
        pose_kernel.local_rows(traj, traj.copy(), q, out)
    assert np.array_equal(into_nan.view(np.int64), into_seven.view(np.int64))
    identity = [j for j in range(21) if not pose_kernel.rotated_here(j)]
    assert identity == [4, 5, 8, 9, 12]
    assert np.array_equal(into_nan[:, identity], np.broadcast_to(np.eye(3), (n, 5, 3, 3)))
