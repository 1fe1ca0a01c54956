"""The multi-robot search simulator: true world, robots, target, shared map and belief.

Each :meth:`Simulator.step` of ``dt_s`` seconds runs, as in the paper's simulations:

1. **control** — every robot's controller (DWA by default) picks ``(v, ω)`` toward its path's
   next waypoint, avoiding the KNOWN obstacles and the other robots; the unicycle moves. A move
   whose end cell is occupied in the TRUE map (or off the map) is rejected and counted as a
   collision (the design keeps this at 0).
2. **target** — the true target moves (static, constant velocity reflecting off walls, or
   random waypoints along shortest paths).
3. **sense** — every robot's :class:`~teamsearch.sensing.RaySensor` observes the true map and
   the target.
4. **fuse** — the team's :class:`~teamsearch.session.SearchSession` (the same search loop the
   ROS nodes run) folds all observations into the map, the searched layer and the target
   belief: ``b⁻ = predict(b, assumed motion)``, ``b ∝ b⁻ Π_i P(z_i | x)`` (eqs. 1–2); in
   continuous mode map certainty and the searched layer decay with the configured half-life.
   With ``search: {known_map: true}`` the team starts with the true map (a prebuilt map) and
   only the searched layer tells it where to look.
5. **detect** — a true detection ends a one-time search; false alarms are counted.
6. **replan** — the session replans the team when a robot reaches its goal, its path is
   blocked by an obstacle unknown when it was planned, its controller is stuck, or every
   ``replan_period_s`` — never more often than ``search.min_replan_interval_s``.

Randomness: ``SeedSequence(seed)`` spawns the children ``placement``, ``target``, ``sensors``
(one grandchild per robot) and ``planner``, so the same seed gives the same episode, and
episodes with the same seed share starts and target across planners (paired comparisons).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from numba import njit
from numpy.typing import NDArray

from teamsearch.belief import TargetBelief
from teamsearch.control.clearance import ClearanceField
from teamsearch.control.controller import Controller
from teamsearch.control.unicycle import UnicycleState, unicycle_step
from teamsearch.maps.logodds import OccupancyGridMap
from teamsearch.planning.region import planning_footprint_m, reachable_region
from teamsearch.planning.types import PlanningView, RobotSpec, RobotState, TeamPlan
from teamsearch.sensing import Observation, RaySensor, SensorSpec
from teamsearch.session import SearchSession, SessionConfig
from teamsearch.sim.crowd import IdentitySearch
from teamsearch.sim.metrics import (
    COVERAGE_GOAL,
    EpisodeResult,
    History,
    PlanEvent,
    Snapshot,
    TimeDecomposition,
    coverage_done,
    coverage_efficiency,
    coverage_lower_bound_s,
    time_decomposition,
)
from teamsearch.sim.placement import Placement, place_agents
from teamsearch.sim.setup import default_controller, motion_model
from teamsearch.sim.specs import AgentSpec, ScenarioSpec, agent_footprints
from teamsearch.sim.targets import ExtraTargets
from teamsearch.sim.truetarget import _TrueTarget

__all__ = ["Placement", "Robot", "Simulator", "StepInfo", "default_controller", "place_agents",
           "run_episode"]

ControllerFactory = Callable[[AgentSpec, ScenarioSpec], Controller]

MAX_HISTORY_STEPS = 50_000
"""Most per-step records a :class:`History` keeps; beyond it every other one is dropped."""


# ============================================================================ robots
@dataclass
class Robot:
    """A simulated robot: its spec, current unicycle state, sensor, controller and plan."""

    spec: AgentSpec
    state: UnicycleState
    sensor: RaySensor
    controller: Controller
    rng: np.random.Generator
    planning_spec: RobotSpec
    path_length_m: float = 0.0
    has_plan: bool = False
    approach_asked: bool = False

    @property
    def name(self) -> str:
        """The robot's name."""
        return self.spec.name


@dataclass(frozen=True)
class StepInfo:
    """What one :meth:`Simulator.step` did.

    Attributes:
        time_s: simulated time after the step, s.
        detected: some robot truly detected the target in this step.
        false_alarms: false detections reported in this step.
        collisions: moves rejected in this step (a robot would have entered a true obstacle).
        replanned: the team was replanned at the end of this step.
        done: the episode is over.
    """

    time_s: float
    detected: bool
    false_alarms: int
    collisions: int
    replanned: bool
    done: bool


def _velocity(state: UnicycleState) -> tuple[float, float]:
    """The robot's velocity in the world frame, m/s."""
    return (state.v_mps * math.cos(state.theta_rad), state.v_mps * math.sin(state.theta_rad))


@njit(cache=True)
def _mark_seen(seen: NDArray[np.bool_], region_free: NDArray[np.bool_],
               cells: NDArray[np.int64], target_r: int, target_c: int
               ) -> tuple[int, bool]:  # pragma: no cover - compiled
    """Mark ``cells`` seen; return how many cells of ``region_free`` were seen for the first
    time (each once, however often listed) and whether the target's cell is among them."""
    fresh = 0
    in_view = False
    for k in range(cells.shape[0]):
        r = cells[k, 0]
        c = cells[k, 1]
        if r == target_r and c == target_c:
            in_view = True
        if not seen[r, c]:
            seen[r, c] = True
            if region_free[r, c]:
                fresh += 1
    return fresh, in_view


# ============================================================================ simulator
class Simulator:
    """A seeded multi-robot search episode with a Gym-like ``reset`` / ``step`` / ``run``.

    Args:
        spec: the scenario.
        planner: a :class:`~teamsearch.planning.Planner` or a registered planner name
            (built with ``spec.planner``).
        seed: the episode seed.
        controller_factory: builds each robot's controller (default :func:`default_controller`).
        record_history: keep a :class:`History` (poses every step, plans, snapshots).
        snapshot_every_steps: known map + belief snapshot period when recording (default:
            about every 2 s of simulated time); at most ``max_snapshots`` are kept (older ones
            are thinned to every other one when the cap is hit).
        max_snapshots: cap on snapshots kept.

    Attributes (after :meth:`reset`): ``robots``, ``grid_map`` (the shared
    :class:`~teamsearch.maps.logodds.OccupancyGridMap`), ``belief`` (the
    :class:`~teamsearch.belief.TargetBelief`), ``last_plan``, ``time_s``, ``target_xy``.
    """

    def __init__(
        self,
        spec: ScenarioSpec,
        planner: Any = "hierarchical",
        seed: int = 0,
        *,
        controller_factory: ControllerFactory | None = None,
        record_history: bool = False,
        snapshot_every_steps: int | None = None,
        max_snapshots: int = 150,
    ) -> None:
        if isinstance(planner, str):
            from teamsearch.planning.registry import make_planner

            planner = make_planner(planner, spec.planner)
        self.spec = spec
        self.planner = planner
        self.seed = int(seed)
        self._controller_factory = controller_factory or default_controller
        self._record = bool(record_history)
        self._snapshot_every = snapshot_every_steps or max(1, round(2.0 / spec.dt_s))
        self._max_snapshots = max(2, int(max_snapshots))
        frame = spec.true_map.frame
        self._true_blocking = ~spec.true_map.passable()
        self._region = reachable_region(spec.true_map, *agent_footprints(spec.agents),
                                  spec.agents_start_cell_hint())
        self._region_free = self._region & spec.true_map.passable()
        self._region_count = max(1, int(self._region_free.sum()))
        self.t_lb_s = coverage_lower_bound_s(
            self._region_count * frame.resolution_m**2,
            [a.fov_half_width_m for a in spec.agents], [a.max_speed_mps for a in spec.agents])
        self._motion = motion_model(spec)
        self.reset()

    # ------------------------------------------------------------------ reset
    def reset(self, seed: int | None = None) -> StepInfo:
        """Start the episode again (with a new seed if given): place, sense, plan."""
        if seed is not None:
            self.seed = int(seed)
        spec = self.spec
        frame = spec.true_map.frame
        ss = np.random.SeedSequence(self.seed)
        s_place, s_target, s_sensors, s_planner = ss.spawn(4)
        self._planner_rng = np.random.default_rng(s_planner)
        placement = place_agents(spec, np.random.default_rng(s_place))
        self.robots: list[Robot] = []
        for agent, pose, s in zip(spec.agents, placement.poses, s_sensors.spawn(len(spec.agents))):
            sensor = RaySensor(SensorSpec(agent.fov_half_width_m, agent.range_m,
                                          agent.detection_probability,
                                          agent.false_alarm_probability,
                                          agent.detection_sigma_m))
            pspec = RobotSpec(agent.name, agent.max_speed_mps, agent.fov_half_width_m,
                              agent.range_m, planning_footprint_m(
                                  agent.radius_m, frame.resolution_m, spec.control.safety_margin_m),
                              agent.rank,
                              agent.detection_probability, agent.max_yaw_rate_rps)
            self.robots.append(Robot(agent, UnicycleState(*(float(p) for p in pose)), sensor,
                                     self._controller_factory(agent, spec),
                                     np.random.default_rng(s), pspec))
        self._target = _TrueTarget(spec, placement.target_xy, np.random.default_rng(s_target))
        # a crowd of look-alikes and the tracks (sim/crowd.py); its generator is a child of the
        # target's, so the other streams stay as they were
        self._identity = (IdentitySearch(spec, spec.true_map.passable(), self._region,
                                         np.random.default_rng(s_target.spawn(1)[0]))
                          if spec.identity_search else None)
        # the targets of `targets:` after the first (sim/targets.py), on their own child stream
        self._extra = (ExtraTargets(spec, spec.true_map.passable(), self._region,
                                    np.random.default_rng(s_target.spawn(2)[1]),
                                    placement.poses[:, :2])
                       if spec.extra_targets else None)
        search = spec.search
        self.session = SearchSession(
            frame, [r.planning_spec for r in self.robots], self.planner, self._planner_rng,
            motion=self._motion,
            config=SessionConfig(
                replan_period_s=spec.replan_period_s,
                min_replan_interval_s=search.min_replan_interval_s,
                decay_half_life_s=(spec.decay_half_life_s if spec.mode == "continuous"
                                   else None),
                found_radius_m=search.found_radius_m,
                found_probability=search.found_probability,
                block_escapes=search.block_escapes),
            prior_mask=np.asarray(spec.search_mask),
            known_map=spec.true_map if search.known_map else None)
        if self._identity is not None:
            self.session.identity = self._identity.tracker
        self._seen = np.zeros(frame.shape, dtype=bool)
        self._covered = 0
        self._driven_at_find: tuple[tuple[float, ...], int] | None = None
        self._clearance = ClearanceField.from_occupied(frame, self.session.obstacles)
        self.time_s = 0.0
        self.steps = 0
        self.last_observations: tuple[Observation, ...] = ()
        self.collisions = 0
        self.robot_contacts = 0
        self.false_alarms = 0
        self.detections = 0
        self._in_view_steps = 0
        self._in_view_prev = False
        self._detect_prev = False
        self._detection_times: list[float] = []
        self.found = False
        self.time_to_find_s: float | None = None
        self.time_to_95_s: float | None = None
        self.end_reason: str | None = None
        self._entropy_curve: list[tuple[float, float]] = []
        self._coverage_curve: list[tuple[float, float]] = []
        # about two curve points per simulated second, at most ~1000 per episode
        self._curve_every = max(1, round(0.5 / spec.dt_s),
                                math.ceil(spec.max_time_s / spec.dt_s / 1000))
        self._h_times: list[float] = []
        self._h_poses: list[NDArray[np.float64]] = []
        self._h_target: list[NDArray[np.float64]] = []
        self._h_view: list[bool] = []
        self._h_plans: list[PlanEvent] = []
        self._h_snaps: list[Snapshot] = []
        self._snap_stride = self._snapshot_every
        self._wall0 = time.perf_counter()
        self._pose_stride = 1
        self._sense_and_fuse()
        self._record_step()
        self._note_find()
        if self.found and spec.mode == "one-time":
            self.end_reason = "found"  # in view from the start: nothing to plan
            return StepInfo(0.0, True, self.false_alarms, 0, False, True)
        self._replan(("start",))
        return StepInfo(0.0, self._detect_prev, self.false_alarms, 0, True, self.done)

    # ------------------------------------------------------------------ properties
    @property
    def grid_map(self) -> OccupancyGridMap:
        """The team's sensed (log-odds) map."""
        return self.session.grid_map

    @property
    def belief(self) -> TargetBelief:
        """The team's target belief."""
        return self.session.belief

    @property
    def last_plan(self) -> TeamPlan | None:
        """The plan the robots follow now."""
        return self.session.last_plan

    @property
    def target_xy(self) -> tuple[float, float]:
        """The true target position (m)."""
        return (float(self._target.xy[0]), float(self._target.xy[1]))

    @property
    def coverage(self) -> float:
        """Fraction of the reachable free area observed so far."""
        return self._covered / self._region_count

    @property
    def done(self) -> bool:
        """True once the episode has ended."""
        return self.end_reason is not None

    @property
    def clearance(self) -> ClearanceField:
        """The controllers' clearance field (from the obstacles observed so far)."""
        return self._clearance

    # ------------------------------------------------------------------ one step
    def step(self, *, replan: bool = True) -> StepInfo:
        """Advance ``dt_s``: control, move target, sense, fuse, detect, replan.

        Args:
            replan: with False the team keeps its current paths whatever happens (for
                benchmarks of the per-step cost and for debugging).
        """
        if self.done:
            raise RuntimeError("the episode is over; call reset()")
        spec = self.spec
        dt = spec.dt_s
        collisions0, false0 = self.collisions, self.false_alarms
        reasons: list[str] = []
        xy = np.array([[r.state.x_m, r.state.y_m] for r in self.robots])
        vel = np.array([_velocity(r.state) for r in self.robots])
        for i, robot in enumerate(self.robots):
            others = np.delete(xy, i, axis=0)
            if getattr(robot.controller, "predict_others", False):  # an optional extra
                cmd = cast(Any, robot.controller).command(
                    robot.state, self._clearance, others,
                    others_velocity=np.delete(vel, i, axis=0))
            else:
                cmd = robot.controller.command(robot.state, self._clearance, others)
            if cmd.replan:
                reasons.append(f"{robot.name}:{'arrived' if cmd.arrived else 'stuck'}")
            elif self._approaching(robot):
                robot.approach_asked = True
                reasons.append(f"{robot.name}:approaching")
            nxt = unicycle_step(robot.state, cmd.v_mps, cmd.omega_rps, dt)
            if self._blocked_true(nxt.x_m, nxt.y_m):
                self.collisions += 1
                robot.state = UnicycleState(robot.state.x_m, robot.state.y_m,
                                            robot.state.theta_rad, 0.0, 0.0)
            else:
                robot.path_length_m += math.hypot(nxt.x_m - robot.state.x_m,
                                                  nxt.y_m - robot.state.y_m)
                robot.state = nxt
            xy[i] = (robot.state.x_m, robot.state.y_m)
            vel[i] = _velocity(robot.state)
        if len(self.robots) > 1:
            d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
            radii = np.array([r.spec.radius_m for r in self.robots])
            lim = radii[:, None] + radii[None, :]
            self.robot_contacts += int(np.triu(d < lim, 1).sum())
        self._target.step(dt, xy)
        if self._identity is not None:
            self._identity.step(dt, xy)
        if self._extra is not None:
            self._extra.step(dt, xy)
        self.time_s = round(self.time_s + dt, 9)
        self.steps += 1
        self._sense_and_fuse()
        self._record_step()
        self._note_find()
        if self.found and spec.mode == "one-time":
            self.end_reason = "found"
        elif coverage_done(spec.mode, self.coverage):  # mode: coverage ends at 95 % seen
            self.end_reason = "covered"
        elif self.time_s >= spec.max_time_s - 1e-9:
            self.end_reason = "max-time"
        replanned = False
        if replan and not self.done:
            for reason in reasons:
                self.session.request_replan(reason)
            due = self.session.replan_reasons(
                self.time_s, {r.name: (r.state.x_m, r.state.y_m) for r in self.robots})
            if due:
                self._replan(due)
                replanned = True
        return StepInfo(self.time_s, self._detect_prev, self.false_alarms - false0,
                        self.collisions - collisions0, replanned, self.done)

    def run(self, max_time_s: float | None = None) -> EpisodeResult:
        """Step until the episode ends (or ``max_time_s`` of simulated time), then report."""
        limit = self.spec.max_time_s if max_time_s is None else min(max_time_s,
                                                                     self.spec.max_time_s)
        while not self.done:
            if self.time_s >= limit - 1e-9:
                self.end_reason = "max-time"
                break
            self.step()
        return self.result()

    # ------------------------------------------------------------------ pieces
    def _blocked_true(self, x_m: float, y_m: float) -> bool:
        """True when the point is off the map or in an occupied cell of the TRUE map."""
        cell = self.spec.true_map.frame.cell_of_point(x_m, y_m)
        return cell is None or bool(self._true_blocking[cell])

    def _sense_and_fuse(self) -> None:
        spec = self.spec
        frame = spec.true_map.frame
        targets = self._target.xy.reshape(1, 2)
        obs: list[Observation] = []
        detected = False
        for robot in self.robots:
            o = robot.sensor.sense(self._true_blocking, frame, robot.state.x_m, robot.state.y_m,
                                   targets, robot.rng, agent=robot.name)
            obs.append(o)
            if o.detected:
                if o.false_alarm:
                    self.false_alarms += 1
                else:
                    detected = True
        self.last_observations = tuple(obs)
        looks = None if self._identity is None else self._identity.sense(
            self.time_s, obs, [o.detected and not o.false_alarm for o in obs])
        fused = self.session.integrate(obs, spec.dt_s if self.steps > 0 else 0.0, looks=looks)
        t_cell = frame.cell_of_point(targets[0, 0], targets[0, 1]) or (-1, -1)
        in_view = False
        for o in obs:  # a cell seen by two robots at once is counted once
            fresh, here = _mark_seen(self._seen, self._region_free, o.cells, *t_cell)
            self._covered += fresh
            in_view |= here
        new_cells = fused.new_obstacle_cells
        if len(new_cells):
            if len(new_cells) > 0.02 * frame.size:
                self._clearance = ClearanceField.from_occupied(frame, self.session.obstacles)
            else:
                self._clearance = self._clearance.with_obstacles(new_cells)
        if fused.found_now:
            self.session.mark_found(self.time_s)
        if in_view:
            self._in_view_steps += 1
        if detected:
            if not self._detect_prev:
                self.detections += 1
                self._detection_times.append(self.time_s)
            if not self.found and self._identity is None and self._extra is None:
                self.found = True
                self.time_to_find_s = self.time_s
        if self._extra is not None and not self.found:
            self._extra.sense(self.time_s, obs)
            if self._extra.goal_met(self._detection_times[0] if self._detection_times else None):
                self.found = True  # several targets: the goal (all | any) is met
                self.time_to_find_s = self.time_s
        if self._identity is not None and self._identity.confirmed is not None and not self.found:
            self.found = True  # with identity scores, found means confirmed
            self.time_to_find_s = self.time_s
        self._detect_prev = detected
        self._in_view_prev = in_view
        if self.time_to_95_s is None and self.coverage >= 0.95:
            self.time_to_95_s = self.time_s

    def planning_view(self) -> PlanningView:
        """What the team knows now, as the planner's input."""
        return self.session.planning_view()

    def _poses(self) -> dict[str, tuple[float, float, float]]:
        return {r.name: (r.state.x_m, r.state.y_m, r.state.theta_rad) for r in self.robots}

    def robot_states(self, release: frozenset[str] = frozenset()) -> list[RobotState]:
        """The robots' poses as the planner sees them (rank order), each with the goal it
        follows (for the planner's goal commitment), except the robots named in ``release``."""
        return self.session.robot_states(self._poses(), [f"{n}:stuck" for n in release])

    def replan(self, reason: str = "external") -> TeamPlan:
        """Replan the team now (outside the automatic triggers) and return the plan."""
        self._replan((reason,))
        assert self.last_plan is not None
        return self.last_plan

    def apply_plan(self, plan: TeamPlan, *, reason: str = "external") -> None:
        """Make the robots follow ``plan`` (e.g. one received from a remote search server).

        Robots missing from the plan keep their current path.
        """
        self._apply(self.session.apply(plan, self.time_s), (reason,), 0.0)

    def _approaching(self, robot: Robot) -> bool:
        """The robot is within ``control.replan_ahead_s`` of top-speed driving of its goal and
        has not asked for the next plan on this path yet: ask now, so that the plan comes
        while it still drives (no stop at a goal)."""
        ahead_s = self.spec.control.replan_ahead_s
        if robot.approach_asked or not robot.has_plan or ahead_s <= 0:
            return False
        remaining = getattr(robot.controller, "remaining_m", None)
        if remaining is None:
            return False
        return float(remaining) <= ahead_s * robot.spec.max_speed_mps

    def _replan(self, reasons: tuple[str, ...]) -> None:
        plan = self.session.plan(self.time_s, self._poses(), reasons)
        self._apply(plan, reasons, self.session.plan_ms[-1])

    def _apply(self, plan: TeamPlan, reasons: tuple[str, ...], ms: float) -> None:
        for robot in self.robots:
            try:
                rp = plan.for_robot(robot.name)
            except KeyError:
                continue
            ok = rp.ok and len(rp.waypoints_xy) > 0
            robot.controller.set_path(np.asarray(rp.waypoints_xy) if ok else np.zeros((0, 2)))
            robot.has_plan = ok
            robot.approach_asked = False
        if self.session.exhausted and self.spec.mode == "one-time" and not self.done:
            self.end_reason = "exhausted"
        if self._record:
            wps = {r.name: np.asarray(plan.for_robot(r.name).waypoints_xy).copy()
                   for r in self.robots if any(p.robot == r.name for p in plan.plans)}
            cands = {p.robot: np.array([c.waypoints_xy[-1] for c in p.candidates
                                        if len(c.waypoints_xy)]).reshape(-1, 2)
                     for p in plan.plans}
            self._h_plans.append(PlanEvent(self.time_s, reasons, wps, cands, ms))
            if len(self._h_plans) > 4000:
                self._h_plans = self._h_plans[::2]

    def _record_step(self) -> None:
        if self.steps % self._curve_every == 0 or self.done:
            self._entropy_curve.append((self.time_s, self.grid_map.total_entropy_bits()))
            self._coverage_curve.append((self.time_s, self.coverage))
        if not self._record:
            return
        if self.steps % self._snap_stride == 0:
            self._h_snaps.append(Snapshot(self.time_s, np.array(
                self.grid_map.to_occupancy_map().occupancy),
                np.asarray(self.belief.probabilities, dtype=np.float32).copy()))
            if len(self._h_snaps) >= self._max_snapshots:
                self._h_snaps = self._h_snaps[::2]
                self._snap_stride *= 2
        if self.steps % self._pose_stride:
            return
        if len(self._h_times) >= MAX_HISTORY_STEPS:
            # memory bound: keep every other recorded step, before and from now on
            for name in ("_h_times", "_h_poses", "_h_target", "_h_view"):
                setattr(self, name, getattr(self, name)[::2])
            self._pose_stride *= 2
        self._h_times.append(self.time_s)
        self._h_poses.append(np.array([[r.state.x_m, r.state.y_m, r.state.theta_rad]
                                       for r in self.robots]))
        self._h_target.append(self._target.xy.copy())
        self._h_view.append(self._in_view_prev)

    def _note_find(self) -> None:
        """Keep the distances driven and the area seen at the first find (the decomposition
        of the time to find is taken there, also in continuous search, which goes on)."""
        if self.found and self._driven_at_find is None:
            self._driven_at_find = (tuple(r.path_length_m for r in self.robots), self._covered)

    def decomposition(self) -> TimeDecomposition:
        """:func:`~teamsearch.sim.metrics.time_decomposition` of the time to find (of
        ``T_95`` in coverage mode; of the episode so far while neither happened)."""
        res2 = self.spec.true_map.frame.resolution_m ** 2
        coverage = self.spec.mode == "coverage"
        bound = self.t_lb_s if coverage else self.t_lb_s / (2.0 * COVERAGE_GOAL)
        if self._driven_at_find is not None and self.time_to_find_s is not None:
            t, (dist, covered) = self.time_to_find_s, self._driven_at_find
        else:
            t = self.time_s
            dist, covered = tuple(r.path_length_m for r in self.robots), self._covered
        return time_decomposition(t, bound, dist, [r.spec.max_speed_mps for r in self.robots],
                                  [r.spec.fov_half_width_m for r in self.robots],
                                  covered * res2)

    # ------------------------------------------------------------------ result
    @property
    def history(self) -> History | None:
        """What has been recorded so far (None unless ``record_history``)."""
        if not self._record:
            return None
        return History(
            agents=tuple(r.name for r in self.robots),
            times_s=np.array(self._h_times),
            poses=np.array(self._h_poses).reshape(-1, len(self.robots), 3),
            target_xy=np.array(self._h_target).reshape(-1, 2),
            in_view=np.array(self._h_view, dtype=bool),
            plans=tuple(self._h_plans),
            snapshots=tuple(self._h_snaps),
            fov_half_width_m=tuple(r.spec.fov_half_width_m for r in self.robots),
        )

    def result(self) -> EpisodeResult:
        """The :class:`EpisodeResult` of the episode so far."""
        if not self._coverage_curve or self._coverage_curve[-1][0] != self.time_s:
            self._entropy_curve.append((self.time_s, self.grid_map.total_entropy_bits()))
            self._coverage_curve.append((self.time_s, self.coverage))
        gaps = np.diff(self._detection_times)
        history = self.history
        recoveries = sum(int(getattr(r.controller, "recoveries", 0)) for r in self.robots)
        return EpisodeResult(
            scenario=self.spec.id,
            planner=str(getattr(self.planner, "name", type(self.planner).__name__)),
            seed=self.seed,
            mode=self.spec.mode,
            found=self.found,
            time_to_find_s=self.time_to_find_s,
            time_to_95_coverage_s=self.time_to_95_s,
            coverage_efficiency=coverage_efficiency(self.t_lb_s, self.time_to_95_s),
            t_lb_s=self.t_lb_s,
            final_coverage=self.coverage,
            collisions=self.collisions,
            robot_contacts=self.robot_contacts,
            false_alarms=self.false_alarms,
            detections=self.detections,
            fraction_in_view=self._in_view_steps / max(1, self.steps + 1),
            mean_time_between_detections_s=float(gaps.mean()) if len(gaps) else None,
            sim_time_s=self.time_s,
            steps=self.steps,
            end_reason=self.end_reason or "running",
            plan_ms=np.array(self.session.plan_ms),
            replans=len(self.session.plan_ms),
            recoveries=recoveries,
            wall_s=time.perf_counter() - self._wall0,
            path_length_m={r.name: r.path_length_m for r in self.robots},
            entropy_curve=np.array(self._entropy_curve).reshape(-1, 2),
            coverage_curve=np.array(self._coverage_curve).reshape(-1, 2),
            config=dict(self.spec.resolved),
            history=history,
            decomposition=self.decomposition(),
            wrong_confirmation=None if self._identity is None
            else self._identity.wrong_confirmation,
            verification_looks=0 if self._identity is None
            else self._identity.verification_looks,
            time_to_find_each_s=None if self._extra is None else (
                self._detection_times[0] if self._detection_times else None,
                *self._extra.found_s),
        )


def run_episode(
    spec: ScenarioSpec | str,
    planner_name: str = "hierarchical",
    seed: int = 0,
    *,
    record_history: bool = False,
    max_time_s: float | None = None,
) -> EpisodeResult:
    """Run one episode from start to end (picklable: use it in process pools and dask).

    Args:
        spec: a :class:`ScenarioSpec`, or a registered scenario id / file / map path.
        planner_name: a registered planner.
        seed: the episode seed.
        record_history: keep the per-step :class:`History`.
        max_time_s: stop earlier than the scenario's ``max_time_s``.
    """
    if isinstance(spec, str):
        from teamsearch.sim.scenarios import resolve_scenario

        spec = resolve_scenario(spec)
    sim = Simulator(spec, planner_name, seed, record_history=record_history)
    return sim.run(max_time_s)

