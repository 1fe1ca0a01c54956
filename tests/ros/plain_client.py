"""A plain rclpy client that uses NO teamsearch code: it plays the robots and the map server.

Run by test_ros_nodes.py inside the private network namespace, against ``teamsearch ros serve``
configured with two robots ``alpha`` (rank 1) and ``beta`` (rank 2). Each phase lasts until
what it provokes has happened (the server's answer, or its warning on ``/rosout``), with a
generous wall deadline (``DEADLINE_S``) only for giving up; a phase that gives up is listed in
the report's ``timed_out``:

1. publish a 10 m x 10 m map (left half known free, right half unknown) and both poses until
   both robots have received a Path and a goal;
2. "malformed": send each kind of bad message 5 times (map with a wrong data length, NaN pose,
   pose in an unknown frame, detection from an unknown robot, detection in an unknown frame),
   keep sending good poses, until the server has warned about each kind;
3. "inside-obstacle": alpha's pose inside a known obstacle until the server warns that it could
   not plan, then "after": good messages only, until two more plans for alpha have arrived;
4. "beta-silent": stop beta's poses until the server has warned that beta is lost and then
   planned alpha again, then "rejoin": both again until a plan for beta arrives.

Prints one JSON line with what it received.
"""

from __future__ import annotations

import json
import math
import sys
import time
from typing import Any

DEADLINE_S = 60.0  # wall s: only for giving up on a phase, never a measured margin


def main() -> int:
    """Run the phases and print the JSON report."""
    import rclpy
    from geometry_msgs.msg import PointStamped, PoseStamped
    from nav_msgs.msg import OccupancyGrid, Path
    from rcl_interfaces.msg import Log
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from visualization_msgs.msg import MarkerArray

    rclpy.init()
    node = rclpy.create_node("plain_client")
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    map_pub = node.create_publisher(OccupancyGrid, "map", latched)
    pose_pubs = {r: node.create_publisher(PoseStamped, f"/{r}/pose", 10) for r in ("alpha", "beta")}
    det_shared = node.create_publisher(PointStamped, "detections", 10)
    det_alpha = node.create_publisher(PointStamped, "/alpha/detection", 10)
    received: dict[str, list[dict[str, Any]]] = {}
    phase = ["start"]

    def keep(topic: str) -> Any:
        def cb(msg: Any) -> None:
            if isinstance(msg, Path):
                poses = [[p.pose.position.x, p.pose.position.y] for p in msg.poses]
                doc = {"frame_id": msg.header.frame_id, "poses": poses,
                       "pose_frames": sorted({p.header.frame_id for p in msg.poses}),
                       "stamp_s": msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec}
            elif isinstance(msg, PoseStamped):
                q = msg.pose.orientation
                doc = {"frame_id": msg.header.frame_id,
                       "xy": [msg.pose.position.x, msg.pose.position.y],
                       "q_norm": math.sqrt(q.x**2 + q.y**2 + q.z**2 + q.w**2)}
            elif isinstance(msg, MarkerArray):
                doc = {"types": [m.type for m in msg.markers],
                       "actions": [m.action for m in msg.markers],
                       "frames": sorted({m.header.frame_id for m in msg.markers}),
                       "texts": [m.text for m in msg.markers if m.text]}
            else:
                doc = {"frame_id": msg.header.frame_id, "width": msg.info.width,
                       "height": msg.info.height, "n": len(msg.data),
                       "min": min(msg.data), "max": max(msg.data)}
            doc["phase"] = phase[0]
            received.setdefault(topic, []).append(doc)
        return cb

    for r in ("alpha", "beta"):
        node.create_subscription(Path, f"/{r}/plan", keep(f"/{r}/plan"), latched)
        node.create_subscription(PoseStamped, f"/{r}/goal_pose", keep(f"/{r}/goal_pose"), latched)
    node.create_subscription(OccupancyGrid, "entropy_map", keep("entropy_map"), latched)
    node.create_subscription(OccupancyGrid, "target_belief", keep("target_belief"), latched)
    node.create_subscription(MarkerArray, "candidates", keep("candidates"), 10)
    logged: list[tuple[float, str]] = []  # the server's log lines (stamp, text), from /rosout
    node.create_subscription(
        Log, "/rosout", lambda m: logged.append((m.stamp.sec + 1e-9 * m.stamp.nanosec, m.msg)),
        QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE),
    )

    def grid(n_data_delta: int = 0) -> OccupancyGrid:
        g = OccupancyGrid()
        g.header.frame_id = "map"
        g.header.stamp = node.get_clock().now().to_msg()
        g.info.resolution = 0.25
        g.info.width = 40
        g.info.height = 40
        g.info.origin.orientation.w = 1.0
        data = []
        for row in range(40):
            wall = [100] * 4 if row < 4 else [0] * 4  # a 1 m x 1 m block at x 2..3, y 0..1
            data += [0] * 8 + wall + [0] * 8 + [-1] * 20
        g.data = data[: len(data) + n_data_delta] if n_data_delta < 0 else data
        return g

    def pose(x: float, y: float, frame: str = "map") -> PoseStamped:
        p = PoseStamped()
        p.header.frame_id = frame
        p.header.stamp = node.get_clock().now().to_msg()
        p.pose.position.x = x
        p.pose.position.y = y
        p.pose.orientation.w = 1.0
        return p

    def point(frame: str) -> PointStamped:
        p = PointStamped()
        p.header.frame_id = frame
        p.header.stamp = node.get_clock().now().to_msg()
        p.point.x = 1.0
        return p

    where = {"alpha": (1.0, 1.0), "beta": (1.0, 8.0)}

    timed_out: list[str] = []

    def spin_until(until: Any, *, robots: tuple[str, ...] = ("alpha", "beta"),
                   seconds: float = DEADLINE_S) -> None:
        """Publish the robots' poses at 10 Hz and spin until ``until()`` or the deadline."""
        end = time.monotonic() + seconds
        next_pose = 0.0
        while time.monotonic() < end:
            if time.monotonic() >= next_pose:
                for r in robots:
                    pose_pubs[r].publish(pose(*where[r]))
                next_pose = time.monotonic() + 0.1
            rclpy.spin_once(node, timeout_sec=0.02)
            if until is not None and until():
                return
        if until is not None:
            timed_out.append(phase[0])

    def warned(*texts: str) -> Any:
        return lambda: all(any(t in line for _, line in logged) for t in texts)

    def plans_in(robot: str, name: str) -> int:
        return sum(d["phase"] == name for d in received.get(f"/{robot}/plan", []))

    map_pub.publish(grid())
    t0 = time.monotonic()
    spin_until(lambda: all(
        received.get(f"/{r}/{leaf}") for r in ("alpha", "beta") for leaf in ("plan", "goal_pose")
    ))
    first_plans_s = time.monotonic() - t0
    phase[0] = "malformed"
    for _ in range(5):
        map_pub.publish(grid(n_data_delta=-7))
        bad = pose(float("nan"), 1.0)
        pose_pubs["alpha"].publish(bad)
        pose_pubs["beta"].publish(pose(1.0, 8.0, frame="odom"))
        det_shared.publish(point("ghost/base_link"))
        det_alpha.publish(point("camera_link"))
        spin_until(None, seconds=0.3)
    map_pub.publish(grid())  # the good map again, so the latched one is valid
    spin_until(warned("dropped message on map:", "dropped message on /alpha/pose:",
                      "dropped message on /beta/pose:", "dropped message on detections:",
                      "dropped message on /alpha/detection:"))
    phase[0] = "inside-obstacle"  # a localisation glitch: alpha reported inside the block
    where["alpha"] = (2.5, 0.5)
    spin_until(warned("dropped message on planner: no plan this cycle"))
    where["alpha"] = (1.0, 1.0)
    phase[0] = "after"
    spin_until(lambda: plans_in("alpha", "after") >= 2)
    phase[0] = "beta-silent"
    def planned_after_beta_was_lost() -> bool:
        lost_s = [t for t, line in logged if "robot 'beta' lost" in line]
        plans = received.get("/alpha/plan", [])
        return bool(lost_s) and any(d["stamp_s"] > lost_s[0] for d in plans)

    spin_until(planned_after_beta_was_lost, robots=("alpha",))
    phase[0] = "rejoin"
    spin_until(lambda: plans_in("beta", "rejoin") >= 1 and plans_in("alpha", "rejoin") >= 1)
    report = {"first_plans_s": first_plans_s, "received": received, "timed_out": timed_out}
    print(json.dumps(report), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
