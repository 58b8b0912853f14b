"""CPU time a step of some functions of a crowd's step (issue 12's crowd of 10,000 at a
constraint): each named ``module:function`` is wrapped with a timer, the crowd walks its first
``--warm`` steps, then ``--steps`` more are timed, one compiled thread. A function called
from a compiled kernel is not seen; a module's own calls of it are (a module attribute looked
up at each call).

    python bench/bench_step_functions.py freewalk.walking.plan:_pivot_strike \\
        freewalk.walking.supports:_lay [--n 10000] [--constraint 3] [--label TEXT]

Run it alternately on two trees (``PYTHONPATH=TREE/src``): the functions' times are read in
the same process as the step's, so a busy machine moves both alike.
"""

from __future__ import annotations

import argparse
import importlib
import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from freewalk import threads
from freewalk.walking.crowd import Crowd


def timed(spec: str, spent: dict[str, float]) -> None:
    """Wrap ``module:function`` so that its CPU time adds to ``spent[spec]``."""
    module_name, name = spec.split(":")
    module = importlib.import_module(module_name)
    original: Callable[..., Any] = getattr(module, name)
    spent[spec] = 0.0

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        start = time.process_time()
        try:
            return original(*args, **kwargs)
        finally:
            spent[spec] += time.process_time() - start

    setattr(module, name, wrapper)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("functions", nargs="+", help="module:function, e.g. "
                    "freewalk.walking.plan:_pivot_strike")
    ap.add_argument("--n", type=int, default=10_000, help="walkers (default 10,000)")
    ap.add_argument("--constraint", type=int, default=3, choices=range(6))
    ap.add_argument("--warm", type=int, default=150, help="steps before the timing")
    ap.add_argument("--steps", type=int, default=30, help="steps timed")
    ap.add_argument("--label", default="", help="printed first (e.g. the tree's name)")
    args = ap.parse_args()
    if args.n < 1 or args.steps < 1 or args.warm < 0:
        ap.error("--n and --steps must be at least 1, --warm at least 0")
    threads.set_threads(1)
    spent: dict[str, float] = {}
    for spec in args.functions:
        timed(spec, spent)
    n = args.n
    crowd = Crowd(n, vr=np.linspace(0.3, 2.5, n), lane=np.arange(n) * 0.8,
                  constraint=args.constraint)
    for _ in range(args.warm):
        crowd.step(1 / 60)
    for spec in spent:
        spent[spec] = 0.0
    start = time.process_time()
    for _ in range(args.steps):
        crowd.step(1 / 60)
    step = (time.process_time() - start) / args.steps * 1e3
    parts = ", ".join(f"{spec.split(':')[1]} {t / args.steps * 1e3:.3f}"
                      for spec, t in spent.items())
    print(f"{args.label} C{args.constraint} n {n}: {parts} ms a step (the step {step:.1f} ms), "
          f"load {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
