"""The support analysis's compiled flags (walking/supports_kernel.py) against hand-worked
cases of the rules of 5.1 E: the contact's Schmitt trigger and the active support."""

from __future__ import annotations

import numpy as np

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
