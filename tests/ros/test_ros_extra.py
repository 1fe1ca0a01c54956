"""The ROS extra is installed, and without it the ROS tests skip (or fail under CI) cleanly."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from ros_support import require_ros_messages

REPO = Path(__file__).resolve().parents[2]


def test_the_ros_extra_is_installed() -> None:
    """Fails with ``CI=true`` and is skipped elsewhere when a ROS package is missing: the
    other ROS files are then not collected (tests/ros/conftest.py)."""
    require_ros_messages()


def _pytest_without_ros(ci: bool, *paths: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("COV_", "PYTEST_"))}
    env["PYTHONPATH"] = os.pathsep.join([str(REPO / "tests" / "ros"), env.get("PYTHONPATH", "")])
    env.pop("CI", None)
    if ci:
        env["CI"] = "true"
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "hide_ros", "-p", "no:cacheprovider",
         "-p", "no:xdist", "-q", "-rs", "--no-header", "-k", "not without_the_ros_extra",
         *paths],
        capture_output=True, text=True, cwd=REPO, env=env, timeout=600,
    )


def test_without_the_ros_extra_the_ros_tests_skip_with_the_reason() -> None:
    proc = _pytest_without_ros(False, "tests/ros", "src/teamsearch/ros")
    out = proc.stdout
    assert proc.returncode == 0, out[-3000:]
    assert "error" not in out.lower().split("short test summary")[-1], out[-3000:]
    assert "rclpy is not installed (pip install 'teamsearch[ros]')" in out, out[-3000:]
    assert "passed" in out  # the files that need no ROS still run (parameters, ...)


def test_without_the_ros_extra_ci_fails_clearly() -> None:
    proc = _pytest_without_ros(True, "tests/ros/test_ros_extra.py::test_the_ros_extra_is_installed")
    assert proc.returncode == 1, proc.stdout[-3000:]
    assert "CI=true but rclpy is not installed" in proc.stdout, proc.stdout[-3000:]
