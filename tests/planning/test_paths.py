"""Shortest paths: A*, one-to-many Dijkstra and the cost-aware variant against a plain reference."""

from __future__ import annotations

import heapq
import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from teamsearch.errors import OutOfBoundsError
from teamsearch.geometry.frame import Frame
from teamsearch.maps.grid import FREE, OCCUPIED, UNKNOWN, OccupancyMap
from teamsearch.planning.paths import (
    SQRT2,
    GridPath,
    distance_field_from,
    inflated_mask,
    prepare_grid,
    search_prepared,
    shortest_path,
    shortest_path_tree,
    shortest_paths_from,
    traversal_cost,
)

TOL = 1e-9


# --------------------------------------------------------------------------- reference
def reference_distances(
    passable: np.ndarray, start: tuple[int, int], cost: np.ndarray | None = None
) -> np.ndarray:
    """Plain textbook Dijkstra over the Moving AI graph, one cell at a time (readable, slow).

    Moves: 8 neighbours; straight 1, diagonal √2; a diagonal needs both orthogonal cells
    enterable. Step weight: length × (c[u] + c[v]) / 2. A cell is enterable iff passable and
    its cost is finite; the start only has to be passable.
    """
    rows, cols = passable.shape
    c = np.ones(passable.shape) if cost is None else cost

    def enterable(r: int, col: int) -> bool:
        return 0 <= r < rows and 0 <= col < cols and bool(passable[r, col]) and c[r, col] < math.inf

    dist = np.full(passable.shape, math.inf)
    if not passable[start]:
        return dist
    dist[start] = 0.0
    queue = [(0.0, start)]
    done = set()
    while queue:
        d, (r, col) = heapq.heappop(queue)
        if (r, col) in done:
            continue
        done.add((r, col))
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                if (dr, dc) == (0, 0) or not enterable(r + dr, col + dc):
                    continue
                if dr and dc and not (enterable(r + dr, col) and enterable(r, col + dc)):
                    continue
                step = (SQRT2 if dr and dc else 1.0) * 0.5 * (c[r, col] + c[r + dr, col + dc])
                if d + step < dist[r + dr, col + dc]:
                    dist[r + dr, col + dc] = d + step
                    heapq.heappush(queue, (d + step, (r + dr, col + dc)))
    return dist


def assert_valid_path(
    path: GridPath,
    passable: np.ndarray,
    start: tuple[int, int],
    goal: tuple[int, int],
    cost: np.ndarray | None = None,
) -> None:
    """Each step a legal king move without corner cutting; length and cost are the step sums."""
    cells = path.cells
    assert cells.dtype == np.int64 and cells.ndim == 2 and cells.shape[1] == 2
    assert tuple(cells[0]) == start and tuple(cells[-1]) == goal
    c = np.ones(passable.shape) if cost is None else cost
    length = 0.0
    total = 0.0
    for (r0, c0), (r1, c1) in itertools.pairwise(cells):
        dr, dc = r1 - r0, c1 - c0
        assert max(abs(dr), abs(dc)) == 1, "not a king move"
        assert passable[r1, c1] and c[r1, c1] < math.inf
        if dr and dc:
            assert passable[r0 + dr, c0] and c[r0 + dr, c0] < math.inf, "corner cut"
            assert passable[r0, c0 + dc] and c[r0, c0 + dc] < math.inf, "corner cut"
        step = SQRT2 if dr and dc else 1.0
        length += step
        total += step * 0.5 * (c[r0, c0] + c[r1, c1])
    assert path.length == pytest.approx(length, abs=TOL)
    assert path.cost == pytest.approx(total, abs=1e-7)
    # The same cells measured again by GridPath.from_cells: the step sums, with and without
    # the cost grid (without one the cost is the length).
    rebuilt = GridPath.from_cells(cells, cost)
    assert rebuilt.length == pytest.approx(length, abs=TOL)
    assert rebuilt.cost == pytest.approx(total if cost is not None else length, abs=1e-7)


# --------------------------------------------------------------------------- strategies
@st.composite
def grids(draw: st.DrawFn, with_cost: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
    rows = draw(st.integers(1, 11))
    cols = draw(st.integers(1, 11))
    density = draw(st.sampled_from([0.0, 0.15, 0.3, 0.45]))
    u = draw(arrays(np.float64, (rows, cols), elements=st.floats(0, 1)))
    passable = u >= density
    cost = None
    if with_cost:
        levels = np.array([1.0, 1.0, 1.5, 2.0, 3.75, math.inf])
        idx = draw(arrays(np.int64, (rows, cols), elements=st.integers(0, len(levels) - 1)))
        cost = levels[idx]
    return passable, cost


@st.composite
def problems(
    draw: st.DrawFn, with_cost: bool = False
) -> tuple[np.ndarray, np.ndarray | None, tuple[int, int], tuple[int, int]]:
    passable, cost = draw(grids(with_cost))
    rows, cols = passable.shape
    start = (draw(st.integers(0, rows - 1)), draw(st.integers(0, cols - 1)))
    goal = (draw(st.integers(0, rows - 1)), draw(st.integers(0, cols - 1)))
    return passable, cost, start, goal


def _enterable(passable: np.ndarray, cost: np.ndarray | None, cell: tuple[int, int]) -> bool:
    return bool(passable[cell]) and (cost is None or cost[cell] < math.inf)


# --------------------------------------------------------------------------- properties
@settings(max_examples=300)
@given(problems())
def test_astar_length_equals_reference_dijkstra(problem) -> None:
    passable, _, start, goal = problem
    assert_shortest_path_equals_reference(passable, start, goal)


def assert_shortest_path_equals_reference(
    passable: np.ndarray, start: tuple[int, int], goal: tuple[int, int]
) -> None:
    """:func:`shortest_path` (jump point search) finds the reference Dijkstra's length along a
    valid path, or ``None`` exactly when there is none, and leaves ``passable`` untouched."""
    ref = reference_distances(passable, start)[goal]
    before = passable.copy()
    path = shortest_path(passable, start, goal)
    np.testing.assert_array_equal(passable, before)
    if not math.isfinite(ref) or not passable[goal]:
        assert path is None
        return
    assert path is not None
    assert path.length == pytest.approx(ref, abs=TOL)
    assert_valid_path(path, passable, start, goal)


@settings(max_examples=300)
@given(problems(with_cost=True))
def test_cost_aware_astar_equals_reference(problem) -> None:
    passable, cost, start, goal = problem
    cost_before = cost.copy()
    # Escape is exercised separately; here a blocked-by-cost start is just blocked.
    path = shortest_path(passable, start, goal, cost=cost, start_escape=False)
    np.testing.assert_array_equal(cost, cost_before)
    ref = reference_distances(passable, start, cost)[goal]
    blocked_goal = start != goal and not _enterable(passable, cost, goal)
    if not _enterable(passable, cost, start) or blocked_goal:
        assert path is None
        return
    if not math.isfinite(ref):
        assert path is None
        return
    assert path is not None
    assert path.cost == pytest.approx(ref, abs=1e-7)
    assert_valid_path(path, passable, start, goal, cost)


@settings(max_examples=150)
@given(grids(with_cost=True), st.data())
def test_distance_field_equals_reference(grid, data) -> None:
    passable, cost = grid
    rows, cols = passable.shape
    start = (data.draw(st.integers(0, rows - 1)), data.draw(st.integers(0, cols - 1)))
    use_cost = data.draw(st.booleans())
    c = cost if use_cost else None
    field = distance_field_from(passable, start, cost=c, start_escape=False)
    ref = reference_distances(passable, start, c)
    if not _enterable(passable, c, start):
        assert np.all(np.isinf(field))
        return
    np.testing.assert_allclose(field, ref, atol=1e-7, rtol=0)
    assert not field.flags.writeable


@settings(max_examples=150)
@given(grids(with_cost=True), st.data())
def test_multi_goal_equals_single_queries(grid, data) -> None:
    passable, cost = grid
    rows, cols = passable.shape
    cell = st.tuples(st.integers(0, rows - 1), st.integers(0, cols - 1))
    start = data.draw(cell)
    goals = data.draw(st.lists(cell, min_size=1, max_size=6))
    c = cost if data.draw(st.booleans()) else None
    many = shortest_paths_from(passable, start, np.array(goals), cost=c, start_escape=False)
    assert isinstance(many, tuple) and len(many) == len(goals)
    for goal, path in zip(goals, many):
        single = shortest_path(passable, start, goal, cost=c, start_escape=False)
        if single is None:
            assert path is None
            continue
        assert path is not None
        assert path.cost == pytest.approx(single.cost, abs=1e-7)
        assert path.length == pytest.approx(single.length, abs=1e-7) or c is not None
        assert_valid_path(path, passable, start, goal, c)


@settings(max_examples=100)
@given(grids(), st.data())
def test_max_length_settles_exactly_the_near_cells(grid, data) -> None:
    passable, _ = grid
    rows, cols = passable.shape
    start = (data.draw(st.integers(0, rows - 1)), data.draw(st.integers(0, cols - 1)))
    bound = data.draw(st.floats(0, 12))
    full = distance_field_from(passable, start)
    part = distance_field_from(passable, start, max_length=bound)
    near = full <= bound
    np.testing.assert_array_equal(part[near], full[near])
    assert np.all(np.isinf(part[~near]))


@settings(max_examples=150)
@given(grids(with_cost=True), st.data())
def test_search_prepared_equals_reference_and_the_public_tree(grid, data) -> None:
    passable, cost = grid
    assert cost is not None
    rows, cols = passable.shape
    cell = st.tuples(st.integers(0, rows - 1), st.integers(0, cols - 1))
    start = data.draw(cell)
    goals = np.array(data.draw(st.lists(cell, min_size=1, max_size=4)), dtype=np.int64)
    bound = data.draw(st.sampled_from([math.inf, 0.0, 2.5, 6.0]))
    prepared = prepare_grid(passable, cost)
    flat_goals = goals[:, 0] * cols + goals[:, 1]
    ws = search_prepared(prepared, start[0] * cols + start[1], flat_goals, bound)
    if not _enterable(passable, cost, start):
        assert ws is None
        return
    assert ws is not None
    settled = np.flatnonzero(ws.mark[: rows * cols] == ws.closed)
    dist = ws.g[settled].copy()
    ref = reference_distances(passable, start, cost).reshape(-1)
    np.testing.assert_allclose(dist, ref[settled], atol=1e-7, rtol=0)
    assert np.all(dist <= bound)
    tree = shortest_path_tree(passable, start, goals=goals, cost=cost, max_length=bound,
                              start_escape=False)
    assert sorted(tree.settled.tolist()) == settled.tolist()
    np.testing.assert_array_equal(ws.parent[tree.settled], tree.settled_parent)


@settings(max_examples=200)
@given(arrays(np.bool_, st.tuples(st.integers(1, 14), st.integers(1, 14))),
       st.sampled_from([1.0, 0.25, 0.1, 0.05, 1 / 3]), st.floats(0.0, 1.5))
def test_inflated_mask_equals_brute_force_distance_test(occupied, resolution_m, radius_m) -> None:
    mask = inflated_mask(occupied, resolution_m, radius_m)
    rows, cols = occupied.shape
    occ = np.argwhere(occupied)
    cells = np.argwhere(np.ones((rows, cols), dtype=bool))
    if occ.size == 0:
        assert not mask.any()
        return
    d2 = ((cells[:, None, :] - occ[None, :, :]) ** 2).sum(axis=2).astype(np.float64)
    nearest_m = np.sqrt(d2.min(axis=1)) * resolution_m
    expected = (nearest_m < radius_m + 0.5 * resolution_m).reshape(rows, cols)
    np.testing.assert_array_equal(mask, expected)


# --------------------------------------------------------------------------- exact cases
def test_start_equals_goal_is_one_cell_of_length_zero() -> None:
    grid = np.ones((3, 3), dtype=bool)
    path = shortest_path(grid, (1, 1), (1, 1))
    assert path is not None
    assert path.cells.tolist() == [[1, 1]] and path.length == 0.0 and path.cost == 0.0
    (multi,) = shortest_paths_from(grid, (1, 1), [[1, 1]])
    assert multi is not None and multi.cells.tolist() == [[1, 1]] and multi.length == 0.0


def test_no_corner_cutting_forces_the_detour() -> None:
    # The diagonal (0,0)->(1,1) is illegal because (0,1) is blocked.
    grid = np.array([[1, 0], [1, 1]], dtype=bool)
    path = shortest_path(grid, (0, 0), (1, 1))
    assert path is not None
    assert path.cells.tolist() == [[0, 0], [1, 0], [1, 1]] and path.length == 2.0


def test_diagonal_run_length() -> None:
    grid = np.ones((5, 8), dtype=bool)
    path = shortest_path(grid, (0, 0), (4, 7))
    assert path is not None
    assert path.length == pytest.approx(3 + 4 * SQRT2, abs=1e-12)
    assert_valid_path(path, grid, (0, 0), (4, 7))


def test_unreachable_and_blocked_give_none() -> None:
    grid = np.array([[1, 0, 1], [1, 0, 1]], dtype=bool)
    assert shortest_path(grid, (0, 0), (0, 2)) is None
    assert shortest_path(grid, (0, 1), (0, 0)) is None  # blocked start
    assert shortest_path(grid, (0, 0), (0, 1)) is None  # blocked goal
    assert shortest_paths_from(grid, (0, 0), [[0, 2], [1, 0]])[0] is None
    tree = shortest_path_tree(grid, (0, 1))
    assert not tree.reached_mask.any() and tree.path_to((0, 1)) is None


@pytest.mark.parametrize("cell", [(-1, 0), (0, 3), (2, 0), (5, 5)])
def test_out_of_bounds_raises(cell: tuple[int, int]) -> None:
    grid = np.ones((2, 3), dtype=bool)
    with pytest.raises(OutOfBoundsError):
        shortest_path(grid, cell, (0, 0))
    with pytest.raises(OutOfBoundsError):
        shortest_path(grid, (0, 0), cell)
    with pytest.raises(OutOfBoundsError):
        shortest_paths_from(grid, (0, 0), [[0, 1], list(cell)])
    with pytest.raises(OutOfBoundsError):
        shortest_path_tree(grid, (0, 0)).path_to(cell)


def test_bad_arguments_raise_value_error() -> None:
    grid = np.ones((2, 3), dtype=bool)
    with pytest.raises(ValueError, match="cost"):
        shortest_path(grid, (0, 0), (1, 2), cost=np.full((2, 3), 0.5))
    with pytest.raises(ValueError, match="cost"):
        shortest_path(grid, (0, 0), (1, 2), cost=np.full((2, 3), np.nan))
    with pytest.raises(ValueError, match="shape"):
        shortest_path(grid, (0, 0), (1, 2), cost=np.ones((3, 3)))
    with pytest.raises(ValueError, match="max_length"):
        distance_field_from(grid, (0, 0), max_length=-1.0)
    with pytest.raises(ValueError):
        shortest_path(grid, (0.5, 0), (1, 2))
    with pytest.raises(ValueError):
        shortest_path(np.ones(4, dtype=bool), (0, 0), (0, 1))


def test_cost_grid_detours_around_expensive_cells() -> None:
    grid = np.ones((3, 5), dtype=bool)
    cost = np.ones((3, 5))
    cost[1, 1:4] = 5.0  # an expensive middle row
    path = shortest_path(grid, (1, 0), (1, 4), cost=cost)
    assert path is not None
    # Straight through: 4 steps, each averaging a 1/5 or 5/5 pair: 3 + 5 + 5 + 3 = 16.
    # Around: (1,0)->(0,1)->(0,2)->(0,3)->(1,4) needs diagonals (1,0)->(0,1) whose orthogonals
    # (0,0) and (1,1) must be enterable: they are (cost 5 is finite), so 2√2 + 2 ≈ 4.83.
    assert path.cost == pytest.approx(2 * SQRT2 + 2, abs=1e-12)
    assert path.length == pytest.approx(2 * SQRT2 + 2, abs=1e-12)
    assert all(cost[r, c] == 1.0 for r, c in path.cells)


def test_tree_paths_and_distances_agree() -> None:
    rng = np.random.default_rng(7)
    grid = rng.random((30, 40)) > 0.25
    grid[0, 0] = True
    tree = shortest_path_tree(grid, (0, 0))
    reached = np.argwhere(tree.reached_mask)
    for cell in reached[:: max(1, len(reached) // 50)]:
        path = tree.path_to(cell)
        assert path is not None
        assert path.length == pytest.approx(tree.distance[tuple(cell)], abs=1e-9)
        assert_valid_path(path, grid, (0, 0), tuple(cell))
    assert not tree.parent.flags.writeable
    assert tree.parent[0, 0] == 0
    # The compact form agrees with the grids; cells were settled bucket by bucket (⌊d⌋).
    every = np.argwhere(np.ones(grid.shape, dtype=bool))
    np.testing.assert_array_equal(tree.distance_at(every), tree.distance.reshape(-1))
    assert np.all(np.diff(np.floor(tree.settled_distance)) >= 0)
    assert tree.settled.size == int(tree.reached_mask.sum())
    np.testing.assert_array_equal(tree.reached_mask, np.isfinite(tree.distance))


def test_multi_goal_search_stops_when_all_goals_settled() -> None:
    grid = np.ones((50, 50), dtype=bool)
    tree = shortest_path_tree(grid, (0, 0), goals=[[2, 2], [1, 3]])
    assert np.isfinite(tree.distance[2, 2]) and np.isfinite(tree.distance[1, 3])
    assert np.isinf(tree.distance[49, 49])  # far cells were never settled
    assert int(tree.reached_mask.sum()) < 100


def test_results_are_immutable_and_arguments_untouched() -> None:
    grid = np.ones((4, 4), dtype=bool)
    path = shortest_path(grid, (0, 0), (3, 3))
    assert path is not None
    assert not path.cells.flags.writeable
    with pytest.raises(AttributeError):
        path.length = 0.0  # type: ignore[misc]
    assert grid.all() and grid.flags.writeable


def test_grid_path_helpers() -> None:
    path = GridPath.from_cells([[0, 0], [0, 1], [0, 2], [1, 3], [2, 4]])
    assert path.length == pytest.approx(2 + 2 * SQRT2)
    assert path.corner_cells().tolist() == [[0, 0], [0, 2], [2, 4]]
    np.testing.assert_allclose(path.cumulative_length(), [0, 1, 2, 2 + SQRT2, 2 + 2 * SQRT2])
    frame = Frame(10.0, 20.0, 0.5, rows=3, cols=5)
    np.testing.assert_allclose(path.to_world(frame)[-1], [12.25, 21.25])
    assert path.length_m(frame) == pytest.approx(0.5 * path.length)
    with pytest.raises(ValueError, match="king"):
        GridPath.from_cells([[0, 0], [0, 2]])
    with pytest.raises(ValueError):
        GridPath(np.empty((0, 2), dtype=np.int64), 0.0)


king_moves = st.sampled_from([(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc])


@settings(max_examples=100)
@given(
    moves=st.lists(king_moves, min_size=0, max_size=30),
    split=st.integers(0, 30),
    seed=st.integers(0, 2**16),
)
def test_grid_path_cost_is_additive_and_scales_with_a_uniform_cost(
    moves: list[tuple[int, int]], split: int, seed: int
) -> None:
    """A walk's cost on a cost grid splits at any cell into the costs of its two parts (each
    step costs |u v| · (c[u] + c[v]) / 2 on its own), and on a uniform grid c ≡ k it is
    k × the length."""
    cells = np.cumsum([(30, 30), *moves], axis=0)  # 30 moves never leave the 61 × 61 grid
    levels = np.random.default_rng(seed).uniform(1.0, 10.0, (61, 61))
    whole = GridPath.from_cells(cells, levels)
    k = min(split, len(cells) - 1)
    head, tail = GridPath.from_cells(cells[: k + 1], levels), GridPath.from_cells(cells[k:], levels)
    assert whole.cost == pytest.approx(head.cost + tail.cost, abs=1e-9)
    assert whole.length == pytest.approx(head.length + tail.length, abs=1e-9)
    assert whole.cost >= whole.length - 1e-9  # every multiplier is >= 1
    uniform = GridPath.from_cells(cells, np.full((61, 61), 2.5))
    assert uniform.cost == pytest.approx(2.5 * uniform.length, abs=1e-9)
    assert GridPath.from_cells(cells).cost == whole.length


# --------------------------------------------------------------------------- traversal cost
def _map(occ: list[list[int]], resolution_m: float = 1.0) -> OccupancyMap:
    a = np.array(occ, dtype=np.int8)
    return OccupancyMap(Frame(0.0, 0.0, resolution_m, *a.shape), a)


def test_traversal_cost_hand_computed() -> None:
    o, f, u = OCCUPIED, FREE, UNKNOWN
    known = _map([[f, f, f, f, f], [f, f, o, f, f], [u, u, f, f, u], [f, f, f, f, f]], 0.1)
    cost = traversal_cost(known, inflation_radius_m=0.0, unknown_cost=3.0)
    inf = math.inf
    expected = [[1, 1, 1, 1, 1], [1, 1, inf, 1, 1], [3, 3, 1, 1, 3], [1, 1, 1, 1, 1]]
    np.testing.assert_array_equal(cost, expected)
    # radius 0.1 m = 1 cell: blocked when the centre distance < 1.5 cells (the 8 neighbours).
    cost = traversal_cost(known, inflation_radius_m=0.1, unknown_cost=3.0)
    expected = [[1, inf, inf, inf, 1], [1, inf, inf, inf, 1], [3, inf, inf, inf, 3], [1] * 5]
    np.testing.assert_array_equal(cost, expected)


def test_traversal_cost_without_obstacles_and_validation() -> None:
    known = _map([[FREE, UNKNOWN], [FREE, FREE]])
    np.testing.assert_array_equal(traversal_cost(known, inflation_radius_m=5.0), [[1, 2], [1, 1]])
    with pytest.raises(ValueError, match="inflation_radius_m"):
        traversal_cost(known, inflation_radius_m=-0.1)
    with pytest.raises(ValueError, match="unknown_cost"):
        traversal_cost(known, inflation_radius_m=0.1, unknown_cost=0.5)


def test_unknown_cells_are_crossed_only_when_worth_it() -> None:
    f, u = FREE, UNKNOWN
    # A free detour of 8 steps around an unknown 2-cell shortcut.
    rows = [[f] * 5, [f, u, u, u, f], [f, u, u, u, f], [f] * 5]
    known = _map(rows)
    passable = known.passable(unknown_is_free=True)
    cheap = traversal_cost(known, inflation_radius_m=0.0, unknown_cost=1.0)
    dear = traversal_cost(known, inflation_radius_m=0.0, unknown_cost=100.0)
    through = shortest_path(passable, (1, 0), (1, 4), cost=cheap)
    around = shortest_path(passable, (1, 0), (1, 4), cost=dear)
    assert through is not None and around is not None
    assert through.length == pytest.approx(4.0)
    assert around.length > through.length
    assert all(not known.unknown_mask[r, c] for r, c in around.cells)


# --------------------------------------------------------------------------- start escape
def _corridor_world() -> tuple[np.ndarray, np.ndarray]:
    """A room 12 x 20 with a wall along the top; a robot of radius 2 cells."""
    occ = np.zeros((12, 20), dtype=np.int8)
    occ[0, :] = OCCUPIED
    known = OccupancyMap(Frame(0.0, 0.0, 1.0, 12, 20), occ)
    return known.passable(), traversal_cost(known, inflation_radius_m=2.0)


def test_start_hugging_a_wall_escapes_by_the_shortest_way_out() -> None:
    passable, cost = _corridor_world()
    assert np.isinf(cost[1, 5]) and np.isinf(cost[2, 5]) and np.isfinite(cost[3, 5])
    path = shortest_path(passable, (1, 5), (8, 15), cost=cost)
    assert path is not None
    assert_valid_path_escape(path, cost, (1, 5))
    assert shortest_path(passable, (1, 5), (8, 15), cost=cost, start_escape=False) is None
    (multi,) = shortest_paths_from(passable, (1, 5), [[8, 15]], cost=cost)
    assert multi is not None and multi.cost == pytest.approx(path.cost, abs=1e-9)
    field = distance_field_from(passable, (1, 5), cost=cost)
    assert field[8, 15] == pytest.approx(path.cost, abs=1e-9)
    # A blocked goal stays blocked: escaping is for the start only.
    assert shortest_path(passable, (1, 5), (1, 15), cost=cost) is None


def assert_valid_path_escape(path: GridPath, cost: np.ndarray, start: tuple[int, int]) -> None:
    """After the first cell of finite cost the path never re-enters an infinite-cost cell, and it
    reaches finite cost within the band depth (2 cells here) plus one."""
    finite = np.isfinite(cost[path.cells[:, 0], path.cells[:, 1]])
    first = int(np.argmax(finite))
    assert tuple(path.cells[0]) == start
    assert finite[first:].all()
    assert first <= 3


def test_escape_never_uses_the_band_to_squeeze_through_a_far_gap() -> None:
    # Two rooms split by a wall at column 10 with a 1-cell door at row 6: too narrow for a
    # robot of radius 1 cell (the door is inside the inflation). The robot hugs the top wall of
    # the left room, whose band reaches the door along the wall... only through band cells.
    occ = np.zeros((13, 21), dtype=np.int8)
    occ[0, :] = OCCUPIED
    occ[:, 10] = OCCUPIED
    occ[6, 10] = FREE
    known = OccupancyMap(Frame(0.0, 0.0, 1.0, 13, 21), occ)
    passable = known.passable()
    cost = traversal_cost(known, inflation_radius_m=1.0)
    assert np.isinf(cost[6, 10])  # the door is too narrow
    assert shortest_path(passable, (1, 3), (6, 15), cost=cost) is None
    ok = shortest_path(passable, (1, 3), (6, 5), cost=cost)
    assert ok is not None and np.isfinite(cost[tuple(ok.cells[-1])])


@settings(max_examples=40)
@given(arrays(np.int64, (7, 9), elements=st.integers(0, 3)), st.data())
def test_huge_multipliers_use_the_heap_and_stay_exact(levels, data) -> None:
    # Steps above 4096 switch Dijkstra from the bucket ring to the binary heap.
    cost = np.array([1.0, 1.0, 3000.0, 7000.0])[levels]
    passable = np.ones(cost.shape, dtype=bool)
    start = (data.draw(st.integers(0, 6)), data.draw(st.integers(0, 8)))
    field = distance_field_from(passable, start, cost=cost)
    np.testing.assert_allclose(field, reference_distances(passable, start, cost), rtol=1e-12)


def test_threads_do_not_share_search_buffers() -> None:
    from concurrent.futures import ThreadPoolExecutor

    rng = np.random.default_rng(11)
    grid = rng.random((60, 70)) > 0.3
    free = np.argwhere(grid)
    pairs = [tuple(map(tuple, free[rng.choice(len(free), 2, replace=False)])) for _ in range(40)]

    def lengths(cost: np.ndarray | None) -> list[float]:
        out = []
        for s, g in pairs:
            p = shortest_path(grid, s, g, cost=cost)
            tree = shortest_path_tree(grid, s, goals=[g], cost=cost)
            out.append(math.inf if p is None else p.length)
            out.append(float(tree.distance_at([g])[0]))
        return out

    expected = lengths(None)
    ones = np.ones(grid.shape)
    with ThreadPoolExecutor(max_workers=4) as pool:
        results = list(pool.map(lengths, [None, ones, None, ones]))
    for r in results:
        np.testing.assert_allclose(r, expected, atol=1e-9)


# --------------------------------------------------------------------------- block-based JPS
@st.composite
def wide_problems(draw: st.DrawFn) -> tuple[np.ndarray, tuple[int, int], tuple[int, int]]:
    """Grids longer than a 64-cell word along rows or columns (the packed scans' carries)."""
    long_side = draw(st.integers(60, 140))
    short_side = draw(st.integers(1, 9))
    shape = (short_side, long_side) if draw(st.booleans()) else (long_side, short_side)
    density = draw(st.sampled_from([0.0, 0.1, 0.3]))
    seed = draw(st.integers(0, 2**32 - 1))
    passable = np.random.default_rng(seed).random(shape) >= density
    rows, cols = shape
    start = (draw(st.integers(0, rows - 1)), draw(st.integers(0, cols - 1)))
    goal = (draw(st.integers(0, rows - 1)), draw(st.integers(0, cols - 1)))
    return passable, start, goal


@settings(max_examples=200)
@given(wide_problems())
def test_jump_point_search_across_word_boundaries_equals_reference(problem) -> None:
    assert_shortest_path_equals_reference(*problem)


def test_a_grid_changed_in_place_is_searched_as_it_is_now() -> None:
    # The packed grid of the last query is reused only while the grid is equal to it.
    passable = np.ones((5, 70), dtype=bool)
    first = shortest_path(passable, (2, 0), (2, 69))
    assert first is not None and first.length == pytest.approx(69.0)
    passable[:4, 35] = False  # a wall with a gap in the last row
    second = shortest_path(passable, (2, 0), (2, 69))
    ref = reference_distances(passable, (2, 0))[2, 69]
    assert second is not None and second.length == pytest.approx(ref, abs=TOL)
    assert second.length > first.length
    assert_valid_path(second, passable, (2, 0), (2, 69))


def test_a_soft_inflation_keeps_the_path_in_the_middle_of_a_corridor() -> None:
    """A 3 m corridor (0.1 m cells) from a start near one wall to a goal near the same wall:
    without the clearance cost the shortest path runs along that wall; with it the middle of
    the path keeps at least the band from both walls, and its cost grid falls from +k at the
    inflation's edge to nothing a band farther out."""
    rows, cols = 32, 120
    occ = np.zeros((rows, cols), np.int8)
    occ[0, :] = occ[-1, :] = 100
    known = OccupancyMap(Frame(0.0, 0.0, 0.1, rows, cols), occ)
    plain = traversal_cost(known, inflation_radius_m=0.25)
    soft = traversal_cost(known, inflation_radius_m=0.25, clearance_cost=2.0,
                          clearance_band_m=0.8)
    first = int(np.flatnonzero(np.isfinite(plain[:, 60]))[0])  # the inflation's edge
    assert soft[first, 60] == pytest.approx(3.0, abs=0.15)
    assert np.all(np.diff(soft[first: first + 9, 60]) < 0)  # falling over the band
    assert np.all(soft[first + 9: rows // 2, 60] == 1.0)  # nothing beyond it
    passable = occ != 100
    start, goal = (first, 5), (first, cols - 6)
    near = shortest_path(passable, start, goal, cost=plain)
    mid = shortest_path(passable, start, goal, cost=soft)
    assert near is not None and mid is not None
    centre_rows = mid.cells[len(mid.cells) // 3: 2 * len(mid.cells) // 3, 0]
    assert centre_rows.min() >= first + 8 and centre_rows.max() <= rows - 1 - first - 8
    assert near.cells[:, 0].max() <= first + 1
    with pytest.raises(ValueError, match="clearance_cost"):
        traversal_cost(known, inflation_radius_m=0.25, clearance_cost=-1.0)
