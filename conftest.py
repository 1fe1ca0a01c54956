"""Project-wide pytest configuration."""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

# Modules that must not be imported by --doctest-modules (running them has side effects).
collect_ignore = ["src/teamsearch/__main__.py"]

# numba compiles on first call, which would trip Hypothesis's per-example deadline.
settings.register_profile(
    "default", deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "ci", deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
settings.load_profile("ci" if os.environ.get("CI") == "true" else "default")
