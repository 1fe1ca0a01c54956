"""People on the true map (issue 16): a crowd and an evader never cross a wall, never exceed
their speed, and the evader runs from the robots it sees."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.maps import load_map
from teamsearch.maps.grid import OccupancyMap
from teamsearch.sim import Simulator, get_scenario
from teamsearch.sim.people import Walkers

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"
HOUSE = DATA / "floorplans" / "houseexpo_png" / "68a295672614b984936fc05b8e7ee6a4.png"
_MAPS: dict[str, OccupancyMap] = {}


def _map(name: str) -> OccupancyMap:
    if name not in _MAPS:
        _MAPS[name] = load_map(HOUSE, resolution_m=0.1) if name == "house" else load_map(name)
    return _MAPS[name]


def _crosses_a_wall(m: OccupancyMap, a: np.ndarray, b: np.ndarray) -> bool:
    """Any point of the segment a → b (sampled every 1/16 cell) in a cell that is not free."""
    n = max(2, math.ceil(float(np.hypot(*(b - a))) / (m.frame.resolution_m / 16)) + 1)
    pts = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
    cells, inside = m.frame.world_to_cell_masked(pts)
    return not inside.all() or not m.free_mask[cells[:, 0], cells[:, 1]].all()


@settings(max_examples=15, deadline=None)
@given(world=st.sampled_from(["house", "builtin:paper-13m"]),
       motion=st.sampled_from(["constant-velocity", "random-waypoints", "evasive"]),
       speed=st.floats(0.1, 2.0), dt=st.floats(0.05, 0.5), seed=st.integers(0, 2**32 - 1))
def test_people_never_cross_a_wall_nor_exceed_their_speed(world: str, motion: str, speed: float,
                                                          dt: float, seed: int) -> None:
    m = _map(world)
    rng = np.random.default_rng(seed)
    free = np.argwhere(m.free_mask)
    starts = m.frame.cell_to_world(free[rng.integers(len(free), size=4)])
    robots = m.frame.cell_to_world(free[rng.integers(len(free), size=3)])
    people = Walkers(m.free_mask, m.frame, starts, motion, speed, rng,  # type: ignore[arg-type]
                     view_range_m=6.0)
    for k in range(25):
        before = people.xy.copy()
        people.step(dt, robots + 0.05 * k)
        for start, end, trail in zip(before, people.xy, people.trails):
            np.testing.assert_array_equal(trail[0], start)
            np.testing.assert_array_equal(trail[-1], end)
            legs = np.diff(trail, axis=0)
            assert float(np.hypot(legs[:, 0], legs[:, 1]).sum()) <= speed * dt + 1e-9
            assert not any(_crosses_a_wall(m, a, b) for a, b in itertools.pairwise(trail))


def test_the_evader_runs_from_the_robot_it_sees_and_wanders_otherwise() -> None:
    m = _map("builtin:paper-13m")
    rng = np.random.default_rng(1)
    free = np.argwhere(m.free_mask)
    start = m.frame.cell_to_world(free[len(free) // 2:len(free) // 2 + 1])
    evader = Walkers(m.free_mask, m.frame, start, "evasive", 0.5, rng, view_range_m=4.0)
    robot = start[0] + np.array([1.0, 0.0])
    if not evader.sees(0, robot):
        robot = start[0] - np.array([1.0, 0.0])
    assert evader.sees(0, robot)
    d0 = float(np.hypot(*(evader.xy[0] - robot)))
    for _ in range(4):
        evader.step(0.5, robot[None, :])
    assert evader.fleeing[0]
    assert float(np.hypot(*(evader.xy[0] - robot))) > d0 + 0.5  # it gained ground
    far = np.array([[-100.0, -100.0]])  # no robot in sight: it wanders on
    moved = evader.xy.copy()
    for _ in range(10):
        evader.step(0.5, far)
    assert not evader.fleeing[0] and float(np.hypot(*(evader.xy[0] - moved[0]))) > 0.5


def test_a_crowd_needs_free_cells() -> None:
    m = _map("builtin:paper-13m")
    with pytest.raises(ValueError, match="no free cell"):
        Walkers(m.free_mask, m.frame, m.frame.cell_to_world(np.argwhere(m.free_mask)[:1]),
                "random-waypoints", 0.3, np.random.default_rng(0),
                region=np.zeros(m.frame.shape, bool))
    with pytest.raises(ValueError, match="off the free cells"):
        Walkers(m.free_mask, m.frame, m.frame.cell_to_world(np.argwhere(m.occupied_mask)[:1]),
                "static", 0.3, np.random.default_rng(0))


def test_the_evader_of_the_simulator_keeps_to_free_cells_and_its_speed() -> None:
    """``target: {motion: evasive}`` in a scenario: the simulator's evader (run among the team
    for 30 s of the registered evasive scenario) stays on free cells within its speed."""
    spec = get_scenario("evasive-25m-3r-v1")
    sim = Simulator(spec, "hierarchical", 2)
    free = spec.true_map.free_mask
    xy = [np.array(sim.target_xy)]
    while not sim.done and sim.time_s < 30.0:
        sim.step()
        xy.append(np.array(sim.target_xy))
    path = np.array(xy)
    cells = spec.true_map.frame.world_to_cell(path)
    assert free[cells[:, 0], cells[:, 1]].all()
    steps = np.hypot(*np.diff(path, axis=0).T)
    assert steps.max() <= spec.target.speed_mps * spec.dt_s + 1e-9
    assert steps.sum() > 0.5  # it moved
