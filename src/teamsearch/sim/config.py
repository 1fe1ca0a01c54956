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
    belief_motion: null          # the robots' ASSUMED model: {model: static |
                                 #   constant-velocity | random-walk, sigma_m, vx_mps, vy_mps,
                                 #   speed_sigma_mps}; default static (random walk if moving)
    prior: free-and-unknown      # or unknown (uniform over every cell)
    mode: one-time               # or continuous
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
    "SearchSpec",
    "TargetSpec",
    "WorldRef",
    "data_dir",
    "load_scenario",
    "scenario_from_dict",
    "scenario_from_map",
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

    @model_validator(mode="after")
    def _one_source(self) -> WorldModel:
        given = [k for k in ("builtin", "map", "data_map", "boundary") if getattr(self, k)]
        if len(given) != 1:
            raise ValueError(
                f"give exactly one of builtin, map, data_map, boundary (got {given or 'none'})"
            )
        if self.obstacles and self.boundary is None:
            raise ValueError("obstacles need an inline boundary")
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
    belief_motion: BeliefMotionModel | None = None
    prior: Literal["unknown", "free-and-unknown"] = "free-and-unknown"
    mode: Literal["one-time", "continuous"] = "one-time"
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
        if self.mode == "one-time" and self.decay_half_life_s is not None:
            raise ValueError("decay_half_life_s applies to mode: continuous only")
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
    mode: Literal["one-time", "continuous"]
    max_time_s: float
    dt_s: float
    replan_period_s: float
    decay_half_life_s: float | None
    planner: PlannerConfig
    control: ControlSpec
    resolved: Mapping[str, Any] = field(repr=False, compare=False)
    search: SearchSpec = SearchSpec()

    @property
    def reachable_free_area_m2(self) -> float:
        """Area of the free region the robots start in (the coverage denominator), m²."""
        mask = reachable_region(self.true_map, self.agents, self.agents_start_cell_hint())
        return float(mask.sum()) * self.true_map.frame.resolution_m**2

    def agents_start_cell_hint(self) -> tuple[int, int] | None:
        """Cell of the first explicit start, if any (selects the connected region)."""
        for a in self.agents:
            if a.start_xy_m is not None:
                return self.true_map.frame.point_to_cell(*a.start_xy_m)
        return None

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


# ============================================================================ geometry checks
def free_clearance_m(true_map: OccupancyMap) -> NDArray[np.float64]:
    """Distance from each cell centre to the nearest blocked cell's edge (or the frame), m."""
    free = true_map.passable()
    padded = np.zeros((free.shape[0] + 2, free.shape[1] + 2), dtype=bool)
    padded[1:-1, 1:-1] = free
    edt = np.asarray(ndimage.distance_transform_edt(padded), dtype=np.float64)[1:-1, 1:-1]
    return (edt - 0.5) * true_map.frame.resolution_m


_EIGHT = np.ones((3, 3), dtype=bool)


def fits_mask(true_map: OccupancyMap, radius_m: float) -> NDArray[np.bool_]:
    """Free cells whose centre is at least ``radius_m`` from every obstacle."""
    return true_map.passable() & (free_clearance_m(true_map) >= radius_m)


def reachable_region(
    true_map: OccupancyMap, agents: tuple[AgentSpec, ...], seed_cell: tuple[int, int] | None
) -> NDArray[np.bool_]:
    """The connected region (8-connected, of cells the largest robot fits in) searched.

    With ``seed_cell`` the region containing it, else the largest one. Cells of the true
    free space within the sensing reach of that region count too: the robots can see them.
    """
    radius = max(a.radius_m for a in agents)
    fits = fits_mask(true_map, radius)
    labels, n = ndimage.label(fits, structure=_EIGHT)
    if n == 0:
        return np.zeros(true_map.shape, dtype=bool)
    if seed_cell is not None and labels[seed_cell] > 0:
        lab = labels[seed_cell]
    else:
        counts = np.bincount(labels.ravel())
        counts[0] = 0
        lab = int(np.argmax(counts))
    core = labels == lab
    # Free cells connected to the core through free space (the robots see into them).
    free_labels, _ = ndimage.label(true_map.passable(), structure=_EIGHT)
    ids = np.unique(free_labels[core])
    return np.isin(free_labels, ids[ids > 0])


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
    seed = spec.agents_start_cell_hint()
    region = reachable_region(m, spec.agents, seed)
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
