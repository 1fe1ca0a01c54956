"""A detector that publishes at its own rate does not make the team forget what it saw.

Issue 16, item 0, as a new user meets it: a held-out house (HouseExpo 5c4be780, report half of
quality-v1) from map_server, two robots following the server's plans, and robot alpha's camera
detector reporting the target at 10 Hz on ``/alpha/detection`` while the target is inside
alpha's square view (positives only, the default Pd = 1). Before, every sensing cycle without a
message counted as "looked, saw nothing" and the estimate ran off 6.6–7.3 m within 10 s in 3
runs of 4. Now the estimate must stay within 1 m of the reported position until the end, in
the server AND in two decentralised agents listening to the same topics (their plans go to
``/shadow/...``, so the robots follow the server's). Real processes (tests/ros/
detector_client.py is a plain rclpy client) in a private network namespace.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from ros_support import require_netns, run_with_client
from scipy import ndimage
from test_ros_prebuilt_map import _starts

from teamsearch.maps import load_map, save_map

REPO = Path(__file__).resolve().parents[2]
HOUSE = (REPO / ".." / "shared" / "data" / "floorplans" / "houseexpo_png"
         / "5c4be780b96b712ac871b4812ed81222.png")
CLIENT = REPO / "tests" / "ros" / "detector_client.py"
FOV_HALF_WIDTH_M = 1.0
SETTLE_S = 1.5
"""After the first detection, the server and agents get this long (wall) to fold it in (a
sensing cycle is 0.5 s) before every estimate must be within 1 m."""
TOLERANCE_M = 1.0

ROBOTS = """\
    robots:
      alpha: {{rank: 1, max_speed_mps: 0.6, fov_half_width_m: 1.0, radius_m: 0.15{alpha}}}
      beta: {{rank: 2, max_speed_mps: 0.6, fov_half_width_m: 1.0, radius_m: 0.15{beta}}}
"""
PARAMS = """\
/**:
  ros__parameters:
    global_frame: map
    replan_period_s: 2.0
""" + ROBOTS


@pytest.fixture(scope="module", autouse=True)
def _netns() -> None:
    require_netns()


def _target(yaml_path: Path, alpha: tuple[float, float]) -> tuple[float, float]:
    """A free cell 0.5–0.9 m from alpha's start, clear of walls, in its view from there."""
    m = load_map(yaml_path)
    clear = ndimage.distance_transform_edt(m.free_mask) * m.frame.resolution_m
    xs, ys = m.frame.cell_centers()
    d = np.hypot(xs - alpha[0], ys - alpha[1])
    ok = (d >= 0.5) & (d <= 0.9) & (clear >= 0.3)
    r, c = np.unravel_index(int(np.argmax(np.where(ok, d, -1.0))), d.shape)
    assert ok[r, c]
    return float(xs[r, c]), float(ys[r, c])


def _run(tmp_path: Path, *, agents: tuple[str, ...] = ("alpha", "beta")
         ) -> tuple[dict[str, Any], dict[str, Any], tuple[float, float]]:
    """One run: the server, the listening ``agents`` and the client; returns the harness
    result, the client's report and the target's position."""
    yaml_path = tmp_path / "house.yaml"
    save_map(load_map(HOUSE, resolution_m=0.1), yaml_path)
    serve_params = tmp_path / "serve.yaml"
    serve_params.write_text(PARAMS.format(alpha="", beta=""))
    agent_params = tmp_path / "agents.yaml"
    agent_params.write_text(PARAMS.format(alpha=", plan_topic: /shadow/alpha/plan",
                                          beta=", plan_topic: /shadow/beta/plan")
                            + "    agent_estimate: true\n")
    x1, y1, x2, y2 = _starts(yaml_path)
    target = _target(yaml_path, (x1, y1))
    ts = [sys.executable, "-m", "teamsearch.ros"]
    spec = {"domain_id": int(np.random.default_rng().integers(1, 200)), "timeout_s": 240,
            "procs": [
                {"name": "serve", "argv": [*ts, "serve", "--params", str(serve_params)]},
                *({"name": name, "argv": [*ts, "agent", "--name", name, "--params",
                                          str(agent_params)]} for name in agents),
                {"name": "client", "argv": [sys.executable, str(CLIENT), str(yaml_path),
                                            *map(str, (x1, y1, x2, y2, *target,
                                                       FOV_HALF_WIDTH_M)),
                                            ",".join(("server", *agents))],
                 "wait": True},
            ]}
    res, report = run_with_client(spec, tmp_path, timeout_s=300)
    return res, report, target


@pytest.mark.ros
@pytest.mark.slow
def test_a_detector_at_its_own_rate_keeps_the_target(tmp_path: Path) -> None:
    res, report, target = _run(tmp_path)
    detections = report["detections"]
    assert len(detections) >= 5, report["in_view"][:20]
    first = detections[0][0]
    # the run is meaningful: alpha drove on and the target left its view for a while
    out_of_view = [t for t, seen in report["in_view"] if t > first and not seen]
    assert len(out_of_view) >= 50, "the target never left alpha's view for 5 s"
    for source, points in report["estimates"].items():
        late = [(t, x, y) for t, x, y in points if t >= first + SETTLE_S]
        assert len(late) >= 10, (source, len(late))
        worst = max(math.dist((x, y), target) for _, x, y in late)
        assert worst <= TOLERANCE_M, (source, worst, late[-3:])
    for proc in ("serve", "alpha", "beta"):
        events = [json.loads(line) for line in res["procs"][proc]["stdout"]
                  if line.startswith("{")]
        found = [e for e in events if e.get("event") == "found"]
        assert found, proc
        assert math.dist(found[0]["xy"], target) <= TOLERANCE_M, (proc, found[0])
