"""Keyframes on the designer's timeline (issue 13): values keyed with the controls' Key buttons
at the head's time, shown per parameter, moved, deleted, undone; the keyed timeline saved as a
take and rendered by the library.

The poses the page shows are checked against :func:`freewalk.walking.take.render_take` of the
take the page saves, run here apart from the server; the saved keys against what the test
keyed (times and values it chose). The page runs in headless Debian chromium through
Playwright (tests/browser.py)."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from freewalk.checks import FloatArray

pytest.importorskip("fastapi", reason="the designer extra is not installed")

from browser import designer_page  # noqa: E402

from freewalk.cli import main  # noqa: E402
from freewalk.designer.server import ThreadedServer  # noqa: E402
from freewalk.model.skeleton import JOINTS, PARENTS  # noqa: E402
from freewalk.walking.clip import Motion  # noqa: E402
from freewalk.walking.take import Take, parse_take, render_take, take_from_dict  # noqa: E402

FPS = 60.0
SENT_ROUNDING = 0.5e-4
"""The page gets positions rounded to 0.1 mm (half of it either way)."""
ROOT = Path(__file__).resolve().parents[1]
SECONDS = 3.0
"""The new takes' length (short: every edit is rendered again)."""


@pytest.fixture(scope="module")
def server() -> Iterator[ThreadedServer]:
    with ThreadedServer() as srv:
        yield srv


@pytest.fixture(scope="module")
def page(server: ThreadedServer) -> Iterator[Any]:
    with designer_page(server.url, "window.freewalk && window.freewalk.ready && "
                       "window.freewalk.frame", console_errors=True) as pg:
        yield pg


def rendered(page: Any) -> None:
    """Wait until the take on the timeline is rendered (no edit waiting for its frames)."""
    page.wait_for_function("window.freewalk.timeline.active && !window.freewalk.timeline.stale"
                           " && !window.freewalk.timeline.rendering", timeout=60_000)


def new_take(page: Any, seconds: float = SECONDS) -> None:
    page.fill("#tl-new-s", str(seconds))
    page.click("#tl-new")
    page.wait_for_function(f"window.freewalk.timeline.active && "
                           f"window.freewalk.timeline.duration === {seconds}", timeout=60_000)
    rendered(page)
    assert page.evaluate("window.freewalk.timeline.take.keys.length") == 0


def set_slider(page: Any, sel: str, value: float) -> None:
    page.eval_on_selector(sel, f"e => {{ e.value = {value}; "
                          "e.dispatchEvent(new Event('input')); }")


def key(page: Any, param: str, at: float) -> None:
    """Put the head at ``at`` and press the Key button of ``param``."""
    page.evaluate(f"window.freewalk.timeline.seek({at})")
    sel = f"button.key-btn[data-param='{param}']"
    page.eval_on_selector(sel, "e => { const d = e.closest('details'); if (d) d.open = true; }")
    page.click(sel)
    rendered(page)


def saved(page: Any) -> Take:
    with page.expect_download() as dl:
        page.click("#tl-save")
    return parse_take(Path(dl.value.path()).read_text())


def shown_at(page: Any, t: float) -> dict[str, Any]:
    page.evaluate(f"window.freewalk.timeline.seek({t})")
    page.wait_for_function("window.freewalk.shown && window.freewalk.shown.index === "
                           "Math.round(window.freewalk.timeline.t * 60) - 1")
    got: dict[str, Any] = page.evaluate("({...window.freewalk.shown, jointList: null})")
    return got


def pose(shown: dict[str, Any], motion: Motion) -> FloatArray:
    return np.array([shown["joints"][n] for n in motion.joints])


def lanes(page: Any) -> dict[str, list[float]]:
    """Each lane's parameter and the times of its diamonds (from their place on the strip)."""
    got: dict[str, list[float]] = page.evaluate("""() => {
      const tl = window.freewalk.timeline; const out = {};
      for (const lane of document.querySelectorAll('#tl-lanes .tl-lane')) {
        out[lane.dataset.param] = [...lane.querySelectorAll('.kf')].map(
          (d) => tl.tOf(parseFloat(d.style.left)));
      }
      return out; }""")
    return got


def test_a_keyed_personification_value(page: Any, tmp_path: Path) -> None:
    new_take(page)
    plain = {t: shown_at(page, t) for t in (1.5, 2.7)}  # the take before it is keyed
    assert page.is_enabled("button.key-btn[data-param='knee_flexion.alpha']")
    set_slider(page, "#p-knee_flexion-alpha-0", 1.6)
    key(page, "knee_flexion.alpha", 1.0)
    set_slider(page, "#p-knee_flexion-alpha-0", 0.5)
    key(page, "knee_flexion.alpha", 2.0)
    # one lane, two diamonds where they were keyed
    got = lanes(page)
    assert list(got) == ["knee_flexion.alpha"]
    assert got["knee_flexion.alpha"] == pytest.approx([1.0, 2.0], abs=0.02)
    take = saved(page)
    assert take.duration == SECONDS
    assert [k.t for k in take.keys] == pytest.approx([1.0, 2.0], abs=1e-6)
    assert [k.message for k in take.keys] == [
        {"type": "set", "params": {"trajectories": {"knee_flexion": {"alpha": [a, a]}}}}
        for a in (1.6, 0.5)]
    # the page's pose between the keys and after them is the library's for the saved take
    reference = render_take(take, FPS)
    # the saved take is the walk: `freewalk walk --take` renders the same frames
    (tmp_path / "keyed.json").write_text(json.dumps(take.to_dict()))
    assert main(["walk", "--fps", "60", "--take", str(tmp_path / "keyed.json"), "-o",
                 str(tmp_path / "keyed.npz")]) == 0
    with np.load(tmp_path / "keyed.npz") as cli:
        assert cli["positions"].shape == reference.positions.shape
        # (the NPZ holds float32: half a unit in the last place at a few metres)
        assert np.abs(cli["positions"] - reference.positions).max() < 1e-6
    for t in (1.5, 2.7):
        shown = shown_at(page, t)
        k = shown["index"]
        assert shown["t"] == pytest.approx(reference.times[k], abs=1e-6)
        assert np.abs(pose(shown, reference) - reference.positions[k]).max() \
            <= SENT_ROUNDING + 1e-9
        # (and the keys changed it: the knee bends otherwise than unkeyed)
        assert plain[t]["index"] == k
        assert np.abs(pose(shown, reference) - pose(plain[t], reference)).max() > 0.005


def diamond(page: Any, param: str, index: int) -> Any:
    return page.locator(f"#tl-lanes .tl-lane[data-param='{param}'] .kf").nth(index)


def test_keys_move_delete_undo_and_redo(page: Any) -> None:
    # (the take of the test above: knee flexion alpha keyed at 1.0 and 2.0 s)
    assert page.evaluate("window.freewalk.timeline.take.keys.map((k) => k.t)") == \
        pytest.approx([1.0, 2.0], abs=1e-6)
    # drag the second key to 2.5 s
    box = diamond(page, "knee_flexion.alpha", 1).bounding_box()
    x0, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    x1 = page.evaluate("window.freewalk.timeline.clientX(2.5)")
    page.mouse.move(x0, y)
    page.mouse.down()
    page.mouse.move((x0 + x1) / 2, y)
    page.mouse.move(x1, y)
    page.mouse.up()
    rendered(page)
    px = SECONDS / page.locator("#tl-strip").bounding_box()["width"]
    moved = [k.t for k in saved(page).keys]
    assert moved[0] == pytest.approx(1.0, abs=1e-6)
    assert moved[1] == pytest.approx(2.5, abs=2 * px + 1 / FPS)
    # the first key's time field: to 0.5 s
    diamond(page, "knee_flexion.alpha", 0).click()
    page.wait_for_selector("#tl-keyedit:not([hidden])")
    assert "knee flexion alpha = [1.6, 1.6]" in page.inner_text("#tl-keyedit")
    page.fill("#tl-keyedit-t", "0.5")
    page.press("#tl-keyedit-t", "Enter")
    rendered(page)
    assert [k.t for k in saved(page).keys] == pytest.approx([0.5, moved[1]], abs=1e-6)
    # delete the key at 0.5 s (it is the first in time)
    diamond(page, "knee_flexion.alpha", 0).click()
    page.click("#tl-keyedit-delete")
    rendered(page)
    after = saved(page)
    assert [k.t for k in after.keys] == pytest.approx([moved[1]], abs=1e-6)
    assert after.keys[0].message["params"]["trajectories"]["knee_flexion"]["alpha"] == [0.5, 0.5]
    # undo (the button, then Ctrl+Z) back through the delete and the time field; redo once
    page.click("#undo")
    rendered(page)
    assert [k.t for k in saved(page).keys] == pytest.approx([0.5, moved[1]], abs=1e-6)
    page.locator("#tl-strip").focus()
    page.keyboard.press("Control+z")
    rendered(page)
    assert [k.t for k in saved(page).keys] == pytest.approx(moved, abs=1e-6)
    page.keyboard.press("Control+Shift+z")
    rendered(page)
    assert [k.t for k in saved(page).keys] == pytest.approx([0.5, moved[1]], abs=1e-6)


def test_a_style_blend_keyed_on_the_timeline(page: Any) -> None:
    new_take(page)
    plain = {t: shown_at(page, t) for t in (1.1, 1.4, 2.9)}  # neutral, the take unkeyed
    page.select_option("#style-select", "tired")
    key(page, "style", 1.0)
    assert list(lanes(page)) == ["style"]
    take = saved(page)
    assert [(k.t, k.message) for k in take.keys] == [(1.0, {"type": "style", "name": "tired"})]
    reference = render_take(take, FPS)
    tired = render_take(take_from_dict({**take.to_dict(), "keys": [
        {"t": 0.0, "message": {"type": "style", "name": "tired"}}]}), FPS)
    to_tired, to_neutral = [], []

    def body(p: FloatArray) -> FloatArray:  # the posture: the joints about the hips
        about_hips: FloatArray = p - p[0]
        return about_hips

    for t in (1.1, 1.4, 2.9):
        shown = shown_at(page, t)
        k = shown["index"]
        got = pose(shown, reference)
        assert np.abs(got - reference.positions[k]).max() <= SENT_ROUNDING + 1e-9
        to_tired.append(np.abs(body(got) - body(tired.positions[k])).max())
        to_neutral.append(np.abs(body(got) - body(pose(plain[t], reference))).max())
    # a blend: from the neutral posture towards the tired one over the personification's
    # response, not a jump at the key
    assert to_tired[0] > to_tired[1] > to_tired[2]
    assert to_neutral[0] < to_neutral[1] and to_neutral[0] < to_neutral[2]
    assert to_tired[0] > 0.02 and to_neutral[0] > 0.005 and to_tired[2] < 0.01


# -- a recording exported, opened by Blender and by the Khronos validator -----------------------

BLENDER_SCRIPT = r"""
import json, sys
import bpy
bvh, glb, fps, frames = sys.argv[1], sys.argv[2], float(sys.argv[3]), json.loads(sys.argv[4])
glb_first = int(sys.argv[5])
out = {}
for kind, path in (("bvh", bvh), ("glb", glb)):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps = round(fps)
    scene.render.fps_base = round(fps) / fps
    if kind == "bvh":
        result = bpy.ops.import_anim.bvh(filepath=path, frame_start=1, update_scene_fps=True)
    else:
        result = bpy.ops.import_scene.gltf(filepath=path)
    arm = [o for o in scene.objects if o.type == "ARMATURE"][0]
    got = {"result": sorted(result), "bones": [b.name for b in arm.data.bones],
           "parents": {b.name: (b.parent.name if b.parent else None) for b in arm.data.bones},
           "range": list(arm.animation_data.action.frame_range), "heads": {}}
    for f in frames:
        # (BVH frame f is Blender's frame_start + f; the glTF importer keys time * fps)
        scene.frame_set(1 + f if kind == "bvh" else glb_first + f)
        got["heads"][str(f)] = {b.name: list(arm.matrix_world @ b.head) for b in arm.pose.bones}
    out[kind] = got
print("FREEWALK_JSON " + json.dumps(out))
"""


def test_a_recording_exported_opens_in_blender_and_the_validator(page: Any, tmp_path: Path
                                                                 ) -> None:
    from test_gltf import validate

    if page.is_enabled("#tl-live"):  # (a take of the tests above is on the timeline)
        page.click("#tl-live")
    page.wait_for_function("!window.freewalk.state.paused && !window.freewalk.timeline.active")
    page.evaluate("window.freewalk.send({type: 'set', params: {vr: 1.4}})")
    page.wait_for_timeout(1200)
    page.click("#tl-review")
    rendered(page)
    clip = page.evaluate("(() => { const c = window.freewalk.timeline.clip; return "
                         "{frames: c.frames, fps: c.fps, t: c.t, joints: Array.from(c.joints)}; "
                         "})()")
    frames = clip["frames"]
    # the glTF keys each frame at its time: the recording's first frame is at 1 / fps
    glb_first = round(clip["t"][0] * clip["fps"])
    assert glb_first == 1
    positions = np.array(clip["joints"]).reshape(frames, len(JOINTS), 3)
    files = {}
    for kind in ("bvh", "glb"):
        # the page's own export link, fetched in the page's browser context: clicked, headless
        # chromium's download manager cancelled about half of these downloads when this test
        # ran after the keyed ones (the link and the server's 200 answer were the same; the
        # cause was not found, see the session 7 note), so the link is followed directly
        link = page.locator(f"#tl-{kind}")
        assert link.get_attribute("aria-disabled") == "false"
        href = link.get_attribute("href")
        assert href is not None and href.startswith("/api/timeline/export?")
        answer = page.request.get(page.url.rstrip("/") + href)
        assert answer.status == 200, answer.text()[:500]
        assert f'filename="take.{kind}"' in answer.headers["content-disposition"]
        files[kind] = tmp_path / f"recording.{kind}"
        files[kind].write_bytes(answer.body())
    # the Khronos validator: a clean file with one animation
    report = validate(files["glb"])
    issues = report["issues"]
    assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, issues["messages"][:10]
    assert report["info"]["animationCount"] == 1
    # Blender's own importers: the 21 joints with their parents, the recording's frames, and
    # the joints where the page showed them (1 mm; the page has them to 0.1 mm)
    at = sorted({0, frames // 2, frames - 1})
    r = subprocess.run([sys.executable, "-c", BLENDER_SCRIPT, str(files["bvh"]),
                        str(files["glb"]), repr(clip["fps"]), json.dumps(at), str(glb_first)],
                       capture_output=True, text=True, check=False, timeout=600)
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("FREEWALK_JSON ")]
    assert r.returncode == 0 and lines, r.stdout[-3000:] + r.stderr[-3000:]
    got = json.loads(lines[-1].removeprefix("FREEWALK_JSON "))
    parents = {n: (JOINTS[p] if p >= 0 else None) for n, p in zip(JOINTS, PARENTS, strict=True)}
    for kind, first in (("bvh", 1.0), ("glb", float(glb_first))):
        out = got[kind]
        assert out["result"] == ["FINISHED"]
        assert sorted(out["bones"]) == sorted(JOINTS) and out["parents"] == parents
        # (the glTF keys its times as float32)
        assert out["range"] == pytest.approx([first, first + frames - 1], abs=1e-3)
        for f in at:
            heads = np.array([out["heads"][str(f)][n] for n in JOINTS])
            assert np.abs(heads - positions[f]).max() < 1e-3 + SENT_ROUNDING, (kind, f)
