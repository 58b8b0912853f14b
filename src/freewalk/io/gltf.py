"""Binary glTF 2.0 (.glb) export of a clip: a skinned skeleton, its animation and a body mesh.

Structure of the file (one scene, two root nodes):

- ``Hips`` ... ``RightToeBase``: 21 joint nodes named as :data:`~freewalk.model.skeleton.JOINTS`,
  nested as :data:`~freewalk.model.skeleton.PARENTS`. Each node's translation is the joint's rest
  offset from its parent (``Hips``: the standing rest position above the origin), its rotation
  the identity (at rest every joint frame is aligned with the world).
- ``Body``: a root node with the body mesh and the skin (no transform of its own, as glTF
  requires of skinned mesh nodes). The skin lists the 21 joints, ``Hips`` as skeleton root,
  with inverse bind matrices of the rest pose.
- The body mesh: one tapered, rounded prism per bone (pelvis, abdomen, thorax, neck, head,
  clavicles, arms, forearms, hands, thighs, shanks, feet, toes), each vertex rigidly weighted
  to its bone (JOINTS_0 unsigned byte, WEIGHTS_0 = (1, 0, 0, 0)), with vertex normals.
- Animation ``walk``: one LINEAR sampler input (the frame times, seconds) shared by 22
  channels: the ``Hips`` translation and every joint's rotation (unit quaternions x, y, z, w,
  sign-continuous from frame to frame).

That is the default rig. A rig preset, the T-pose or a root bone (:mod:`freewalk.io.rigs`,
``write_glb(..., rig=...)``) gives other joint nodes (the rig's bones, still aligned with the
world at rest), the body mesh moved to that rest pose and skinned to the bone of each joint,
and translation channels for the root and, under a root bone, the pelvis.

Axes: glTF is y-up, freewalk z-up. Coordinates are converted, not wrapped in an extra node:
a freewalk vector (x, y, z) is written as (x, z, -y) (a rotation of -90 degrees about x), and
a rotation R as C R C^T, i.e. a quaternion's vector part is converted like a vector. In glTF
the figure stands along +y and walks along +x (the walking direction, freewalk's +x, is kept
rather than turned to glTF's +z "front", so that an importer converting y-up back to z-up,
such as Blender's, (x, y, z) -> (x, -z, y), lands exactly on freewalk's world).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np
import pygltflib as gl
from numpy.typing import NDArray

from freewalk import __version__
from freewalk.errors import OutputError
from freewalk.io.atomic import atomic_output, check_output
from freewalk.io.rigs import Layout, RigOptions, check_rig_options, make_layout, rigged, translation
from freewalk.model.skeleton import JOINT_INDEX, JOINTS, Skeleton
from freewalk.walking.clip import ClipStream, Motion, Progress

F64 = NDArray[np.float64]
F32 = NDArray[np.float32]

TO_GLTF: F64 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
"""freewalk (z-up) to glTF (y-up) coordinates: (x, y, z) -> (x, z, -y)."""

CHUNK_FRAMES = 8192
"""Frames converted to quaternions per slice (bounded memory, progress reporting)."""

_SIDES = 12
"""Vertices around each body segment."""
NEARLY_PARALLEL = 0.9
"""Cosine beyond which a segment's reference axis is too close to the segment to define its
cross-section (another world axis is taken)."""
_SQRT_FLOOR = 1e-300
"""The floor under a square root of Shepperd's method: the branches not taken stay finite."""

MAX_GLB_BYTES = 2**32 - 1024
"""A GLB's length field is 32 bits."""
BYTES_PER_FRAME = 4 + 12 + 16 * len(JOINTS)
"""Bytes of animation per frame: a float32 time, the root's position (3 float32) and a
float32 quaternion per joint."""
FIXED_BYTES = 1 << 20
"""Bytes set aside for what does not grow with the frames (the JSON chunk, the body mesh):
1 MiB, more than they take."""
SKIN_COLOUR = (0.72, 0.66, 0.60, 1.0)
"""The body's base colour, linear RGBA: a neutral light skin tone."""
SKIN_ROUGHNESS = 0.8
"""The body material's roughness (0 mirror, 1 matte), not metallic: skin and clothes."""

_FLOAT = gl.FLOAT
_UBYTE = gl.UNSIGNED_BYTE
_USHORT = gl.UNSIGNED_SHORT


@dataclass(frozen=True)
class _Segment:
    """A body part: a rounded prism rigidly attached to ``joint``.

    ``start``/``end`` are (joint name, offset): that joint's rest position plus an offset in
    fractions of the height H (at rest every joint frame is aligned with the world, freewalk
    axes). ``rings`` are (fraction of the way from start to end, radius along ``u``, radius
    along ``v``), radii in fractions of H; ``u`` is the world axis ``ref`` made perpendicular
    to the segment, ``v = axis x u``."""

    joint: str
    start: tuple[str, tuple[float, float, float]]
    end: tuple[str, tuple[float, float, float]]
    rings: tuple[tuple[float, float, float], ...]
    ref: tuple[float, float, float] = (0.0, 1.0, 0.0)


def _limb(r0: float, r1: float) -> tuple[tuple[float, float, float], ...]:
    """A round limb tapering from ``r0`` to ``r1`` with rounded ends."""
    return (
        (-0.04, 0.55 * r0, 0.55 * r0),
        (0.06, r0, r0),
        (0.5, 0.5 * (r0 + r1) * 1.04, 0.5 * (r0 + r1) * 1.04),
        (0.94, r1, r1),
        (1.04, 0.55 * r1, 0.55 * r1),
    )


_X = (1.0, 0.0, 0.0)
_O = (0.0, 0.0, 0.0)

_LEFT_SEGMENTS: tuple[_Segment, ...] = (
    _Segment("LeftShoulder", ("LeftShoulder", _O), ("LeftArm", _O), _limb(0.030, 0.034), _X),
    _Segment("LeftArm", ("LeftArm", _O), ("LeftForeArm", _O), _limb(0.034, 0.027)),
    _Segment("LeftForeArm", ("LeftForeArm", _O), ("LeftHand", _O), _limb(0.026, 0.019)),
    _Segment(
        "LeftHand",
        ("LeftHand", (0.0, 0.0, 0.005)),
        ("LeftHand", (0.0, 0.0, -0.100)),
        ((0.0, 0.010, 0.020), (0.3, 0.013, 0.030), (0.8, 0.011, 0.026), (1.0, 0.006, 0.014)),
    ),
    _Segment("LeftUpLeg", ("LeftUpLeg", _O), ("LeftLeg", _O), _limb(0.050, 0.034)),
    _Segment("LeftLeg", ("LeftLeg", _O), ("LeftFoot", _O), _limb(0.034, 0.022)),
    _Segment(
        "LeftFoot",
        ("LeftFoot", (-0.045, 0.0, -0.019)),
        ("LeftToeBase", (0.0, 0.0, 0.012)),
        ((0.0, 0.018, 0.012), (0.12, 0.024, 0.019), (0.6, 0.030, 0.015), (1.0, 0.030, 0.012)),
    ),
    _Segment(
        "LeftToeBase",
        ("LeftToeBase", (0.0, 0.0, 0.011)),
        ("LeftToeBase", (0.036, 0.0, 0.007)),
        ((0.0, 0.029, 0.011), (0.7, 0.025, 0.008), (1.0, 0.016, 0.004)),
    ),
)


def _mirrored(seg: _Segment) -> _Segment:
    def side(point: tuple[str, tuple[float, float, float]]) -> tuple[
        str, tuple[float, float, float]
    ]:
        name, (x, y, z) = point
        return name.replace("Left", "Right"), (x, -y, z)

    return _Segment(seg.joint.replace("Left", "Right"), side(seg.start), side(seg.end),
                    seg.rings, seg.ref)


_SEGMENTS: tuple[_Segment, ...] = (
    _Segment(
        "Hips",
        ("Hips", (0.0, 0.0, -0.080)),
        ("Spine", _O),
        ((0.0, 0.060, 0.045), (0.12, 0.085, 0.058), (0.6, 0.088, 0.060), (1.0, 0.080, 0.056)),
    ),
    _Segment("Spine", ("Spine", _O), ("Chest", _O),
             ((0.0, 0.080, 0.056), (1.0, 0.085, 0.058))),
    _Segment(
        "Chest",
        ("Chest", _O),
        ("Neck", (0.0, 0.0, 0.012)),
        ((0.0, 0.085, 0.058), (0.5, 0.095, 0.064), (0.85, 0.102, 0.060), (1.0, 0.060, 0.040)),
    ),
    _Segment("Neck", ("Neck", _O), ("Head", (0.0, 0.0, 0.01)), _limb(0.024, 0.022)),
    _Segment(
        "Head",
        ("Head", (0.012, 0.0, -0.015)),
        ("Head", (0.012, 0.0, 0.130)),
        (
            (0.0, 0.020, 0.024),
            (0.12, 0.042, 0.052),
            (0.4, 0.052, 0.062),
            (0.75, 0.054, 0.064),
            (0.93, 0.040, 0.048),
            (1.0, 0.020, 0.024),
        ),
    ),
    *_LEFT_SEGMENTS,
    *(_mirrored(s) for s in _LEFT_SEGMENTS),
)


def write_glb(clip: Motion | ClipStream, path: str | Path,
              progress: Progress | None = None, rig: RigOptions | None = None) -> Path:
    """Write ``clip`` to ``path`` (.glb): skinned skeleton, body mesh, animation ``walk``.

    ``clip`` is a clip in memory or a stream of chunks (:func:`freewalk.walking.clip.walk_chunks`).
    The frame count fixes every accessor's size, hence the whole JSON chunk and the layout of
    the binary chunk, before any frame is computed: the JSON is written first, then the
    static data, and each chunk's root positions and joint rotations go to their places in
    the binary chunk (:func:`_stream_animation`), so memory does not grow with the duration.
    The output is checked before any work (:class:`~freewalk.errors.OutputError` on an
    unknown extension or an unwritable folder) and written atomically (no partial file on
    failure). ``progress(done_frames, total_frames)`` is called after each chunk. ``rig``
    chooses the bones and the rest pose (:mod:`freewalk.io.rigs`; default: the 21 joints at
    the model's rest, the structure above). Returns the path written."""
    from freewalk.walking.clip import as_stream

    target = check_output(path, (".glb",))
    rig = check_rig_options(rig or RigOptions(), target.suffix)
    layout = make_layout(clip.skeleton, rig)
    stream = as_stream(clip if rig.is_default else rigged(clip, layout), CHUNK_FRAMES)
    first, last = _check_frames(stream, str(path), bytes_per_frame(layout))
    builder = _Builder()
    ibm_acc = _inverse_bind_matrices(builder, layout.rest)
    mesh = _mesh_primitive(builder, _body_mesh(stream.skeleton, _rest_world(stream.skeleton),
                                               layout=layout))
    anim = _reserve_animation(builder, stream.frames, first, last, layout)
    nodes = _joint_nodes(layout)
    nodes.append(gl.Node(name="Body", mesh=0, skin=0))
    doc = gl.GLTF2(
        asset=gl.Asset(version="2.0", generator=f"freewalk {__version__}"),
        scene=0,
        scenes=[gl.Scene(name="freewalk", nodes=[0, len(nodes) - 1])],
        nodes=nodes,
        meshes=[gl.Mesh(name="Body", primitives=[mesh])],
        materials=[gl.Material(name="Skin", pbrMetallicRoughness=gl.PbrMetallicRoughness(
            baseColorFactor=list(SKIN_COLOUR), metallicFactor=0.0,
            roughnessFactor=SKIN_ROUGHNESS))],
        skins=[gl.Skin(name="Skeleton", joints=list(range(len(layout.names))), skeleton=0,
                       inverseBindMatrices=ibm_acc)],
        animations=[anim.animation],
        accessors=builder.accessors,
        bufferViews=builder.views,
        buffers=[gl.Buffer(byteLength=builder.padded_length)],
    )
    _write_file(target, doc, builder, stream, anim, progress, layout)
    return target


def bytes_per_frame(layout: Layout) -> int:
    """Bytes of animation per frame of a layout: :data:`BYTES_PER_FRAME` for the default."""
    return 4 + 12 * len(layout.moving) + 16 * len(layout.names)


def _check_frames(stream: ClipStream, shown: str, per_frame: int = BYTES_PER_FRAME
                  ) -> tuple[float, float]:
    """Refuse a clip a .glb cannot hold (no frames, more than 4 GiB, frame times float32
    cannot tell apart); the first and last frame times."""
    frames = stream.frames
    if frames < 1:
        raise OutputError(f"output={shown!r}: the clip has no frames to write")
    first, last = _time_range(stream, shown)
    estimate = frames * per_frame
    if estimate > MAX_GLB_BYTES - FIXED_BYTES:
        raise OutputError(
            f"output={shown!r}: {frames} frames need about {estimate / 2**30:.1f} GiB; "
            f"a .glb holds at most 4 GiB"
        )
    return first, last


def _inverse_bind_matrices(builder: _Builder, rest: F64) -> int:
    """The skin's inverse bind matrices of the rest pose (joint frames aligned with the
    world): their accessor."""
    ibm = np.tile(np.eye(4, dtype=np.float32), (rest.shape[0], 1, 1))
    ibm[:, :3, 3] = -_gltf_vec(rest).astype(np.float32)
    # glTF matrices are column-major: write each matrix transposed in row-major order.
    return builder.accessor(np.ascontiguousarray(ibm.transpose(0, 2, 1)), gl.MAT4)


def _mesh_primitive(builder: _Builder, mesh: _Mesh) -> gl.Primitive:
    """The body mesh's accessors, as one skinned triangle primitive."""
    attributes = gl.Attributes(
        POSITION=builder.accessor(mesh.positions, gl.VEC3, target=gl.ARRAY_BUFFER,
                                  bounds=True),
        NORMAL=builder.accessor(mesh.normals, gl.VEC3, target=gl.ARRAY_BUFFER),
        JOINTS_0=builder.accessor(mesh.joints, gl.VEC4, target=gl.ARRAY_BUFFER),
        WEIGHTS_0=builder.accessor(mesh.weights, gl.VEC4, target=gl.ARRAY_BUFFER))
    indices = builder.accessor(mesh.indices, gl.SCALAR, target=gl.ELEMENT_ARRAY_BUFFER)
    return gl.Primitive(attributes=attributes, indices=indices, material=0, mode=gl.TRIANGLES)


@dataclass(frozen=True)
class _Animation:
    """The animation ``walk`` and the accessors its frames are written into."""

    animation: gl.Animation
    times: int
    translations: list[int]
    rotations: list[int]


def _reserve_animation(builder: _Builder, frames: int, first: float, last: float,
                       layout: Layout) -> _Animation:
    """Room for every frame (filled chunk by chunk later): one LINEAR sampler per channel
    over the shared frame times, the translations of the moving bones (the root; the pelvis
    too under a root bone) then every bone's rotation."""
    t_acc = builder.reserve(frames, gl.SCALAR, bounds=([first], [last]))
    move_accs = [builder.reserve(frames, gl.VEC3) for _ in layout.moving]
    rot_accs = [builder.reserve(frames, gl.VEC4) for _ in layout.names]
    samplers = [gl.AnimationSampler(input=t_acc, output=acc, interpolation=gl.ANIM_LINEAR)
                for acc in (*move_accs, *rot_accs)]
    channels = [gl.AnimationChannel(sampler=k, target=gl.AnimationChannelTarget(
        node=b, path="translation")) for k, b in enumerate(layout.moving)]
    channels.extend(gl.AnimationChannel(sampler=j + len(move_accs),
                                        target=gl.AnimationChannelTarget(node=j, path="rotation"))
                    for j in range(len(rot_accs)))
    return _Animation(gl.Animation(name="walk", channels=channels, samplers=samplers),
                      t_acc, move_accs, rot_accs)


def _write_file(target: Path, doc: gl.GLTF2, builder: _Builder, stream: ClipStream,
                anim: _Animation, progress: Progress | None, layout: Layout) -> None:
    """The GLB, atomically: the header and JSON, the static data, the frames chunk by chunk
    into their reserved views, the padding."""

    def view(acc: int) -> gl.BufferView:
        return builder.views[builder.accessors[acc].bufferView or 0]

    with atomic_output(target) as tmp, open(tmp, "wb") as fh:
        head = _glb_header(doc, builder.padded_length)
        fh.write(head)
        fh.write(builder.blob())
        _stream_animation(fh, len(head), stream, view(anim.times),
                          {b: view(a) for b, a in zip(layout.moving, anim.translations,
                                                      strict=True)},
                          [view(a) for a in anim.rotations], progress, layout.parents)
        fh.seek(len(head) + builder.length)
        fh.write(b"\x00" * (builder.padded_length - builder.length))
        size = fh.seek(0, 2)
    if size != len(head) + builder.padded_length:  # pragma: no cover (a bug, not an input)
        raise AssertionError(f"wrote {size} bytes, not {len(head) + builder.padded_length}")


def _time_range(stream: ClipStream, shown: str) -> tuple[float, float]:
    """The first and last frame times as glTF stores them (float32 seconds), after checking,
    chunk by chunk, that they increase strictly in single precision."""
    prev: np.float32 | None = None
    first = 0.0
    for k in range(0, stream.frames, CHUNK_FRAMES):
        t = np.asarray(stream.times(k, min(stream.frames, k + CHUNK_FRAMES)),
                       dtype=np.float32).reshape(-1)
        both = t if prev is None else np.concatenate([[prev], t])
        if not bool(np.all(np.diff(both) > 0)):
            raise OutputError(
                f"output={shown!r}: the frame times are not strictly increasing in single "
                f"precision (glTF stores float32 seconds); clip too long for fps={stream.fps:g}"
            )
        if prev is None:
            first = _json_number(t[0])
        prev = t[-1]
    assert prev is not None
    return first, _json_number(prev)


def _glb_header(doc: gl.GLTF2, bin_length: int) -> bytes:
    """The GLB container up to the binary chunk's data: file header, the JSON chunk (the JSON
    as pygltflib writes it, padded with spaces so the binary data is aligned) and the binary
    chunk's header, for a binary chunk of ``bin_length`` bytes."""
    text = doc.gltf_to_json(separators=(",", ":"), indent=None).encode("utf-8")
    head = len(gl.MAGIC) + 8
    text += b" " * (-(head + len(text)) % doc.required_alignment())
    total = head + 16 + len(text) + bin_length
    return b"".join([gl.MAGIC, struct.pack("<II", gl.GLTF_VERSION, total),
                     struct.pack("<I", len(text)), gl.JSON.encode("utf-8"), text,
                     struct.pack("<I", bin_length), gl.BIN.encode("utf-8")])


def _stream_animation(fh: BinaryIO, start: int, stream: ClipStream, times: gl.BufferView,
                      moving: dict[int, gl.BufferView], rotations: list[gl.BufferView],
                      progress: Progress | None, parents: tuple[int, ...]) -> None:
    """Write the frame times, the moving bones' translations (the root's position; a bone
    under it: its position in its parent's frame) and each bone's rotations into their
    bufferViews (the binary chunk's data begins at byte ``start`` of the file), chunk by
    chunk; ``progress`` after each chunk."""
    frames = stream.frames

    def put(view: gl.BufferView, index: int, data: NDArray[np.generic]) -> None:
        fh.seek(start + (view.byteOffset or 0) + index * data.itemsize * data[0].size)
        fh.write(np.ascontiguousarray(data).astype("<f4", copy=False).tobytes())

    for k in range(0, frames, CHUNK_FRAMES):
        t = np.asarray(stream.times(k, min(frames, k + CHUNK_FRAMES)), dtype=np.float32)
        put(times, k, t.reshape(-1))
    quats = _QuaternionStream()
    for chunk in stream:
        for b, view in moving.items():
            put(view, chunk.start, _gltf_vec(translation(chunk.pose, b, parents[b])).astype(
                np.float32))
        q = quats.feed(chunk.pose.local)
        for j, view in enumerate(rotations):
            put(view, chunk.start, q[:, j])
        if progress is not None:
            progress(chunk.stop, frames)


class _Builder:
    """Collects bufferViews and accessors over one binary buffer (4-byte aligned views): data
    given now (:meth:`accessor`), then room reserved for data written later (:meth:`reserve`,
    after every :meth:`accessor`)."""

    def __init__(self) -> None:
        self.views: list[gl.BufferView] = []
        self.accessors: list[gl.Accessor] = []
        self._chunks: list[bytes] = []
        self.length = 0
        self._reserved = False

    def _view(self, nbytes: int, target: int | None) -> int:
        pad = -self.length % 4
        if pad:
            self._chunks.append(b"\x00" * pad)
            self.length += pad
        self.views.append(gl.BufferView(buffer=0, byteOffset=self.length,
                                        byteLength=nbytes, target=target))
        self.length += nbytes
        return len(self.views) - 1

    def accessor(
        self,
        data: NDArray[np.generic],
        kind: str,
        target: int | None = None,
        bounds: bool = False,
    ) -> int:
        if self._reserved:
            raise AssertionError("accessors with data come before the reserved ones")
        arr = np.ascontiguousarray(data)
        ctype = {np.dtype(np.float32): _FLOAT, np.dtype(np.uint8): _UBYTE,
                 np.dtype(np.uint16): _USHORT}[arr.dtype]
        raw = arr.astype(arr.dtype.newbyteorder("<"), copy=False).tobytes()
        view = self._view(len(raw), target)
        self._chunks.append(raw)
        count = int(arr.shape[0])
        acc = gl.Accessor(bufferView=view, byteOffset=0, componentType=ctype,
                          count=count, type=kind)
        if bounds:
            flat = arr.reshape(count, -1)
            acc.min = [_json_number(v) for v in flat.min(axis=0)]
            acc.max = [_json_number(v) for v in flat.max(axis=0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def reserve(self, count: int, kind: str,
                bounds: tuple[list[float], list[float]] | None = None) -> int:
        """A float32 accessor of ``count`` elements of ``kind`` whose data comes later."""
        self._reserved = True
        view = self._view(count * 4 * _COMPONENTS[kind], None)
        acc = gl.Accessor(bufferView=view, byteOffset=0, componentType=_FLOAT, count=count,
                          type=kind)
        if bounds is not None:
            acc.min, acc.max = bounds
        self.accessors.append(acc)
        return len(self.accessors) - 1

    @property
    def padded_length(self) -> int:
        return self.length + (-self.length % 4)

    def blob(self) -> bytes:
        """The data given so far (up to the first reserved view); everything, padded, when
        nothing is reserved."""
        data = b"".join(self._chunks)
        return data if self._reserved else data + b"\x00" * (-self.length % 4)


_COMPONENTS = {gl.SCALAR: 1, gl.VEC3: 3, gl.VEC4: 4, gl.MAT4: 16}


def _json_number(v: np.generic) -> float | int:
    """A JSON number equal to ``v`` once read back at its own precision."""
    if isinstance(v, np.floating):
        return float(v)
    return int(v.item())


def _gltf_vec(v: F64) -> F64:
    """freewalk (x, y, z) -> glTF (x, z, -y), over any leading axes."""
    return np.asarray(v @ TO_GLTF.T, dtype=np.float64)


def _rest_world(skeleton: Skeleton) -> F64:
    """(21, 3) rest positions in freewalk's frame: Hips at the spine height above the origin,
    every joint frame aligned with the world."""
    out = np.zeros((len(skeleton.parents), 3))
    out[0] = (0.0, 0.0, skeleton.spine_height)
    for j in range(1, len(skeleton.parents)):
        out[j] = out[skeleton.parents[j]] + skeleton.offsets[j]
    return out


def _joint_nodes(layout: Layout) -> list[gl.Node]:
    """The bones' nodes: each one's rest offset from its parent (the root's: its rest
    position), no rotation (bone frames aligned with the world at rest)."""
    trans = _gltf_vec(layout.offsets)
    nodes = []
    for j, name in enumerate(layout.names):
        children = [k for k, p in enumerate(layout.parents) if p == j]
        t = [float(np.float32(c)) for c in trans[j]]
        nodes.append(gl.Node(name=name, translation=t if any(t) else None,
                             children=children or []))
    return nodes


def quaternions_xyzw(m: F64) -> F64:
    """Unit quaternions (x, y, z, w) of rotation matrices (..., 3, 3), w >= 0 (Shepperd's
    method: the largest of the four squared components picks the branch)."""
    r = np.asarray(m, dtype=np.float64)
    m00, m11, m22 = r[..., 0, 0], r[..., 1, 1], r[..., 2, 2]
    tr = m00 + m11 + m22
    diag = np.stack([tr, m00, m11, m22], axis=-1)
    k = np.argmax(diag, axis=-1)
    q = np.empty((*r.shape[:-2], 4))
    with np.errstate(invalid="ignore", divide="ignore"):
        # branch w
        s = np.sqrt(np.maximum(1.0 + tr, _SQRT_FLOOR)) * 2.0
        qw = np.stack([(r[..., 2, 1] - r[..., 1, 2]) / s, (r[..., 0, 2] - r[..., 2, 0]) / s,
                       (r[..., 1, 0] - r[..., 0, 1]) / s, 0.25 * s], axis=-1)
        s = np.sqrt(np.maximum(1.0 + m00 - m11 - m22, _SQRT_FLOOR)) * 2.0
        qx = np.stack([0.25 * s, (r[..., 0, 1] + r[..., 1, 0]) / s,
                       (r[..., 0, 2] + r[..., 2, 0]) / s, (r[..., 2, 1] - r[..., 1, 2]) / s],
                      axis=-1)
        s = np.sqrt(np.maximum(1.0 + m11 - m00 - m22, _SQRT_FLOOR)) * 2.0
        qy = np.stack([(r[..., 0, 1] + r[..., 1, 0]) / s, 0.25 * s,
                       (r[..., 1, 2] + r[..., 2, 1]) / s, (r[..., 0, 2] - r[..., 2, 0]) / s],
                      axis=-1)
        s = np.sqrt(np.maximum(1.0 + m22 - m00 - m11, _SQRT_FLOOR)) * 2.0
        qz = np.stack([(r[..., 0, 2] + r[..., 2, 0]) / s, (r[..., 1, 2] + r[..., 2, 1]) / s,
                       0.25 * s, (r[..., 1, 0] - r[..., 0, 1]) / s], axis=-1)
    for branch, cand in enumerate((qw, qx, qy, qz)):
        sel = k == branch
        q[sel] = cand[sel]
    q *= np.where(q[..., 3:4] < 0.0, -1.0, 1.0)
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return q


class _QuaternionStream:
    """Local rotations as float32 quaternions in glTF axes, unit length, and sign-continuous
    along the frames (q and -q are the same rotation; a flip would make a LINEAR sampler
    spin), fed chunk by chunk: the last quaternion of a chunk decides the signs of the next."""

    def __init__(self) -> None:
        self.prev: F64 | None = None

    def feed(self, local: F64) -> F32:
        """(n, 21, 4) quaternions of the local rotations (n, 21, 3, 3) of the next frames."""
        q = quaternions_xyzw(np.asarray(local, dtype=np.float64))
        # Rotation C R C^T: the vector part turns like a vector, w is unchanged.
        q = np.concatenate([_gltf_vec(q[..., :3]), q[..., 3:]], axis=-1)
        q = _continuous(q, self.prev)
        self.prev = q[-1]
        q32 = q.astype(np.float32)
        q32 /= np.linalg.norm(q32, axis=-1, keepdims=True).astype(np.float32)
        return q32


def _continuous(q: F64, prev: F64 | None) -> F64:
    """Flip signs so that consecutive quaternions (axis 0) have a non-negative dot product."""
    dots = np.sum(q[1:] * q[:-1], axis=-1)
    flips = np.concatenate([np.zeros((1, *q.shape[1:-1]), dtype=bool), dots < 0.0], axis=0)
    if prev is not None:
        flips[0] = np.sum(q[0] * prev, axis=-1) < 0.0
    sign = np.where(np.cumsum(flips, axis=0) % 2 == 1, -1.0, 1.0)
    return np.asarray(q * sign[..., None])


@dataclass(frozen=True)
class _Mesh:
    positions: F32
    normals: F32
    joints: NDArray[np.uint8]
    weights: F32
    indices: NDArray[np.uint16]


def _point(rest: F64, h: float, spec: tuple[str, tuple[float, float, float]]) -> F64:
    name, off = spec
    return np.asarray(rest[JOINT_INDEX[name]] + np.asarray(off) * h, dtype=np.float64)


def _body_mesh(skeleton: Skeleton, rest: F64, segments: Sequence[_Segment] = _SEGMENTS,
               layout: Layout | None = None) -> _Mesh:
    """Rounded prisms in the rest pose (glTF axes), one per segment, rigidly skinned. Built
    on the model's rest ``rest``; with a ``layout`` each part is then moved rigidly to the
    layout's rest pose (the T-pose's raised arms) and skinned to the bone of its joint."""
    pos: list[F64] = []
    nrm: list[F64] = []
    jnt: list[int] = []
    tri: list[NDArray[np.int64]] = []
    base = 0
    for seg in segments:
        verts, vnorm, faces = _segment_surface(seg, rest, skeleton.height)
        pos.append(verts)
        nrm.append(vnorm)
        jnt.extend([JOINT_INDEX[seg.joint]] * verts.shape[0])
        tri.append(faces + base)
        base += verts.shape[0]
    points, directions = np.vstack(pos), np.vstack(nrm)
    if layout is not None and not np.array_equal(layout.tpose, np.tile(np.eye(3), (len(JOINTS),
                                                                                  1, 1))):
        j = np.asarray(jnt)
        turn = layout.tpose[j]
        placed = layout.rest[np.asarray(layout.of_joint)[j]]
        points = placed + np.einsum("vij,vj->vi", turn, points - rest[j])
        directions = np.einsum("vij,vj->vi", turn, directions)
    if layout is not None:
        jnt = [layout.of_joint[k] for k in jnt]
    positions = _gltf_vec(points).astype(np.float32)
    normals = _gltf_vec(directions)
    normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
    n_vert = positions.shape[0]
    if n_vert > np.iinfo(np.uint16).max:
        raise AssertionError("body mesh too large for 16-bit indices")
    joints = np.zeros((n_vert, 4), dtype=np.uint8)
    joints[:, 0] = jnt
    weights = np.zeros((n_vert, 4), dtype=np.float32)
    weights[:, 0] = 1.0
    return _Mesh(positions=positions, normals=normals.astype(np.float32), joints=joints,
                 weights=weights, indices=np.vstack(tri).reshape(-1).astype(np.uint16))


def _segment_surface(seg: _Segment, rest: F64, h: float
                     ) -> tuple[F64, F64, NDArray[np.int64]]:
    """One segment's closed surface (freewalk axes, body of height ``h``): its vertices, their
    normals and its triangles, counter-clockwise seen from outside."""
    a = _point(rest, h, seg.start)
    axis = _point(rest, h, seg.end) - a
    d = axis / float(np.linalg.norm(axis))
    u, v = _cross_axes(d, np.asarray(seg.ref))
    rings = np.asarray(seg.rings)
    ang = 2.0 * np.pi * np.arange(_SIDES) / _SIDES
    centres = a + rings[:, :1] * axis  # (R, 3)
    ring_pts = (centres[:, None, :]
                + rings[:, 1, None, None] * h * np.cos(ang)[None, :, None] * u
                + rings[:, 2, None, None] * h * np.sin(ang)[None, :, None] * v)  # (R, S, 3)
    side = ring_pts.reshape(-1, 3)
    faces = _side_faces(rings.shape[0])
    caps_pos, caps_nrm, cap_faces = _caps(ring_pts, centres, d, side.shape[0])
    verts = np.vstack([side, *caps_pos])
    vnorm = np.vstack([_vertex_normals(side, faces), *caps_nrm])
    return verts, vnorm, _outward(verts, np.vstack([faces, *cap_faces]), vnorm)


def _cross_axes(d: F64, ref: F64) -> tuple[F64, F64]:
    """Unit axes (u, v) across the direction ``d``: ``ref`` made perpendicular to ``d``
    (another world axis when ``ref`` is nearly along ``d``), and v = d x u."""
    if abs(float(d @ ref)) > NEARLY_PARALLEL:
        ref = np.array([1.0, 0.0, 0.0]) if abs(d[0]) < NEARLY_PARALLEL else np.array(
            [0.0, 1.0, 0.0])
    u = ref - (ref @ d) * d
    u /= np.linalg.norm(u)
    return u, np.cross(d, u)


def _side_faces(n_rings: int) -> NDArray[np.int64]:
    """The triangles between consecutive rings of :data:`_SIDES` vertices (each quad split
    in two)."""
    idx = np.arange(n_rings * _SIDES).reshape(n_rings, _SIDES)
    i0 = idx[:-1]
    i1 = np.roll(idx[:-1], -1, axis=1)
    i2 = idx[1:]
    i3 = np.roll(idx[1:], -1, axis=1)
    return np.concatenate([np.stack([i0, i1, i3], -1).reshape(-1, 3),
                           np.stack([i0, i3, i2], -1).reshape(-1, 3)])


def _caps(ring_pts: F64, centres: F64, d: F64, offset: int
          ) -> tuple[list[F64], list[F64], list[NDArray[np.int64]]]:
    """The two end caps: a centre vertex and a copy of the end ring each, flat normals along
    the axis ``d``; their vertex indices start at ``offset``."""
    caps_pos, caps_nrm, cap_faces = [], [], []
    for ring, c, nvec in ((0, centres[0], -d), (ring_pts.shape[0] - 1, centres[-1], d)):
        pts = np.vstack([c, ring_pts[ring]])
        caps_pos.append(pts)
        caps_nrm.append(np.tile(nvec, (pts.shape[0], 1)))
        ids = offset + np.arange(_SIDES)
        cap_faces.append(np.stack([np.full(_SIDES, offset), ids + 1, np.roll(ids, -1) + 1], -1))
        offset += pts.shape[0]
    return caps_pos, caps_nrm, cap_faces


def _vertex_normals(verts: F64, faces: NDArray[np.int64]) -> F64:
    """Area-weighted vertex normals of a segment's side surface, turned outwards (the
    segments are convex, so outwards is away from their centroid)."""
    p0, p1, p2 = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    fn = np.cross(p1 - p0, p2 - p0)
    out = np.zeros_like(verts)
    for c in range(3):
        np.add.at(out, faces[:, c], fn)
    out /= np.linalg.norm(out, axis=-1, keepdims=True)
    centre = verts.mean(axis=0)
    flip = np.sum(out * (verts - centre), axis=-1) < 0.0
    if np.count_nonzero(flip) > verts.shape[0] // 2:
        out = -out
    return out


def _outward(verts: F64, faces: NDArray[np.int64], normals: F64) -> NDArray[np.int64]:
    """Reorder each triangle counter-clockwise seen from outside (its geometric normal along
    its vertices' normals), as glTF front faces are."""
    p0, p1, p2 = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    fn = np.cross(p1 - p0, p2 - p0)
    want = normals[faces].sum(axis=1)
    bad = np.sum(fn * want, axis=-1) < 0.0
    out = faces.copy()
    out[bad] = out[bad][:, [0, 2, 1]]
    return out
