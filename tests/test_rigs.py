"""Rigs of the exports (issue 13): ``--rest tpose``, ``--rig mixamo``, ``--rig ue5`` and
``--root-bone`` for BVH, GLB and FBX.

Each file is read back by a client that is not the writer: a BVH parser and forward
kinematics written here (R = Ry @ Rx @ Rz per joint, file axes (X, Y, Z) = freewalk's
(x, z, -y)), pygltflib plus forward kinematics for the GLB, and Blender's own importers (bpy,
in a subprocess). The expected positions are freewalk's joints; a bone the target rig has and
freewalk has not is expected where its definition puts it (Mixamo's Spine1 half way between
Spine and Chest, the mannequin's spine_03 half way between Chest and Neck, a root bone on the
ground under the hips)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pygltflib
import pytest

from freewalk.checks import FloatArray
from freewalk.cli import main
from freewalk.errors import ParameterError
from freewalk.io import bvh as bvh_module
from freewalk.io import gltf as gltf_module
from freewalk.io.bvh import write_bvh
from freewalk.io.fbx import write_fbx
from freewalk.io.gltf import write_glb
from freewalk.io.rigs import RigOptions
from freewalk.model.skeleton import JOINT_INDEX, JOINTS, PARENTS
from freewalk.walking import clip as clip_module
from freewalk.walking.clip import Motion, walk_chunks, walk_clip
from freewalk.walking.schedule import Schedule

C = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
"""freewalk (z up) -> file (Y up)."""
MM = 1e-3

M = "mixamorig:"
MIXAMO_PARENTS = {
    M + "Hips": None, M + "Spine": M + "Hips", M + "Spine1": M + "Spine",
    M + "Spine2": M + "Spine1", M + "Neck": M + "Spine2", M + "Head": M + "Neck",
    **{M + s + n: M + p for s in ("Left", "Right") for n, p in (
        ("Shoulder", "Spine2"), ("Arm", s + "Shoulder"), ("ForeArm", s + "Arm"),
        ("Hand", s + "ForeArm"), ("UpLeg", "Hips"), ("Leg", s + "UpLeg"),
        ("Foot", s + "Leg"), ("ToeBase", s + "Foot"))},
}
UE5_PARENTS = {
    "root": None, "pelvis": "root", "spine_01": "pelvis", "spine_02": "spine_01",
    "spine_03": "spine_02", "neck_01": "spine_03", "head": "neck_01",
    **{n + "_" + s: (p + "_" + s if p in ("clavicle", "upperarm", "lowerarm", "thigh", "calf",
                                          "foot") else p)
       for s in ("l", "r") for n, p in (
           ("clavicle", "spine_03"), ("upperarm", "clavicle"), ("lowerarm", "upperarm"),
           ("hand", "lowerarm"), ("thigh", "pelvis"), ("calf", "thigh"), ("foot", "calf"),
           ("ball", "foot"))},
}
UE5_OF = {"pelvis": "Hips", "spine_01": "Spine", "spine_02": "Chest", "neck_01": "Neck",
          "head": "Head"}
for _s, _side in (("l", "Left"), ("r", "Right")):
    UE5_OF.update({f"clavicle_{_s}": _side + "Shoulder", f"upperarm_{_s}": _side + "Arm",
                   f"lowerarm_{_s}": _side + "ForeArm", f"hand_{_s}": _side + "Hand",
                   f"thigh_{_s}": _side + "UpLeg", f"calf_{_s}": _side + "Leg",
                   f"foot_{_s}": _side + "Foot", f"ball_{_s}": _side + "ToeBase"})
FREEWALK_PARENTS = {n: (JOINTS[p] if p >= 0 else None) for n, p in zip(JOINTS, PARENTS,
                                                                        strict=True)}
FEET = {"freewalk": ("LeftFoot", "RightToeBase"), "mixamo": (M + "LeftFoot", M + "RightToeBase"),
        "ue5": ("foot_l", "ball_r")}


@pytest.fixture(scope="module")
def clip() -> Motion:
    return walk_clip(2.0, 30, vr=Schedule.constant(1.3), constraint=3)


def expected(clip: Motion, name: str) -> FloatArray:
    """(F, 3) where bone ``name`` of any rig must be, from freewalk's joint positions."""
    p = clip.positions
    mid = {M + "Spine1": ("Spine", "Chest"), "spine_03": ("Chest", "Neck")}
    if name in mid:
        a, b = mid[name]
        return 0.5 * (p[:, JOINT_INDEX[a]] + p[:, JOINT_INDEX[b]])
    if name in ("root", "Root"):
        ground: FloatArray = p[:, 0] * np.array([1.0, 1.0, 0.0])
        return ground
    joint = UE5_OF.get(name, {M + "Spine2": "Chest"}.get(name, name.removeprefix(M)))
    return p[:, JOINT_INDEX[joint]]


# ------------------------------------------------------------------------------ BVH


def _rot(axis: str, deg: FloatArray) -> FloatArray:
    a = np.radians(deg)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    rows = {"X": [[o, z, z], [z, c, -s], [z, s, c]], "Y": [[c, z, s], [z, o, z], [-s, z, c]],
            "Z": [[c, -s, z], [s, c, z], [z, z, o]]}[axis]
    return np.moveaxis(np.array(rows), [0, 1], [-2, -1])


def read_bvh(path: Path) -> tuple[list[str], dict[str, str | None], FloatArray, FloatArray]:
    """Names, parents, rest world positions (B, 3) and animated world positions (F, B, 3),
    in freewalk's axes, from the file's text alone."""
    tokens = path.read_text().split()
    names: list[str] = []
    parents: dict[str, str | None] = {}
    offsets: list[FloatArray] = []
    channels: list[list[str]] = []
    stack: list[int] = []
    i, last, in_end = 0, -1, False
    while tokens[i] != "MOTION":
        t = tokens[i]
        if t in ("ROOT", "JOINT"):
            names.append(tokens[i + 1])
            parents[tokens[i + 1]] = names[stack[-1]] if stack else None
            last = len(names) - 1
            i += 2
        elif t == "End":
            in_end, i = True, i + 2
        elif t == "{":
            stack.append(last) if not in_end else None
            i += 1
        elif t == "}":
            if in_end:
                in_end = False
            else:
                stack.pop()
            i += 1
        elif t == "OFFSET":
            if not in_end:
                offsets.append(np.array([float(v) for v in tokens[i + 1:i + 4]]))
            i += 4
        elif t == "CHANNELS":
            n = int(tokens[i + 1])
            channels.append(tokens[i + 2:i + 2 + n])
            i += 2 + n
        else:
            i += 1
    frames = int(tokens[i + 2])
    values = np.array([float(v) for v in tokens[i + 6:]]).reshape(frames, -1)
    idx = {n: k for k, n in enumerate(names)}
    rest = np.zeros((len(names), 3))
    world_r = np.zeros((frames, len(names), 3, 3))
    world_p = np.zeros((frames, len(names), 3))
    col = 0
    for k, name in enumerate(names):
        parent = parents[name]
        rot = np.tile(np.eye(3), (frames, 1, 1))
        pos = np.tile(offsets[k], (frames, 1))
        for ch in channels[k]:
            if ch.endswith("position"):
                pos[:, "XYZ".index(ch[0])] = values[:, col]
            else:
                rot = rot @ _rot(ch[0], values[:, col])
            col += 1
        if parent is None:
            rest[k] = offsets[k]
            world_r[:, k], world_p[:, k] = rot, pos
        else:  # (position channels, on any joint, replace its OFFSET)
            q = idx[parent]
            rest[k] = rest[q] + offsets[k]
            world_r[:, k] = world_r[:, q] @ rot
            world_p[:, k] = world_p[:, q] + np.einsum("fij,fj->fi", world_r[:, q], pos)
    return names, parents, rest @ C, world_p @ C


def bvh_channels(path: Path) -> dict[str, list[str]]:
    """Each joint's CHANNELS, from the HIERARCHY's lines."""
    out: dict[str, list[str]] = {}
    name = ""
    for line in path.read_text().split("MOTION")[0].splitlines():
        words = line.split()
        if words and words[0] in ("ROOT", "JOINT"):
            name = words[1]
        elif words and words[0] == "CHANNELS":
            assert int(words[1]) == len(words) - 2
            out[name] = words[2:]
    return out


# ------------------------------------------------------------------------------ GLB


def _acc(doc: pygltflib.GLTF2, index: int) -> FloatArray:
    acc = doc.accessors[index]
    view = doc.bufferViews[acc.bufferView]
    width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4, "MAT4": 16}[acc.type]
    data = np.frombuffer(doc.binary_blob(), dtype="<f4", count=acc.count * width,
                         offset=(view.byteOffset or 0) + (acc.byteOffset or 0))
    return data.reshape(acc.count, width).astype(np.float64)


def _quat(q: FloatArray) -> FloatArray:
    x, y, z, w = (q[..., i] for i in range(4))
    return np.moveaxis(np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]), [0, 1], [-2, -1])


def read_glb(path: Path) -> tuple[list[str], dict[str, str | None], FloatArray, FloatArray]:
    """Names, parents, rest world positions and animated world positions (freewalk's axes)
    of the skin's joints, by pygltflib and forward kinematics over the node tree."""
    doc = pygltflib.GLTF2().load(str(path))
    joints = doc.skins[0].joints
    names = [doc.nodes[j].name for j in joints]
    parent_of = {c: k for k, n in enumerate(doc.nodes) for c in (n.children or [])}
    parents = {doc.nodes[j].name: (doc.nodes[parent_of[j]].name if j in parent_of else None)
               for j in joints}
    anim = doc.animations[0]
    tracks = {(ch.target.node, ch.target.path): _acc(doc, anim.samplers[ch.sampler].output)
              for ch in anim.channels}
    frames = _acc(doc, anim.samplers[0].input).shape[0]
    world_r: dict[int, FloatArray] = {}
    world_p: dict[int, FloatArray] = {}
    rest: dict[int, FloatArray] = {}
    for j in joints:  # parents first
        node = doc.nodes[j]
        t_rest = np.array(node.translation or [0.0, 0.0, 0.0])
        t = tracks.get((j, "translation"), np.tile(t_rest, (frames, 1)))
        r = _quat(tracks[(j, "rotation")])
        if j in parent_of and parent_of[j] in world_r:
            q = parent_of[j]
            rest[j] = rest[q] + t_rest
            world_p[j] = world_p[q] + np.einsum("fij,fj->fi", world_r[q], t)
            world_r[j] = world_r[q] @ r
        else:
            rest[j], world_p[j], world_r[j] = t_rest, t, r
    return (names, parents, np.array([rest[j] for j in joints]) @ C,
            np.stack([world_p[j] for j in joints], axis=1) @ C)


READERS = {".bvh": (write_bvh, read_bvh), ".glb": (write_glb, read_glb)}


def _check_positions(clip: Motion, names: list[str], world: FloatArray) -> float:
    err = max(float(np.abs(world[:, k] - expected(clip, n)).max()) for k, n in enumerate(names))
    assert err < MM, err
    return err


def _arm_chain(rig: str, side: str) -> tuple[str, str, str]:
    """The rig's bones at the shoulder joint, the elbow and the wrist of one side."""
    if rig == "ue5":
        s = side[0].lower()
        return f"upperarm_{s}", f"lowerarm_{s}", f"hand_{s}"
    prefix = M if rig == "mixamo" else ""
    return prefix + side + "Arm", prefix + side + "ForeArm", prefix + side + "Hand"


def _arms_horizontal(names: list[str], rest: FloatArray, rig: str = "freewalk") -> None:
    """At rest the shoulder joint, elbow and wrist are level and on a line out to each side."""
    k = {n: i for i, n in enumerate(names)}
    for side, sign in (("Left", 1.0), ("Right", -1.0)):
        arm, fore, hand = (rest[k[n]] for n in _arm_chain(rig, side))
        np.testing.assert_allclose([fore[2], hand[2]], [arm[2], arm[2]], atol=1e-6)
        np.testing.assert_allclose([fore[0], hand[0]], [arm[0], arm[0]], atol=1e-6)
        assert sign * (fore[1] - arm[1]) > 0.2 and sign * (hand[1] - fore[1]) > 0.2


@pytest.mark.parametrize("ext", [".bvh", ".glb"])
def test_tpose_rest_with_the_same_animation(clip: Motion, tmp_path: Path, ext: str) -> None:
    write, read = READERS[ext]
    out = write(clip, tmp_path / f"t{ext}", rig=RigOptions(rest="tpose"))
    names, parents, rest, world = read(out)
    assert names == list(JOINTS) and parents == FREEWALK_PARENTS
    _arms_horizontal(names, rest)
    _check_positions(clip, names, world)
    if ext == ".glb":  # the body mesh is in the T-pose too: the hand's part out to the side
        doc = pygltflib.GLTF2().load(str(out))
        prim = doc.meshes[0].primitives[0].attributes
        pos = _acc(doc, prim.POSITION) @ C
        joints = np.frombuffer(doc.binary_blob(), dtype=np.uint8, count=4 * len(pos),
                               offset=doc.bufferViews[doc.accessors[prim.JOINTS_0].bufferView]
                               .byteOffset or 0).reshape(-1, 4)[:, 0]
        hand = pos[joints == names.index("LeftHand")]
        arm = rest[names.index("LeftArm")]
        assert np.abs(hand[:, 2] - arm[2]).max() < 0.05  # level with the shoulder joint
        assert hand[:, 1].min() > rest[names.index("LeftHand")][1] - 0.02
    # the default rest keeps the arms hanging: the wrist well below the shoulder joint
    _, _, rest0, world0 = read(write(clip, tmp_path / f"d{ext}"))
    k = JOINT_INDEX
    assert rest0[k["LeftArm"], 2] - rest0[k["LeftHand"], 2] > 0.5
    np.testing.assert_allclose(world0, world, atol=MM)


@pytest.mark.parametrize("ext, rig", [(".bvh", "mixamo"), (".bvh", "ue5"), (".glb", "mixamo"),
                                      (".glb", "ue5")])
def test_presets_carry_the_walk(clip: Motion, tmp_path: Path, ext: str, rig: str) -> None:
    write, read = READERS[ext]
    names, parents, rest, world = read(write(clip, tmp_path / f"r{ext}",
                                             rig=RigOptions(rig=rig)))
    want = MIXAMO_PARENTS if rig == "mixamo" else UE5_PARENTS
    assert parents == want and len(names) == len(want)
    _check_positions(clip, names, world)
    _arms_horizontal(names, rest, rig)
    if rig == "ue5":
        assert np.abs(world[:, names.index("root"), 2]).max() == 0.0  # on the ground


ROOT_PARENTS = {"Root": None, **FREEWALK_PARENTS, "Hips": "Root"}
POSITIONS = ["Xposition", "Yposition", "Zposition"]
ROTATIONS = ["Yrotation", "Xrotation", "Zrotation"]


@pytest.mark.parametrize("ext", [".bvh", ".glb"])
def test_root_bone_of_the_freewalk_rig(clip: Motion, tmp_path: Path, ext: str) -> None:
    write, read = READERS[ext]
    out = write(clip, tmp_path / f"r{ext}", rig=RigOptions(root_bone=True))
    names, parents, rest, world = read(out)
    assert parents == ROOT_PARENTS and names[0] == "Root"
    np.testing.assert_allclose(rest[names.index("Root")], 0.0, atol=1e-12)
    _check_positions(clip, names, world)
    root, hips = world[:, names.index("Root")], world[:, names.index("Hips")]
    assert np.abs(root[:, 2]).max() == 0.0  # on the ground
    np.testing.assert_allclose(root[:, :2], hips[:, :2], atol=MM)  # under the hips
    assert root[-1, 0] - root[0, 0] > 2.0  # carrying the walk's progression
    if ext == ".bvh":  # the ROOT and the pelvis below it have position channels, no other
        channels = bvh_channels(out)
        assert channels.pop("Root") == channels.pop("Hips") == POSITIONS + ROTATIONS
        assert all(ch == ROTATIONS for ch in channels.values())
        assert len(channels) == len(JOINTS) - 1


def _loop(forward: str, in_place: bool) -> Motion:
    """The loop ``freewalk walk --vr 1.3 --cycle 1 --fps 30`` exports, placed as the command
    line places it."""
    from freewalk.io.placement import placed
    from freewalk.paths import parse_path
    from freewalk.walking.clip import walk_cycles

    m = placed(walk_cycles(1, 30, vr=1.3), parse_path("line"), in_place, forward)
    assert isinstance(m, Motion)
    return m


@pytest.mark.parametrize("rig, forward, extra", [
    ("Root", "+z", ["--root-bone", "--in-place", "--rest", "tpose"]),
    ("root", "-z", ["--rig", "ue5"]),
    ("root", "+x", ["--rig", "ue5", "--in-place", "--rest", "model"])])
def test_root_bone_bvh_combines_like_the_glb(tmp_path: Path, rig: str, forward: str,
                                             extra: list[str]) -> None:
    # --cycle, --in-place, --forward and --rest with a root bone in a .bvh, through the
    # command line, as a .glb takes them: the same bones at the same places in both files
    files = {ext: tmp_path / f"loop{ext}" for ext in (".bvh", ".glb")}
    for out in files.values():
        assert main(["walk", "--vr", "1.3", "--cycle", "1", "--fps", "30", *extra,
                     f"--forward={forward}", "-o", str(out)]) == 0
    in_place = "--in-place" in extra
    loop = _loop(forward, in_place)
    names, parents, rest, world = read_bvh(files[".bvh"])
    g_names, g_parents, g_rest, g_world = read_glb(files[".glb"])
    assert names[0] == rig and parents == g_parents and sorted(names) == sorted(g_names)
    order = [g_names.index(n) for n in names]
    np.testing.assert_allclose(rest, g_rest[order], atol=1e-6)
    np.testing.assert_allclose(world, g_world[:, order], atol=MM)
    _check_positions(loop, names, world)
    if "--rest" not in extra or "tpose" in extra:
        _arms_horizontal(names, rest, "ue5" if rig == "root" else "freewalk")
    root, pelvis = world[:, 0], world[:, 1]
    assert np.abs(root[:, 2]).max() == 0.0
    np.testing.assert_allclose(root[:, :2], pelvis[:, :2], atol=MM)
    walked = root[-1] - root[0]
    if in_place:  # no progression: the root stays at the origin but for the hips' sway
        assert np.abs(root).max() < 0.05 and np.abs(walked).max() < 1e-4
    else:  # the loop's stride along the file's forward axis (-z: freewalk's +y)
        assert walked[1] > 1.0 and abs(walked[0]) < 1e-4
    # the loop closes: first and last poses equal once the root's advance is taken out
    np.testing.assert_allclose(world[-1] - walked, world[0], atol=1e-4)


def test_bad_rig_options_before_anything_is_written(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    bvh = str(tmp_path / "a.bvh")
    for args, words in ((["--rig", "maya"], "--rig"), (["--rest", "apose"], "--rest"),
                        (["--rig", "mixamo", "--root-bone"], "--root-bone"),
                        (["--rest", "tpose", "-o", str(tmp_path / "a.csv")], ".bvh, .glb"),
                        # what no format can do, refused for a .bvh as for a .glb
                        (["--rig", "mixamo", "--root-bone", "-o", bvh],
                         "--root-bone=True is not allowed: expected the freewalk rig (--rig mixamo "
                         "has no root bone)"),
                        (["--rig", "ue5", "--root-bone", "-o", bvh],
                         "--root-bone=True is not allowed: expected the freewalk rig (--rig ue5 "
                         "has its own root)"),
                        (["--root-bone", "-o", str(tmp_path / "a.npz")], ".bvh, .glb or .fbx"),
                        (["--root-bone", "--in-place", "--path", "circle:2", "-o", bvh],
                         "straight path"),
                        (["--rig", "ue5", "--cycle", "1", "--vr", "0:1,1:2", "-o", bvh],
                         "constant --vr"),
                        (["--root-bone", "--cycle", "0", "-o", bvh], "cycles=0"),
                        (["--root-bone", "--forward", "+y", "-o", bvh], "'+x', '+z', '-z'")):
        out = [] if "-o" in args else ["-o", str(tmp_path / "a.glb")]
        assert main(["walk", "--duration", "0.5", *args, *out]) == 2
        assert words in capsys.readouterr().err, args
    assert not list(tmp_path.iterdir())
    with pytest.raises(ParameterError, match="has its own root"):
        write_bvh(walk_clip(0.2, 30), tmp_path / "x.bvh",
                  rig=RigOptions(rig="ue5", root_bone=True))
    with pytest.raises(ParameterError, match="--rig"):
        write_glb(walk_clip(0.2, 30), tmp_path / "x.glb", rig=RigOptions(rig="biped"))
    assert not list(tmp_path.iterdir())


def test_command_line_writes_a_preset(tmp_path: Path) -> None:
    out = tmp_path / "m.bvh"
    assert main(["walk", "--duration", "2", "--fps", "30", "--vr", "1.3", "--rig", "mixamo",
                 "-o", str(out)]) == 0
    names, _, _, world = read_bvh(out)
    _check_positions(walk_clip(2.0, 30, vr=Schedule.constant(1.3)), names, world)


# ------------------------------------------------------------------------------ Blender

BLENDER = r"""
import json, sys
import bpy
files, frames = json.loads(sys.argv[1]), json.loads(sys.argv[2])
out = {}
for path in files:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps = 30
    if path.endswith(".bvh"):
        bpy.ops.import_anim.bvh(filepath=path, frame_start=1, update_scene_fps=True)
        first = 1
    elif path.endswith(".glb"):
        bpy.ops.import_scene.gltf(filepath=path)
        first = 0
    else:
        bpy.ops.import_scene.fbx(filepath=path)
        first = 1
    arm = [o for o in bpy.data.objects if o.type == "ARMATURE"][0]
    got = {"parents": {b.name: (b.parent.name if b.parent else None) for b in arm.data.bones},
           "rest": {b.name: list(arm.matrix_world @ b.head_local) for b in arm.data.bones},
           "heads": {}}
    for f in frames:
        scene.frame_set(first + f)
        got["heads"][str(f)] = {b.name: list(arm.matrix_world @ b.head) for b in arm.pose.bones}
    out[path] = got
print("FREEWALK_JSON " + json.dumps(out))
"""


def _blender_heads(paths: list[Path], frames: list[int]) -> dict[str, Any]:
    """What Blender (a separate process running BLENDER) reads from each file: its bones'
    parents, rest heads and heads at ``frames``, keyed by the file's path."""
    run = subprocess.run([sys.executable, "-c", BLENDER,
                          json.dumps([str(p) for p in paths]), json.dumps(frames)],
                         capture_output=True, text=True, check=False, timeout=900)
    lines = [ln for ln in run.stdout.splitlines() if ln.startswith("FREEWALK_JSON ")]
    assert run.returncode == 0 and lines, run.stderr[-3000:]
    got: dict[str, Any] = json.loads(lines[-1].removeprefix("FREEWALK_JSON "))
    return got


def test_blender_imports_every_rig(clip: Motion, tmp_path: Path) -> None:
    r = subprocess.run([sys.executable, "-c", "import bpy"], capture_output=True, check=False)
    if r.returncode != 0:
        pytest.fail("Blender's Python module is required: pip install 'freewalk[blender]'")
    files = {
        ("freewalk", "tpose.bvh"): write_bvh(clip, tmp_path / "tpose.bvh",
                                             rig=RigOptions(rest="tpose")),
        ("freewalk", "tpose.glb"): write_glb(clip, tmp_path / "tpose.glb",
                                             rig=RigOptions(rest="tpose")),
        ("mixamo", "mixamo.bvh"): write_bvh(clip, tmp_path / "mixamo.bvh",
                                            rig=RigOptions(rig="mixamo")),
        ("mixamo", "mixamo.fbx"): write_fbx(clip, tmp_path / "mixamo.fbx",
                                            rig=RigOptions(rig="mixamo")),
        ("ue5", "ue5.glb"): write_glb(clip, tmp_path / "ue5.glb", rig=RigOptions(rig="ue5")),
        ("ue5", "ue5.fbx"): write_fbx(clip, tmp_path / "ue5.fbx", rig=RigOptions(rig="ue5")),
    }
    frames = list(range(clip.frames))
    got = _blender_heads(list(files.values()), frames)
    for (rig, _), path in files.items():
        res = got[str(path)]
        want = {"freewalk": FREEWALK_PARENTS, "mixamo": MIXAMO_PARENTS, "ue5": UE5_PARENTS}[rig]
        assert res["parents"] == want, path.name
        names = list(want)
        _arms_horizontal(names, np.array([res["rest"][n] for n in names]), rig)  # T-poses
        heads = {n: np.array([res["heads"][str(f)][n] for f in frames]) for n in want}
        err = max(float(np.abs(heads[n] - expected(clip, n)).max()) for n in want)
        assert err < MM, (path.name, err)
        print(f"blender {path.name}: largest bone error {err * 1000:.4f} mm")
        # the feet during support: planted where freewalk puts them
        for name, leg in zip(FEET[rig], (0, 1), strict=True):
            stance = clip.pose.support[:, leg]
            assert stance.sum() > 10
            drift = np.abs(heads[name][stance] - expected(clip, name)[stance]).max()
            assert drift < MM, (path.name, name, drift)


def test_blender_imports_a_root_bone_bvh(clip: Motion, tmp_path: Path) -> None:
    # Blender's BVH importer takes the position channels of the pelvis below the ROOT: the
    # root at the top, the pelvis under it, every bone head on freewalk's joint, the root on
    # the ground under the hips; in place (a loop facing +Z) the root does not travel
    r = subprocess.run([sys.executable, "-c", "import bpy"], capture_output=True, check=False)
    if r.returncode != 0:
        pytest.fail("Blender's Python module is required: pip install 'freewalk[blender]'")
    loop = _loop("+z", in_place=True)
    cases = {
        "ue5.bvh": (clip, RigOptions(rig="ue5"), UE5_PARENTS),
        "root.bvh": (clip, RigOptions(root_bone=True), ROOT_PARENTS),
        "still.bvh": (loop, RigOptions(root_bone=True, rest="tpose"), ROOT_PARENTS),
    }
    paths = {name: write_bvh(m, tmp_path / name, rig=rig) for name, (m, rig, _) in cases.items()}
    frames = [0, 4, 9, 13, 18, 22, loop.frames - 1]
    got = _blender_heads(list(paths.values()), frames)
    for name, (m, _, want) in cases.items():
        res = got[str(paths[name])]
        assert res["parents"] == want, name
        heads = {n: np.array([res["heads"][str(f)][n] for f in frames]) for n in want}
        err = max(float(np.abs(heads[n] - expected(m, n)[frames]).max()) for n in want)
        assert err < MM, (name, err)
        print(f"blender {name}: largest bone error {err * 1000:.4f} mm")
        root, pelvis = (heads[n] for n in (("root", "pelvis") if "root" in want else
                                           ("Root", "Hips")))
        assert np.abs(root[:, 2]).max() < 1e-6  # on the ground (Blender's float32)
        np.testing.assert_allclose(root[:, :2], pelvis[:, :2], atol=MM)  # under the hips
        if m is loop:  # in place: no progression, the root within the hips' sway of 0
            assert np.abs(root).max() < 0.05
        else:
            assert root[-1, 0] - root[0, 0] > 0.5


@pytest.mark.parametrize("ext, rig", [
    (".bvh", RigOptions(rig="mixamo")), (".glb", RigOptions(rig="mixamo")),
    (".bvh", RigOptions(rig="ue5")), (".bvh", RigOptions(root_bone=True, rest="tpose"))])
def test_streamed_rig_export_is_the_same_file(tmp_path: Path, ext: str, rig: RigOptions,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    # a stream of chunks (16 frames) is retargeted chunk by chunk: the bytes of the clip in
    # memory (a root bone's and the pelvis's position channels too)
    write, read = READERS[ext]
    vr = Schedule.constant(1.2)
    whole = write(walk_clip(1.5, 30, vr=vr), tmp_path / f"whole{ext}", rig=rig)
    for module in (clip_module, bvh_module, gltf_module):
        monkeypatch.setattr(module, "CHUNK_FRAMES", 16)
    streamed = write(walk_chunks(1.5, 30, vr=vr), tmp_path / f"chunks{ext}", rig=rig)
    assert whole.read_bytes() == streamed.read_bytes()
    want = {"mixamo": MIXAMO_PARENTS, "ue5": UE5_PARENTS, "freewalk": ROOT_PARENTS}[rig.rig]
    assert read(streamed)[1] == want
