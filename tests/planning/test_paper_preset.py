"""The ``paper`` preset reproduces the hierarchical planner as it was before issue 8.

Today's configuration is written out field by field here (not read from the code), so a
changed default of :class:`PlannerConfig` cannot silently change the preset.
"""

from __future__ import annotations

import dataclasses

import pytest

from teamsearch.planning import HierarchicalPlanner, PlannerConfig, make_planner
from teamsearch.sim import Simulator, get_scenario

TODAY = PlannerConfig(
    objective="occupancy", horizon_s=10.0, sample_dt_s=1.0, travel_cost_weight=1.0,
    goal_hysteresis=0.05, min_frontier_cells=3, frontier_tile_m=None, frontier_adjacency=8,
    unknown_cost=2.0, inflation_radius_m=None, max_global_candidates=16,
    max_local_candidates=16, max_search_cells=65_536, search_downsample=None,
    search_radius_factor=1.5, frame_is_wall=True, occlusion=False,
    # the levers added by issue 8, all off
    utility="difference", distinct_goals=False, fallback=False, allocation_share=1.0,
)
"""The default ``hierarchical`` configuration before issue 8, every field spelled out."""

_PRE_ISSUE_8_FIELDS = {f.name for f in dataclasses.fields(TODAY)} & {
    "objective", "horizon_s", "sample_dt_s", "travel_cost_weight", "goal_hysteresis",
    "min_frontier_cells", "frontier_tile_m", "frontier_adjacency", "unknown_cost",
    "inflation_radius_m", "max_global_candidates", "max_local_candidates",
    "max_search_cells", "search_downsample", "search_radius_factor", "frame_is_wall",
    "occlusion",
}


def test_preset_has_todays_values_and_levers_off() -> None:
    paper = PlannerConfig.paper()
    for name in _PRE_ISSUE_8_FIELDS:
        assert getattr(paper, name) == getattr(TODAY, name), name
    assert paper == PlannerConfig.paper(**{k: getattr(TODAY, k) for k in _PRE_ISSUE_8_FIELDS})


def test_paper_planner_keeps_explicit_scenario_keys() -> None:
    planner = make_planner("paper", PlannerConfig(horizon_s=4.0))
    assert isinstance(planner, HierarchicalPlanner) and planner.name == "paper"
    assert planner.config == PlannerConfig.paper(horizon_s=4.0)
    assert make_planner("paper").config == PlannerConfig.paper()


@pytest.mark.parametrize(("scenario", "seed"), [("paper-13m-3r-v1", 3), ("apartment-2r-v1", 1)])
def test_paper_planner_reproduces_todays_episode(scenario: str, seed: int) -> None:
    spec = get_scenario(scenario)
    ref = Simulator(spec, HierarchicalPlanner(TODAY, name="paper"), seed).run()
    got = Simulator(spec, "paper", seed).run()
    a, b = ref.to_summary(), got.to_summary()
    for s in (a, b):
        for k in [k for k in s if "wall" in k or "plan_ms" in k or "plan_time" in k]:
            s.pop(k)
    assert a == b
    assert ref.sim_time_s > 0 and ref.steps > 10
