"""Dijkstra on a ring of unit-width buckets, and the path trace of a search's parents."""
from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from teamsearch.planning._kernels.heap import _mark_goals, _moves


@njit(cache=True)
def dijkstra_buckets(
    enterable: NDArray[np.bool_],
    cost: NDArray[np.float64],
    use_cost: bool,
    rows: int,
    cols: int,
    start: int,
    goals: NDArray[np.int64],
    max_cost: float,
    max_step: float,
    g: NDArray[np.float64],
    parent: NDArray[np.int32],
    mark: NDArray[np.int32],
    goal_mark: NDArray[np.int32],
    gen: int,
    order: NDArray[np.int32],
) -> int:
    """Dijkstra with a bucket queue of unit width (Dial 1969; Dinitz 1978): exact because every
    step weighs ≥ 1.

    Cell ``v`` waits in bucket ``⌊g(v)⌋``. While bucket ``b`` is emptied no cell can enter it
    (a successor weighs ``≥ g(u) + 1 ≥ b + 1``) and no cell in it can improve another one in it
    (that would need ``g(u) + 1 < b + 1``), so the cells of a bucket may be settled in any order.
    ``⌊max_step⌋ + 2`` buckets in a ring suffice, ``max_step`` bounding one step's weight. The
    same inputs, outputs and workspace contract as :func:`search` in Dijkstra mode; O(1) per
    queue operation instead of O(log n).
    """
    open_ = 2 * gen
    closed = open_ + 1
    remaining = _mark_goals(goals, goal_mark, gen)
    # a power-of-two ring (indexed by a mask) of at least ⌊max_step⌋ + 2 buckets: every entry
    # waits in its own bucket's list, so the order of settling does not depend on the size
    n_buckets = 1
    while n_buckets < int(max_step) + 2:
        n_buckets *= 2
    ring = n_buckets - 1
    head = np.full(n_buckets, -1, dtype=np.int32)
    # int32 entries, as the flat cells of `parent`: half the memory traffic of int64
    capacity = 16384
    e_cell = np.empty(capacity, dtype=np.int32)
    e_next = np.empty(capacity, dtype=np.int32)
    free = -1
    move_v = np.empty(8, dtype=np.int64)
    move_len = np.empty(8, dtype=np.float64)

    g[start] = 0.0
    parent[start] = start
    mark[start] = open_
    e_cell[0] = start
    e_next[0] = -1
    head[0] = 0
    used = 1
    pending = 1  # entries in the ring
    n_closed = 0
    b = 0
    last_bucket = np.inf if max_cost == np.inf else np.floor(max_cost)
    while pending > 0 and b <= last_bucket:
        slot = b & ring
        e = head[slot]
        head[slot] = -1
        while e >= 0:
            u = e_cell[e]
            nxt = e_next[e]
            e_next[e] = free  # recycle the entry
            free = e
            pending -= 1
            e = nxt
            if mark[u] == closed:
                continue  # stale: settled already
            gu = g[u]
            if np.floor(gu) != b or gu > max_cost:
                continue  # stale: improved into an earlier bucket; or beyond the bound
            mark[u] = closed
            order[n_closed] = u
            n_closed += 1
            if remaining > 0 and goal_mark[u] == gen:
                goal_mark[u] = gen - 1
                remaining -= 1
                if remaining == 0:
                    return n_closed
            cu = cost[u] if use_cost else 1.0
            for j in range(_moves(enterable, rows, cols, u, move_v, move_len)):
                v = move_v[j]
                mv = mark[v]
                if mv == closed:
                    continue
                # the weight of _relax, the same floating-point operations
                gv = gu + (move_len[j] * 0.5 * (cu + cost[v]) if use_cost else move_len[j])
                if mv == open_ and gv >= g[v]:
                    continue
                g[v] = gv
                parent[v] = u
                mark[v] = open_
                if free >= 0:
                    slot_e = free
                    free = e_next[free]
                else:
                    if used == capacity:
                        capacity *= 2
                        grown_c = np.empty(capacity, dtype=np.int32)
                        grown_n = np.empty(capacity, dtype=np.int32)
                        grown_c[:used] = e_cell[:used]
                        grown_n[:used] = e_next[:used]
                        e_cell, e_next = grown_c, grown_n
                    slot_e = used
                    used += 1
                vb = int(np.floor(gv)) & ring
                e_cell[slot_e] = v
                e_next[slot_e] = head[vb]
                head[vb] = slot_e
                pending += 1
        b += 1
    return n_closed


@njit(cache=True, inline="always")
def _parent_of(parents: NDArray[np.signedinteger[Any]], keys: NDArray[np.int64], v: int) -> int:
    if keys.size == 0:
        return int(parents[v])
    return int(parents[np.searchsorted(keys, v)])


@njit(cache=True)
def trace(
    parents: NDArray[np.signedinteger[Any]],
    keys: NDArray[np.int64],
    cols: int,
    start: int,
    goal: int,
) -> tuple[NDArray[np.int64], int]:
    """Cells ``(N, 2)`` of ``(row, col)`` from ``start`` to a settled ``goal`` and the number of
    diagonal steps among them, following parent pointers.

    ``keys`` empty: ``parents`` is a flat grid (``parents[v]`` the parent of ``v``). Otherwise a
    compact tree: ``keys`` the sorted flat indices of the settled cells and ``parents[i]`` the
    parent of ``keys[i]``.
    """
    count = 1
    v = goal
    while v != start:
        v = _parent_of(parents, keys, v)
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
        p = _parent_of(parents, keys, v)
        if (v // cols != p // cols) and (v % cols != p % cols):
            diagonal += 1
        v = p
        i -= 1
    return cells, diagonal
