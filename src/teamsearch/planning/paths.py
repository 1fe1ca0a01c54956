"""Shortest paths on occupancy grids: A*, one-to-many Dijkstra and a cost-aware variant.

The graph follows the Moving AI benchmark rules (Sturtevant, "Benchmarks for Grid-Based
Pathfinding", IEEE TCIAIG 4(2), 2012): cells are nodes, moves are 8-connected, a straight step has
length 1 and a diagonal step √2 (in cells), and there is no corner cutting — a diagonal step is
legal only if both orthogonally adjacent cells are enterable too. The paper (Kim, Gupta & Sentis,
Algorithm 1) plans each candidate path with A*; the planner here evaluates many candidate goals of a
robot with ONE Dijkstra search (:func:`shortest_path_tree`, :func:`shortest_paths_from`).
:func:`shortest_path` without a cost grid runs jump point search (Harabor & Grastien, AAAI 2011,
with the no-corner-cutting rules of ICAPS 2014): A* over the few "jump points" of the grid, the
same optimal lengths with far fewer queue operations; with a cost grid, plain A*.

All searches are numba kernels over flat arrays with a binary heap (:mod:`._kernels`); they
reuse per-thread buffers internally but return fresh, read-only results and never modify their
arguments. Lengths are exact to about 1e-7 cells (every Moving AI problem reproduces its optimal
length; heap keys are quantised to 2⁻²⁴ cells).

Cost-aware search: an optional ``cost`` grid of per-cell multipliers ``c ≥ 1`` (``inf`` = blocked)
weights the step ``u → v`` by the average of the two cells::

    w(u, v) = |u v| · (c[u] + c[v]) / 2,      |u v| ∈ {1, √2}

so the graph stays undirected (the cost from ``a`` to ``b`` equals the cost from ``b`` to ``a``)
and a path's cost is ``Σ w``; with ``c ≡ 1`` it is the path length. A cell is *enterable* iff it is
``passable`` and its cost is finite. :func:`traversal_cost` builds such a grid from a known map: an
inflated obstacle is blocked, an unknown cell costs ``unknown_cost``, a free cell 1.

Start escape: a robot hugging a wall sits in a passable cell whose cost is ``inf`` (inside the
inflation). With ``start_escape=True`` (the default) the search may leave such a start through the
inflation band — the passable, infinite-cost cells 8-connected to it — but only along the shortest
ways out: the band cells within ``d_exit + 1`` cells of the start, where ``d_exit`` is the distance
(inside the band) to the nearest band cell with a legal step into an enterable cell. Those cells
are entered at the multiplier ``escape_cost`` (default 10), so the path leaves the band as directly
as it can and never uses the band elsewhere (e.g. to squeeze through a gap narrower than the
robot).
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from teamsearch.errors import OutOfBoundsError
from teamsearch.geometry.frame import Frame
from teamsearch.maps.grid import OccupancyMap
from teamsearch.planning import _kernels

__all__ = [
    "GridPath",
    "SearchTree",
    "distance_field_from",
    "shortest_path",
    "shortest_path_tree",
    "shortest_paths_from",
    "traversal_cost",
]

SQRT2: float = math.sqrt(2.0)
"""Length of a diagonal step, in cells."""

_NO_GOALS = np.empty(0, dtype=np.int64)
_NO_COST = np.empty(0, dtype=np.float64)
_ESCAPE_SLACK_CELLS = 1.0
_MAX_BUCKETS = 4096.0
"""Dijkstra uses a unit-width bucket ring (one bucket per unit of step weight) up to this step
weight, a binary heap beyond (cost grids with huge multipliers)."""


def _readonly(a: NDArray[np.generic]) -> None:
    a.setflags(write=False)


@dataclass(frozen=True)
class GridPath:
    """A path of grid cells, start and goal included.

    Attributes:
        cells: ``(N, 2)`` int64 ``(row, col)`` cells, ``N ≥ 1``; consecutive cells are king moves.
            Stored read-only.
        length: geometric length in cells, ``n_straight + √2 · n_diagonal`` (multiply by
            ``Frame.resolution_m`` for metres).
        cost: the search cost ``Σ |u v| · (c[u] + c[v]) / 2`` of the path (see the module
            docstring); when omitted (NaN) it equals ``length``, as without a cost grid.

    >>> p = GridPath(np.array([[0, 0], [1, 1], [1, 2]]), 1.0 + SQRT2)
    >>> p.start, p.goal, round(p.length, 4), p.cost == p.length
    ((0, 0), (1, 2), 2.4142, True)
    >>> p.cumulative_length().round(4).tolist()
    [0.0, 1.4142, 2.4142]
    """

    cells: NDArray[np.int64]
    length: float
    cost: float = field(default=math.nan)

    def __post_init__(self) -> None:
        cells = np.array(self.cells, dtype=np.int64, copy=True)
        if cells.ndim != 2 or cells.shape[1] != 2 or cells.shape[0] < 1:
            raise ValueError(f"cells must have shape (N >= 1, 2), got {np.shape(self.cells)}")
        _readonly(cells)
        object.__setattr__(self, "cells", cells)
        object.__setattr__(self, "length", float(self.length))
        cost = self.length if math.isnan(self.cost) else float(self.cost)
        object.__setattr__(self, "cost", cost)

    @classmethod
    def from_cells(cls, cells: ArrayLike, cost: NDArray[np.float64] | None = None) -> GridPath:
        """Build a path from its cells, computing the length (and the cost on a cost grid).

        Raises:
            ValueError: a step is not a king move.

        >>> GridPath.from_cells([[2, 2], [2, 3], [3, 4]]).length == 1 + SQRT2
        True
        """
        c = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        d = np.abs(np.diff(c, axis=0))
        if len(d) and np.any(d.max(axis=1) != 1):
            raise ValueError("consecutive cells must be king moves (8-neighbours)")
        step = np.where(d.sum(axis=1) == 2, SQRT2, 1.0)
        length = float(step.sum())
        if cost is None:
            return cls(c, length)
        cc = np.asarray(cost, dtype=np.float64)[c[:, 0], c[:, 1]]
        return cls(c, length, float(np.sum(step * 0.5 * (cc[:-1] + cc[1:]))))

    @property
    def start(self) -> tuple[int, int]:
        """``(row, col)`` of the first cell."""
        return int(self.cells[0, 0]), int(self.cells[0, 1])

    @property
    def goal(self) -> tuple[int, int]:
        """``(row, col)`` of the last cell."""
        return int(self.cells[-1, 0]), int(self.cells[-1, 1])

    def __len__(self) -> int:
        """Number of cells ``N``."""
        return int(self.cells.shape[0])

    def length_m(self, frame: Frame) -> float:
        """Length in metres on ``frame``."""
        return self.length * frame.resolution_m

    def cumulative_length(self) -> NDArray[np.float64]:
        """Arc length in cells at each cell, ``(N,)``, from 0 to :attr:`length`."""
        d = np.abs(np.diff(self.cells, axis=0))
        step = np.where(d.sum(axis=1) == 2, SQRT2, 1.0)
        return np.concatenate([[0.0], np.cumsum(step)])

    def corner_cells(self) -> NDArray[np.int64]:
        """The start, the cells where the direction changes and the goal, ``(M, 2)``.

        The same path with collinear intermediate cells removed: good waypoints.

        >>> GridPath.from_cells([[0, 0], [0, 1], [0, 2], [1, 3]]).corner_cells().tolist()
        [[0, 0], [0, 2], [1, 3]]
        """
        c = self.cells
        if len(c) <= 2:
            return c.copy()
        d = np.diff(c, axis=0)
        turn = np.any(d[1:] != d[:-1], axis=1)
        keep = np.concatenate([[True], turn, [True]])
        corners: NDArray[np.int64] = c[keep]
        return corners

    def to_world(self, frame: Frame) -> NDArray[np.float64]:
        """World ``[x, y]`` of the cell centres, ``(N, 2)`` metres."""
        return frame.cell_to_world(self.cells)


@dataclass(frozen=True, eq=False)
class SearchTree:
    """The result of one Dijkstra search from a start: distances and the shortest-path tree.

    Stored compactly (the ``K`` settled cells only), so a search that stopped early costs
    ``O(K)``, not ``O(rows · cols)``; the full grids :attr:`distance` and :attr:`parent` are
    built on first access. Prefer :meth:`distance_at`, :meth:`path_to` and :meth:`paths_to`.

    Attributes:
        start: ``(row, col)`` of the search's start.
        shape: ``(rows, cols)`` of the searched grid.
        settled: ``(K,)`` int64 flat indices ``row * cols + col`` of the settled cells, in the
            order they were settled: by unit buckets of distance (``⌊d⌋`` non-decreasing; within
            a bucket, any order). Read-only.
        settled_distance: ``(K,)`` their shortest-path costs (lengths in cells without a cost
            grid). Read-only.
        settled_parent: ``(K,)`` int64 flat index of each one's predecessor (the start is its
            own). Read-only.

    >>> free = np.ones((3, 4), dtype=bool)
    >>> tree = shortest_path_tree(free, (0, 0))
    >>> round(float(tree.distance[2, 3]), 6), tree.distance_at([[2, 3]]).round(6).tolist()
    (3.828427, [3.828427])
    >>> path = tree.path_to((2, 3))
    >>> path.start, path.goal, len(path), round(path.length, 6)
    ((0, 0), (2, 3), 4, 3.828427)
    """

    start: tuple[int, int]
    shape: tuple[int, int]
    settled: NDArray[np.int64]
    settled_distance: NDArray[np.float64]
    settled_parent: NDArray[np.int64]

    @cached_property
    def _sorted(self) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.int64]]:
        """Settled cells sorted by flat index, with their distances and parents."""
        by_cell = np.argsort(self.settled, kind="stable")
        return self.settled[by_cell], self.settled_distance[by_cell], self.settled_parent[by_cell]

    @cached_property
    def distance(self) -> NDArray[np.float64]:
        """``(rows, cols)`` float grid of the shortest-path costs; ``inf`` where the search did not
        settle the cell (unreachable, beyond ``max_length``, or not needed once all goals were
        settled). Read-only; built on first access."""
        d = np.full(self.shape[0] * self.shape[1], np.inf)
        d[self.settled] = self.settled_distance
        d = d.reshape(self.shape)
        _readonly(d)
        return d

    @cached_property
    def parent(self) -> NDArray[np.int64]:
        """``(rows, cols)`` int64 grid of each settled cell's predecessor (flat index; the start
        is its own); -1 where not settled. Read-only; built on first access."""
        p = np.full(self.shape[0] * self.shape[1], -1, dtype=np.int64)
        p[self.settled] = self.settled_parent
        p = p.reshape(self.shape)
        _readonly(p)
        return p

    @property
    def reached_mask(self) -> NDArray[np.bool_]:
        """Cells with a known shortest path (finite :attr:`distance`)."""
        m = np.zeros(self.shape[0] * self.shape[1], dtype=bool)
        m[self.settled] = True
        return m.reshape(self.shape)

    def distance_at(self, cells: ArrayLike) -> NDArray[np.float64]:
        """Distances ``(G,)`` of ``(G, 2)`` cells (``inf`` where not settled), in ``O(G log K)``.

        Raises:
            OutOfBoundsError: a cell is off the grid.
        """
        c = _cells(cells, self.shape, "cells")
        keys, dist, _ = self._sorted
        flat = c[:, 0] * self.shape[1] + c[:, 1]
        if keys.size == 0:
            return np.full(flat.size, np.inf)
        i = np.minimum(np.searchsorted(keys, flat), keys.size - 1)
        return np.where(keys[i] == flat, dist[i], np.inf)

    def path_to(self, cell: ArrayLike) -> GridPath | None:
        """The shortest path from :attr:`start` to ``cell``, or ``None`` if it was not settled.

        Raises:
            OutOfBoundsError: ``cell`` is off the grid.
        """
        r, c = _cell(cell, self.shape, "cell")
        d = float(self.distance_at([[r, c]])[0])
        if not math.isfinite(d):
            return None
        cols = self.shape[1]
        keys, _, parents = self._sorted
        start = self.start[0] * cols + self.start[1]
        return _path(parents, keys, cols, start, r * cols + c, d)

    def paths_to(self, cells: ArrayLike) -> tuple[GridPath | None, ...]:
        """:meth:`path_to` for each cell of ``(G, 2)`` cells."""
        return tuple(self.path_to(c) for c in _cells(cells, self.shape, "goals"))


# --------------------------------------------------------------------------- public functions
def shortest_path(
    passable: ArrayLike,
    start: ArrayLike,
    goal: ArrayLike,
    *,
    cost: ArrayLike | None = None,
    start_escape: bool = True,
    escape_cost: float = 10.0,
) -> GridPath | None:
    """The shortest path from ``start`` to ``goal`` by A* with the octile heuristic.

    ``f(v) = g(v) + h(v)``, ``h(v) = Δ_max + (√2 − 1) · Δ_min`` with ``Δ`` the row and column
    distances to the goal: the exact distance on an empty grid, so admissible and consistent,
    also with a cost grid (every multiplier is ≥ 1). Moves and weights as in the module
    docstring (Moving AI rules). Without ``cost`` the A* runs over jump points (jump point
    search); with ``cost``, over every cell. Of several shortest paths, any one is returned.

    Args:
        passable: ``(rows, cols)`` bool grid of the cells a robot may enter.
        start: ``(row, col)`` of the start.
        goal: ``(row, col)`` of the goal.
        cost: optional ``(rows, cols)`` float multiplier grid, each ≥ 1 or ``inf`` (blocked).
        start_escape: let a start inside a blocked-by-cost band leave it (module docstring).
        escape_cost: the multiplier of the band cells crossed when escaping (≥ 1).

    Returns:
        The path (``length`` in cells, ``cost`` its weighted cost), a one-cell path of length 0
        when ``start == goal``, or ``None`` when the goal is unreachable or the start or goal is
        blocked.

    Raises:
        OutOfBoundsError: ``start`` or ``goal`` is off the grid.
        ValueError: a grid has the wrong shape or ``cost`` has a value < 1 or NaN.

    >>> grid = np.array([[1, 1, 1], [0, 0, 1], [1, 1, 1]], dtype=bool)
    >>> p = shortest_path(grid, (0, 0), (2, 0))
    >>> p.cells.tolist(), round(p.length, 4)
    ([[0, 0], [0, 1], [0, 2], [1, 2], [2, 2], [2, 1], [2, 0]], 6.0)
    >>> shortest_path(grid, (0, 0), (1, 0)) is None
    True
    """
    grid = _Grid.build(passable, cost, start, start_escape, escape_cost)
    g_r, g_c = _cell(goal, grid.shape, "goal")
    if grid.start_flat < 0:
        return None
    goal_flat = g_r * grid.cols + g_c
    if goal_flat == grid.start_flat:
        return GridPath(np.array([[g_r, g_c]], dtype=np.int64), 0.0, 0.0)
    if not grid.enterable[goal_flat]:
        return None
    ws = _WORKSPACE
    if grid.use_cost:
        grid.run(goal_flat, _NO_GOALS, math.inf)
        if ws.mark[goal_flat] != 2 * ws.gen + 1:
            return None
        return _path(
            ws.parent, _NO_GOALS, grid.cols, grid.start_flat, goal_flat, float(ws.g[goal_flat])
        )
    # Unit costs: jump point search, the same optimal lengths with far fewer heap operations.
    gen = ws.next_generation(grid.rows * grid.cols, False)
    hb, vb = ws.packed(grid.enterable, grid.rows, grid.cols)
    _kernels.search_jps(
        grid.enterable, hb, vb, grid.rows, grid.cols, grid.start_flat, goal_flat, ws.g, ws.parent,
        ws.via, ws.mark, gen,
    )
    if ws.mark[goal_flat] != 2 * gen + 1:
        return None
    cells, n_diag = _kernels.trace_jps(ws.parent, ws.via, grid.cols, grid.start_flat, goal_flat)
    length = (cells.shape[0] - 1 - n_diag) + n_diag * SQRT2
    return GridPath(cells, length, length)


def shortest_path_tree(
    passable: ArrayLike,
    start: ArrayLike,
    *,
    goals: ArrayLike | None = None,
    cost: ArrayLike | None = None,
    max_length: float | None = None,
    start_escape: bool = True,
    escape_cost: float = 10.0,
) -> SearchTree:
    """One Dijkstra search from ``start``: distances and shortest paths to every settled cell.

    ``d(v) = min_u d(u) + w(u, v)``, ``d(start) = 0``, with the weights of the module docstring.
    The search stops when every goal of ``goals`` is settled (if given), when the next cell is
    farther than ``max_length``, or when nothing is left to settle. A blocked start (not
    passable, or inside a cost band with ``start_escape=False``) gives a tree where nothing,
    not even the start, is reached.

    Args:
        passable: ``(rows, cols)`` bool grid of the cells a robot may enter.
        start: ``(row, col)`` of the start.
        goals: optional ``(G, 2)`` cells; the search stops once all are settled.
        cost: optional ``(rows, cols)`` float multiplier grid, each ≥ 1 or ``inf`` (blocked).
        max_length: optional bound on the distance (the search cost; the length in cells when
            ``cost`` is None); cells beyond it are not settled.
        start_escape: let a start inside a blocked-by-cost band leave it (module docstring).
        escape_cost: the multiplier of the band cells crossed when escaping (≥ 1).

    Raises:
        OutOfBoundsError: ``start`` or a goal is off the grid.
        ValueError: a grid has the wrong shape, ``cost`` has a value < 1 or NaN, or
            ``max_length`` is NaN or negative.
    """
    grid = _Grid.build(passable, cost, start, start_escape, escape_cost)
    goal_flat = _NO_GOALS
    if goals is not None:
        gc = _cells(goals, grid.shape, "goals")
        goal_flat = gc[:, 0] * grid.cols + gc[:, 1]
        if goal_flat.size == 0:
            goal_flat = np.array([max(grid.start_flat, 0)], dtype=np.int64)
    bound = math.inf if max_length is None else float(max_length)
    if math.isnan(bound) or bound < 0:
        raise ValueError(f"max_length must be >= 0, got {max_length}")
    if grid.start_flat < 0:
        settled = np.empty(0, dtype=np.int64)
        distance = np.empty(0, dtype=np.float64)
        parent = np.empty(0, dtype=np.int64)
    else:
        n_closed = grid.run(-1, goal_flat, bound)
        ws = _WORKSPACE
        settled = ws.order[:n_closed].astype(np.int64)
        distance = ws.g[settled]
        parent = ws.parent[settled].astype(np.int64)
    for a in (settled, distance, parent):
        _readonly(a)
    return SearchTree(grid.start_rc, grid.shape, settled, distance, parent)


def shortest_paths_from(
    passable: ArrayLike,
    start: ArrayLike,
    goals: ArrayLike,
    *,
    cost: ArrayLike | None = None,
    max_length: float | None = None,
    start_escape: bool = True,
    escape_cost: float = 10.0,
) -> tuple[GridPath | None, ...]:
    """Shortest paths from one start to many goals with ONE Dijkstra frontier.

    Equivalent to ``[shortest_path(passable, start, g, cost=cost) for g in goals]`` in path costs
    (lengths, without a cost grid; of several equally cheap paths either may be returned), but the
    search runs once and stops when every goal is settled or the frontier passes ``max_length``.

    Args:
        passable: ``(rows, cols)`` bool grid of the cells a robot may enter.
        start: ``(row, col)`` of the start.
        goals: ``(G, 2)`` goal cells.
        cost: optional ``(rows, cols)`` float multiplier grid, each ≥ 1 or ``inf`` (blocked).
        max_length: optional bound on the path cost; farther goals get ``None``.
        start_escape: let a start inside a blocked-by-cost band leave it (module docstring).
        escape_cost: the multiplier of the band cells crossed when escaping (≥ 1).

    Returns:
        One entry per goal, in order: its path, or ``None`` if unreachable, blocked or farther
        than ``max_length``.

    Raises:
        OutOfBoundsError: ``start`` or a goal is off the grid.

    >>> grid = np.ones((4, 4), dtype=bool)
    >>> a, b = shortest_paths_from(grid, (0, 0), [[0, 3], [3, 3]])
    >>> a.length, round(b.length, 4)
    (3.0, 4.2426)
    """
    tree = shortest_path_tree(
        passable,
        start,
        goals=goals,
        cost=cost,
        max_length=max_length,
        start_escape=start_escape,
        escape_cost=escape_cost,
    )
    return tree.paths_to(goals)


def distance_field_from(
    passable: ArrayLike,
    start: ArrayLike,
    *,
    cost: ArrayLike | None = None,
    max_length: float | None = None,
    start_escape: bool = True,
    escape_cost: float = 10.0,
) -> NDArray[np.float64]:
    """The shortest-path distance (cost) from ``start`` to every cell; ``inf`` where unreachable.

    The :attr:`SearchTree.distance` of :func:`shortest_path_tree` without goals (read-only).

    >>> grid = np.array([[1, 0, 1], [1, 0, 1]], dtype=bool)
    >>> distance_field_from(grid, (0, 0)).tolist()
    [[0.0, inf, inf], [1.0, inf, inf]]
    """
    return shortest_path_tree(
        passable,
        start,
        cost=cost,
        max_length=max_length,
        start_escape=start_escape,
        escape_cost=escape_cost,
    ).distance


def traversal_cost(
    known: OccupancyMap, *, inflation_radius_m: float, unknown_cost: float = 2.0,
    frame_is_wall: bool = False,
) -> NDArray[np.float64]:
    """Per-cell multiplier grid for cost-aware planning on a partially known map.

    ``c = inf`` on occupied cells and on cells whose centre is closer than
    ``inflation_radius_m + resolution_m / 2`` to an occupied cell's centre (a disc robot of that
    radius at the cell centre would overlap the occupied square's axis-aligned face; computed with
    a Euclidean distance transform), ``c = unknown_cost`` on other unknown cells (a robot planning
    optimistically may cross them, at a price), ``c = 1`` on free cells. ``inflation_radius_m = 0``
    blocks the occupied cells only. Unknown cells are not inflated. With ``frame_is_wall`` the
    outside of the frame counts as occupied too (as for a controller that treats the frame as
    the world's boundary): the cells within the same distance of the outside cells' centres are
    blocked as well.

    Use it with ``passable = known.passable(unknown_is_free=True)``: the cells that are passable but
    of infinite cost are the inflation band that ``start_escape`` lets a robot leave.

    Args:
        known: the robots' current map.
        inflation_radius_m: robot radius (plus any safety margin), metres, ≥ 0.
        unknown_cost: multiplier of unknown cells, ≥ 1 (``inf``: unknown cells are blocked).
        frame_is_wall: inflate from the frame's border too.

    Returns:
        ``(rows, cols)`` float64 grid, each value ≥ 1 or ``inf``.

    Raises:
        ValueError: ``inflation_radius_m`` < 0 or not finite, or ``unknown_cost`` < 1 or NaN.

    >>> from teamsearch.maps.grid import OccupancyMap
    >>> occ = np.array([[0, 0, 0, 0], [0, 0, 0, 100], [-1, -1, 0, 0]], dtype=np.int8)
    >>> known = OccupancyMap(Frame(0.0, 0.0, 0.5, 3, 4), occ)
    >>> traversal_cost(known, inflation_radius_m=0.5).tolist()
    [[1.0, 1.0, inf, inf], [1.0, 1.0, inf, inf], [2.0, 2.0, inf, inf]]
    >>> traversal_cost(known, inflation_radius_m=0.5, frame_is_wall=True).tolist()
    [[inf, inf, inf, inf], [inf, 1.0, inf, inf], [inf, inf, inf, inf]]
    """
    if not math.isfinite(inflation_radius_m) or inflation_radius_m < 0:
        raise ValueError(f"inflation_radius_m must be finite and >= 0, got {inflation_radius_m}")
    if math.isnan(unknown_cost) or unknown_cost < 1:
        raise ValueError(f"unknown_cost must be >= 1, got {unknown_cost}")
    occupied = known.occupied_mask
    cost = np.ones(known.shape, dtype=np.float64)
    cost[known.unknown_mask] = unknown_cost
    if occupied.any():
        cost[inflated_mask(occupied, known.frame.resolution_m, inflation_radius_m)] = np.inf
    if frame_is_wall:
        res = known.frame.resolution_m
        limit = inflation_radius_m + 0.5 * res
        rows, cols = known.shape
        # centre-to-centre distance, in cells, to the nearest cell just outside the frame
        dr = np.minimum(np.arange(1, rows + 1), np.arange(rows, 0, -1))
        dc = np.minimum(np.arange(1, cols + 1), np.arange(cols, 0, -1))
        cost[(dr[:, None] * res < limit) | (dc[None, :] * res < limit)] = np.inf
    return cost


_MAX_DISC_ROWS = 33
"""Above this many disc rows the inflation uses scipy's distance transform instead."""


def inflated_mask(
    occupied: NDArray[np.bool_], resolution_m: float, inflation_radius_m: float
) -> NDArray[np.bool_]:
    """Cells whose centre is closer than ``inflation_radius_m + resolution_m / 2`` to an
    occupied cell's centre (the blocked cells of :func:`traversal_cost`).

    Exactly ``edt(~occupied) · res < r + res / 2`` with ``edt`` the Euclidean distance
    transform in cells (scipy's): for a small disc it is evaluated as a dilation by the disc
    ``{(dr, dc) : √(dr² + dc²) · res < r + res / 2}`` (the same floating-point test, so the
    same cells), row by row in O(cells · disc rows); for a large one by the transform itself.

    >>> occ = np.zeros((3, 5), bool); occ[1, 2] = True
    >>> inflated_mask(occ, 1.0, 0.6).astype(int).tolist()   # √2 ≥ 0.6 + 0.5: no diagonals
    [[0, 0, 1, 0, 0], [0, 1, 1, 1, 0], [0, 0, 1, 0, 0]]
    """
    occ = np.ascontiguousarray(occupied, dtype=bool)
    if not occ.any():  # (scipy's transform has no background to measure from)
        return np.zeros(occ.shape, dtype=bool)
    res = float(resolution_m)
    limit = inflation_radius_m + 0.5 * res
    t = 0
    while np.sqrt(float((t + 1) * (t + 1))) * res < limit:
        t += 1
        if 2 * t + 1 > _MAX_DISC_ROWS:
            return np.asarray(ndimage.distance_transform_edt(~occ) * res < limit, dtype=bool)
    dr = np.abs(np.arange(-t, t + 1, dtype=np.int64))
    dc = np.arange(t + 1, dtype=np.int64)
    inside = np.sqrt((dr * dr).astype(np.float64)[:, None]
                     + (dc * dc).astype(np.float64)[None, :]) * res < limit
    # the test is monotone in |dc|: the half width is the number of True entries minus one
    half_widths = inside.sum(axis=1).astype(np.int64) - 1
    out = np.zeros(occ.shape, dtype=bool)
    _kernels.inflate_by_rows(occ, half_widths, out)
    return out


# --------------------------------------------------------------------------- helpers
def _cell(cell: ArrayLike, shape: tuple[int, int], what: str) -> tuple[int, int]:
    a = np.asarray(cell)
    if a.shape != (2,) or not (
        np.issubdtype(a.dtype, np.integer) or np.all(np.equal(np.floor(a), a))
    ):
        raise ValueError(f"{what} must be a (row, col) pair of integers, got {cell!r}")
    r, c = int(a[0]), int(a[1])
    if not (0 <= r < shape[0] and 0 <= c < shape[1]):
        raise OutOfBoundsError(f"{what} ({r}, {c}) is outside the grid {shape}")
    return r, c


def _cells(cells: ArrayLike, shape: tuple[int, int], what: str) -> NDArray[np.int64]:
    a = np.asarray(cells)
    if a.size == 0:
        return np.empty((0, 2), dtype=np.int64)
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"{what} must have shape (G, 2), got {a.shape}")
    if not np.issubdtype(a.dtype, np.integer) and not np.all(np.equal(np.floor(a), a)):
        raise ValueError(f"{what} must be integer cells")
    a = a.astype(np.int64)
    inside = (a[:, 0] >= 0) & (a[:, 0] < shape[0]) & (a[:, 1] >= 0) & (a[:, 1] < shape[1])
    if not np.all(inside):
        bad = a[~inside][0]
        raise OutOfBoundsError(f"{what}: cell ({bad[0]}, {bad[1]}) is outside the grid {shape}")
    return a


def _path(
    parents: NDArray[np.signedinteger[Any]],
    keys: NDArray[np.int64],
    cols: int,
    start: int,
    goal: int,
    cost: float,
) -> GridPath:
    cells, n_diag = _kernels.trace(parents, keys, cols, start, goal)
    n_steps = cells.shape[0] - 1
    return GridPath(cells, (n_steps - n_diag) + n_diag * SQRT2, cost)


def _same_cells(a: NDArray[np.bool_], b: NDArray[np.bool_]) -> bool:
    """Whether two contiguous flat bool arrays of one size are equal, compared 8 cells at a
    time."""
    n8 = a.size - a.size % 8
    return bool(
        _kernels.equal_words(a[:n8].view(np.uint64), b[:n8].view(np.uint64))
        and np.array_equal(a[n8:], b[n8:])
    )


class _Workspace(threading.local):
    """Per-thread search buffers reused across queries (see :func:`_kernels.search`).

    Reusing them avoids clearing (generation stamps) and, above all, the page faults of fresh
    multi-megabyte arrays, which otherwise cost more than a short search. Private and
    invisible to callers: every public function copies what it returns.
    """

    _MAX_GEN = (2**31 - 2) // 2

    def __init__(self) -> None:
        self.g = np.empty(0, dtype=np.float64)
        self.parent = np.empty(0, dtype=np.int32)
        self.via = np.empty(0, dtype=np.int32)
        self.mark = np.empty(0, dtype=np.int32)
        self.goal_mark = np.empty(0, dtype=np.int32)
        self.order = np.empty(0, dtype=np.int32)
        self.gen = 0
        self._packed_of = np.empty(0, dtype=np.bool_)
        self._packed: tuple[NDArray[np.uint64], NDArray[np.uint64]] = (
            np.empty((0, 0), np.uint64), np.empty((0, 0), np.uint64))

    def packed(
        self, enterable: NDArray[np.bool_], rows: int, cols: int
    ) -> tuple[NDArray[np.uint64], NDArray[np.uint64]]:
        """The flat grid ``enterable`` packed along rows and along columns for the block-based
        jumps (:func:`_kernels.pack_lines`); the last packing is reused while the grid it was
        made from is equal, cell for cell, to this one (one pass of word compares)."""
        key = self._packed_of
        if key.size == enterable.size and self._packed[0].shape[0] == rows + 2 and (
            _same_cells(key, enterable)
        ):
            return self._packed
        hb = np.zeros((rows + 2, (cols + 2 + 63) // 64), dtype=np.uint64)
        vb = np.zeros((cols + 2, (rows + 2 + 63) // 64), dtype=np.uint64)
        _kernels.pack_lines(enterable, rows, cols, hb, vb)
        self._packed_of = enterable.copy()
        self._packed = (hb, vb)
        return self._packed

    def next_generation(self, n: int, with_goals: bool) -> int:
        """Make room for ``n`` cells and return a fresh generation number."""
        if self.mark.size < n:
            self.g = np.empty(n, dtype=np.float64)
            self.parent = np.empty(n, dtype=np.int32)
            self.via = np.empty(n, dtype=np.int32)
            self.mark = np.zeros(n, dtype=np.int32)
            self.order = np.empty(n, dtype=np.int32)
            self.goal_mark = np.empty(0, dtype=np.int32)
        if with_goals and self.goal_mark.size < n:
            self.goal_mark = np.zeros(self.mark.size, dtype=np.int32)
        self.gen += 1
        if self.gen > self._MAX_GEN:
            self.mark[:] = 0
            self.goal_mark[:] = 0
            self.gen = 1
        return self.gen


_WORKSPACE = _Workspace()


def _run_search(
    enterable: NDArray[np.bool_], cost: NDArray[np.float64], use_cost: bool, rows: int,
    cols: int, start_flat: int, goal: int, goals: NDArray[np.int64], max_cost: float,
    max_step: float,
) -> int:
    """Search into the thread's workspace (a fresh generation ``ws.gen``): Dijkstra with unit
    buckets when ``goal < 0`` and ``max_step`` is small, else the heap search; returns the
    number of settled cells, listed first in ``ws.order``."""
    ws = _WORKSPACE
    gen = ws.next_generation(rows * cols, goals.size > 0)
    if goal < 0 and max_step <= _MAX_BUCKETS:
        return int(_kernels.dijkstra_buckets(
            enterable, cost, use_cost, rows, cols, start_flat, goals, max_cost, max_step, ws.g,
            ws.parent, ws.mark, ws.goal_mark, gen, ws.order,
        ))
    return int(_kernels.search(
        enterable, cost, use_cost, rows, cols, start_flat, goal, goals, max_cost, ws.g,
        ws.parent, ws.mark, ws.goal_mark, gen, ws.order,
    ))


@dataclass(frozen=True, eq=False)
class PreparedGrid:
    """A passable + cost grid validated and flattened ONCE for many searches (internal).

    For trusted callers that search the same grid from many starts (the team planner: one
    search per robot): :func:`prepare_grid` does the O(rows · cols) checks and flattening of
    :func:`shortest_path_tree` once, and :func:`search_prepared` then costs only the search.

    Attributes:
        rows: grid rows.
        cols: grid columns.
        passable: ``(rows · cols,)`` bool, read-only.
        cost: ``(rows · cols,)`` float multipliers (each ≥ 1 or ``inf``), read-only.
        enterable: ``passable & isfinite(cost)``, read-only.
        max_step: √2 × the largest multiplier of an enterable cell (≥ √2).
    """

    rows: int
    cols: int
    passable: NDArray[np.bool_]
    cost: NDArray[np.float64]
    enterable: NDArray[np.bool_]
    max_step: float


def prepare_grid(passable: ArrayLike, cost: ArrayLike) -> PreparedGrid:
    """Validate and flatten a search grid for :func:`search_prepared` (copies; read-only).

    Raises:
        ValueError: as :func:`shortest_path_tree` for a bad ``passable`` or ``cost``.

    >>> g = prepare_grid(np.ones((2, 3), bool), np.array([[1.0, 2.0, np.inf]] * 2))
    >>> g.enterable.tolist(), round(g.max_step, 6)
    ([True, True, False, True, True, False], 2.828427)
    """
    p = np.array(passable, dtype=np.bool_, order="C", copy=True)
    if p.ndim != 2 or p.size == 0:
        raise ValueError(f"passable must be a non-empty 2-D grid, got shape {p.shape}")
    c = np.array(cost, dtype=np.float64, order="C", copy=True)
    if c.shape != p.shape:
        raise ValueError(f"cost shape {c.shape} != passable shape {p.shape}")
    if not bool(np.all(c >= 1.0)):  # also rejects NaN
        raise ValueError("cost multipliers must be >= 1 (inf = blocked), without NaN")
    flat_p, flat_c = p.reshape(-1), c.reshape(-1)
    enterable = flat_p & np.isfinite(flat_c)
    top = float(np.max(flat_c, where=enterable, initial=1.0))
    for a in (flat_p, flat_c, enterable):
        _readonly(a)
    return PreparedGrid(int(p.shape[0]), int(p.shape[1]), flat_p, flat_c, enterable,
                        SQRT2 * top)


@dataclass(frozen=True, eq=False)
class WorkspaceResult:
    """The result of :func:`search_prepared`: VIEWS of this thread's search workspace, valid
    only until the next search in the thread (internal; read, never keep or write).

    A flat cell ``v`` was settled iff ``mark[v] == closed``; then ``g[v]`` is its distance and
    ``parent[v]`` its predecessor (the start is its own).
    """

    g: NDArray[np.float64]
    parent: NDArray[np.int32]
    mark: NDArray[np.int32]
    closed: int
    n_settled: int


def search_prepared(
    grid: PreparedGrid, start_flat: int, goals_flat: NDArray[np.int64], max_length: float
) -> WorkspaceResult | None:
    """:func:`shortest_path_tree` on a :class:`PreparedGrid` for a trusted caller, without
    argument checks or copies of the result.

    ``start_flat`` must be on the grid and ``goals_flat`` (int64 flat indices, on the grid)
    non-empty; ``max_length`` ≥ 0 (``inf`` for none). The same search, so the same settled
    cells, distances and parents as :func:`shortest_path_tree` with ``goals`` and
    ``max_length``. Returns ``None`` (nothing searched) when the start is not enterable, i.e.
    not passable or inside a cost band: the caller then uses :func:`shortest_path_tree`, which
    handles the start escape.
    """
    if not grid.enterable[start_flat]:
        return None
    n = _run_search(grid.enterable, grid.cost, True, grid.rows, grid.cols, start_flat, -1,
                    goals_flat, max_length, grid.max_step)
    ws = _WORKSPACE
    return WorkspaceResult(ws.g, ws.parent, ws.mark, 2 * ws.gen + 1, n)


@dataclass(frozen=True)
class _Grid:
    """Validated, flattened search input. ``start_flat`` is -1 when the start is blocked."""

    rows: int
    cols: int
    enterable: NDArray[np.bool_]
    cost: NDArray[np.float64]
    use_cost: bool
    start_flat: int
    start_rc: tuple[int, int]

    @property
    def shape(self) -> tuple[int, int]:
        return (self.rows, self.cols)

    def run(self, goal: int, goals: NDArray[np.int64], max_cost: float) -> int:
        """Search into the thread's workspace (generation ``ws.gen``); returns the number of
        settled cells, listed first in ``ws.order``."""
        max_step = self.max_step() if goal < 0 else math.inf
        return _run_search(self.enterable, self.cost, self.use_cost, self.rows, self.cols,
                           self.start_flat, goal, goals, max_cost, max_step)

    def max_step(self) -> float:
        """An upper bound on one step's weight: √2 × the largest multiplier of an enterable
        cell (the start's included)."""
        if not self.use_cost:
            return SQRT2
        top = float(np.max(self.cost, where=self.enterable, initial=1.0))
        return SQRT2 * max(top, float(self.cost[self.start_flat]))

    @staticmethod
    def build(
        passable: ArrayLike,
        cost: ArrayLike | None,
        start: ArrayLike,
        start_escape: bool,
        escape_cost: float,
    ) -> _Grid:
        p = np.asarray(passable)
        if p.ndim != 2 or p.size == 0:
            raise ValueError(f"passable must be a non-empty 2-D grid, got shape {p.shape}")
        p = np.ascontiguousarray(p, dtype=np.bool_)
        rows, cols = int(p.shape[0]), int(p.shape[1])
        sr, sc = _cell(start, (rows, cols), "start")
        s = sr * cols + sc
        flat_p = p.reshape(-1)
        if cost is None:
            blocked = not flat_p[s]
            return _Grid(rows, cols, flat_p, _NO_COST, False, -1 if blocked else s, (sr, sc))
        c = np.asarray(cost, dtype=np.float64)
        if c.shape != p.shape:
            raise ValueError(f"cost shape {c.shape} != passable shape {p.shape}")
        if not bool(np.all(c >= 1.0)):  # also rejects NaN
            raise ValueError("cost multipliers must be >= 1 (inf = blocked), without NaN")
        if math.isnan(escape_cost) or escape_cost < 1:
            raise ValueError(f"escape_cost must be >= 1, got {escape_cost}")
        flat_c = np.ascontiguousarray(c).reshape(-1)
        finite = np.isfinite(flat_c)
        enterable = flat_p & finite
        if not flat_p[s]:
            return _Grid(rows, cols, enterable, flat_c, True, -1, (sr, sc))
        if not finite[s]:
            if not start_escape:
                return _Grid(rows, cols, enterable, flat_c, True, -1, (sr, sc))
            band = _kernels.escape_region(flat_p, finite, rows, cols, s, _ESCAPE_SLACK_CELLS)
            flat_c = flat_c.copy()
            flat_c[band] = escape_cost
            flat_c[s] = escape_cost
            enterable = enterable.copy()
            enterable[band] = True
        return _Grid(rows, cols, enterable, flat_c, True, s, (sr, sc))
