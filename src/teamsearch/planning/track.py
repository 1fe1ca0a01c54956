"""A robot's path to a point: how a team converges on a target it has localised.

In continuous search (a moving target) the paper's robots converge on the target once they have
found it. :func:`plan_to_point` gives one robot the shortest path (A*, octile, Moving AI rules,
on the known map with obstacles inflated by the robot's radius and unknown cells at
``unknown_cost``) to the enterable cell nearest a point, e.g. the belief's mean.
"""

from __future__ import annotations

import math

import numpy as np

from teamsearch.planning.paths import shortest_path, traversal_cost
from teamsearch.planning.types import PlannerConfig, PlanningView, RobotPlan, RobotState

__all__ = ["plan_to_point"]


def plan_to_point(
    view: PlanningView, robot: RobotState, goal_xy: tuple[float, float], config: PlannerConfig
) -> RobotPlan:
    """The robot's shortest path to the enterable cell nearest ``goal_xy``.

    Returns:
        An ``ok`` plan whose waypoints start at the robot and follow the path's cell centres,
        or ``no-plan`` when the robot is off the map or no enterable cell is reachable.

    >>> from teamsearch.geometry import Frame
    >>> from teamsearch.planning.types import RobotSpec
    >>> occ = np.zeros((4, 8), np.int8); occ[:3, 4] = 100
    >>> v = PlanningView.from_arrays(Frame(0, 0, 1.0, 4, 8), occ)
    >>> r = RobotState(RobotSpec("r", 1.0, 1.0, 1.5, 0.0, 1), 0.5, 0.5)
    >>> p = plan_to_point(v, r, (6.5, 0.5), PlannerConfig())
    >>> p.ok, p.goal_xy, bool(p.waypoints_xy[:, 1].max() > 3)  # around the wall's end
    (True, (6.5, 0.5), True)
    """
    frame = view.frame
    inflation = robot.spec.radius_m if config.inflation_radius_m is None else (
        config.inflation_radius_m)
    cost = traversal_cost(view.known, inflation_radius_m=inflation,
                          unknown_cost=config.unknown_cost, frame_is_wall=config.frame_is_wall)
    passable = view.known.passable(unknown_is_free=True)
    enterable = passable & np.isfinite(cost)
    cells, inside = frame.world_to_cell_masked(np.array([robot.xy], dtype=np.float64))
    if not inside[0] or not enterable.any():
        return RobotPlan(robot.name, "no-plan", "no enterable cell to go to")
    start = (int(cells[0, 0]), int(cells[0, 1]))
    xs, ys = frame.cell_centers()
    d2 = np.where(enterable, (xs - goal_xy[0]) ** 2 + (ys - goal_xy[1]) ** 2, math.inf)
    goal = np.unravel_index(int(np.argmin(d2)), d2.shape)
    path = shortest_path(passable, start, (int(goal[0]), int(goal[1])), cost=cost)
    if path is None:
        return RobotPlan(robot.name, "no-plan", "the point is not reachable")
    centres = frame.cell_to_world(path.cells[1:])
    waypoints = np.vstack([[robot.x_m, robot.y_m], centres])
    end = (float(waypoints[-1, 0]), float(waypoints[-1, 1]))
    return RobotPlan(robot.name, "ok", "", waypoints, end)
