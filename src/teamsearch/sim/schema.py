"""The scenario file schema: the pydantic models a scenario YAML is validated against.

A scenario names a world (a builtin map, a map file, a map in the shared data folder, or an
inline boundary with rectangular obstacles), the robots, the target and how the search runs::

    world: {builtin: paper-13m}
    agents_count: 3              # or `agents: [{name: a1, max_speed_mps: 1.0, ...}, ...]`
    target: {motion: static, start_xy_m: random}
    mode: one-time
    max_time_s: 300

Every key is checked (pydantic v2, ``extra="forbid"``, strict types); any problem raises
:class:`~teamsearch.errors.InputError` naming the file, the key path (``agents[1].max_speed_mps``)
and the reason. :mod:`teamsearch.sim.loading` turns a validated :class:`ScenarioModel` into the
frozen :class:`~teamsearch.sim.specs.ScenarioSpec` and checks the geometry too: explicit starts
must lie in free cells the robot's disc fits in, every start and the target must be in one
connected free region.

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
    crowd: {count: 0, motion: static, speed_mps: 0.3,   # look-alikes (sim/crowd.py): motion
            look_alike: {mean_score: 0.5, sigma: 0.15}}  #   static | random-waypoints |
                                 #   constant-velocity; their identity scores
    target: {motion: static, start_xy_m: random, speed_mps: 0.3, heading_rad: random,
             score: null,                  # {mean, sigma}: the sought person's scores
             min_start_distance_m: null,   # motion: static | constant-velocity |
             view_range_m: 5.0}            #   random-waypoints | evasive (flees the nearest
                                           #   robot it sees within view_range_m, else
                                           #   wanders: teamsearch.sim.people); random
                                           #   starts out of view
    targets: null                # or a list of target entries (several targets, each with
    goal: all                    #   its own motion and score): the episode ends when all
                                 #   (or any) of them were found (sim/targets.py)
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
    control: {predict_time_s: 1.0, v_samples: 7, omega_samples: 15, heading_weight: 0.4,
              clearance_weight: 0.2, speed_weight: 0.2, progress_weight: 0.6,
              safety_margin_m: 0.05, lookahead_m: 1.0, goal_tolerance_m: 0.3,
              replan_ahead_s: 1.0}       # ask for the next plan this long before the goal
"""

from __future__ import annotations

import math
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from teamsearch.maps.world import Rect

__all__ = [
    "AgentDefaultsModel",
    "AgentModel",
    "BeliefMotionModel",
    "ControlModel",
    "CrowdModel",
    "IdentityScoreModel",
    "LookAlikeModel",
    "ScenarioModel",
    "SearchModel",
    "StartModel",
    "TargetModel",
    "WorldModel",
]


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


class IdentityScoreModel(_Strict):
    """The identity scores a detector gives a person: a Gaussian truncated to [0, 1]."""

    mean: float = Field(ge=0, le=1)
    sigma: float = Field(gt=0, le=1)


class LookAlikeModel(_Strict):
    """The identity scores of the crowd's look-alikes."""

    mean_score: float = Field(default=0.5, ge=0, le=1)
    sigma: float = Field(default=0.15, gt=0, le=1)


class CrowdModel(_Strict):
    """Look-alikes walking the world (they occlude nothing, collide with nothing)."""

    count: int = Field(default=0, ge=0, le=1000)
    motion: Literal["static", "random-waypoints", "constant-velocity"] = "static"
    speed_mps: float = Field(default=0.3, ge=0, le=20)
    look_alike: LookAlikeModel = Field(default_factory=LookAlikeModel)


class TargetModel(_Strict):
    """The true target."""

    motion: Literal["static", "constant-velocity", "random-waypoints", "evasive"] = "static"
    start_xy_m: list[float] | str = "random"
    speed_mps: float = Field(default=0.3, ge=0, le=20)
    heading_rad: float | Literal["random"] = "random"
    min_start_distance_m: float | None = Field(default=None, ge=0)
    view_range_m: float = Field(default=5.0, gt=0, le=1e3)
    score: IdentityScoreModel | None = None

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

    predict_time_s: float = Field(default=1.0, gt=0, le=20)
    v_samples: int = Field(default=7, ge=2, le=101)
    omega_samples: int = Field(default=15, ge=3, le=201)
    heading_weight: float = Field(default=0.4, ge=0)
    clearance_weight: float = Field(default=0.2, ge=0)
    speed_weight: float = Field(default=0.2, ge=0)
    progress_weight: float = Field(default=0.6, ge=0)
    safety_margin_m: float = Field(default=0.05, ge=0)
    lookahead_m: float = Field(default=1.0, gt=0)
    goal_tolerance_m: float = Field(default=0.3, gt=0)
    replan_ahead_s: float = Field(default=1.0, ge=0, le=60)
    predict_others: bool = False


class SearchModel(_Strict):
    """The search session's settings (shared with the ROS nodes)."""

    known_map: bool = False
    min_replan_interval_s: float = Field(default=0.5, ge=0, le=1e4)
    found_radius_m: float = Field(default=1.0, gt=0, le=1e4)
    found_probability: float = Field(default=0.9, gt=0, le=1)
    confirm_probability: float = Field(default=0.998, gt=0.5, le=1)
    confirm_score: float | None = Field(default=None, ge=0, le=1)
    block_escapes: bool = False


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
    crowd: CrowdModel = Field(default_factory=CrowdModel)
    targets: list[TargetModel] | None = Field(default=None, min_length=1, max_length=64)
    goal: Literal["all", "any"] = "all"

    @model_validator(mode="after")
    def _agents(self) -> ScenarioModel:
        if self.targets is not None:
            if "target" in self.model_fields_set:
                raise ValueError("give target (one) or targets (a list), not both")
            object.__setattr__(self, "target", self.targets[0])  # the first is `target`
        if self.crowd.count and self.target.score is None:
            raise ValueError("a crowd needs target.score: {mean, sigma}, the identity scores "
                             "of the person sought")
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
