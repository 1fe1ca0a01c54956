"""A plain rclpy client with a person detector that scores everybody it sees (no teamsearch
code; issue 16, item 1).

It publishes the building map latched on ``map`` and robot alpha's pose (standing still), and,
at 10 Hz, one ``sensor_msgs/PointCloud2`` on ``/alpha/scored_detections`` (FLOAT32 fields x, y,
score, in ``map``): for ``PHASE_S`` wall seconds only a look-alike at (X_LOOK, Y_LOOK) with
scores ~ N(0.5, 0.15), then for ``PHASE_S`` more the look-alike and the person sought at
(X_TARGET, Y_TARGET) with scores ~ N(0.8, 0.15) (both truncated to [0, 1], seeded). It starts
once the server's first plan has arrived and prints ONE JSON document on stdout::

    {"target_from_s": float, "estimates": [[t, x, y]...], "plans": int}

Usage: ``python scored_client.py MAP.yaml X_ALPHA Y_ALPHA X_LOOK Y_LOOK X_TARGET Y_TARGET``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image
from prebuilt_client import load_grid, open_client

PHASE_S = 6.0
DETECTOR_HZ = 10.0


def cloud(node: Any, points: list[tuple[float, float, float]]) -> Any:
    from sensor_msgs.msg import PointCloud2, PointField

    msg = PointCloud2()
    msg.header.frame_id = "map"
    msg.header.stamp = node.get_clock().now().to_msg()
    msg.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                  for i, n in enumerate(("x", "y", "score"))]
    msg.height, msg.width = 1, len(points)
    msg.is_bigendian, msg.is_dense = False, True
    msg.point_step, msg.row_step = 12, 12 * len(points)
    msg.data = np.asarray(points, dtype="<f4").tobytes()
    return msg


def main(argv: list[str]) -> int:
    import rclpy
    from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
    from nav_msgs.msg import OccupancyGrid
    from nav_msgs.msg import Path as PathMsg
    from sensor_msgs.msg import PointCloud2

    yaml_path = Path(argv[0])
    meta, data = load_grid(yaml_path)
    img_w, img_h = Image.open(yaml_path.parent / meta["image"]).size
    alpha = (float(argv[1]), float(argv[2]))
    look_alike = (float(argv[3]), float(argv[4]))
    target = (float(argv[5]), float(argv[6]))
    node, latched, map_pub, pose_pubs, _ = open_client("scored_client", ("alpha",),
                                                       "/alpha/detection")
    det_pub = node.create_publisher(PointCloud2, "/alpha/scored_detections", 10)
    t0 = time.monotonic()
    plans = [0]
    estimates: list[list[float]] = []
    node.create_subscription(PathMsg, "/alpha/plan", lambda m: plans.__setitem__(0, plans[0] + 1),
                             latched)
    node.create_subscription(
        PoseWithCovarianceStamped, "target_estimate",
        lambda m: estimates.append([time.monotonic() - t0, m.pose.pose.position.x,
                                    m.pose.pose.position.y]), latched)
    g = OccupancyGrid()
    g.header.frame_id = "map"
    g.header.stamp = node.get_clock().now().to_msg()
    g.info.resolution = float(meta["resolution"])
    g.info.width, g.info.height = img_w, img_h
    g.info.origin.position.x = float(meta["origin"][0])
    g.info.origin.position.y = float(meta["origin"][1])
    g.info.origin.orientation.w = 1.0
    g.data = data
    map_pub.publish(g)
    rng = np.random.default_rng(7)

    def score(mean: float) -> float:
        while True:
            s = float(rng.normal(mean, 0.15))
            if 0.0 <= s <= 1.0:
                return s

    started: float | None = None
    last_pose = last_detect = time.monotonic()
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline:
        now = time.monotonic()
        if started is None and plans[0]:
            started = now
        if started is not None and now - started > 2 * PHASE_S:
            break
        if now - last_pose >= 0.1:
            p = PoseStamped()
            p.header.frame_id = "map"
            p.header.stamp = node.get_clock().now().to_msg()
            p.pose.position.x, p.pose.position.y = alpha
            p.pose.orientation.w = 1.0
            pose_pubs["alpha"].publish(p)
            last_pose = now
        if started is not None and now - last_detect >= 1.0 / DETECTOR_HZ:
            last_detect = now
            people = [(*look_alike, score(0.5))]
            if now - started >= PHASE_S:
                people.append((*target, score(0.8)))
            det_pub.publish(cloud(node, people))
        rclpy.spin_once(node, timeout_sec=0.01)
    print(json.dumps({"target_from_s": None if started is None else started - t0 + PHASE_S,
                      "estimates": estimates, "plans": plans[0]}), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
