"""Conformance check over EVERY registered scenario (in the spirit of Gymnasium's env checker).

For each: it loads through the public schema; placements from several seeds put every robot
on a free cell its disc fits in, all in one connected region with the target; a short run has
no collision, keeps every robot in free space of the true map and only ever gains coverage.
Scenarios on the real maps in ../shared/data FAIL when that folder is missing (it is part of the
test set-up, as for every real-data test), with or without CI.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from teamsearch.planning.region import fits_mask, reachable_region
from teamsearch.sim import Simulator, get_scenario, list_scenarios, scenario_entries
from teamsearch.sim.simulator import place_agents
from teamsearch.sim.specs import agent_footprints

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"
ENTRIES = {e.id: e for e in scenario_entries()}
SHORT_RUN_S = 6.0


def _require_data(scenario_id: str) -> None:
    # The shared data folder is part of the test set-up (as for every real-data test): fail.
    if ENTRIES[scenario_id].requires_data and not DATA.is_dir():
        pytest.fail(f"{scenario_id} needs {DATA}, which is missing")


def test_registry_has_the_papers_scenarios_and_real_maps() -> None:
    ids = set(list_scenarios())
    for sid in ("paper-13m-1r-v1", "paper-13m-2r-v1", "paper-13m-3r-v1", "paper-25m-5r-v1",
                "paper-35m-10r-v1", "apartment-2r-v1", "paper-13m-3r-continuous-v1",
                "demo-3r-v1"):
        assert sid in ids
    assert sum(e.requires_data for e in ENTRIES.values()) >= 4
    assert all(sid.rsplit("-", 1)[1].startswith("v") for sid in ids)


@pytest.mark.parametrize("scenario_id", list_scenarios())
def test_scenario_conforms(scenario_id: str) -> None:
    _require_data(scenario_id)
    spec = get_scenario(scenario_id)
    assert spec.id == scenario_id
    m = spec.true_map
    frame = m.frame
    region = reachable_region(m, *agent_footprints(spec.agents), spec.agents_start_cell_hint())
    for seed in range(3):
        p = place_agents(spec, np.random.default_rng(seed))
        cells = frame.world_to_cell(p.poses[:, :2])
        for agent, (r, c) in zip(spec.agents, cells):
            assert fits_mask(m, agent.radius_m)[r, c], f"{agent.name} does not fit at start"
            assert region[r, c]
        tr, tc = frame.point_to_cell(*p.target_xy)
        assert m.passable()[tr, tc] and region[tr, tc], "target not reachable"
    sim = Simulator(spec, "hierarchical", 0)
    coverage = [sim.coverage]
    while not sim.done and sim.time_s < SHORT_RUN_S:
        sim.step()
        coverage.append(sim.coverage)
        xy = np.array([[r.state.x_m, r.state.y_m] for r in sim.robots])
        rc = frame.world_to_cell(xy)
        assert m.passable()[rc[:, 0], rc[:, 1]].all()
    res = sim.result()
    assert res.collisions == 0
    assert np.all(np.diff(coverage) >= 0) and coverage[-1] > coverage[0]
    assert res.replans >= 1 and res.plan_ms.size == res.replans
