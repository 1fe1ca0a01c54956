"""A* (and Dijkstra with huge heuristic multipliers) on the binary heap, and the escape region
of a start inside an obstacle."""
from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from teamsearch.planning._kernels.heap import (
    _heap_grown,
    _heap_pop,
    _heap_push,
    _mark_goals,
    _moves,
    _octile,
    _quantize,
    _relax,
)


@njit(cache=True)
def search(
    enterable: NDArray[np.bool_],
    cost: NDArray[np.float64],
    use_cost: bool,
    rows: int,
    cols: int,
    start: int,
    goal: int,
    goals: NDArray[np.int64],
    max_cost: float,
    g: NDArray[np.float64],
    parent: NDArray[np.int32],
    mark: NDArray[np.int32],
    goal_mark: NDArray[np.int32],
    gen: int,
    order: NDArray[np.int32],
) -> int:
    """A* (``goal ≥ 0``) or Dijkstra (``goal < 0``) from ``start`` over flat grids.

    The per-cell outputs go into a caller's workspace (``g``, ``parent``, ``mark``, each of at
    least ``rows * cols`` entries) that is never cleared: a cell's entries are valid only where
    ``mark`` says so for this search's generation ``gen`` (``mark == 2·gen`` open,
    ``2·gen + 1`` closed; anything smaller: not reached). A reused workspace thus costs nothing
    to reset and its memory pages stay mapped, which matters more than the search itself for
    short queries on large grids. ``gen`` must exceed every generation used before on it.

    Args:
        enterable: flat bool grid of the cells a path may use (``start`` need not be one).
        cost: flat per-cell multiplier grid (read only when ``use_cost``), finite where enterable.
        use_cost: whether step weights are scaled by ``(cost[u] + cost[v]) / 2``.
        rows: grid rows.
        cols: grid columns.
        start: flat index of the start.
        goal: flat index of the A* goal (octile heuristic), or -1 for Dijkstra.
        goals: Dijkstra only: flat goal indices; the search stops once all are settled
            (empty: no such stop).
        max_cost: the search stops before settling a cell farther than this.
        g: workspace, tentative distances.
        parent: workspace, predecessor flat indices (the start is its own).
        mark: workspace, per-cell generation stamps as above.
        goal_mark: workspace for ``goals`` (``== gen``: a goal not yet settled); may be empty
            when ``goals`` is.
        gen: this search's generation, ≥ 1.
        order: workspace; its first entries receive the closed cells in the order settled.

    Returns:
        The number ``K`` of closed (settled) cells, ``order[:K]``. Their distances and parents
        are final.
    """
    open_ = 2 * gen
    closed = open_ + 1
    astar = goal >= 0
    gr = goal // cols if astar else 0
    gc = goal % cols if astar else 0

    remaining = _mark_goals(goals, goal_mark, gen)

    move_v = np.empty(8, dtype=np.int64)
    move_len = np.empty(8, dtype=np.float64)
    heap = np.empty((3, 1024), dtype=np.int64)
    size = 0
    # A* only: successors whose key equals the key just popped are minimal too, so they skip
    # the heap and go on a LIFO stack that is drained first (deepest first, like the tie-break).
    stack = np.empty(1024, dtype=np.int64)
    n_stack = 0
    n_closed = 0

    g[start] = 0.0
    parent[start] = start
    mark[start] = open_
    h0 = _octile(start // cols - gr, start % cols - gc) if astar else 0.0
    _heap_push(heap, size, _quantize(h0), _quantize(h0), start)
    size += 1

    while True:
        if n_stack > 0:
            n_stack -= 1
            u = stack[n_stack]
        elif size > 0:
            u = _heap_pop(heap, size)
            size -= 1
        else:
            break
        if mark[u] == closed:
            continue
        gu = g[u]
        if gu > max_cost:
            break
        mark[u] = closed
        order[n_closed] = u
        n_closed += 1
        if astar:
            if u == goal:
                break
        elif remaining > 0 and goal_mark[u] == gen:
            goal_mark[u] = gen - 1
            remaining -= 1
            if remaining == 0:
                break
        key_u = _quantize(gu + _octile(u // cols - gr, u % cols - gc)) if astar else -1
        n_moves = _moves(enterable, rows, cols, u, move_v, move_len)
        for j in range(n_moves):
            v = move_v[j]
            gv = _relax(g, parent, mark, cost, use_cost, u, v, move_len[j], gen)
            if gv < 0:
                continue
            h = _octile(v // cols - gr, v % cols - gc) if astar else 0.0
            key = _quantize(gv + h)
            if key == key_u:
                if n_stack == stack.size:
                    stack = np.concatenate((stack, np.empty_like(stack)))
                stack[n_stack] = v
                n_stack += 1
                continue
            if size == heap.shape[1]:
                heap = _heap_grown(heap, size)
            _heap_push(heap, size, key, _quantize(h), v)
            size += 1
    return n_closed


@njit(cache=True)
def escape_region(
    passable: NDArray[np.bool_],
    finite: NDArray[np.bool_],
    rows: int,
    cols: int,
    start: int,
    slack: float,
) -> NDArray[np.int64]:
    """The cells a robot stuck in a blocked-by-cost band may cross to get out of it.

    The band is the set of cells that are passable but of infinite cost (inside the inflation
    of an obstacle). From ``start`` (in the band) a Dijkstra restricted to the band, under the
    same move rules with "enterable" meaning passable, finds the octile distance ``d_exit`` to
    the nearest band cell with a legal move into a finite-cost cell. Returned: the flat indices
    of the band cells settled within ``d_exit + slack``, i.e. the ways out no longer than the
    shortest one by more than ``slack`` cells. Empty when the band has no exit.
    """
    n = rows * cols
    empty = np.empty(0, dtype=np.int64)
    band = passable & ~finite
    g = np.empty(n, dtype=np.float64)
    parent = np.empty(n, dtype=np.int32)
    mark = np.zeros(n, dtype=np.int32)
    order = np.empty(n, dtype=np.int32)
    move_v = np.empty(8, dtype=np.int64)
    move_len = np.empty(8, dtype=np.float64)
    # Runtime False and -1, not literals: literals would make numba compile a second
    # specialisation of `search` (about 7 s on a fresh install) instead of reusing the planners'.
    no_cost = rows < 0
    no_goal = -1 + 0 * rows
    # Widen the band search geometrically until an exit is found or the band is exhausted.
    bound = 8.0
    gen = 0
    while True:
        gen += 1
        search(band, np.empty(0), no_cost, rows, cols, start, no_goal, empty, bound, g, parent,
               mark, empty.astype(np.int32), gen, order)
        settled = np.flatnonzero(mark == 2 * gen + 1)
        d_exit = np.inf
        for i in range(settled.size):
            u = int(settled[i])
            for j in range(_moves(passable, rows, cols, u, move_v, move_len)):
                if finite[move_v[j]] and g[u] < d_exit:
                    d_exit = g[u]
        exhausted = not np.any(mark == 2 * gen)
        if d_exit + slack <= bound or exhausted:
            break
        bound *= 4.0
    if d_exit == np.inf:
        return empty
    return settled[g[settled] <= d_exit + slack]
