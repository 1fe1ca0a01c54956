"""The search state a ROS node keeps, without ROS: a :class:`SearchSession` fed by messages.

:class:`SearchCore` is what the search server and each decentralised agent hold. The node
feeds it validated messages (``on_map``, ``on_pose``, ``on_detection``) and, on its timer,
calls :meth:`SearchCore.sense` (fold every live robot's field of view into the session) and
:meth:`SearchCore.replan_reasons`. The search itself — map and searched layers, target belief,
replanning events and their rate limit, plan checking and goal commitment — is the
:class:`~teamsearch.session.SearchSession` the simulator runs too; this module only turns
messages into its inputs.

**Two layers.** The received map (map_server, slam_toolbox, or ``teamsearch ros sim``) is the
session's map layer: the planner plans on its walls. What the team has *searched* is kept
apart: a robot at ``(x, y)`` looks at the cells :func:`~teamsearch.sensing.visible_cells`
returns on the map's occupied cells (rays stop at walls); every cell it looks at counts as
searched (with its Pd) and enters the target belief, whether the map knows it or not. With
``unknown_is_seen = false`` a look does not turn a cell the map does not know into mapped free
space in the sensed (``entropy_map``) layer. On a fully known map the team thus sweeps the free
space it has not looked at; on a map that only holds what the robots have seen, map and
searched layers coincide.

**Detections.** A ``PointStamped`` detection is a measurement at its reported point: the
belief is weighed with ``Pd · φ_σ(z − x)`` in the robot's view (σ = the robot's
``detection_sigma_m``) plus the false-alarm term (:meth:`~teamsearch.belief.TargetBelief.update`),
so it peaks where the target was seen; a report far outside the robot's view is weighed as a
false alarm.

**Negative information only from looks the detector made.** A robot's view enters the map and
the searched layer at every sensing step, but the belief only through its detector's looks
(:class:`~teamsearch.session.looks.DetectorLooks`): each ``PoseArray`` on ``/<r>/detections``
is one look at the frame's stamp (empty = looked, saw nothing), each ``PointStamped`` on
``/<r>/detection`` a look that saw the target, and, for a positives-only detector with
``detector_rate_hz``, a look silent for two periods counts as a look that saw nothing. A look
is placed at the robot's pose nearest its stamp (within 1 s; else the latest pose). Without a
rate, a positives-only detector's silence is no evidence.

This module imports no rclpy, so it is tested directly.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from teamsearch.belief import ConstantVelocityMotion, RandomWalkMotion, StaticMotion, TargetBelief
from teamsearch.belief.motion import MotionModel
from teamsearch.belief.tracks import ScoreModel, Track
from teamsearch.errors import InputError, OutOfBoundsError, PlanningError
from teamsearch.geometry.frame import Frame
from teamsearch.maps.grid import OccupancyMap
from teamsearch.maps.logodds import OccupancyGridMap
from teamsearch.planning.reparam import path_length_m
from teamsearch.planning.types import (
    Planner,
    PlannerConfig,
    PlanningView,
    RobotPlan,
    RobotSpec,
    RobotState,
    TeamPlan,
)
from teamsearch.ros.messages import Detection, DetectorLook, Pose2D
from teamsearch.ros.params import BeliefParams, RobotParams, RosParams
from teamsearch.ros.report import Reported
from teamsearch.ros.scored import ScoredLook
from teamsearch.sensing import Observation, SensorSpec, visible_cells
from teamsearch.session import (
    DetectorLooks,
    Look,
    SearchSession,
    SessionConfig,
    TargetEstimate,
    split_reason,
)
from teamsearch.session.tracking import IdentityTracker

POSE_HISTORY_S = 3.0
"""How far back a robot's poses are kept to place a detector's look at its frame's stamp."""
LOOK_POSE_TOLERANCE_S = 1.0
"""A look whose stamp is farther than this from every kept pose is placed at the latest one
(a detector on another clock, or an unset stamp)."""


AGENT_REPLAN_AT_ONCE = frozenset({"joined", "position-changed"})
"""The replanning reasons an agent serves within ``min_replan_interval_s``: a new place in the
hierarchy (rare, and a new leader must not wait) besides the session's ``joined``."""


def robot_spec(robot: RobotParams) -> RobotSpec:
    """The planner's :class:`RobotSpec` of a configured robot."""
    return RobotSpec(
        name=robot.name,
        max_speed_mps=robot.max_speed_mps,
        fov_half_width_m=robot.fov_half_width_m,
        range_m=robot.effective_range_m,
        radius_m=robot.radius_m,
        rank=robot.rank,
        detection_probability=robot.detection_probability,
    )


def sensor_spec(robot: RobotParams) -> SensorSpec:
    """The :class:`SensorSpec` of a configured robot."""
    return SensorSpec(
        robot.fov_half_width_m,
        robot.effective_range_m,
        detection_probability=robot.detection_probability,
        false_alarm_probability=robot.false_alarm_probability,
        detection_sigma_m=robot.detection_sigma_m,
    )


def session_config(
    params: RosParams, replan_at_once: frozenset[str] = SessionConfig.replan_at_once
) -> SessionConfig:
    """The :class:`SessionConfig` of the node parameters (``replan_at_once``: the kinds of
    reason its rate limiter serves at once)."""
    return SessionConfig(
        replan_period_s=params.replan_period_s,
        min_replan_interval_s=params.min_replan_interval_s,
        replan_at_once=replan_at_once,
        decay_half_life_s=params.belief.decay_half_life_s,
        found_radius_m=params.found_radius_m,
        found_probability=params.found_probability,
    )


def identity_tracker(params: RosParams) -> IdentityTracker | None:
    """The session's tracks of scored people (``params.identity``; None: not configured)."""
    ident = params.identity
    if ident is None:
        return None
    return IdentityTracker(ScoreModel(ident.target.mean, ident.target.sigma),
                           ScoreModel(ident.look_alike.mean, ident.look_alike.sigma),
                           people=ident.people, confirm_probability=ident.confirm_probability,
                           speed_sigma_mps=max(params.belief.speed_sigma_mps, 0.05))


def motion_model(belief: BeliefParams) -> MotionModel:
    """The belief's assumed target motion model."""
    if belief.motion == "constant-velocity":
        return ConstantVelocityMotion(belief.vx_mps, belief.vy_mps, belief.sigma_m)
    if belief.motion == "random-walk":
        return RandomWalkMotion(belief.speed_sigma_mps)
    return StaticMotion(belief.sigma_m)


def planner_config(params: RosParams, source: str = "<params>") -> PlannerConfig:
    """``PlannerConfig(**params.planner.config)``; a bad field raises :class:`InputError`."""
    try:
        return PlannerConfig(**params.planner.config)
    except (TypeError, ValueError) as err:
        raise InputError(source, str(err), key="planner.config") from None


def _remaining_m(xy: tuple[float, float], waypoints_xy: NDArray[np.float64]) -> float:
    """Length of a path still to drive from ``xy``: to the nearest waypoint, then along the
    rest (infinite for no path)."""
    if len(waypoints_xy) == 0:
        return math.inf
    d = np.hypot(waypoints_xy[:, 0] - xy[0], waypoints_xy[:, 1] - xy[1])
    k = int(np.argmin(d))
    return float(d[k]) + path_length_m(waypoints_xy[k:])


@dataclass(frozen=True)
class RobotStatus:
    """What the core knows about one robot at one instant.

    Attributes:
        name: robot name.
        live: it sent a pose within ``pose_timeout_s``.
        pose: latest pose, or None before the first.
        last_pose_s: node time the latest pose arrived, seconds, or None.
        goal_xy: its current goal, or None.
    """

    name: str
    live: bool
    pose: Pose2D | None
    last_pose_s: float | None
    goal_xy: tuple[float, float] | None


class _Track:
    """Mutable per-robot message state inside the core."""

    def __init__(self, params: RobotParams) -> None:
        self.params = params
        self.pose: Pose2D | None = None
        self.last_pose_s: float | None = None
        self.live = False
        self.progress_anchor: tuple[float, float, float] | None = None  # (t, x, y)
        self.arrived_goal: tuple[float, float] | None = None
        self.approached_goal: tuple[float, float] | None = None
        self.history: deque[Pose2D] = deque()

    def pose_at(self, stamp_s: float) -> Pose2D | None:
        """The kept pose nearest ``stamp_s`` (within ``LOOK_POSE_TOLERANCE_S``), else the
        latest pose."""
        if self.history:
            best = min(self.history, key=lambda p: abs(p.stamp_s - stamp_s))
            if abs(best.stamp_s - stamp_s) <= LOOK_POSE_TOLERANCE_S:
                return best
        return self.pose


class SearchCore:
    """Messages in, a :class:`SearchSession` inside: one search node's state.

    Args:
        params: the validated node parameters.
        planner: the team planner (``make_planner(params.planner.name, config)``).
        rng: the planner's random generator.
    """

    def __init__(
        self,
        params: RosParams,
        planner: Planner,
        rng: np.random.Generator,
        *,
        replan_at_once: frozenset[str] = SessionConfig.replan_at_once,
    ) -> None:
        self.params = params
        self.planner = planner
        self.rng = rng
        self._replan_at_once = replan_at_once
        self._requested: list[str] = []  # events reported before the first map
        self._motion = motion_model(params.belief)
        self._tracks = {r.name: _Track(r) for r in params.ranked()}
        self._map: OccupancyMap | None = None
        self._session: SearchSession | None = None
        self._last_sense_s: float | None = None
        self._team_changed = False
        self.looks = DetectorLooks({r.name: r.detector_rate_hz for r in params.ranked()})

    # ------------------------------------------------------------------ inputs
    @property
    def has_map(self) -> bool:
        """A map has been received."""
        return self._map is not None

    @property
    def frame(self) -> Frame | None:
        """The frame of the received map (and of every layer of the session)."""
        return None if self._map is None else self._map.frame

    @property
    def received_map(self) -> OccupancyMap | None:
        """The latest map received."""
        return self._map

    @property
    def session(self) -> SearchSession | None:
        """The search session (created with the first map)."""
        return self._session

    @property
    def grid_map(self) -> OccupancyGridMap | None:
        """The log-odds map of what the robots' fields of view have covered."""
        return None if self._session is None else self._session.grid_map

    @property
    def belief(self) -> TargetBelief | None:
        """The target belief."""
        return None if self._session is None else self._session.belief

    def searched(self) -> NDArray[np.float64] | None:
        """The searched layer ``s(x)`` (probability a target there would have been seen)."""
        return None if self._session is None else self._session.searched.probability

    def estimate(self) -> TargetEstimate | None:
        """Mean, covariance and concentration of the belief."""
        return None if self._session is None else self._session.estimate()

    def on_map(self, occupancy_map: OccupancyMap) -> bool:
        """Take a new received map; returns True when its frame differs from the previous one
        (a SLAM map that grew: every layer is carried over to the new frame)."""
        old = self._map
        self._map = occupancy_map
        if self._session is None:
            self._session = SearchSession(
                occupancy_map.frame, [robot_spec(r) for r in self.params.ranked()],
                self.planner, self.rng, motion=self._motion,
                config=session_config(self.params, self._replan_at_once),
                known_map=occupancy_map)
            self._session.identity = identity_tracker(self.params)
            for reason in self._requested:
                self._session.request_replan(reason)
            self._requested.clear()
            return True
        reframed = self._session.set_map(occupancy_map)
        return reframed and old is not None

    def on_pose(self, robot: str, pose: Pose2D, now_s: float) -> bool:
        """Record a robot's pose (received at node time ``now_s``); True if it (re)joined."""
        track = self._tracks[robot]
        track.pose = pose
        track.last_pose_s = now_s
        track.history.append(pose)
        while track.history and track.history[0].stamp_s < pose.stamp_s - POSE_HISTORY_S:
            track.history.popleft()
        anchor = track.progress_anchor
        if anchor is None or math.hypot(pose.x_m - anchor[1], pose.y_m - anchor[2]) >= (
            self.params.stuck_distance_m
        ):
            track.progress_anchor = (now_s, pose.x_m, pose.y_m)
        if not track.live:
            track.live = True
            self._team_changed = True
            self.looks.start(robot, now_s)
            return True
        return False

    def on_detection(self, detection: Detection, now_s: float) -> None:
        """Record a positives-only detection (received at node time ``now_s``): a look that
        saw the target; it enters the belief at the next :meth:`sense`."""
        self.looks.positive(detection.robot, detection.stamp_s, (detection.x_m, detection.y_m),
                            received_s=now_s)

    def on_look(self, look: DetectorLook, now_s: float) -> None:
        """Record an explicit look of a robot's detector (received at node time ``now_s``;
        no points: it saw nothing); it enters the belief at the next :meth:`sense`."""
        self.looks.explicit(look.robot, look.stamp_s, look.points_xy, received_s=now_s)

    def on_scored_look(self, look: ScoredLook, now_s: float) -> None:
        """Record a look of a robot's person detector (``identity`` set): the people reported
        go to the tracks at once; a look that saw nobody is negative information for the
        target belief (at the next :meth:`sense`), like an empty ``/<r>/detections``."""
        if not look.reports:
            self.looks.explicit(look.robot, look.stamp_s, (), received_s=now_s)
        elif self._session is not None and self._session.identity is not None:
            sigma = self.params.robots[look.robot].detection_sigma_m
            self._session.identity.observe(look.stamp_s, list(look.reports), sigma_m=sigma)

    def confirmed(self) -> Track | None:
        """With ``identity``: the track confirmed as the person sought (None: not yet)."""
        identity = None if self._session is None else self._session.identity
        return None if identity is None else identity.confirmed

    def reported(self) -> Reported | None:
        """What ``target_estimate`` and ``found`` say, the same in the server and the agents:
        with ``identity``, the confirmed track (None before it is confirmed); otherwise the
        belief's estimate (None before the first map)."""
        if self.params.identity is not None:
            t = self.confirmed()
            return None if t is None else Reported(
                (t.x_m, t.y_m), np.diag([t.variance_m2, t.variance_m2]), t.posterior, True,
                t.track_id)
        est = self.estimate()
        return None if est is None else Reported(
            est.mean_xy, est.covariance, est.probability_within_radius, est.found, None)

    def set_goal(self, robot: str, waypoints_xy: NDArray[np.float64]) -> None:
        """Record the path a robot now follows (for goal-reached / path-blocked events)."""
        if self._session is not None:
            self._session.set_path(robot, waypoints_xy)

    # ------------------------------------------------------------------ liveness
    def update_liveness(self, now_s: float) -> tuple[list[str], list[str]]:
        """Mark robots silent for ``pose_timeout_s`` lost; returns ``(joined, lost)`` names.

        ``joined`` is always empty here (robots join in :meth:`on_pose`); it is returned so a
        caller can log both in one place.
        """
        lost: list[str] = []
        for track in self._tracks.values():
            silent = track.last_pose_s is not None and (
                now_s - track.last_pose_s > self.params.pose_timeout_s
            )
            if track.live and silent:
                track.live = False
                lost.append(track.params.name)
                self.looks.stop(track.params.name)
        if lost:
            self._team_changed = True
        return [], lost

    def live_robots(self) -> tuple[RobotParams, ...]:
        """The live robots by rank."""
        return tuple(t.params for t in self._tracks.values() if t.live and t.pose is not None)

    def status(self, robot: str) -> RobotStatus:
        """A snapshot of one robot's track."""
        t = self._tracks[robot]
        goal = None if self._session is None else self._session.goal_of(robot)
        return RobotStatus(robot, t.live, t.pose, t.last_pose_s, goal)

    def robot_state(self, robot: str) -> RobotState:
        """The planner's :class:`RobotState` of a robot with a pose (with its current goal)."""
        t = self._tracks[robot]
        if t.pose is None:
            raise KeyError(f"no pose of {robot!r} yet")
        goal = None if self._session is None else self._session.goal_of(robot)
        return RobotState(robot_spec(t.params), t.pose.x_m, t.pose.y_m, t.pose.theta_rad, goal)

    def _poses(self) -> dict[str, tuple[float, float, float]]:
        return {r.name: (p.x_m, p.y_m, p.theta_rad) for r in self.live_robots()
                if (p := self._tracks[r.name].pose) is not None}

    # ------------------------------------------------------------------ sensing
    def sense(self, now_s: float) -> int:
        """Fold each live robot's view into the session; returns the number of views.

        Robots outside the map are skipped (their view is empty). The map and the searched
        layer take every view; the belief is predicted over the time since the last call,
        then corrected with the detectors' looks due now (eq. 2; see the module docstring).
        """
        if self._map is None or self._session is None:
            return 0
        unknown = self._map.unknown_mask
        observations: list[Observation] = []
        mapped: list[Observation] = []
        looks: list[Observation] = []
        for track in self._tracks.values():
            if not track.live or track.pose is None:
                continue
            obs = self._view(track, track.pose)
            if obs is None:
                continue
            observations.append(obs)
            if not self.params.unknown_is_seen and len(obs.cells):
                keep = ~unknown[obs.cells[:, 0], obs.cells[:, 1]]
                obs = Observation(obs.agent, obs.x_m, obs.y_m, obs.spec, obs.cells[keep],
                                  obs.occupied[keep], detected=False)
            mapped.append(obs)
            looks.extend(self._look_observations(track, self.looks.take(track.params.name,
                                                                        now_s)))
        dt = 0.0 if self._last_sense_s is None else max(0.0, now_s - self._last_sense_s)
        self._last_sense_s = now_s
        if observations or dt > 0:
            fused = self._session.integrate(observations, dt, mapped=mapped, looks=looks)
            if fused.found_now:
                self._session.mark_found(now_s)
        return len(observations)

    def _view(self, track: _Track, pose: Pose2D) -> Observation | None:
        """The robot's field of view at ``pose`` on the session's obstacles (None off the map),
        as an observation that saw nothing."""
        assert self._session is not None
        try:
            cells, occ = visible_cells(
                self._session.obstacles, self._session.frame, pose.x_m, pose.y_m,
                track.params.fov_half_width_m, track.params.effective_range_m,
            )
        except OutOfBoundsError:
            return None
        return Observation(agent=track.params.name, x_m=pose.x_m, y_m=pose.y_m,
                           spec=sensor_spec(track.params), cells=cells, occupied=occ,
                           detected=False)

    def _look_observations(self, track: _Track, looks: Sequence[Look]) -> list[Observation]:
        """One observation per look, at the robot's pose at the look's stamp (an inferred look:
        at its latest pose). A look with several detections counts the one nearest the
        belief's mean (one target: to this belief the others are false alarms)."""
        assert self._session is not None
        out: list[Observation] = []
        views: dict[tuple[float, float], Observation | None] = {}
        mean = self._session.belief.mean_xy()
        for look in looks:
            pose = track.pose if look.inferred else track.pose_at(look.t_s)
            if pose is None:
                continue
            key = (pose.x_m, pose.y_m)
            if key not in views:
                views[key] = self._view(track, pose)
            view = views[key]
            if view is None:
                continue
            if not look.detections_xy:
                out.append(view)
                continue
            z = min(look.detections_xy, key=lambda p: math.dist(p, mean))
            out.append(Observation(view.agent, view.x_m, view.y_m, view.spec, view.cells,
                                   view.occupied, detected=True, detection_xy=z))
        return out

    # ------------------------------------------------------------------ planning
    def planning_view(self) -> PlanningView:
        """The planner's frozen input (map layer, searched layer, belief)."""
        if self._session is None:
            raise RuntimeError("no map yet")
        return self._session.planning_view()

    def replan_reasons(self, now_s: float) -> tuple[str, ...]:
        """Why the team should replan now (empty: no need), the session's events.

        ``start`` (a map, a pose and a sensing step, never planned), ``period``,
        ``<robot>:arrived`` (within ``goal_tolerance_m`` of its goal, once per goal),
        ``<robot>:approaching`` (its path has ``replan_ahead_s`` left at its top speed, once
        per goal),
        ``<robot>:blocked`` (the rest of its path passes an obstacle unknown when it was
        planned), ``<robot>:stuck`` (it has a goal but moved less than ``stuck_distance_m`` in
        ``stuck_timeout_s`` since its last plan), ``team-changed`` (a robot joined or was
        lost), ``map-reframed``; never more often than ``min_replan_interval_s``.
        """
        session = self._session
        if self._map is None or session is None or not self.live_robots():
            return ()
        if self._team_changed and session.last_plan_s is not None:
            session.request_replan("team-changed")
            self._team_changed = False
        last = session.last_plan_s
        for track in self._tracks.values():
            goal = session.goal_of(track.params.name)
            if not track.live or track.pose is None or goal is None or last is None:
                continue
            p, name = track.pose, track.params.name
            if math.hypot(p.x_m - goal[0], p.y_m - goal[1]) <= self.params.goal_tolerance_m:
                if track.arrived_goal != goal:
                    track.arrived_goal = goal
                    session.request_replan(f"{name}:arrived")
                continue
            ahead_m = self.params.replan_ahead_s * track.params.max_speed_mps
            if (track.approached_goal != goal and ahead_m > 0
                    and _remaining_m((p.x_m, p.y_m), session.waypoints_of(name)) <= ahead_m):
                track.approached_goal = goal
                session.request_replan(f"{name}:approaching")
            anchor = track.progress_anchor
            since = max(anchor[0] if anchor else now_s, last)
            if now_s - since >= self.params.stuck_timeout_s:
                session.request_replan(f"{name}:stuck")
        xy = {n: (x, y) for n, (x, y, _) in self._poses().items()}
        return session.replan_reasons(now_s, xy)

    def request_replan(self, reason: str) -> None:
        """Report a driver's event (``"position-changed"``); it waits in the session's rate
        limiter (from the first map on) and is served by the next plan it admits."""
        if self._session is None:
            if reason not in self._requested:
                self._requested.append(reason)
        else:
            self._session.request_replan(reason)

    def admits(self, now_s: float, reasons: Sequence[str]) -> bool:
        """Whether the rate limiter lets a plan for ``reasons`` through at ``now_s``
        (:meth:`SearchSession.admits`); no map yet: no."""
        return self._session is not None and self._session.admits(now_s, reasons)

    @property
    def last_plan_s(self) -> float | None:
        """When the last planning cycle was counted, s; None: never (or no map yet)."""
        return None if self._session is None else self._session.last_plan_s

    def mark_planned(self, now_s: float) -> None:
        """Record a planning cycle at ``now_s`` (also a failed one: its events are spent)."""
        if self._session is not None:
            self._session.mark_planned(now_s)
        self._team_changed = False

    def plan_team(self, now_s: float, reasons: Sequence[str] = ("external",)) -> TeamPlan:
        """Plan every live robot (centralised mode) and record their new paths."""
        if self._session is None:
            raise RuntimeError("no map yet")
        self._team_changed = False
        return self._session.plan(now_s, self._poses(), reasons)

    def check_plan(self, plan: RobotPlan, view: PlanningView) -> RobotPlan:
        """``plan``, or ``no-plan`` if its dense path crosses a known wall of the view's map."""
        if self._session is None:
            raise RuntimeError("no map yet")
        return self._session.checked(plan, view.known)

    def plans_of(self, robot: str) -> int:
        """How many team plans have included the robot."""
        return 0 if self._session is None else self._session.plans_of(robot)


@dataclass(frozen=True)
class ClaimedPath:
    """A higher-ranked robot's chosen path as received over ROS.

    Attributes:
        robot: its configured parameters (speed and FOV decide what the path claims).
        waypoints_xy: the received ``nav_msgs/Path`` as ``(N, 2)`` world points; row 0 is
            where the robot stood when it planned.
    """

    robot: RobotParams
    waypoints_xy: NDArray[np.float64]


def plan_with_claims(
    planner: Planner,
    view: PlanningView,
    robot: RobotState,
    higher: Sequence[ClaimedPath],
    rng: np.random.Generator,
) -> RobotPlan:
    """Plan one robot given the paths its higher ranks chose (the decentralised step).

    For the hierarchical planner this is EXACTLY the in-process rule (Algorithm 1, line 8):
    each higher path is re-parameterised for its robot (samples every ``v·Δt`` up to ``v·h``)
    and its FOV union claimed in a :class:`~teamsearch.planning.information.ClaimLedger` by the
    planner's own ``PlanContext.sample_cells`` / ``half_width``, in rank order; then this
    robot's candidates are scored against the ledger and the best taken. With the same view
    and the same leader paths, robot ``n`` gets the plan the in-process planner gives it.

    Any other planner has no notion of claims: the robot is planned alone.
    """
    from teamsearch.planning.candidates import PlanContext, argmax_utility, plan_from_candidate
    from teamsearch.planning.hierarchical import HierarchicalPlanner
    from teamsearch.planning.information import ClaimLedger
    from teamsearch.planning.reparam import reparameterize

    if not isinstance(planner, HierarchicalPlanner) or not planner.coordinate:
        return planner.plan(view, [robot], rng).for_robot(robot.name)
    states = []
    for claimed in higher:
        wp = np.asarray(claimed.waypoints_xy, dtype=np.float64).reshape(-1, 2)
        if len(wp) == 0:
            continue
        spec = robot_spec(claimed.robot)
        states.append((RobotState(spec, float(wp[0, 0]), float(wp[0, 1])), wp))
    try:
        ctx = PlanContext(view, planner.config, [robot, *(s for s, _ in states)])
    except PlanningError:
        # A leader's planning-time position is now inside a known obstacle: claim its path
        # anyway, on a context built for this robot alone.
        ctx = PlanContext(view, planner.config, [robot])
    ledger = ClaimLedger(ctx.value)
    cfg = planner.config
    for state, wp in sorted(states, key=lambda s: (s[0].spec.rank, s[0].spec.name)):
        # What PlanContext.score + PlanContext.claim do to a chosen candidate in-process.
        samples = reparameterize(wp, state.spec.max_speed_mps, cfg.sample_dt_s, cfg.horizon_s)
        ledger.claim(ctx.sample_cells(samples), ctx.half_width(state))
    cands = ctx.candidates(robot, ledger)
    best = argmax_utility(cands)
    return plan_from_candidate(robot, cands, best, ctx.no_plan_reason(robot))


def warm_up(planner: Planner, robots: Sequence[RobotParams]) -> None:
    """Plan once on a small synthetic map so numba compiles (or loads) its kernels now.

    The first call of a numba kernel compiles it (seconds); doing it before the node spins keeps
    that delay out of the first real replanning cycle.
    """
    frame = Frame(0.0, 0.0, 0.25, 24, 24)
    occ = np.full(frame.shape, -1, dtype=np.int8)
    occ[:, :8] = 0
    occ[10, :6] = 100
    view = PlanningView.from_arrays(frame, occ)
    states = [RobotState(robot_spec(r), 0.6 + 0.3 * i, 0.6) for i, r in enumerate(robots[:3])]
    planner.plan(view, states, np.random.default_rng(0))
    cells, occ_seen = visible_cells(occ == 100, frame, 1.0, 1.0, 1.0, 1.5)
    grid = OccupancyGridMap(frame)
    grid.update(cells, occ_seen)
    belief = TargetBelief.uniform(frame)
    belief.update(
        [
            Observation(
                agent="warm-up",
                x_m=1.0,
                y_m=1.0,
                spec=SensorSpec(1.0, 1.5),
                cells=cells,
                occupied=occ_seen,
                detected=False,
            )
        ],
        occ == 100,
    )


def own_reasons(reasons: Sequence[str], robot: str) -> list[str]:
    """The replanning reasons a decentralised agent for ``robot`` acts on: the team-wide ones
    (``start``, ``period``, ``team-changed``, …) and its own ``<robot>:<event>``."""
    return [r for r in reasons if split_reason(r)[0] in (None, robot)]


def plans_summary(plans: Sequence[RobotPlan]) -> dict[str, dict[str, object]]:
    """A JSON-ready summary of plans (for logs and the benchmark)."""
    return {
        p.robot: {
            "status": p.status,
            "goal_xy": None if p.goal_xy is None else [round(v, 3) for v in p.goal_xy],
            "utility": round(float(p.utility), 4),
            "information_gain_bits": round(float(p.information_gain_bits), 4),
            "waypoints": len(p.waypoints_xy),
        }
        for p in plans
    }
