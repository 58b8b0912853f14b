"""Settings shared by the suite.

Property-based tests (hypothesis) run under a profile chosen by ``FREEWALK_HYPOTHESIS``:
``ci`` (the default, at least 2,000 examples per property, what ``make test`` runs) or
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
