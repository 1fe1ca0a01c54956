"""Project-wide pytest configuration."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from hypothesis import HealthCheck, settings

sys.path.insert(0, str(Path(__file__).parent / "tests" / "ros"))
from ros_support import missing_ros_module

# Modules that must not be imported by --doctest-modules (running them has side effects).
collect_ignore = ["src/teamsearch/__main__.py"]
if missing_ros_module() is not None:
    # without the ros extra these import rclpy or the message packages and cannot load;
    # tests/ros/test_ros_extra.py says why (and fails with CI=true)
    collect_ignore += [f"src/teamsearch/ros/{m}.py"
                       for m in ("messages", "runtime", "server", "agent", "simnode", "core")]

# numba compiles on first call, which would trip Hypothesis's per-example deadline.
settings.register_profile(
    "default", deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "ci", deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
settings.load_profile("ci" if os.environ.get("CI") == "true" else "default")
