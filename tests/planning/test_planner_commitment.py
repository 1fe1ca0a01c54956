"""Travel cost priced at the robot's information rate, goal commitment, frame-as-wall search,
and the lawnmower's enterable sweep."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teamsearch.geometry import Frame
from teamsearch.planning import (
    HierarchicalPlanner,
    PlannerConfig,
    PlanningView,
    RobotSpec,
    RobotState,
    make_planner,
)
from teamsearch.planning.candidates import PlanContext, argmax_utility
from teamsearch.planning.paths import traversal_cost

RNG = np.random.default_rng(0)


def _corridor(res: float, *, right_free_m: float = 1.0) -> PlanningView:
    """A 41 m x 9 m strip: known free from x = 10 m to x = 30 + ``right_free_m`` m, unknown
    at both ends (the right end is the smaller by ``right_free_m``)."""
    k = round(1.0 / res)
    occ = np.full((9 * k, 41 * k), -1, dtype=np.int8)
    occ[:, 10 * k : round((30 + right_free_m) * k)] = 0
    return PlanningView.from_arrays(Frame(0.0, 0.0, res, 9 * k, 41 * k), occ)


def _robot(x: float, y: float, goal: tuple[float, float] | None = None, *,
           fov: float = 1.5) -> RobotState:
    return RobotState(RobotSpec("a", 1.0, fov, 3.0, 0.0, rank=1), x, y, goal_xy=goal)


def test_cost_is_travel_time_priced_at_the_robots_information_rate() -> None:
    # c(s) = w · (|s| / v) · (2 a v / δ²) · 1 bit, for every candidate, at two resolutions
    for res in (1.0, 0.5):
        view = _corridor(res)
        cfg = PlannerConfig.paper(travel_cost_weight=0.7, goal_hysteresis=0.0)
        robot = RobotState(RobotSpec("a", 0.8, 1.5, 3.0), 20.2, 4.3)
        ctx = PlanContext(view, cfg, [robot])
        assert ctx.information_rate(robot) == pytest.approx(2 * 1.5 * 0.8 / res**2)
        cands = ctx.candidates(robot, ctx.new_ledger())
        assert cands
        for c in cands:
            rate = 2 * 1.5 * 0.8 / res**2
            assert c.cost == pytest.approx(0.7 * c.length_m / 0.8 * rate)
            assert c.utility == pytest.approx(c.information_gain_bits - c.cost)


def test_same_world_at_two_resolutions_chooses_the_same_goal() -> None:
    """A near small unknown pocket against a large far region: the choice, and U per square
    metre, must not depend on the grid resolution."""
    chosen = []
    for res in (0.5, 0.25):
        k = round(1.0 / res)
        occ = np.zeros((12 * k, 40 * k), dtype=np.int8)
        occ[4 * k : 8 * k, 0 : 3 * k] = -1          # a small pocket 3 m to the left
        occ[:, 28 * k :] = -1                       # a large region 22 m to the right
        view = PlanningView.from_arrays(Frame(0.0, 0.0, res, 12 * k, 40 * k), occ)
        plan = HierarchicalPlanner(PlannerConfig.paper(goal_hysteresis=0.0)).plan(
            view, [_robot(6.1, 6.1)], RNG)
        p = plan.plans[0]
        assert p.ok and p.goal_xy is not None
        chosen.append((p.goal_xy, p.utility * res**2))  # U in bits · m² per cell area
    (g1, u1), (g2, u2) = chosen
    assert (g1[0] < 6.1) == (g2[0] < 6.1)
    assert math.hypot(g1[0] - g2[0], g1[1] - g2[1]) < 1.5
    assert u2 == pytest.approx(u1, rel=0.25)


def test_commitment_keeps_a_goal_that_is_only_marginally_worse() -> None:
    view = _corridor(1.0)
    free = PlannerConfig.paper(goal_hysteresis=0.0)
    plan = HierarchicalPlanner(free).plan(view, [_robot(20.0, 4.5)], RNG).plans[0]
    assert plan.goal_xy is not None and plan.goal_xy[0] < 20.0  # the larger left end wins
    right = max((c for c in plan.candidates if c.waypoints_xy[-1, 0] > 20.0),
                key=lambda c: c.utility)
    goal = (float(right.waypoints_xy[-1, 0]), float(right.waypoints_xy[-1, 1]))
    margin = plan.utility - right.utility
    assert margin > 0
    ctx = PlanContext(view, PlannerConfig.paper(goal_hysteresis=1.0), [_robot(20.0, 4.5, goal)])
    bonus = ctx.commitment_bits(ctx.robots[0])
    # a commitment just above the margin keeps the current goal, just below lets it go
    for h, keeps in ((1.01 * margin / bonus, True), (0.99 * margin / bonus, False)):
        cfg = PlannerConfig.paper(goal_hysteresis=h)
        p = HierarchicalPlanner(cfg).plan(view, [_robot(20.0, 4.5, goal)], RNG).plans[0]
        cc = p.chosen_candidate
        assert cc is not None and (cc.kind == "current") == keeps
        assert p.goal_xy is not None and (p.goal_xy[0] > 20.0) == keeps
        # the bonus steers the choice only: the reported U is still IG − c
        assert p.utility == pytest.approx(cc.information_gain_bits - cc.cost)
    # without a reported goal (or with commitment off) the planner is the memoryless argmax
    again = HierarchicalPlanner(PlannerConfig.paper(goal_hysteresis=0.0)).plan(
        view, [_robot(20.0, 4.5, goal)], RNG).plans[0]
    assert again.goal_xy == plan.goal_xy


def test_commitment_drops_a_goal_the_robot_has_reached() -> None:
    view = _corridor(1.0)
    robot = _robot(20.0, 4.5, (21.0, 4.5))  # within the FOV half-width of its goal
    ctx = PlanContext(view, PlannerConfig.paper(goal_hysteresis=10.0), [robot])
    assert ctx.current_goal(ctx.robots[0]).shape == (0, 2)
    p = HierarchicalPlanner(PlannerConfig.paper(goal_hysteresis=10.0)).plan(view, [robot], RNG)
    assert all(c.kind != "current" for c in p.plans[0].candidates)


def test_argmax_commitment_ties_and_validation() -> None:
    z = np.zeros((1, 2))
    from teamsearch.planning.types import Candidate

    def cand(kind: str, u: float) -> Candidate:
        return Candidate(kind, (0, 0), z.astype(np.int64), z, z, u, 0.0, u, 0.0)  # type: ignore[arg-type]

    cands = [cand("global", 5.0), cand("current", 4.0), cand("local", 6.0)]
    assert argmax_utility(cands) == 2
    assert argmax_utility(cands, 2.0) == 1      # 4 + 2 = 6 ties the best: current wins
    assert argmax_utility(cands, 1.9) == 2
    with pytest.raises(ValueError, match="goal_hysteresis"):
        PlannerConfig.paper(goal_hysteresis=-0.1)
    with pytest.raises(ValueError, match="goal_xy"):
        RobotState(RobotSpec("a", 1.0, 1.0, 2.0), 0.0, 0.0, goal_xy=(math.nan, 0.0))


def test_frame_is_wall_keeps_paths_a_radius_from_the_border() -> None:
    known = PlanningView.from_arrays(Frame(0.0, 0.0, 0.25, 8, 12),
                                     np.zeros((8, 12), np.int8)).known
    open_ = traversal_cost(known, inflation_radius_m=0.3)
    walled = traversal_cost(known, inflation_radius_m=0.3, frame_is_wall=True)
    assert np.all(open_ == 1.0)
    # centre distance to the outside cells' centres (k + 1)·0.25 < 0.3 + 0.125 blocks k = 0
    band = np.zeros((8, 12), bool)
    band[[0, -1], :] = True
    band[:, [0, -1]] = True
    np.testing.assert_array_equal(np.isinf(walled), band)
    # the planner's default follows it: every path cell keeps off the band
    occ = np.full((8, 12), -1, np.int8)
    occ[2:6, 2:6] = 0
    view = PlanningView.from_arrays(Frame(0.0, 0.0, 0.25, 8, 12), occ)
    robot = RobotState(RobotSpec("a", 1.0, 0.5, 2.0, 0.3), 1.0, 1.0)
    plan = HierarchicalPlanner(PlannerConfig.paper()).plan(view, [robot], RNG).plans[0]
    assert plan.ok
    cells = view.frame.world_to_cell(plan.waypoints_xy[1:])
    assert not band[cells[:, 0], cells[:, 1]].any()


def test_lawnmower_enters_its_cells_where_the_robot_fits() -> None:
    """Nothing known but a patch round the robot: the one decomposition cell's lanes end on
    the frame's border, inside the inflation band; the sweep must still be planned, through
    cells the robot can enter (before, the entry lay in the band: 'no plan', and an episode
    ended as 'exhausted')."""
    res = 0.25
    occ = np.full((40, 40), -1, np.int8)
    occ[16:24, 16:24] = 0
    view = PlanningView.from_arrays(Frame(0.0, 0.0, res, 40, 40), occ)
    robot = RobotState(RobotSpec("a", 1.0, 1.0, 2.0, 0.3), 5.0, 5.0)
    plan = make_planner("lawnmower").plan(view, [robot], RNG).plans[0]
    assert plan.ok and len(plan.waypoints_xy) > 3
    ctx = PlanContext(view, PlannerConfig.paper(), [robot])
    ok = ctx.grid(0.3).enterable_fine
    cells = view.frame.world_to_cell(plan.waypoints_xy[1:])
    assert ok[cells[:, 0], cells[:, 1]].all()
