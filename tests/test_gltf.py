"""The .glb export: Khronos validator, Blender's importer, and an independent FK read-back.

The validator (npm ``gltf-validator``, run with node) and Blender (``bpy``, the ``blender``
optional group) are required clients: when missing, the tests fail and say how to install
them."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pygltflib
import pytest
from numpy.typing import NDArray

from freewalk.checks import FloatArray
from freewalk.errors import OutputError
from freewalk.io import gltf as gltf_mod
from freewalk.io.gltf import write_glb
from freewalk.io.rigs import RigOptions
from freewalk.model.skeleton import JOINT_INDEX, JOINTS, PARENTS
from freewalk.paths import Path as WalkPath
from freewalk.walking.clip import Motion, walk_clip
from freewalk.walking.schedule import Schedule, parse_schedule

ROOT = Path(__file__).resolve().parents[1]
VALIDATE_JS = ROOT / "tests" / "js" / "validate_gltf.mjs"


@pytest.fixture(scope="module")
def motion() -> Motion:
    # A speed change and a turning path: the root rotates and translates in every axis.
    return walk_clip(2.5, 60, vr=parse_schedule("0:1.0,2.5:1.6"), path=WalkPath.circle(4.0),
                     height=1.68)


@pytest.fixture(scope="module")
def glb(motion: Motion, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_glb(motion, tmp_path_factory.mktemp("glb") / "walk.glb")


# ----------------------------------------------------------------------------- validator


def _node() -> str:
    node = shutil.which("node")
    if node is None:
        pytest.fail("node is required for the glTF validator test: install Node.js (>= 18)")
    if not (ROOT / "node_modules" / "gltf-validator").is_dir():
        pytest.fail("npm package gltf-validator missing: run `npm install` in the repository "
                    "root (it is in package.json)")
    return node


def validate(path: Path) -> dict[str, Any]:
    report: dict[str, Any] = validate_all([path])[0]
    return report


def validate_all(paths: list[Path]) -> list[dict[str, Any]]:
    """The validator's report of each file, from one node process (the validator loads once)."""
    r = subprocess.run([_node(), str(VALIDATE_JS), *map(str, paths)], capture_output=True,
                       text=True, cwd=ROOT, check=False, timeout=300)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    reports: list[dict[str, Any]] = out if len(paths) > 1 else [out]
    assert [rep["uri"] for rep in reports] == [p.name for p in paths]  # in the order given
    return reports


RIGS = {"tpose": RigOptions(rest="tpose"), "mixamo": RigOptions(rig="mixamo"),
        "ue5": RigOptions(rig="ue5"), "root-bone": RigOptions(root_bone=True)}


@pytest.fixture(scope="module")
def reports(motion: Motion, glb: Path, tmp_path_factory: pytest.TempPathFactory
            ) -> dict[str, tuple[Path, dict[str, Any]]]:
    """Each validator test's file and its report: the module's clip (``walk``), a one-frame
    clip and the clip on each rig of :data:`RIGS`, validated in one node process."""
    folder = tmp_path_factory.mktemp("validated")
    one = walk_clip(1.0 / 60.0, 60, vr=Schedule.constant(1.0))
    files = {"walk": glb, "one": write_glb(one, folder / "one.glb")}
    files |= {name: write_glb(motion, folder / f"{name}.glb", rig=rig)
              for name, rig in RIGS.items()}
    return dict(zip(files, zip(files.values(), validate_all(list(files.values())),
                               strict=True), strict=True))


def test_validator_clean(reports: dict[str, tuple[Path, dict[str, Any]]]) -> None:
    report = reports["walk"][1]
    issues = report["issues"]
    assert isinstance(issues, dict)
    shown = json.dumps(issues["messages"][:20], indent=1)
    assert issues["numErrors"] == 0, shown
    assert issues["numWarnings"] == 0, shown
    assert issues["numInfos"] == 0, shown
    info = report["info"]
    assert isinstance(info, dict)
    assert info["hasSkins"] is True
    assert info["animationCount"] == 1
    assert 300 <= info["totalVertexCount"] <= 5000


def test_validator_one_frame(reports: dict[str, tuple[Path, dict[str, Any]]]) -> None:
    report = reports["one"][1]
    issues = report["issues"]
    assert isinstance(issues, dict)
    assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, issues["messages"]


@pytest.mark.parametrize("name", list(RIGS))
def test_validator_clean_for_every_rig(reports: dict[str, tuple[Path, dict[str, Any]]],
                                       name: str) -> None:
    # issue 13: the rig presets, the T-pose and the root bone are valid glTF too (the
    # positions they give are checked in tests/test_rigs.py and tests/test_godot.py)
    path, report = reports[name]
    rig = RIGS[name]
    issues = report["issues"]
    assert isinstance(issues, dict)
    shown = json.dumps(issues["messages"][:20], indent=1)
    assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, shown
    assert issues["numInfos"] == 0, shown
    # every bone has a body part on it but the extra bones (held at rest) and the root bone
    doc = pygltflib.GLTF2().load(str(path))
    joints = _read(doc, doc.meshes[0].primitives[0].attributes.JOINTS_0)[:, 0]
    names = [doc.nodes[j].name for j in doc.skins[0].joints]
    bare = {names[k] for k in set(range(len(names))) - set(np.unique(joints).tolist())}
    assert bare == {"tpose": set(), "mixamo": {"mixamorig:Spine1"}, "ue5": {"root", "spine_03"},
                    "root-bone": {"Root"}}[
        "tpose" if rig.rest == "tpose" else rig.rig if rig.rig != "freewalk" else "root-bone"]


# ------------------------------------------------------------------------------- Blender

BLENDER_SCRIPT = r"""
import json, sys
import bpy
path, fps, frames, bones = sys.argv[1], float(sys.argv[2]), json.loads(sys.argv[3]), \
    json.loads(sys.argv[4])
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = round(fps)
scene.render.fps_base = round(fps) / fps
bpy.ops.import_scene.gltf(filepath=path)
arms = [o for o in bpy.data.objects if o.type == "ARMATURE"]
meshes = [o for o in scene.objects if o.type == "MESH"]
arm = arms[0]
out = {
    "armatures": len(arms),
    "bones": [b.name for b in arm.data.bones],
    "actions": {a.name: list(a.frame_range) for a in bpy.data.actions},
    "skinned": [m.name for m in meshes
                if any(md.type == "ARMATURE" and md.object == arm for md in m.modifiers)],
    "vertex_groups": {m.name: len(m.vertex_groups) for m in meshes},
    "heads": {},
}
for f in frames:
    scene.frame_set(f)
    out["heads"][str(f)] = {b: list(arm.matrix_world @ arm.pose.bones[b].head) for b in bones}
print("FREEWALK_JSON " + json.dumps(out))
"""


def _blender_available() -> None:
    r = subprocess.run([sys.executable, "-c", "import bpy"], capture_output=True, text=True,
                       check=False, timeout=300)
    if r.returncode != 0:
        pytest.fail("Blender's Python module is required for this test: "
                    f"`{sys.executable} -m pip install bpy==5.0.1` (optional group "
                    f"'blender' of pyproject.toml); import bpy failed: "
                    f"{(r.stderr.strip().splitlines() or ['?'])[-1]}")


def test_blender_import(motion: Motion, glb: Path) -> None:
    _blender_available()
    frames = [0, 1, 47, 101, motion.frames - 1]
    bones = ["Hips", "Head", "LeftFoot", "RightHand", "RightToeBase"]
    r = subprocess.run(
        [sys.executable, "-c", BLENDER_SCRIPT, str(glb), repr(motion.fps), json.dumps(frames),
         json.dumps(bones)],
        capture_output=True, text=True, check=False, timeout=600,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    line = [ln for ln in r.stdout.splitlines() if ln.startswith("FREEWALK_JSON ")]
    assert line, r.stdout[-3000:] + r.stderr[-3000:]
    out = json.loads(line[-1].removeprefix("FREEWALK_JSON "))
    assert out["armatures"] == 1
    assert sorted(out["bones"]) == sorted(JOINTS)
    assert len(out["bones"]) == 21
    # Blender keys the clip at frame = time * fps: frames 0 .. F-1.
    assert out["actions"]["walk"] == [0.0, float(motion.frames - 1)]
    assert out["skinned"] == ["Body"]
    assert out["vertex_groups"]["Body"] == 21
    for f in frames:
        for b in bones:
            got = np.array(out["heads"][str(f)][b])
            want = motion.positions[f, JOINT_INDEX[b]]
            # The importer turns glTF's y-up into Blender's z-up: Blender world = freewalk's.
            assert np.allclose(got, want, atol=1e-3), (f, b, got, want)


# ------------------------------------------------------------------- pure-python read-back


def _read(doc: pygltflib.GLTF2, index: int) -> NDArray[Any]:
    acc = doc.accessors[index]
    view = doc.bufferViews[acc.bufferView]
    dtype = {pygltflib.FLOAT: np.float32, pygltflib.UNSIGNED_BYTE: np.uint8,
             pygltflib.UNSIGNED_SHORT: np.uint16}[acc.componentType]
    width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4, "MAT4": 16}[acc.type]
    blob = doc.binary_blob()
    start = (view.byteOffset or 0) + (acc.byteOffset or 0)
    data = np.frombuffer(blob, dtype=np.dtype(dtype).newbyteorder("<"),
                         count=acc.count * width, offset=start)
    return data.reshape(acc.count, width) if width > 1 else data


def _quat_matrix(q: FloatArray) -> FloatArray:
    x, y, z, w = (q[..., i].astype(np.float64) for i in range(4))
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def test_structure(glb: Path) -> None:
    doc = pygltflib.GLTF2().load(str(glb))
    assert doc.asset.version == "2.0"
    names = [n.name for n in doc.nodes]
    assert names[:21] == list(JOINTS)
    for j, p in enumerate(PARENTS):
        if p >= 0:
            assert j in doc.nodes[p].children
    scene = doc.scenes[doc.scene]
    body = [i for i, n in enumerate(doc.nodes) if n.mesh is not None]
    assert len(body) == 1 and body[0] in scene.nodes and 0 in scene.nodes
    skin = doc.skins[doc.nodes[body[0]].skin]
    assert skin.joints == list(range(21)) and skin.skeleton == 0
    prim = doc.meshes[0].primitives[0]
    assert doc.accessors[prim.attributes.JOINTS_0].componentType == pygltflib.UNSIGNED_BYTE
    weights = _read(doc, prim.attributes.WEIGHTS_0)
    assert np.allclose(weights.sum(axis=1), 1.0)
    normals = _read(doc, prim.attributes.NORMAL)
    assert np.allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-6)
    joints = _read(doc, prim.attributes.JOINTS_0)
    assert set(np.unique(joints[:, 0])) == set(range(21))  # every bone has a body part
    # Inverse bind matrices undo the rest pose: IBM @ rest world position = origin.
    ibm = _read(doc, skin.inverseBindMatrices).reshape(21, 4, 4).transpose(0, 2, 1)
    rest = np.zeros((21, 3))
    for j, n in enumerate(doc.nodes[:21]):
        t = np.array(n.translation or [0.0, 0.0, 0.0])
        rest[j] = t if PARENTS[j] < 0 else rest[PARENTS[j]] + t
    assert np.allclose(ibm[:, :3, 3], -rest, atol=1e-6)
    # At rest the figure stands on the floor (glTF y = 0), upright along +y.
    pos = _read(doc, prim.attributes.POSITION)
    assert abs(float(pos[:, 1].min())) < 0.01
    assert pos[:, 1].max() == pytest.approx(1.68, abs=0.02)


def test_animation_reproduces_positions(motion: Motion, glb: Path) -> None:
    doc = pygltflib.GLTF2().load(str(glb))
    anim = doc.animations[0]
    assert len(anim.channels) == 22
    times = None
    rot: dict[int, FloatArray] = {}
    root_t = None
    for ch in anim.channels:
        s = anim.samplers[ch.sampler]
        assert s.interpolation == "LINEAR"
        t = _read(doc, s.input)
        acc = doc.accessors[s.input]
        assert acc.min == [float(t.min())] and acc.max == [float(t.max())]
        times = t if times is None else times
        assert np.array_equal(t, times)
        out = _read(doc, s.output).astype(np.float64)
        if ch.target.path == "rotation":
            rot[ch.target.node] = out
        else:
            assert ch.target.path == "translation" and ch.target.node == 0
            root_t = out
    assert times is not None and root_t is not None and sorted(rot) == list(range(21))
    assert np.allclose(times, motion.times, atol=1e-6)
    q = np.stack([rot[j] for j in range(21)], axis=1)  # (F, 21, 4)
    assert np.allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-6)
    assert np.all(np.sum(q[1:] * q[:-1], axis=-1) >= 0.0)  # sign continuity
    # Independent FK in glTF's frame, then back to freewalk's: (x, y, z)_gltf -> (x, -z, y).
    frames = motion.frames
    world_r = np.empty((frames, 21, 3, 3))
    world_p = np.empty((frames, 21, 3))
    local_r = _quat_matrix(q)
    for j in range(21):
        p = PARENTS[j]
        if p < 0:
            world_r[:, j] = local_r[:, j]
            world_p[:, j] = root_t
        else:
            t = np.array(doc.nodes[j].translation or [0.0, 0.0, 0.0])
            world_r[:, j] = world_r[:, p] @ local_r[:, j]
            world_p[:, j] = world_p[:, p] + world_r[:, p] @ t
    back = np.stack([world_p[..., 0], -world_p[..., 2], world_p[..., 1]], axis=-1)
    assert np.abs(back - motion.positions).max() < 2e-5


def test_progress(motion: Motion, tmp_path: Path) -> None:
    calls: list[tuple[int, int]] = []
    write_glb(motion, tmp_path / "p.glb", progress=lambda d, n: calls.append((d, n)))
    assert calls and calls[-1] == (motion.frames, motion.frames)


def test_bad_output(motion: Motion, tmp_path: Path) -> None:
    with pytest.raises(OutputError, match="extension"):
        write_glb(motion, tmp_path / "walk.gltf")
    with pytest.raises(OutputError, match="does not exist"):
        write_glb(motion, tmp_path / "missing" / "walk.glb")
    (tmp_path / "dir.glb").mkdir()
    with pytest.raises(OutputError, match="folder"):
        write_glb(motion, tmp_path / "dir.glb")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dir.glb"]


def test_failure_leaves_no_file(motion: Motion, tmp_path: Path,
                                monkeypatch: pytest.MonkeyPatch) -> None:
    def broken(fh: Any, *args: object) -> None:
        fh.write(b"partial frames")
        raise OSError("disk full")

    monkeypatch.setattr(gltf_mod, "_stream_animation", broken)
    with pytest.raises(OutputError, match=r"writing failed \(disk full\)"):
        write_glb(motion, tmp_path / "walk.glb")
    assert list(tmp_path.iterdir()) == []


BLENDER_RANGE = r"""
import json, sys
import bpy
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
before = [scene.frame_start, scene.frame_end]
scene.render.fps = int(sys.argv[2])
bpy.ops.import_scene.gltf(filepath=sys.argv[1])
imported = [scene.frame_start, scene.frame_end]
first, last = bpy.data.actions["walk"].frame_range
scene.frame_start, scene.frame_end = int(first), int(round(last))
print("FREEWALK_JSON " + json.dumps({"before": before, "imported": imported,
                                     "after": [scene.frame_start, scene.frame_end]}))
"""


def test_blender_frame_range_after_import(tmp_path: Path) -> None:
    # issue 13: Blender imported a 600-frame GLB with the scene range left at 1-250;
    # docs/export_gltf.md says why (glTF has no frame range) and gives this snippet
    _blender_available()
    clip = walk_clip(10.0, 60, vr=Schedule.constant(1.2), constraint=0)
    path = write_glb(clip, tmp_path / "w.glb")
    r = subprocess.run([sys.executable, "-c", BLENDER_RANGE, str(path), "60"],
                       capture_output=True, text=True, check=False, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    out = json.loads([ln for ln in r.stdout.splitlines()
                      if ln.startswith("FREEWALK_JSON ")][0].split(" ", 1)[1])
    assert out["imported"] == out["before"] == [1, 250]  # the importer leaves the range
    assert out["after"] == [0, clip.frames - 1]


def _hips_translation(path: Path) -> FloatArray:
    doc = pygltflib.GLTF2().load(str(path))
    anim = doc.animations[0]
    ch = next(c for c in anim.channels if c.target.path == "translation")
    return _read(doc, anim.samplers[ch.sampler].output).astype(np.float64)


def test_forward_and_in_place_in_the_file(tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    # issue 13: glTF's convention is +Z forward (the export faced +X), and engines want
    # cycles in place; both through `freewalk walk`, read back from the files
    from freewalk.cli import main

    outs = {}
    for name, extra in (("x", []), ("z", ["--forward", "+z"]), ("still", ["--in-place"])):
        outs[name] = tmp_path / f"{name}.glb"
        assert main(["walk", "--vr", "1.2", "--duration", "4", "--constraint", "0",
                     "-o", str(outs[name]), *extra]) == 0
    x, z, still = (_hips_translation(outs[k]) for k in ("x", "z", "still"))
    walked = x[-1] - x[0]
    assert walked[0] > 3.0 and abs(walked[2]) < 0.05  # along +X
    walked_z = z[-1] - z[0]
    assert walked_z[2] == pytest.approx(walked[0], abs=1e-4) and abs(walked_z[0]) < 0.05
    np.testing.assert_allclose(z[:, 1], x[:, 1], atol=1e-6)  # heights unchanged
    # in place: the progression is gone, the sway and bounce stay
    assert np.ptp(still[:, 0]) < 0.1 and np.ptp(still[:, 2]) == pytest.approx(
        np.ptp(x[:, 2]), abs=1e-4)
    np.testing.assert_allclose(still[:, 1], x[:, 1], atol=1e-6)
    for bad, words in ((["--path", "circle:2", "--in-place"], "straight path"),
                       (["--forward", "+y"], "'+x', '+z', '-z'")):
        assert main(["walk", *bad, "-o", str(tmp_path / "c.glb")]) == 2
        assert words in capsys.readouterr().err
    assert main(["walk", "--forward", "+z", "-o", str(tmp_path / "c.csv")]) == 2
    assert "a .csv holds freewalk's own Z-up world" in capsys.readouterr().err
    assert not list(tmp_path.glob("c.*"))
