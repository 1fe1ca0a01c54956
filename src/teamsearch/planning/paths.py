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
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from teamsearch.planning import _kernels
from teamsearch.planning.costgrid import inflated_mask as inflated_mask
from teamsearch.planning.costgrid import traversal_cost
from teamsearch.planning.gridpath import (
    SQRT2,
    GridPath,
    SearchTree,
    _cell,
    _cells,
    _path,
    _readonly,
)

__all__ = [
    "GridPath",
    "SearchTree",
    "distance_field_from",
    "shortest_path",
    "shortest_path_tree",
    "shortest_paths_from",
    "traversal_cost",
]

_NO_GOALS = np.empty(0, dtype=np.int64)
_NO_COST = np.empty(0, dtype=np.float64)
_ESCAPE_SLACK_CELLS = 1.0
_MAX_BUCKETS = 4096.0
"""Dijkstra uses a unit-width bucket ring (one bucket per unit of step weight) up to this step
weight, a binary heap beyond (cost grids with huge multipliers)."""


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


# --------------------------------------------------------------------------- helpers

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
