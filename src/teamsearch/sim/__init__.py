"""teamsearch.sim: scenarios, the multi-robot search simulator and its metrics.

>>> from teamsearch.sim import get_scenario, run_episode  # doctest: +SKIP
>>> run_episode(get_scenario("demo-3r-v1"), "hierarchical", seed=0).to_summary()  # doctest: +SKIP
"""

from teamsearch.sim.config import (
    AgentSpec,
    ScenarioSpec,
    TargetSpec,
    load_scenario,
    scenario_from_dict,
    scenario_from_map,
)
from teamsearch.sim.metrics import EpisodeResult, History
from teamsearch.sim.scenarios import (
    get_scenario,
    list_scenarios,
    register_scenario,
    resolve_scenario,
    scenario_entries,
)
from teamsearch.sim.simulator import Simulator, StepInfo, run_episode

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
