"""BVH (Biovision Hierarchy) export of a clip.

File layout
-----------
* ``HIERARCHY``: the 21 joints of :data:`freewalk.skeleton.JOINTS` (``Hips`` is the ROOT),
  nested depth first, children in joint order, with the skeleton's rest offsets; an
  ``End Site`` closes every leaf (top of head, hand tips, toe tips:
  :meth:`Skeleton.end_site`).
* Channels: the root has ``Xposition Yposition Zposition Yrotation Xrotation Zrotation``,
  every other joint ``Yrotation Xrotation Zrotation``. A joint's rotation relative to its
  parent is ``R = Ry(a) @ Rx(b) @ Rz(c)`` with a, b, c the three values in file order
  (intrinsic Y, then X, then Z, the usual BVH reading), degrees.
* ``Frame Time`` is ``repr(1 / fps)``, so it parses back to exactly 1 / fps
  (``0.016666666666666666`` at 60 fps). Motion values are printed with 6 decimals
  (micrometres, micro-degrees); offsets with 9.
* Units: metres (import with scale 1).

Axes
----
freewalk's world is right-handed, z up, walking along +x. The file is written Y up, the BVH
custom, so that an importer that converts Y up to Z up recovers freewalk's world exactly:

    file (X, Y, Z) = (x, z, -y)        i.e.  p_file = C @ p_world,  C = [[1,0,0],[0,0,1],[0,-1,0]]

Offsets and positions are mapped by ``C``, rotations by ``C @ R @ C.T`` (a change of basis;
``C`` is the rotation by -90 degrees about x, so FK commutes with it). Blender's BVH import
with its defaults (``axis_forward='-Z'``, ``axis_up='Y'``) applies the conversion that sends
file -Z to Blender +Y and file +Y to Blender +Z, hence file +X to +X: Blender
``(X, -Z, Y)`` of the file is ``(x, y, z)``, freewalk's world, figure upright, walking along
Blender +X. In freewalk's own axes the three rotation channels are: Yrotation about the
vertical (+z, yaw), Xrotation about forward (+x, roll), Zrotation about the body's right
(-y).

Euler angles
------------
Extracted for all frames and joints at once (:func:`euler_angles`), with ``atan2`` only (no
``asin`` domain trouble). Near gimbal lock (the middle angle within about 1e-6 rad of +-90
degrees) only a combination of the first and third angles is defined: the third is
interpolated across the locked frames between its values on the unlocked frames around them
and the first solved from it, so the matrix is still reproduced and the curves stay
continuous. Of the two
triples that give the same matrix, (a, b, c) and (a + 180, 180 - b, c + 180), each frame
takes the one continuous with the frame before (so the middle angle may pass +-90 smoothly).
Each channel is then unwrapped over the frames: no 360 degree jumps (a root that turns round
and round keeps counting past 180).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..checks import BoolArray, FloatArray
from ..errors import ParameterError
from ..rotations import axis_rotation
from .atomic import atomic_output, check_output

if TYPE_CHECKING:
    from ..motion import Motion

Progress = Callable[[int, int], None]
"""Called as progress(done_frames, total_frames)."""

EXTENSIONS = (".bvh",)

ROTATION_ORDER = "YXZ"
"""Rotation channels of every joint, in file order and file axes: R = Ry @ Rx @ Rz."""

FILE_FROM_WORLD: FloatArray = np.array(
    [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]
)
"""``C``: file coordinates (Y up) of a freewalk world vector (z up)."""

CHUNK_FRAMES = 1024
"""Frames formatted and written per slice; ``progress`` is called after each one."""

LOCK_COS = 1e-6
"""cos(middle angle) below which an orientation counts as gimbal locked."""

_AXES = {"X": 0, "Y": 1, "Z": 2}


def _order_axes(order: str) -> tuple[int, int, int, float]:
    if len(order) != 3 or set(order.upper()) != set("XYZ"):
        raise ParameterError("order", order, "a permutation of 'XYZ' (Tait-Bryan angles)")
    i, j, k = (_AXES[c] for c in order.upper())
    parity = 1.0 if (j - i) % 3 == 1 else -1.0
    return i, j, k, parity


def _axis_rotation(axis: int, angle: FloatArray) -> FloatArray:
    """Rotation matrices (..., 3, 3) about coordinate ``axis`` by ``angle`` radians."""
    return axis_rotation(axis, angle)


def euler_angles(
    rotations: FloatArray,
    order: str = ROTATION_ORDER,
    third: FloatArray | None = None,
) -> FloatArray:
    """Intrinsic Tait-Bryan angles, degrees, of rotation matrices (..., 3, 3).

    With ``order = "ABC"`` the result (a, b, c) satisfies ``R = R_A(a) @ R_B(b) @ R_C(c)``,
    a and c in (-180, 180], b in [-90, 90]. At gimbal lock (|cos b| < :data:`LOCK_COS`) only a
    combination of a and c is defined: c is then taken from ``third`` (degrees, shape
    (...)), or 0, and a solved from it.
    """
    r = np.asarray(rotations, dtype=np.float64)
    i, j, k, e = _order_axes(order)
    cos_b = np.hypot(r[..., i, i], r[..., i, j])
    b = np.arctan2(e * r[..., i, k], cos_b)
    a = np.arctan2(-e * r[..., j, k], r[..., k, k])
    c = np.arctan2(-e * r[..., i, j], r[..., i, i])
    lock: BoolArray = cos_b < LOCK_COS
    if np.any(lock):
        c_lock = np.zeros(c.shape) if third is None else np.radians(np.asarray(third))
        c = np.where(lock, np.broadcast_to(c_lock, c.shape), c)
        # R @ R_C(c)^T = R_A(a) @ R_B(b): its column B is R_A(a) e_B = cos a e_B + e sin a e_C.
        rest = r @ np.swapaxes(_axis_rotation(k, c), -1, -2)
        a = np.where(lock, np.arctan2(e * rest[..., k, j], rest[..., j, j]), a)
    out: FloatArray = np.degrees(np.stack([a, b, c], axis=-1))
    return out


def _wrap(deg: FloatArray) -> FloatArray:
    """Angles wrapped to [-180, 180) degrees."""
    return np.asarray((deg + 180.0) % 360.0 - 180.0)


def _distance(x: FloatArray, y: FloatArray) -> FloatArray:
    """Sum over the three angles of the wrapped differences, degrees, (...)."""
    return np.asarray(np.abs(_wrap(x - y)).sum(axis=-1))


def _lock_third(third: FloatArray, lock: BoolArray) -> FloatArray:
    """The third angle (F, J) on gimbal-locked frames, where only a combination of the first
    and third is defined: interpolated over each locked run between the unlocked frames
    around it (held at the one there is, if only one), modulo 180 degrees (the two branches
    of the solution differ by 180 in the third angle)."""
    frames = third.shape[0]
    t = np.arange(frames)[:, None]
    before = np.maximum.accumulate(np.where(lock, -1, t), axis=0)
    after = np.flip(np.minimum.accumulate(np.flip(np.where(lock, frames, t), 0), axis=0), 0)
    has_b, has_a = before >= 0, after < frames
    c_b = np.take_along_axis(third, np.clip(before, 0, frames - 1), axis=0)
    c_a = np.take_along_axis(third, np.clip(after, 0, frames - 1), axis=0)
    both = has_b & has_a
    w = (t - before) / np.where(after > before, after - before, 1)
    step = (c_a - c_b + 90.0) % 180.0 - 90.0
    held = np.where(has_b, c_b, np.where(has_a, c_a, 0.0))
    return np.asarray(np.where(both, c_b + w * step, held))


def _continuous_angles(local_file: FloatArray) -> FloatArray:
    """Angles (F, J, 3), degrees, of the local rotations (F, J, 3, 3), continuous over frames.

    Three steps, each vectorized over frames and joints: (1) principal angles, the third one
    interpolated over gimbal-locked frames (:func:`_lock_third`) and the first solved from
    it; (2) of the two equivalent triples (a, b, c) and (a + 180, 180 - b, c + 180), the one
    continuous with the frame before (a parity of branch switches, summed over the frames);
    (3) unwrapping."""
    ang = euler_angles(local_file)
    i, j, _, _ = _order_axes(ROTATION_ORDER)
    lock = np.hypot(local_file[..., i, i], local_file[..., i, j]) < LOCK_COS
    if np.any(lock):
        ang = euler_angles(local_file, third=_lock_third(ang[..., 2], lock))
    alt = ang + np.array([180.0, 0.0, 180.0])
    alt[..., 1] = 180.0 - ang[..., 1]
    # switch[t]: the principal triple changes branch between frames t - 1 and t.
    switch = np.zeros(lock.shape, dtype=np.int64)
    switch[1:] = _distance(alt[1:], ang[:-1]) < _distance(ang[1:], ang[:-1])
    use_alt = (np.cumsum(switch, axis=0) % 2).astype(bool)
    ang = np.where(use_alt[..., None], alt, ang)
    out: FloatArray = np.unwrap(ang, period=360.0, axis=0)
    return out


def _depth_first(parents: tuple[int, ...]) -> list[int]:
    children: dict[int, list[int]] = {j: [] for j in range(-1, len(parents))}
    for j, p in enumerate(parents):
        children[p].append(j)
    if len(children[-1]) != 1:
        raise ParameterError("skeleton.parents", len(children[-1]), "exactly one root")
    order: list[int] = []
    stack = [children[-1][0]]
    while stack:
        j = stack.pop()
        order.append(j)
        stack.extend(reversed(children[j]))
    if len(order) != len(parents):
        raise ParameterError("skeleton.parents", len(order), "a tree reaching every joint")
    return order


def _vec(v: FloatArray) -> str:
    return " ".join(f"{float(x) + 0.0:.9f}" for x in v)


def _hierarchy(motion: Motion, order: list[int]) -> str:
    sk = motion.skeleton
    parents = sk.parents
    names = motion.joints
    children: dict[int, list[int]] = {j: [] for j in range(len(parents))}
    for j, p in enumerate(parents):
        if p >= 0:
            children[p].append(j)
    rot = " ".join(f"{c}rotation" for c in ROTATION_ORDER)
    lines = ["HIERARCHY"]

    def emit(j: int, depth: int) -> None:
        pad = "\t" * depth
        lines.append(f"{pad}{'ROOT' if parents[j] < 0 else 'JOINT'} {names[j]}")
        lines.append(pad + "{")
        lines.append(f"{pad}\tOFFSET {_vec(FILE_FROM_WORLD @ sk.offsets[j])}")
        if parents[j] < 0:
            lines.append(f"{pad}\tCHANNELS 6 Xposition Yposition Zposition {rot}")
        else:
            lines.append(f"{pad}\tCHANNELS 3 {rot}")
        for c in children[j]:
            emit(c, depth + 1)
        if not children[j]:
            try:
                tip = sk.end_site(names[j])
            except KeyError:
                tip = np.zeros(3)
            lines.append(f"{pad}\tEnd Site")
            lines.append(pad + "\t{")
            lines.append(f"{pad}\t\tOFFSET {_vec(FILE_FROM_WORLD @ tip)}")
            lines.append(pad + "\t}")
        lines.append(pad + "}")

    emit(order[0], 0)
    return "\n".join(lines) + "\n"


def _check_motion(motion: Motion) -> None:
    fps = float(motion.fps)
    if not np.isfinite(fps) or fps <= 0.0:
        raise ParameterError("motion.fps", fps, "a finite frame rate > 0 Hz")
    if motion.frames < 1:
        raise ParameterError("motion.frames", motion.frames, "at least one frame")
    n = len(motion.joints)
    pose = motion.pose
    if pose.positions.shape[1:] != (n, 3) or pose.local.shape != (motion.frames, n, 3, 3):
        raise ParameterError("motion.pose", pose.local.shape, f"arrays for {n} joints")
    for name, arr in (("positions", pose.positions), ("local", pose.local)):
        bad = ~np.isfinite(arr)
        if bad.any():
            raise ParameterError(f"motion.pose.{name}", arr[bad].ravel()[0], "finite values")


def write_bvh(motion: Motion, path: str | Path, progress: Progress | None = None) -> Path:
    """Write ``motion`` to the BVH file ``path`` (conventions in the module docstring).

    The path is checked first (extension ``.bvh``, writable folder: :class:`OutputError`),
    the file is written beside the target and renamed over it at the end, so a failure
    leaves no partial file. ``progress(done, total)`` is called after each chunk of
    :data:`CHUNK_FRAMES` frames. Returns the path written.
    """
    out = check_output(path, EXTENSIONS)
    _check_motion(motion)
    order = _depth_first(tuple(motion.skeleton.parents))
    ix = np.asarray(order)
    frames = motion.frames
    c = FILE_FROM_WORLD
    root = order[0]
    row_fmt = " ".join(["%.6f"] * (3 + 3 * len(order))) + "\n"
    header = (
        _hierarchy(motion, order)
        + f"MOTION\nFrames: {frames}\nFrame Time: {1.0 / float(motion.fps)!r}\n"
    )
    local = motion.pose.local[:, ix]
    angles = _continuous_angles(c @ local @ c.T).reshape(frames, -1)
    root_pos = motion.pose.positions[:, root] @ c.T
    with atomic_output(out) as tmp, open(tmp, "w", encoding="ascii", newline="\n") as fh:
        fh.write(header)
        for k in range(0, frames, CHUNK_FRAMES):
            sl = slice(k, min(frames, k + CHUNK_FRAMES))
            values = np.concatenate([root_pos[sl], angles[sl]], axis=1) + 0.0
            fh.write((row_fmt * values.shape[0]) % tuple(values.ravel().tolist()))
            if progress is not None:
                progress(sl.stop, frames)
    return out
