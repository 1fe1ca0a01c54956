"""What the path kernels share: the octile heuristic, the 8-connected moves (no corner
cutting), the quantised binary min-heap of ``(key, tie, cell)`` entries and edge relaxation."""
from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

SQRT2 = float(np.sqrt(2.0))

@njit(cache=True, inline="always")
def _octile(dr: int, dc: int) -> float:
    """Octile distance ``max + (√2 − 1)·min`` of a ``(Δrow, Δcol)`` offset, in cells."""
    a = abs(dr)
    b = abs(dc)
    return float((a + b) + (SQRT2 - 2.0) * min(a, b))


@njit(cache=True, inline="always")
def _moves(
    enterable: NDArray[np.bool_],
    rows: int,
    cols: int,
    u: int,
    out_v: NDArray[np.int64],
    out_len: NDArray[np.float64],
) -> int:
    """All legal moves from flat cell ``u``: targets into ``out_v``, step lengths into
    ``out_len``; returns their number (≤ 8).

    Legal: on the grid, the target enterable and, for a diagonal, both orthogonal neighbours
    enterable (no corner cutting); each orthogonal neighbour is looked up once.
    """
    ur = u // cols
    uc = u % cols
    up = ur > 0 and enterable[u - cols]
    down = ur < rows - 1 and enterable[u + cols]
    left = uc > 0 and enterable[u - 1]
    right = uc < cols - 1 and enterable[u + 1]
    n = 0
    if up:
        out_v[n] = u - cols
        out_len[n] = 1.0
        n += 1
        if left and enterable[u - cols - 1]:
            out_v[n] = u - cols - 1
            out_len[n] = SQRT2
            n += 1
        if right and enterable[u - cols + 1]:
            out_v[n] = u - cols + 1
            out_len[n] = SQRT2
            n += 1
    if down:
        out_v[n] = u + cols
        out_len[n] = 1.0
        n += 1
        if left and enterable[u + cols - 1]:
            out_v[n] = u + cols - 1
            out_len[n] = SQRT2
            n += 1
        if right and enterable[u + cols + 1]:
            out_v[n] = u + cols + 1
            out_len[n] = SQRT2
            n += 1
    if left:
        out_v[n] = u - 1
        out_len[n] = 1.0
        n += 1
    if right:
        out_v[n] = u + 1
        out_len[n] = 1.0
        n += 1
    return n


KEY_QUANTUM: float = 2.0**-24
"""Heap keys are ``round(key / KEY_QUANTUM)`` (int64), about 6e-8 cells.

Unit-grid distances are ``a + b·√2`` with integers ``a, b``: two different ones differ by far more
than the quantum on any grid that fits in memory, and two equal ones computed along different
paths differ by a few ulps only, so they get the same integer key and the tie-break decides.
A* therefore pops the goal at most one quantum above the optimum (|error| ≤ 6e-8).
"""


@njit(cache=True, inline="always")
def _quantize(x: float) -> int:
    return int(np.rint(x * 16777216.0))  # 1 / KEY_QUANTUM


@njit(cache=True)
def _heap_push(heap: NDArray[np.int64], size: int, key: int, tie: int, cell: int) -> None:
    """Insert at position ``size`` (capacity checked by the caller) and sift up.

    ``heap`` is ``(3, capacity)``: row 0 the keys, row 1 the ties, row 2 the cells (one row per
    field, so a sift reads the keys it compares from one contiguous row)."""
    i = size
    while i > 0:
        p = (i - 1) >> 1
        pk = heap[0, p]
        if pk > key or (pk == key and heap[1, p] > tie):
            heap[0, i] = pk
            heap[1, i] = heap[1, p]
            heap[2, i] = heap[2, p]
            i = p
        else:
            break
    heap[0, i] = key
    heap[1, i] = tie
    heap[2, i] = cell


@njit(cache=True)
def _heap_pop(heap: NDArray[np.int64], size: int) -> int:
    """Remove the minimum of a heap of ``size`` ≥ 1 entries and return its cell."""
    top = int(heap[2, 0])
    last = size - 1
    key = heap[0, last]
    tie = heap[1, last]
    cell = heap[2, last]
    i = 0
    while True:
        child = 2 * i + 1
        if child >= last:
            break
        ck = heap[0, child]
        ct = heap[1, child]
        if child + 1 < last:
            dk = heap[0, child + 1]
            if dk < ck or (dk == ck and heap[1, child + 1] < ct):
                child += 1
                ck = dk
                ct = heap[1, child]
        if ck < key or (ck == key and ct < tie):
            heap[0, i] = ck
            heap[1, i] = ct
            heap[2, i] = heap[2, child]
            i = child
        else:
            break
    if last > 0:
        heap[0, i] = key
        heap[1, i] = tie
        heap[2, i] = cell
    return top


@njit(cache=True)
def _heap_grown(heap: NDArray[np.int64], size: int) -> NDArray[np.int64]:
    """A heap of twice the capacity holding the first ``size`` entries of ``heap``."""
    grown = np.empty((3, 2 * heap.shape[1]), dtype=np.int64)
    grown[:, :size] = heap[:, :size]
    return grown


@njit(cache=True, inline="always")
def _relax(
    g: NDArray[np.float64],
    parent: NDArray[np.int32],
    mark: NDArray[np.int32],
    cost: NDArray[np.float64],
    use_cost: bool,
    u: int,
    v: int,
    length: float,
    gen: int,
) -> float:
    """Relax the step ``u → v`` of geometric ``length``: the new ``g(v)`` if it improved (and
    was stored with its parent), else -1."""
    mv = mark[v]
    if mv == 2 * gen + 1:
        return -1.0
    step = length * 0.5 * (cost[u] + cost[v]) if use_cost else length
    gv = g[u] + step
    if mv == 2 * gen and gv >= g[v]:
        return -1.0
    g[v] = gv
    parent[v] = u
    mark[v] = 2 * gen
    return float(gv)


@njit(cache=True)
def _mark_goals(goals: NDArray[np.int64], goal_mark: NDArray[np.int32], gen: int) -> int:
    """Stamp the goals with ``gen``; returns how many distinct ones there are."""
    remaining = 0
    for k in range(goals.size):
        if goal_mark[goals[k]] != gen:
            goal_mark[goals[k]] = gen
            remaining += 1
    return remaining
