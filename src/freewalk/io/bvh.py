"""BVH (Biovision Hierarchy) export of a clip.

File layout
-----------
* ``HIERARCHY``: the 21 joints of :data:`freewalk.model.skeleton.JOINTS` (``Hips`` is the ROOT),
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
* Rigs (:mod:`freewalk.io.rigs`, ``write_bvh(..., rig=...)``): ``--rest tpose`` and the
  presets write their bones and rest offsets in the same layout (the root's OFFSET is 0: its
  position channels are absolute).
* Root bone (``ue5``'s ``root``, ``--root-bone``'s ``Root``): it is the ROOT, on the ground
  under the hips, aligned with the world (its rotation channels stay 0), its position
  channels the root motion. The pelvis joint below it has position channels too,
  ``Xposition Yposition Zposition Yrotation Xrotation Zrotation``: its position in the
  root's frame (file axes; they replace its OFFSET, which holds the rest pose, as a BVH
  reader takes any joint's position channels), i.e. the moving bones of
  :attr:`freewalk.io.rigs.Layout.moving` and :func:`freewalk.io.rigs.translation`, as the
  GLB's translation channels. Every other joint has rotation channels only.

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

from freewalk.checks import BoolArray, FloatArray, IntArray
from freewalk.errors import ParameterError
from freewalk.io.atomic import atomic_output, check_output
from freewalk.io.fixed_text import format_rows
from freewalk.io.rigs import (
    Layout,
    RigOptions,
    check_rig_options,
    make_layout,
    rigged,
    translation,
)
from freewalk.model.rotations import axis_rotation

if TYPE_CHECKING:
    from freewalk.walking.clip import ClipStream, Motion
    from freewalk.walking.records import Pose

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


def _mod360(t: FloatArray) -> FloatArray:
    """``numpy.mod(t, 360.0)`` in place of ``t`` (a new float array), the same bits: for t in
    [-360, 720) NumPy's remainder is t, t - 360 (exact) or t + 360 (rounded alike), chosen by
    comparisons, cheaper than the division; outside that range NumPy's own."""
    if not (bool(np.all(t >= -360.0)) and bool(np.all(t < 720.0))):
        out: FloatArray = np.mod(t, 360.0)
        return out
    low, high = t < 0.0, t >= 360.0  # both first: -1e-14 + 360 rounds to 360, kept
    np.add(t, 360.0, out=t, where=low)
    np.subtract(t, 360.0, out=t, where=high)
    return t


def _wrap(deg: FloatArray) -> FloatArray:
    """Angles wrapped to [-180, 180) degrees: (deg + 180) mod 360 - 180."""
    t = _mod360(np.asarray(deg + 180.0))
    t -= 180.0
    return t


def _distance(x: FloatArray, y: FloatArray) -> FloatArray:
    """Sum over the three angles of the wrapped differences, degrees, (...): added in order,
    as NumPy's ``sum`` over a last axis of three does."""
    w = np.abs(_wrap(x - y))
    out: FloatArray = w[..., 0] + w[..., 1] + w[..., 2]
    return out


def _lock_third(third: FloatArray, lock: BoolArray,
                before: tuple[IntArray, FloatArray] | None = None) -> FloatArray:
    """The third angle (F, J) on gimbal-locked frames, where only a combination of the first
    and third is defined: interpolated over each locked run between the unlocked frames
    around it (held at the one there is, if only one), modulo 180 degrees (the two branches
    of the solution differ by 180 in the third angle).

    ``before`` = (index, third angle) per joint, (J,) each: the last unlocked frame before
    these frames (a negative index, counted from the first of them; index 0: none), for a
    clip that comes in chunks."""
    frames = third.shape[0]
    t = np.arange(frames)[:, None]
    last = np.maximum.accumulate(np.where(lock, -1, t), axis=0)
    after = np.flip(np.minimum.accumulate(np.flip(np.where(lock, frames, t), 0), axis=0), 0)
    has_b, has_a = last >= 0, after < frames
    c_b = np.take_along_axis(third, np.clip(last, 0, frames - 1), axis=0)
    if before is not None:
        earlier = ~has_b & (before[0] < 0)
        last = np.where(earlier, before[0], last)
        c_b = np.where(earlier, before[1], c_b)
        has_b = has_b | earlier
    c_a = np.take_along_axis(third, np.clip(after, 0, frames - 1), axis=0)
    both = has_b & has_a
    w = (t - last) / np.where(after > last, after - last, 1)
    step = (c_a - c_b + 90.0) % 180.0 - 90.0
    held = np.where(has_b, c_b, np.where(has_a, c_a, 0.0))
    return np.asarray(np.where(both, c_b + w * step, held))


def _continuous_angles(local_file: FloatArray) -> FloatArray:
    """Angles (F, J, 3), degrees, of the local rotations (F, J, 3, 3), continuous over frames
    (:class:`AngleStream` given every frame at once)."""
    return AngleStream().feed(local_file, final=True)[0]


def _unwrap_steps(dd: FloatArray) -> FloatArray:
    """What :func:`numpy.unwrap` (period 360) adds at each step of the differences ``dd``:
    the multiple of 360 degrees that brings a jump back within +-180."""
    ddmod = _mod360(np.asarray(dd - -180.0)) + -180.0
    np.copyto(ddmod, 180.0, where=(ddmod == -180.0) & (dd > 0))
    fix: FloatArray = ddmod - dd
    np.copyto(fix, 0.0, where=np.abs(dd) < 180.0)
    return fix


class AngleStream:
    """Continuous Euler angles of a clip's local rotations (file axes), fed chunk by chunk.

    Three steps, each vectorized over frames and joints: (1) principal angles, the third one
    interpolated over gimbal-locked frames (:func:`_lock_third`) and the first solved from
    it; (2) of the two equivalent triples (a, b, c) and (a + 180, 180 - b, c + 180), the one
    continuous with the frame before (a parity of branch switches, summed over the frames);
    (3) unwrapping (as :func:`numpy.unwrap`). Between chunks it carries the last frame's
    angles, the branch parity, the unwrapping's running correction and each joint's last
    unlocked frame, so the angles equal those of the whole clip at once, bit for bit. A
    gimbal-locked run still open at the end of a chunk needs the unlocked frame after it:
    its frames are held back until that frame comes (or the clip ends)."""

    def __init__(self) -> None:
        self.emitted = 0
        self.held: list[tuple[FloatArray, ...]] = []
        self.principal: FloatArray | None = None
        self.parity: IntArray | None = None
        self.chosen: FloatArray | None = None
        self.correction: FloatArray | None = None
        self.unlocked: tuple[IntArray, FloatArray] | None = None

    def feed(self, local_file: FloatArray, extra: tuple[FloatArray, ...] = (),
             final: bool = False) -> tuple[FloatArray, tuple[FloatArray, ...]]:
        """Angles (n, J, 3) of the next frames that can be given, and the same frames of
        ``extra`` (arrays with the frame axis first, held back with them); ``final``: the
        clip ends with this chunk."""
        parts = [*self.held, (local_file, *extra)]
        buf = [np.concatenate(a) if len(parts) > 1 else np.asarray(a[0])
               for a in zip(*parts, strict=True)]
        rot = buf[0]
        ang = euler_angles(rot)
        i, j, _, _ = _order_axes(ROTATION_ORDER)
        lock = np.hypot(rot[..., i, i], rot[..., i, j]) < LOCK_COS
        n = rot.shape[0]
        ready = n if final else _unlocked_prefix(lock)
        self.held = [tuple(a[ready:] for a in buf)] if ready < n else []
        if np.any(lock):
            ang = euler_angles(rot, third=_lock_third(ang[..., 2], lock, self.unlocked))
        ang, lock = ang[:ready], lock[:ready]
        if ready == 0:
            return ang, tuple(a[:0] for a in buf[1:])
        self._remember_unlocked(ang[..., 2], lock)
        out = self._unwrap(self._branches(ang))
        self.emitted += ready
        return out, tuple(a[:ready] for a in buf[1:])

    def _remember_unlocked(self, third: FloatArray, lock: BoolArray) -> None:
        """Each joint's last unlocked frame, as an index from the next chunk's first frame."""
        n = lock.shape[0]
        free = ~lock
        found = free.any(axis=0)
        last = n - 1 - np.argmax(free[::-1], axis=0)
        c = third[last, np.arange(lock.shape[1])]
        if self.unlocked is None:
            self.unlocked = (np.where(found, last - n, 0), np.where(found, c, 0.0))
        else:
            old_index, old_c = self.unlocked
            self.unlocked = (np.where(found, last - n, np.where(old_index < 0, old_index - n, 0)),
                             np.where(found, c, old_c))

    def _branches(self, ang: FloatArray) -> FloatArray:
        alt = ang + np.array([180.0, 0.0, 180.0])
        alt[..., 1] = 180.0 - ang[..., 1]
        # switch[t]: the principal triple changes branch between frames t - 1 and t.
        switch = np.zeros(ang.shape[:-1], dtype=np.int64)
        switch[1:] = _distance(alt[1:], ang[:-1]) < _distance(ang[1:], ang[:-1])
        if self.principal is not None:
            switch[0] = _distance(alt[0], self.principal) < _distance(ang[0], self.principal)
        count = np.cumsum(switch, axis=0)
        if self.parity is not None:
            count += self.parity
        self.principal, self.parity = ang[-1], count[-1] % 2
        use_alt = (count % 2).astype(bool)
        return np.asarray(np.where(use_alt[..., None], alt, ang))

    def _unwrap(self, p: FloatArray) -> FloatArray:
        out = p.copy()
        if self.chosen is None or self.correction is None:
            fix = np.cumsum(_unwrap_steps(np.diff(p, axis=0)), axis=0)
            out[1:] = p[1:] + fix
            last = fix[-1] if fix.shape[0] else np.zeros(p.shape[1:])
        else:
            steps = _unwrap_steps(np.diff(np.concatenate([self.chosen[None], p]), axis=0))
            fix = np.cumsum(np.concatenate([self.correction[None], steps]), axis=0)[1:]
            out = p + fix
            last = fix[-1]
        self.chosen, self.correction = p[-1], last
        return out


def _unlocked_prefix(lock: BoolArray) -> int:
    """Frames before the first of the gimbal-locked runs still open at the last frame (the
    whole chunk if no joint is locked at its end)."""
    n = lock.shape[0]
    free = ~lock
    last_free = np.where(free.any(axis=0), n - 1 - np.argmax(free[::-1], axis=0), -1)
    return int(np.min(last_free + 1, initial=n))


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


def _hierarchy(layout: Layout, order: list[int]) -> str:
    """The HIERARCHY section of the layout's bones, depth first (``order``)."""
    parents = layout.parents
    names = layout.names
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
        offset = layout.offsets[j] if parents[j] >= 0 else np.zeros(3)
        lines.append(f"{pad}\tOFFSET {_vec(FILE_FROM_WORLD @ offset)}")
        if j in layout.moving:
            lines.append(f"{pad}\tCHANNELS 6 Xposition Yposition Zposition {rot}")
        else:
            lines.append(f"{pad}\tCHANNELS 3 {rot}")
        for c in children[j]:
            emit(c, depth + 1)
        if not children[j]:
            tip = layout.ends.get(j, np.zeros(3))
            lines.append(f"{pad}\tEnd Site")
            lines.append(pad + "\t{")
            lines.append(f"{pad}\t\tOFFSET {_vec(FILE_FROM_WORLD @ tip)}")
            lines.append(pad + "\t}")
        lines.append(pad + "}")

    emit(order[0], 0)
    return "\n".join(lines) + "\n"


def _moving(layout: Layout, order: list[int]) -> tuple[int, ...]:
    """The bones with position channels (:attr:`Layout.moving`), the ROOT first."""
    moving = layout.moving
    if moving[0] != order[0]:
        raise ParameterError("layout.moving", moving, f"the root bone {order[0]} first")
    return moving


def _with_positions(rows: FloatArray, under: list[FloatArray], moving: tuple[int, ...],
                    order: list[int]) -> FloatArray:
    """A chunk's values after the root's position channels, in file order: the rotation
    channels (n, 3 * bones) with the position channels ``under`` (n, 3) each of the moving
    bones below the root inserted before their bone's rotations."""
    for b, pos in sorted(zip(moving[1:], under, strict=True),
                         key=lambda item: -order.index(item[0])):
        k = 3 * order.index(b)
        rows = np.concatenate([rows[:, :k], pos, rows[:, k:]], axis=1)
    return rows


def _check_motion(motion: Motion | ClipStream) -> None:
    fps = float(motion.fps)
    if not np.isfinite(fps) or fps <= 0.0:
        raise ParameterError("motion.fps", fps, "a finite frame rate > 0 Hz")
    if motion.frames < 1:
        raise ParameterError("motion.frames", motion.frames, "at least one frame")


def _check_frames(pose: Pose, joints: int, where: str = "motion.pose") -> None:
    """The arrays of ``joints`` joints this writer reads, finite."""
    frames = pose.positions.shape[0]
    if pose.positions.shape[1:] != (joints, 3) or pose.local.shape != (frames, joints, 3, 3):
        raise ParameterError(where, pose.local.shape, f"arrays for {joints} joints")
    for name, arr in (("positions", pose.positions), ("local", pose.local)):
        bad = ~np.isfinite(arr)
        if bad.any():
            raise ParameterError(f"{where}.{name}", arr[bad].ravel()[0], "finite values")


def _file_rotations(local: FloatArray, joints: IntArray) -> FloatArray:
    """``C @ local[:, joints] @ C.T`` of local rotations (F, J, 3, 3), ``C`` =
    :data:`FILE_FROM_WORLD`: a signed permutation, so each entry is one entry of ``local``
    times +-1, all gathered in one indexing (the batched product of 3x3 matrices was a third
    of the writer's time). The same bits as the product: ``+ 0.0`` makes every zero +0, as a
    sum of products starting from +0 gives."""
    perm = np.argmax(np.abs(FILE_FROM_WORLD), axis=1)
    sign = FILE_FROM_WORLD[np.arange(3), perm]
    r = np.asarray(local)
    entries = (9 * np.asarray(joints)[:, None] + (3 * perm[:, None] + perm).ravel()).ravel()
    flat = r.reshape(r.shape[0], -1)[:, entries] * np.tile((sign[:, None] * sign).ravel(),
                                                           len(joints))
    out: FloatArray = (flat + 0.0).reshape(r.shape[0], len(joints), 3, 3)
    return out


def write_bvh(clip: Motion | ClipStream, path: str | Path,
              progress: Progress | None = None, rig: RigOptions | None = None) -> Path:
    """Write ``clip`` to the BVH file ``path`` (conventions in the module docstring).

    ``clip`` is a clip in memory or a stream of chunks (:func:`freewalk.walking.clip.walk_chunks`):
    the header needs only the frame count, and the frames are converted and appended chunk
    by chunk (:class:`AngleStream`), so memory does not grow with the duration. The path is
    checked first (extension ``.bvh``, writable folder: :class:`OutputError`), the file is
    written beside the target and renamed over it at the end, so a failure leaves no partial
    file. ``progress(done, total)`` is called after each chunk (:data:`CHUNK_FRAMES` frames
    for a clip in memory). ``rig`` chooses the bones and the rest pose
    (:mod:`freewalk.io.rigs`; default: the 21 joints at the model's rest). Returns the path
    written.
    """
    from freewalk.walking.clip import Motion, as_stream

    out = check_output(path, EXTENSIONS)
    rig = check_rig_options(rig or RigOptions(), out.suffix)
    _check_motion(clip)
    if isinstance(clip, Motion):
        _check_frames(clip.pose, len(clip.joints))
    layout = make_layout(clip.skeleton, rig)
    if not rig.is_default:
        clip = rigged(clip, layout)
    stream = as_stream(clip, CHUNK_FRAMES)
    order = _depth_first(layout.parents)
    ix = np.asarray(order)
    frames = stream.frames
    c = FILE_FROM_WORLD
    moving = _moving(layout, order)
    header = (
        _hierarchy(layout, order)
        + f"MOTION\nFrames: {frames}\nFrame Time: {1.0 / float(stream.fps)!r}\n"
    )
    angles = AngleStream()
    with atomic_output(out) as tmp, open(tmp, "w", encoding="ascii", newline="\n") as fh:
        fh.write(header)
        for chunk in stream:
            pose = chunk.pose
            _check_frames(pose, len(stream.joints), f"chunk {chunk.start}:{chunk.stop}")
            rows, (root_pos, *under) = angles.feed(
                _file_rotations(pose.local, ix),
                tuple(translation(pose, b, layout.parents[b]) @ c.T for b in moving),
                final=chunk.stop >= frames)
            rows = _with_positions(rows.reshape(rows.shape[0], -1), under, moving, order)
            for k in range(0, rows.shape[0], CHUNK_FRAMES):
                sl = slice(k, k + CHUNK_FRAMES)
                values = np.concatenate([root_pos[sl], rows[sl]], axis=1) + 0.0
                fh.write(format_rows(values))  # "%.6f" each, by a space, rows by "\n"
            if progress is not None:
                progress(chunk.stop, frames)
        if angles.emitted != frames:
            raise ParameterError("clip.frames", angles.emitted, f"the {frames} frames announced")
    return out
