"""Screenshots of keyframes on the designer's timeline for docs/designer.md.

Starts the designer on a free loopback port, opens it in headless Debian chromium (Playwright),
makes a new take of 8 s and keys it through the page's own controls (their Key buttons, at the
head's time): walking speed, knee flexion alpha twice, ankle flexion beta, two styles; then
scrubs to 5 s, clicks a key and saves the page (``designer_keys.png``, 1440x880), a close-up
of the timeline (``designer_keys_strip.png``) and the page at 1280x720
(``designer_keys_720.png``) to ``docs/images``.

    .venv/bin/python scripts/make_keyframe_screenshots.py [--out docs/images]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from freewalk.designer.server import ThreadedServer

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run",
        "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
SECONDS = 8.0
KEYS: list[tuple[float, str, str, str | float]] = [
    # (time s, parameter, control, value)
    (1.0, "vr", "#vr", 1.5),
    (2.0, "knee_flexion.alpha", "#p-knee_flexion-alpha-0", 1.5),
    (3.0, "style", "#style-select", "tired"),
    (4.0, "ankle_flexion.beta", "#p-ankle_flexion-beta-0", 6.0),
    (5.5, "knee_flexion.alpha", "#p-knee_flexion-alpha-0", 0.8),
    (6.5, "style", "#style-select", "proud"),
]
HEAD = 5.0
SELECTED = ("knee_flexion.alpha", 1)
"""The key clicked for the pictures: its lane and its place in the lane."""


def rendered(page: Any) -> None:
    page.wait_for_function("window.freewalk.timeline.active && !window.freewalk.timeline.stale"
                           " && !window.freewalk.timeline.rendering", timeout=120_000)


def key(page: Any, t: float, param: str, control: str, value: str | float) -> None:
    page.evaluate(f"window.freewalk.timeline.seek({t})")
    if isinstance(value, str):
        page.select_option(control, value)
    else:
        page.eval_on_selector(control, f"e => {{ e.value = {value}; "
                              "e.dispatchEvent(new Event('input')); }")
    sel = f"button.key-btn[data-param='{param}']"
    page.eval_on_selector(sel, "e => { const d = e.closest('details'); if (d) d.open = true; }")
    page.click(sel)
    rendered(page)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/images", help="folder for the PNG files")
    args = ap.parse_args(argv)
    if not Path(CHROMIUM).is_file():
        print(f"error: {CHROMIUM} is missing (apt-get install -y chromium)", file=sys.stderr)
        return 2
    from playwright.sync_api import sync_playwright

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with ThreadedServer() as srv, sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
        page = browser.new_page(viewport={"width": 1440, "height": 880})
        page.goto(srv.url + "?scale=1&aa=1")
        page.wait_for_function("window.freewalk && window.freewalk.ready && "
                               "window.freewalk.frame && window.freewalk.plots.data",
                               timeout=20_000)
        page.fill("#tl-new-s", str(SECONDS))
        page.click("#tl-new")
        rendered(page)
        for t, param, control, value in KEYS:
            key(page, t, param, control, value)
        page.evaluate("""() => { for (const d of document.querySelectorAll('details'))
            d.open = d.querySelector('summary').textContent === 'Legs'; }""")
        page.evaluate(f"window.freewalk.timeline.seek({HEAD})")
        lane, i = SELECTED
        page.locator(f"#tl-lanes .tl-lane[data-param='{lane}'] .kf").nth(i).click()
        page.wait_for_selector("#tl-keyedit:not([hidden])")
        time.sleep(0.5)
        page.screenshot(path=str(out / "designer_keys.png"))
        view = page.locator("#view").bounding_box()
        editor = page.locator("#tl-keyedit").bounding_box()
        strip = page.locator("#timeline").bounding_box()
        assert view is not None and editor is not None and strip is not None
        top = editor["y"] - 6
        page.screenshot(path=str(out / "designer_keys_strip.png"), clip={
            "x": view["x"], "y": top, "width": view["width"],
            "height": strip["y"] + strip["height"] - top + 4})
        page.set_viewport_size({"width": 1280, "height": 720})
        time.sleep(0.8)
        page.screenshot(path=str(out / "designer_keys_720.png"))
        take = page.evaluate("window.freewalk.timeline.take")
        print(f"{out}/designer_keys*.png: a take of {take['duration']:g} s with "
              f"{len(take['keys'])} keys, the head at {HEAD} s")
        browser.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
