"""``teamsearch ros record``: a live ROS search (server or agents) into the bag layout of
``teamsearch run --record``.

The node subscribes (raw: the CDR bytes are written as they arrive, nothing is decoded) to the
team's topics from the parameters file — the map, every robot's pose (its ``pose_type``),
plan, goal and detections, the shared detections, the server's ``entropy_map``,
``target_belief``, ``searched``, ``target_estimate`` and ``candidates``, ``/clock`` and
``/tf`` — and writes them under the names the live nodes use, stamped with the node's clock
(``/clock`` under ``use_sim_time``). The parameters file itself goes in as
``/teamsearch/params``, so ``teamsearch evaluate BAG`` needs nothing else. Latched topics are
subscribed transient-local (a recorder started late still gets the map and the last plans),
streams best-effort (which matches reliable and best-effort publishers).

The bag is flushed every wall second (:class:`~teamsearch.record.bagfile.BagWriter`), so a
recorder that is killed leaves a bag readable up to the cut; SIGINT/SIGTERM close it
complete.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, TextIO

from geometry_msgs.msg import PointStamped, PoseArray, PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from nav_msgs.msg import Path as PathMsg
from rclpy.context import Context
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from teamsearch.record.bagfile import BagWriter
from teamsearch.ros.params import RosParams
from teamsearch.ros.runtime import latched_qos, make_node, now_s, run_nodes, stream_qos, wall_timer

__all__ = ["RecordNode", "record_topics", "run_record"]

RECORD_NODE = "teamsearch_record"

_POSE_CLASSES = {"PoseStamped": PoseStamped, "Odometry": Odometry,
                 "PoseWithCovarianceStamped": PoseWithCovarianceStamped}


def _abs(topic: str) -> str:
    return topic if topic.startswith("/") else "/" + topic


def record_topics(params: RosParams) -> dict[str, tuple[Any, bool]]:
    """``{topic: (message class, latched)}`` of everything a search's nodes exchange."""
    topics: dict[str, tuple[Any, bool]] = {
        "/clock": (Clock, False),
        _abs(params.map_topic): (OccupancyGrid, True),
        _abs(params.entropy_topic): (OccupancyGrid, True),
        _abs(params.belief_topic): (OccupancyGrid, True),
        _abs(params.searched_topic): (OccupancyGrid, True),
        _abs(params.estimate_topic): (PoseWithCovarianceStamped, True),
        _abs(params.candidates_topic): (MarkerArray, False),
        _abs(params.detections_topic): (PointStamped, False),
    }
    try:
        from tf2_msgs.msg import TFMessage  # type: ignore[import-not-found,unused-ignore]

        topics["/tf"] = (TFMessage, False)
    except ImportError:  # the tf2_msgs wheel is not a dependency of the ros extra
        pass
    for r in params.ranked():
        topics[_abs(r.resolved_pose_topic)] = (_POSE_CLASSES[r.pose_type], False)
        topics[_abs(r.resolved_plan_topic)] = (PathMsg, True)
        topics[_abs(r.goal_topic)] = (PoseStamped, True)
        topics[_abs(r.detection_topic)] = (PointStamped, False)
        topics[_abs(r.looks_topic)] = (PoseArray, False)
    return topics


def _type_name(cls: Any) -> str:
    module = cls.__module__.split(".")[0]
    return f"{module}/msg/{cls.__name__}"


class RecordNode:
    """Subscribes to the search's topics and writes them into ``bag``."""

    def __init__(self, node: Node, params: RosParams, params_text: str, bag: Path,
                 max_time_s: float | None = None, log: TextIO | None = None) -> None:
        self.node = node
        topics = record_topics(params)
        types = {t: _type_name(cls) for t, (cls, _) in topics.items()}
        types["/teamsearch/params"] = "std_msgs/msg/String"
        self.bag = BagWriter(bag, types, latched=[t for t, (_, held) in topics.items() if held]
                             + ["/teamsearch/params"])
        from rclpy.serialization import serialize_message

        self.bag.write_cdr("/teamsearch/params", serialize_message(String(data=params_text)),
                           0.0)
        self.max_time_s = max_time_s
        self.done = False
        self._log = log
        self.counts: dict[str, int] = dict.fromkeys(topics, 0)
        for topic, (cls, held) in topics.items():
            qos = latched_qos(1) if held else stream_qos(50, reliable=False)
            node.create_subscription(cls, topic, self._writer_for(topic), qos, raw=True)
        wall_timer(node, 1.0, self._tick)

    def _writer_for(self, topic: str) -> Any:
        def write(data: bytes) -> None:
            if self.done:
                return
            self.bag.write_cdr(topic, data, max(0.0, now_s(self.node)))
            self.counts[topic] += 1
        return write

    def _tick(self) -> None:
        self.bag.flush(force=True)
        if self.max_time_s is not None and now_s(self.node) >= self.max_time_s:
            self.done = True
        if self._log is not None:
            self._log.write(f'{{"event": "recording", "t_s": {now_s(self.node):.3f}, '
                            f'"messages": {self.bag.messages}}}\n')
            self._log.flush()


def run_record(params: RosParams, params_text: str, bag: Path, *,
               max_time_s: float | None = None, quiet: bool = False) -> int:
    """Record until SIGINT/SIGTERM (or ``max_time_s`` of node time); the bag is closed
    complete either way."""
    holder: list[RecordNode] = []

    def build(context: Context) -> list[Node]:
        node = make_node(RECORD_NODE, use_sim_time=params.use_sim_time, context=context)
        holder.append(RecordNode(node, params, params_text, bag, max_time_s,
                                 None if quiet else sys.stdout))
        return [node]

    try:
        run_nodes(build, should_stop=lambda: bool(holder) and holder[0].done)
    finally:
        if holder:
            holder[0].bag.close()
    return 0
