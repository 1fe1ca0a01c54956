"""The search state a ROS node keeps, without ROS: maps, belief, robots, replan events.

:class:`SearchCore` is what the search server and each decentralised agent hold. The node
feeds it validated messages (``on_map``, ``on_pose``, ``on_detection``) and, on its timer,
calls :meth:`SearchCore.sense` (fold every live robot's field of view into the entropy map and
the target belief) and :meth:`SearchCore.replan_reasons` (the simulator's replanning events:
first plan, period elapsed, goal reached, path blocked, a robot joined or was lost).

The received map plays the role of the true map for ray casting: a robot at ``(x, y)`` sees
the cells :func:`~teamsearch.sensing.visible_cells` returns on the map's occupied cells. With
``unknown_is_seen = false`` only cells the received map knows are marked (a cell the map has
never seen cannot have been looked at); the entropy map is then a sub-map of the received
map, exactly the fused map when the map comes from ``teamsearch ros sim``.

The target belief follows the paper's recursion, eq. (1)–(2):
``b⁻(x) = Σ_x' T(x|x') b(x')`` over ``dt`` with the configured motion model, then
``b(x) ∝ b⁻(x) Π_i P(z_i|x)`` with ``P(detect|x) = Pd`` inside robot i's view and ``Pfa``
elsewhere.

This module imports no rclpy, so it is tested directly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from teamsearch.belief import ConstantVelocityMotion, RandomWalkMotion, StaticMotion, TargetBelief
from teamsearch.belief.motion import MotionModel
from teamsearch.errors import InputError, OutOfBoundsError, PlanningError
from teamsearch.geometry.frame import Frame
from teamsearch.maps.grid import OccupancyMap
from teamsearch.maps.logodds import OccupancyGridMap
from teamsearch.planning.types import (
    Planner,
    PlannerConfig,
    PlanningView,
    RobotPlan,
    RobotSpec,
    RobotState,
    TeamPlan,
)
from teamsearch.ros.messages import Detection, Pose2D
from teamsearch.ros.params import BeliefParams, RobotParams, RosParams
from teamsearch.sensing import Observation, SensorSpec, visible_cells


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
    )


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
    """Mutable per-robot state inside the core."""

    def __init__(self, params: RobotParams) -> None:
        self.params = params
        self.pose: Pose2D | None = None
        self.last_pose_s: float | None = None
        self.live = False
        self.waypoints_xy: NDArray[np.float64] = np.zeros((0, 2))
        self.progress_anchor: tuple[float, float, float] | None = None  # (t, x, y)
        self.goal_xy: tuple[float, float] | None = None
        self.detection: Detection | None = None


class SearchCore:
    """The entropy map, target belief and robot tracks of one search node.

    Args:
        params: the validated node parameters.
        planner: the team planner (``make_planner(params.planner.name, config)``).
        rng: the planner's random generator.
    """

    def __init__(self, params: RosParams, planner: Planner, rng: np.random.Generator) -> None:
        self.params = params
        self.planner = planner
        self.rng = rng
        self._motion = motion_model(params.belief)
        self._tracks = {r.name: _Track(r) for r in params.ranked()}
        self._map: OccupancyMap | None = None
        self._blocked_for: OccupancyMap | None = None
        self._blocked_cache: NDArray[np.bool_] = np.zeros((0, 0), dtype=bool)
        self._grid: OccupancyGridMap | None = None
        self._belief: TargetBelief | None = None
        self._last_sense_s: float | None = None
        self._last_plan_s: float | None = None
        self._team_changed = False
        self._map_frame_changed = False
        self.detections: list[Detection] = []

    # ------------------------------------------------------------------ inputs
    @property
    def has_map(self) -> bool:
        """A map has been received."""
        return self._map is not None

    @property
    def frame(self) -> Frame | None:
        """The frame of the received map (and of every grid of the core)."""
        return None if self._map is None else self._map.frame

    @property
    def received_map(self) -> OccupancyMap | None:
        """The latest map received."""
        return self._map

    @property
    def grid_map(self) -> OccupancyGridMap | None:
        """The entropy (log-odds) map of what the robots' fields of view have covered."""
        return self._grid

    @property
    def belief(self) -> TargetBelief | None:
        """The target belief."""
        return self._belief

    def on_map(self, occupancy_map: OccupancyMap) -> bool:
        """Take a new received map; returns True when its frame differs from the previous one.

        On a new frame (a SLAM map that grew) the entropy map and belief are carried over to
        it: cells seen before stay seen, belief values are resampled at the new cell centres
        (cells new to the map get the mean of the old belief) and renormalised.
        """
        old = self._map
        self._map = occupancy_map
        if old is not None and old.frame == occupancy_map.frame:
            return False
        self._reframe(occupancy_map.frame)
        self._map_frame_changed = old is not None
        return True

    def _reframe(self, frame: Frame) -> None:
        grid = OccupancyGridMap(frame)
        blocked = self._blocked()
        if self._grid is None or self._belief is None:
            self._grid = grid
            self._belief = TargetBelief.uniform(frame, ~blocked)
            return
        old_frame = self._grid.frame
        centres = np.stack([a.ravel() for a in frame.cell_centers()], axis=1)
        old_cells, inside = old_frame.world_to_cell_masked(centres)
        seen = self._grid.seen_mask()
        occ = self._grid.occupied_mask()
        rr, cc = old_cells[:, 0], old_cells[:, 1]
        keep = inside.copy()
        keep[inside] = seen[rr[inside], cc[inside]]
        new_cells = np.argwhere(np.ones(frame.shape, dtype=bool))[keep]
        grid.update(new_cells, occ[rr[keep], cc[keep]])
        old_p = self._belief.probabilities
        p = np.full(frame.size, float(old_p.mean()))
        p[inside] = old_p[rr[inside], cc[inside]]
        p = p.reshape(frame.shape)
        p[blocked] = 0.0
        self._grid = grid
        self._belief = (
            TargetBelief(frame, p / p.sum())
            if p.sum() > 0
            else TargetBelief.uniform(frame, ~blocked)
        )

    def _blocked(self) -> NDArray[np.bool_]:
        # Cached per received map: the event checks run every tick of the node.
        assert self._map is not None
        if self._blocked_for is not self._map:
            self._blocked_cache = np.asarray(self._map.occupied_mask, dtype=bool)
            self._blocked_for = self._map
        return self._blocked_cache

    def on_pose(self, robot: str, pose: Pose2D, now_s: float) -> bool:
        """Record a robot's pose (received at node time ``now_s``); True if it (re)joined."""
        track = self._tracks[robot]
        track.pose = pose
        track.last_pose_s = now_s
        anchor = track.progress_anchor
        if anchor is None or math.hypot(pose.x_m - anchor[1], pose.y_m - anchor[2]) >= (
            self.params.stuck_distance_m
        ):
            track.progress_anchor = (now_s, pose.x_m, pose.y_m)
        if not track.live:
            track.live = True
            self._team_changed = True
            return True
        return False

    def on_detection(self, detection: Detection) -> None:
        """Record a detection; it enters the belief at the next :meth:`sense`."""
        self._tracks[detection.robot].detection = detection
        self.detections.append(detection)

    def set_goal(self, robot: str, waypoints_xy: NDArray[np.float64]) -> None:
        """Record the path a robot now follows (for goal-reached / path-blocked events)."""
        track = self._tracks[robot]
        track.waypoints_xy = np.asarray(waypoints_xy, dtype=np.float64).reshape(-1, 2)
        track.goal_xy = (
            (float(track.waypoints_xy[-1, 0]), float(track.waypoints_xy[-1, 1]))
            if len(track.waypoints_xy)
            else None
        )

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
        if lost:
            self._team_changed = True
        return [], lost

    def live_robots(self) -> tuple[RobotParams, ...]:
        """The live robots by rank."""
        return tuple(t.params for t in self._tracks.values() if t.live and t.pose is not None)

    def status(self, robot: str) -> RobotStatus:
        """A snapshot of one robot's track."""
        t = self._tracks[robot]
        return RobotStatus(robot, t.live, t.pose, t.last_pose_s, t.goal_xy)

    def robot_state(self, robot: str) -> RobotState:
        """The planner's :class:`RobotState` of a robot with a pose."""
        t = self._tracks[robot]
        if t.pose is None:
            raise KeyError(f"no pose of {robot!r} yet")
        return RobotState(robot_spec(t.params), t.pose.x_m, t.pose.y_m, t.pose.theta_rad)

    # ------------------------------------------------------------------ sensing
    def sense(self, now_s: float) -> int:
        """Fold each live robot's view into the entropy map and the belief; returns #views.

        Robots outside the map are skipped (their view is empty). The belief is predicted over
        the time since the last call, then corrected with all views at once (eq. 2).
        """
        if self._map is None or self._grid is None or self._belief is None:
            return 0
        frame = self._map.frame
        blocked = self._blocked()
        unknown = self._map.unknown_mask
        observations: list[Observation] = []
        for track in self._tracks.values():
            if not track.live or track.pose is None:
                continue
            p = track.pose
            try:
                cells, occ = visible_cells(
                    blocked,
                    frame,
                    p.x_m,
                    p.y_m,
                    track.params.fov_half_width_m,
                    track.params.effective_range_m,
                )
            except OutOfBoundsError:
                continue
            if not self.params.unknown_is_seen and len(cells):
                keep = ~unknown[cells[:, 0], cells[:, 1]]
                cells, occ = cells[keep], occ[keep]
            self._grid.update(cells, occ)
            det = track.detection
            track.detection = None
            observations.append(
                Observation(
                    agent=track.params.name,
                    x_m=p.x_m,
                    y_m=p.y_m,
                    spec=sensor_spec(track.params),
                    cells=cells,
                    occupied=occ,
                    detected=det is not None,
                    detection_xy=None if det is None else (det.x_m, det.y_m),
                )
            )
        dt = 0.0 if self._last_sense_s is None else max(0.0, now_s - self._last_sense_s)
        self._last_sense_s = now_s
        if dt > 0:
            self._belief.predict(dt, self._motion, blocked)
        if observations:
            self._belief.update(observations, blocked)
        if self.params.belief.decay_half_life_s is not None and dt > 0:
            self._grid.decay(dt, self.params.belief.decay_half_life_s)
        return len(observations)

    # ------------------------------------------------------------------ planning
    def planning_view(self) -> PlanningView:
        """The planner's frozen input from the entropy map and the belief."""
        if self._grid is None:
            raise RuntimeError("no map yet")
        return PlanningView.from_maps(self._grid, self._belief)

    def replan_reasons(self, now_s: float) -> tuple[str, ...]:
        """Why the team should replan now (empty: no need), the simulator's events.

        ``first-plan`` (a map and a pose, never planned), ``period`` (``replan_period_s``
        elapsed), ``goal-reached:<robot>`` (within ``goal_tolerance_m`` of its goal),
        ``path-blocked:<robot>`` (the rest of its path crosses an occupied cell of the received
        map), ``stuck:<robot>`` (it has a goal but moved less than ``stuck_distance_m`` in
        ``stuck_timeout_s`` since its last plan), ``team-changed`` (a robot joined or was
        lost), ``map-reframed``.
        """
        if self._map is None or not self.live_robots():
            return ()
        if self._last_plan_s is None:
            return ("first-plan",)
        reasons: list[str] = []
        if now_s - self._last_plan_s >= self.params.replan_period_s:
            reasons.append("period")
        if self._team_changed:
            reasons.append("team-changed")
        if self._map_frame_changed:
            reasons.append("map-reframed")
        blocked = self._blocked()
        frame = self._map.frame
        for track in self._tracks.values():
            if not track.live or track.pose is None or track.goal_xy is None:
                continue
            p = track.pose
            if math.hypot(p.x_m - track.goal_xy[0], p.y_m - track.goal_xy[1]) <= (
                self.params.goal_tolerance_m
            ):
                reasons.append(f"goal-reached:{track.params.name}")
                continue
            if path_blocked(track.waypoints_xy, (p.x_m, p.y_m), blocked, frame):
                reasons.append(f"path-blocked:{track.params.name}")
                continue
            anchor = track.progress_anchor
            since = max(anchor[0] if anchor else now_s, self._last_plan_s)
            if now_s - since >= self.params.stuck_timeout_s:
                reasons.append(f"stuck:{track.params.name}")
        return tuple(reasons)

    def mark_planned(self, now_s: float) -> None:
        """Reset the replanning events after a plan at ``now_s``."""
        self._last_plan_s = now_s
        self._team_changed = False
        self._map_frame_changed = False

    def plan_team(self, now_s: float) -> TeamPlan:
        """Plan every live robot (centralised mode) and record their new goals."""
        robots = [self.robot_state(r.name) for r in self.live_robots()]
        team = self.planner.plan(self.planning_view(), robots, self.rng)
        for plan in team.plans:
            self.set_goal(plan.robot, plan.waypoints_xy)
        self.mark_planned(now_s)
        return team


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


def path_blocked(
    waypoints_xy: NDArray[np.float64],
    robot_xy: tuple[float, float],
    blocked: NDArray[np.bool_],
    frame: Frame,
) -> bool:
    """Whether the rest of a path, from the robot on, crosses a blocked cell.

    The rest is the robot's position followed by the waypoints after the one nearest to it,
    sampled every quarter cell along each segment; the robot's own cell does not count (it may
    stand next to a wall just discovered).

    >>> f = Frame(0, 0, 1.0, 1, 4); b = np.array([[False, False, True, False]])
    >>> path_blocked(np.array([[0.5, 0.5], [3.5, 0.5]]), (0.5, 0.5), b, f)  # crosses (0, 2)
    True
    >>> path_blocked(np.array([[2.5, 0.5], [3.5, 0.5]]), (3.4, 0.5), b, f)
    False
    """
    from teamsearch.planning.reparam import densify

    if len(waypoints_xy) == 0:
        return False
    d = np.hypot(waypoints_xy[:, 0] - robot_xy[0], waypoints_xy[:, 1] - robot_xy[1])
    rest = waypoints_xy[int(np.argmin(d)) + 1 :]
    if len(rest) == 0:
        return False
    pts = densify(np.vstack([[robot_xy], rest]), 0.25 * frame.resolution_m)
    cells, inside = frame.world_to_cell_masked(pts)
    own = frame.world_to_cell_unchecked([robot_xy])[0]
    keep = inside & ~((cells[:, 0] == own[0]) & (cells[:, 1] == own[1]))
    cells = cells[keep]
    return bool(np.any(blocked[cells[:, 0], cells[:, 1]]))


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
