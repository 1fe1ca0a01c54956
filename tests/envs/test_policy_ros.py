"""The shipped policy drives the ROS search server: sim + ``serve`` over real DDS, in a
private network namespace (see tests/ros; the root conftest puts tests/ros on the path)."""

from __future__ import annotations

from pathlib import Path

import pytest
from ros_support import require_netns
from test_ros_nodes import (
    SERVER_LOCKSTEP_S,
    TS,
    _json_lines,
    _params_file,
    _run,
    _sim,
    _summary,
)

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def test_the_shipped_policy_plans_for_the_ros_search_server(tmp_path: Path) -> None:
    require_netns()
    from teamsearch.planning import PlannerConfig

    planner = {"name": "policy:paper-13m-ppo-v1", "config": {}}
    assert PlannerConfig(**planner["config"])  # the base planner's defaults
    params = _params_file(tmp_path, planner=planner)
    res = _run([_sim(3, params, 120.0, lockstep_s=SERVER_LOCKSTEP_S),
                {"name": "serve", "argv": [*TS, "serve", "--params", str(params)]}],
               tmp_path, timeout_s=150)
    summary = _summary(res["procs"]["sim"])
    assert summary["found"] and summary["end_reason"] == "found", summary
    assert all(n > 0 for n in summary["paths_received"].values())
    serve = res["procs"]["serve"]
    assert "policy:paper-13m-ppo-v1" in serve["stderr"]  # the server says which planner
    plans = [d for d in _json_lines(serve["stdout"]) if d.get("event") == "plan"]
    assert plans and plans[0]["reasons"] == ["start"]
