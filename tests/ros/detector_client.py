"""A plain rclpy client with a detector that publishes at its own rate (no teamsearch code).

What a user with map_server and a camera person detector does (issue 16, item 0): publish the
building map latched on ``map``; publish two robots' poses (``alpha``, ``beta``) that follow
the plans they get; and, like a camera detector, report the target on ``/alpha/detection``
(geometry_msgs/PointStamped in ``map``, positives only) at 10 Hz while it is inside alpha's
square view with a clear line of sight on the map, nothing otherwise. It listens to the
server's ``target_estimate`` and to the agents' ``/<robot>/target_estimate``. The run ends
``AFTER_S`` wall seconds after the first detection; the report is ONE JSON document on stdout::

    {"plans": {robot: count}, "detections": [[t, x, y]...], "estimates": {source: [[t, x, y]...]},
     "in_view": [[t, bool]...], "first_plans_s": float}

The robots start moving (and the detector looking) once both robots have a plan and every
estimate source in ``SOURCES`` (comma-separated: ``server,alpha,beta``; default ``server``)
has published once.

Usage: ``python detector_client.py MAP.yaml X_ALPHA Y_ALPHA X_BETA Y_BETA X_TARGET Y_TARGET
FOV_HALF_WIDTH_M [SOURCES]``.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image
from prebuilt_client import follow, load_grid, open_client

ROBOTS = ("alpha", "beta")
SPEED_MPS = 0.6      # how fast the client's robots follow their paths (wall time)
DETECTOR_HZ = 10.0
AFTER_S = 25.0       # how long the run goes on after the first detection (wall seconds)
ESTIMATE_SOURCES = {"server": "target_estimate", "alpha": "/alpha/target_estimate",
                    "beta": "/beta/target_estimate"}


def line_of_sight(occ: np.ndarray, res: float, ox: float, oy: float,
                  a: tuple[float, float], b: tuple[float, float]) -> bool:
    """No occupied cell on the segment a → b (sampled every quarter cell)."""
    n = max(2, int(math.dist(a, b) / (0.25 * res)) + 1)
    for s in np.linspace(0.0, 1.0, n):
        x, y = a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])
        c, r = int((x - ox) // res), int((y - oy) // res)
        if not (0 <= r < occ.shape[0] and 0 <= c < occ.shape[1]) or occ[r, c] != 0:
            return False
    return True


def main(argv: list[str]) -> int:
    import rclpy
    from geometry_msgs.msg import PointStamped, PoseStamped, PoseWithCovarianceStamped
    from nav_msgs.msg import OccupancyGrid
    from nav_msgs.msg import Path as PathMsg

    yaml_path = Path(argv[0])
    meta, data = load_grid(yaml_path)
    img_w, img_h = Image.open(yaml_path.parent / meta["image"]).size
    res = float(meta["resolution"])
    ox, oy = float(meta["origin"][0]), float(meta["origin"][1])
    occ = np.array(data, dtype=int).reshape(img_h, img_w)
    where = {"alpha": [float(argv[1]), float(argv[2])], "beta": [float(argv[3]), float(argv[4])]}
    target = (float(argv[5]), float(argv[6]))
    half_width = float(argv[7])
    # the estimates to hear before the robots move: every listener is up (a detection sent
    # before a node subscribes is lost to it, as on a real team)
    wait_for = argv[8].split(",") if len(argv) > 8 else ["server"]

    node, latched, map_pub, pose_pubs, det_pub = open_client("detector_client", ROBOTS,
                                                              "/alpha/detection")
    t0 = time.monotonic()
    plans = {r: 0 for r in ROBOTS}
    paths: dict[str, list[list[float]]] = {r: [] for r in ROBOTS}
    estimates: dict[str, list[list[float]]] = {s: [] for s in ESTIMATE_SOURCES}

    def on_plan(robot: str) -> Any:
        def cb(msg: Any) -> None:
            xy = [[p.pose.position.x, p.pose.position.y] for p in msg.poses]
            plans[robot] += 1
            paths[robot] = xy[1:] if len(xy) > 1 else []
        return cb

    def on_estimate(source: str) -> Any:
        def cb(msg: Any) -> None:
            p = msg.pose.pose.position
            estimates[source].append([time.monotonic() - t0, p.x, p.y])
        return cb

    for r in ROBOTS:
        node.create_subscription(PathMsg, f"/{r}/plan", on_plan(r), latched)
    for source, topic in ESTIMATE_SOURCES.items():
        node.create_subscription(PoseWithCovarianceStamped, topic, on_estimate(source), latched)

    g = OccupancyGrid()
    g.header.frame_id = "map"
    g.header.stamp = node.get_clock().now().to_msg()
    g.info.resolution = res
    g.info.width, g.info.height = img_w, img_h
    g.info.origin.position.x, g.info.origin.position.y = ox, oy
    g.info.origin.orientation.w = 1.0
    g.data = data
    map_pub.publish(g)

    def sees_target() -> bool:
        x, y = where["alpha"]
        inside = abs(target[0] - x) <= half_width and abs(target[1] - y) <= half_width
        return inside and line_of_sight(occ, res, ox, oy, (x, y), target)

    detections: list[list[float]] = []
    in_view: list[list[Any]] = []
    first_plans_s: float | None = None
    last_move = last_detect = time.monotonic()
    deadline = time.monotonic() + 150.0
    while time.monotonic() < deadline:
        now = time.monotonic()
        if (first_plans_s is None and all(plans.values())
                and all(estimates[source] for source in wait_for)):
            first_plans_s = now - t0
        if detections and now - t0 > detections[0][0] + AFTER_S:
            break
        if now - last_move >= 0.1:
            if first_plans_s is not None:
                for r in ROBOTS:
                    where[r] = follow(where[r], paths[r], SPEED_MPS * (now - last_move))
            stamp = node.get_clock().now().to_msg()
            for r in ROBOTS:
                p = PoseStamped()
                p.header.frame_id = "map"
                p.header.stamp = stamp
                p.pose.position.x, p.pose.position.y = where[r]
                p.pose.orientation.w = 1.0
                pose_pubs[r].publish(p)
            last_move = now
        if now - last_detect >= 1.0 / DETECTOR_HZ:
            last_detect = now
            seen = sees_target()
            in_view.append([now - t0, seen])
            if seen and first_plans_s is not None:
                d = PointStamped()
                d.header.frame_id = "map"
                d.header.stamp = node.get_clock().now().to_msg()
                d.point.x, d.point.y = target
                det_pub.publish(d)
                detections.append([now - t0, *target])
        rclpy.spin_once(node, timeout_sec=0.01)

    print(json.dumps({"plans": plans, "detections": detections, "estimates": estimates,
                      "in_view": in_view, "first_plans_s": first_plans_s}), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
