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
from freewalk.io.overlap import each_chunk
from freewalk.io.rigs import (
    Layout,
    RigOptions,
    check_rig_options,
    make_layout,
    rigged,
    translation,
)
from freewalk.model import steady_math
from freewalk.model.rotations import axis_rotation

if TYPE_CHECKING:
    from freewalk.walking.clip import Chunk, ClipStream, Motion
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
    return _euler(np.asarray(rotations, dtype=np.float64), order, third)[0]


def _euler(r: FloatArray, order: str, third: FloatArray | None = None
           ) -> tuple[FloatArray, BoolArray]:
    """:func:`euler_angles` of ``r`` and where it is gimbal locked (|cos b| <
    :data:`LOCK_COS`).

    The entries read are gathered into contiguous rows in one compiled pass
    (:func:`freewalk.io.angles_kernel.euler_terms`), so NumPy's ``hypot`` and ``arctan2``
    run their vector code on them (:mod:`freewalk.model.steady_math`) with no other copy,
    and the radians come out as triples of degrees in another
    (:func:`freewalk.io.angles_kernel.degree_triples`): NumPy's operations, the same bits."""
    from freewalk.io.angles_kernel import degree_triples, euler_terms

    i, j, k, e = _order_axes(order)
    shape = r.shape[:-2]
    rot = np.ascontiguousarray(r.reshape(-1, 3, 3))
    terms = np.empty((6, rot.shape[0]))
    euler_terms(rot, i, j, k, e, terms)
    r_ii, r_ij, sin_b, sin_a, cos_a, sin_c = terms
    rad = np.empty((3, rot.shape[0]))
    cos_b = np.hypot(r_ii, r_ij)
    np.arctan2(sin_a, cos_a, out=rad[0])
    np.arctan2(sin_b, cos_b, out=rad[1])
    np.arctan2(sin_c, r_ii, out=rad[2])
    lock: BoolArray = (cos_b < LOCK_COS).reshape(shape)
    if np.any(lock):
        a, b, c = (x.reshape(shape) for x in rad)
        c_lock = np.zeros(c.shape) if third is None else np.radians(np.asarray(third))
        c = np.where(lock, np.broadcast_to(c_lock, c.shape), c)
        # R @ R_C(c)^T = R_A(a) @ R_B(b): its column B is R_A(a) e_B = cos a e_B + e sin a e_C.
        rest = r @ np.swapaxes(_axis_rotation(k, c), -1, -2)
        a = np.where(lock, steady_math.arctan2(e * rest[..., k, j], rest[..., j, j]), a)
        rad = np.stack([a.ravel(), b.ravel(), c.ravel()])
    out: FloatArray = np.empty((rot.shape[0], 3))
    degree_triples(rad, out)
    return out.reshape(*shape, 3), lock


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


class AngleStream:
    """Continuous Euler angles of a clip's local rotations (file axes), fed chunk by chunk.

    Three steps: (1) principal angles, vectorized over frames and joints (NumPy's
    ``arctan2``), the third one interpolated over gimbal-locked frames (:func:`_lock_third`)
    and the first solved from it; (2) of the two equivalent triples (a, b, c) and
    (a + 180, 180 - b, c + 180), the one continuous with the frame before (a parity of branch
    switches over the frames); (3) unwrapping (as :func:`numpy.unwrap`). Steps (2) and (3)
    are one compiled pass over the frames (:func:`freewalk.io.angles_kernel.continue_angles`,
    NumPy's arithmetic operation for operation). Between chunks it carries the last frame's
    principal angles, the branch parity, the last chosen angles, the unwrapping's running
    correction and each joint's last unlocked frame, so the angles equal those of the whole
    clip at once, bit for bit. A gimbal-locked run still open at the end of a chunk needs
    the unlocked frame after it: its frames are held back until that frame comes (or the
    clip ends)."""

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
        rot = np.asarray(buf[0], dtype=np.float64)
        ang, lock = _euler(rot, ROTATION_ORDER)
        n = rot.shape[0]
        ready = n if final else _unlocked_prefix(lock)
        self.held = [tuple(a[ready:] for a in buf)] if ready < n else []
        if np.any(lock):
            ang = euler_angles(rot, third=_lock_third(ang[..., 2], lock, self.unlocked))
        ang, lock = ang[:ready], lock[:ready]
        if ready == 0:
            return ang, tuple(a[:0] for a in buf[1:])
        self._remember_unlocked(ang[..., 2], lock)
        out = self._continue(np.ascontiguousarray(ang))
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

    def _continue(self, ang: FloatArray) -> FloatArray:
        """Steps (2) and (3) on the principal angles ``ang`` (n, J, 3), the state carried."""
        from freewalk.io.angles_kernel import continue_angles

        started = self.principal is not None
        if (self.principal is None or self.parity is None or self.chosen is None
                or self.correction is None):
            joints = ang.shape[1]
            self.principal, self.chosen, self.correction = (np.zeros((joints, 3))
                                                            for _ in range(3))
            self.parity = np.zeros(joints, dtype=np.int64)
        out = np.empty_like(ang)
        continue_angles(ang, started, self.principal, self.parity, self.chosen,
                        self.correction, out)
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
    times +-1, gathered by a compiled loop
    (:func:`freewalk.io.angles_kernel.file_rotations`; the batched product of 3x3 matrices
    was a third of the writer's time, NumPy's fancy indexing of the entries still 0.05 s of
    a 10-minute clip). The same bits as the product: ``+ 0.0`` makes every zero +0, as a sum
    of products starting from +0 gives."""
    from freewalk.io.angles_kernel import file_rotations

    perm = np.argmax(np.abs(FILE_FROM_WORLD), axis=1)
    sign = FILE_FROM_WORLD[np.arange(3), perm]
    r = np.ascontiguousarray(local, dtype=np.float64)
    ix = np.ascontiguousarray(joints, dtype=np.int64)
    if r.ndim != 4 or r.shape[2:] != (3, 3) or (ix.size and not 0 <= ix.min() <= ix.max()
                                                  < r.shape[1]):
        raise ParameterError("local", r.shape, f"(frames, joints, 3, 3) with joints {ix}")
    out: FloatArray = np.empty((r.shape[0], ix.shape[0], 3, 3))
    file_rotations(r, ix, perm, sign, out)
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
    computed = not isinstance(clip, Motion)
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

        def write(chunk: Chunk) -> int:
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
            return chunk.stop

        # (a stream's chunks written by a second thread while the next is computed, from
        # two threads: freewalk.io.overlap)
        each_chunk(stream, write, progress, frames, computed=computed)
        if angles.emitted != frames:
            raise ParameterError("clip.frames", angles.emitted, f"the {frames} frames announced")
    return out
