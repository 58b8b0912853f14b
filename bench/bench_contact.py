"""Contact and smoothness of the correction (issues 4 and 10), printed per case.

Cases: the default gait and every shipped style, VR 0.3, 0.6, 1.0, 1.4, 1.8, 2.5 on a line
and on circle:2, constraints 3 and 4 (clips at 60 fps, 8 s), a VR ramp 0.5 -> 2.3, the 10 %
ramp with 3 cm bumps under constraint 5; then walkers stepped frame by frame (the designer's
and crowds' code path, constraint 3). Each corrected walk is measured against its coach (the
same walk with constraint 0). Columns:

* slide, max (mm/frame, mm), pen (mm), rmse (deg): issue 4's targets, mean sliding <= 0.5,
  max <= 2, penetration <= 1, RMSE to the coach <= 5;
* jit x, pop x: jitter and the largest second difference of any joint, as multiples of the
  coach's (issue 10: <= 1.25 and <= 1.5);
* jump (deg): the correction's largest change of a leg angle between frames after 0.5 s
  (issue 10: <= 3);
* land (mm): how much further a landing foot moves than the coach's own in the frame it
  lands (issue 10: <= 0);
* cost x: the corrected clip's CPU time over the coach clip's (issue 10: <= 1.5), the best
  of ``--repeat N`` runs of each (1 by default: an 8 s clip takes 20 to 150 ms, so on a
  machine shared with other work one run's ratio can be off by a factor of two; run with
  FREEWALK_THREADS=1 for one core's cost);
* skate / pen / float: PhysDiff's ground measures on the feet's support points, mm
  (PhysDiff's best published: 0.42 / 0.90 / 1.37).

Last, the cost of a long clip: 10 minutes at 60 fps (VR 1.4), uncorrected and corrected, CPU
time, against the figures of the day issue 10 was filed (2.1 s and 7.0 s): the target's ratio
and its intent (a corrected clip as cheap as the uncorrected one was then) side by side.

``--quick`` runs the default gait and two styles at three speeds only.
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from typing import Any

from freewalk.model.floor import Floor, ramp_and_bumps
from freewalk.model.personify import BUILTIN_STYLES, load_style
from freewalk.paths import Path
from freewalk.walking.clip import Motion, record, walk_clip
from freewalk.walking.crowd import Walker
from freewalk.walking.metrics import contact_measures, physdiff_measures, smoothness_measures
from freewalk.walking.schedule import parse_schedule

VRS = (0.3, 0.6, 1.0, 1.4, 1.8, 2.5)
PATHS = (("line", Path.line()), ("circle:2", Path.circle(2.0)))
SECONDS = 8.0
STEPPED_SECONDS = 5.0
HEADER = (f"{'case':40s} {'slide':>6s} {'max':>5s} {'pen':>5s} {'rmse':>5s} {'jit x':>6s} "
          f"{'pop x':>6s} {'jump':>5s} {'land':>6s} {'cost x':>6s} {'skate':>5s} {'pen':>5s} "
          f"{'float':>5s}  issue 4 / issue 10")


class Tally:
    def __init__(self) -> None:
        self.cases = self.contact_ok = self.smooth_ok = 0

    def line(self, label: str, m: Motion, coach: Motion, cost: float,
             floor: Floor | None = None) -> str:
        r = contact_measures(m, floor)
        s = smoothness_measures(m, coach)
        p = physdiff_measures(m, floor)
        ok4 = (r.sliding_mean_mm <= 0.5 and r.sliding_max_mm <= 2.0 and r.penetration_mm <= 1.0
               and r.coach_rmse_deg <= 5.0)
        ok10 = (s.jitter_ratio <= 1.25 and s.pop_ratio <= 1.5 and r.correction_jump_deg <= 3.0
                and s.landing_excess_mm <= 0.0 and (cost != cost or cost <= 1.5))
        self.cases += 1
        self.contact_ok += ok4
        self.smooth_ok += ok10
        return (f"{label:40s} {r.sliding_mean_mm:6.3f} {r.sliding_max_mm:5.2f} "
                f"{r.penetration_mm:5.2f} {r.coach_rmse_deg:5.2f} {s.jitter_ratio:6.3f} "
                f"{s.pop_ratio:6.3f} {r.correction_jump_deg:5.2f} {s.landing_excess_mm:6.1f} "
                f"{cost:6.1f} {p.skate_mm:5.2f} {p.penetrate_mm:5.2f} {p.float_mm:5.2f}  "
                f"{'ok' if ok4 else 'MISSED'} / {'ok' if ok10 else 'MISSED'}")


REPEAT = 1
"""Runs of each clip whose least CPU time is its cost (``--repeat N``)."""


def timed(fn: Any, *args: Any, **kwargs: Any) -> tuple[Motion, float]:
    best = float("inf")
    for _ in range(REPEAT):
        start = time.process_time()
        m = fn(*args, **kwargs)
        best = min(best, time.process_time() - start)
    return m, best


def clips(tally: Tally, styles: tuple[str, ...], vrs: tuple[float, ...]) -> None:
    for style in styles:
        sty = None if style == "default" else style
        for name, path in PATHS:
            for vr in vrs:
                kw: dict[str, Any] = {"vr": parse_schedule(vr), "path": path, "style": sty}
                coach, t0 = timed(walk_clip, SECONDS, 60, constraint=0, **kw)
                for c in (3, 4):
                    m, t = timed(walk_clip, SECONDS, 60, constraint=c, **kw)
                    print(tally.line(f"{style} {name} VR {vr} C{c}", m, coach, t / t0))
                    sys.stdout.flush()
    kw = {"vr": parse_schedule("0:0.5,8:2.3")}
    coach, t0 = timed(walk_clip, SECONDS, 60, constraint=0, **kw)
    m, t = timed(walk_clip, SECONDS, 60, constraint=3, **kw)
    print(tally.line("default line VR ramp 0.5-2.3 C3", m, coach, t / t0))
    floor = ramp_and_bumps()
    for vr in vrs:
        kw = {"vr": parse_schedule(vr), "floor": floor}
        coach, t0 = timed(walk_clip, SECONDS, 60, constraint=0, **kw)
        m, t = timed(walk_clip, SECONDS, 60, constraint=5, **kw)
        print(tally.line(f"ramp 10% + 3 cm bumps VR {vr} C5", m, coach, t / t0, floor))


def stepped(tally: Tally, styles: tuple[str, ...], vrs: tuple[float, ...]) -> None:
    for style in styles:
        # the style without its own VR, so the walker starts at this one
        sty = None if style == "default" else replace(load_style(style), motor={})
        for name, path in PATHS:
            for vr in vrs:
                coach = record(Walker(vr=vr, path=path, style=sty, constraint=0),
                               STEPPED_SECONDS)
                m = record(Walker(vr=vr, path=path, style=sty, constraint=3), STEPPED_SECONDS)
                print(tally.line(f"stepped {style} {name} VR {vr} C3", m, coach, float("nan")))
                sys.stdout.flush()


ISSUE_DAY = (2.1, 7.0)
"""10 minutes at 60 fps, uncorrected and corrected, seconds, when issue 10 was filed."""


def long_clip_cost(repeat: int = 2) -> str:
    """The line comparing a 10-minute clip's cost with and without correction (CPU time, best
    of ``repeat``) with the issue's day."""
    best = {}
    for c in (0, 3):
        runs = []
        for _ in range(repeat):
            start = time.process_time()
            walk_clip(600.0, 60, vr=parse_schedule(1.4), constraint=c)
            runs.append(time.process_time() - start)
        best[c] = min(runs)
    return (f"10 min at 60 fps, VR 1.4: uncorrected {best[0]:.2f} s, corrected {best[3]:.2f} s "
            f"(cost x {best[3] / best[0]:.1f} [target <= 1.5]); when issue 10 was filed "
            f"{ISSUE_DAY[0]:.1f} s and {ISSUE_DAY[1]:.1f} s: the corrected clip now costs "
            f"{best[3] / ISSUE_DAY[0]:.2f}x the uncorrected one of then")


def main() -> None:
    global REPEAT
    quick = "--quick" in sys.argv
    if "--repeat" in sys.argv:
        REPEAT = int(sys.argv[sys.argv.index("--repeat") + 1])
    styles = ("default", "tired", "sneaking") if quick else (
        "default", *[s for s in BUILTIN_STYLES if s != "neutral"])
    vrs = (0.6, 1.4, 2.5) if quick else VRS
    # warm-up: the first correction loads numba and the compiled kernels (not a clip's cost)
    walk_clip(0.5, 60, vr=parse_schedule(1.0), constraint=3)
    print(HEADER)
    for label, run in (("clips", clips), ("stepped walkers", stepped)):
        tally = Tally()
        start = time.perf_counter()
        run(tally, styles, vrs)
        print(f"{label}: issue 4's targets met in {tally.contact_ok} of {tally.cases} cases, "
              f"issue 10's in {tally.smooth_ok} ({time.perf_counter() - start:.0f} s)")
    print(long_clip_cost())


if __name__ == "__main__":
    main()
