"""Rotation matrices from angles, batched over any leading axes.

Conventions: right-handed frames, angles in degrees at the interfaces, matrices act on column
vectors (``v_world = R @ v_local``)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import FloatArray
from freewalk.model import steady_math


def axis_rotation(axis: int, angle_rad: ArrayLike) -> FloatArray:
    """Rotation matrices (..., 3, 3) about coordinate ``axis`` (0 x, 1 y, 2 z) by
    ``angle_rad`` radians: the one builder the package uses."""
    a = np.asarray(angle_rad, dtype=np.float64)
    c, s = np.cos(a), np.sin(a)
    out = np.zeros((*a.shape, 3, 3))
    u, v = (axis + 1) % 3, (axis + 2) % 3
    out[..., axis, axis] = 1.0
    out[..., u, u] = c
    out[..., v, v] = c
    out[..., u, v] = -s
    out[..., v, u] = s
    return out


def rotvec_matrices(w: ArrayLike) -> FloatArray:
    """Rotation matrices (..., 3, 3) of rotation vectors (..., 3) (axis times angle, radians),
    by scipy's ``Rotation.from_rotvec``."""
    from scipy.spatial.transform import Rotation

    v = np.asarray(w, dtype=np.float64)
    flat = Rotation.from_rotvec(v.reshape(-1, 3)).as_matrix()
    return np.asarray(flat, dtype=np.float64).reshape(*v.shape[:-1], 3, 3)


def xyz_angles(m: FloatArray) -> FloatArray:
    """Angles (..., 3) radians (a, b, c) with ``m = Rx(a) Ry(b) Rz(c)`` for rotations
    (..., 3, 3), b in [-90, 90] deg: the inverse of the legs' hip rotation order.

    m02 = sin b, m12 = -sin a cos b, m22 = cos a cos b, m01 = -cos b sin c, m00 = cos b cos c.
    """
    b = np.arcsin(np.clip(m[..., 0, 2], -1.0, 1.0))
    a = steady_math.arctan2(-m[..., 1, 2], m[..., 2, 2])
    c = steady_math.arctan2(-m[..., 0, 1], m[..., 0, 0])
    return np.stack([a, b, c], axis=-1)


def _axis_rotation(angle_deg: ArrayLike, axis: int) -> FloatArray:
    return axis_rotation(axis, np.radians(np.asarray(angle_deg, dtype=np.float64)))


def rot_x(angle_deg: ArrayLike) -> FloatArray:
    """Rotation about x by ``angle_deg``: (..., 3, 3)."""
    return _axis_rotation(angle_deg, 0)


def rot_y(angle_deg: ArrayLike) -> FloatArray:
    """Rotation about y by ``angle_deg``: (..., 3, 3)."""
    return _axis_rotation(angle_deg, 1)


def rot_z(angle_deg: ArrayLike) -> FloatArray:
    """Rotation about z by ``angle_deg``: (..., 3, 3)."""
    return _axis_rotation(angle_deg, 2)

