"""The search server (``teamsearch ros serve``): the paper's centralised mode over ROS 2.

Subscribes (``<r>`` = each configured robot):

==========================  ====================================  ==========================
topic                       type                                  QoS
==========================  ====================================  ==========================
``map``                     nav_msgs/OccupancyGrid                reliable, transient-local
``/<r>/pose`` (``odom``,    PoseStamped (Odometry,                ``qos.sensor_reliability``
``amcl_pose``)              PoseWithCovarianceStamped)
``/<r>/detection``          geometry_msgs/PointStamped            ``qos.sensor_reliability``
``/<r>/detections``         geometry_msgs/PoseArray (every look)  ``qos.sensor_reliability``
``detections``              geometry_msgs/PointStamped            (frame ``<r>/base_link``)
``/<r>/scored_detections``  sensor_msgs/PointCloud2 (x, y, score  ``qos.sensor_reliability``
                            per person; with ``identity`` only)
==========================  ====================================  ==========================

Publishes ``/<r>/plan`` (nav_msgs/Path) and ``/<r>/goal_pose`` (geometry_msgs/PoseStamped, the
topic Nav2's bt_navigator follows; sent only when the goal changes) for each live robot,
latched; ``target_estimate`` (geometry_msgs/PoseWithCovarianceStamped: the belief's mean and
covariance) every sensing cycle; and for RViz ``entropy_map``, ``target_belief`` and
``searched`` (OccupancyGrid, 0..100 scaled; ``searched`` is the searched layer, the chance a
target there would have been seen) and ``candidates`` (visualization_msgs/MarkerArray). JSON
events on stdout: ``plan``, ``found`` (once the belief concentrates, see ``found_radius_m``;
with ``identity``: once a track is confirmed, which ``found`` and ``target_estimate`` name),
``progress`` (plans per robot per minute, every ``progress_period_s``), ``lost``.

Every bad message is dropped with one rate-limited warning (topic + reason), the node carries
on. Replanning follows :meth:`teamsearch.ros.core.SearchCore.replan_reasons` (the shared
:class:`~teamsearch.session.SearchSession`'s events, at most once per
``min_replan_interval_s``).
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable
from typing import Any, TextIO

import numpy as np
from geometry_msgs.msg import PointStamped, PoseArray, PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from rclpy.context import Context
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2
from visualization_msgs.msg import MarkerArray

from teamsearch.errors import InputError, TeamsearchError
from teamsearch.planning.registry import make_planner
from teamsearch.planning.types import TeamPlan
from teamsearch.ros.core import SearchCore, planner_config, plans_summary, warm_up
from teamsearch.ros.markers import CandidateMarker, candidate_markers
from teamsearch.ros.messages import (
    MapLimits,
    Pose2D,
    detection_from_point,
    look_from_pose_array,
    occupancy_grid_from_values,
    occupancy_map_from_grid,
    path_msg,
    pose_from_odometry,
    pose_from_pose_stamped,
    pose_from_pose_with_covariance,
    pose_stamped_msg,
    pose_with_covariance_msg,
)
from teamsearch.ros.params import SERVER_NODE, RobotParams, RosParams
from teamsearch.ros.ratelimit import RateLimitedLogger
from teamsearch.ros.report import found_event
from teamsearch.ros.runtime import (
    ClockWatch,
    latched_qos,
    make_node,
    now_s,
    run_nodes,
    stream_qos,
    wall_timer,
)
from teamsearch.ros.scored import scored_look_from_cloud

TICK_WALL_S = 0.02
"""Wall period of the nodes' event loop; the logic itself runs on ROS time."""


def map_limits(params: RosParams) -> MapLimits:
    """The map acceptance limits of the parameters."""
    return MapLimits(
        max_cells=params.max_map_cells,
        min_resolution_m=params.min_map_resolution_m,
        max_resolution_m=params.max_map_resolution_m,
    )


_POSE_TYPES: dict[str, tuple[Any, Callable[..., Pose2D]]] = {
    "PoseStamped": (PoseStamped, pose_from_pose_stamped),
    "Odometry": (Odometry, pose_from_odometry),
    "PoseWithCovarianceStamped": (PoseWithCovarianceStamped, pose_from_pose_with_covariance),
}
"""Pose message class and converter of each ``pose_type``."""


class MessageIntake:
    """Subscriptions shared by the server and the agents: map, poses, detections.

    Validates every message, feeds :class:`SearchCore`, drops bad ones through a
    :class:`RateLimitedLogger`. ``on_event`` gets ``("map" | "pose" | "joined", robot)``.
    """

    def __init__(
        self,
        node: Node,
        params: RosParams,
        core: SearchCore,
        *,
        on_event: Callable[[str, str], None] = lambda kind, who: None,
    ) -> None:
        self.node = node
        self.params = params
        self.core = core
        self.on_event = on_event
        self.drops = RateLimitedLogger(node.get_logger(), period_s=params.warn_period_s)
        self.poses: dict[str, Pose2D] = {}
        self.first_map_s: float | None = None
        self.map_count = 0
        qos = params.qos
        sensor = stream_qos(qos.pose_depth, reliable=qos.sensor_reliability == "reliable")
        detection = stream_qos(qos.detection_depth, reliable=qos.sensor_reliability == "reliable")
        node.create_subscription(
            OccupancyGrid, params.map_topic, self._on_map, latched_qos(qos.map_depth)
        )
        for robot in params.ranked():
            topic = robot.resolved_pose_topic
            msg_type, _ = _POSE_TYPES[robot.pose_type]
            node.create_subscription(msg_type, topic, self._pose_cb(robot, topic), sensor)
            node.create_subscription(
                PointStamped,
                robot.detection_topic,
                self._detection_cb(robot.name, robot.detection_topic),
                detection,
            )
            node.create_subscription(
                PoseArray, robot.looks_topic, self._look_cb(robot.name, robot.looks_topic),
                detection,
            )
            if params.identity is not None:
                node.create_subscription(
                    PointCloud2, robot.scored_looks_topic,
                    self._sighting_cb(robot.name, robot.scored_looks_topic,
                                      scored_look_from_cloud, self.core.on_scored_look),
                    detection,
                )
        node.create_subscription(
            PointStamped,
            params.detections_topic,
            self._detection_cb(None, params.detections_topic),
            detection,
        )
        self._robot_of_frame = {
            r.resolved_base_frame.lstrip("/"): r.name for r in params.robots.values()
        }

    def _on_map(self, msg: OccupancyGrid) -> None:
        topic = self.params.map_topic
        try:
            occ = occupancy_map_from_grid(
                msg,
                topic=topic,
                global_frame=self.params.global_frame,
                limits=map_limits(self.params),
            )
        except InputError as err:
            self.drops.drop(topic, err.reason if err.key is None else f"{err.key}: {err.reason}")
            return
        self.core.on_map(occ)
        self.map_count += 1
        if self.first_map_s is None:
            self.first_map_s = time.monotonic()
        self.on_event("map", "")

    def _pose_cb(self, robot: RobotParams, topic: str) -> Callable[[Any], None]:
        _, convert = _POSE_TYPES[robot.pose_type]

        def cb(msg: Any) -> None:
            try:
                pose = convert(msg, topic=topic, global_frame=self.params.global_frame)
            except InputError as err:
                self.drops.drop(topic, f"{err.key}: {err.reason}" if err.key else err.reason)
                return
            frame = self.core.frame
            if frame is not None and not frame.contains_world([[pose.x_m, pose.y_m]])[0]:
                self.drops.drop(topic, f"pose ({pose.x_m:.2f}, {pose.y_m:.2f}) is outside the map")
                return
            self.poses[robot.name] = pose
            joined = self.core.on_pose(robot.name, pose, now_s(self.node))
            self.on_event("joined" if joined else "pose", robot.name)

        return cb

    def _detection_cb(self, robot: str | None, topic: str) -> Callable[[Any], None]:
        """A positives-only detection (PointStamped) of ``robot`` (None: named by its frame)."""
        return self._sighting_cb(robot, topic, detection_from_point, self.core.on_detection)

    def _look_cb(self, robot: str, topic: str) -> Callable[[Any], None]:
        """A look of ``robot``'s detector (PoseArray; empty: it saw nothing)."""
        return self._sighting_cb(robot, topic, look_from_pose_array, self.core.on_look)

    def _sighting_cb(self, robot: str | None, topic: str, convert: Callable[..., Any],
                     deliver: Callable[[Any, float], None]) -> Callable[[Any], None]:
        def cb(msg: Any) -> None:
            try:
                sighting = convert(
                    msg,
                    topic=topic,
                    global_frame=self.params.global_frame,
                    robot=robot,
                    robot_of_frame=self._robot_of_frame,
                    robot_poses=self.poses,
                )
            except InputError as err:
                self.drops.drop(topic, f"{err.key}: {err.reason}" if err.key else err.reason)
                return
            deliver(sighting, now_s(self.node))
            self.on_event("detection", sighting.robot)

        return cb


class SearchServer:
    """The centralised search server node.

    Args:
        params: validated parameters.
        context: the rclpy context.
        node_name: ROS node name.
        events: where JSON event lines go (plans, robots lost/joined); None = nowhere.
    """

    def __init__(
        self,
        params: RosParams,
        *,
        context: Context | None = None,
        node_name: str = SERVER_NODE,
        events: TextIO | None = None,
    ) -> None:
        self.params = params
        self.node = make_node(node_name, use_sim_time=params.use_sim_time, context=context)
        self.events = events
        planner = make_planner(params.planner.name, planner_config(params))
        rng = np.random.default_rng(np.random.SeedSequence(params.seed))
        warm_up(planner, params.ranked())
        self.core = SearchCore(params, planner, rng)
        self.intake = MessageIntake(self.node, params, self.core)
        self.plan_count = 0
        self.last_plan: TeamPlan | None = None
        self._published_goal: dict[str, tuple[float, float]] = {}
        self._plan_pubs = {}
        self._goal_pubs = {}
        latched = latched_qos(params.qos.plan_depth)
        for robot in params.ranked():
            self._plan_pubs[robot.name] = self.node.create_publisher(
                Path, robot.resolved_plan_topic, latched
            )
            self._goal_pubs[robot.name] = self.node.create_publisher(
                PoseStamped, robot.goal_topic, latched
            )
        self._entropy_pub = self.node.create_publisher(
            OccupancyGrid, params.entropy_topic, latched_qos(1)
        )
        self._belief_pub = self.node.create_publisher(
            OccupancyGrid, params.belief_topic, latched_qos(1)
        )
        self._searched_pub = self.node.create_publisher(
            OccupancyGrid, params.searched_topic, latched_qos(1)
        )
        self._estimate_pub = self.node.create_publisher(
            PoseWithCovarianceStamped, params.estimate_topic, latched_qos(1)
        )
        self._progress_s: float | None = None
        self._plans_at_progress: dict[str, int] = {}
        self.found_emitted = False
        self._markers_pub = self.node.create_publisher(
            MarkerArray, params.candidates_topic, stream_qos(1)
        )
        self._last_tick_s: float | None = None
        self.clock = ClockWatch(self.node, use_sim_time=params.use_sim_time)
        wall_timer(self.node, TICK_WALL_S, self._tick)

    def _emit(self, **event: Any) -> None:
        if self.events is not None:
            print(json.dumps(event), file=self.events, flush=True)

    def _tick(self) -> None:
        if not self.clock.ready:
            return  # no /clock yet
        t = now_s(self.node)
        if self._last_tick_s is None or t - self._last_tick_s >= self.params.sense_period_s:
            self._last_tick_s = t
            _, lost = self.core.update_liveness(t)
            for name in lost:
                self.node.get_logger().warning(
                    f"robot {name!r} lost: no pose for {self.params.pose_timeout_s:g} s; its "
                    "share goes to the others"
                )
                self._emit(event="lost", robot=name, t_s=t)
                self._published_goal.pop(name, None)
            if self.core.sense(t) == 0:
                # nothing seen yet (no pose): sense again next tick, not a sensing period
                # later, which never comes while `ros sim` holds the clock for the first plans
                self._last_tick_s = None
            self._publish_estimate(t)
        reasons = self.core.replan_reasons(t)
        if reasons:
            self.replan(t, reasons)
        self._progress(t)

    def _publish_estimate(self, t_s: float) -> None:
        """``target_estimate`` every sensing cycle (with ``identity``: the confirmed track,
        nothing before); the ``found`` event once (naming the track)."""
        rep = self.core.reported()
        if rep is None:
            return
        self._estimate_pub.publish(pose_with_covariance_msg(
            *rep.xy, rep.covariance, frame_id=self.params.global_frame, t_s=t_s))
        if rep.found and not self.found_emitted:
            self.found_emitted = True
            x, y = rep.xy
            self.node.get_logger().info(
                f"target found near ({x:.2f}, {y:.2f}) m (p = {rep.probability:.2f} within "
                f"{self.params.found_radius_m:g} m)" if rep.track is None else
                f"person sought confirmed: track {rep.track} at ({x:.2f}, {y:.2f}) m "
                f"(p = {rep.probability:.3f})")
            self._emit(**found_event(rep, t_s))

    def _progress(self, t_s: float) -> None:
        """The periodic ``progress`` event: plans per robot per minute since the last one."""
        if self._progress_s is None:
            self._progress_s = t_s
            return
        span = t_s - self._progress_s
        if span < self.params.progress_period_s:
            return
        counts = {r: self.core.plans_of(r) for r in self.params.robots}
        rate = {r: round(60.0 * (n - self._plans_at_progress.get(r, 0)) / span, 2)
                for r, n in counts.items()}
        self._plans_at_progress = counts
        self._progress_s = t_s
        est = self.core.estimate()
        self._emit(event="progress", t_s=t_s, plans_per_min=rate,
                   live=[r.name for r in self.core.live_robots()],
                   found_probability=None if est is None else round(
                       est.probability_within_radius, 4))

    def replan(self, t_s: float, reasons: tuple[str, ...]) -> TeamPlan | None:
        """Plan the live team and publish plans, goals and the RViz topics.

        A planning failure (a robot reported inside a known obstacle, ...) is logged like a
        dropped message and retried on the next event; the node keeps running.
        """
        wall0 = time.perf_counter()
        try:
            team = self.core.plan_team(t_s, reasons)
        except TeamsearchError as err:
            self.core.mark_planned(t_s)
            self.intake.drops.drop("planner", f"no plan this cycle: {err}")
            self._emit(event="plan-failed", t_s=t_s, reasons=list(reasons), error=str(err))
            return None
        self.plan_count += 1
        self.last_plan = team
        frame_id = self.params.global_frame
        for plan in team.plans:
            self._plan_pubs[plan.robot].publish(
                path_msg(plan.waypoints_xy, frame_id=frame_id, t_s=t_s)
            )
            if plan.goal_xy is None:
                continue
            old = self._published_goal.get(plan.robot)
            if old is not None and math.dist(old, plan.goal_xy) < 1e-6:
                continue
            wp = plan.waypoints_xy
            yaw = math.atan2(wp[-1, 1] - wp[-2, 1], wp[-1, 0] - wp[-2, 0]) if len(wp) >= 2 else 0.0
            self._goal_pubs[plan.robot].publish(
                pose_stamped_msg(plan.goal_xy[0], plan.goal_xy[1], yaw, frame_id=frame_id, t_s=t_s)
            )
            self._published_goal[plan.robot] = plan.goal_xy
        plan_ms = 1e3 * (time.perf_counter() - wall0)
        if self.params.publish_viz:
            self.publish_viz(t_s, team)
        self._emit(
            event="plan",
            t_s=t_s,
            reasons=list(reasons),
            plan_ms=round(plan_ms, 2),
            plans=plans_summary(team.plans),
        )
        return team

    def publish_viz(self, t_s: float, team: TeamPlan) -> None:
        """Publish ``entropy_map``, ``target_belief``, ``searched`` and ``candidates``."""
        grid, belief = self.core.grid_map, self.core.belief
        if grid is None or belief is None:
            return
        frame_id = self.params.global_frame
        self._entropy_pub.publish(
            occupancy_grid_from_values(
                grid.frame, grid.entropy_bits(), frame_id=frame_id, t_s=t_s, scale_max=1.0
            )
        )
        self._belief_pub.publish(
            occupancy_grid_from_values(
                belief.frame, belief.probabilities, frame_id=frame_id, t_s=t_s
            )
        )
        searched = self.core.searched()
        if searched is not None:
            self._searched_pub.publish(occupancy_grid_from_values(
                grid.frame, searched, frame_id=frame_id, t_s=t_s, scale_max=1.0))
        markers: list[CandidateMarker] = []
        for plan in team.plans:
            for i, cand in enumerate(plan.candidates):
                goal = cand.waypoints_xy[-1] if len(cand.waypoints_xy) else None
                if goal is None:
                    continue
                markers.append(
                    CandidateMarker(
                        plan.robot,
                        float(goal[0]),
                        float(goal[1]),
                        float(cand.utility),
                        i == plan.chosen,
                    )
                )
        self._markers_pub.publish(
            candidate_markers(markers, robots=list(self.params.robots), frame_id=frame_id, t_s=t_s)
        )


def serve(params: RosParams, *, events: TextIO | None = sys.stdout) -> int:
    """Run the search server until SIGINT/SIGTERM; returns the exit code (0)."""

    def build(context: Context) -> list[Node]:
        server = SearchServer(params, context=context, events=events)
        server.node.get_logger().info(
            f"search server up: {len(params.robots)} robots, planner {params.planner.name!r}, "
            f"frame {params.global_frame!r}"
        )
        return [server.node]

    run_nodes(build)
    return 0
