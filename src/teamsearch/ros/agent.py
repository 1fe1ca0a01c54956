"""A decentralised search agent (``teamsearch ros agent --name NAME --rank K``).

Each robot runs one agent on board. Like the server it keeps the entropy map and target belief
from the shared ``map``, every robot's pose and the detections; unlike the server it plans only
its own robot, and it sends only these:

* ``/<name>/plan`` (nav_msgs/Path, latched): its chosen path. ``header.stamp`` is the CYCLE
  stamp: the time the acting leader started the replanning cycle this plan belongs to.
* with ``agent_goal_pose``, ``/<name>/goal_pose`` (the path's end, for an on-board Nav2);
* with ``agent_estimate``, ``/<name>/target_estimate`` (geometry_msgs/PoseWithCovarianceStamped,
  latched): its own belief's mean and covariance, every sensing cycle; with ``identity``, as
  the server's, the track confirmed as the person sought (nothing before) — the ``found``
  event names it (``track``);
* ``/teamsearch/heartbeat`` (std_msgs/Header): ``frame_id = "<name> <rank> <position>"``,
  ``stamp`` = its clock, every ``heartbeat_period_s``.

The hierarchy (paper, "Hierarchical Bayesian Model"): the live agents (heartbeat younger than
``heartbeat_timeout_s``) sorted by rank; an agent's *position* is 1 + the number of live agents
above it, so when the leader goes silent the sub-leader becomes position 1 (acting leader) and
when it comes back everyone moves down again. The acting leader replans on the simulator's
events and every ``replan_period_s``, starting a new cycle. An agent at position p > 1 replans
when a higher agent publishes a new plan (or on its own goal-reached / path-blocked events),
once it holds, from every live higher agent, a plan of the newest cycle (or
``plan_wait_timeout_s`` has passed); it then claims their paths exactly as the in-process
hierarchy does (:func:`teamsearch.ros.core.plan_with_claims`) and plans itself.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from typing import Any, TextIO

import numpy as np
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import Path
from rclpy.context import Context
from rclpy.node import Node
from rclpy.serialization import serialize_message
from std_msgs.msg import Header

from teamsearch.errors import InputError, TeamsearchError
from teamsearch.planning.registry import make_planner
from teamsearch.ros.core import (
    AGENT_REPLAN_AT_ONCE,
    ClaimedPath,
    SearchCore,
    own_reasons,
    plan_with_claims,
    planner_config,
    warm_up,
)
from teamsearch.ros.messages import (
    Heartbeat,
    heartbeat_from_msg,
    heartbeat_msg,
    path_from_msg,
    path_msg,
    pose_stamped_msg,
    pose_with_covariance_msg,
    stamp_to_s,
)
from teamsearch.ros.params import AGENT_NODE, RosParams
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
from teamsearch.ros.server import TICK_WALL_S, MessageIntake


@dataclass
class _Peer:
    name: str
    rank: int
    last_heartbeat_s: float | None = None
    plan_xy: np.ndarray | None = None
    plan_cycle_s: float = -1.0
    plan_received_s: float | None = None
    plan_seq: int = 0


class SearchAgent:
    """One robot's on-board planner in the decentralised mode.

    Args:
        params: validated parameters (the robot must be in ``params.robots``).
        name: this robot's name.
        rank: its rank (overrides the file's, so a spare robot can be promoted at launch).
        context: the rclpy context.
        events: where JSON event lines go.
    """

    def __init__(
        self,
        params: RosParams,
        *,
        name: str,
        rank: int | None = None,
        context: Context | None = None,
        events: TextIO | None = None,
    ) -> None:
        if name not in params.robots:
            raise InputError(
                "--name", f"robot {name!r} is not in the parameters' robots {sorted(params.robots)}"
            )
        if rank is not None and rank != params.robots[name].rank:
            robots = dict(params.robots)
            robots[name] = robots[name].model_copy(update={"rank": rank})
            others = [r.rank for n, r in robots.items() if n != name]
            if rank in others:
                raise InputError("--rank", f"rank {rank} is already taken by another robot")
            params = params.model_copy(update={"robots": robots})
        self.params = params
        self.name = name
        self.rank = params.robots[name].rank
        self.events = events
        self.node = make_node(
            f"{AGENT_NODE}_{name}", use_sim_time=params.use_sim_time, context=context
        )
        planner = make_planner(params.planner.name, planner_config(params))
        warm_up(planner, params.ranked())
        seed_seq = np.random.SeedSequence([params.seed, self.rank])
        self.core = SearchCore(
            params, planner, np.random.default_rng(seed_seq), replan_at_once=AGENT_REPLAN_AT_ONCE
        )
        self.intake = MessageIntake(self.node, params, self.core)
        self.peers = {r.name: _Peer(r.name, r.rank) for r in params.ranked() if r.name != name}
        self.position = 1
        self.cycle_s = -1.0
        self._higher_seen: dict[str, int] = {}
        self._wait_started_s: float | None = None
        self.plan_count = 0
        self.bytes_sent = 0
        self.bytes_plans = 0
        self.bytes_heartbeats = 0
        self._plan_pub = self.node.create_publisher(
            Path, params.robots[name].resolved_plan_topic, latched_qos(params.qos.plan_depth)
        )
        self._goal_pub = (
            self.node.create_publisher(
                PoseStamped, params.robots[name].goal_topic, latched_qos(params.qos.plan_depth)
            )
            if params.agent_goal_pose
            else None
        )
        self._last_goal: tuple[float, float] | None = None
        self._estimate_pub = (
            self.node.create_publisher(
                PoseWithCovarianceStamped, f"/{name}/{params.estimate_topic.lstrip('/')}",
                latched_qos(1))
            if params.agent_estimate
            else None
        )
        self.found_emitted = False
        self._hb_pub = self.node.create_publisher(Header, params.heartbeat_topic, stream_qos(10))
        self.node.create_subscription(
            Header, params.heartbeat_topic, self._on_heartbeat, stream_qos(50)
        )
        for peer in self.peers.values():
            topic = params.robots[peer.name].resolved_plan_topic
            self.node.create_subscription(
                Path, topic, self._plan_cb(peer.name, topic), latched_qos(params.qos.plan_depth)
            )
        self._last_tick_s: float | None = None
        self._last_hb_s: float | None = None
        self._last_hb_wall = -1e9
        self._wait_started_wall: float | None = None
        self._up_wall = time.monotonic()
        self.clock = ClockWatch(self.node, use_sim_time=params.use_sim_time)
        wall_timer(self.node, TICK_WALL_S, self._tick)

    # ------------------------------------------------------------------ messages
    def _emit(self, **event: Any) -> None:
        if self.events is not None:
            print(json.dumps({"agent": self.name, **event}), file=self.events, flush=True)

    def _on_heartbeat(self, msg: Header) -> None:
        topic = self.params.heartbeat_topic
        try:
            hb = heartbeat_from_msg(msg, topic=topic)
        except InputError as err:
            self.intake.drops.drop(topic, err.reason)
            return
        if hb.name == self.name:
            return
        peer = self.peers.get(hb.name)
        if peer is None:
            self.intake.drops.drop(topic, f"heartbeat from unknown robot {hb.name!r}")
            return
        peer.rank = hb.rank
        peer.last_heartbeat_s = now_s(self.node)

    def _plan_cb(self, peer_name: str, topic: str) -> Any:
        def cb(msg: Path) -> None:
            try:
                xy = path_from_msg(msg, topic=topic, global_frame=self.params.global_frame)
            except InputError as err:
                self.intake.drops.drop(topic, f"{err.key}: {err.reason}" if err.key else err.reason)
                return
            peer = self.peers[peer_name]
            peer.plan_xy = xy
            peer.plan_cycle_s = stamp_to_s(msg.header.stamp)
            peer.plan_received_s = now_s(self.node)
            peer.plan_seq += 1

        return cb

    def _heartbeat(self, t: float) -> None:
        """Send a heartbeat every ``heartbeat_period_s`` of ROS time (or of wall time while
        the simulated clock is held)."""
        wall = time.monotonic()
        period = self.params.heartbeat_period_s
        due_ros = self._last_hb_s is None or t - self._last_hb_s >= period
        if not due_ros and wall - self._last_hb_wall < period:
            return
        self._last_hb_s = t
        self._last_hb_wall = wall
        msg = heartbeat_msg(Heartbeat(self.name, self.rank, self.position, t))
        self._hb_pub.publish(msg)
        n = len(serialize_message(msg))
        self.bytes_sent += n
        self.bytes_heartbeats += n

    # ------------------------------------------------------------------ hierarchy
    def live_higher(self, t_s: float) -> list[_Peer]:
        """Live agents ranked above this one, by rank (equal ranks: by name)."""
        me = (self.rank, self.name)
        out = [
            p
            for p in self.peers.values()
            if (p.rank, p.name) < me
            and p.last_heartbeat_s is not None
            and t_s - p.last_heartbeat_s <= self.params.heartbeat_timeout_s
        ]
        return sorted(out, key=lambda p: (p.rank, p.name))

    def _fresh(self, peer: _Peer, t_s: float) -> bool:
        return (
            peer.plan_xy is not None
            and peer.plan_received_s is not None
            and t_s - peer.plan_received_s <= self.params.plan_stale_s
        )

    # ------------------------------------------------------------------ the loop
    def _tick(self) -> None:
        if not self.clock.ready:
            return
        t = now_s(self.node)
        self._heartbeat(t)
        if time.monotonic() - self._up_wall < self.params.heartbeat_timeout_s:
            return  # discovery: hear the live peers before taking a place in the hierarchy
        if self._last_tick_s is None or t - self._last_tick_s >= self.params.sense_period_s:
            self._last_tick_s = t
            self.core.update_liveness(t)
            if self.core.sense(t) == 0:
                # nothing seen yet (no pose): sense again next tick, not a sensing period
                # later, which never comes while `ros sim` holds the clock for the first plans
                self._last_tick_s = None
            self._estimate(t)
        higher = self.live_higher(t)
        position = 1 + len(higher)
        if position != self.position:
            self._emit(
                event="position",
                t_s=t,
                position=position,
                previous=self.position,
                higher=[p.name for p in higher],
                last_heard_s={n: p.last_heartbeat_s for n, p in self.peers.items()},
            )
            self.node.get_logger().info(
                f"{self.name}: hierarchy position {self.position} -> {position}"
                + (" (acting leader)" if position == 1 else "")
            )
            self.position = position
            self.core.request_replan("position-changed")
        if self.core.status(self.name).pose is None or not self.core.has_map:
            return
        reasons = own_reasons(self.core.replan_reasons(t), self.name)
        if self.position > 1:
            # Followers follow the leaders' cycles; the period is only a fallback.
            reasons = [r for r in reasons if r != "period"]
            last = self.core.last_plan_s
            if last is not None and (
                t - last >= self.params.replan_period_s + self.params.plan_wait_timeout_s
            ):
                reasons.append("period-fallback")
            for p in higher:
                if p.plan_seq > self._higher_seen.get(p.name, 0):
                    reasons.append(f"higher-plan:{p.name}")
        if not self.core.admits(t, reasons):
            # at most one plan per min_replan_interval_s, whatever the events (the session's
            # limiter, shared with the server); a new place in the hierarchy (a peer declared
            # dead after heartbeat_timeout_s, or back) is served at once: AGENT_REPLAN_AT_ONCE
            return
        if self.position > 1:
            newest = max((p.plan_cycle_s for p in higher), default=-1.0)
            waiting = [p.name for p in higher if not self._fresh(p, t) or p.plan_cycle_s < newest]
            if waiting:
                if self._wait_started_s is None or self._wait_started_wall is None:
                    self._wait_started_s = t
                    self._wait_started_wall = time.monotonic()
                limit = self.params.plan_wait_timeout_s
                if (
                    t - self._wait_started_s < limit
                    and time.monotonic() - self._wait_started_wall < limit
                ):
                    return  # hold off until the higher ranks of this cycle have planned
            cycle = max(newest, self.cycle_s)
        else:
            cycle = t
        self._wait_started_s = None
        self._wait_started_wall = None
        self.replan(t, cycle, higher, reasons)

    def _estimate(self, t_s: float) -> None:
        """The ``found`` event once; with ``agent_estimate``, this agent's target estimate (as
        the server's: with ``identity``, the confirmed track, nothing before)."""
        rep = self.core.reported()
        if rep is None:
            return
        if rep.found and not self.found_emitted:
            self.found_emitted = True
            self._emit(**found_event(rep, t_s))
        if self._estimate_pub is not None:
            msg = pose_with_covariance_msg(*rep.xy, rep.covariance,
                                           frame_id=self.params.global_frame, t_s=t_s)
            self._estimate_pub.publish(msg)
            self.bytes_sent += len(serialize_message(msg))

    def replan(self, t_s: float, cycle_s: float, higher: list[_Peer], reasons: list[str]) -> None:
        """Plan this robot given the fresh paths of the live higher agents, publish it."""
        claimed = [
            # the rank the peer announces (its --rank) orders the claims
            ClaimedPath(self.params.robots[p.name].model_copy(update={"rank": p.rank}), p.plan_xy)
            for p in higher
            if self._fresh(p, t_s) and p.plan_xy is not None
        ]
        for p in higher:
            self._higher_seen[p.name] = p.plan_seq
        wall0 = time.perf_counter()
        view = self.core.planning_view()
        try:
            plan = plan_with_claims(
                self.core.planner, view, self.core.robot_state(self.name), claimed, self.core.rng
            )
        except TeamsearchError as err:  # e.g. its pose inside a known obstacle: retry later
            self.core.mark_planned(t_s)
            self.intake.drops.drop("planner", f"no plan this cycle: {err}")
            self._emit(event="plan-failed", t_s=t_s, reasons=reasons, error=str(err))
            return
        plan = self.core.check_plan(plan, view)
        plan_ms = 1e3 * (time.perf_counter() - wall0)
        self.core.set_goal(self.name, plan.waypoints_xy)
        self.core.mark_planned(t_s)
        self.cycle_s = cycle_s
        msg = path_msg(plan.waypoints_xy, frame_id=self.params.global_frame, t_s=max(0.0, cycle_s))
        self._plan_pub.publish(msg)
        n = len(serialize_message(msg))
        if (
            self._goal_pub is not None
            and plan.goal_xy is not None
            and plan.goal_xy != (self._last_goal)
        ):
            goal = pose_stamped_msg(
                *plan.goal_xy, 0.0, frame_id=self.params.global_frame, t_s=max(0.0, t_s)
            )
            self._goal_pub.publish(goal)
            self._last_goal = plan.goal_xy
            n += len(serialize_message(goal))
        self.bytes_sent += n
        self.bytes_plans += n
        self.plan_count += 1
        self._emit(
            event="plan",
            t_s=t_s,
            cycle_s=cycle_s,
            position=self.position,
            reasons=reasons,
            claimed=[c.robot.name for c in claimed],
            status=plan.status,
            goal_xy=None if plan.goal_xy is None else [round(v, 3) for v in plan.goal_xy],
            plan_bytes=n,
            plan_ms=round(plan_ms, 2),
        )

    def summary(self) -> dict[str, Any]:
        """What this agent sent, for the benchmark and the logs."""
        return {
            "agent": self.name,
            "event": "summary",
            "plans": self.plan_count,
            "bytes_sent": self.bytes_sent,
            "bytes_plans": self.bytes_plans,
            "bytes_heartbeats": self.bytes_heartbeats,
        }


def run_agent(
    params: RosParams, *, name: str, rank: int | None, events: TextIO | None = sys.stdout
) -> int:
    """Run one agent until SIGINT/SIGTERM; returns 0."""
    agents: list[SearchAgent] = []

    def build(context: Context) -> list[Node]:
        agent = SearchAgent(params, name=name, rank=rank, context=context, events=events)
        agents.append(agent)
        return [agent.node]

    try:
        run_nodes(build)
    finally:
        if agents and events is not None:
            print(json.dumps(agents[0].summary()), file=events, flush=True)
    return 0
