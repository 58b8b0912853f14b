"""Fit the ``calibrated`` control-point table to the shipped Schwartz 2008 data.

Usage (from the repository root)::

    .venv/bin/python scripts/make_calibrated.py [--check]

Fits hip, knee and ankle control points (Appendix B structure) at the five speed groups
(adult of 1.75 m, VR per ``freewalk.fitting.measured.group_vr``), the temporal coefficients
(3.3) to the measured foot-off fractions, P and the pelvis / thorax amplitude scales,
starting from ``boulic1990`` (:func:`freewalk.fitting.fit.fit_table`), then writes
``src/freewalk/model/trajectories/tables/calibrated.json`` in the layout of
:func:`freewalk.model.trajectories.table.table_json` (to a temporary file, then renamed).
Prints the RMSE per group and the stance residuals. With ``--check`` nothing is written; the
exit status says whether the shipped file is up to date.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from freewalk.fitting.carry import CARRIED
from freewalk.fitting.fit import fit_table
from freewalk.fitting.measured import (
    REFERENCE_HEIGHT,
    group_vr,
    schwartz_curves,
    schwartz_spatiotemporal,
)
from freewalk.io.atomic import atomic_output
from freewalk.model.trajectories import load_table
from freewalk.model.trajectories.table import table_json

ROOT = Path(__file__).resolve().parents[1]
OUTPUT = ROOT / "src" / "freewalk" / "model" / "trajectories" / "tables" / "calibrated.json"
SOURCE = (
    "Fitted by scripts/make_calibrated.py (freewalk.fitting) to the mean curves of Schwartz MH, "
    "Rozumalski A, Trost JP (2008) The effect of walking speed on the gait of typically "
    "developing children, J Biomech 41(8):1639-1650 (five speed groups, shipped in "
    "freewalk/data, CC BY-SA 4.0), scaled to an adult of 1.75 m (VR = v^ sqrt(g / 0.53 H)); "
    "started from and completed by the boulic1990 table (Boulic, Magnenat-Thalmann and "
    "Thalmann 1990)."
)


def build() -> dict[str, Any]:
    """The calibrated table as a JSON-ready dict."""
    return fit_table(
        schwartz_curves(),
        group_vr(REFERENCE_HEIGHT),
        schwartz_spatiotemporal()["foot_off_fraction"],
        name="calibrated",
        base=load_table("boulic1990"),
        source=SOURCE,
    )


def report(table: dict[str, Any]) -> None:
    fit = table["fit"]
    print(f"{'group':>10} {'VR':>6} {'hip':>6} {'knee':>6} {'ankle':>6}  stance model/meas")
    for g, info in fit["groups"].items():
        r = info["rmse_deg"]
        st = info.get("stance", {})
        stance = (f"{st['model']:.3f}/{st['measured']:.3f} ({st['residual']:+.3f})"
                  if st else "-")
        print(f"{g:>10} {info['vr']:6.3f} {r['hip_flexion']:6.2f} {r['knee_flexion']:6.2f} "
              f"{r['ankle_dorsiflexion']:6.2f}  {stance}")
    print("RMSE in degrees (clinical conventions).")
    for curve, why in fit["points_added"].items():
        print(f"added to {curve}: {why}")
    print(f"temporal: {table['temporal']}, spatial: {table['spatial']}, "
          f"clinical: {table['clinical']}")
    carried = fit.get("carried_legs", {})
    if carried:
        print("carried legs: stance ankle drift over mid-support (fraction of the body's "
              "speed) and RMSE (deg), before -> after:")
    for vr, d in carried.items():
        rmse = ", ".join(f"{c.split('_')[0]} {d[c + '_rmse_before']:.2f} -> "
                         f"{d[c + '_rmse_after']:.2f}" for c in CARRIED)
        print(f"  VR {vr}: drift {d['drift_before']:+.3f} -> {d['drift_after']:+.3f}, {rmse}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true",
                        help="do not write; fail if the shipped table differs")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    table = build()
    report(table)
    text = table_json(table)
    json.loads(text)  # the layout is valid JSON
    print(f"fitted in {time.perf_counter() - start:.1f} s")
    if args.check:
        same = OUTPUT.read_text() == text
        print(f"{OUTPUT}: {'up to date' if same else 'OUT OF DATE'}")
        return 0 if same else 1
    with atomic_output(OUTPUT) as tmp:
        tmp.write_text(text)
    print(OUTPUT)
    return 0


if __name__ == "__main__":
    sys.exit(main())
