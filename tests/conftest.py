"""Settings shared by the suite.

Property-based tests (hypothesis) run under a profile chosen by ``FREEWALK_HYPOTHESIS``:
``ci`` (the default, 2,000 examples per property, what ``make test`` runs, but where a
property names a smaller count with :func:`ci_examples` and the mutations it catches) or
``thorough`` (100,000 examples per property, hours: ``FREEWALK_HYPOTHESIS=thorough pytest
-k property``). Both are derandomized from a fixed seed so that a CI run is repeatable; the
``explore`` profile draws new examples every run.
"""

from __future__ import annotations

import os
from typing import Any

from hypothesis import HealthCheck, settings

_COMMON: dict[str, Any] = {"deadline": None, "suppress_health_check": [HealthCheck.too_slow]}
settings.register_profile("ci", max_examples=2000, derandomize=True, **_COMMON)
settings.register_profile("thorough", max_examples=100_000, derandomize=True, **_COMMON)
settings.register_profile("explore", max_examples=2000, **_COMMON)
settings.load_profile(os.environ.get("FREEWALK_HYPOTHESIS", "ci"))


def ci_examples(count: int) -> settings:
    """The settings of a property that runs ``count`` examples in the ``ci`` profile (where
    its test's docstring shows that every deliberate bug the profile's 2,000 caught is caught
    within them); the other profiles keep their own number of examples."""
    if os.environ.get("FREEWALK_HYPOTHESIS", "ci") == "ci":
        return settings(max_examples=count)
    return settings()
