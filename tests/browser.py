"""The designer's page in Debian's chromium (Playwright), shared by the browser tests."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest

CHROMIUM = os.environ.get("FREEWALK_CHROMIUM", "/usr/bin/chromium")
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run",
        "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
"""Headless software WebGL (no GPU here), no background traffic."""


@contextmanager
def designer_page(url: str, ready: str, console_errors: bool = False) -> Iterator[Any]:
    """The page at ``url`` at 1280x800, once the JavaScript condition ``ready`` holds; page
    errors (and, with ``console_errors``, console errors) are collected in ``page.errors`` and
    must be none when the page closes."""
    if not Path(CHROMIUM).is_file():
        pytest.fail(f"chromium is missing at {CHROMIUM}: install it (apt-get install -y "
                    "chromium) to run the designer's browser tests", pytrace=False)
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("the Python package playwright is missing (pip install -e '.[dev]')",
                    pytrace=False)
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
        context = browser.new_context(viewport={"width": 1280, "height": 800},
                                      accept_downloads=True)
        pg: Any = context.new_page()  # a Page given the ``errors`` attribute below
        errors: list[str] = []
        pg.on("pageerror", lambda exc: errors.append(str(exc)))
        if console_errors:
            pg.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        pg.errors = errors  # (a test that provokes a refused request takes its line out)
        pg.goto(url)
        pg.wait_for_function(ready, timeout=20_000)
        yield pg
        browser.close()
    assert not errors, f"errors in the page: {errors}"
