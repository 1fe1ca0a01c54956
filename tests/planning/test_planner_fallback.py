"""Never give up early (issue 8, item 4): ``no-plan`` only when no reachable unsearched free
cell is left to look at."""

from __future__ import annotations

import numpy as np
import pytest

from teamsearch.geometry import Frame
from teamsearch.planning import (
    HierarchicalPlanner,
    PlannerConfig,
    PlanningView,
    RobotSpec,
    RobotState,
    candidates,
    make_planner,
)
from teamsearch.sensing import visible_cells

RNG = np.random.default_rng(0)
ROBOT = RobotSpec("a", 1.0, 1.0, 2.0, 0.2, rank=1)


def _two_rooms() -> PlanningView:
    """Two 3 m rooms at 0.1 m joined by a 0.5 m door; the east room is unknown."""
    occ = np.full((30, 60), -1, np.int8)
    occ[:, :30] = 0
    occ[:, 30] = 100
    occ[10:15, 30] = 0  # the door: only its middle row keeps the robot's radius from the jambs
    return PlanningView.from_arrays(Frame(0.0, 0.0, 0.1, 30, 60), occ)


def test_door_closed_by_the_coarse_search_grid_is_passed_on_the_fine_one() -> None:
    view = _two_rooms()
    robot = RobotState(ROBOT, 1.0, 1.5)
    coarse = dict(search_downsample=2)
    paper = HierarchicalPlanner(PlannerConfig.paper(**coarse)).plan(view, [robot], RNG)
    assert paper.plans[0].status == "no-plan"  # the check can fail: the paper gives up here
    fallback = HierarchicalPlanner(PlannerConfig(fallback=True, **coarse))
    plan = fallback.plan(view, [robot], RNG).plans[0]
    assert plan.ok, plan.reason
    assert plan.waypoints_xy[:, 0].max() >= 2.9  # through the door


def test_pocket_seen_only_from_afar_is_still_visited() -> None:
    """A one-cell slot in a wall (too small a frontier, inside the inflation band) is the only
    unsearched cell: the robot heads for a cell that sees it instead of giving up."""
    occ = np.zeros((30, 30), np.int8)
    occ[:, 25:] = 100
    occ[15, 25] = -1  # the slot
    view = PlanningView.from_arrays(Frame(0.0, 0.0, 0.1, 30, 30), occ)
    robot = RobotState(ROBOT, 0.5, 0.5)
    cfg = dict(min_frontier_cells=3)
    assert HierarchicalPlanner(PlannerConfig.paper(**cfg)).plan(
        view, [robot], RNG).plans[0].status == "no-plan"
    fallback = HierarchicalPlanner(PlannerConfig(fallback=True, **cfg))
    plan = fallback.plan(view, [robot], RNG).plans[0]
    assert plan.ok, plan.reason
    gx, gy = plan.goal_xy or (0.0, 0.0)
    h = ROBOT.fov_half_width_m
    assert abs(gx - 2.55) <= h + 0.1 and abs(gy - 1.55) <= h + 0.1  # it sees the slot


def test_no_plan_when_nothing_is_left() -> None:
    occ = np.zeros((20, 20), np.int8)
    occ[:, 15:] = 100
    view = PlanningView.from_arrays(Frame(0.0, 0.0, 0.1, 20, 20), occ)
    plan = HierarchicalPlanner().plan(view, [RobotState(ROBOT, 0.5, 0.5)], RNG).plans[0]
    assert plan.status == "no-plan" and "unsearched" in plan.reason


def test_a_fallback_view_must_see_the_cell_not_only_be_near_it() -> None:
    """The only unsearched cell lies just past a wall, whose end is far away: the views
    nearest by path are behind the wall and blind to it (a robot stood at one for 340 s in a
    HouseExpo house). The fallback goes round to a view with a line of sight."""
    occ = np.zeros((30, 30), np.int8)
    occ[:22, 15] = 100  # a wall from the bottom edge up to row 21
    occ[10, 17] = -1  # the unsearched cell, just east of it
    view = PlanningView.from_arrays(Frame(0.0, 0.0, 0.1, 30, 30), occ)
    robot = RobotState(ROBOT, 0.55, 1.05)  # west of the wall
    cfg = dict(min_frontier_cells=20)  # its frontier (8 cells) is too small a cluster
    assert HierarchicalPlanner(PlannerConfig.paper(**cfg)).plan(
        view, [robot], RNG).plans[0].status == "no-plan"
    plan = HierarchicalPlanner(PlannerConfig(fallback=True, **cfg)).plan(
        view, [robot], RNG).plans[0]
    assert plan.ok, plan.reason
    gx, gy = plan.goal_xy or (0.0, 0.0)
    assert gx > 1.6, plan.goal_xy  # east of the wall, where the cell can be seen
    cells, _ = visible_cells(occ == 100, view.frame, gx, gy, ROBOT.fov_half_width_m,
                             ROBOT.range_m)
    assert (cells == [10, 17]).all(axis=1).any()


def test_a_robot_shut_in_by_its_full_inflation_squeezes_out_through_the_door() -> None:
    """A robot drove through a 0.6 m door while its jambs were unknown; now they are seen and
    its footprint (0.27 m: radius, margin and (√2 − 1)·res/2, as the simulator gives it)
    closes the door behind it. The fallback's last grid, 0.75 of the inflation, plans it out
    (on a held-out house all three robots were shut in a room like this until the end)."""
    occ = np.full((30, 60), -1, np.int8)
    occ[:, :30] = 0
    occ[:, 30] = 100
    occ[10:16, 30] = 0  # 6 cells: no cell centre keeps 0.27 m + res/2 from both jambs
    view = PlanningView.from_arrays(Frame(0.0, 0.0, 0.1, 30, 60), occ,
                                    unsearched=occ == -1)
    robot = RobotState(RobotSpec("a", 1.0, 1.0, 2.0, 0.2707, rank=1), 1.0, 1.5)
    assert HierarchicalPlanner(PlannerConfig.paper()).plan(view, [robot], RNG).plans[0].status \
        == "no-plan"
    plan = HierarchicalPlanner().plan(view, [robot], RNG).plans[0]
    assert plan.ok, plan.reason
    assert plan.waypoints_xy[:, 0].max() >= 3.1  # through the door, into the unknown room


BASELINES = ("nearest-frontier", "coordinated-frontier", "random-frontier", "lawnmower")


@pytest.mark.parametrize("name", BASELINES[:3])  # the lawnmower sweeps the slot's own cell
def test_a_baseline_does_not_give_up_on_a_pocket_seen_only_from_afar(name: str) -> None:
    """The slot of the test above: a baseline's frontier goals are all too small a cluster,
    and with the fallback (the default) it still heads for a view of the slot."""
    occ = np.zeros((30, 30), np.int8)
    occ[:, 25:] = 100
    occ[15, 25] = -1
    view = PlanningView.from_arrays(Frame(0.0, 0.0, 0.1, 30, 30), occ)
    robot = RobotState(ROBOT, 0.5, 0.5)
    off = make_planner(name, PlannerConfig(fallback=False, min_frontier_cells=3))
    assert off.plan(view, [robot], RNG).plans[0].status == "no-plan"  # it would give up
    plan = make_planner(name, PlannerConfig(min_frontier_cells=3)).plan(
        view, [robot], RNG).plans[0]
    assert plan.ok, plan.reason
    gx, gy = plan.goal_xy or (0.0, 0.0)
    h = ROBOT.fov_half_width_m
    assert abs(gx - 2.55) <= h + 0.1 and abs(gy - 1.55) <= h + 0.1


@pytest.mark.parametrize("name", BASELINES)
def test_a_baseline_shut_in_squeezes_out_through_the_door(name: str) -> None:
    occ = np.full((30, 60), -1, np.int8)
    occ[:, :30] = 0
    occ[:, 30] = 100
    occ[10:16, 30] = 0
    view = PlanningView.from_arrays(Frame(0.0, 0.0, 0.1, 30, 60), occ,
                                    unsearched=occ == -1)
    robot = RobotState(RobotSpec("a", 1.0, 1.0, 2.0, 0.2707, rank=1), 1.0, 1.5)
    assert make_planner(name, PlannerConfig(fallback=False)).plan(
        view, [robot], RNG).plans[0].status == "no-plan"
    plan = make_planner(name, PlannerConfig()).plan(view, [robot], RNG).plans[0]
    assert plan.ok, plan.reason
    assert plan.waypoints_xy[:, 0].max() >= 3.1


def test_a_45_degree_corridor_cut_by_its_inflation_is_driven_on_the_last_squeeze(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """A 45° corridor five cells wide along the diagonal at 0.2 m (about 0.7 m across): the
    inflated walls leave a staircase of cells linked only diagonally, which no path may take
    (no corner cutting), up to 0.75 of the inflation; the last squeeze, 0.5, opens it (a lone
    robot on willow_garage gave up at 2–10 % coverage in 9 of 20 episodes)."""
    n = 40
    occ = np.full((n, n), 100, np.int8)
    r, c = np.indices((n, n))
    occ[np.abs(r - c) <= 2] = 0
    occ[(r + c > n + 10) & (np.abs(r - c) <= 2)] = -1  # the corridor's far end is unknown
    view = PlanningView.from_arrays(Frame(0.0, 0.0, 0.2, n, n), occ, unsearched=occ == -1)
    robot = RobotState(RobotSpec("a", 1.0, 1.0, 2.0, 0.2914, rank=1), 1.1, 1.1)
    monkeypatch.setattr(candidates, "SQUEEZES", (0.75,))
    assert HierarchicalPlanner().plan(view, [robot], RNG).plans[0].status == "no-plan"
    monkeypatch.undo()
    plan = HierarchicalPlanner().plan(view, [robot], RNG).plans[0]
    assert plan.ok, plan.reason
    assert plan.waypoints_xy[:, 0].max() >= 5.0  # up the corridor, into the unknown
