"""Planning on a map the robots already have: ``PlanningView.unsearched`` (issue 9, item 1).

On a fully known, prebuilt ROS map nothing is unknown, so the goals must come from the cells
the team has not looked at yet. A small kinematic loop (robots teleported along their paths,
the cells their sensor sees on the true map marked searched) must sweep the free space.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from teamsearch.maps import load_map
from teamsearch.maps.grid import OccupancyMap
from teamsearch.planning import (
    PlannerConfig,
    PlanningView,
    RobotSpec,
    RobotState,
    make_planner,
)
from teamsearch.planning.paths import inflated_mask
from teamsearch.planning.reparam import densify
from teamsearch.sensing.raycast import visible_cells

DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "rosmaps"


def _load(rel: str) -> OccupancyMap:
    path = DATA / rel
    if not path.exists():  # the shared data is part of the test environment: fail, not skip
        raise FileNotFoundError(f"{path}: the shared data folder ../shared/data is missing")
    return load_map(path)


def _mark(searched: np.ndarray, world: OccupancyMap, spec: RobotSpec, x: float, y: float) -> None:
    cells, _ = visible_cells(world.occupied_mask | world.unknown_mask, world.frame, x, y,
                             spec.fov_half_width_m, spec.range_m)
    searched[cells[:, 0], cells[:, 1]] = True


def _view(world: OccupancyMap, searched: np.ndarray) -> PlanningView:
    unsearched = world.free_mask & ~searched
    return PlanningView(world.frame, world, unsearched.astype(np.float64), None, unsearched)


def _reachable_free(world: OccupancyMap, radius_m: float, start: tuple[float, float]
                    ) -> np.ndarray:
    from scipy import ndimage

    ok = world.free_mask & ~inflated_mask(world.occupied_mask | world.unknown_mask,
                                          world.frame.resolution_m, radius_m)
    lab, _ = ndimage.label(ok, structure=np.ones((3, 3), bool))
    r, c = world.frame.point_to_cell(*start)
    return np.asarray(lab == lab[r, c])


def test_unsearched_defaults_to_the_unknown_cells() -> None:
    world = _load("turtlebot3_world/map.yaml")
    view = PlanningView(world.frame, world, world.unknown_mask.astype(np.float64))
    assert view.unsearched is None
    assert np.array_equal(view.unsearched_mask, world.unknown_mask)
    with pytest.raises(ValueError, match="unsearched shape"):
        PlanningView(world.frame, world, np.zeros(world.shape), None, np.zeros((2, 2), bool))


@pytest.mark.parametrize("name", ["hierarchical", "paper", "nearest-frontier"])
def test_team_sweeps_a_fully_known_ros_map(name: str) -> None:
    world = _load("turtlebot3_world/map.yaml")
    specs = [RobotSpec("r1", 0.22, 0.8, 1.5, 0.1, rank=1),
             RobotSpec("r2", 0.22, 0.8, 1.5, 0.1, rank=2)]
    # the two robots start together in the south-west part of the arena
    xy = [(-1.6, -0.5), (-1.6, -0.2)]
    searched = np.zeros(world.shape, bool)
    for s, (x, y) in zip(specs, xy, strict=True):
        _mark(searched, world, s, x, y)
    reach = _reachable_free(world, 0.1, xy[0])
    planner = make_planner(name, PlannerConfig(horizon_s=10.0))
    dt, goals0 = 1.0, None
    for _round in range(400):
        view = _view(world, searched)
        states = [RobotState(s, x, y) for s, (x, y) in zip(specs, xy, strict=True)]
        plan = planner.plan(view, states, np.random.default_rng(0))
        if goals0 is None:
            goals0 = [p.goal_xy for p in plan.plans]
        if not any(p.ok for p in plan.plans):
            break
        for i, (s, p) in enumerate(zip(specs, plan.plans, strict=True)):
            if not p.ok:
                continue
            # drive 4 s along the path, sensing every dt of travel
            pts = densify(p.waypoints_xy, s.max_speed_mps * dt)
            cells = world.frame.world_to_cell(densify(p.waypoints_xy, 0.01))
            assert not world.occupied_mask[cells[:, 0], cells[:, 1]].any()
            for q in pts[1:5]:
                _mark(searched, world, s, float(q[0]), float(q[1]))
            xy[i] = (float(pts[min(4, len(pts) - 1), 0]), float(pts[min(4, len(pts) - 1), 1]))
    assert goals0 is not None and all(g is not None for g in goals0)
    covered = float((searched & reach).sum()) / float(reach.sum())
    assert covered >= 0.97, f"{name}: the team saw {covered:.1%} of the reachable free space"
