"""The hierarchical team planner (Algorithm 1): exact cases and team properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from teamsearch.errors import PlanningError
from teamsearch.geometry import Frame
from teamsearch.planning import (
    HierarchicalPlanner,
    PlannerConfig,
    PlanningView,
    RobotSpec,
    RobotState,
    TeamPlan,
    densify,
    fov_mask,
    information_gain,
)

PAPER = HierarchicalPlanner(PlannerConfig.paper())
"""Algorithm 1 as the paper preset: these tests check the paper's properties."""
RNG = np.random.default_rng(0)


def _robot(name: str, rank: int, x: float, y: float, *, speed: float = 1.0,
           fov: float = 1.0, radius: float = 0.0) -> RobotState:
    return RobotState(RobotSpec(name, speed, fov, 3.0, radius, rank=rank), x, y)


def _two_corridors() -> PlanningView:
    """A known start room (cols 0-3) opening on two corridors (rows 2-4 and 6-8) that are
    known up to col 6 and unknown beyond, separated by a wall on row 5."""
    occ = np.full((11, 25), 100, dtype=np.int8)
    occ[2:9, 0:4] = 0
    occ[2:5, 4:7] = 0
    occ[6:9, 4:7] = 0
    occ[2:5, 7:] = -1
    occ[6:9, 7:] = -1
    return PlanningView.from_arrays(Frame(0.0, 0.0, 1.0, 11, 25), occ)


def _corridor(plan_goal_y: float) -> str:
    return "top" if plan_goal_y > 5.0 else "bottom"


def _collision_free(view: PlanningView, waypoints: np.ndarray) -> bool:
    cells = view.frame.world_to_cell(densify(waypoints, view.frame.resolution_m / 20))
    return not bool(np.any(view.known.occupied_mask[cells[:, 0], cells[:, 1]]))


def test_follower_takes_the_other_corridor() -> None:
    view = _two_corridors()
    robots = [_robot("leader", 1, 1.5, 5.5), _robot("follower", 2, 1.5, 5.5)]
    plan = PAPER.plan(view, robots, RNG)
    lead, foll = plan.for_robot("leader"), plan.for_robot("follower")
    assert lead.ok and foll.ok
    assert lead.goal_xy is not None and foll.goal_xy is not None
    assert _corridor(lead.goal_xy[1]) != _corridor(foll.goal_xy[1])
    assert foll.information_gain_bits > 0
    # without the hierarchy both pick the same corridor
    alone = HierarchicalPlanner(coordinate=False, name="independent").plan(view, robots, RNG)
    goals = [p.goal_xy for p in alone.plans]
    assert goals[0] is not None and goals[1] is not None
    assert _corridor(goals[0][1]) == _corridor(goals[1][1])
    for p in (*plan.plans, *alone.plans):
        assert _collision_free(view, p.waypoints_xy)


def test_robot_inside_obstacle_is_an_error_naming_it() -> None:
    view = _two_corridors()
    with pytest.raises(PlanningError, match=r"'bob' at \(10\.500, 5\.500\)"):
        PAPER.plan(view, [_robot("bob", 1, 10.5, 5.5)], RNG)
    with pytest.raises(PlanningError, match="outside"):
        PAPER.plan(view, [_robot("bob", 1, -3.0, 5.5)], RNG)
    with pytest.raises(PlanningError, match="unique"):
        PAPER.plan(view, [_robot("a", 1, 1.5, 5.5), _robot("a", 2, 1.5, 4.5)],
                                   RNG)


def test_no_plan_status_with_reason() -> None:
    occ = np.full((9, 9), -1, dtype=np.int8)
    occ[2:7, 2:7] = 100
    occ[3:6, 3:6] = 0          # a sealed free pocket
    view = PlanningView.from_arrays(Frame(0.0, 0.0, 1.0, 9, 9), occ)
    plan = PAPER.plan(view, [_robot("a", 1, 4.5, 4.5)], RNG)
    (p,) = plan.plans
    assert p.status == "no-plan" and "reachable" in p.reason and p.waypoints_xy.shape == (0, 2)
    known = np.zeros((5, 5), dtype=np.int8)
    plan = PAPER.plan(PlanningView.from_arrays(Frame(0, 0, 1.0, 5, 5), known),
                                      [_robot("a", 1, 2.5, 2.5)], RNG)
    assert plan.plans[0].status == "no-plan" and "no frontier" in plan.plans[0].reason


def test_no_frontier_global_waypoints_still_drive() -> None:
    occ = np.full((12, 12), -1, dtype=np.int8)  # nothing known yet: no frontier at all
    view = PlanningView.from_arrays(Frame(0.0, 0.0, 1.0, 12, 12), occ)
    plan = PAPER.plan(view, [_robot("a", 1, 1.5, 1.5)], RNG)
    p = plan.plans[0]
    assert p.ok and p.chosen_candidate is not None and p.chosen_candidate.kind == "global"
    assert p.information_gain_bits > 0


def test_heterogeneous_team_speed_and_coverage() -> None:
    view = _two_corridors()
    fast = _robot("fast", 1, 1.5, 5.5, speed=2.0, fov=1.0)
    slow = _robot("slow", 2, 1.5, 5.5, speed=0.5, fov=0.0)
    plan = HierarchicalPlanner(PlannerConfig.paper(horizon_s=4.0)).plan(view, [slow, fast], RNG)
    assert [p.robot for p in plan.plans] == ["fast", "slow"]  # rank order
    cf = plan.for_robot("fast").chosen_candidate
    cs = plan.for_robot("slow").chosen_candidate
    assert cf is not None and cs is not None
    # horizon 4 s: the fast robot samples every 2 m up to 8 m, the slow one every 0.5 m up
    # to 2 m; both give at most 4 samples, the far candidates exactly 4
    for p, ds in ((plan.for_robot("fast"), 2.0), (plan.for_robot("slow"), 0.5)):
        counts = [len(c.samples_xy) for c in p.candidates]
        assert max(counts) == 4
        for c in p.candidates:
            arc = np.hypot(*np.diff(np.concatenate([c.waypoints_xy[:1], c.samples_xy]),
                                    axis=0).T)
            assert np.all(arc <= ds + 1e-9)
            if c.length_m >= 4 * ds:
                assert len(c.samples_xy) == 4
    # the slow robot sees a single cell per sample: IG ≤ number of samples
    assert cs.information_gain_bits <= len(cs.samples_xy)
    assert cf.information_gain_bits >= 0


def test_target_objective_uses_belief_mass_times_pd() -> None:
    view0 = _two_corridors()
    p = np.zeros(view0.frame.shape)
    p[3, 16] = 1.0  # the target is next to the bottom corridor's waypoint
    view = PlanningView.from_arrays(view0.frame, view0.known.occupancy, target_probability=p)
    robot = RobotState(RobotSpec("a", 1.0, 1.0, 3.0, 0.0, rank=1, detection_probability=0.8),
                       1.5, 5.5)
    cfg = PlannerConfig.paper(objective="target", horizon_s=30.0, travel_cost_weight=0.001)
    plan = HierarchicalPlanner(cfg).plan(view, [robot], RNG).plans[0]
    assert plan.goal_xy is not None and _corridor(plan.goal_xy[1]) == "bottom"
    assert plan.information_gain_bits == pytest.approx(0.8)


def _random_view(seed: int) -> PlanningView:
    g = np.random.default_rng(seed)
    occ = np.where(g.random((16, 16)) < 0.15, 100, -1).astype(np.int8)
    occ[g.random((16, 16)) < 0.3] = 0
    occ[0:4, 0:4] = 0
    ent = np.where(occ == -1, 1.0, 0.0) * g.uniform(0.2, 1.0, (16, 16))
    return PlanningView.from_arrays(Frame(0.0, 0.0, 0.5, 16, 16), occ, entropy_bits=ent)


def _team(n: int, seed: int) -> list[RobotState]:
    g = np.random.default_rng(seed + 1)
    return [
        _robot(f"r{i}", i + 1, float(g.uniform(0.1, 1.9)), float(g.uniform(0.1, 1.9)),
               speed=float(g.uniform(0.3, 1.5)), fov=float(g.uniform(0.0, 1.5)),
               radius=float(g.choice([0.0, 0.2])))
        for i in range(n)
    ]


@settings(max_examples=25)
@given(st.integers(0, 10_000), st.integers(1, 4))
def test_team_properties(seed: int, n: int) -> None:
    """Algorithm 1's properties (the paper preset: plain argmax U, no allocation)."""
    view = _random_view(seed)
    robots = _team(n + 1, seed)
    planner = HierarchicalPlanner(PlannerConfig.paper(horizon_s=6.0))
    plan = planner.plan(view, robots[:n], RNG)
    bigger = planner.plan(view, robots, RNG)
    # adding a (lowest-ranked) robot never lowers the team's IG, and leaves the others' plans
    assert bigger.total_information_gain_bits >= plan.total_information_gain_bits - 1e-9
    for a, b in zip(plan.plans, bigger.plans, strict=False):
        assert a.goal_xy == b.goal_xy
    claimed = np.zeros(view.frame.shape, dtype=bool)
    for robot, p in zip(sorted(robots, key=lambda r: r.spec.rank), bigger.plans, strict=True):
        assert p.robot == robot.spec.name
        h = int(np.floor(robot.spec.fov_half_width_m / view.frame.resolution_m + 1e-9))
        c = p.chosen_candidate
        if c is None:
            assert p.status == "no-plan" and p.reason
            continue
        assert c.utility == max(x.utility for x in p.candidates)
        cells = view.frame.world_to_cell(c.samples_xy)
        # the follower's IG counts no cell claimed by the robots above it
        assert p.information_gain_bits == pytest.approx(
            information_gain(cells, h, view.entropy_bits, claimed), abs=1e-9)
        assert p.information_gain_bits >= 0.0
        assert _collision_free(view, p.waypoints_xy)
        claimed |= fov_mask(cells, h, view.frame.shape)


def test_deterministic_and_inputs_untouched() -> None:
    view = _random_view(3)
    robots = _team(3, 3)
    before = view.entropy_bits.copy()
    a: TeamPlan = PAPER.plan(view, robots, np.random.default_rng(1))
    b: TeamPlan = PAPER.plan(view, robots, np.random.default_rng(2))
    assert [p.waypoints_xy.tolist() for p in a.plans] == [p.waypoints_xy.tolist() for p in b.plans]
    assert np.array_equal(view.entropy_bits, before)
    with pytest.raises(ValueError):
        a.plans[0].waypoints_xy[0, 0] = 1.0


def test_coarse_search_grid_gives_collision_free_paths_on_the_fine_map() -> None:
    g = np.random.default_rng(5)
    occ = np.full((41, 43), -1, dtype=np.int8)
    occ[5:30, 5:30] = 0
    for _ in range(6):  # known rectangular obstacles inside the explored part
        r, c = g.integers(8, 26, 2)
        occ[r : r + 3, c : c + 2] = 100
    occ[10:14, 10:14] = 0  # keep the robots' start blocks free
    view = PlanningView.from_arrays(Frame(0.0, 0.0, 0.25, 41, 43), occ)
    robots = [_robot("a", 1, 2.9, 2.9, radius=0.1), _robot("b", 2, 3.1, 3.2, fov=0.5)]
    cfg = PlannerConfig.paper(search_downsample=3, horizon_s=8.0)
    plan = HierarchicalPlanner(cfg).plan(view, robots, RNG)
    claimed = np.zeros(view.frame.shape, dtype=bool)
    for robot, p in zip(robots, plan.plans, strict=True):
        assert p.ok, p.reason
        assert _collision_free(view, p.waypoints_xy)
        c = p.chosen_candidate
        assert c is not None and c.path.length > 0
        goal_xy = view.frame.cell_to_world([c.goal_cell])[0]
        np.testing.assert_allclose(p.waypoints_xy[-1], goal_xy)  # ends on the fine goal
        h = int(robot.spec.fov_half_width_m / 0.25 + 1e-9)
        assert p.information_gain_bits == pytest.approx(
            information_gain(c.sample_cells, h, view.entropy_bits, claimed))
        claimed |= fov_mask(c.sample_cells, h, view.frame.shape)


def test_occlusion_aware_planning_keeps_the_corridor_split() -> None:
    view = _two_corridors()
    robots = [_robot("leader", 1, 1.5, 5.5, fov=2.0), _robot("follower", 2, 1.5, 5.5, fov=2.0)]
    cfg = PlannerConfig.paper(occlusion=True)
    plan = HierarchicalPlanner(cfg).plan(view, robots, RNG)
    lead, foll = plan.for_robot("leader"), plan.for_robot("follower")
    assert lead.goal_xy is not None and foll.goal_xy is not None
    assert _corridor(lead.goal_xy[1]) != _corridor(foll.goal_xy[1])
    optimistic = PAPER.plan(view, robots, RNG).for_robot("leader")
    # walls hide part of every square: the occlusion-aware IG is never larger
    assert lead.information_gain_bits <= optimistic.information_gain_bits + 1e-9


@given(arrays(np.int64, st.tuples(st.integers(1, 13), st.integers(1, 13)),
              elements=st.integers(0, 4)), st.integers(1, 4))
def test_coarse_search_grid_is_the_blockwise_all_and_max(levels: np.ndarray, f: int) -> None:
    from teamsearch.planning.pathbatch import _coarsen

    passable = levels > 0
    cost = np.array([1.0, 1.0, 2.0, 3.5, np.inf])[levels]
    cp, cc = _coarsen(passable, cost, f)
    rows, cols = levels.shape
    R, C = -(-rows // f), -(-cols // f)
    assert cp.shape == cc.shape == (R, C)
    for br in range(R):
        for bc in range(C):
            block = (slice(br * f, (br + 1) * f), slice(bc * f, (bc + 1) * f))
            whole = (br + 1) * f <= rows and (bc + 1) * f <= cols
            assert cp[br, bc] == (whole and bool(passable[block].all()))
            assert cc[br, bc] == (float(cost[block].max()) if whole else np.inf)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from([1, 3]), st.sampled_from([0.0, 0.4]))
def test_planner_search_equals_the_public_tree_search(seed: int, f: int, radius: float) -> None:
    """The planner's lean search (grid checked once, results read from the workspace, the
    bounded-then-unbounded rule) gives each goal exactly the distance and path of the public
    ``shortest_path_tree`` on the same search grid."""
    from teamsearch.planning.candidates import PlanContext
    from teamsearch.planning.paths import shortest_path_tree

    rng = np.random.default_rng(seed)
    rows, cols = int(rng.integers(8, 30)), int(rng.integers(8, 30))
    occ = np.where(rng.random((rows, cols)) < 0.2, 100, 0).astype(np.int8)
    occ[rng.random((rows, cols)) < 0.4] = -1
    free = np.argwhere(occ != 100)
    if len(free) < 3:
        return
    view = PlanningView.from_arrays(Frame(0.0, 0.0, 0.5, rows, cols), occ)
    picks = free[rng.choice(len(free), size=3, replace=False)]
    robots = [_robot(f"r{k}", k + 1, 0.5 * c + 0.25, 0.5 * r + 0.25, speed=0.3 + 0.3 * k,
                     radius=radius) for k, (r, c) in enumerate(picks.tolist())]
    ctx = PlanContext(view, PlannerConfig.paper(search_downsample=f, horizon_s=4.0), robots)
    for robot in ctx.robots:
        goals, _ = ctx.goal_set(robot)
        if goals.shape[0] == 0:
            continue
        grid = ctx.grid(ctx.inflation_m(robot))
        dist, _ = ctx.search(robot, goals)
        batch = ctx.geometry(robot, goals)
        sr, sc = ctx.starts[robot.name]
        start = (sr // grid.factor, sc // grid.factor)
        passable = grid.passable.copy()
        passable[start] = True
        gs = goals // grid.factor
        bound = (ctx.config.search_radius_factor * robot.spec.max_speed_mps
                 * ctx.config.horizon_s / grid.frame.resolution_m)
        near = np.hypot(gs[:, 0] - start[0], gs[:, 1] - start[1]) <= bound
        tree = None
        if near.any():
            tree = shortest_path_tree(passable, start, goals=gs[near], cost=grid.cost,
                                      max_length=bound)
            if not np.isfinite(tree.distance_at(gs)).any():
                tree = None
        if tree is None:
            tree = shortest_path_tree(passable, start, goals=gs, cost=grid.cost)
        np.testing.assert_array_equal(dist, tree.distance_at(gs))
        for k in np.flatnonzero(batch.reached).tolist():
            path = tree.path_to(gs[k])
            assert path is not None
            np.testing.assert_array_equal(batch.path_cells_of(k), path.cells)


# ------------------------------------------------------------------ greedy assignment
@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(2, 4))
def test_the_first_to_choose_is_the_robot_whose_path_is_worth_most(seed: int, n: int) -> None:
    """The robot planned first sees no claims, so its plan is its plan alone; greedy picks
    the robot whose plan alone is worth most, so the team's best utility equals the best of
    the robots planning alone. No robot's utility exceeds its own plan alone (claims only
    take value away), in either order. The plans come back in rank order."""
    view, robots = _random_view(seed), _team(n, seed)
    solo = HierarchicalPlanner(coordinate=False).plan(view, robots, RNG)
    alone = {p.robot: p for p in solo.plans}
    greedy = HierarchicalPlanner(PlannerConfig(assignment="greedy")).plan(view, robots, RNG)
    rank = HierarchicalPlanner().plan(view, robots, RNG)
    assert [p.robot for p in greedy.plans] == [r.spec.name for r in robots]
    solo_ok = [p for p in alone.values() if p.ok]
    if solo_ok:
        best = max(p.utility for p in solo_ok)
        assert max(p.utility for p in greedy.plans if p.ok) == pytest.approx(best, abs=1e-9)
    for plan in (greedy, rank):
        for p in plan.plans:
            if p.ok and alone[p.robot].ok:
                assert p.utility <= alone[p.robot].utility + 1e-9


def test_one_robot_plans_the_same_in_either_order() -> None:
    view, robots = _random_view(3), _team(1, 3)
    a = HierarchicalPlanner(PlannerConfig(assignment="greedy")).plan(view, robots, RNG).plans[0]
    b = HierarchicalPlanner().plan(view, robots, RNG).plans[0]
    assert a.goal_xy == b.goal_xy and a.utility == b.utility


def test_a_leader_does_not_take_the_room_beside_its_follower() -> None:
    """A known 30 x 10 m hall with an unsearched room at each end: the east one (x 24-29.5 m)
    3 m from the follower, the west one (x 0.5-4 m) 10 m from the leader, which stands 10 m
    from the east one too. In rank order the leader takes the east room, worth more to it,
    and the follower is left its leftovers (6 bits); greedy lets the follower, whose path to
    the east room is worth most, choose first, the leader takes the west room, and the team
    is worth more."""
    occ = np.zeros((20, 60), np.int8)
    occ[[0, -1], :] = 100
    occ[:, [0, -1]] = 100
    unsearched = np.zeros(occ.shape, dtype=bool)
    unsearched[1:19, 1:8] = True
    unsearched[1:19, 48:59] = True
    view = PlanningView.from_arrays(Frame(0.0, 0.0, 0.5, 20, 60), occ, unsearched=unsearched)
    team = [RobotState(RobotSpec("lead", 1.0, 1.0, 2.0, 0.1, rank=1), 14.0, 5.0),
            RobotState(RobotSpec("follow", 1.0, 1.0, 2.0, 0.1, rank=2), 21.0, 5.0)]
    rank = HierarchicalPlanner().plan(view, team, RNG)
    greedy = HierarchicalPlanner(PlannerConfig(assignment="greedy")).plan(view, team, RNG)
    assert rank.for_robot("lead").goal_xy[0] > 24.0  # the leader takes the east room
    assert greedy.for_robot("follow").goal_xy[0] > 24.0
    assert greedy.for_robot("lead").goal_xy[0] < 4.0
    assert (sum(p.utility for p in greedy.plans)
            > sum(p.utility for p in rank.plans) + 10.0)


def test_assignment_is_validated() -> None:
    with pytest.raises(ValueError, match="assignment"):
        PlannerConfig(assignment="auction")  # type: ignore[arg-type]
