"""The designer page in a real browser (headless Debian chromium through Playwright).

The page must draw the walker with WebGL, follow the VR slider (stride, cadence and the
streamed motion change), edit the path by clicks on the floor, save and reload a style, export
files, and keep drawing without a GPU (its frame rate is bench/bench_browser_fps.py's figure).
Chromium missing is a failure: install it with ``apt-get install chromium`` (``.ci/run``
does)."""

from __future__ import annotations

import io
import json
import struct
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("fastapi", reason="the designer extra is not installed")

from browser import designer_page  # noqa: E402

from freewalk.designer.server import ThreadedServer  # noqa: E402
from freewalk.model.personify import style_from_dict  # noqa: E402


@pytest.fixture(scope="module")
def server() -> Iterator[ThreadedServer]:
    with ThreadedServer() as srv:
        yield srv


@pytest.fixture(scope="module")
def page(server: ThreadedServer) -> Iterator[Any]:
    with designer_page(server.url, "window.freewalk && window.freewalk.ready && "
                       "window.freewalk.frame && window.freewalk.plots.data") as pg:
        yield pg


def text(page: Any, selector: str) -> float:
    return float(page.inner_text(selector))


def root_motion(page: Any, seconds: float = 1.0) -> dict[str, float]:
    """Speed of the hips and the fore-aft range of the left ankle about them, from the frames
    the page receives during ``seconds``."""
    out: dict[str, float] = page.evaluate(
        """(ms) => new Promise((done) => {
          const f = window.freewalk; const xs = []; const ts = []; const rel = [];
          let last = -1; const t0 = performance.now();
          function tick() {
            const fr = f.frame;
            if (fr && fr.seq !== last) {
              last = fr.seq; xs.push(fr.joints.Hips[0]); ts.push(fr.t);
              rel.push(fr.joints.LeftFoot[0] - fr.joints.Hips[0]);
            }
            if (performance.now() - t0 < ms) requestAnimationFrame(tick);
            else done({speed: (xs[xs.length - 1] - xs[0]) / (ts[ts.length - 1] - ts[0]),
                       excursion: Math.max(...rel) - Math.min(...rel), n: xs.length});
          }
          tick();
        })""", seconds * 1000)
    return out


def test_webgl_view_renders_the_walker(page: Any) -> None:
    from PIL import Image

    renderer = page.evaluate("""() => { const gl = window.freewalk.view.renderer.getContext();
      const e = gl.getExtension('WEBGL_debug_renderer_info');
      return e ? gl.getParameter(e.UNMASKED_RENDERER_WEBGL) : 'unknown'; }""")
    print(f"\nWebGL renderer: {renderer}")
    img = Image.open(io.BytesIO(page.locator("#scene").screenshot())).convert("RGB")
    small = img.resize((160, 100))
    colours = len(set(small.tobytes()[i:i + 3] for i in range(0, 160 * 100 * 3, 3)))
    assert colours > 40, f"the 3D view looks empty ({colours} colours)"
    # The figure is drawn where the walker is: its hips project inside the view.
    hips = page.evaluate("""() => { const h = window.freewalk.frame.joints.Hips;
      return window.freewalk.view.screenOf(h[0], h[1], h[2]); }""")
    box = page.locator("#scene").bounding_box()
    assert box["x"] < hips["x"] < box["x"] + box["width"]
    assert box["y"] < hips["y"] < box["y"] + box["height"]
    assert page.evaluate("window.freewalk.view.renderer.info.render.calls") > 20


def test_vr_slider_changes_stride_cadence_and_motion(page: Any, server: ThreadedServer
                                                     ) -> None:
    page.evaluate("window.freewalk.send({type: 'set', params: {response: 0.1}})")
    slider = page.locator("#vr")
    box = slider.bounding_box()
    page.mouse.click(box["x"] + 0.2 * box["width"], box["y"] + box["height"] / 2)
    page.wait_for_function("Math.abs(window.freewalk.frame.gait.vr - "
                           "parseFloat(document.getElementById('vr').value)) < 0.01")
    stride0, cadence0 = text(page, "#stride"), text(page, "#cadence")
    slow = root_motion(page)
    vr0 = float(slider.input_value())
    page.mouse.click(box["x"] + 0.8 * box["width"], box["y"] + box["height"] / 2)
    vr1 = float(slider.input_value())
    assert vr1 > vr0 + 1.0
    page.wait_for_function(f"Math.abs(window.freewalk.frame.gait.vr - {vr1}) < 0.01")
    time.sleep(0.3)
    stride1, cadence1 = text(page, "#stride"), text(page, "#cadence")
    fast = root_motion(page)
    print(f"\nVR {vr0:.2f} -> {vr1:.2f}: stride {stride0} -> {stride1} m, cadence "
          f"{cadence0} -> {cadence1} steps/min, hips {slow['speed']:.2f} -> "
          f"{fast['speed']:.2f} m/s")
    assert stride1 > 1.3 * stride0 and cadence1 > 1.3 * cadence0
    assert fast["speed"] > 1.8 * slow["speed"]
    assert fast["excursion"] > 1.2 * slow["excursion"]
    assert page.text_content("#role-vr") == "driven"
    assert page.text_content("#role-lcr") == "adjusted"
    # The server agrees with what the page shows.
    gait = server.hub.session.gait_info()
    assert gait["target"]["vr"] == pytest.approx(vr1, abs=0.011)


def test_supports_control(page: Any, server: ThreadedServer) -> None:
    # the page's "supports" select switches the walker to the mandatory support ranges
    # (5.1 E) and back; the server's walker follows
    page.select_option("#supports", "phases")
    page.wait_for_function("window.freewalk.state.supports === 'phases'")
    assert server.hub.session.walker.options.phases
    page.select_option("#supports", "requests")
    page.wait_for_function("window.freewalk.state.supports === 'requests'")
    assert not server.hub.session.walker.options.phases


def test_path_editing_by_clicks_on_the_floor(page: Any, server: ThreadedServer) -> None:
    page.locator("#follow").uncheck()
    page.click("#path-edit")
    # Three pixels of the view, below the horizon: where they hit the floor (z = 0) is what
    # the page must send.
    box = page.locator("#scene").bounding_box()
    pixels = [(box["x"] + fx * box["width"], box["y"] + fy * box["height"])
              for fx, fy in ((0.25, 0.62), (0.5, 0.55), (0.75, 0.68))]
    targets = []
    for x, y in pixels:
        hit = page.evaluate(f"(() => {{ const p = window.freewalk.view.floorPoint({x}, {y});"
                            " return [p.x, p.y, p.z]; })()")
        assert abs(hit[2]) < 1e-9
        targets.append((hit[0], hit[1]))
        page.mouse.click(x, y)
    where = pixels
    try:
        page.wait_for_function("window.freewalk.state.path.kind === 'spline' && "
                               "window.freewalk.state.path.points.length === 3", timeout=5000)
    except Exception as exc:
        raise AssertionError(f"path not set; page points: "
                             f"{page.evaluate('window.freewalk.editPoints')}; clicks at {where}"
                             ) from exc
    got = page.evaluate("window.freewalk.state.path.points")
    for (x, y), (gx, gy) in zip(targets, got, strict=True):
        assert gx == pytest.approx(x, abs=0.05) and gy == pytest.approx(y, abs=0.05)
    session = server.hub.session
    assert session.path_request.kind == "spline" and len(session.path_request.points) == 3
    assert page.inner_text("#path-points") == "3"
    assert page.evaluate("window.freewalk.path.polyline.length") > 10  # drawn from the spline
    page.click("#path-edit")
    page.click("#path-line")
    page.wait_for_function("window.freewalk.state.path.kind === 'line'")
    page.locator("#follow").check()


def test_save_and_reload_a_style(page: Any, tmp_path: Path) -> None:
    page.evaluate("""window.freewalk.send({type: 'set', params: {trajectories: {
        knee_flexion: {alpha: [1.3, 1.3]}, thorax_torsion: {beta: 4}}}})""")
    page.wait_for_function("window.freewalk.state.personification.thorax_torsion.beta === 4")
    with page.expect_download() as dl:
        page.click("#style-save")
    saved = json.loads(Path(dl.value.path()).read_text())
    style_from_dict(saved)  # a valid --style file
    assert saved["trajectories"]["knee_flexion"]["alpha"] == [1.3, 1.3]
    assert saved["trajectories"]["thorax_torsion"]["beta"] == 4.0
    # Back to neutral, then load the saved file (changed a little) through the file input.
    page.evaluate("window.freewalk.send({type: 'style', name: 'neutral'})")
    page.wait_for_function("window.freewalk.state.personification.thorax_torsion.beta === 0")
    saved["name"] = "reloaded"
    saved["trajectories"]["elbow_flexion"] = {"alpha": [0.5, 0.6]}
    f = tmp_path / "reloaded.json"
    f.write_text(json.dumps(saved))
    page.set_input_files("#style-file", str(f))
    page.wait_for_function("window.freewalk.state.style.name === 'reloaded'")
    person = page.evaluate("window.freewalk.state.personification")
    assert person["knee_flexion"]["alpha"] == [1.3, 1.3]
    assert person["thorax_torsion"]["beta"] == 4.0
    assert person["elbow_flexion"]["alpha"] == [0.5, 0.6]
    # The sliders show it.
    assert float(page.input_value("#p-elbow_flexion-alpha-1")) == pytest.approx(0.6)


def test_export_downloads(page: Any) -> None:
    page.fill("#export-seconds", "2")
    page.dispatch_event("#export-seconds", "input")
    with page.expect_download() as dl:
        page.click("#export-bvh")
    bvh = Path(dl.value.path()).read_text()
    assert dl.value.suggested_filename.endswith(".bvh")
    assert bvh.startswith("HIERARCHY\nROOT Hips") and "\nFrames: 120\n" in bvh
    with page.expect_download() as dl:
        page.click("#export-glb")
    glb = Path(dl.value.path()).read_bytes()
    assert glb[:4] == b"glTF" and struct.unpack("<I", glb[4:8])[0] == 2
    n, kind = struct.unpack("<II", glb[12:20])
    assert kind == 0x4E4F534A
    doc = json.loads(glb[20:20 + n])
    assert doc["asset"]["version"] == "2.0" and doc["animations"]


def test_the_page_keeps_drawing(page: Any) -> None:
    # counted, not timed: 30 frames drawn while the streamed walker moves on (the frame rate
    # depends on the machine and its load: bench/bench_browser_fps.py prints it)
    page.wait_for_timeout(1500)  # let the render scale settle
    drawn = page.evaluate("""() => new Promise((done) => {
      let n = 0; const seq0 = window.freewalk.frame.seq, t0 = performance.now();
      function f() { n++;
        if (n < 30) requestAnimationFrame(f); else done({frames: n, seq0: seq0,
          seq: window.freewalk.frame.seq, ms: performance.now() - t0,
          scale: window.freewalk.view.scale}); }
      requestAnimationFrame(f); })""")
    print(f"\npage: 30 frames in {drawn['ms']:.0f} ms (render scale {drawn['scale']:.2f}; "
          "headless chromium, software WebGL)")
    assert drawn["frames"] == 30 and drawn["seq"] > drawn["seq0"]
    assert 0.5 <= drawn["scale"] <= 1.0  # the adaptive render scale of a software renderer


def test_an_export_out_of_range_says_the_limit(page: Any) -> None:
    # issue 13: an export of 500 s was cancelled with no message and 0 s silently became 10
    for value in ("500", "0", ""):
        page.fill("#export-seconds", value)
        page.dispatch_event("#export-seconds", "input")
        msg = page.inner_text("#export-limit")
        assert "0.1 to 120 s" in msg, (value, msg)
        assert page.get_attribute("#export-bvh", "aria-disabled") == "true"
        assert page.get_attribute("#export-bvh", "href") is None
    page.fill("#export-seconds", "2")
    page.dispatch_event("#export-seconds", "input")
    assert page.inner_text("#export-limit") == ""
    assert page.get_attribute("#export-bvh", "href") == "/api/export?format=bvh&seconds=2"


def test_every_constraint_is_named_and_toasts_tell_success_from_error(page: Any) -> None:
    # issue 13: constraint options 1, 2, 4 and 5 had no label; a success toast looked like
    # an error
    labels = page.eval_on_selector_all("#constraint option", "os => os.map(o => o.textContent)")
    assert len(labels) == 6 and all(len(t.split(" ", 1)[1]) > 3 for t in labels), labels
    page.evaluate("window.freewalk.send({type: 'dance'})")  # an error
    page.wait_for_function("document.getElementById('toast').classList.contains('show')")
    assert "error" in page.get_attribute("#toast", "class")
    error_border = page.eval_on_selector("#toast", "t => getComputedStyle(t).borderColor")
    page.evaluate("window.freewalk.toast('style loaded', false)")
    assert "error" not in page.get_attribute("#toast", "class")
    ok_border = page.eval_on_selector("#toast", "t => getComputedStyle(t).borderColor")
    assert ok_border != error_border


def test_a_style_keeps_the_speed_unless_asked(page: Any) -> None:
    # issue 13: applying a style silently changed VR (tired walks at VR 0.75)
    page.evaluate("window.freewalk.send({type: 'set', params: {vr: 1.2}})")
    page.wait_for_function("Math.abs(window.freewalk.state.gait.target.vr - 1.2) < 1e-6")
    page.select_option("#style-select", "tired")
    page.click("#style-apply")
    page.wait_for_function("window.freewalk.state.style.name === 'tired'")
    assert page.evaluate("window.freewalk.state.gait.target.vr") == pytest.approx(1.2)
    page.check("#style-motor")
    page.select_option("#style-select", "brisk")
    page.click("#style-apply")
    page.wait_for_function("window.freewalk.state.style.name === 'brisk'")
    assert page.evaluate("window.freewalk.state.gait.target.vr") == pytest.approx(2.0)
    page.uncheck("#style-motor")
    page.evaluate("window.freewalk.send({type: 'style', name: 'neutral'})")
    page.wait_for_function("window.freewalk.state.style.name === 'neutral'")


def assert_feet_in_view(page: Any) -> None:
    """The figure's feet (the streamed frame's ankle, toe and toe-tip joints) are drawn inside
    the view and nothing of the page lies on top of them: the element at each foot's pixel
    is the WebGL canvas itself."""
    feet: list[dict[str, Any]] = page.evaluate("""() => {
      const f = window.freewalk; const canvas = document.getElementById('scene');
      const r = canvas.getBoundingClientRect();
      return ['LeftFoot', 'RightFoot', 'LeftToeBase', 'RightToeBase'].map((n) => {
        const [x, y, z] = f.frame.joints[n]; const s = f.view.screenOf(x, y, z);
        const top = document.elementFromPoint(s.x, s.y);
        return {name: n, x: s.x, y: s.y, inside: s.x > r.left && s.x < r.right &&
                s.y > r.top && s.y < r.bottom, onTop: top ? (top.id || top.tagName) : null};
      });
    }""")
    for foot in feet:
        assert foot["inside"], foot
        assert foot["onTop"] == "scene", foot


def test_the_plots_never_hide_the_figure_and_fold_away(page: Any) -> None:
    # issue 13: at 1280x720 the plots' overlay hid the feet and could not be hidden
    page.set_viewport_size({"width": 1280, "height": 720})
    try:
        page.wait_for_timeout(200)
        scene = page.eval_on_selector("#scene", "e => e.getBoundingClientRect().toJSON()")
        plots = page.eval_on_selector("#plots", "e => e.getBoundingClientRect().toJSON()")
        assert plots["height"] >= 90 and plots["top"] >= scene["bottom"]  # under, not over
        assert_feet_in_view(page)
        # the plots' axis values and the phase marker: the canvas calls made while the
        # plots are drawn again at their new size
        page.evaluate("""() => { const P = CanvasRenderingContext2D.prototype;
          window.__texts = []; window.__arcs = 0; P.__fillText = P.__fillText || P.fillText;
          P.__arc = P.__arc || P.arc;
          P.fillText = function (t, ...a) {
            window.__texts.push(String(t)); return this.__fillText(t, ...a); };
          P.arc = function (...a) { window.__arcs++; return this.__arc(...a); }; }""")
        page.click("#plots-taller")
        page.wait_for_timeout(300)
        drawn = page.evaluate("() => { const P = CanvasRenderingContext2D.prototype; "
                              "P.fillText = P.__fillText; P.arc = P.__arc; "
                              "return {texts: window.__texts, arcs: window.__arcs}; }")
        texts = drawn["texts"]
        for words in ("knee flexion (deg)", "hip flexion (deg)", "0", "50", "100 % cycle"):
            assert words in texts, texts
        values = [t for t in texts if t.lstrip("-").isdigit()]
        assert len(values) >= 2 * 4, texts  # each panel's range: its top and bottom value
        assert drawn["arcs"] >= 4  # the phase marker's dot on each of the four panels
        taller = page.eval_on_selector("#plots", "e => e.getBoundingClientRect().height")
        assert taller > plots["height"]
        scene2 = page.eval_on_selector("#scene", "e => e.getBoundingClientRect().toJSON()")
        plots2 = page.eval_on_selector("#plots", "e => e.getBoundingClientRect().toJSON()")
        assert plots2["top"] >= scene2["bottom"]
        assert_feet_in_view(page)
        page.click("#plots-toggle")
        page.wait_for_timeout(100)
        assert not page.is_visible("#plots")
        full = page.eval_on_selector("#scene", "e => e.getBoundingClientRect().height")
        assert full > scene2["height"] + taller - 1
        page.click("#plots-toggle")
        page.click("#plots-shorter")
        assert page.is_visible("#plots")
        # plain words first, the paper's symbol after
        for sel, words in (("label[for=vr]", "walking speed"), ("label[for=lcr]", "stride length"),
                           ("label[for=fc]", "cadence")):
            assert page.inner_text(sel).startswith(words)
    finally:
        page.set_viewport_size({"width": 1280, "height": 800})


def test_save_take_downloads_the_recording(page: Any) -> None:
    # issue 13: the live work could not be kept; now the session is recorded as a take
    from freewalk.walking.take import parse_take

    page.evaluate("window.freewalk.send({type: 'set', params: {vr: 1.3}})")
    page.wait_for_function("Math.abs(window.freewalk.state.gait.target.vr - 1.3) < 1e-6")
    with page.expect_download() as dl:
        page.click("#save-take")
    take = parse_take(Path(dl.value.path()).read_text())
    assert any(k.message == {"type": "set", "params": {"vr": 1.3}} for k in take.keys)


def test_undo_and_redo_from_the_keyboard(page: Any) -> None:
    # issue 13: undo and redo for every parameter change (Ctrl-Z / Ctrl-Shift-Z and buttons)
    page.evaluate("window.freewalk.send({type: 'set', params: {vr: 1.1}})")
    page.wait_for_function("Math.abs(window.freewalk.state.gait.target.vr - 1.1) < 1e-6")
    page.evaluate("window.freewalk.send({type: 'set', params: {vr: 1.9}})")
    page.wait_for_function("Math.abs(window.freewalk.state.gait.target.vr - 1.9) < 1e-6")
    page.click("#scene")
    page.keyboard.press("Control+z")
    page.wait_for_function("Math.abs(window.freewalk.state.gait.target.vr - 1.1) < 1e-6")
    page.keyboard.press("Control+Shift+z")
    page.wait_for_function("Math.abs(window.freewalk.state.gait.target.vr - 1.9) < 1e-6")
    page.click("#undo")
    page.wait_for_function("Math.abs(window.freewalk.state.gait.target.vr - 1.1) < 1e-6")
    page.click("#redo")
    page.wait_for_function("Math.abs(window.freewalk.state.gait.target.vr - 1.9) < 1e-6")
