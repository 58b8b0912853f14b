"""The designer page's frame rate in headless chromium (software WebGL), printed.

The page is served by a designer server in this process and loaded with the options of the
browser test (tests/test_designer_browser.py: ``CHROMIUM``, ``ARGS``); after the render scale
settles the bench counts requestAnimationFrame callbacks for ``--seconds`` and prints the rate,
the render scale, the streamed frames per second the page received and its change -> frame
latency. On the 2-core CI machine, software WebGL renders 28-45 fps (60 needs a GPU,
docs/designer.md); the figure depends on the machine and its load, which is why no test
asserts it.

    python bench/bench_browser_fps.py [--seconds 5]
"""

from __future__ import annotations

import argparse
import importlib.util
from pathlib import Path
from types import ModuleType
from typing import Any

SETTLE_MS = 1500
"""Time given to the page's adaptive render scale before counting, milliseconds."""
BROWSER_TEST = Path(__file__).resolve().parents[1] / "tests" / "test_designer_browser.py"


def _browser_options() -> ModuleType:
    """The browser test's module, for its chromium path and launch arguments (one place)."""
    spec = importlib.util.spec_from_file_location("test_designer_browser", BROWSER_TEST)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def measure(seconds: float) -> dict[str, Any]:
    """Load the page, let it settle, count its frames for ``seconds``; return the figures."""
    from playwright.sync_api import sync_playwright

    from freewalk.designer.server import ThreadedServer

    options = _browser_options()
    with ThreadedServer() as server, sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=options.CHROMIUM, headless=True,
                                     args=options.ARGS)
        page = browser.new_context(viewport={"width": 1280, "height": 800}).new_page()
        page.goto(server.url)
        page.wait_for_function("window.freewalk && window.freewalk.ready && "
                               "window.freewalk.frame", timeout=60_000)
        page.wait_for_timeout(SETTLE_MS)
        out: dict[str, Any] = page.evaluate("""(ms) => new Promise((done) => {
          let n = 0; const t0 = performance.now();
          function f() { n++; const dt = performance.now() - t0;
            if (dt < ms) requestAnimationFrame(f); else done({fps: (n - 1) * 1000 / dt,
              streamed: window.freewalk.frameRate, scale: window.freewalk.view.scale}); }
          requestAnimationFrame(f); })""", seconds * 1000.0)
        lat = sorted(page.evaluate("window.freewalk.latencies") or [])
        out["latency_median_ms"] = lat[len(lat) // 2] if lat else float("nan")
        browser.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=5.0)
    args = ap.parse_args()
    out = measure(args.seconds)
    print(f"page frame rate: {out['fps']:.1f} fps over {args.seconds:g} s (render scale "
          f"{out['scale']:.2f}, {out['streamed']} streamed frames/s; headless chromium, "
          f"software WebGL); change -> frame {out['latency_median_ms']:.1f} ms median")


if __name__ == "__main__":
    main()
