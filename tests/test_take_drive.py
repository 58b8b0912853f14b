"""A take applied to an existing Walker (issue 13: "freewalk.Take, applied to a Walker or a
clip"): :meth:`freewalk.Take.drive` and its :class:`~freewalk.walking.take.TakePlayer`.

The player's poses are checked against :func:`~freewalk.walking.take.render_take` (the clip
of the same take) within the clip/stepped equivalence tolerance of
tests/test_walking_equivalence.py, and against a walker stepped here with the Walker's own
setters called at the keys' times (no take, no designer session)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from freewalk import Walker
from freewalk.errors import FreewalkError, TakeError
from freewalk.model.personify import load_style
from freewalk.walking.take import Take, load_take, render_take, take_from_dict

FPS = 60.0
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "take.json"
# keys: 2 s vr 1.8, 4 s knee_flexion alpha 1.2, 6 s style proud; start vr 1, constraint 3,
# response 0.4


def short_example(duration: float = 6.5) -> Take:
    """The example take cut at ``duration`` (its keys after it left out)."""
    data = load_take(EXAMPLE).to_dict()
    keys = [k for k in data["keys"] if k["t"] <= duration]
    return take_from_dict({**data, "duration": duration, "keys": keys})


def test_a_walker_driven_by_a_take_walks_as_the_take_s_clip() -> None:
    take = short_example()
    clip = render_take(take, FPS)
    walker = Walker(1.0, constraint=3, response=0.4)  # the take's start, built by hand
    player = take.drive(walker)
    stepped = np.array([player.step(1.0 / FPS).positions for _ in range(clip.frames)])
    assert player.walker is walker and player.done
    assert np.abs(stepped[0] - clip.positions[0]).max() < 5e-7
    assert np.abs(stepped[1:] - clip.positions[1:]).max() < 1e-9


def test_the_player_calls_the_walker_s_setters_at_the_keys_times() -> None:
    # the same walk with the Walker's own setters: each key before the first step that ends
    # after its time less half a frame (the designer's rule, docs/takes.md)
    take = short_example()
    player = take.drive(Walker(1.0, constraint=3, response=0.4))
    by_hand = Walker(1.0, constraint=3, response=0.4)
    proud = dataclasses.replace(load_style("proud"), motor={})  # (a style key keeps the speed)
    todo = [(2.0, lambda: by_hand.set_vr(1.8)),
            (4.0, lambda: by_hand.set_personification("knee_flexion", alpha=1.2)),
            (6.0, lambda: by_hand.set_style(proud))]
    worst = 0.0
    for _ in range(int(round(take.duration * FPS))):
        while todo and todo[0][0] <= by_hand.state.time + 0.5 / FPS:
            todo.pop(0)[1]()
        a = by_hand.step(1.0 / FPS).positions
        b = player.step(1.0 / FPS).positions
        worst = max(worst, float(np.abs(a - b).max()))
    assert worst < 1e-9
    # (and the keys did something: VR 1.8 and the proud style are in force)
    assert float(np.asarray(player.walker.state.target.vr).reshape(-1)[0]) == pytest.approx(1.8)
    assert player.walker.style.name == "proud"


def test_a_walker_already_walking_takes_the_take_from_its_time_now() -> None:
    walker = Walker(1.2, constraint=0, response=0.4)
    for _ in range(30):
        walker.step(1.0 / FPS)
    player = short_example(3.0).drive(walker)
    assert player.t0 == pytest.approx(0.5) and player.time == pytest.approx(0.0)
    # the take's start VR (1.0) replaces the walker's 1.2; its key at 2 s comes at 2.5 s
    assert float(np.asarray(walker.state.target.vr).reshape(-1)[0]) == pytest.approx(1.0)
    vr = []
    while not player.done:
        player.step(1.0 / FPS)
        vr.append((player.time, float(np.asarray(walker.state.target.vr).reshape(-1)[0])))
    assert all(v == pytest.approx(1.0) for t, v in vr if t < 2.0 - 1.0 / FPS)
    assert all(v == pytest.approx(1.8) for t, v in vr if t > 2.0 + 0.5 / FPS)
    assert walker.state.time == pytest.approx(3.5)


def test_a_walker_that_is_not_the_take_s_is_refused() -> None:
    take = take_from_dict({"schema": "freewalk.take/1", "duration": 2.0,
                           "start": {"height": 1.8}, "keys": []})
    with pytest.raises(TakeError, match=r"start\.height=1\.8 is not the walker's"):
        take.drive(Walker(1.0, height=1.7, constraint=0))
    player = take.drive(Walker(1.0, height=1.8, constraint=0))
    for dt in (0.0, -0.01, 0.2, float("nan")):
        with pytest.raises(FreewalkError, match="dt"):
            player.step(dt)
