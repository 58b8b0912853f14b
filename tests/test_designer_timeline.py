"""The designer's timeline (issue 13): a take rendered on the server and scrubbed, played and
trimmed in the page.

The poses the page shows are checked against :func:`freewalk.walking.take.render_take` run
here, independently of the server; the trims against the take's own frame times; the page in
headless Debian chromium through Playwright (as tests/test_designer_browser.py)."""

from __future__ import annotations

import asyncio
import http.client
import json
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("fastapi", reason="the designer extra is not installed")

from browser import designer_page  # noqa: E402

from freewalk.designer.server import ThreadedServer  # noqa: E402
from freewalk.designer.timeline import (  # noqa: E402
    MAX_RENDERS_WAITING,
    MAX_TAKE_BYTES,
    MAX_TIMELINE_SECONDS,
    TIMELINE_FPS,
    Timeline,
    TimelineBusyError,
    TimelineError,
    frames_between,
    parse_trim,
    take_key,
    trim_take,
)
from freewalk.errors import TakeError  # noqa: E402
from freewalk.walking.clip import Motion  # noqa: E402
from freewalk.walking.take import Key, load_take, parse_take, render_take  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "take.json"
SENT_ROUNDING = 0.5e-4
"""The page gets positions rounded to 0.1 mm (half of it either way)."""


@pytest.fixture(scope="module")
def reference() -> Motion:
    """The example take rendered here, apart from the server and the page."""
    return render_take(load_take(EXAMPLE), TIMELINE_FPS)


@pytest.fixture(scope="module")
def server() -> Iterator[ThreadedServer]:
    with ThreadedServer() as srv:
        yield srv


# -- trimming (no server) -----------------------------------------------------------------------

def test_trim_take_shifts_the_keys_and_applies_the_earlier_ones_at_the_start() -> None:
    take = load_take(EXAMPLE)  # keys at 2 (vr), 4 (knee alpha), 6 (style)
    out = trim_take(take, 3.0, 7.0)
    assert out.duration == pytest.approx(4.0)
    assert out.start == take.start
    assert [k.t for k in out.keys] == pytest.approx([0.0, 1.0, 3.0])
    assert [k.message for k in out.keys] == [k.message for k in take.keys]
    cut = trim_take(take, 0.0, 5.0)
    assert cut.duration == 5.0 and [k.t for k in cut.keys] == [2.0, 4.0]
    parse_take(json.dumps(out.to_dict()))  # a valid take file


def test_bad_trims_are_refused() -> None:
    take = load_take(EXAMPLE)
    for a, b in ((5.0, 4.0), (2.0, 2.0), (-1.0, 3.0), (0.0, 8.5), (float("nan"), 3.0)):
        with pytest.raises(TimelineError):
            trim_take(take, a, b)
    assert parse_trim(8.0, None, None) == (0.0, 8.0)


def test_a_trim_point_the_page_rounded_past_the_end_is_the_end() -> None:
    # the page writes trim points with six decimals (timeline.js): a take of 3.0449996 s
    # trimmed to its end asks for out=3.045000 (a failure seen in the browser test)
    duration = 3.0449996
    assert parse_trim(duration, 1.0, float(f"{duration:.6f}")) == (1.0, duration)
    assert parse_trim(duration, None, 3.0450001) == (0.0, duration)
    with pytest.raises(TimelineError, match="out=3.046"):
        parse_trim(duration, None, 3.046)


def test_a_trimmed_range_holds_the_frames_of_the_trimmed_take(reference: Motion) -> None:
    # frame k of a take is its pose at (k + 1) / fps: (a, b] holds (b - a) * fps frames,
    # as many as the take trimmed to (a, b] renders
    s = frames_between(reference, 2.5, 6.5)
    assert s.stop - s.start == 240
    assert reference.times[s.start] == pytest.approx(2.5 + 1 / 60)
    assert reference.times[s.stop - 1] == pytest.approx(6.5)
    whole = frames_between(reference, 0.0, 8.0)
    assert (whole.start, whole.stop) == (0, reference.frames)


def test_a_trim_at_zero_renders_as_the_original_up_to_its_end(reference: Motion) -> None:
    short = render_take(trim_take(load_take(EXAMPLE), 0.0, 3.0), TIMELINE_FPS)
    assert short.frames == 180
    assert np.abs(short.positions - reference.positions[:180]).max() < 1e-9


def test_renders_beyond_the_queue_are_refused_as_busy() -> None:
    async def check() -> None:
        timeline = Timeline()
        timeline.admit()  # idle: admitted
        await timeline.running.acquire()  # a render running
        timeline.waiting = MAX_RENDERS_WAITING - 1
        timeline.admit()  # room to wait
        timeline.waiting = MAX_RENDERS_WAITING
        with pytest.raises(TimelineBusyError, match="busy"):
            timeline.admit()

    asyncio.run(check())


# -- the endpoints ------------------------------------------------------------------------------

def post(server: ThreadedServer, body: bytes, kind: str = "application/json"
         ) -> tuple[int, list[dict[str, Any]]]:
    req = urllib.request.Request(server.url + "api/timeline", data=body,
                                 headers={"Content-Type": kind})
    try:
        with urllib.request.urlopen(req, timeout=120) as r:
            return r.status, [json.loads(line) for line in r]
    except urllib.error.HTTPError as exc:
        return exc.code, [json.loads(exc.read())]


def get(server: ThreadedServer, path: str) -> tuple[int, bytes]:
    try:
        with urllib.request.urlopen(server.url + path, timeout=60) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as exc:
        return exc.code, exc.read()


@pytest.fixture(scope="module")
def clip(server: ThreadedServer) -> dict[str, Any]:
    status, lines = post(server, EXAMPLE.read_bytes())
    assert status == 200
    assert all(m["type"] == "progress" for m in lines[:-1]) and lines[-1]["type"] == "clip"
    assert lines[0]["done"] == 0 and lines[-2]["done"] == lines[-2]["frames"] == 480
    return lines[-1]


def test_the_rendered_clip_is_the_library_s(clip: dict[str, Any], reference: Motion) -> None:
    assert clip["frames"] == reference.frames == 480 and clip["fps"] == TIMELINE_FPS
    joints = np.asarray(clip["joints"]).reshape(reference.positions.shape)
    assert np.abs(joints - reference.positions).max() <= SENT_ROUNDING + 1e-9
    sites = np.asarray(clip["sites"]).reshape(reference.pose.sites.shape)
    assert np.abs(sites - reference.pose.sites).max() <= SENT_ROUNDING + 1e-9
    assert np.allclose(clip["t"], reference.times, atol=1e-6)
    assert np.array_equal(np.asarray(clip["support"]).reshape(-1, 2),
                          np.asarray(reference.pose.support))
    # the VR key at 2 s: the walk motor heads from 1.0 to 1.8
    vr = np.asarray(clip["gait"]["vr"])
    assert vr[60] == pytest.approx(1.0) and vr[-1] == pytest.approx(1.8, abs=1e-3)
    assert clip["take"] == load_take(EXAMPLE).to_dict()


def test_a_second_post_of_the_same_take_is_not_rendered_again(
        server: ThreadedServer, clip: dict[str, Any]) -> None:
    renders = server.app.state.timeline.renders
    status, lines = post(server, EXAMPLE.read_bytes())
    assert status == 200 and len(lines) == 1 and lines[0]["key"] == clip["key"]
    assert server.app.state.timeline.renders == renders


def test_the_trimmed_take_and_exports(server: ThreadedServer, clip: dict[str, Any]) -> None:
    key = clip["key"]
    status, body = get(server, f"api/timeline/take?key={key}&in=2.5&out=6.5")
    assert status == 200
    take = parse_take(body.decode())
    assert take.duration == pytest.approx(4.0)
    assert [k.t for k in take.keys] == pytest.approx([0.0, 1.5, 3.5])
    status, body = get(server, f"api/timeline/export?key={key}&format=bvh&in=2.5&out=6.5")
    assert status == 200 and b"\nFrames: 240\n" in body
    status, body = get(server, f"api/timeline/export?key={key}&format=glb")
    assert status == 200 and body[:4] == b"glTF"


@pytest.mark.parametrize(("path", "status", "words"), [
    ("api/timeline/take?key=0123&in=0&out=1", 404, "names no rendered take"),
    ("api/timeline/take?key={key}&in=4&out=3", 400, "out must come after in"),
    ("api/timeline/take?key={key}&in=soon", 400, "in='soon' is not allowed"),
    ("api/timeline/export?key={key}&out=9", 400, "out=9 is not allowed"),
    ("api/timeline/export?key={key}&format=fbx", 400, "format='fbx' is not allowed"),
])
def test_bad_timeline_queries(server: ThreadedServer, clip: dict[str, Any], path: str,
                              status: int, words: str) -> None:
    got, body = get(server, path.format(key=clip["key"]))
    msg = json.loads(body)
    assert got == status and msg["type"] == "error" and words in msg["message"], msg


def oversized(server: ThreadedServer) -> int:
    """The answer to a take announced larger than the limit (its body never sent)."""
    host, port = server.url.split("//")[1].rstrip("/").split(":")
    conn = http.client.HTTPConnection(host, int(port), timeout=10)
    conn.putrequest("POST", "/api/timeline")
    conn.putheader("Content-Type", "application/json")
    conn.putheader("Content-Length", str(MAX_TAKE_BYTES + 1))
    conn.endheaders()
    status = conn.getresponse().status
    conn.close()
    return status


def test_bad_takes_are_refused_before_rendering(server: ThreadedServer) -> None:
    renders = server.app.state.timeline.renders
    good = json.loads(EXAMPLE.read_text())
    bad_key = {**good, "keys": [{"t": 1.0, "message": {"type": "set",
                                                        "params": {"walk_faster": 2}}}]}
    text = json.dumps(bad_key, indent=1)
    status, (msg,) = post(server, text.encode())
    assert status == 400 and "key 0 (line " in msg["message"] and "walk_faster" in msg["message"]
    long = {**good, "duration": MAX_TIMELINE_SECONDS + 1}
    status, (msg,) = post(server, json.dumps(long).encode())
    assert status == 400 and "too long for the timeline" in msg["message"]
    status, (msg,) = post(server, EXAMPLE.read_bytes(), kind="text/plain")
    assert status == 415
    assert oversized(server) == 413
    status, (msg,) = post(server, b"{not json")
    assert status == 400
    assert server.app.state.timeline.renders == renders
    with pytest.raises(TakeError):
        parse_take(text)


def test_a_render_whose_page_goes_away_is_stopped(server: ThreadedServer) -> None:
    timeline = server.app.state.timeline
    renders = timeline.renders
    take = {**json.loads(EXAMPLE.read_text()), "duration": 7.5}  # not rendered yet
    host, port = server.url.split("//")[1].rstrip("/").split(":")
    conn = http.client.HTTPConnection(host, int(port), timeout=30)
    conn.request("POST", "/api/timeline", body=json.dumps(take),
                 headers={"Content-Type": "application/json"})
    answer = conn.getresponse()
    assert json.loads(answer.readline())["type"] == "progress"
    conn.close()  # the page went away while its take renders
    deadline = time.monotonic() + 30.0
    while timeline.running.locked() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not timeline.running.locked()
    assert timeline.renders == renders  # killed, not finished
    assert take_key(parse_take(json.dumps(take))) not in timeline.cache


def test_the_timeline_needs_the_page_s_origin(server: ThreadedServer) -> None:
    req = urllib.request.Request(server.url + "api/timeline", data=EXAMPLE.read_bytes(),
                                 headers={"Content-Type": "application/json",
                                          "Origin": "https://evil.example"})
    with pytest.raises(urllib.error.HTTPError) as err:
        urllib.request.urlopen(req, timeout=10)
    assert err.value.code == 403


# -- the page -----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def page(server: ThreadedServer) -> Iterator[Any]:
    with designer_page(server.url, "window.freewalk && window.freewalk.ready && "
                       "window.freewalk.frame", console_errors=True) as pg:
        yield pg


def load_example(page: Any) -> None:
    page.set_input_files("#take-file", str(EXAMPLE))
    page.wait_for_function("window.freewalk.timeline.active", timeout=120_000)


def strip_y(page: Any) -> float:
    box = page.locator("#tl-strip").bounding_box()
    return float(box["y"] + 0.7 * box["height"])


def shown_at(page: Any, t: float) -> dict[str, Any]:
    """Click the strip at time ``t``; the frame the page then shows."""
    x = page.evaluate(f"window.freewalk.timeline.clientX({t})")
    page.mouse.click(x, strip_y(page))
    page.wait_for_function("window.freewalk.shown && window.freewalk.shown.index === "
                           "Math.round(window.freewalk.timeline.t * 60) - 1")
    shown: dict[str, Any] = page.evaluate("({...window.freewalk.shown, jointList: null, "
                                          "head: window.freewalk.timeline.t})")
    return shown


def test_review_the_live_recording(page: Any, server: ThreadedServer) -> None:
    # (first of the page's tests: the walk runs only while a page is connected, so the
    # recording is a few seconds long here)
    assert not page.evaluate("window.freewalk.timeline.active")
    assert page.get_attribute("#tl-save", "aria-disabled") == "true"
    page.wait_for_timeout(1500)
    print_work(page, "live")
    page.evaluate("window.freewalk.send({type: 'set', params: {vr: 1.5}})")
    page.wait_for_function("Math.abs(window.freewalk.state.gait.target.vr - 1.5) < 1e-6")
    page.wait_for_timeout(600)
    page.click("#tl-review")
    page.wait_for_function("window.freewalk.timeline.active", timeout=120_000)
    assert server.hub.session.paused  # the live walk waits while a take is reviewed
    take = page.evaluate("window.freewalk.timeline.take")
    assert {"type": "set", "params": {"vr": 1.5}} in [k["message"] for k in take["keys"]]
    page.click("#tl-live")
    page.wait_for_function("!window.freewalk.state.paused && !window.freewalk.timeline.active")
    assert page.get_attribute("#tl-save", "aria-disabled") == "true"


def test_load_a_take_and_scrub_it(page: Any, reference: Motion) -> None:
    load_example(page)
    assert page.evaluate("window.freewalk.timeline.duration") == 8.0
    assert page.evaluate("window.freewalk.timeline.take.keys.length") == 3
    poses = []
    for t in (1.5, 6.8):
        shown = shown_at(page, t)
        # a click lands within a pixel of t, the head snaps to a frame
        px = 8.0 / page.locator("#tl-strip").bounding_box()["width"]
        assert shown["head"] == pytest.approx(t, abs=2 * px + 1 / 60)
        k = shown["index"]
        assert shown["t"] == pytest.approx(reference.times[k], abs=1e-6)
        got = np.array([shown["joints"][n] for n in reference.joints])
        assert np.abs(got - reference.positions[k]).max() <= SENT_ROUNDING + 1e-9
        poses.append(got)
    # two times, two poses: the hips moved on, the knee bends otherwise
    assert np.linalg.norm(poses[1][0] - poses[0][0]) > 3.0


def test_a_bad_take_file_says_which_key(page: Any, tmp_path: Path) -> None:
    bad = json.loads(EXAMPLE.read_text())
    bad["keys"][1]["t"] = 1.0  # before the key at 2 s
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(bad, indent=1))
    page.set_input_files("#take-file", str(f))
    page.wait_for_function("window.freewalk.errors.some((e) => e.includes('key 1'))")
    msg = page.inner_text("#toast")
    assert "key 1 (line " in msg and "keys are in time order" in msg, msg
    assert "error" in page.get_attribute("#toast", "class")
    # the take on the timeline stays
    assert page.evaluate("window.freewalk.timeline.take.keys.length") == 3
    page.wait_for_timeout(200)
    refused = [e for e in page.errors if "status of 400" in e]
    assert len(refused) == 1  # chromium's console line for the refused request
    page.errors.remove(refused[0])


def test_a_key_mark_shows_its_settings(page: Any) -> None:
    x = page.evaluate("window.freewalk.timeline.clientX(4.0)")
    box = page.locator("#tl-strip").bounding_box()
    page.mouse.click(x, box["y"] + 7)
    page.wait_for_selector("#tl-key:not([hidden])")
    assert "4.00 s" in page.inner_text("#tl-key")
    assert "knee flexion alpha = 1.2" in page.inner_text("#tl-key")


def print_work(page: Any, what: str, frames: int = 90) -> None:
    """The page's CPU time per display frame over its last ``frames`` frames (printed with
    -s; a figure, not a test: it depends on the machine)."""
    got = page.evaluate(f"[window.freewalk.work.slice(-{frames}), "
                        f"window.freewalk.timelineWork.slice(-{frames})]")
    work, timeline = (sorted(x) for x in got)
    print(f"\npage CPU per frame {what}: median {work[len(work) // 2]:.2f} ms, p95 "
          f"{work[int(0.95 * len(work))]:.2f} ms (the timeline's part: median "
          f"{timeline[len(timeline) // 2]:.3f} ms, p95 {timeline[int(0.95 * len(timeline))]:.3f}"
          f" ms) over {len(work)} frames; headless chromium, software WebGL")


def test_play_runs_in_real_time(page: Any) -> None:
    page.evaluate("window.freewalk.timeline.seek(0.5)")
    page.click("#tl-play")
    got = page.evaluate("""() => new Promise((done) => {
      const tl = window.freewalk.timeline; const t0 = tl.t; const w0 = performance.now();
      setTimeout(() => done({dt: tl.t - t0, wall: (performance.now() - w0) / 1000}),
                 2000); })""")
    print_work(page, "while playing a take")
    page.click("#tl-play")
    assert got["dt"] == pytest.approx(got["wall"], abs=0.15)
    page.select_option("#tl-speed", "0.25")  # slow motion
    page.click("#tl-play")
    slow = page.evaluate("""() => new Promise((done) => {
      const tl = window.freewalk.timeline; const t0 = tl.t; const w0 = performance.now();
      setTimeout(() => done({dt: tl.t - t0, wall: (performance.now() - w0) / 1000}),
                 2000); })""")
    page.click("#tl-play")
    page.select_option("#tl-speed", "1")
    assert slow["dt"] == pytest.approx(0.25 * slow["wall"], abs=0.1)
    # the timeline's own calls, timed over many (the frame times above include the time the
    # page's thread waits for a core on a loaded machine)
    calls = page.evaluate("""() => { const tl = window.freewalk.timeline; const n = tl.clip.frames;
      let t0 = performance.now();
      for (let i = 0; i < n; i++) { tl.t = (i + 1) / 60; tl.frame(); }
      const frame = (performance.now() - t0) / n;
      t0 = performance.now();
      for (let i = 0; i < n; i++) { tl.t = (i + 1) / 60; tl.draw(); }
      return {frame, draw: (performance.now() - t0) / n, n}; }""")
    print(f"timeline per call: a take's frame {1000 * calls['frame']:.1f} us, the strip "
          f"{1000 * calls['draw']:.1f} us (mean over {calls['n']} frames)")


def test_the_keyboard_steps_frames(page: Any) -> None:
    page.evaluate("window.freewalk.timeline.seek(3.0)")
    page.focus("#tl-strip")
    page.keyboard.press("ArrowRight")
    assert page.evaluate("window.freewalk.timeline.t") == pytest.approx(3.0 + 1 / 60)
    page.keyboard.press("Shift+ArrowLeft")
    assert page.evaluate("window.freewalk.timeline.t") == pytest.approx(3.0 - 9 / 60)
    page.wait_for_function("window.freewalk.shown.index === 170")  # the frame at 2.85 s


def test_trim_then_save_gives_the_trimmed_take(page: Any) -> None:
    y = strip_y(page)
    for handle, t in (("tIn", 2.0), ("tOut", 6.0)):
        x0 = page.evaluate(f"window.freewalk.timeline.clientX(window.freewalk.timeline.{handle})")
        x1 = page.evaluate(f"window.freewalk.timeline.clientX({t})")
        page.mouse.move(x0, y)
        page.mouse.down()
        page.mouse.move((x0 + x1) / 2, y)
        page.mouse.move(x1, y)
        page.mouse.up()
    t_in, t_out = page.evaluate("[window.freewalk.timeline.tIn, window.freewalk.timeline.tOut]")
    assert 1.8 < t_in < 2.2 and 5.8 < t_out < 6.2
    with page.expect_download() as dl:
        page.click("#tl-save")
    take = parse_take(Path(dl.value.path()).read_text())
    assert take.duration == pytest.approx(t_out - t_in, abs=1e-6)
    original = load_take(EXAMPLE)
    expect = [Key(t=max(0.0, k.t - t_in), message=k.message) for k in original.keys
              if k.t <= t_out]
    assert [k.message for k in take.keys] == [k.message for k in expect]
    assert [k.t for k in take.keys] == pytest.approx([k.t for k in expect], abs=1e-6)
    with page.expect_download() as dl:
        page.click("#tl-bvh")
    bvh = Path(dl.value.path()).read_text()
    assert f"\nFrames: {round((t_out - t_in) * 60)}\n" in bvh


def test_the_timeline_fits_a_narrow_view(page: Any) -> None:
    # at 1024 px the view is 664 px wide: the timeline keeps its buttons on one row, under the
    # 3D view and over the plots, overlapping neither
    page.set_viewport_size({"width": 1024, "height": 700})
    try:
        page.wait_for_timeout(300)
        box = {sel: page.eval_on_selector(sel, "e => e.getBoundingClientRect().toJSON()")
               for sel in ("#scene", "#timeline", "#plots", "#tl-csv", "#tl-review", "#view")}
        assert box["#timeline"]["top"] >= box["#scene"]["bottom"] - 0.5
        assert box["#timeline"]["bottom"] <= box["#plots"]["top"] + 0.5
        for sel in ("#tl-csv", "#tl-review"):
            assert box[sel]["right"] <= box["#view"]["right"]
            assert box[sel]["height"] < 24  # one line of text
    finally:
        page.set_viewport_size({"width": 1280, "height": 800})
