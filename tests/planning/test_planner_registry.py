"""Every registered planner on a small map; registry behaviour; baselines' specific rules."""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
import pytest

from teamsearch.errors import InputError
from teamsearch.geometry import Frame
from teamsearch.planning import (
    Planner,
    PlannerConfig,
    PlanningView,
    RobotPlan,
    RobotSpec,
    RobotState,
    TeamPlan,
    available_planners,
    densify,
    make_planner,
    register_planner,
)
from teamsearch.planning.baselines import boustrophedon_cells
from teamsearch.planning.decomposition import vertical_cell_decomposition

BUILTIN = ("coordinated-frontier", "hierarchical", "independent", "lawnmower",
           "nearest-frontier", "paper", "random-frontier")


def _view() -> PlanningView:
    occ = np.full((20, 24), -1, dtype=np.int8)
    occ[6:14, 0:8] = 0
    occ[9:11, 4:6] = 100
    return PlanningView.from_arrays(Frame(0.0, 0.0, 0.5, 20, 24), occ)


def _robots() -> list[RobotState]:
    return [
        RobotState(RobotSpec("a", 1.0, 1.0, 2.0, 0.2, rank=1), 1.25, 4.25),
        RobotState(RobotSpec("b", 0.5, 0.5, 2.0, 0.1, rank=2), 1.25, 5.75),
        RobotState(RobotSpec("c", 1.5, 1.5, 3.0, 0.0, rank=3), 0.75, 3.25),
    ]


@pytest.mark.parametrize("name", BUILTIN)
def test_every_builtin_planner_plans_every_robot(name: str) -> None:
    view = _view()
    planner = make_planner(name)
    assert isinstance(planner, Planner) and planner.name == name
    plan = planner.plan(view, _robots(), np.random.default_rng(7))
    assert plan.planner == name
    assert [p.robot for p in plan.plans] == ["a", "b", "c"]
    for p in plan.plans:
        assert p.ok, p.reason
        assert p.waypoints_xy.shape[0] >= 2 and p.goal_xy is not None
        start = next(r.xy for r in _robots() if r.name == p.robot)
        np.testing.assert_allclose(p.waypoints_xy[0], start)
        cells = view.frame.world_to_cell(densify(p.waypoints_xy, 0.025))
        assert not np.any(view.known.occupied_mask[cells[:, 0], cells[:, 1]])
        assert p.utility == pytest.approx(p.information_gain_bits - p.cost)


@pytest.mark.parametrize("name", BUILTIN)
def test_a_robot_walled_in_gets_no_plan_and_the_others_still_plan(name: str) -> None:
    occ = np.full((20, 24), -1, dtype=np.int8)
    occ[6:14, 0:8] = 0
    occ[9:11, 4:6] = 100
    occ[13:18, 13:18] = 100  # a known 3 x 3 cell pocket with walls all round
    occ[14:17, 14:17] = 0
    view = PlanningView.from_arrays(Frame(0.0, 0.0, 0.5, 20, 24), occ)
    robots = [RobotState(RobotSpec("a", 1.0, 1.0, 2.0, 0.2, rank=1), 1.25, 4.25),
              RobotState(RobotSpec("b", 0.5, 0.5, 2.0, 0.1, rank=2), 7.75, 7.75)]
    a, b = make_planner(name).plan(view, robots, np.random.default_rng(0)).plans
    assert a.ok and a.goal_xy is not None
    assert (b.status, b.goal_xy) == ("no-plan", None)
    assert b.reason == "no candidate goal is reachable from (7.750, 7.750) m"


@pytest.mark.parametrize("name", BUILTIN)
def test_nothing_left_to_search_is_no_plan_with_the_reason(name: str) -> None:
    occ = np.zeros((20, 24), dtype=np.int8)  # every cell known
    occ[0, :] = 100
    view = PlanningView.from_arrays(Frame(0.0, 0.0, 0.5, 20, 24), occ)
    (plan,) = make_planner(name).plan(view, _robots()[:1], np.random.default_rng(0)).plans
    assert (plan.status, plan.goal_xy) == ("no-plan", None)
    assert plan.reason == "no candidate goal: the map has no frontier and no unsearched cell left"


def test_registry_lists_builtins_and_rejects_unknown_names() -> None:
    assert set(BUILTIN) <= set(available_planners())
    with pytest.raises(InputError, match=r"unknown planner 'nope'; available: .*hierarchical"):
        make_planner("nope", source="scenario.yaml")
    with pytest.raises(ValueError, match="already registered"):
        register_planner("hierarchical", lambda c: make_planner("lawnmower", c))
    with pytest.raises(ValueError, match="must match"):
        register_planner("Bad Name", lambda c: make_planner("lawnmower", c))


class _StayPut:
    """A user planner: every robot stays where it is."""

    def __init__(self, config: PlannerConfig) -> None:
        self.config = config
        self.name = "stay-put"

    def plan(self, view: PlanningView, robots: Sequence[RobotState],
             rng: np.random.Generator) -> TeamPlan:
        return TeamPlan(self.name, tuple(
            RobotPlan(r.name, "ok", waypoints_xy=np.array([r.xy]), goal_xy=r.xy)
            for r in robots))


@pytest.fixture
def scratch_registry(monkeypatch: pytest.MonkeyPatch) -> None:
    """Registrations made by a test are undone after it (other tests list every planner)."""
    from teamsearch.planning import registry

    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))


@pytest.mark.usefixtures("scratch_registry")
def test_user_planner_registers_through_the_protocol() -> None:
    register_planner("stay-put", _StayPut, replace=True)
    cfg = PlannerConfig(horizon_s=3.0)
    planner = make_planner("stay-put", cfg)
    assert isinstance(planner, _StayPut) and planner.config is cfg
    plan = planner.plan(_view(), _robots(), np.random.default_rng(0))
    assert plan.for_robot("b").goal_xy == (1.25, 5.75)
    register_planner("not-a-planner", lambda c: object(), replace=True)  # type: ignore[arg-type,return-value]
    with pytest.raises(TypeError, match="lacks name/plan"):
        make_planner("not-a-planner")


def test_random_frontier_depends_only_on_the_rng() -> None:
    planner = make_planner("random-frontier")
    goals = {
        tuple(p.goal_xy or ())
        for seed in range(8)
        for p in planner.plan(_view(), _robots()[:1], np.random.default_rng(seed)).plans
    }
    again = [planner.plan(_view(), _robots(), np.random.default_rng(3)).plans[0].goal_xy
             for _ in range(2)]
    assert len(goals) > 1 and again[0] == again[1]


def test_nearest_frontier_takes_the_shortest_candidate() -> None:
    plan = make_planner("nearest-frontier").plan(_view(), _robots(), np.random.default_rng(0))
    for p in plan.plans:
        c = p.chosen_candidate
        assert c is not None and c.kind == "local"
        assert c.length_m == min(x.length_m for x in p.candidates)


def test_coordinated_frontier_spreads_robots_that_start_together() -> None:
    robots = [RobotState(RobotSpec(n, 1.0, 1.0, 2.0, 0.0, rank=k + 1), 1.25, 4.25)
              for k, n in enumerate("xyz")]
    nearest = make_planner("nearest-frontier").plan(_view(), robots, np.random.default_rng(0))
    coord = make_planner("coordinated-frontier").plan(_view(), robots, np.random.default_rng(0))
    assert len({p.goal_xy for p in nearest.plans}) == 1
    assert len({p.goal_xy for p in coord.plans}) == 3


def test_boustrophedon_stays_inside_its_cell_and_sweeps_lanes() -> None:
    region = np.ones((9, 14), dtype=bool)
    region[3:6, 5:9] = False
    d = vertical_cell_decomposition(region)
    for cell in d.cells:
        mask = cell.mask(region.shape)
        pts = boustrophedon_cells(cell, 3)
        # every segment is axis-aligned and every cell it passes is in the decomposition cell
        for a, b in itertools.pairwise(pts):
            assert (a[0] == b[0]) != (a[1] == b[1])
            rr = np.arange(min(a[0], b[0]), max(a[0], b[0]) + 1)
            cc = np.arange(min(a[1], b[1]), max(a[1], b[1]) + 1)
            assert np.all(mask[np.ix_(rr, cc)])
        # lanes 3 wide cover every column of the cell within one column
        lane_cols = np.unique(pts[:, 1])
        assert np.all(np.abs(cell.cols[:, None] - lane_cols[None, :]).min(axis=1) <= 1)
