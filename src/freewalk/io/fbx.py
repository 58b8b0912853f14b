"""FBX export through Blender's own exporter (the optional extra ``freewalk[fbx]``: Blender's
Python module ``bpy``).

FBX is a closed format with no well-kept Python writer outside Blender, so freewalk does not
write it itself: the clip goes to a GLB (:func:`freewalk.io.gltf.write_glb`, streamed), and a
Blender process imports that GLB and writes the FBX with ``bpy.ops.export_scene.fbx`` (the
armature with its bones, the 21 joints or those of a rig preset, the skinned body and the
baked action, at the clip's frame rate and frame range, Y up and -Z forward as Blender writes
FBX by default). Blender runs in a
subprocess: ``bpy`` is a large module that keeps global state, and a failure there must not
take the caller down. The FBX is written to a part file and renamed (no partial file).
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import tempfile
from pathlib import Path

from freewalk.errors import OutputError
from freewalk.io.atomic import atomic_output, check_output, check_termination
from freewalk.io.gltf import write_glb
from freewalk.io.rigs import RigOptions, check_rig_options
from freewalk.walking.clip import ClipStream, Motion, Progress

EXTRA = "freewalk[fbx]"
"""The optional dependency group that brings Blender's Python module."""
TIMEOUT = 3600.0
"""Longest a Blender conversion may take, seconds."""

CONVERT = r"""
import sys
import bpy
glb, fbx, fps = sys.argv[1], sys.argv[2], float(sys.argv[3])
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = round(fps)
scene.render.fps_base = round(fps) / fps
bpy.ops.import_scene.gltf(filepath=glb)
first, last = bpy.data.actions["walk"].frame_range
scene.frame_start, scene.frame_end = int(first), int(round(last))
bpy.ops.export_scene.fbx(filepath=fbx, check_existing=False, use_selection=False,
                         add_leaf_bones=False, bake_anim=True, bake_anim_use_all_actions=False,
                         bake_anim_use_nla_strips=False, bake_anim_simplify_factor=0.0)
print("FREEWALK_FBX_DONE")
"""


def check_fbx_support() -> None:
    """OutputError, naming the extra, when Blender's Python module is not installed."""
    if importlib.util.find_spec("bpy") is None:
        raise OutputError(f"writing .fbx needs Blender's Python module (bpy): "
                          f"pip install '{EXTRA}'")


def write_fbx(clip: Motion | ClipStream, path: str | Path,
              progress: Progress | None = None, rig: RigOptions | None = None) -> Path:
    """Write ``clip`` to ``path`` (.fbx) through Blender (see the module docstring). The
    output, the rig options and Blender's module are checked before any work; ``progress``
    and ``rig`` (:mod:`freewalk.io.rigs`) are passed to the GLB writer. Returns the path
    written."""
    target = check_output(path, (".fbx",))
    check_rig_options(rig or RigOptions(), target.suffix)
    check_fbx_support()
    with tempfile.TemporaryDirectory(prefix="freewalk-fbx-") as work:
        glb = write_glb(clip, Path(work) / "walk.glb", progress=progress, rig=rig)
        check_termination()
        with atomic_output(target) as tmp:
            done = subprocess.run([sys.executable, "-c", CONVERT, str(glb), str(tmp),
                                   repr(float(clip.fps))],
                                  capture_output=True, text=True, check=False, timeout=TIMEOUT)
            if done.returncode != 0 or "FREEWALK_FBX_DONE" not in done.stdout:
                last = (done.stderr.strip().splitlines() or ["no message"])[-1]
                raise OutputError(f"output={str(path)!r}: Blender could not write the FBX "
                                  f"({last})")
    return target
