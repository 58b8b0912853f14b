"""freewalk.frozen.evolve: a record with some fields changed, as dataclasses.replace gives."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from freewalk.frozen import evolve
from freewalk.walking.supports import SupportState


def test_evolve_changes_the_named_fields_only_and_leaves_the_record() -> None:
    state = SupportState.empty((3,))
    contact = np.ones((3, 2), dtype=bool)
    new = evolve(state, contact=contact, last_time=np.asarray(2.0))
    assert new is not state and type(new) is SupportState
    assert new.contact is contact and float(new.last_time) == 2.0
    assert not state.contact.any() and np.isnan(state.last_time)  # the record as it was
    for f in dataclasses.fields(state):
        if f.name not in ("contact", "last_time"):
            assert getattr(new, f.name) is getattr(state, f.name)
    with pytest.raises(dataclasses.FrozenInstanceError):
        new.contact = contact  # type: ignore[misc]


def test_evolve_refuses_a_name_that_is_not_a_field() -> None:
    with pytest.raises(TypeError, match="contacts"):
        evolve(SupportState.empty(()), contacts=np.zeros(2, dtype=bool))
