"""teamsearch.sim: scenarios, the multi-robot search simulator and its metrics.

>>> from teamsearch.sim import run_episode
>>> result = run_episode("demo-3r-v1", "hierarchical", seed=0, max_time_s=2.0)
>>> result.steps, result.collisions, result.to_summary()["scenario"]
(10, 0, 'demo-3r-v1')
"""

from teamsearch.sim.loading import load_scenario, scenario_from_dict, scenario_from_map
from teamsearch.sim.metrics import EpisodeResult, History
from teamsearch.sim.scenarios import (
    get_scenario,
    list_scenarios,
    register_scenario,
    resolve_scenario,
    scenario_entries,
)
from teamsearch.sim.simulator import Simulator, StepInfo, run_episode
from teamsearch.sim.specs import AgentSpec, ScenarioSpec, TargetSpec

__all__ = [
    "AgentSpec",
    "EpisodeResult",
    "History",
    "ScenarioSpec",
    "Simulator",
    "StepInfo",
    "TargetSpec",
    "get_scenario",
    "list_scenarios",
    "load_scenario",
    "register_scenario",
    "resolve_scenario",
    "run_episode",
    "scenario_entries",
    "scenario_from_dict",
    "scenario_from_map",
]
