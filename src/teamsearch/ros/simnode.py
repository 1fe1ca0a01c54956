"""Simulated robots over ROS (``teamsearch ros sim SCENARIO``): the Gazebo-free world.

Runs the in-process :class:`~teamsearch.sim.simulator.Simulator` world (true map, robots with
their DWA controllers, the target, the ray sensors and the fused map) but takes the robots'
paths from ROS instead of from its own planner:

* subscribes ``/<r>/plan`` (nav_msgs/Path; each new path goes straight to that robot's DWA
  controller) and ``/<r>/goal_pose`` (geometry_msgs/PoseStamped; a straight path to it, for a
  Nav2-style client that sends only goals);
* publishes ``map`` (the FUSED known map, nav_msgs/OccupancyGrid, transient-local) when it
  changes, each robot's pose (its ``pose_type`` on its pose topic) every step,
  ``/<r>/detections`` (PoseArray in the global frame) for every look of the robot's detector
  (one per simulation step: the detection, or an empty array when it saw nothing), and
  ``/clock`` (rosgraph_msgs/Clock) so the other nodes can run on simulated time;
* with ``wait_for_plans_s > 0`` holds the clock at 0 until every robot has received a path
  (or that many wall seconds pass), so a slow-starting planner does not cost simulated time;
* with ``lockstep_s`` (``--lockstep S``), never runs more than ``S`` simulated seconds ahead
  of the newest time stamp heard from each planner (an agent's heartbeats, a robot's plans;
  0 before the first), so a planner starved of CPU holds the clock instead of falling behind
  it; one silent for ``lockstep_grace_wall_s`` wall seconds (killed, frozen) is no longer
  waited for until heard again;
* steps ``time_scale`` times faster than real time and, when the target is found or
  ``max_time_s`` passes, prints one JSON summary line (the simulator's ``to_summary()`` plus
  ``"ros": true``) and exits.

The simulator's own replanning events ("arrived", "stuck", "period") call a relay planner that
returns each robot's current path from ROS (or "hold here" before the first one), so no planning
happens in this process.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Sequence
from typing import Any, TextIO

import numpy as np
from geometry_msgs.msg import (
    PoseArray,
    PoseStamped,
    PoseWithCovariance,
    PoseWithCovarianceStamped,
)
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from numpy.typing import NDArray
from rclpy.context import Context
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header

from teamsearch.errors import InputError
from teamsearch.planning.types import PlanningView, RobotPlan, RobotState, TeamPlan
from teamsearch.ros.messages import (
    heartbeat_from_msg,
    occupancy_grid_from_map,
    odometry_msg,
    path_from_msg,
    pose_array_msg,
    pose_from_pose_stamped,
    pose_stamped_msg,
    s_to_stamp,
    stamp_to_s,
)
from teamsearch.ros.params import SIM_NODE, QosParams, RobotParams, RosParams
from teamsearch.ros.params import params_from_scenario as params_from_scenario
from teamsearch.ros.ratelimit import RateLimitedLogger
from teamsearch.ros.runtime import latched_qos, make_node, run_nodes, stream_qos
from teamsearch.sim.simulator import Simulator
from teamsearch.sim.specs import ScenarioSpec


class _RelayPlanner:
    """The simulator's "planner": hands back each robot's current ROS path."""

    name = "ros"

    def __init__(self) -> None:
        self.sim: Simulator | None = None

    def plan(
        self, view: PlanningView, robots: Sequence[RobotState], rng: np.random.Generator
    ) -> TeamPlan:
        del view, rng
        plans = []
        by_name = {} if self.sim is None else {r.name: r for r in self.sim.robots}
        for state in robots:
            robot = by_name.get(state.name)
            rest = np.zeros((0, 2))
            if robot is not None:
                rest = np.asarray(getattr(robot.controller, "remaining_waypoints_xy", rest))
            if len(rest) == 0:
                rest = np.array([[state.x_m, state.y_m]])  # hold here until a plan arrives
            wp = np.vstack([[state.x_m, state.y_m], rest])
            plans.append(RobotPlan(state.name, "ok", "", wp, (float(wp[-1, 0]), float(wp[-1, 1]))))
        return TeamPlan(self.name, tuple(plans))


class SimNode:
    """The simulated world as a ROS node.

    Args:
        spec: the scenario.
        seed: episode seed (same seed = same world, starts and target as in-process).
        params: topic names, frame and QoS (robots must match the scenario's agents).
        time_scale: simulated seconds per wall second.
        max_time_s: end of the episode (default: the scenario's).
        context: the rclpy context.
    """

    def __init__(
        self,
        spec: ScenarioSpec,
        *,
        seed: int = 0,
        params: RosParams | None = None,
        time_scale: float = 1.0,
        max_time_s: float | None = None,
        context: Context | None = None,
        progress_every_s: float | None = None,
        out: TextIO | None = sys.stdout,
        wait_for_plans_s: float = 0.0,
        map_period_s: float = 0.0,
        rate_hz: float | None = None,
        lockstep_s: float | None = None,
        lockstep_grace_wall_s: float = 10.0,
    ) -> None:
        if not (math.isfinite(time_scale) and time_scale > 0):
            raise InputError("--time-scale", f"must be > 0, got {time_scale}")
        self.params = params or params_from_scenario(spec)
        missing = {a.name for a in spec.agents} - set(self.params.robots)
        if missing:
            raise InputError(
                "--params", f"robots {sorted(missing)} of the scenario are not in the parameters"
            )
        if max_time_s is not None:
            spec = spec.with_overrides(max_time_s=float(max_time_s))
        self.spec = spec
        # Replanning is the ROS planner's business: the simulator's own period replans would
        # only re-send each controller its current path (and reset its tracking state).
        world_spec = spec.with_overrides(replan_period_s=math.inf)
        self.time_scale = float(time_scale)
        self.out = out
        self.progress_every_s = progress_every_s
        self._next_progress_s = progress_every_s or math.inf
        self.relay = _RelayPlanner()
        self.sim = Simulator(world_spec, self.relay, seed)
        self.relay.sim = self.sim
        self.node = make_node(SIM_NODE, use_sim_time=False, context=context)
        self.drops = RateLimitedLogger(self.node.get_logger(), period_s=self.params.warn_period_s)
        qos: QosParams = self.params.qos
        self._clock_pub = self.node.create_publisher(Clock, "/clock", stream_qos(10))
        self._map_pub = self.node.create_publisher(
            OccupancyGrid, self.params.map_topic, latched_qos(qos.map_depth)
        )
        self._pose_pubs: dict[str, Any] = {}
        self._det_pubs: dict[str, Any] = {}
        self._robots: dict[str, RobotParams] = {}
        for agent in spec.agents:
            rp = self.params.robots[agent.name]
            self._robots[agent.name] = rp
            msg_type = {
                "Odometry": Odometry,
                "PoseStamped": PoseStamped,
                "PoseWithCovarianceStamped": PoseWithCovarianceStamped,
            }[rp.pose_type]
            self._pose_pubs[agent.name] = self.node.create_publisher(
                msg_type, rp.resolved_pose_topic, stream_qos(qos.pose_depth)
            )
            self._det_pubs[agent.name] = self.node.create_publisher(
                PoseArray,
                rp.looks_topic,
                stream_qos(qos.detection_depth),
            )
            self.node.create_subscription(
                Path,
                rp.resolved_plan_topic,
                self._plan_cb(agent.name, rp.resolved_plan_topic),
                latched_qos(qos.plan_depth),
            )
            self.node.create_subscription(
                PoseStamped,
                rp.goal_topic,
                self._goal_cb(agent.name, rp.goal_topic),
                latched_qos(qos.plan_depth),
            )
        self.paths_received: dict[str, int] = {a.name: 0 for a in spec.agents}
        self._map_version = -1
        self._last_map_pub_s = -math.inf
        self._known_sum: int | None = None
        self._wall0 = time.monotonic()
        self._sim_wall0 = self._wall0
        self.wait_for_plans_s = float(wait_for_plans_s)
        self.map_period_s = float(map_period_s)
        if rate_hz is not None and not (math.isfinite(rate_hz) and rate_hz > 0):
            raise InputError("--rate", f"must be a finite number > 0, got {rate_hz}")
        self.pose_period_s = 0.0 if rate_hz is None else 1.0 / rate_hz
        self._last_pose_pub_s = -math.inf
        self._looks_published_step = -1
        self._started = self.wait_for_plans_s <= 0
        self.finished = False
        self.result_summary: dict[str, Any] | None = None
        self._publish_all()
        if lockstep_s is not None and not (math.isfinite(lockstep_s) and lockstep_s > 0):
            raise InputError("--lockstep", f"must be a finite number > 0, got {lockstep_s}")
        self.lockstep_s = lockstep_s
        self.lockstep_grace_wall_s = float(lockstep_grace_wall_s)
        # robot -> (newest stamp heard, wall time heard); at start each counts as heard at 0
        wall0 = time.monotonic()
        self._heard: dict[str, tuple[float, float]] = (
            {} if lockstep_s is None else {name: (0.0, wall0) for name in self._robots}
        )
        if lockstep_s is not None:
            self.node.create_subscription(
                Header, self.params.heartbeat_topic, self._heartbeat_cb, stream_qos(50)
            )
        self.node.create_timer(0.02, self._tick)

    # ------------------------------------------------------------------ inputs
    def _set_path(
        self, name: str, waypoints_xy: NDArray[np.float64], *, from_path: bool = True
    ) -> None:
        robot = next(r for r in self.sim.robots if r.name == name)
        here = np.array([[robot.state.x_m, robot.state.y_m]])
        wp = waypoints_xy if len(waypoints_xy) else here
        robot.controller.set_path(np.asarray(wp, dtype=np.float64))
        robot.has_plan = True
        self.sim.session.set_path(name, np.asarray(wp, dtype=np.float64))
        if from_path:
            self.paths_received[name] += 1

    def _hear(self, robot: str, stamp_s: float) -> None:
        old = self._heard.get(robot, (-math.inf, 0.0))[0]
        self._heard[robot] = (max(old, stamp_s), time.monotonic())

    def _heartbeat_cb(self, msg: Header) -> None:
        try:
            hb = heartbeat_from_msg(msg, topic=self.params.heartbeat_topic)
        except InputError:
            return  # the agents report malformed heartbeats; the clock just ignores them
        if hb.name in self._robots:
            self._hear(hb.name, hb.stamp_s)

    def lockstep_limit_s(self) -> float | None:
        """The simulated time the clock may reach now (None: no limit)."""
        if self.lockstep_s is None:
            return None
        wall = time.monotonic()
        live = [stamp for stamp, heard_wall in self._heard.values()
                if wall - heard_wall <= self.lockstep_grace_wall_s]
        return min(live) + self.lockstep_s if live else None

    def _plan_cb(self, name: str, topic: str) -> Any:
        def cb(msg: Path) -> None:
            try:
                xy = path_from_msg(msg, topic=topic, global_frame=self.params.global_frame)
            except InputError as err:
                self.drops.drop(topic, err.reason)
                return
            self._hear(name, stamp_to_s(msg.header.stamp))
            self._set_path(name, xy)

        return cb

    def _goal_cb(self, name: str, topic: str) -> Any:
        def cb(msg: PoseStamped) -> None:
            # A goal alone (Nav2-style); ignored when a Path for the robot has been received.
            if self.paths_received[name] > 0:
                return
            try:
                goal = pose_from_pose_stamped(
                    msg, topic=topic, global_frame=self.params.global_frame
                )
            except InputError as err:
                self.drops.drop(topic, err.reason)
                return
            self._set_path(name, np.array([[goal.x_m, goal.y_m]]), from_path=False)

        return cb

    # ------------------------------------------------------------------ outputs
    def _publish_all(self, *, force: bool = False) -> None:
        t = self.sim.time_s
        frame_id = self.params.global_frame
        self._publish_detections(t)
        self._publish_map(t)
        if not force and t - self._last_pose_pub_s < self.pose_period_s - 1e-9:
            return
        self._last_pose_pub_s = t
        self._clock_pub.publish(Clock(clock=s_to_stamp(t)))
        for robot in self.sim.robots:
            rp = self._robots[robot.name]
            s = robot.state
            if rp.pose_type == "Odometry":
                msg: Any = odometry_msg(
                    s.x_m,
                    s.y_m,
                    s.theta_rad,
                    s.v_mps,
                    s.omega_rps,
                    frame_id=frame_id,
                    child_frame_id=rp.resolved_base_frame,
                    t_s=t,
                )
            else:
                msg = pose_stamped_msg(s.x_m, s.y_m, s.theta_rad, frame_id=frame_id, t_s=t)
                if rp.pose_type == "PoseWithCovarianceStamped":
                    msg = PoseWithCovarianceStamped(
                        header=msg.header, pose=PoseWithCovariance(pose=msg.pose)
                    )
            self._pose_pubs[robot.name].publish(msg)

    def _publish_detections(self, t: float) -> None:
        # one message per look: once per simulation step, however often the poses go out
        if self.sim.steps == self._looks_published_step:
            return
        self._looks_published_step = self.sim.steps
        frame_id = self.params.global_frame
        for obs in self.sim.last_observations:
            points = [] if obs.detection_xy is None else [obs.detection_xy]
            self._det_pubs[obs.agent].publish(pose_array_msg(points, frame_id=frame_id, t_s=t))

    def _publish_map(self, t: float) -> None:
        frame_id = self.params.global_frame
        known = self.sim.grid_map.to_occupancy_map()
        known_sum = int(np.count_nonzero(known.occupancy >= 0)) + int(
            np.count_nonzero(known.occupancy == 100)
        )
        if known_sum != self._known_sum and t - self._last_map_pub_s >= self.map_period_s - 1e-9:
            self._map_pub.publish(occupancy_grid_from_map(known, frame_id=frame_id, t_s=t))
            self._known_sum = known_sum
            self._last_map_pub_s = t

    def _tick(self) -> None:
        if self.finished:
            return
        if not self._started:
            waited = time.monotonic() - self._wall0
            if all(n > 0 for n in self.paths_received.values()) or (
                waited >= self.wait_for_plans_s
            ):
                self._started = True
                self._sim_wall0 = time.monotonic()
                self._print(
                    {
                        "event": "start",
                        "waited_wall_s": round(waited, 3),
                        "paths_received": dict(self.paths_received),
                    }
                )
            else:
                self._publish_all(force=True)  # keep poses and /clock flowing while waiting
                return
        wall = time.monotonic() - self._sim_wall0
        target_t = wall * self.time_scale
        steps = 0
        limit = self.lockstep_limit_s()
        # Catch up with the scaled wall clock, at most 50 steps per tick.
        while self.sim.time_s + 1e-9 < target_t and not self.sim.done and steps < 50:
            if self.sim.time_s >= self.spec.max_time_s - 1e-9:
                break
            if limit is not None and self.sim.time_s + self.spec.dt_s > limit + 1e-9:
                break  # a planner lags: hold the clock for it
            self.sim.step()
            steps += 1
            self._publish_all()
            if self.sim.time_s >= self._next_progress_s - 1e-9:
                # at the step that reaches each multiple of progress_every_s
                self._next_progress_s += self.progress_every_s or math.inf
                self._print(
                    {
                        "event": "progress",
                        "t_s": round(self.sim.time_s, 3),
                        "coverage": round(self.sim.coverage, 4),
                        "paths_received": dict(self.paths_received),
                    }
                )
        if steps == 0:
            self._clock_pub.publish(Clock(clock=s_to_stamp(self.sim.time_s)))
        if self.sim.done or self.sim.time_s >= self.spec.max_time_s - 1e-9:
            self.finish()

    def _print(self, doc: dict[str, Any]) -> None:
        if self.out is not None:
            print(json.dumps(doc), file=self.out, flush=True)

    def finish(self) -> dict[str, Any]:
        """End the episode and print the summary line (once)."""
        if self.result_summary is None:
            result = self.sim.result()
            summary = result.to_summary(max_curve_points=50)
            summary.update(
                ros=True,
                time_scale=self.time_scale,
                paths_received=dict(self.paths_received),
                wall_s=round(time.monotonic() - self._wall0, 3),
            )
            self.result_summary = summary
            self._print({"event": "summary", **summary})
        self.finished = True
        return self.result_summary


def run_sim(
    spec: ScenarioSpec,
    *,
    seed: int,
    params: RosParams | None,
    time_scale: float,
    max_time_s: float | None,
    progress_every_s: float | None = None,
    out: TextIO | None = sys.stdout,
    wait_for_plans_s: float = 0.0,
    rate_hz: float | None = None,
    lockstep_s: float | None = None,
) -> int:
    """Run the simulated world until the episode ends; 0 if the target was found, else 1."""
    nodes: list[SimNode] = []

    def build(context: Context) -> list[Node]:
        sim = SimNode(
            spec,
            seed=seed,
            params=params,
            time_scale=time_scale,
            max_time_s=max_time_s,
            context=context,
            progress_every_s=progress_every_s,
            out=out,
            wait_for_plans_s=wait_for_plans_s,
            rate_hz=rate_hz,
            lockstep_s=lockstep_s,
        )
        nodes.append(sim)
        return [sim.node]

    run_nodes(build, should_stop=lambda: bool(nodes) and nodes[0].finished)
    if not nodes:
        return 1
    summary = nodes[0].finish()
    return 0 if summary.get("found") else 1
