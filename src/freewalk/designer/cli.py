"""``freewalk design``: the real-time gait designer in the browser.

Importing this module needs nothing beyond the standard library; the server's dependencies
(the ``designer`` extra: FastAPI, uvicorn, websockets) load when the command runs.
"""

from __future__ import annotations

import argparse
import sys


def add_design_command(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register ``freewalk design`` on an argparse subparsers object (handler in ``func``)."""
    p = subparsers.add_parser(
        "design", help="the real-time gait designer: a web page to shape the walk live"
    )
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default loopback)")
    p.add_argument("--port", type=int, default=8000, help="TCP port (default 8000; 0 = any)")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser")
    p.add_argument("--vr", type=float, default=1.0, help="initial relative velocity VR, Tj/s")
    p.add_argument("--height", type=float, default=1.75, help="body height H, m (0.5..2.5)")
    p.add_argument("--model", default="calibrated", help="calibrated or boulic1990")
    p.add_argument("--style", help="initial style: a shipped name or a JSON file")
    p.add_argument("--constraint", type=int, default=3,
                   help="initial support constraint 0-5 (default 3: planted feet; 0 = none)")
    p.add_argument("--allow-origin", action="append", default=[], metavar="ORIGIN",
                   help="also accept pages from this origin (e.g. http://studio.lan:8000; "
                        "repeatable). By default only the designer's own page may connect")
    p.set_defaults(func=cmd_design)


def cmd_design(args: argparse.Namespace) -> int:
    try:
        from freewalk.designer.server import bind, serve
        from freewalk.designer.session import Session
    except ImportError as exc:
        print(f"freewalk design: error: {exc.name or exc} is missing; install the designer "
              "extra: pip install 'freewalk[designer]'", file=sys.stderr)
        return 2
    if not 0 <= args.port <= 65535:
        print(f"freewalk design: error: --port={args.port} is not a TCP port", file=sys.stderr)
        return 2
    for origin in args.allow_origin:
        if not origin.startswith(("http://", "https://")) or origin.count("/") != 2:
            print(f"freewalk design: error: --allow-origin={origin!r} is not an origin: "
                  "expected scheme://host[:port], e.g. http://studio.lan:8000",
                  file=sys.stderr)
            return 2
    session = Session(height=args.height, vr=args.vr, model=args.model, style=args.style,
                      constraint=args.constraint)
    try:
        sock = bind(args.host, args.port)
    except OSError as exc:
        print(f"freewalk design: error: cannot listen on {args.host}:{args.port}: {exc}",
              file=sys.stderr)
        return 2
    try:
        return serve(args.host, args.port, open_browser=not args.no_browser, session=session,
                     allow_origins=args.allow_origin, sock=sock)
    except KeyboardInterrupt:
        print("freewalk designer: stopped", flush=True)
        return 130
    except OSError as exc:
        print(f"freewalk design: error: {exc}", file=sys.stderr)
        return 1
