"""A plain rclpy client of ``teamsearch ros serve`` on a prebuilt map (no teamsearch code).

What a user with map_server and a person detector does: publish the full building map latched
on ``map``, publish two robots' poses that follow the plans they get, report a detection WITH a
position, send a few bad messages, then let one robot go silent. Phases advance on events (plans
received, an estimate received), each with a generous wall deadline; the report is ONE JSON
document on stdout::

    {"plans": [{"robot", "t", "phase", "xy"}...], "estimates": [{"t", "phase", "mean",
     "cov"}...], "detection_xy": [x, y], "phases": {name: wall s}, "searched_max": int}

Usage: ``python prebuilt_client.py MAP.yaml X1 Y1 X2 Y2``.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from PIL import Image

ROBOTS = ("robot1", "robot2")
SPEED_MPS = 0.6  # how fast the client's robots follow their paths (wall time)


def load_grid(yaml_path: Path) -> tuple[dict[str, Any], list[int]]:
    """The map_server trinary rule, written out (not teamsearch's loader)."""
    meta = yaml.safe_load(yaml_path.read_text())
    img = np.asarray(Image.open(yaml_path.parent / meta["image"]).convert("L"), dtype=float)
    p = (255.0 - img) / 255.0 if not meta.get("negate", 0) else img / 255.0
    data = np.full(img.shape, -1, dtype=int)
    data[p > meta["occupied_thresh"]] = 100
    data[p < meta["free_thresh"]] = 0
    rows = data[::-1]  # image row 0 is the top; OccupancyGrid row 0 is the bottom
    return meta, [int(v) for v in rows.ravel()]


def open_client(name: str, robots: tuple[str, ...], detection_topic: str) -> tuple[Any, ...]:
    """``(node, latched QoS, map publisher, {robot: pose publisher}, detection publisher)``
    of a plain client (rclpy initialised)."""
    import rclpy
    from geometry_msgs.msg import PointStamped, PoseStamped
    from nav_msgs.msg import OccupancyGrid
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    rclpy.init()
    node = rclpy.create_node(name)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    return (node, latched, node.create_publisher(OccupancyGrid, "map", latched),
            {r: node.create_publisher(PoseStamped, f"/{r}/pose", 10) for r in robots},
            node.create_publisher(PointStamped, detection_topic, 10))


def follow(xy: list[float], path: list[list[float]], budget_m: float) -> list[float]:
    """Where a robot at ``xy`` gets driving ``budget_m`` along ``path`` (reached waypoints are
    popped from it)."""
    while budget_m > 0 and path:
        x, y = xy
        gx, gy = path[0]
        d = math.hypot(gx - x, gy - y)
        if d <= budget_m:
            xy = [gx, gy]
            path.pop(0)
            budget_m -= d
        else:
            xy = [x + (gx - x) * budget_m / d, y + (gy - y) * budget_m / d]
            budget_m = 0.0
    return xy


def main(argv: list[str]) -> int:
    import rclpy
    from geometry_msgs.msg import PointStamped, PoseStamped, PoseWithCovarianceStamped
    from nav_msgs.msg import OccupancyGrid
    from nav_msgs.msg import Path as PathMsg

    meta, data = load_grid(Path(argv[0]))
    where = {"robot1": [float(argv[1]), float(argv[2])],
             "robot2": [float(argv[3]), float(argv[4])]}
    img_h = len(data) // Image.open(Path(argv[0]).parent / meta["image"]).size[0]
    img_w = len(data) // img_h

    node, latched, map_pub, pose_pubs, det_pub = open_client("prebuilt_client", ROBOTS,
                                                              "/robot1/detection")
    phase = ["start"]
    t0 = time.monotonic()
    plans: list[dict[str, Any]] = []
    paths: dict[str, list[list[float]]] = {r: [] for r in ROBOTS}
    estimates: list[dict[str, Any]] = []
    searched_max = [0]

    def on_plan(robot: str) -> Any:
        def cb(msg: Any) -> None:
            xy = [[p.pose.position.x, p.pose.position.y] for p in msg.poses]
            plans.append({"robot": robot, "t": time.monotonic() - t0, "phase": phase[0],
                          "xy": xy})
            paths[robot] = xy[1:] if len(xy) > 1 else []
        return cb

    def on_estimate(msg: Any) -> None:
        c = msg.pose.covariance
        estimates.append({"t": time.monotonic() - t0, "phase": phase[0],
                          "mean": [msg.pose.pose.position.x, msg.pose.pose.position.y],
                          "cov": [c[0], c[1], c[6], c[7]]})

    def on_searched(msg: Any) -> None:
        searched_max[0] = max(searched_max[0], max(msg.data) if len(msg.data) else 0)

    for r in ROBOTS:
        node.create_subscription(PathMsg, f"/{r}/plan", on_plan(r), latched)
    node.create_subscription(PoseWithCovarianceStamped, "target_estimate", on_estimate, latched)
    node.create_subscription(OccupancyGrid, "searched", on_searched, latched)

    def grid(truncate: int = 0) -> Any:
        g = OccupancyGrid()
        g.header.frame_id = "map"
        g.header.stamp = node.get_clock().now().to_msg()
        g.info.resolution = float(meta["resolution"])
        g.info.width, g.info.height = img_w, img_h
        g.info.origin.position.x = float(meta["origin"][0])
        g.info.origin.position.y = float(meta["origin"][1])
        g.info.origin.orientation.w = 1.0
        g.data = data[: len(data) - truncate]
        return g

    def pose(x: float, y: float, frame: str = "map") -> Any:
        p = PoseStamped()
        p.header.frame_id = frame
        p.header.stamp = node.get_clock().now().to_msg()
        p.pose.position.x, p.pose.position.y = x, y
        p.pose.orientation.w = 1.0
        return p

    def advance(robot: str, dt: float) -> None:
        where[robot] = follow(where[robot], paths[robot], SPEED_MPS * dt)

    def spin(until: Any, deadline_s: float, *, moving: tuple[str, ...] = ROBOTS,
             talking: tuple[str, ...] = ROBOTS) -> None:
        end = time.monotonic() + deadline_s
        last = time.monotonic()
        while time.monotonic() < end and not until():
            now = time.monotonic()
            if now - last >= 0.1:
                for r in moving:
                    advance(r, now - last)
                for r in talking:
                    pose_pubs[r].publish(pose(*where[r]))
                last = now
            rclpy.spin_once(node, timeout_sec=0.02)

    def count(robot: str) -> int:
        return sum(1 for p in plans if p["robot"] == robot)

    phases: dict[str, float] = {}
    map_pub.publish(grid())
    spin(lambda: count("robot1") >= 1 and count("robot2") >= 1, 60.0)
    phases["first-plans"] = time.monotonic() - t0
    phase[0] = "search"
    spin(lambda: count("robot1") >= 6 and count("robot2") >= 6, 60.0)
    phases["search"] = time.monotonic() - t0

    phase[0] = "detection"  # robot1 stops and sees the target half a metre ahead of it
    x, y = where["robot1"]
    det = [x + 0.5, y]
    sent = [0.0]

    def detected() -> bool:
        if time.monotonic() - sent[0] >= 0.5:
            d = PointStamped()
            d.header.frame_id = "map"
            d.header.stamp = node.get_clock().now().to_msg()
            d.point.x, d.point.y = det
            det_pub.publish(d)
            sent[0] = time.monotonic()
        late = [e for e in estimates if e["phase"] == "detection"]
        return len(late) >= 6 and math.dist(late[-1]["mean"], det) < 0.5

    spin(detected, 30.0, moving=("robot2",))
    phases["detection"] = time.monotonic() - t0

    phase[0] = "malformed"
    for _ in range(5):
        map_pub.publish(grid(truncate=7))
        pose_pubs["robot1"].publish(pose(float("nan"), 1.0))
        pose_pubs["robot2"].publish(pose(*where["robot2"], frame="odom"))
        spin(lambda: False, 0.3)
    map_pub.publish(grid())  # the good map again, so the latched one is valid
    before = count("robot1")
    spin(lambda: count("robot1") >= before + 2, 30.0)
    phases["malformed"] = time.monotonic() - t0

    phase[0] = "silence"  # robot2 disappears
    before = count("robot1")
    spin(lambda: count("robot1") >= before + 4, 60.0, talking=("robot1",), moving=("robot1",))
    phases["silence"] = time.monotonic() - t0

    print(json.dumps({"plans": plans, "estimates": estimates, "detection_xy": det,
                      "phases": phases, "searched_max": searched_max[0]}), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
