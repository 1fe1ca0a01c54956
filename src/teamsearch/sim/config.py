"""Scenario files: the YAML a user writes, validated once into frozen objects.

A scenario names a world (a builtin map, a map file, a map in the shared data folder, or an
inline boundary with rectangular obstacles), the robots, the target and how the search runs::

    world: {builtin: paper-13m}
    agents_count: 3              # or `agents: [{name: a1, max_speed_mps: 1.0, ...}, ...]`
    target: {motion: static, start_xy_m: random}
    mode: one-time
    max_time_s: 300

Every key is checked (pydantic v2, ``extra="forbid"``, strict types); any problem raises
:class:`~teamsearch.errors.InputError` naming the file, the key path (``agents[1].max_speed_mps``)
and the reason. Geometry is checked too: explicit starts must lie in free cells the robot's disc
fits in, every start and the target must be in one connected free region.

Defaults of a robot (used by ``agents_count`` and for keys an agent leaves out) follow the
paper's simulations: 1 m/s, a 2 m field-of-view half-width, 3 m range, 0.2 m radius.

Every key, with its default (units in the names; ``random`` = drawn from the run's seed among
reachable free cells)::

    id: my-search-v1             # default: the file name
    description: ""
    world:                       # exactly one of builtin | map | data_map | boundary
      builtin: paper-13m         # paper-13m, paper-25m, paper-35m, apartment-20x10
      map: maps/lab.yaml         # ROS map YAML, Moving AI .map, image, world YAML; relative
                                 #   to this file
      data_map: rosmaps/lse_arena/lse_arena.yaml   # relative to ../shared/data
      boundary: {x_min_m: 0, y_min_m: 0, x_max_m: 13, y_max_m: 13}
      obstacles: [{x_min_m: 4, y_min_m: 0, x_max_m: 4.5, y_max_m: 6}]
      unknown_as_occupied: true  # unknown cells of the map are walls of the true world
      crop_to_known: true        # drop unknown padding around a SLAM map
      crop: {x_min_m: 0, y_min_m: 0, x_max_m: 33, y_max_m: 33}   # keep this window of a
                                 #   map file (metres, in the map's frame), e.g. part of a
                                 #   large Moving AI map
    resolution_m: null           # cell side: inline worlds (default 0.1), images, Moving AI
                                 #   cells; a whole multiple of a map file's to downsample it
    agents:                      # or `agents_count: N` (+ `agent_defaults: {...}`)
      - {name: robot1, rank: 1, start_xy_m: random, start_theta_rad: random,
         max_speed_mps: 1.0, max_yaw_rate_rps: 1.5, max_accel_mps2: 1.0,
         max_yaw_accel_rps2: 3.0, radius_m: 0.2, fov_half_width_m: 2.0, range_m: 3.0,
         detection_probability: 0.95, false_alarm_probability: 0.0}
    target: {motion: static, start_xy_m: random, speed_mps: 0.3, heading_rad: random,
             min_start_distance_m: null}   # motion: static | constant-velocity |
                                           #   random-waypoints; random starts out of view
    start: {mode: random, entry_xy_m: random, gap_m: 0.1, min_target_distance_m: 5.0}
                                 # mode random: each robot at its own random start (or its
                                 #   start_xy_m); mode entry: the whole team together at one
                                 #   entry point (seeded, or entry_xy_m), discs gap_m apart,
                                 #   the target at least min_target_distance_m from the entry
                                 #   when the world allows
    belief_motion: null          # the robots' ASSUMED model: {model: static |
                                 #   constant-velocity | random-walk, sigma_m, vx_mps, vy_mps,
                                 #   speed_sigma_mps}; default static (random walk if moving)
    prior: free-and-unknown      # or unknown (uniform over every cell)
    mode: one-time               # or continuous, or coverage (no target: run until 95 % of
                                 #   the reachable free area was seen, or max_time_s)
    max_time_s: 300
    dt_s: 0.1
    replan_period_s: 2.0
    decay_half_life_s: null      # continuous only; default 30
    planner: {}                  # PlannerConfig fields: objective, horizon_s, ...
    control: {predict_time_s: 1.5, v_samples: 7, omega_samples: 15, heading_weight: 0.4,
              clearance_weight: 0.2, speed_weight: 0.2, progress_weight: 0.6,
              safety_margin_m: 0.05, lookahead_m: 1.0, goal_tolerance_m: 0.3}
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)
from scipy import ndimage

from teamsearch.control.dwa import DWAConfig
from teamsearch.errors import InputError, TeamsearchError
from teamsearch.fileio import parse_yaml, read_text
from teamsearch.maps.grid import OccupancyMap
from teamsearch.maps.world import Rect
from teamsearch.planning.types import PlannerConfig
from teamsearch.validation import input_error_from_validation

__all__ = [
    "AGENT_DEFAULTS",
    "AgentSpec",
    "ControlSpec",
    "MotionSpec",
    "ScenarioSpec",
    "SearchRegion",
    "SearchSpec",
    "StartSpec",
    "TargetSpec",
    "WorldRef",
    "data_dir",
    "load_scenario",
    "planning_footprint_m",
    "reachable_region",
    "scenario_from_dict",
    "scenario_from_map",
    "search_region",
]

DATA_ENV = "TEAMSEARCH_DATA"
"""Environment variable overriding the shared data folder (default ``<repo>/../shared/data``)."""


# ============================================================================ the file schema
class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class WorldModel(_Strict):
    """Where the true world comes from: exactly one of builtin, map, data_map, boundary."""

    builtin: str | None = None
    map: str | None = Field(default=None, description="map file, relative to the scenario file")
    data_map: str | None = Field(default=None, description="map file in the shared data folder")
    boundary: Rect | None = None
    obstacles: list[Rect] = Field(default_factory=list)
    unknown_as_occupied: bool = True
    crop_to_known: bool = True
    crop: Rect | None = None

    @model_validator(mode="after")
    def _one_source(self) -> WorldModel:
        given = [k for k in ("builtin", "map", "data_map", "boundary") if getattr(self, k)]
        if len(given) != 1:
            raise ValueError(
                f"give exactly one of builtin, map, data_map, boundary (got {given or 'none'})"
            )
        if self.obstacles and self.boundary is None:
            raise ValueError("obstacles need an inline boundary")
        if self.crop is not None and self.boundary is not None:
            raise ValueError("crop applies to a map file (an inline world sets its boundary)")
        return self


def _check_xy(value: list[float] | str) -> list[float] | str:
    if isinstance(value, str):
        if value != "random":
            raise ValueError(f"must be [x, y] in metres or 'random', got {value!r}")
    elif len(value) != 2 or not all(math.isfinite(v) for v in value):
        raise ValueError(f"must be [x, y] in metres or 'random', got {value}")
    return value


class AgentDefaultsModel(_Strict):
    """Any robot key, applied to every agent that leaves it out."""

    max_speed_mps: float | None = Field(default=None, gt=0, le=20)
    max_yaw_rate_rps: float | None = Field(default=None, gt=0, le=20)
    max_accel_mps2: float | None = Field(default=None, gt=0, le=50)
    max_yaw_accel_rps2: float | None = Field(default=None, gt=0, le=100)
    radius_m: float | None = Field(default=None, ge=0, le=5)
    fov_half_width_m: float | None = Field(default=None, gt=0, le=100)
    range_m: float | None = Field(default=None, gt=0, le=200)
    detection_probability: float | None = Field(default=None, gt=0, le=1)
    false_alarm_probability: float | None = Field(default=None, ge=0, lt=1)
    detection_sigma_m: float | None = Field(default=None, gt=0, le=100)


class AgentModel(AgentDefaultsModel):
    """One robot."""

    name: str | None = Field(default=None, min_length=1, max_length=64)
    rank: int | None = Field(default=None, ge=1)
    start_xy_m: list[float] | str = "random"
    start_theta_rad: float | Literal["random"] = "random"

    _xy = field_validator("start_xy_m")(lambda v: _check_xy(v))


class TargetModel(_Strict):
    """The true target."""

    motion: Literal["static", "constant-velocity", "random-waypoints"] = "static"
    start_xy_m: list[float] | str = "random"
    speed_mps: float = Field(default=0.3, ge=0, le=20)
    heading_rad: float | Literal["random"] = "random"
    min_start_distance_m: float | None = Field(default=None, ge=0)

    _xy = field_validator("start_xy_m")(lambda v: _check_xy(v))


class StartModel(_Strict):
    """How the team starts: each robot on its own (``random``) or together (``entry``)."""

    mode: Literal["random", "entry"] = "random"
    entry_xy_m: list[float] | str = "random"
    gap_m: float = Field(default=0.1, ge=0, le=5)
    min_target_distance_m: float = Field(default=5.0, ge=0)

    _xy = field_validator("entry_xy_m")(lambda v: _check_xy(v))

    @model_validator(mode="after")
    def _entry_only(self) -> StartModel:
        if self.mode == "random" and self.entry_xy_m != "random":
            raise ValueError("entry_xy_m applies to mode: entry only")
        return self


class BeliefMotionModel(_Strict):
    """The motion model the robots ASSUME for the target (may differ from the truth)."""

    model: Literal["static", "constant-velocity", "random-walk"] = "static"
    sigma_m: float = Field(default=0.0, ge=0)
    vx_mps: float = 0.0
    vy_mps: float = 0.0
    speed_sigma_mps: float = Field(default=0.3, ge=0)


class ControlModel(_Strict):
    """DWA tuning shared by all robots."""

    predict_time_s: float = Field(default=1.5, gt=0, le=20)
    v_samples: int = Field(default=7, ge=2, le=101)
    omega_samples: int = Field(default=15, ge=3, le=201)
    heading_weight: float = Field(default=0.4, ge=0)
    clearance_weight: float = Field(default=0.2, ge=0)
    speed_weight: float = Field(default=0.2, ge=0)
    progress_weight: float = Field(default=0.6, ge=0)
    safety_margin_m: float = Field(default=0.05, ge=0)
    lookahead_m: float = Field(default=1.0, gt=0)
    goal_tolerance_m: float = Field(default=0.3, gt=0)


class SearchModel(_Strict):
    """The search session's settings (shared with the ROS nodes)."""

    known_map: bool = False
    min_replan_interval_s: float = Field(default=0.5, ge=0, le=1e4)
    found_radius_m: float = Field(default=1.0, gt=0, le=1e4)
    found_probability: float = Field(default=0.9, gt=0, le=1)


class ScenarioModel(_Strict):
    """The whole scenario file."""

    id: str | None = Field(default=None, min_length=1, max_length=100)
    description: str = ""
    world: WorldModel
    resolution_m: float | None = Field(default=None, gt=0, le=10)
    agents: list[AgentModel] | None = Field(default=None, min_length=1, max_length=100)
    agents_count: int | None = Field(default=None, ge=1, le=100)
    agent_defaults: AgentDefaultsModel = Field(default_factory=AgentDefaultsModel)
    target: TargetModel = Field(default_factory=TargetModel)
    start: StartModel = Field(default_factory=StartModel)
    belief_motion: BeliefMotionModel | None = None
    prior: Literal["unknown", "free-and-unknown"] = "free-and-unknown"
    mode: Literal["one-time", "continuous", "coverage"] = "one-time"
    max_time_s: float = Field(default=300.0, gt=0, le=1e6)
    dt_s: float = Field(default=0.1, gt=0, le=5)
    replan_period_s: float = Field(default=2.0, gt=0)
    decay_half_life_s: float | None = Field(default=None, gt=0)
    planner: dict[str, Any] = Field(default_factory=dict)
    control: ControlModel = Field(default_factory=ControlModel)
    search: SearchModel = Field(default_factory=SearchModel)

    @model_validator(mode="after")
    def _agents(self) -> ScenarioModel:
        if (self.agents is None) == (self.agents_count is None):
            raise ValueError("give exactly one of agents (a list) and agents_count (a number)")
        if self.mode != "continuous" and self.decay_half_life_s is not None:
            raise ValueError("decay_half_life_s applies to mode: continuous only")
        if self.start.mode == "entry":
            fixed = [i for i, a in enumerate(self.agents or []) if a.start_xy_m != "random"]
            if fixed:
                raise ValueError(f"start.mode entry places every robot; agents[{fixed[0]}] "
                                 "must leave start_xy_m random")
        return self


# ============================================================================ resolved objects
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
    """

    known_map: bool = False
    min_replan_interval_s: float = 0.5
    found_radius_m: float = 1.0
    found_probability: float = 0.9


@dataclass(frozen=True)
class TargetSpec:
    """The true target: motion, start (None = random) and speed."""

    motion: Literal["static", "constant-velocity", "random-waypoints"]
    start_xy_m: tuple[float, float] | None
    speed_mps: float
    heading_rad: float | None
    min_start_distance_m: float | None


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
    """DWA tuning shared by the robots (limits come from each :class:`AgentSpec`)."""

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
        target: the true target.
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
        """:func:`search_region` of this scenario (its robots, control margin and planner)."""
        return search_region(
            self.true_map, self.agents, self.agents_start_cell_hint(),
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


# ============================================================================ geometry checks
def free_clearance_m(true_map: OccupancyMap) -> NDArray[np.float64]:
    """Distance from each cell centre to the nearest blocked cell's edge (or the frame), m."""
    free = true_map.passable()
    padded = np.zeros((free.shape[0] + 2, free.shape[1] + 2), dtype=bool)
    padded[1:-1, 1:-1] = free
    edt = np.asarray(ndimage.distance_transform_edt(padded), dtype=np.float64)[1:-1, 1:-1]
    return (edt - 0.5) * true_map.frame.resolution_m


def fits_mask(true_map: OccupancyMap, radius_m: float) -> NDArray[np.bool_]:
    """Free cells whose centre is at least ``radius_m`` from every obstacle."""
    return true_map.passable() & (free_clearance_m(true_map) >= radius_m)


def planning_footprint_m(agent: AgentSpec, resolution_m: float, safety_margin_m: float,
                         inflation_radius_m: float | None = None) -> float:
    """The obstacle inflation the planner uses for ``agent``: ``r + margin + (√2 − 1)·res/2``
    (or the planner's explicit ``inflation_radius_m``).

    The planner blocks cells whose centre is within ``R + res/2`` of an obstacle cell's
    centre; a square obstacle's nearest point may be ``res/√2`` nearer than its centre, so
    this ``R`` keeps every path cell centre ``r + margin`` from obstacles, the clearance the
    DWA controller insists on. The simulator gives the planner exactly this radius.

    >>> a = AgentSpec("a", 1, None, None, 1.0, 1.5, 1.0, 3.0, 0.2, 2.0, 3.0, 0.95, 0.0, 0.5)
    >>> round(planning_footprint_m(a, 0.1, 0.05), 4)
    0.2707
    """
    if inflation_radius_m is not None:
        return float(inflation_radius_m)
    return agent.radius_m + safety_margin_m + (math.sqrt(2) - 1) * resolution_m / 2


@dataclass(frozen=True)
class SearchRegion:
    """Where a team can go and what it can see, on the TRUE map (read-only masks).

    Attributes:
        enterable: per robot (rank order), the cells its centre may occupy as the planner
            inflates obstacles (:func:`planning_footprint_m`, the frame a wall when the
            planner says so), restricted to the 4-connected component that holds the team
            (4-connected: the planner's moves never cut a corner, so a diagonal-only contact
            is no passage).
        core: the enterable cells of the robot with the largest footprint (every robot can
            reach them; entry points are drawn here).
        visible: free cells some robot sees (ray cast on the true map, its own square field
            of view and range) from some cell it may enter: where a target can be found.
    """

    enterable: tuple[NDArray[np.bool_], ...]
    core: NDArray[np.bool_]
    visible: NDArray[np.bool_]


_REGION_CACHE: dict[tuple[Any, ...], SearchRegion] = {}
_REGION_CACHE_SIZE = 16


def _components4(mask: NDArray[np.bool_]) -> tuple[NDArray[np.int32], int]:
    labels, n = ndimage.label(mask)  # the default structure is 4-connected
    return np.asarray(labels, dtype=np.int32), int(n)


def _enterable_cells(true_map: OccupancyMap, footprint_m: float, frame_is_wall: bool
                     ) -> NDArray[np.bool_]:
    """Free cells of finite planning cost: the planner's own ``traversal_cost`` rule."""
    from teamsearch.planning.paths import traversal_cost

    cost = traversal_cost(true_map, inflation_radius_m=footprint_m, frame_is_wall=frame_is_wall)
    return true_map.passable() & np.isfinite(cost)


def _seen_from(true_map: OccupancyMap, cells: NDArray[np.bool_], footprint_m: float,
               fov_half_width_m: float, range_m: float) -> NDArray[np.bool_]:
    """Free cells a sensor (square FOV, range, ray cast on the true map) sees from some cell
    of ``cells``.

    Free cells within ``footprint + 1.5 cells`` of ``cells`` along free space (the band along
    the walls) count as seen without a ray cast; every farther free cell of the same free
    components is tested by a cast from it (sight is symmetric) for a cell of ``cells``.
    """
    from teamsearch.sensing import visible_cells

    free = true_map.passable()
    res = true_map.frame.resolution_m
    steps = max(1, math.ceil(footprint_m / res + 1.5))
    near = np.asarray(ndimage.binary_dilation(cells, structure=np.ones((3, 3), dtype=bool),
                                              iterations=steps, mask=free), dtype=bool)
    labels, _ = ndimage.label(free, structure=np.ones((3, 3), dtype=bool))
    ids = np.unique(labels[cells])
    far = np.argwhere(np.isin(labels, ids[ids > 0]) & free & ~near)
    seen = (near | cells) & free
    if len(far) and fov_half_width_m > 0:
        blocked = ~free
        for (r, c), (x, y) in zip(far, true_map.frame.cell_to_world(far)):
            vis, occ = visible_cells(blocked, true_map.frame, float(x), float(y),
                                     fov_half_width_m, range_m)
            vis = vis[~occ]
            if cells[vis[:, 0], vis[:, 1]].any():
                seen[r, c] = True
    return seen


_WORK_RESOLUTION_M = 0.05
"""Finer maps are searched for their region on a copy downsampled to about this cell side
(obstacles win), then expanded: a conservative region at a bounded cost."""


def search_region(
    true_map: OccupancyMap,
    agents: tuple[AgentSpec, ...],
    seed_cell: tuple[int, int] | None = None,
    *,
    safety_margin_m: float = 0.05,
    inflation_radius_m: float | None = None,
    frame_is_wall: bool = True,
) -> SearchRegion:
    """The cells each robot can enter and the free cells the team can see (cached).

    The team's component is the one holding ``seed_cell`` (a fixed start or entry point) in
    the largest robot's enterable cells, else the largest such component; if that robot fits
    nowhere, the smallest robot's. Placement draws starts from :attr:`SearchRegion.enterable`
    and targets from :attr:`SearchRegion.visible`, and coverage counts the visible cells, so a
    target never sits where the planner cannot send a robot near enough to see it.
    """
    res = true_map.frame.resolution_m
    feet = tuple(planning_footprint_m(a, res, safety_margin_m, inflation_radius_m)
                 for a in agents)
    sensors = tuple((a.fov_half_width_m, a.range_m) for a in agents)
    import hashlib

    digest = hashlib.blake2b(np.ascontiguousarray(true_map.passable()).tobytes(),
                             digest_size=16).hexdigest()
    frame = true_map.frame
    key = (digest, frame.origin_x_m, frame.origin_y_m, res, true_map.shape, seed_cell, feet,
           sensors, frame_is_wall)
    hit = _REGION_CACHE.get(key)
    if hit is not None:
        return hit
    factor = int(_WORK_RESOLUTION_M / res + 1e-9)
    if factor >= 2:
        region = _coarse_region(true_map, factor, agents, seed_cell, safety_margin_m,
                                inflation_radius_m, frame_is_wall)
    else:
        region = _search_region(true_map, feet, sensors, seed_cell, frame_is_wall)
    if len(_REGION_CACHE) >= _REGION_CACHE_SIZE:
        _REGION_CACHE.pop(next(iter(_REGION_CACHE)))
    _REGION_CACHE[key] = region
    return region


def _coarse_region(true_map: OccupancyMap, factor: int, agents: tuple[AgentSpec, ...],
                   seed_cell: tuple[int, int] | None, safety_margin_m: float,
                   inflation_radius_m: float | None, frame_is_wall: bool) -> SearchRegion:
    from teamsearch.maps import ops

    coarse = ops.downsample(true_map, factor)
    seed = None if seed_cell is None else (seed_cell[0] // factor, seed_cell[1] // factor)
    cr = search_region(coarse, agents, seed, safety_margin_m=safety_margin_m,
                       inflation_radius_m=inflation_radius_m, frame_is_wall=frame_is_wall)
    rows, cols = true_map.shape
    free = true_map.passable()
    block = np.ones((factor, factor), dtype=bool)

    def fine(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
        out = np.kron(mask, block)[:rows, :cols] & free
        out.setflags(write=False)
        return out

    return SearchRegion(tuple(fine(e) for e in cr.enterable), fine(cr.core), fine(cr.visible))


def _search_region(true_map: OccupancyMap, feet: tuple[float, ...],
                   sensors: tuple[tuple[float, float], ...], seed_cell: tuple[int, int] | None,
                   frame_is_wall: bool) -> SearchRegion:
    masks: dict[float, NDArray[np.bool_]] = {f: _enterable_cells(true_map, f, frame_is_wall)
                                             for f in sorted(set(feet))}
    order = sorted(set(feet), reverse=True)
    core = np.zeros(true_map.shape, dtype=bool)
    for f in order:  # the largest footprint that fits somewhere
        labels, n = _components4(masks[f])
        if n == 0:
            continue
        if seed_cell is not None and labels[seed_cell] > 0:
            lab = int(labels[seed_cell])
        else:
            counts = np.bincount(labels.ravel())
            counts[0] = 0
            lab = int(np.argmax(counts))
        core = labels == lab
        break
    per: dict[float, NDArray[np.bool_]] = {}
    for f in order:
        labels, _ = _components4(masks[f])
        ids = np.unique(labels[core])
        per[f] = np.isin(labels, ids[ids > 0]) if core.any() else np.zeros_like(core)
    visible = np.zeros(true_map.shape, dtype=bool)
    for f, (w, r) in sorted(set(zip(feet, sensors))):
        visible |= _seen_from(true_map, per[f], f, w, r)
    for a in (core, visible, *per.values()):
        a.setflags(write=False)
    return SearchRegion(tuple(per[f] for f in feet), core, visible)


def reachable_region(
    true_map: OccupancyMap,
    agents: tuple[AgentSpec, ...],
    seed_cell: tuple[int, int] | None,
    *,
    safety_margin_m: float = 0.05,
    inflation_radius_m: float | None = None,
    frame_is_wall: bool = True,
) -> NDArray[np.bool_]:
    """The free cells the team can see from where it can go: :attr:`SearchRegion.visible`
    of :func:`search_region` (the coverage denominator and the target's support)."""
    return search_region(true_map, agents, seed_cell, safety_margin_m=safety_margin_m,
                         inflation_radius_m=inflation_radius_m,
                         frame_is_wall=frame_is_wall).visible


# ============================================================================ loading
def data_dir() -> Path:
    """The shared data folder: ``$TEAMSEARCH_DATA`` or ``<repo>/../shared/data``."""
    env = os.environ.get(DATA_ENV)
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[3].parent / "shared" / "data"


def _load_world(model: WorldModel, resolution_m: float | None, base: Path, source: str
                ) -> tuple[OccupancyMap, WorldRef]:
    from teamsearch.maps import ops

    if model.builtin is not None:
        from teamsearch.maps.builtin import builtin_map

        try:
            m = builtin_map(model.builtin)
        except (KeyError, ValueError, TeamsearchError) as e:
            raise InputError(source, f"unknown builtin world: {e}", key="world.builtin") from None
        ref = WorldRef("builtin", model.builtin)
    elif model.boundary is not None:
        from teamsearch.maps.world import rasterize_world

        res = 0.1 if resolution_m is None else resolution_m
        try:
            m = rasterize_world(model.boundary, model.obstacles, res, source=source)
        except ValueError as e:
            raise InputError(source, str(e), key="world.boundary") from None
        ref = WorldRef("inline", "boundary+obstacles")
    else:
        from teamsearch.maps import load_map

        if model.map is not None:
            path = Path(model.map)
            path = path if path.is_absolute() else base / path
            ref, key = WorldRef("map", model.map), "world.map"
        else:
            assert model.data_map is not None
            root = data_dir()
            if not root.is_dir():
                raise InputError(source, f"the shared data folder {root} is missing (set "
                                 f"${DATA_ENV} to where ../shared/data lives)",
                                 key="world.data_map")
            path = root / model.data_map
            ref, key = WorldRef("data_map", model.data_map), "world.data_map"
        if not path.is_file():
            raise InputError(source, f"map file {path} does not exist", key=key)
        try:
            m = load_map(path, resolution_m=resolution_m)
        except InputError:
            raise
        except (OSError, ValueError) as e:
            raise InputError(str(path), f"cannot read map: {e}") from None
    if model.crop_to_known and ref.kind in ("map", "data_map"):
        m = ops.crop_to_known(m, margin_cells=1)
    if model.crop is not None:
        m = _crop(m, model.crop, source)
    if resolution_m is not None and ref.kind != "inline":
        factor = resolution_m / m.frame.resolution_m
        k = round(factor)
        if k < 1 or abs(k - factor) > 1e-6:
            raise InputError(source, f"must be a whole multiple (>= 1) of the map's "
                             f"{m.frame.resolution_m} m cells, got {resolution_m}",
                             key="resolution_m")
        m = ops.downsample(m, k)
    if model.unknown_as_occupied:
        m = ops.unknown_as_occupied(m)
    return m, ref


def _crop(m: OccupancyMap, box: Rect, source: str) -> OccupancyMap:
    """The cells of ``m`` whose centres lie inside ``box`` (metres, the map's frame)."""
    f = m.frame
    c0 = max(0, math.ceil((box.x_min_m - f.origin_x_m) / f.resolution_m - 0.5))
    r0 = max(0, math.ceil((box.y_min_m - f.origin_y_m) / f.resolution_m - 0.5))
    c1 = min(f.cols, math.floor((box.x_max_m - f.origin_x_m) / f.resolution_m - 0.5) + 1)
    r1 = min(f.rows, math.floor((box.y_max_m - f.origin_y_m) / f.resolution_m - 0.5) + 1)
    if c1 - c0 < 2 or r1 - r0 < 2:
        raise InputError(source, f"the window holds fewer than 2 x 2 cells of the map "
                         f"{f.extent}", key="world.crop")
    occ = np.array(m.occupancy[r0:r1, c0:c1])
    if not (occ == 0).any():
        raise InputError(source, "the window holds no free cell", key="world.crop")
    return OccupancyMap(f.subframe(r0, c0, r1 - r0, c1 - c0), occ, source=m.source)


def _resolve_agents(model: ScenarioModel) -> tuple[AgentSpec, ...]:
    defaults = dict(AGENT_DEFAULTS)
    defaults.update({k: v for k, v in model.agent_defaults.model_dump().items() if v is not None})
    raw = model.agents or [AgentModel() for _ in range(model.agents_count or 0)]
    out: list[AgentSpec] = []
    for i, a in enumerate(raw):
        vals = dict(defaults)
        vals.update({k: v for k, v in a.model_dump().items() if v is not None and k in defaults})
        xy = None if a.start_xy_m == "random" else (float(a.start_xy_m[0]), float(a.start_xy_m[1]))
        th = None if a.start_theta_rad == "random" else float(a.start_theta_rad)
        out.append(AgentSpec(name=a.name or f"robot{i + 1}", rank=a.rank or i + 1,
                             start_xy_m=xy, start_theta_rad=th, **vals))
    return tuple(out)


def _check_agents(source: str, agents: tuple[AgentSpec, ...]) -> tuple[AgentSpec, ...]:
    names = [a.name for a in agents]
    for i, n in enumerate(names):
        if names.index(n) != i:
            raise InputError(source, f"duplicate agent name {n!r}", key=f"agents[{i}].name")
    ranks = sorted(a.rank for a in agents)
    if ranks != list(range(1, len(agents) + 1)):
        raise InputError(source, f"ranks must be 1..{len(agents)} each once, got {ranks}",
                         key="agents")
    for i, a in enumerate(agents):
        if a.range_m < a.radius_m:
            raise InputError(source, "range_m must be >= radius_m", key=f"agents[{i}].range_m")
    return tuple(sorted(agents, key=lambda a: a.rank))


def _check_geometry(source: str, spec: ScenarioSpec, order: list[int]) -> None:
    m = spec.true_map
    frame = m.frame
    found = spec.search_region()
    region = found.visible
    entry = spec.start.entry_xy_m
    if entry is not None:
        key = "start.entry_xy_m"
        if not bool(frame.contains_world([entry])[0]):
            raise InputError(source, f"{list(entry)} is outside the map {frame.extent}", key=key)
        if not found.core[frame.point_to_cell(*entry)]:
            raise InputError(source, f"{list(entry)} is not a cell every robot can enter (too "
                             "close to an obstacle for the planner's footprint)", key=key)
    if not region.any():
        raise InputError(source, f"no free cell fits a robot of radius "
                         f"{max(a.radius_m for a in spec.agents)} m", key="world")
    for a, i in zip(spec.agents, order):
        if a.start_xy_m is None:
            continue
        key = f"agents[{i}].start_xy_m"
        if not bool(frame.contains_world([a.start_xy_m])[0]):
            raise InputError(source, f"{list(a.start_xy_m)} is outside the map {frame.extent}",
                             key=key)
        cell = frame.point_to_cell(*a.start_xy_m)
        if not m.passable()[cell]:
            raise InputError(source, f"{list(a.start_xy_m)} is inside an obstacle", key=key)
        if not fits_mask(m, a.radius_m)[cell]:
            raise InputError(source, f"{list(a.start_xy_m)} is closer than the robot radius "
                             f"{a.radius_m} m to an obstacle", key=key)
        if not region[cell]:
            raise InputError(source, f"{list(a.start_xy_m)} is not reachable from the other "
                             "robots' region", key=key)
    t = spec.target
    if t.start_xy_m is not None:
        key = "target.start_xy_m"
        if not bool(frame.contains_world([t.start_xy_m])[0]):
            raise InputError(source, f"{list(t.start_xy_m)} is outside the map", key=key)
        cell = frame.point_to_cell(*t.start_xy_m)
        if not m.passable()[cell]:
            raise InputError(source, f"{list(t.start_xy_m)} is inside an obstacle", key=key)
        if not region[cell]:
            raise InputError(source, f"{list(t.start_xy_m)} is not reachable by the robots",
                             key=key)
    free = int((region & m.passable()).sum())
    if free < len(spec.agents) + 1:
        raise InputError(source, "too little free space for the robots and the target",
                         key="world")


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


def scenario_from_dict(data: Any, *, source: str = "<memory>", base_dir: Path | None = None,
                       default_id: str | None = None) -> ScenarioSpec:
    """Validate a parsed scenario mapping (see the module docstring).

    Args:
        data: the parsed YAML.
        source: the file name used in error messages.
        base_dir: folder that relative map paths start from (default: the current one).
        default_id: id when the data has none.

    Raises:
        InputError: naming ``source``, the key path and the reason.
    """
    if not isinstance(data, dict):
        raise InputError(source, f"a scenario must be a mapping, got {type(data).__name__}")
    try:
        model = ScenarioModel.model_validate(data)
    except ValidationError as e:
        raise input_error_from_validation(source, e) from None
    base = Path.cwd() if base_dir is None else base_dir
    true_map, ref = _load_world(model.world, model.resolution_m, base, source)
    agents_raw = _resolve_agents(model)
    agents = _check_agents(source, agents_raw)
    order = [agents_raw.index(a) for a in agents]
    planner_keys = {f.name for f in dataclasses.fields(PlannerConfig)}
    for k in model.planner:
        if k not in planner_keys:
            known = ", ".join(sorted(planner_keys))
            raise InputError(source, f"unknown key; planner keys: {known}", key=f"planner.{k}")
    try:
        planner = PlannerConfig(**model.planner)
    except (TypeError, ValueError) as e:
        bad = next((k for k in model.planner if k in str(e)), None)
        raise InputError(source, str(e), key=f"planner.{bad}" if bad else "planner") from None
    if model.belief_motion is not None:
        bm = model.belief_motion
        motion = MotionSpec(bm.model, bm.sigma_m, bm.vx_mps, bm.vy_mps, bm.speed_sigma_mps)
    elif model.target.motion == "static":
        motion = MotionSpec("static", 0.0)
    else:
        motion = MotionSpec("random-walk", speed_sigma_mps=max(model.target.speed_mps, 0.05))
    t = model.target
    target = TargetSpec(
        t.motion,
        None if t.start_xy_m == "random" else (float(t.start_xy_m[0]), float(t.start_xy_m[1])),
        float(t.speed_mps),
        None if t.heading_rad == "random" else float(t.heading_rad),
        t.min_start_distance_m,
    )
    st = model.start
    start = StartSpec(
        st.mode,
        None if st.entry_xy_m == "random" else (float(st.entry_xy_m[0]),
                                                float(st.entry_xy_m[1])),
        float(st.gap_m),
        float(st.min_target_distance_m),
    )
    if model.prior == "unknown":
        search_mask = np.ones(true_map.shape, dtype=bool)
    else:
        search_mask = ~true_map.occupied_mask
    search_mask.setflags(write=False)
    decay = model.decay_half_life_s
    if model.mode == "continuous" and decay is None:
        decay = 30.0
    resolved = _jsonable(model.model_dump(mode="python"))
    resolved["agents"] = [_jsonable(a.__dict__) for a in agents]
    resolved.pop("agents_count", None)
    resolved.pop("agent_defaults", None)
    resolved["planner"] = _jsonable(dict(planner.__dict__))
    resolved["belief_motion"] = _jsonable(dict(motion.__dict__))
    resolved["decay_half_life_s"] = decay
    resolved["start"] = _jsonable(dict(start.__dict__))
    resolved["map"] = {"shape": list(true_map.shape), "resolution_m": true_map.frame.resolution_m,
                       "origin_m": [true_map.frame.origin_x_m, true_map.frame.origin_y_m]}
    spec = ScenarioSpec(
        id=model.id or default_id or Path(source).stem,
        source=source,
        description=model.description,
        world=ref,
        true_map=true_map,
        search_mask=search_mask,
        agents=agents,
        target=target,
        belief_motion=motion,
        prior=model.prior,
        mode=model.mode,
        max_time_s=model.max_time_s,
        dt_s=model.dt_s,
        replan_period_s=model.replan_period_s,
        decay_half_life_s=decay,
        planner=planner,
        control=ControlSpec(**model.control.model_dump()),
        resolved=resolved,
        search=SearchSpec(**model.search.model_dump()),
        start=start,
    )
    _check_geometry(source, spec, order)
    if not math.isfinite(spec.max_time_s / spec.dt_s) or spec.max_time_s / spec.dt_s > 1e7:
        raise InputError(source, "max_time_s / dt_s is more than 10^7 steps", key="max_time_s")
    return spec


def load_scenario(path: str | os.PathLike[str], *, default_id: str | None = None) -> ScenarioSpec:
    """Read and validate a scenario YAML file.

    Relative ``world.map`` paths start from the file's folder.

    Raises:
        InputError: the file is missing, is not YAML, or any key is wrong (named).
    """
    p = Path(path)
    data = parse_yaml(read_text(p), str(p))
    return scenario_from_dict(data, source=str(p), base_dir=p.parent, default_id=default_id)


def scenario_from_map(
    path: str | os.PathLike[str],
    *,
    agents: int = 3,
    resolution_m: float | None = None,
    mode: Literal["one-time", "continuous"] = "one-time",
    max_time_s: float = 300.0,
) -> ScenarioSpec:
    """A scenario on any map file, with ``agents`` default robots and a static target.

    The robots (:data:`AGENT_DEFAULTS`) and the target are placed at random reachable free
    cells from the run's seed.
    """
    p = Path(path)
    data: dict[str, Any] = {
        "id": p.stem,
        "description": f"{agents} default robots on {p.name}",
        "world": {"map": str(p.resolve())},
        "agents_count": int(agents),
        "mode": mode,
        "max_time_s": float(max_time_s),
    }
    if resolution_m is not None:
        data["resolution_m"] = float(resolution_m)
    return scenario_from_dict(data, source=str(p), base_dir=p.parent)
