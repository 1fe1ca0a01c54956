"""Scored detections from a plain client (issue 16, item 1): a person detector reports a
look-alike for 6 s, then the look-alike and the person sought; the server's ``found`` event
and ``target_estimate`` name the person sought only. Real processes (tests/ros/
scored_client.py is a plain rclpy client) in a private network namespace."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from ros_support import require_netns, run_with_client
from test_ros_detector import HOUSE
from test_ros_prebuilt_map import _starts

from teamsearch.maps import load_map, save_map

REPO = Path(__file__).resolve().parents[2]
CLIENT = REPO / "tests" / "ros" / "scored_client.py"
PARAMS = """\
/**:
  ros__parameters:
    global_frame: map
    replan_period_s: 2.0
    identity: {target: {mean: 0.8, sigma: 0.15}, look_alike: {mean: 0.5, sigma: 0.15},
               people: 5}
    robots:
      alpha: {rank: 1, max_speed_mps: 0.6, fov_half_width_m: 1.5, radius_m: 0.15,
              detection_sigma_m: 0.2}
"""


@pytest.fixture(scope="module", autouse=True)
def _netns() -> None:
    require_netns()


@pytest.mark.ros
@pytest.mark.slow
def test_found_names_the_person_sought_not_the_look_alike(tmp_path: Path) -> None:
    yaml_path = tmp_path / "house.yaml"
    save_map(load_map(HOUSE, resolution_m=0.1), yaml_path)
    params = tmp_path / "serve.yaml"
    params.write_text(PARAMS)
    x1, y1, x2, y2 = _starts(yaml_path)
    look_alike = (x1 + 0.8, y1)
    ts = [sys.executable, "-m", "teamsearch.ros"]
    spec = {"domain_id": int(np.random.default_rng().integers(1, 200)), "timeout_s": 200,
            "procs": [
                {"name": "serve", "argv": [*ts, "serve", "--params", str(params)]},
                {"name": "client", "argv": [sys.executable, str(CLIENT), str(yaml_path),
                                            *map(str, (x1, y1, *look_alike, x2, y2))],
                 "wait": True},
            ]}
    res, report = run_with_client(spec, tmp_path, timeout_s=260)
    assert report["target_from_s"] is not None, "no plan ever reached the client"
    events = [json.loads(line) for line in res["procs"]["serve"]["stdout"]
              if line.startswith("{")]
    found = [e for e in events if e.get("event") == "found"]
    assert len(found) == 1, found
    assert math.dist(found[0]["xy"], (x2, y2)) < 0.3, (found, (x2, y2), look_alike)
    estimates = report["estimates"]
    assert estimates, "no target_estimate after the confirmation"
    # nothing is published while only the look-alike is in view, then only the person sought
    assert all(t >= report["target_from_s"] - 0.5 for t, _, _ in estimates), estimates[:3]
    assert all(math.dist((x, y), (x2, y2)) < 0.3 for _, x, y in estimates)
