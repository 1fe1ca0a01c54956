"""Distinct goals (issue 9, item 3): a follower never gets a goal inside the claimed fields of
view of the robots above it, nor within their goals' FOV, while another reachable candidate
exists — from the first plan on, also for a team that starts together at one point."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.geometry import Frame
from teamsearch.planning import (
    HierarchicalPlanner,
    PlannerConfig,
    PlanningView,
    RobotSpec,
    RobotState,
    TeamPlan,
    fov_mask,
    make_planner,
)

RNG = np.random.default_rng(0)


def _taken_violations(view: PlanningView, robots: list[RobotState], plan: TeamPlan) -> list[str]:
    """Followers whose goal lies in the cells taken by the robots above them although one of
    their candidates lies outside."""
    shape = view.frame.shape
    taken = np.zeros(shape, dtype=bool)
    bad = []
    by_name = {r.spec.name: r for r in robots}
    for p in plan.plans:
        robot = by_name[p.robot]
        h = int(np.floor(robot.spec.fov_half_width_m / view.frame.resolution_m + 1e-9))
        c = p.chosen_candidate
        if c is None:
            continue
        free = [x for x in p.candidates if not taken[x.goal_cell]]
        if free and taken[c.goal_cell]:
            bad.append(p.robot)
        taken |= fov_mask(c.sample_cells, h, shape)
        r0, c0 = c.goal_cell
        taken[max(r0 - h, 0): r0 + h + 1, max(c0 - h, 0): c0 + h + 1] = True
    return bad


def _open_room_view() -> PlanningView:
    occ = np.full((40, 40), -1, np.int8)  # 20 m x 20 m, unknown around a seen 4 m square
    occ[2:10, 2:10] = 0
    return PlanningView.from_arrays(Frame(0.0, 0.0, 0.5, 40, 40), occ)


def _together(n: int, xy: float) -> list[RobotState]:
    return [RobotState(RobotSpec(f"r{i + 1}", 1.0, 1.0, 2.0, 0.0, rank=i + 1), xy, xy)
            for i in range(n)]


def test_team_starting_at_one_point_gets_distinct_goals() -> None:
    for view, xy in ((_open_room_view(), 3.0), (_random_view(0), 1.25)):
        robots = _together(3, xy=xy)
        plan = HierarchicalPlanner(PlannerConfig(distinct_goals=True)).plan(view, robots, RNG)
        goals = [p.goal_xy for p in plan.plans]
        assert all(p.ok for p in plan.plans)
        assert len(set(goals)) == 3
        assert _taken_violations(view, robots, plan) == []


def test_paper_preset_stacks_goals_and_the_check_sees_it() -> None:
    """The check can fail: with the paper's plain argmax the third robot of a team at one
    point gets the leader's very goal on this map."""
    view = _random_view(0)
    robots = _together(3, xy=1.25)
    plan = make_planner("paper").plan(view, robots, RNG)
    assert plan.plans[0].goal_xy == plan.plans[2].goal_xy
    assert _taken_violations(view, robots, plan) != []


def _random_view(seed: int) -> PlanningView:
    g = np.random.default_rng(seed)
    occ = np.where(g.random((24, 24)) < 0.12, 100, -1).astype(np.int8)
    occ[g.random((24, 24)) < 0.3] = 0
    occ[0:5, 0:5] = 0
    return PlanningView.from_arrays(Frame(0.0, 0.0, 0.5, 24, 24), occ)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.integers(2, 4), st.booleans())
def test_no_follower_goal_in_a_leader_view(seed: int, n: int, together: bool) -> None:
    view = _random_view(seed)
    g = np.random.default_rng(seed + 1)
    robots = [RobotState(RobotSpec(f"r{i}", float(g.uniform(0.3, 1.5)),
                                   float(g.uniform(0.5, 1.5)), 2.0, 0.0, rank=i + 1),
                         1.25 if together else float(g.uniform(0.1, 2.4)),
                         1.25 if together else float(g.uniform(0.1, 2.4)))
              for i in range(n)]
    for cfg in (PlannerConfig(distinct_goals=True),
                PlannerConfig(distinct_goals=True, allocation_share=0.3)):
        plan = HierarchicalPlanner(cfg).plan(view, robots, RNG)
        assert _taken_violations(view, robots, plan) == []


def test_in_the_tail_a_follower_left_nothing_goes_to_another_pocket() -> None:
    """The tail of a search: two small unsearched pockets at the two ends of a known 20 m
    corridor, two robots side by side near the west one. The leader takes the west pocket;
    its claims leave the follower nothing new there. Without ``tail_spread`` the follower's
    every candidate is worth 0 bits and it follows the leader to the nearest goal; with it,
    it heads for the east pocket."""
    occ = np.zeros((10, 200), np.int8)
    occ[[0, -1], :] = 100
    unsearched = np.zeros(occ.shape, dtype=bool)
    unsearched[3:7, 2:6] = True  # 4 m from the robots
    unsearched[3:7, 194:198] = True  # 15 m from them
    view = PlanningView.from_arrays(Frame(0.0, 0.0, 0.1, 10, 200), occ, unsearched=unsearched)
    team = [RobotState(RobotSpec(n, 1.0, 1.0, 2.0, 0.1, rank=k + 1), 4.5, 0.5)
            for k, n in enumerate(("lead", "follow"))]
    for spread, east in ((False, False), (True, True)):
        plan = HierarchicalPlanner(PlannerConfig(tail_spread=spread)).plan(view, team, RNG)
        lead, follow = plan.for_robot("lead"), plan.for_robot("follow")
        assert lead.ok and follow.ok
        assert lead.goal_xy[0] < 1.0  # the west pocket
        assert (follow.goal_xy[0] > 15.0) == east, (spread, follow.goal_xy)
