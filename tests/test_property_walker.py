"""Property: random live changes over random steps never break a walker (issue 9).

A schedule draws setter calls (VR, speed, LcR, fc including 0, Dc, LcR with fc, styles,
every personification value, constraint and supports switches, paths, the response) with
values valid and invalid (out of range, NaN, wrong types, wrong shapes), between steps of
0 to 0.1 s. After every call: a refusal is a FreewalkError and leaves the walker able to
step; after every step, the pose is finite, the phases are in [0, 1), the corrected legs are
within the IK joint limits (freewalk.walking.ik.LIMITS_DEG), and time, t%, dR and dP never go back.

Most examples use constraint 0 (a corrected step costs about 7 ms); a tenth start with
constraint 3, and the schedule may switch constraints. The walker property runs the profile's
examples (2,000 in ci, about 30 s). The crowd property (examples of about 25 ms) runs 1,000
in ci: its own concern, per-walker values for crowds of 1 to 4, is caught within them.
Deliberate bugs (monkeypatched in a throwaway script, session 14), each caught by the crowd
property at 2,000 examples, then at 1,000 (the example that caught it): a list of n + 1 values
passing per_walker's shape check (129, then 28), set_dc without its shape check (42, 193),
step accepting a dt down to -1 s (53, 493; 500 examples caught it at 493 too, too near their
end to be kept). NaN or 10 times the range passing per_walker, and set_lcr's VR check removed
or made after its change, were caught by neither count."""

from __future__ import annotations

import contextlib
import copy
import math
from typing import Any

import numpy as np
from conftest import ci_examples
from hypothesis import given
from hypothesis import strategies as st

from freewalk.errors import FreewalkError
from freewalk.model.personify import BUILTIN_STYLES
from freewalk.model.trajectories import ALL_TRAJECTORIES
from freewalk.paths import Path
from freewalk.walking.crowd import Crowd, Walker
from freewalk.walking.ik import LIMITS_DEG
from freewalk.walking.records import Pose

TEMPLATES = {0: Walker(constraint=0), 3: Walker(constraint=3)}
CROWDS = {n: Crowd(n, constraint=0, height=np.linspace(1.5, 1.9, n)) for n in range(1, 5)}
LIMITS = np.radians(LIMITS_DEG)
PATHS = [Path.line(), Path.circle(0.5), Path.circle(3.0),
         Path.from_points([[0, 0], [2, 0], [3, 1], [3, 3]], alpha=0.5)]


def number(low: float, high: float) -> st.SearchStrategy[Any]:
    """Mostly valid values in [low, high], sometimes the ends, beyond them or not numbers."""
    return st.one_of(
        st.floats(low, high), st.floats(low, high), st.floats(low, high),
        st.sampled_from([low, high]),
        st.floats(-1e6, 1e6),
        st.sampled_from([math.nan, math.inf, -math.inf, "1.0", True, None, [], [1.0, 2.0],
                         [[1.0]], {}]),
    )


def per_walker(n: int, low: float, high: float) -> st.SearchStrategy[Any]:
    return st.one_of(number(low, high), st.lists(st.floats(low, high), min_size=n, max_size=n),
                     st.lists(st.floats(low, high), min_size=0, max_size=n + 2))


def operation(n: int) -> st.SearchStrategy[tuple[str, tuple[Any, ...]]]:
    traj = st.sampled_from([*ALL_TRAJECTORIES, "bogus"])
    kind = st.sampled_from(["alpha", "beta", "noise_amplitude", "noise_smoothing"])
    return st.one_of(
        st.tuples(st.just("set_vr"), st.tuples(per_walker(n, 0.0, 3.0))),
        st.tuples(st.just("set_speed"), st.tuples(per_walker(n, 0.0, 3.0))),
        st.tuples(st.just("set_lcr"), st.tuples(per_walker(n, 0.0, 2.34))),
        st.tuples(st.just("set_fc"), st.tuples(st.one_of(st.just(0.0),
                                                          per_walker(n, 0.0, 5.0)))),
        st.tuples(st.just("set_dc"), st.tuples(st.one_of(st.just(math.inf),
                                                          per_walker(n, 0.2, 5.0)))),
        st.tuples(st.just("set_lcr_fc"), st.tuples(per_walker(n, 0.0, 2.33),
                                                   per_walker(n, 0.0, 5.0))),
        st.tuples(st.just("set_style"), st.tuples(st.sampled_from([*BUILTIN_STYLES, "Proud",
                                                                   "", 3]))),
        st.tuples(st.just("personify"), st.tuples(traj, kind, st.one_of(
            number(-3.0, 3.0), st.lists(st.floats(-90, 90), min_size=2, max_size=2),
            number(0.05, 10.0)))),
        st.tuples(st.just("set_constraint"), st.tuples(st.one_of(
            st.sampled_from([0, 0, 0, 1, 2, 3, 4, 5]), st.sampled_from([-1, 6, 1.5, "3", None,
                                                                        True])))),
        st.tuples(st.just("set_phases"), st.tuples(st.sampled_from([True, False, "no", 1]))),
        st.tuples(st.just("with_path"), st.tuples(st.one_of(
            st.sampled_from(PATHS), st.sampled_from(["line", None, 3])), st.sampled_from(
                [None, True, False, "no"]))),
        st.tuples(st.just("response"), st.tuples(number(0.0, 2.0))),
    )


STEP = st.one_of(st.just(0.0), st.floats(0.0, 0.1), st.just(0.1), st.just(1 / 60),
                 st.sampled_from([-0.01, math.nan, "x", 11.0]))


def schedule(n: int) -> st.SearchStrategy[list[tuple[str, tuple[Any, ...]]]]:
    step = st.tuples(st.just("step"), st.tuples(STEP))
    return st.lists(st.one_of(operation(n), step), min_size=1, max_size=3)


def apply(w: Crowd, name: str, args: tuple[Any, ...]) -> None:
    if name == "personify":
        traj, kind, value = args
        w.set_personification(traj, **{kind: value})
    elif name == "response":
        w.response = args[0]
    else:
        getattr(w, name)(*args)


class Progress:
    """What must never go back, and the checks of every pose."""

    def __init__(self, w: Crowd) -> None:
        self.values = self.read(w)

    @staticmethod
    def read(w: Crowd) -> list[Any]:
        st_ = w.state
        return [st_.time, st_.t_pct.copy(), st_.d_rel.copy(), st_.d_pers.copy()]

    def check(self, w: Crowd, pose: Pose) -> None:
        assert np.isfinite(pose.positions).all() and np.isfinite(pose.rotations).all()
        assert np.isfinite(pose.sites).all() and np.isfinite(pose.residual).all()
        assert ((pose.phase >= 0.0) & (pose.phase < 1.0)).all()
        if w.options.constraint != 0:
            q = w.state.support.last_q
            held = np.asarray(pose.contact)[..., None] & np.ones(q.shape, dtype=bool)
            inside = (q >= LIMITS[:, 0] - 1e-9) & (q <= LIMITS[:, 1] + 1e-9)
            assert inside[held].all(), q
        now = self.read(w)
        assert now[0] >= self.values[0]
        for before, after in zip(self.values[1:], now[1:], strict=True):
            assert (after >= before - 1e-12).all(), (before, after)
        self.values = now


def run(w: Crowd, plan: list[tuple[str, tuple[Any, ...]]]) -> None:
    progress = Progress(w)
    for name, args in plan:
        if name == "step":
            try:
                pose = w.step(*args)
            except FreewalkError:
                dt = args[0]
                assert not (isinstance(dt, float) and 0.0 <= dt <= 10.0), dt
                continue
            progress.check(w, pose)
            continue
        with contextlib.suppress(FreewalkError):  # a refusal must leave a walker that steps
            apply(w, name, args)
        progress.check(w, w.step(1 / 60))


@given(st.integers(0, 9), schedule(1))
def test_property_live_changes_never_break_a_walker(which: int, plan: list[Any]) -> None:
    w = copy.deepcopy(TEMPLATES[3 if which == 0 else 0])
    run(w, plan)


@ci_examples(1000)
@given(st.integers(1, 4).flatmap(lambda n: st.tuples(st.just(n), schedule(n))))
def test_property_live_changes_never_break_a_crowd(drawn: tuple[int, list[Any]]) -> None:
    n, plan = drawn
    c = copy.deepcopy(CROWDS[n])
    run(c, plan)
    assert c.state.gait.vr.shape == (n,) and c.state.target.lcr.shape == (n,)
    assert c.pose().positions.shape == (n, 21, 3)
