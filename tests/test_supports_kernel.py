"""The support analysis's compiled kernels (walking/supports_kernel.py) against hand-worked
cases of the rules of 5.1 E: the depths under the floor, the requests and the contact's
Schmitt trigger, the active support, the anchors carried through a contact and the roll eased
out of a landed foot."""

from __future__ import annotations

from typing import Any

import numpy as np

from freewalk.checks import FloatArray
from freewalk.model.trajectories.hermite import h1
from freewalk.walking import supports, supports_kernel


def trigger(on: list[bool], off: list[bool], carried: bool) -> tuple[list[bool], list[bool]]:
    f = len(on)
    contact = np.empty((f, 1), dtype=bool)
    start = np.empty((f, 1), dtype=bool)
    supports_kernel.contact_rows(np.array(on)[:, None], np.array(off)[:, None],
                                 np.array([carried]), contact, start)
    return contact[:, 0].tolist(), start[:, 0].tolist()


def test_contact_begins_at_a_request_and_lasts_until_its_support_state_ends() -> None:
    on = [False, True, False, False, False, True]
    off = [False, False, False, True, False, False]
    assert trigger(on, off, False) == ([False, True, True, False, False, True],
                                       [False, True, False, False, False, True])
    # carried into the chunk: in contact from the first frame, no new start
    assert trigger([False, False], [False, True], True) == ([True, False], [False, False])
    # off wins a frame with both
    assert trigger([True], [True], False) == ([False], [False])


def active(depth: list[list[float]], contact: list[bool], lost: list[list[bool]] | None = None,
           phases: bool = False) -> list[int]:
    d = np.array(depth, dtype=np.float64)
    out = np.empty(d.shape[0], dtype=np.int64)
    lo = np.zeros(d.shape, dtype=bool) if lost is None else np.array(lost)
    supports_kernel.active_rows(d, np.array(contact), lo, phases, supports.LIFT, out)
    rows: list[int] = out.tolist()
    return rows


def test_active_support_of_hand_worked_feet() -> None:
    lift = supports.LIFT
    far = -0.1
    cases = [
        ([0.01, 0.01, 0.01, 0.01], True, 2),      # flat on the floor: base
        ([0.01, far, far, far], True, 1),         # heel strike: heel
        ([far, far, 0.01, 0.012], True, 4),       # on the toes, extremity deepest
        ([far, far, 0.012, 0.01], True, 3),       # toe deepest
        ([0.01, far, 0.01, far], True, 2),        # heel and toe: flat
        ([0.01, 0.01, 0.01, 0.01], False, 0),     # out of contact
        ([far, far, far, far], True, 1),          # in contact, nothing requested: heel
        ([0.02, far, 0.02 - 2 * lift, far], True, 1),  # the toe lifted above the heel
    ]
    got = active([c[0] for c in cases], [c[1] for c in cases])
    assert got == [c[2] for c in cases]
    # a lost heel lets go: the foot rolls onto its toe
    assert active([[0.01, far, 0.005, far]], [True], [[True, False, False, False]]) == [3]
    # with phases a foot held above the floor is lowered onto it: its lowest points carry
    assert active([[-0.05, -0.05, -0.2, -0.2]], [True], phases=True) == [2]
    assert active([[-0.05, -0.05, -0.2, -0.2]], [True], phases=False) == [1]


def flags(heights: list[list[float]], in_support: list[bool], carried: bool = False,
          floor: float | list[list[float]] = 0.0, phases: bool = False,
          retry: tuple[list[bool], list[bool]] | None = None
          ) -> tuple[FloatArray, list[bool], list[bool]]:
    """One foot over F frames (M = 1 foot: rows are frames): its points' heights."""
    f = len(heights)
    sites = np.zeros((f, 4, 3))
    sites[:, :, 2] = heights
    level = np.isscalar(floor)
    # (the level floor at the same height in every frame: the kernel reads it at row r // 2,
    # a walker's, for row r of the feet)
    lz = np.full(f, floor) if level else np.zeros(1)
    ground = np.zeros((1, 4)) if level else np.array(floor, dtype=np.float64)
    depth = np.empty((f, 4))
    contact = np.empty(f, dtype=bool)
    start = np.empty(f, dtype=bool)
    blocked, cut = (np.zeros(1, dtype=bool),) * 2 if retry is None else \
        (np.array(retry[0]), np.array(retry[1]))
    supports_kernel.flags_rows(sites, level, lz, ground, np.array(in_support),
                               phases, supports.LIFT, retry is not None, blocked, cut,
                               np.array([carried]), depth, contact, start)
    return depth, contact.tolist(), start.tolist()


def test_flags_from_the_points_depths_under_the_floor() -> None:
    lift = supports.LIFT
    above, near, under = 0.15, 0.5 * lift + 0.1, 0.09  # on a floor at z = 0.1
    heights = [[above] * 4, [near, above, above, above], [under] * 4, [above] * 4, [near] * 4]
    depth, contact, start = flags(heights, [True, True, True, False, True], floor=0.1)
    np.testing.assert_allclose(depth[:, 0], [-0.05, -0.5 * lift, 0.01, -0.05, -0.5 * lift])
    # a request (a point within LIFT of the floor) in the support state begins the contact;
    # the end of the support state ends it; the next request begins a new one
    assert contact == [False, True, True, False, True]
    assert start == [False, True, False, False, True]
    # a request out of the support state (mid-swing) begins none
    assert flags([[under] * 4], [False], floor=0.1)[1] == [False]
    # on a height field the ground under each point: the toe on a bump requests
    ground = [[0.0, 0.0, 0.06, 0.06]]
    depth, contact, _ = flags([[0.05] * 4], [True], floor=ground)
    np.testing.assert_allclose(depth, [[-0.05, -0.05, 0.01, 0.01]])
    assert contact == [True]
    # with phases the contact is the support state, wherever the foot is
    assert flags([[1.0] * 4, [1.0] * 4], [True, False], phases=True)[1:] == \
        ([True, False], [True, False])
    # carried into the chunk: no start; a blocked foot begins none, a cut one ends
    assert flags([[0.0] * 4] * 2, [True, True], carried=True)[1:] == \
        ([True, True], [False, False])
    assert flags([[0.0] * 4] * 2, [True, True], retry=([True, False], [False, False]))[1:] == \
        ([False, True], [False, True])
    assert flags([[0.0] * 4] * 2, [True, True], carried=True,
                 retry=([False, False], [True, False]))[1:] == ([False, True], [False, True])


def carry(start: list[bool], time: list[float], lay: bool, t0: float = -np.inf,
          anchor0: float = 7.0, roll: float = 0.2) -> dict[str, Any]:
    """One foot (the left: M = 2 feet of one walker, the right never in contact) over F
    frames; the anchors laid at frame k are all k + 1."""
    f = len(start)
    st = np.zeros((f, 2), dtype=bool)
    st[:, 0] = start
    laid = np.repeat(np.arange(1.0, f + 1.0), 2 * 12).reshape(f * 2, 4, 3)
    world = np.zeros((f, 21, 3, 3))
    world[:, 3, 2, 1] = roll  # the left foot's joint 3 here
    out = {k: np.empty(f * 2) for k in ("headings", "since", "roll_from")}
    anchors = np.empty((f * 2, 4, 3))
    support = np.zeros(f * 2, dtype=np.intp)
    start_time = np.empty(2)
    wrote = supports_kernel.carry_rows(
        st.reshape(-1), st.reshape(-1), lay, laid, laid[:, 0, 0].copy(),
        np.full((2, 4, 3), anchor0), np.full(2, anchor0), np.full(2, t0), np.array(time),
        world, 3, 4, supports.ROLL_EASE, np.zeros((f * 2, 4)), False, False, supports.LIFT,
        anchors, out["headings"], out["since"], out["roll_from"], support, start_time)
    got: dict[str, Any] = {k: v.reshape(f, 2)[:, 0] for k, v in out.items()}
    got["anchors"] = anchors.reshape(f, 2, 12)[:, 0]
    got["wrote"] = wrote
    got["start_time"] = start_time[0]
    return got


def test_anchors_carried_from_the_start_of_each_contact_and_the_roll_eased_out() -> None:
    ease = supports.ROLL_EASE
    time = [0.0, 0.5 * ease, ease, 2.0 * ease]
    got = carry([False, True, False, False], time, lay=True, t0=-1.0)
    # before the start the carried anchors; from it those laid at its frame (frame 1: 2.0)
    assert got["anchors"][:, 0].tolist() == [7.0, 2.0, 2.0, 2.0]
    assert (got["anchors"] == got["anchors"][:, :1]).all()
    assert got["headings"].tolist() == [7.0, 2.0, 2.0, 2.0]
    np.testing.assert_allclose(got["since"], [1.0, 0.0, 0.5 * ease, 1.5 * ease])
    assert got["start_time"] == 0.5 * ease
    # the roll from the coach's foot: all of it at the landing, h1(1/2) = 1/2 half way, none
    # after ROLL_EASE (and none long after the last contact began)
    np.testing.assert_allclose(got["roll_from"], [0.0, 0.2, 0.1, 0.0],
                               atol=1e-15)
    # without laying (constraint 0): NaN from the start on
    got = carry([False, True, False], time[:3], lay=False)
    assert np.isnan(got["anchors"][1:]).all() and (got["anchors"][0] == 7.0).all()
    assert got["wrote"]
    # one frame, no laying, the starting foot's anchors NaN already: nothing written (the
    # caller takes the carried anchors, which are the same)
    assert not carry([True], [0.0], lay=False, anchor0=np.nan)["wrote"]
    assert carry([True], [0.0], lay=False, anchor0=1.0)["wrote"]
    assert carry([False], [0.0], lay=False, anchor0=1.0)["wrote"] is False


def test_compiled_ease_is_the_first_hermite_basis_function() -> None:
    s = np.linspace(0.0, 1.0, 1001)
    assert np.array_equal([supports_kernel.ease_h1(float(x)) for x in s], h1(s))


def test_the_one_pass_of_constraint_0_is_the_two_passes_without_laying() -> None:
    # random feet over 6 frames (2 walkers: 4 feet), some carried in contact, some carrying
    # anchors (a walker switched to constraint 0): the one pass gives the two passes' values
    rng = np.random.default_rng(5)
    frames, feet = 6, 4
    rows = frames * feet
    sites = rng.uniform(-0.01, 0.03, (rows, 4, 3))
    level = rng.uniform(0.0, 0.02, frames * 2)
    in_support = rng.random(rows) < 0.6
    carried = np.array([True, False, True, False])
    anchors0 = np.where(np.array([1, 0, 0, 1])[:, None, None] > 0, np.nan,
                        rng.normal(size=(feet, 4, 3)))
    heading0 = np.array([np.nan, 0.3, 0.2, np.nan])
    start_time0 = np.array([-np.inf, -0.05, -0.2, -np.inf])
    time = np.arange(frames) / 60.0
    world = rng.normal(size=(frames * 2, 21, 3, 3))
    lift, ease = supports.LIFT, supports.ROLL_EASE
    for phases in (False, True):
        depth = np.empty((rows, 4))
        contact = np.empty(rows, dtype=bool)
        start = np.empty(rows, dtype=bool)
        no = np.zeros(1, dtype=bool)
        supports_kernel.flags_rows(sites, True, level, np.zeros((1, 4)), in_support, phases,
                                   lift, False, no, no, carried, depth, contact, start)
        two: list[Any] = [np.empty((rows, 4, 3)), np.empty(rows), np.empty(rows),
                          np.empty(rows), np.empty(rows, dtype=np.intp), np.empty(feet)]
        supports_kernel.carry_rows(start, contact, False, two[0], two[1], anchors0, heading0,
                                   start_time0, time, world, 3, 4, ease, depth, True, phases,
                                   lift, *two)
        one = [np.empty(rows, dtype=bool)] + [np.empty_like(a) for a in two]
        assert supports_kernel.unlaid_rows(sites, True, level, np.zeros((1, 4)), in_support,
                                           phases, lift, carried, anchors0, heading0,
                                           start_time0, time, world, 3, 4, ease, *one)
        assert np.array_equal(one[0], contact)
        for a, b in zip(one[1:], two, strict=True):
            assert np.array_equal(a, b, equal_nan=True)
        assert start.any() and contact.any() and not contact.all()


def test_site_rows_are_the_contiguous_float_rows_they_replaced() -> None:
    """``_site_rows`` is ``np.ascontiguousarray(sites, np.float64).reshape(-1, 4, 3)``: the
    same values and layout for rows of one, two and three leading axes, float32 and strided
    points; points that are such rows already come back themselves."""
    rng = np.random.default_rng(5)
    for lead in ((6,), (1, 2), (3, 1, 2)):
        base = rng.normal(size=(*lead, 4, 3))
        cases: list[Any] = [base, base.astype(np.float32), np.repeat(base, 2, axis=-1)[..., ::2]]
        for sites in cases:
            got = supports._site_rows(sites)
            want = np.ascontiguousarray(sites, dtype=np.float64).reshape(-1, 4, 3)
            assert got.dtype == np.float64 and got.flags.c_contiguous
            assert got.shape == want.shape and np.array_equal(got, want)
        flat = base.reshape(-1, 4, 3)
        assert supports._site_rows(flat) is flat
        # (narrow: a float32 crowd's C-contiguous float32 rows as they are, the others as
        # without it)
        narrow: Any = flat.astype(np.float32)
        assert supports._site_rows(narrow, True) is narrow
        assert supports._site_rows(narrow).dtype == np.float64
        strided = np.repeat(narrow, 2, axis=-1)[..., ::2]
        assert supports._site_rows(strided, True).dtype == np.float64
