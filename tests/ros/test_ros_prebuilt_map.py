"""``teamsearch ros serve`` on a prebuilt ROS map, driven by a plain rclpy client.

The client (tests/ros/prebuilt_client.py) uses no teamsearch code: it publishes the full
map_server map latched and two robots that follow their plans, reports a detection with a
position, sends bad messages, then lets robot2 go silent. Real processes inside a private
network namespace; under CI=true a missing ROS or namespace fails the test (ros_support).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from ros_support import require_netns, run_with_client
from scipy import ndimage

from teamsearch.maps import load_map
from teamsearch.session import dense_path_crosses

REPO = Path(__file__).resolve().parents[2]
DATA = REPO / ".." / "shared" / "data" / "rosmaps"
CLIENT = REPO / "tests" / "ros" / "prebuilt_client.py"
MAX_PLANS_PER_ROBOT_PER_MIN = 120.0
"""The requirement (README, ROS section): with ``min_replan_interval_s = 0.5`` no robot is
replanned more than 120 times a minute, whatever the events; events that come faster wait."""
MAX_UNPROVOKED_PLANS_PER_MIN = 40.0
"""Plans not caused by a robot reaching its goal, the start, a robot joining or a team change:
the period (2 s, 30 a minute) plus the odd stuck robot. The storm this issue fixed was
"blocked" plans on every tick (324–1,680 a minute); a robot that reaches a goal every second
(a 1 m field of view on turtlebot3_world) is searching, not storming."""
PROGRESS_EVENTS = ("arrived", "start", "joined", "team-changed")

PARAMS = """\
/**:
  ros__parameters:
    global_frame: map
    replan_period_s: 2.0
    sense_period_s: 0.25
    pose_timeout_s: 2.0
    min_replan_interval_s: 0.5
    robots:
      robot1: {rank: 1, max_speed_mps: 0.6, fov_half_width_m: 1.0, range_m: 1.5,
               radius_m: 0.1, detection_probability: 0.9, detection_sigma_m: 0.3}
      robot2: {rank: 2, max_speed_mps: 0.6, fov_half_width_m: 1.0, range_m: 1.5,
               radius_m: 0.1, detection_probability: 0.9, detection_sigma_m: 0.3}
"""


@pytest.fixture(scope="module", autouse=True)
def _netns() -> None:
    require_netns()


def _starts(yaml_path: Path) -> tuple[float, float, float, float]:
    """Two start points in the largest free room of the map, 1–3 m apart, well clear of walls."""
    m = load_map(yaml_path)
    labels, _ = ndimage.label(m.free_mask)
    sizes = np.bincount(labels.ravel())[1:]
    room = labels == 1 + int(np.argmax(sizes))
    clear = ndimage.distance_transform_edt(room) * m.frame.resolution_m
    r1, c1 = np.unravel_index(int(np.argmax(clear)), clear.shape)
    rr, cc = np.indices(clear.shape)
    d = np.hypot(rr - r1, cc - c1) * m.frame.resolution_m
    second = np.where((d >= 1.0) & (d <= 3.0) & (clear >= 0.3), clear, 0.0)
    r2, c2 = np.unravel_index(int(np.argmax(second)), clear.shape)
    (x1, y1), (x2, y2) = m.frame.cell_to_world([[r1, c1], [r2, c2]])
    return float(x1), float(y1), float(x2), float(y2)


def _run(yaml_path: Path, tmp_path: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    params = tmp_path / "params.yaml"
    params.write_text(PARAMS)
    starts = [str(v) for v in _starts(yaml_path)]
    spec = {"domain_id": int(np.random.default_rng().integers(1, 200)), "timeout_s": 400,
            "procs": [
                {"name": "serve", "argv": [sys.executable, "-m", "teamsearch.ros", "serve",
                                           "--params", str(params)]},
                {"name": "client", "argv": [sys.executable, str(CLIENT), str(yaml_path),
                                            *starts], "wait": True},
            ]}
    return run_with_client(spec, tmp_path, timeout_s=460)


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize("map_yaml", ["turtlebot3_world/map.yaml",
                                      "willow_garage/willow-2010-02-18-0.10.yaml"])
def test_search_on_a_prebuilt_map(map_yaml: str, tmp_path: Path) -> None:
    yaml_path = (DATA / map_yaml).resolve()
    res, report = _run(yaml_path, tmp_path)
    m = load_map(yaml_path)
    plans = report["plans"]
    serve = res["procs"]["serve"]
    events = [json.loads(line) for line in serve["stdout"] if line.startswith("{")]

    # 1. every plan's dense path stays off the map's walls
    for p in plans:
        xy = np.array(p["xy"], dtype=float).reshape(-1, 2)
        assert not dense_path_crosses(xy, m.occupied_mask, m.frame), (p["robot"], p["t"])
    # 2. the two robots' first goals differ (by more than robot1's FOV half-width)
    first = {r: next(p for p in plans if p["robot"] == r and p["xy"]) for r in ("robot1", "robot2")}
    g1, g2 = (np.array(first[r]["xy"][-1]) for r in ("robot1", "robot2"))
    assert np.hypot(*(g1 - g2)) > 1.0, (g1, g2)
    # 3. no replanning storm
    span_min = max(p["t"] for p in plans) / 60.0
    for r in ("robot1", "robot2"):
        n = sum(1 for p in plans if p["robot"] == r)
        assert n / span_min <= MAX_PLANS_PER_ROBOT_PER_MIN, (r, n, span_min)
    progress = [e for e in events if e.get("event") == "progress"]
    assert progress and all(v <= MAX_PLANS_PER_ROBOT_PER_MIN + 1e-6
                            for e in progress for v in e["plans_per_min"].values())
    server_plans = [e for e in events if e.get("event") == "plan"]
    unprovoked = [e for e in server_plans
                  if not any(r.split(":")[-1] in PROGRESS_EVENTS for r in e["reasons"])]
    span = (server_plans[-1]["t_s"] - server_plans[0]["t_s"]) / 60.0
    assert len(unprovoked) / max(span, 0.5) <= MAX_UNPROVOKED_PLANS_PER_MIN, unprovoked[:5]
    # 4. a detection with a position: the estimate goes to it and concentrates
    det = np.array(report["detection_xy"])
    after = [e for e in report["estimates"] if e["phase"] == "detection"]
    assert after, "no target_estimate after the detections"
    assert np.hypot(*(np.array(after[-1]["mean"]) - det)) < 1.0
    assert after[-1]["cov"][0] + after[-1]["cov"][3] < 1.0  # m², was metres across before
    assert any(e.get("event") == "found" for e in events)
    assert report["searched_max"] > 0  # the searched layer is published
    # 5. bad messages are dropped and planning goes on
    assert sum(1 for p in plans if p["phase"] == "malformed" and p["robot"] == "robot1") >= 2
    warnings = "\n".join(serve["stderr"]) if isinstance(serve["stderr"], list) else serve["stderr"]
    assert "map" in warnings and "robot1/pose" in warnings
    # 6. a robot that goes silent is dropped and its area absorbed by the other
    lost = [e for e in events if e.get("event") == "lost"]
    assert [e["robot"] for e in lost] == ["robot2"]
    assert sum(1 for p in plans if p["phase"] == "silence" and p["robot"] == "robot1") >= 4
