"""The resolved scenario: frozen specs the simulator, the benchmarks and the ROS nodes read.

:func:`teamsearch.sim.loading.scenario_from_dict` builds a :class:`ScenarioSpec` from a file
validated against :mod:`teamsearch.sim.schema`; nothing in it is a dict left to interpret.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from teamsearch.control.dwa import DWAConfig
from teamsearch.errors import InputError
from teamsearch.maps.grid import OccupancyMap
from teamsearch.planning.region import SearchRegion, search_region
from teamsearch.planning.types import PlannerConfig

__all__ = [
    "AGENT_DEFAULTS",
    "AgentSpec",
    "ControlSpec",
    "MotionSpec",
    "ScenarioSpec",
    "SearchSpec",
    "StartSpec",
    "TargetSpec",
    "WorldRef",
    "agent_footprints",
]


AGENT_DEFAULTS: Mapping[str, float] = {
    "max_speed_mps": 1.0,
    "max_yaw_rate_rps": 1.5,
    "max_accel_mps2": 1.0,
    "max_yaw_accel_rps2": 3.0,
    "radius_m": 0.2,
    "fov_half_width_m": 2.0,
    "range_m": 3.0,
    "detection_probability": 0.95,
    "false_alarm_probability": 0.0,
    "detection_sigma_m": 0.5,
}
"""Robot defaults: 1 m/s, 1.5 rad/s, 1 m/s², 3 rad/s², 0.2 m radius, 2 m FOV half-width, 3 m
range, P_d = 0.95, P_fa = 0, detections reported with 0.5 m of position noise."""


@dataclass(frozen=True)
class AgentSpec:
    """One robot, resolved.

    Attributes:
        name: unique name.
        rank: place in the hierarchy, 1 = leader (unique, 1..N).
        start_xy_m: start position, or None for a random reachable free cell.
        start_theta_rad: start heading, or None for random.
        max_speed_mps, max_yaw_rate_rps, max_accel_mps2, max_yaw_accel_rps2: limits.
        radius_m: disc radius, m.
        fov_half_width_m: half side of the square field of view, m.
        range_m: Euclidean sensing range, m.
        detection_probability: P(detect | target in view).
        false_alarm_probability: P(report a detection | target not in view), per step.
        detection_sigma_m: standard deviation of the reported detection position, m.
    """

    name: str
    rank: int
    start_xy_m: tuple[float, float] | None
    start_theta_rad: float | None
    max_speed_mps: float
    max_yaw_rate_rps: float
    max_accel_mps2: float
    max_yaw_accel_rps2: float
    radius_m: float
    fov_half_width_m: float
    range_m: float
    detection_probability: float
    false_alarm_probability: float
    detection_sigma_m: float


@dataclass(frozen=True)
class SearchSpec:
    """The search session's settings (see :class:`teamsearch.session.SessionConfig`).

    Attributes:
        known_map: the team starts with the true map as a prebuilt map (map_server style),
            so only the searched layer tells it where to look; False: it maps as it goes.
        min_replan_interval_s: the team is replanned at most this often, s.
        found_radius_m, found_probability: the belief's ``found`` event.
        confirm_probability: with identity scores (a crowd), the find is the first track
            whose posterior of being the target reaches this (:mod:`teamsearch.sim.crowd`).
        confirm_score: None, or the detector-triggered baseline: the find is the first
            report whose identity score reaches this (no tracks weighed).
        block_escapes: continuous search, tracking: the robot nearest the target tracks it,
            the others block its escape routes; False (the default): all converge on it.
    """

    known_map: bool = False
    min_replan_interval_s: float = 0.5
    found_radius_m: float = 1.0
    found_probability: float = 0.9
    confirm_probability: float = 0.998
    confirm_score: float | None = None
    block_escapes: bool = False


@dataclass(frozen=True)
class TargetSpec:
    """The true target: motion, start (None = random) and speed; an ``evasive`` target sees
    robots within ``view_range_m`` (line of sight on the true map)."""

    motion: Literal["static", "constant-velocity", "random-waypoints", "evasive"]
    start_xy_m: tuple[float, float] | None
    speed_mps: float
    heading_rad: float | None
    min_start_distance_m: float | None
    view_range_m: float = 5.0
    score_mean: float | None = None
    score_sigma: float = 0.15


@dataclass(frozen=True)
class CrowdSpec:
    """Look-alikes (:mod:`teamsearch.sim.crowd`): how many, how they move, their scores."""

    count: int = 0
    motion: Literal["static", "random-waypoints", "constant-velocity"] = "static"
    speed_mps: float = 0.3
    look_alike_mean: float = 0.5
    look_alike_sigma: float = 0.15


@dataclass(frozen=True)
class StartSpec:
    """How the team starts (the scenario's ``start`` key).

    Attributes:
        mode: ``random`` (each robot at its own random start, or its ``start_xy_m``) or
            ``entry`` (the team together at one entry point, as real teams are deployed).
        entry_xy_m: the entry point, or None for one drawn from the episode seed.
        gap_m: in ``entry`` mode, the free gap between two robots' discs, m.
        min_target_distance_m: in ``entry`` mode, the least distance of a random target from
            the entry point, m (when the world has no such cell: the farther half of it).
    """

    mode: Literal["random", "entry"] = "random"
    entry_xy_m: tuple[float, float] | None = None
    gap_m: float = 0.1
    min_target_distance_m: float = 5.0


@dataclass(frozen=True)
class MotionSpec:
    """The robots' assumed target motion model (see :mod:`teamsearch.belief`)."""

    model: Literal["static", "constant-velocity", "random-walk"]
    sigma_m: float = 0.0
    vx_mps: float = 0.0
    vy_mps: float = 0.0
    speed_sigma_mps: float = 0.3


@dataclass(frozen=True)
class ControlSpec:
    """DWA tuning shared by the robots (limits come from each :class:`AgentSpec`).

    ``replan_ahead_s``: a robot asks for its next plan when the path it follows has this
    long left at its top speed (``<robot>:approaching``), so that the plan comes while it still
    drives; 0 asks only on arrival (the robot brakes at its goal and waits for the plan).
    1 s by default: with a 20 s horizon it needs 0.95× the time of asking on arrival on the
    tune half of ``quality-v1`` (BENCHMARKS.md, planner-quality).
    """

    predict_time_s: float = DWAConfig.predict_time_s
    v_samples: int = DWAConfig.v_samples
    omega_samples: int = DWAConfig.omega_samples
    heading_weight: float = DWAConfig.heading_weight
    clearance_weight: float = DWAConfig.clearance_weight
    speed_weight: float = DWAConfig.speed_weight
    progress_weight: float = DWAConfig.progress_weight
    safety_margin_m: float = DWAConfig.safety_margin_m
    lookahead_m: float = 1.0
    goal_tolerance_m: float = 0.3
    replan_ahead_s: float = 1.0
    predict_others: bool = DWAConfig.predict_others


@dataclass(frozen=True)
class WorldRef:
    """How the world was obtained, for the resolved configuration."""

    kind: Literal["builtin", "map", "data_map", "inline"]
    name: str


@dataclass(frozen=True)
class ScenarioSpec:
    """A validated scenario; everything the simulator needs, nothing left as a dict.

    Attributes:
        id: scenario id (registry id, or the file stem).
        source: the file it came from (for messages).
        description: one line.
        world: where the true map came from.
        true_map: the TRUE world (unknown cells turned into walls unless told otherwise).
        search_mask: cells where the target may be (the prior's support), bool ``[row, col]``.
        agents: robots in rank order.
        target: the true target (with ``targets:``, the first of them).
        extra_targets: the other targets of ``targets:`` (:mod:`teamsearch.sim.targets`).
        goal: with several targets, the episode's find is ``all`` of them or ``any``.
        belief_motion: the robots' assumed target motion.
        prior: ``unknown`` (uniform over the whole frame) or ``free-and-unknown`` (uniform
            over the cells the given map does not mark occupied).
        mode: ``one-time`` or ``continuous``.
        max_time_s, dt_s, replan_period_s: timing, s.
        decay_half_life_s: continuous mode's map-certainty half-life, s (None: no decay).
        planner: the planner configuration.
        control: DWA tuning.
        resolved: the JSON-ready resolved configuration (written beside results).
        search: the search session's settings.
    """

    id: str
    source: str
    description: str
    world: WorldRef
    true_map: OccupancyMap
    search_mask: NDArray[np.bool_] = field(repr=False)
    agents: tuple[AgentSpec, ...]
    target: TargetSpec
    belief_motion: MotionSpec
    prior: Literal["unknown", "free-and-unknown"]
    mode: Literal["one-time", "continuous", "coverage"]
    max_time_s: float
    dt_s: float
    replan_period_s: float
    decay_half_life_s: float | None
    planner: PlannerConfig
    control: ControlSpec
    resolved: Mapping[str, Any] = field(repr=False, compare=False)
    search: SearchSpec = SearchSpec()
    start: StartSpec = StartSpec()
    crowd: CrowdSpec = CrowdSpec()
    extra_targets: tuple[TargetSpec, ...] = ()
    goal: Literal["all", "any"] = "all"

    @property
    def identity_search(self) -> bool:
        """People are told apart by identity scores (a crowd, or a target score model)."""
        return self.crowd.count > 0 or self.target.score_mean is not None

    @property
    def reachable_free_area_m2(self) -> float:
        """Area of the free region the robots can see (the coverage denominator), m²."""
        return float(self.search_region().visible.sum()) * self.true_map.frame.resolution_m**2

    def agents_start_cell_hint(self) -> tuple[int, int] | None:
        """Cell of the fixed entry point or of the first explicit start, if any (selects the
        connected region)."""
        if self.start.entry_xy_m is not None:
            return self.true_map.frame.point_to_cell(*self.start.entry_xy_m)
        for a in self.agents:
            if a.start_xy_m is not None:
                return self.true_map.frame.point_to_cell(*a.start_xy_m)
        return None

    def search_region(self) -> SearchRegion:
        """:func:`~teamsearch.planning.region.search_region` of this scenario (its robots,
        control margin and planner)."""
        return search_region(
            self.true_map, *agent_footprints(self.agents), self.agents_start_cell_hint(),
            safety_margin_m=self.control.safety_margin_m,
            inflation_radius_m=self.planner.inflation_radius_m,
            frame_is_wall=self.planner.frame_is_wall,
        )

    def with_overrides(self, **changes: Any) -> ScenarioSpec:
        """A copy with some fields replaced (e.g. ``max_time_s``), the resolved configuration
        updated to match (the new values are the caller's responsibility: not re-validated).

        Raises:
            TypeError: a name that is not a field.
        """
        resolved = dict(self.resolved)
        for key, value in changes.items():
            if key in resolved and isinstance(value, float | int | str | bool | type(None)):
                resolved[key] = value
        return dataclasses.replace(self, **changes, resolved=resolved)

    def with_mode(self, mode: Literal["one-time", "continuous", "coverage"]) -> ScenarioSpec:
        """A copy searching in ``mode`` (the CLI's ``--mode``); ``continuous`` gets the
        default 30 s map-certainty half-life when the scenario has none.

        Raises:
            InputError: an unknown mode (source ``--mode``).
        """
        if mode not in ("one-time", "continuous", "coverage"):
            raise InputError("--mode", f"expected one-time, continuous or coverage, got {mode!r}")
        decay = (self.decay_half_life_s or 30.0) if mode == "continuous" else None
        return self.with_overrides(mode=mode, decay_half_life_s=decay)

    def with_start_mode(self, mode: Literal["random", "entry"]) -> ScenarioSpec:
        """A copy whose team starts in ``mode`` (the CLI's ``--start``): every robot's fixed
        start is dropped (``entry`` places the whole team; ``random`` draws each robot's),
        a fixed entry point is kept in ``entry`` mode.

        Raises:
            InputError: an unknown mode (source ``--start``).
        """
        if mode not in ("random", "entry"):
            raise InputError("--start", f"expected 'entry' or 'random', got {mode!r}")
        start = dataclasses.replace(self.start, mode=mode,
                                    entry_xy_m=self.start.entry_xy_m if mode == "entry"
                                    else None)
        agents = tuple(dataclasses.replace(a, start_xy_m=None) for a in self.agents)
        resolved = dict(self.resolved)
        resolved["start"] = _jsonable(dict(start.__dict__))
        resolved["agents"] = [_jsonable(a.__dict__) for a in agents]
        return dataclasses.replace(self, start=start, agents=agents, resolved=resolved)


def agent_footprints(
    agents: Sequence[AgentSpec],
) -> tuple[tuple[float, ...], tuple[tuple[float, float], ...]]:
    """``(radii_m, sensors_m)`` of the robots for :mod:`teamsearch.planning.region`: each
    disc radius and each ``(fov_half_width_m, range_m)``, metres, in the given order.

    >>> a = AgentSpec("a", 1, None, None, 1.0, 1.5, 1.0, 3.0, 0.2, 2.0, 3.0, 0.95, 0.0, 0.5)
    >>> agent_footprints([a])
    ((0.2,), ((2.0, 3.0),))
    """
    return (tuple(a.radius_m for a in agents),
            tuple((a.fov_half_width_m, a.range_m) for a in agents))


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, float | int | str | bool) or obj is None:
        return obj
    if isinstance(obj, np.generic):
        return obj.item()
    return str(obj)
