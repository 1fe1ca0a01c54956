"""The team-search loop shared by the simulator and the ROS nodes.

A :class:`SearchSession` holds what a search knows and decides, and nothing about where its
inputs come from:

- **two layers**: the *map* (free / occupied / unknown: a prebuilt map from map_server or
  slam_toolbox, else what sensing has mapped, as a log-odds grid) and the *searched* layer
  (:class:`~teamsearch.session.layers.SearchedLayer`: where some field of view has looked,
  weighted by the detector's Pd). The planner plans on the map's known obstacles (inflated by
  each robot's radius, unknown cells traversable at a cost) and draws information from what is
  still unsearched: its value grid is ``max(H(m(x)), 1 − s(x))`` bits (occupancy entropy, or
  the chance a target there would still have been missed) and its "where to look" region is
  the map's unknown cells plus the known free cells not yet searched;
- **the target belief** (eqs. 1–2), predicted over each step and corrected with every robot's
  observation, detections weighed by their reported position
  (:meth:`~teamsearch.belief.TargetBelief.update`);
- **replanning events** that cannot storm: the driver reports events (``"<robot>:arrived"``,
  ``"<robot>:stuck"``, ``"team-changed"``, …); the session adds ``"start"``, ``"period"`` and
  ``"<robot>:blocked"`` (the rest of a path passes near an obstacle that was NOT known when the
  path was planned) and replans the team at most once per ``min_replan_interval_s``; the first
  plan waits for the first sensing step; a robot that joins after it (``"<robot>:joined"``)
  is planned at once, once;
- **plan application**: each robot's path and goal (goal commitment), with a guard that no
  path crosses a known wall of the map it was planned on (checked on the dense path);
- **tracking**: in continuous search, once the target is localised (the ``found`` event), and
  for as long as the belief stays concentrated, every robot converges on the mean as the
  paper's robots do, or (``block_escapes``) the robot nearest the mean tracks it and the others
  block its escape routes (:mod:`teamsearch.session.pursuit`).

The simulator (:class:`teamsearch.sim.simulator.Simulator`) feeds it ray-sensor observations
of its true world; the ROS nodes (:mod:`teamsearch.ros.core`) feed it observations cast on the
received map, poses and detections from messages.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from teamsearch.belief import MotionModel, StaticMotion, TargetBelief
from teamsearch.geometry.frame import Frame
from teamsearch.geometry.proximity import any_within
from teamsearch.maps.grid import OccupancyMap
from teamsearch.maps.logodds import OccupancyGridMap
from teamsearch.planning.escape import EscapeGoals
from teamsearch.planning.reparam import densify
from teamsearch.planning.types import (
    Planner,
    PlannerConfig,
    PlanningView,
    RobotPlan,
    RobotSpec,
    RobotState,
    TeamPlan,
)
from teamsearch.sensing import Observation
from teamsearch.session.hidden import BACKSTOP_LOOKS_FACTOR, HiddenCells
from teamsearch.session.layers import (
    SearchedLayer,
    SweepLayer,
    mark_new_obstacles,
    resample_to_frame,
)
from teamsearch.session.pathcheck import dense_path_crosses
from teamsearch.session.pursuit import pursue
from teamsearch.session.replanlimit import ReplanLimiter
from teamsearch.session.tracking import IdentityTracker

__all__ = ["FuseResult", "SearchSession", "SessionConfig", "TargetEstimate", "dense_path_crosses",
           "split_reason"]

RELEASING_EVENTS = ("stuck", "blocked")
"""Events after which a robot is free to give up the goal it was committed to."""


def split_reason(reason: str) -> tuple[str | None, str]:
    """A replanning reason as ``(robot, event)``: ``"<robot>:<event>"`` (``"r1:arrived"``) is
    about one robot; a team-wide one (``"period"``, ``"team-changed"``) has robot None.

    >>> split_reason("r1:blocked"), split_reason("period")
    (('r1', 'blocked'), (None, 'period'))
    """
    if ":" not in reason:
        return None, reason
    return reason.partition(":")[0], reason.rpartition(":")[2]



@dataclass(frozen=True)
class SessionConfig:
    """How a session replans and when it calls the target found.

    Attributes:
        replan_period_s: replan the team at least this often, seconds (> 0; ``inf``: only
            on events).
        min_replan_interval_s: never replan the team more often than this, seconds (≥ 0),
            whatever the events (they wait, they are not lost).
        decay_half_life_s: continuous search: map certainty and the searched layer decay
            with this half-life, seconds; None: no decay.
        found_radius_m: the ``found`` event fires once the belief holds ``found_probability``
            within this radius of its mean, metres (> 0).
        found_probability: see ``found_radius_m``, in (0, 1].
        searched_threshold: a cell counts as searched once ``s(x)`` reaches this, in (0, 1].
        exhausted_rounds: the search is exhausted after this many consecutive team plans in
            which no robot got a path (≥ 1).
        unobservable_looks: a cell next to a known obstacle that this many looks had in their
            field of view without observing it (the inside of a wall, a cell behind a wall
            corner), or any cell missed five times as often, no longer counts as still to
            search (≥ 1; see
            :meth:`~teamsearch.session.layers.SearchedLayer.unobservable`) — the latter
            only once no cell the team can reach sees it (or after ``BACKSTOP_LOOKS_FACTOR``
            times the looks: :class:`~teamsearch.session.hidden.HiddenCells`).
        sweep_floor: planning with a detector weaker than this Pd counts each look as if it
            had this Pd (:class:`~teamsearch.session.layers.SweepLayer`), and sweeps again when
            the sweep is done but the target not found, in (0, 1]; the belief keeps the true
            Pd. With every Pd ≥ it (the default Pd = 1) nothing changes.
        replan_at_once: the kinds of replanning reason (the event after the last ``:``) that
            are served at once, whatever ``min_replan_interval_s``: ``joined`` (a robot with no
            path yet); a decentralised agent adds ``position-changed``
            (:class:`~teamsearch.session.replanlimit.ReplanLimiter`).
        block_escapes: tracking: the robot nearest the mean tracks, the others block the
            escape routes the belief predicted ``escape_horizon_s`` ahead leaks into (> 0 s;
            :mod:`teamsearch.session.pursuit`); False (the default: it measured no better on
            the paper's 25 m world, BENCHMARKS.md): every robot converges on the mean.
    """

    replan_period_s: float = 2.0
    min_replan_interval_s: float = 0.5
    decay_half_life_s: float | None = None
    found_radius_m: float = 1.0
    found_probability: float = 0.9
    searched_threshold: float = 0.5
    exhausted_rounds: int = 3
    unobservable_looks: int = 10
    sweep_floor: float = 0.5
    replan_at_once: frozenset[str] = frozenset({"joined"})
    block_escapes: bool = False
    escape_horizon_s: float = 4.0

    def __post_init__(self) -> None:
        checks = {
            "replan_period_s": self.replan_period_s > 0,
            "min_replan_interval_s": self.min_replan_interval_s >= 0,
            "found_radius_m": self.found_radius_m > 0,
            "found_probability": 0 < self.found_probability <= 1,
            "searched_threshold": 0 < self.searched_threshold <= 1,
            "exhausted_rounds": self.exhausted_rounds >= 1,
            "unobservable_looks": self.unobservable_looks >= 1,
            "sweep_floor": 0 < self.sweep_floor <= 1,
            "escape_horizon_s": self.escape_horizon_s > 0,
            "decay_half_life_s": self.decay_half_life_s is None or self.decay_half_life_s > 0,
        }
        for key, ok in checks.items():
            value = getattr(self, key)
            finite = value is None or math.isfinite(value) or key == "replan_period_s"
            if not ok or not finite:
                raise ValueError(f"SessionConfig.{key}: bad value {value!r}")


@dataclass(frozen=True)
class TargetEstimate:
    """The belief summarised for a detector-less consumer (RViz, a mission manager).

    Attributes:
        mean_xy: the belief's mean position, metres.
        covariance: ``(2, 2)`` covariance of the position, m².
        probability_within_radius: belief mass within ``found_radius_m`` of the mean.
        found: that mass has reached ``found_probability`` (now or before).
    """

    mean_xy: tuple[float, float]
    covariance: NDArray[np.float64]
    probability_within_radius: float
    found: bool


@dataclass(frozen=True)
class FuseResult:
    """What one :meth:`SearchSession.integrate` changed.

    Attributes:
        new_obstacle_cells: ``(K, 2)`` cells observed occupied for the first time.
        detections: observations in this step whose detector fired.
        found_now: the ``found`` event fired in this step.
    """

    new_obstacle_cells: NDArray[np.int64]
    detections: int
    found_now: bool


class _Track:
    """What the session remembers of one robot's plan."""

    def __init__(self, spec: RobotSpec) -> None:
        self.spec = spec
        self.waypoints_xy: NDArray[np.float64] = np.zeros((0, 2))
        self.goal_xy: tuple[float, float] | None = None
        # the obstacles the path was planned with: its epoch's first grid and log (shared, not
        # copied per plan), their count and (epoch, length of the log) then
        self.base_at_plan: NDArray[np.bool_] | None = None
        self.epoch_log_at_plan: list[NDArray[np.int64]] = []
        self.obstacle_count_at_plan = 0
        self.log_at_plan: tuple[int, int] | None = None
        self.plans = 0
        self._dense: tuple[NDArray[np.float64], float, NDArray[np.float64], NDArray[np.int64]]
        self._dense = (self.waypoints_xy, 0.0, self.waypoints_xy, np.zeros(1, np.int64))

    def rest_of_path(self, xy: tuple[float, float], step_m: float) -> NDArray[np.float64]:
        """``densify([xy, w_i, …, w_last], step_m)[1:]`` (``w_i`` after the nearest waypoint;
        empty if none), the same numbers: a segment's samples depend on its ends only."""
        wp = self.waypoints_xy
        i = int(np.argmin(np.hypot(wp[:, 0] - xy[0], wp[:, 1] - xy[1]))) + 1
        if i >= len(wp):
            return np.zeros((0, 2))
        if self._dense[0] is not wp or self._dense[1] != step_m:
            n = np.maximum(1, np.ceil(np.hypot(*np.diff(wp, axis=0).T) / step_m).astype(np.int64))
            self._dense = (wp, step_m, densify(wp, step_m), np.concatenate([[0], np.cumsum(n)]))
        here = np.array(xy, dtype=np.float64)
        n0 = max(1, int(np.ceil(np.hypot(*(wp[i] - here)) / step_m)))
        first = here + (np.arange(1, n0) / n0)[:, None] * (wp[i] - here)
        return np.concatenate([first, self._dense[2][self._dense[3][i]:]])


class SearchSession:
    """Maps, searched layer, target belief and replanning of one team search.

    Args:
        frame: the grid every layer lives on.
        robots: the team's planning specs (names are the keys of every per-robot call).
        planner: the team planner.
        rng: the planner's generator.
        motion: the target motion model the belief assumes.
        config: replanning and found-event settings.
        prior_mask: where the target may be at the start (default: everywhere on the frame).
        known_map: a prebuilt map (map_server / slam_toolbox) on ``frame``; None: the map is
            built by sensing. A later :meth:`set_map` replaces it.
    """

    def __init__(
        self,
        frame: Frame,
        robots: Sequence[RobotSpec],
        planner: Planner,
        rng: np.random.Generator,
        *,
        motion: MotionModel,
        config: SessionConfig | None = None,
        prior_mask: NDArray[np.bool_] | None = None,
        known_map: OccupancyMap | None = None,
    ) -> None:
        self.planner = planner
        self.rng = rng
        self.motion = motion
        self.config = config or SessionConfig()
        self._skip_predict = isinstance(motion, StaticMotion) and motion.sigma_m == 0
        self._tracks = {spec.name: _Track(spec) for spec in robots}
        self._frame = frame
        self.grid_map = OccupancyGridMap(frame)
        self.searched = SearchedLayer(frame)
        self._hidden = self._new_hidden(frame)
        self._sweep: SweepLayer | None = None  # made at the first look weaker than the floor
        self._sweep_restarted = False  # since the last plan that gave some robot a path
        self._prebuilt: OccupancyMap | None = None
        self._sensed_obstacles = np.zeros(frame.shape, dtype=bool)
        self.obstacles = np.zeros(frame.shape, dtype=bool)
        self._obstacle_count = 0
        # Within one epoch obstacles only grow, from its first grid by the sensed cells logged
        # here, so the ones a path did not know are the log's tail; a new map: a new epoch.
        self._obstacle_log: list[NDArray[np.int64]] = []
        self._obstacle_base = self.obstacles.copy()
        self._obstacle_epoch = 0
        if known_map is not None:
            if known_map.frame != frame:
                raise ValueError("known_map is not on the session's frame")
            self._set_prebuilt(known_map)
        prior = np.ones(frame.shape, dtype=bool) if prior_mask is None else prior_mask
        self.belief = TargetBelief.uniform(frame, prior & ~self.obstacles)
        # the people seen, with identity scores (session/tracking.py); set by the driver
        self.identity: IdentityTracker | None = None
        self._sensed = False
        # a robot that joins is planned at once; every other reason waits min_replan_interval_s
        self._limiter = ReplanLimiter(self.config.min_replan_interval_s,
                                      immediate=self.config.replan_at_once)
        self._joined_served: set[str] = set()
        self.last_plan: TeamPlan | None = None
        self.last_escape: EscapeGoals | None = None  # the last tracking plan's blocking cells
        self.plan_ms: list[float] = []
        self._no_plan_rounds = 0
        self.found_s: float | None = None
        self.rejected_paths = 0

    # ------------------------------------------------------------------ layers
    @property
    def frame(self) -> Frame:
        """The grid of every layer."""
        return self._frame

    @property
    def prebuilt_map(self) -> OccupancyMap | None:
        """The prebuilt map the team plans on, or None when the map comes from sensing."""
        return self._prebuilt

    def known_map(self) -> OccupancyMap:
        """The map layer: the prebuilt map, else the sensed map's ternary view."""
        if self._prebuilt is not None:
            return self._prebuilt
        return self.grid_map.to_occupancy_map()

    def _set_prebuilt(self, occupancy_map: OccupancyMap) -> None:
        self._prebuilt = occupancy_map
        self._refresh_obstacles()

    def _refresh_obstacles(self) -> None:
        obstacles = self._sensed_obstacles.copy()
        if self._prebuilt is not None:
            obstacles |= self._prebuilt.occupied_mask
        self.obstacles = obstacles
        self._obstacle_count = int(obstacles.sum())
        self._obstacle_log = []
        self._obstacle_base = obstacles.copy()
        self._obstacle_epoch += 1

    def set_map(self, occupancy_map: OccupancyMap) -> bool:
        """Take a new prebuilt/received map; True when its frame differs from the session's.

        On a new frame (a SLAM map that grew) every layer is carried over: cells seen or
        searched before stay so, belief values are resampled at the new cell centres (cells
        new to the map get the old belief's mean) and renormalised, and a ``map-reframed``
        replan is requested.
        """
        reframed = occupancy_map.frame != self._frame
        if reframed:
            self._reframe(occupancy_map.frame)
            self.request_replan("map-reframed")
        self._set_prebuilt(occupancy_map)
        return reframed

    def _reframe(self, frame: Frame) -> None:
        old = self._frame
        grid = OccupancyGridMap(frame)
        seen = resample_to_frame(self.grid_map.seen_mask(), old, frame, False)
        occ = resample_to_frame(self.grid_map.occupied_mask(), old, frame, False)
        cells = np.argwhere(seen)
        grid.update(cells, occ[cells[:, 0], cells[:, 1]])
        self.grid_map = grid
        self.searched = self.searched.reframed(frame)
        self._hidden = self._new_hidden(frame)
        if self._sweep is not None:
            self._sweep = self._sweep.reframed(frame)
        self._sensed_obstacles = resample_to_frame(self._sensed_obstacles, old, frame, False)
        old_p = self.belief.probabilities
        p = resample_to_frame(old_p, old, frame, float(old_p.mean()))
        self._frame = frame
        self._prebuilt = None
        self._refresh_obstacles()
        p[self.obstacles] = 0.0
        self.belief = (TargetBelief(frame, p) if p.sum() > 0
                       else TargetBelief.uniform(frame, ~self.obstacles))
        for track in self._tracks.values():
            track.base_at_plan = None

    # ------------------------------------------------------------------ sensing
    def integrate(self, observations: Sequence[Observation], dt_s: float, *,
                  mapped: Sequence[Observation] | None = None,
                  looks: Sequence[Observation] | None = None) -> FuseResult:
        """One sensing step: fold every robot's observation into the map, the searched layer
        and the belief (predicted over ``dt_s`` first, eq. 1, then corrected, eq. 2).

        ``mapped``: the part of the observations that updates the sensed map (default: all of
        them), e.g. only the cells a prebuilt map knows.

        ``looks``: the looks the robots' detectors actually made in this step, the only
        evidence the belief is corrected with (default: the observations themselves, as for
        the simulator's detector, which looks at every step). A detector that runs at its own
        rate contributes only its looks (:class:`~teamsearch.session.looks.DetectorLooks`): a
        step in which it reported nothing is no evidence that the target is not in view.

        A found target stays found: in one-time search (no ``decay_half_life_s``), once the
        ``found`` event has fired, looks that saw nothing no longer correct the belief (the
        detections still sharpen it), so a detector that misses the found target, or a view
        that moved past it, cannot erase it; in continuous search every look counts (the
        target may have moved) and the team tracks the belief (:meth:`tracking`).
        """
        empty = np.zeros((0, 2), dtype=np.int64)
        new_cells = empty
        to_map = observations if mapped is None else mapped
        if to_map:
            cells = np.concatenate([o.cells for o in to_map])
            occupied = np.concatenate([o.occupied for o in to_map])
            self.grid_map.update(cells, occupied)
            # A prebuilt map is the authority on walls (a door a SLAM map opens again must
            # not stay shut because somebody once saw it closed): with one, nothing is new.
            if self._prebuilt is None and occupied.any():
                fresh = mark_new_obstacles(self._sensed_obstacles, self.obstacles, cells,
                                           occupied)
                if len(fresh):
                    self._obstacle_count += len(fresh)
                    self._obstacle_log.append(fresh)
                    new_cells = fresh
        if observations:
            self._sensed = True
            self._hidden.note(observations)
        half_life = self.config.decay_half_life_s
        if half_life is not None and dt_s > 0:
            self.grid_map.decay(dt_s, half_life)
            self.searched.decay(dt_s, half_life)
            if self._sweep is not None:
                self._sweep.decay(dt_s, half_life)
        if dt_s > 0 and not self._skip_predict:
            self.belief.predict(dt_s, self.motion, self.obstacles)
        evidence = observations if looks is None else looks
        if self.found_s is not None and half_life is None:
            evidence = [o for o in evidence if o.detected]
        self.belief.update(evidence, self.obstacles)
        floor = self.config.sweep_floor
        if self._sweep is None and any(o.spec.detection_probability < floor
                                       for o in observations):
            self._sweep = SweepLayer(self._frame, floor)
            self._sweep.restart(self.searched)
        self.searched.integrate(observations)
        if self._sweep is not None:
            self._sweep.integrate(observations)
        detections = sum(1 for o in evidence if o.detected)
        found_now = False
        if detections and self.found_s is None:
            found_now = self.estimate().found
        return FuseResult(new_cells if len(new_cells) else empty, detections, found_now)

    @property
    def sensed(self) -> bool:
        """Some observation has been integrated (the first plan waits for it)."""
        return self._sensed

    def mark_found(self, now_s: float) -> None:
        """Record the time of the ``found`` event (the first call wins)."""
        if self.found_s is None:
            self.found_s = now_s

    def estimate(self) -> TargetEstimate:
        """Mean, covariance and concentration of the belief."""
        p = self.belief.probabilities
        xs, ys = self._frame.cell_centers()
        mx, my = self.belief.mean_xy()
        dx, dy = xs - mx, ys - my
        cov = np.array([[(p * dx * dx).sum(), (p * dx * dy).sum()],
                        [(p * dx * dy).sum(), (p * dy * dy).sum()]], dtype=np.float64)
        near = float(p[dx * dx + dy * dy <= self.config.found_radius_m ** 2].sum())
        found = self.found_s is not None or near >= self.config.found_probability
        return TargetEstimate((mx, my), cov, near, found)

    # ------------------------------------------------------------------ planning
    def unsearched_mask(self, known: OccupancyMap | None = None) -> NDArray[np.bool_]:
        """Where the team still has to look: the cells not known to be obstacles whose
        searched probability is below ``searched_threshold`` (unknown cells included: nobody
        looked there), less the cells no look can resolve (``unobservable_looks``)."""
        known = self.known_map() if known is None else known
        return self._unsearched(known, self._unobservable(known))

    def _new_hidden(self, frame: Frame) -> HiddenCells:
        return HiddenCells(frame, BACKSTOP_LOOKS_FACTOR * self.config.unobservable_looks)

    def _unobservable(self, known: OccupancyMap) -> NDArray[np.bool_]:
        near, far = self.searched.unobservable_parts(known.occupied_mask,
                                                     self.config.unobservable_looks)
        return self._hidden.hidden(near, far, self.searched.missed_looks, known,
                                   [t.spec for t in self._tracks.values()])

    def _unsearched(self, known: OccupancyMap, hidden: NDArray[np.bool_]) -> NDArray[np.bool_]:
        layer = self.searched if self._sweep is None else self._sweep
        todo = layer.unsearched_mask(self.config.searched_threshold)
        # a looked-at cell is searched even when the map still calls it unknown (a cell
        # beside a wall that rays both hit and pass keeps a log-odds near 0)
        return np.asarray(todo & ~known.occupied_mask & ~hidden)

    def planning_view(self) -> PlanningView:
        """The planner's frozen input: map layer, value ``max(H, 1 − s)``, belief, unsearched."""
        known = self.known_map()
        hidden = self._unobservable(known)
        unsearched = self._unsearched(known, hidden)
        sweep = self._sweep
        if sweep is not None and not unsearched.any():
            # the sweep is done, the (weak) detector's search is not: sweep again
            sweep.restart(self.searched)
            unsearched = self._unsearched(known, hidden)
        # what the team has looked at is worth nothing more, whatever its occupancy entropy
        # (a cell beside a wall that rays both hit and pass keeps H ≈ 1 bit for ever): the
        # entropy is computed on the unsearched cells only, and the value zeroed elsewhere
        if self._prebuilt is None:
            entropy = self.grid_map.entropy_bits(where=unsearched)
        else:
            entropy = known.unknown_mask.astype(np.float64)
        value = np.maximum(entropy, 1.0 - (self.searched if sweep is None else sweep).probability)
        value[~unsearched] = 0.0
        view = PlanningView(self._frame, known, value,
                            np.asarray(self.belief.probabilities, dtype=np.float64),
                            unsearched=unsearched)
        if self.identity is None:
            return view
        side = 2.0 * max(t.spec.fov_half_width_m for t in self._tracks.values())
        return self.identity.augment(view, (side / self._frame.resolution_m) ** 2)

    def request_replan(self, reason: str) -> None:
        """Report an event (``"<robot>:arrived"``, ``"<robot>:stuck"``, ``"team-changed"``…);
        it is served by the next team plan :meth:`replan_reasons` allows."""
        self._limiter.request(reason)

    @property
    def last_plan_s(self) -> float | None:
        """When the team was last planned (or a planning cycle counted), s; None: never."""
        return self._limiter.last_plan_s

    def admits(self, now_s: float, reasons: Sequence[str]) -> bool:
        """Whether a plan for ``reasons`` (also a driver's own, such as a decentralised
        agent's) may be made at ``now_s``: there is one, and ``min_replan_interval_s`` has
        passed since the last plan or one of them is served at once (``replan_at_once``)."""
        return self._limiter.admits(now_s, reasons)

    def blocked(self, name: str, xy: tuple[float, float]) -> bool:
        """Whether the rest of the robot's path, from its nearest waypoint on, passes within
        half its radius (at least ¾ of a cell) of an obstacle unknown when it was planned."""
        track = self._tracks[name]
        mark = track.log_at_plan
        if track.base_at_plan is None or mark is None or len(track.waypoints_xy) == 0:
            return False
        if self._obstacle_count == track.obstacle_count_at_plan:
            return False
        if mark[0] == self._obstacle_epoch:
            tail = self._obstacle_log[mark[1]:]
            new = np.concatenate(tail) if tail else np.zeros((0, 2), np.int64)
        else:  # planned in an earlier epoch: the obstacles then, from that epoch's log
            at_plan = track.base_at_plan.copy()
            logged = track.epoch_log_at_plan[:mark[1]]
            if logged:
                cells = np.concatenate(logged)
                at_plan[cells[:, 0], cells[:, 1]] = True
            new = np.argwhere(self.obstacles & ~at_plan)
        if len(new) == 0:
            return False
        res = self._frame.resolution_m
        pts = track.rest_of_path(xy, 0.5 * res)
        if len(pts) == 0:
            return False
        centres = self._frame.cell_to_world(new)
        reach = max(0.5 * track.spec.radius_m, 0.75 * res)
        return any_within(pts, centres, reach)

    def replan_reasons(self, now_s: float, robots_xy: Mapping[str, tuple[float, float]]
                       ) -> tuple[str, ...]:
        """Why the team should be replanned now (empty: not now).

        ``start`` (never planned; waits for the first sensing step), ``<robot>:joined`` (a
        robot in ``robots_xy`` that no plan has included yet), ``period``, the events
        reported with :meth:`request_replan`, and ``<robot>:blocked`` for the robots in
        ``robots_xy`` whose path is blocked (:meth:`blocked`). Reasons that arrive within
        ``min_replan_interval_s`` of the last plan wait (they are reported again later),
        unless one of them is of a kind in ``replan_at_once`` (``joined``): then they are all
        served at once.
        """
        if not self._sensed or not robots_xy:
            return ()
        reasons = list(self._limiter.pending)
        if self.last_plan_s is None:
            return ("start", *reasons)
        # A robot no team plan has included yet (it joined after the first) gets one at
        # once: once per robot, even if that plan fails, so it cannot storm, and a clock held
        # until every robot has a path (``ros sim --wait-for-plans``) is never waited on.
        # (Decentralised agents apply no team plans: they rate-limit their own plans.)
        new = [] if self.last_plan is None else [
            n for n in robots_xy if n in self._tracks and self._tracks[n].plans == 0
            and n not in self._joined_served]
        self._joined_served.update(new)
        joined = [f"{n}:joined" for n in new]
        since = now_s - self.last_plan_s
        if not self._limiter.ready(now_s):
            waiting = (*joined, *reasons)
            return waiting if self._limiter.serves_at_once(waiting) else ()
        reasons[:0] = joined
        if since >= self.config.replan_period_s - 1e-9:
            reasons.append("period")
        reasons.extend(f"{name}:blocked" for name, xy in robots_xy.items()
                       if name in self._tracks and self.blocked(name, xy))
        return tuple(reasons)

    def robot_states(self, poses: Mapping[str, tuple[float, float, float]],
                     reasons: Sequence[str] = ()) -> list[RobotState]:
        """The planner's states of the robots in ``poses``, each with the goal it follows
        (goal commitment), except robots released by a ``stuck``/``blocked`` reason."""
        release = {robot for robot, event in map(split_reason, reasons)
                   if robot is not None and event in RELEASING_EVENTS}
        return [RobotState(self._tracks[n].spec, x, y, th,
                           None if n in release else self._tracks[n].goal_xy)
                for n, (x, y, th) in poses.items()]

    def plan(self, now_s: float, poses: Mapping[str, tuple[float, float, float]],
             reasons: Sequence[str] = ("external",)) -> TeamPlan:
        """Plan the robots in ``poses`` (name → ``(x, y, θ)``) and apply the plan."""
        view = self.planning_view()
        t0 = time.perf_counter()
        states = self.robot_states(poses, reasons)
        plan = self.planner.plan(view, states, self.rng)
        if self.tracking():
            config = getattr(self.planner, "config", None)
            plan, self.last_escape = pursue(
                view, states, plan, self.belief, self.motion,
                config if isinstance(config, PlannerConfig) else PlannerConfig(),
                block_escapes=self.config.block_escapes, horizon_s=self.config.escape_horizon_s)
        self.plan_ms.append((time.perf_counter() - t0) * 1000.0)
        return self.apply(plan, now_s, view.known)

    def tracking(self) -> bool:
        """Continuous search (``decay_half_life_s`` set) with the target localised: the
        ``found`` event has fired and the belief still holds ``found_probability / 2``
        within ``found_radius_m`` of its mean. The team then tracks the target."""
        if self.config.decay_half_life_s is None or self.found_s is None:
            return False
        return self.estimate().probability_within_radius >= 0.5 * self.config.found_probability

    def checked(self, plan: RobotPlan, known: OccupancyMap) -> RobotPlan:
        """``plan``, or ``no-plan`` when its dense path crosses a known wall of ``known`` (the
        map it was planned on; counted in ``rejected_paths``)."""
        if plan.ok and dense_path_crosses(plan.waypoints_xy, known.occupied_mask, self._frame):
            self.rejected_paths += 1
            return RobotPlan(plan.robot, "no-plan", "path crosses a known wall",
                             candidates=plan.candidates)
        return plan

    def apply(self, plan: TeamPlan, now_s: float, known: OccupancyMap | None = None) -> TeamPlan:
        """Make ``plan`` the team's current plan (also for a plan computed elsewhere).

        Every path is checked on its dense samples against the known walls of the map it was
        planned on (``known``, default the current map layer); a path that crosses one is
        replaced by ``no-plan`` (counted in ``rejected_paths``). Robots missing from the plan
        keep their path. Returns the plan as applied.
        """
        known = self.known_map() if known is None else known
        plan = replace(plan, plans=tuple(self.checked(rp, known) for rp in plan.plans))
        for rp in plan.plans:
            track = self._tracks.get(rp.robot)
            if track is None:
                continue
            track.waypoints_xy = np.asarray(rp.waypoints_xy, dtype=np.float64).reshape(-1, 2)
            track.goal_xy = rp.goal_xy if rp.ok else None
            self._note_obstacles_at_plan(track)
            track.plans += 1
        any_ok = any(rp.ok and len(rp.waypoints_xy) for rp in plan.plans)
        if not any_ok and self._sweep is not None and not self._sweep_restarted:
            # nothing reachable is left to sweep (what is left lies out of reach), but a weak
            # detector's search is not over: sweep again before calling the search exhausted
            self._sweep.restart(self.searched)
            self._sweep_restarted = True
        else:
            self._sweep_restarted = not any_ok and self._sweep_restarted
            self._no_plan_rounds = 0 if any_ok else self._no_plan_rounds + 1
        self.last_plan = plan
        self._limiter.planned(now_s)
        return plan

    def mark_planned(self, now_s: float) -> None:
        """Count a planning cycle at ``now_s`` that produced no plan to apply (a failed plan,
        or a decentralised agent's own): its events are spent and the rate limit restarts."""
        self._limiter.planned(now_s)

    @property
    def exhausted(self) -> bool:
        """``exhausted_rounds`` consecutive team plans gave no robot a path."""
        return self._no_plan_rounds >= self.config.exhausted_rounds

    def goal_of(self, name: str) -> tuple[float, float] | None:
        """The goal the robot currently follows."""
        return self._tracks[name].goal_xy

    def waypoints_of(self, name: str) -> NDArray[np.float64]:
        """The path the robot currently follows."""
        return self._tracks[name].waypoints_xy

    def plans_of(self, name: str) -> int:
        """How many team plans have included the robot."""
        return self._tracks[name].plans

    def set_path(self, name: str, waypoints_xy: NDArray[np.float64]) -> None:
        """Record a path the robot follows that this session did not plan (a decentralised
        agent's own plan), for the blocked and goal events."""
        track = self._tracks[name]
        track.waypoints_xy = np.asarray(waypoints_xy, dtype=np.float64).reshape(-1, 2)
        track.goal_xy = ((float(track.waypoints_xy[-1, 0]), float(track.waypoints_xy[-1, 1]))
                         if len(track.waypoints_xy) else None)
        self._note_obstacles_at_plan(track)

    def _note_obstacles_at_plan(self, track: _Track) -> None:
        """Remember the obstacles the track's new path was planned with (for :meth:`blocked`)."""
        track.base_at_plan = self._obstacle_base
        track.epoch_log_at_plan = self._obstacle_log
        track.obstacle_count_at_plan = self._obstacle_count
        track.log_at_plan = (self._obstacle_epoch, len(self._obstacle_log))
