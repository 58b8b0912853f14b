"""Screenshots of the real-time designer (``freewalk design``) for the documentation.

Starts the designer on a free loopback port, opens it in headless Debian chromium (Playwright)
and saves the page at three speeds (VR 0.6, 1.4, 2.4), in two styles (proud, sneaking) and with
``examples/take.json`` loaded on the timeline (trimmed, a key mark clicked) to
``docs/images/designer_*.png``.

    .venv/bin/python scripts/make_designer_screenshots.py [--out docs/images] [--only timeline]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from freewalk.designer.server import ThreadedServer

TAKE = Path(__file__).resolve().parents[1] / "examples" / "take.json"
TIMELINE_SHOT = ("designer_timeline.png", 4.6, (1.0, 7.0), 4.0)
"""The timeline picture: its file, the head's time, the trim (in, out) and the key clicked
(seconds)."""
TIMELINE_720 = "designer_timeline_720.png"
"""The same page at 1280x720 (the smallest layout the page is tested at)."""

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run",
        "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]

SHOTS: list[tuple[str, list[dict[str, Any]], str | None]] = [
    ("designer_vr0.6.png", [{"type": "style", "name": "neutral"},
                            {"type": "set", "params": {"vr": 0.6}}], None),
    ("designer_vr1.4.png", [{"type": "style", "name": "neutral"},
                            {"type": "set", "params": {"vr": 1.4}}], None),
    ("designer_vr2.4.png", [{"type": "style", "name": "neutral"},
                            {"type": "set", "params": {"vr": 2.4}}], None),
    ("designer_style_proud.png", [{"type": "style", "name": "proud"}], "Arms"),
    ("designer_style_sneaking.png", [{"type": "style", "name": "sneaking"}], "Legs"),
]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/images", help="folder for the PNG files")
    ap.add_argument("--settle", type=float, default=3.0,
                    help="seconds of walking before each picture (foot prints, plots)")
    ap.add_argument("--only", choices=("styles", "timeline"),
                    help="make only the speed and style pictures, or only the timeline's")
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
        # Full resolution and antialiasing for the pictures (the live page may lower them).
        page.goto(srv.url + "?scale=1&aa=1")
        page.wait_for_function("window.freewalk && window.freewalk.ready && "
                               "window.freewalk.frame && window.freewalk.plots.data",
                               timeout=20_000)
        for name, messages, group in SHOTS if args.only != "timeline" else []:
            page.evaluate("window.freewalk.send({type: 'set', params: {response: 0.15}})")
            for m in messages:
                page.evaluate(f"window.freewalk.send({json.dumps(m)})")
            page.evaluate("window.freewalk.send({type: 'restart'})")
            page.evaluate("""(group) => { for (const d of document.querySelectorAll('details'))
                d.open = d.querySelector('summary').textContent === group; }""", group)
            time.sleep(args.settle)
            page.wait_for_function("Math.abs(window.freewalk.plots.data.vr - "
                                   "window.freewalk.frame.gait.vr_shape) < 0.02",
                                   timeout=10_000)
            time.sleep(0.3)
            path = out / name
            page.screenshot(path=str(path))
            g = page.evaluate("window.freewalk.frame.gait")
            print(f"{path}: VR {g['vr']:.2f}, stride {g['stride_m']:.2f} m, cadence "
                  f"{g['cadence_steps_min']:.0f} steps/min, style "
                  f"{page.evaluate('window.freewalk.state.style.name')}")
        if args.only != "styles":
            timeline_shot(page, out, args.settle)
            page.set_viewport_size({"width": 1280, "height": 720})
            time.sleep(0.5)
            page.screenshot(path=str(out / TIMELINE_720))
            print(f"{out / TIMELINE_720}: the same at 1280x720")
        browser.close()
    return 0


def timeline_shot(page: Any, out: Path, settle: float) -> None:
    """The example take loaded through the page's Load take control, trimmed, played for
    ``settle`` seconds up to the head's time (foot prints), and a key mark clicked."""
    name, head, (t_in, t_out), key = TIMELINE_SHOT
    page.set_input_files("#take-file", str(TAKE))
    page.wait_for_function("window.freewalk.timeline.active", timeout=120_000)
    page.evaluate(f"window.freewalk.timeline.setTrim({t_in}, {t_out});"
                  f"window.freewalk.timeline.seek({max(t_in, head - settle)})")
    page.evaluate("window.freewalk.timeline.togglePlay()")
    page.wait_for_function(f"window.freewalk.timeline.t >= {head}", timeout=60_000)
    page.evaluate("window.freewalk.timeline.togglePlay()")
    box = page.locator("#tl-strip").bounding_box()
    page.mouse.click(page.evaluate(f"window.freewalk.timeline.clientX({key})"), box["y"] + 8)
    time.sleep(0.5)
    path = out / name
    page.screenshot(path=str(path))
    print(f"{path}: take {TAKE.name} at {head} s, trimmed to {t_in}-{t_out} s")


if __name__ == "__main__":
    sys.exit(main())
