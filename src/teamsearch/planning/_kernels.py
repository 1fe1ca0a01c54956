"""numba kernels of :mod:`teamsearch.planning.paths`: A* and Dijkstra on flat grids.

Private: the public, validated API is in :mod:`teamsearch.planning.paths`. Every kernel works on
C-order flattened ``[row, col]`` grids (cell ``v = row * cols + col``) and allocates its own
outputs, so no argument is ever modified.

Graph (the Moving AI rules): 8-connected moves, straight step 1, diagonal step √2, and no corner
cutting: a diagonal step is legal only if both orthogonally adjacent cells are enterable. With a
cost grid ``c`` the weight of the step ``u → v`` is ``|u v| · (c[u] + c[v]) / 2``.

Priority queue: a binary min-heap of ``(key, tie, cell)`` in three flat arrays, with lazy deletion
(a cell may be pushed again when its tentative distance improves; stale entries are skipped when
popped because the cell is already closed). A* breaks ``f`` ties toward the smaller heuristic
(the deeper node), which keeps the open list small on open maps.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

SQRT2 = float(np.sqrt(2.0))

UNSEEN: int = 0
"""State of a cell never reached."""
OPEN: int = 1
"""State of a cell with a tentative distance, in the heap."""
CLOSED: int = 2
"""State of a settled cell: its distance and parent are final."""

# Neighbour offsets: the four straight moves first, then the four diagonals.
_DR = np.array([-1, 1, 0, 0, -1, -1, 1, 1], dtype=np.int64)
_DC = np.array([0, 0, -1, 1, -1, 1, -1, 1], dtype=np.int64)


@njit(cache=True, inline="always")
def _less(hk: NDArray[np.float64], ht: NDArray[np.float64], i: int, j: int) -> bool:
    return bool(hk[i] < hk[j] or (hk[i] == hk[j] and ht[i] < ht[j]))


@njit(cache=True)
def _heap_push(
    hk: NDArray[np.float64],
    ht: NDArray[np.float64],
    hv: NDArray[np.int64],
    size: int,
    key: float,
    tie: float,
    cell: int,
) -> None:
    """Insert at position ``size`` (capacity checked by the caller) and sift up."""
    i = size
    while i > 0:
        p = (i - 1) >> 1
        if hk[p] < key or (hk[p] == key and ht[p] <= tie):
            break
        hk[i] = hk[p]
        ht[i] = ht[p]
        hv[i] = hv[p]
        i = p
    hk[i] = key
    ht[i] = tie
    hv[i] = cell


@njit(cache=True)
def _heap_pop(
    hk: NDArray[np.float64], ht: NDArray[np.float64], hv: NDArray[np.int64], size: int
) -> int:
    """Remove the minimum of a heap of ``size`` ≥ 1 entries and return its cell."""
    top = int(hv[0])
    last = size - 1
    key = hk[last]
    tie = ht[last]
    cell = hv[last]
    i = 0
    while True:
        child = 2 * i + 1
        if child >= last:
            break
        if child + 1 < last and _less(hk, ht, child + 1, child):
            child += 1
        if hk[child] < key or (hk[child] == key and ht[child] < tie):
            hk[i] = hk[child]
            ht[i] = ht[child]
            hv[i] = hv[child]
            i = child
        else:
            break
    if last > 0:
        hk[i] = key
        ht[i] = tie
        hv[i] = cell
    return top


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
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.uint8]]:
    """A* (``goal ≥ 0``) or Dijkstra (``goal < 0``) from ``start`` over flat grids.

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

    Returns:
        ``(g, parent, state)``: tentative distances (valid where ``state != UNSEEN``; the
        array is uninitialised elsewhere), predecessor flat indices (same validity) and the
        per-cell state (``UNSEEN``, ``OPEN`` or ``CLOSED``). Distances and parents of
        ``CLOSED`` cells are final.
    """
    n = rows * cols
    g = np.empty(n, dtype=np.float64)
    parent = np.empty(n, dtype=np.int64)
    state = np.zeros(n, dtype=np.uint8)
    astar = goal >= 0
    gr = goal // cols if astar else 0
    gc = goal % cols if astar else 0

    is_goal = np.zeros(n if goals.size > 0 else 0, dtype=np.uint8)
    remaining = 0
    for k in range(goals.size):
        if is_goal[goals[k]] == 0:
            is_goal[goals[k]] = 1
            remaining += 1

    capacity = 1024
    hk = np.empty(capacity, dtype=np.float64)
    ht = np.empty(capacity, dtype=np.float64)
    hv = np.empty(capacity, dtype=np.int64)
    size = 0

    g[start] = 0.0
    parent[start] = start
    state[start] = OPEN
    h0 = 0.0
    if astar:
        dr0 = abs(start // cols - gr)
        dc0 = abs(start % cols - gc)
        h0 = (dr0 + dc0) + (SQRT2 - 2.0) * min(dr0, dc0)
    _heap_push(hk, ht, hv, size, h0, h0, start)
    size += 1

    while size > 0:
        u = _heap_pop(hk, ht, hv, size)
        size -= 1
        if state[u] == CLOSED:
            continue
        gu = g[u]
        if gu > max_cost:
            break
        state[u] = CLOSED
        if astar:
            if u == goal:
                break
        elif remaining > 0 and is_goal[u] == 1:
            remaining -= 1
            if remaining == 0:
                break
        ur = u // cols
        uc = u % cols
        cu = cost[u] if use_cost else 1.0
        for k in range(8):
            vr = ur + _DR[k]
            vc = uc + _DC[k]
            if vr < 0 or vr >= rows or vc < 0 or vc >= cols:
                continue
            v = vr * cols + vc
            if not enterable[v] or state[v] == CLOSED:
                continue
            if k < 4:
                step = 1.0
            else:
                # No corner cutting: both orthogonal neighbours must be enterable.
                if not enterable[vr * cols + uc] or not enterable[ur * cols + vc]:
                    continue
                step = SQRT2
            if use_cost:
                step = step * 0.5 * (cu + cost[v])
            gv = gu + step
            if state[v] == OPEN and gv >= g[v]:
                continue
            g[v] = gv
            parent[v] = u
            state[v] = OPEN
            if astar:
                dr = abs(vr - gr)
                dc = abs(vc - gc)
                h = (dr + dc) + (SQRT2 - 2.0) * min(dr, dc)
                key = gv + h
            else:
                h = 0.0
                key = gv
            if size == capacity:
                capacity *= 2
                hk2 = np.empty(capacity, dtype=np.float64)
                ht2 = np.empty(capacity, dtype=np.float64)
                hv2 = np.empty(capacity, dtype=np.int64)
                hk2[:size] = hk[:size]
                ht2[:size] = ht[:size]
                hv2[:size] = hv[:size]
                hk, ht, hv = hk2, ht2, hv2
            _heap_push(hk, ht, hv, size, key, h, v)
            size += 1
    return g, parent, state


@njit(cache=True)
def trace(
    parent: NDArray[np.int64], cols: int, start: int, goal: int
) -> tuple[NDArray[np.int64], int]:
    """Cells ``(N, 2)`` of ``(row, col)`` from ``start`` to a settled ``goal`` and the number of
    diagonal steps among them, following ``parent`` pointers."""
    count = 1
    v = goal
    while v != start:
        v = parent[v]
        count += 1
    cells = np.empty((count, 2), dtype=np.int64)
    diagonal = 0
    v = goal
    i = count - 1
    while True:
        cells[i, 0] = v // cols
        cells[i, 1] = v % cols
        if v == start:
            break
        p = parent[v]
        if (v // cols != p // cols) and (v % cols != p % cols):
            diagonal += 1
        v = p
        i -= 1
    return cells, diagonal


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
    inf = np.inf
    empty = np.empty(0, dtype=np.int64)
    band = passable & ~finite
    # Widen the band search geometrically until an exit is found or the band is exhausted.
    bound = 8.0
    while True:
        g, _, state = search(band, np.empty(0), False, rows, cols, start, -1, empty, bound)
        settled = np.flatnonzero(state == CLOSED)
        d_exit = inf
        for u in settled:
            ur = u // cols
            uc = u % cols
            for k in range(8):
                vr = ur + _DR[k]
                vc = uc + _DC[k]
                if vr < 0 or vr >= rows or vc < 0 or vc >= cols:
                    continue
                v = vr * cols + vc
                if not finite[v] or not passable[v]:
                    continue
                if k >= 4 and (not passable[vr * cols + uc] or not passable[ur * cols + vc]):
                    continue
                if g[u] < d_exit:
                    d_exit = g[u]
        exhausted = settled.size == np.count_nonzero(state)
        if d_exit + slack <= bound or exhausted:
            break
        bound *= 4.0
    if d_exit == inf:
        return empty
    keep = np.zeros(settled.size, dtype=np.bool_)
    for i in range(settled.size):
        keep[i] = g[settled[i]] <= d_exit + slack
    return settled[keep]
