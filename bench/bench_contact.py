"""Issue 4 measures: foot sliding, penetration and the personality kept (RMSE to the coach),
with and without correction, for VR 0.3, 1.0, 1.8, 2.5 on a line and on circle:2, for the
default gait and every shipped style, at 60 fps; then the same on a height field with a 10 %
ramp and 3 cm bumps (constraint 5). Prints a table and whether each target holds:
mean sliding <= 0.5 mm/frame, max <= 2 mm, penetration <= 1 mm, RMSE to the coach <= 5 deg
(constraints 3 and 4). Last, the same measures for walkers stepped frame by frame (the
designer's and crowds' code path, constraint 3), each style at its own settings but the VR."""

from __future__ import annotations

import sys
import time
from dataclasses import replace

from freewalk.floor import ramp_and_bumps
from freewalk.metrics import contact_measures
from freewalk.motion import record, walk_clip
from freewalk.path import Path
from freewalk.personify import BUILTIN_STYLES, load_style
from freewalk.schedule import parse_schedule
from freewalk.walker import Walker

VRS = (0.3, 1.0, 1.8, 2.5)
PATHS = (("line", Path.line()), ("circle:2", Path.circle(2.0)))
SECONDS = 8.0
STEPPED_SECONDS = 5.0


def row(label: str, m: object, floor: object = None) -> tuple[bool, str]:
    r = contact_measures(m, floor)  # type: ignore[arg-type]
    ok = (r.sliding_mean_mm <= 0.5 and r.sliding_max_mm <= 2.0 and r.penetration_mm <= 1.0
          and r.coach_rmse_deg <= 5.0)
    return ok, (f"{label:44s} {r.sliding_mean_mm:7.3f} {r.sliding_max_mm:8.2f} "
                f"{r.penetration_mm:8.2f} {r.coach_rmse_deg:7.2f} {r.correction_jump_deg:6.1f}")


def main() -> None:
    styles = ("default", *[s for s in BUILTIN_STYLES if s != "neutral"])
    print(f"{'case':44s} {'slide':>7s} {'max':>8s} {'pen':>8s} {'rmse':>7s} {'jump':>6s}   "
          "(mm/frame, mm, mm, deg, deg/frame; jump: the correction's largest change between "
          "frames after the first 0.5 s, no target)")
    met = total = 0
    start = time.perf_counter()
    for style in styles:
        for name, path in PATHS:
            for vr in VRS:
                for c in (0, 3, 4):
                    m = walk_clip(SECONDS, 60, vr=parse_schedule(vr), path=path,
                                  style=None if style == "default" else style, constraint=c)
                    ok, text = row(f"{style} {name} VR {vr} C{c}", m)
                    if c:
                        total += 1
                        met += ok
                    print(text, "" if c == 0 else ("ok" if ok else "MISSED"))
                    sys.stdout.flush()
    floor = ramp_and_bumps()
    for vr in VRS:
        m = walk_clip(SECONDS, 60, vr=parse_schedule(vr), constraint=5, floor=floor)
        ok, text = row(f"ramp 10% + 3 cm bumps VR {vr} C5", m, floor)
        total += 1
        met += ok
        print(text, "ok" if ok else "MISSED")
    print(f"targets met in {met} of {total} corrected cases "
          f"({time.perf_counter() - start:.0f} s)")
    start = time.perf_counter()
    met = total = 0
    for style in styles:
        for name, path in PATHS:
            for vr in VRS:
                # the style without its own VR, so the walker starts at this one
                sty = None if style == "default" else replace(load_style(style), motor={})
                m = record(Walker(vr=vr, path=path, style=sty, constraint=3), STEPPED_SECONDS)
                ok, text = row(f"stepped {style} {name} VR {vr} C3", m)
                total += 1
                met += ok
                print(text, "ok" if ok else "MISSED")
                sys.stdout.flush()
    print(f"stepped walkers: targets met in {met} of {total} cases "
          f"({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
