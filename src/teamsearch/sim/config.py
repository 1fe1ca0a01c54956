"""Scenario configuration, kept importable from its former home (one module before the split).

The scenario file's keys are the pydantic models of :mod:`teamsearch.sim.schema`; the resolved,
frozen objects are in :mod:`teamsearch.sim.specs`; reading a file and loading its world is
:mod:`teamsearch.sim.loading`; where the robots can go and what they can see is
:mod:`teamsearch.planning.region`. New code imports from those modules.
"""

from teamsearch.planning.region import (
    SearchRegion,
    fits_mask,
    planning_footprint_m,
    reachable_region,
    search_region,
)
from teamsearch.sim.loading import (
    DATA_ENV,
    data_dir,
    load_scenario,
    scenario_from_dict,
    scenario_from_map,
)
from teamsearch.sim.specs import (
    AGENT_DEFAULTS,
    AgentSpec,
    ControlSpec,
    MotionSpec,
    ScenarioSpec,
    SearchSpec,
    StartSpec,
    TargetSpec,
    WorldRef,
)

__all__ = [
    "AGENT_DEFAULTS",
    "DATA_ENV",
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
    "fits_mask",
    "load_scenario",
    "planning_footprint_m",
    "reachable_region",
    "scenario_from_dict",
    "scenario_from_map",
    "search_region",
]
