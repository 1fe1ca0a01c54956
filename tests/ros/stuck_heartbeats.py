"""Plays agents whose clock is stuck: heartbeats for the named robots, all stamped STAMP_S.

Usage: ``stuck_heartbeats.py STAMP_S NAME...``. Sends one ``std_msgs/Header`` heartbeat
(``frame_id = "<name> <rank> 1"``) per robot every 0.1 wall seconds until stopped, as agents
that are alive but starved of CPU (their clocks never advance) would. Plain rclpy, no
teamsearch code.
"""

from __future__ import annotations

import contextlib
import sys


def main(argv: list[str]) -> int:
    """Publish until SIGINT."""
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Header

    stamp_s = float(argv[1])
    names = argv[2:]
    rclpy.init()
    node = rclpy.create_node("stuck_heartbeats")
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(Header, "/teamsearch/heartbeat", qos)

    def beat() -> None:
        for rank, name in enumerate(names, start=1):
            msg = Header()
            msg.frame_id = f"{name} {rank} 1"
            msg.stamp.sec = int(stamp_s)
            msg.stamp.nanosec = round((stamp_s - int(stamp_s)) * 1e9)
            pub.publish(msg)

    node.create_timer(0.1, beat)
    print("beating", flush=True)
    with contextlib.suppress(KeyboardInterrupt):
        rclpy.spin(node)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
