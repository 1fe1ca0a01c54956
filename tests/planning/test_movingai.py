"""Exactness on the Moving AI benchmark (Sturtevant 2012): a sample of each of the five maps.

The benchmark script ``benchmarks/bench_shortest_path.py`` checks all ≈18,800 problems; this test
runs 40 per map on every run: the 20 longest (the last buckets) and 20 spread over the file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from teamsearch.maps.movingai import load_movingai_grid, load_movingai_scenarios
from teamsearch.planning.paths import shortest_path, shortest_path_tree

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data" / "movingai"
SCENARIOS = [
    "dao/arena2.map.scen",
    "maze/maze512-1-0.map.scen",
    "random/random512-10-0.map.scen",
    "room/8room_000.map.scen",
    "street/Berlin_0_512.map.scen",
]
TOLERANCE = 1e-6
"""The .scen files print 8 decimals."""


def load_sample(scen: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Passable grid ``[y, x]`` and the sampled problems: ``(K, 4)`` ints ``sx sy gx gy`` and
    ``(K,)`` optimal lengths."""
    path = DATA / scen
    grid = load_movingai_grid(path.with_suffix(""))
    problems = load_movingai_scenarios(path)
    n = len(problems)
    pick = np.unique(np.concatenate([np.arange(n - 20, n), np.linspace(0, n - 21, 20)]))
    pick = pick.astype(np.int64)
    xy = np.hstack([problems.start_xy, problems.goal_xy])
    return grid, xy[pick], problems.optimal_length[pick]


@pytest.mark.parametrize("scen", SCENARIOS)
def test_astar_reproduces_optimal_lengths(scen: str) -> None:
    if not (DATA / scen).exists():
        pytest.fail(f"missing benchmark data {DATA / scen}")
    grid, xy, optimal = load_sample(scen)
    assert len(xy) == 40
    errors = []
    for (sx, sy, gx, gy), best in zip(xy, optimal):
        path = shortest_path(grid, (sy, sx), (gy, gx))
        assert path is not None, f"no path for ({sx}, {sy}) -> ({gx}, {gy})"
        assert tuple(path.cells[0]) == (sy, sx) and tuple(path.cells[-1]) == (gy, gx)
        errors.append(abs(path.length - best))
    assert max(errors) <= TOLERANCE


@pytest.mark.parametrize("scen", SCENARIOS)
def test_one_dijkstra_agrees_with_astar_for_all_goals(scen: str) -> None:
    grid, xy, optimal = load_sample(scen)
    # The longest problem's start, all sampled goals, one search.
    sx, sy, gx, gy = xy[-1]
    goals = xy[:, [3, 2]]
    tree = shortest_path_tree(grid, (sy, sx), goals=goals)
    assert abs(tree.distance[gy, gx] - optimal[-1]) <= TOLERANCE
    for goal, path in zip(goals, tree.paths_to(goals)):
        single = shortest_path(grid, (sy, sx), goal)
        if single is None:
            assert path is None
            continue
        assert path is not None
        assert abs(path.length - single.length) <= 1e-9
