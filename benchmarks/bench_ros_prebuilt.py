"""`teamsearch ros serve` on a prebuilt ROS map with a plain rclpy client: the issue-9 figures.

Runs the plain-client scenario of tests/ros/test_ros_prebuilt_map.py (real processes in a
private network namespace: the full map latched, two robots that follow their plans, a detection
with a position, bad messages, then robot2 goes silent) on each map, and prints per map the
replan rate (plans per robot per minute), the distance between the two robots' first goals,
the error of the target estimate after the detections, rejected paths and drops.

Usage: ``python benchmarks/bench_ros_prebuilt.py [MAP.yaml ...]`` (root, `unshare` needed).
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from _cases import load_ros_case
from _machine import machine_lines

REPO = Path(__file__).resolve().parents[1]
MAPS = ["turtlebot3_world/map.yaml", "willow_garage/willow-2010-02-18-0.10.yaml"]


def _test_module():
    return load_ros_case("test_ros_prebuilt_map.py", "prebuilt_case")


def main(argv: list[str]) -> int:
    case = _test_module()
    print("\n".join(machine_lines()))
    print("| map | plans/robot/min (robot1, robot2) | first-goal separation | estimate error "
          "after detections | estimate σ | found event | run |")
    print("|---|---|---|---|---|---|---|")
    for rel in argv or MAPS:
        yaml_path = (case.DATA / rel).resolve()
        with tempfile.TemporaryDirectory() as tmp:
            res, report = case._run(yaml_path, Path(tmp))
        plans = report["plans"]
        span_min = max(p["t"] for p in plans) / 60.0
        rate = [sum(1 for p in plans if p["robot"] == r) / span_min for r in ("robot1", "robot2")]
        first = {r: next(p for p in plans if p["robot"] == r and p["xy"])
                 for r in ("robot1", "robot2")}
        sep = float(np.hypot(*(np.array(first["robot1"]["xy"][-1])
                               - np.array(first["robot2"]["xy"][-1]))))
        det = np.array(report["detection_xy"])
        after = [e for e in report["estimates"] if e["phase"] == "detection"]
        err = float(np.hypot(*(np.array(after[-1]["mean"]) - det)))
        sd = float(np.sqrt(after[-1]["cov"][0] + after[-1]["cov"][3]))
        events = [json.loads(x) for x in res["procs"]["serve"]["stdout"] if x.startswith("{")]
        found = any(e.get("event") == "found" for e in events)
        print(f"| {rel} | {rate[0]:.1f}, {rate[1]:.1f} | {sep:.2f} m | {err:.2f} m | {sd:.2f} m "
              f"| {'yes' if found else 'no'} | {60 * span_min:.0f} s |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
