"""Shared checks of the ROS tests: whether rclpy and a private network namespace are usable.

When ``CI=true`` a missing piece is a FAILURE (the ROS tests must run in CI); elsewhere the
tests are skipped with the reason. Without the ROS message packages the files that import them
are not collected at all (tests/ros/conftest.py); test_ros_extra.py then reports the reason.
"""

from __future__ import annotations

import importlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

IN_CI = os.environ.get("CI") == "true"
ROS_MODULES = ("rclpy", "nav_msgs", "geometry_msgs", "std_msgs", "visualization_msgs")


def _unavailable(reason: str) -> None:
    if IN_CI:
        pytest.fail(f"CI=true but {reason}", pytrace=False)
    pytest.skip(reason)


def missing_ros_module() -> str | None:
    """The first ROS 2 Python package that does not import, or None if all do."""
    for module in ROS_MODULES:
        try:
            importlib.import_module(module)
        except ImportError:
            return module
    return None


def require_ros_messages() -> None:
    """The ROS 2 Python message packages must import."""
    module = missing_ros_module()
    if module is not None:
        _unavailable(f"{module} is not installed (pip install 'teamsearch[ros]')")


def netns_problem() -> str | None:
    """Why a private network namespace with loopback cannot be made, or None if it can."""
    if shutil.which("unshare") is None or shutil.which("ip") is None:
        return "needs `unshare` and `ip` (util-linux, iproute2)"
    try:
        proc = subprocess.run(
            ["unshare", "-n", "ip", "link", "set", "lo", "up"],
            capture_output=True, text=True, timeout=20,
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"`unshare -n` failed: {exc}"
    if proc.returncode != 0:
        return f"`unshare -n` failed (needs root or CAP_SYS_ADMIN): {proc.stderr.strip()}"
    return None


def require_netns() -> None:
    """rclpy and a private network namespace must be available."""
    require_ros_messages()
    problem = netns_problem()
    if problem is not None:
        _unavailable(problem)


def run_with_client(spec: dict[str, Any], tmp_path: Path, *, timeout_s: float
                    ) -> tuple[dict[str, Any], dict[str, Any]]:
    """Run a harness spec (tests/ros/ros_harness.py) in a private network namespace; returns
    the harness result and the JSON report the proc named ``client`` printed last."""
    repo = Path(__file__).resolve().parents[2]
    spec_path = tmp_path / "spec.json"
    spec_path.write_text(json.dumps(spec))
    out = subprocess.run(["unshare", "-n", sys.executable, str(repo / "tests" / "ros" /
                                                                "ros_harness.py"),
                          str(spec_path)],
                         capture_output=True, text=True, timeout=timeout_s, cwd=repo)
    assert out.returncode == 0, out.stderr[-3000:]
    res: dict[str, Any] = json.loads(out.stdout.strip().splitlines()[-1])
    client = res["procs"]["client"]
    assert client["rc"] == 0, client["stderr"][-3000:]
    return res, json.loads(client["stdout"][-1])
