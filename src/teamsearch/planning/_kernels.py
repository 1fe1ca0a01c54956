"""numba kernels of :mod:`teamsearch.planning.paths`: A*, jump point search and Dijkstra.

Private: the public, validated API is in :mod:`teamsearch.planning.paths`. Every kernel works on
C-order flattened ``[row, col]`` grids (cell ``v = row * cols + col``). The searches write into a
caller's workspace (``g``, ``parent``, ``mark``, ``order``) validated by generation stamps, so it
is never cleared and its pages stay mapped; they never write to the grids they search.

Graph (the Moving AI rules): 8-connected moves, straight step 1, diagonal step √2, and no corner
cutting: a diagonal step is legal only if both orthogonally adjacent cells are enterable. With a
cost grid ``c`` the weight of the step ``u → v`` is ``|u v| · (c[u] + c[v]) / 2``.

Queues: :func:`search` (A*, and Dijkstra with huge multipliers) and :func:`search_jps` use a
binary min-heap of int64 rows ``(key, tie, cell)`` with lazy deletion (a cell may be pushed again
when its tentative distance improves; stale entries are skipped because the cell is closed).
Keys are quantised (:data:`KEY_QUANTUM`) so equal distances tie exactly, and A* breaks ``f``
ties toward the smaller heuristic (the deeper node). :func:`dijkstra_buckets` uses a ring of
unit-width buckets instead.
"""
from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit
from numba.cpython.unsafe.numbers import leading_zeros, trailing_zeros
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


@njit(cache=True, inline="always")
def _less(heap: NDArray[np.int64], i: int, key: int, tie: int) -> bool:
    """Entry ``i`` orders before ``(key, tie)``."""
    return bool(heap[i, 0] < key or (heap[i, 0] == key and heap[i, 1] < tie))


@njit(cache=True)
def _heap_push(heap: NDArray[np.int64], size: int, key: int, tie: int, cell: int) -> None:
    """Insert at position ``size`` (capacity checked by the caller) and sift up."""
    i = size
    while i > 0:
        p = (i - 1) >> 1
        if not _less(heap, p, key, tie) and not (heap[p, 0] == key and heap[p, 1] == tie):
            heap[i, 0] = heap[p, 0]
            heap[i, 1] = heap[p, 1]
            heap[i, 2] = heap[p, 2]
            i = p
        else:
            break
    heap[i, 0] = key
    heap[i, 1] = tie
    heap[i, 2] = cell


@njit(cache=True)
def _heap_pop(heap: NDArray[np.int64], size: int) -> int:
    """Remove the minimum of a heap of ``size`` ≥ 1 entries and return its cell."""
    top = int(heap[0, 2])
    last = size - 1
    key = heap[last, 0]
    tie = heap[last, 1]
    cell = heap[last, 2]
    i = 0
    while True:
        child = 2 * i + 1
        if child >= last:
            break
        if child + 1 < last and _less(heap, child + 1, heap[child, 0], heap[child, 1]):
            child += 1
        if _less(heap, child, key, tie):
            heap[i, 0] = heap[child, 0]
            heap[i, 1] = heap[child, 1]
            heap[i, 2] = heap[child, 2]
            i = child
        else:
            break
    if last > 0:
        heap[i, 0] = key
        heap[i, 1] = tie
        heap[i, 2] = cell
    return top


@njit(cache=True)
def _heap_grown(heap: NDArray[np.int64], size: int) -> NDArray[np.int64]:
    """A heap of twice the capacity holding the first ``size`` rows of ``heap``."""
    grown = np.empty((2 * heap.shape[0], 3), dtype=np.int64)
    grown[:size] = heap[:size]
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
    heap = np.empty((1024, 3), dtype=np.int64)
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
            if size == heap.shape[0]:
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
    # Widen the band search geometrically until an exit is found or the band is exhausted.
    bound = 8.0
    gen = 0
    while True:
        gen += 1
        search(band, np.empty(0), False, rows, cols, start, -1, empty, bound, g, parent, mark,
               empty.astype(np.int32), gen, order)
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


# --------------------------------------------------------------------------- jump point search
@njit(cache=True, inline="always")
def _free(enterable: NDArray[np.bool_], rows: int, cols: int, r: int, c: int) -> bool:
    return bool(0 <= r < rows and 0 <= c < cols and enterable[r * cols + c])


# Block-based jumps (Harabor & Grastien, ICAPS 2014, "Improving Jump Point Search"): the grid is
# packed into 64-bit words, one bit per cell, along rows (`hb`) and along columns (`vb`, the
# transpose), each padded by one blocked cell on every side. A straight scan then tests 64 cells
# per word: the first stop along a line is the lowest (or highest) set bit of
#   ~free(p) | (free_n(p) & ~free_n(p - d)) for both neighbour lines n,
# i.e. a blocked cell (dead end) or a forced neighbour (a jump point).
_ONE = np.uint64(1)
_ALL = np.uint64(0xFFFFFFFFFFFFFFFF)


@njit(cache=True)
def pack_lines(
    enterable: NDArray[np.bool_], rows: int, cols: int, hb: NDArray[np.uint64],
    vb: NDArray[np.uint64],
) -> None:
    """Pack the flat grid ``enterable`` into the zeroed ``hb`` (``(rows + 2, ⌈(cols + 2) / 64⌉)``)
    and ``vb`` (``(cols + 2, ⌈(rows + 2) / 64⌉)``): bit ``c + 1`` of line ``r + 1`` of ``hb`` and
    bit ``r + 1`` of line ``c + 1`` of ``vb`` are cell ``(r, c)`` (bit ``b`` is bit ``b % 64``
    of word ``b // 64``); the padding bits stay 0, blocked."""
    for r in range(rows):
        base = r * cols
        lr = r + 1
        wr = lr >> 6
        br = _ONE << np.uint64(lr & 63)
        for c in range(cols):
            if enterable[base + c]:
                lc = c + 1
                hb[lr, lc >> 6] |= _ONE << np.uint64(lc & 63)
                vb[lc, wr] |= br


@njit(cache=True)
def equal_words(a: NDArray[np.uint64], b: NDArray[np.uint64]) -> bool:
    """Whether two word arrays of the same size hold the same values (8 cells per compare)."""
    for i in range(a.size):  # noqa: SIM110 (numba compiles loops, not generators in all())
        if a[i] != b[i]:
            return False
    return True


@njit(cache=True, inline="always")
def _bit(bits: NDArray[np.uint64], line: int, pos: int) -> bool:
    return bool((bits[line, pos >> 6] >> np.uint64(pos & 63)) & _ONE)


@njit(cache=True)
def _scan_forward(bits: NDArray[np.uint64], line: int, pos: int, goal_pos: int) -> int:
    """First stop after padded position ``pos`` on padded ``line`` going to higher positions: the
    position of a jump point (forced neighbour or ``goal_pos``), or -1 if blocked first."""
    q = pos + 1
    w = q >> 6
    first = _ALL << np.uint64(q & 63)
    while True:
        u = bits[line - 1, w]
        d = bits[line + 1, w]
        cu = bits[line - 1, w - 1] >> np.uint64(63) if w > 0 else np.uint64(0)
        cd = bits[line + 1, w - 1] >> np.uint64(63) if w > 0 else np.uint64(0)
        stop = ~bits[line, w] | (u & ~((u << _ONE) | cu)) | (d & ~((d << _ONE) | cd))
        stop &= first
        if stop != 0:
            p = (w << 6) + int(trailing_zeros(stop))  # type: ignore[call-arg]
            if pos < goal_pos <= p:
                return goal_pos
            return p if _bit(bits, line, p) else -1
        first = _ALL
        w += 1


@njit(cache=True)
def _scan_backward(bits: NDArray[np.uint64], line: int, pos: int, goal_pos: int) -> int:
    """:func:`_scan_forward` toward lower positions."""
    q = pos - 1
    w = q >> 6
    last_w = bits.shape[1] - 1
    b = q & 63
    first = _ALL if b == 63 else (_ONE << np.uint64(b + 1)) - _ONE
    while True:
        u = bits[line - 1, w]
        d = bits[line + 1, w]
        cu = bits[line - 1, w + 1] << np.uint64(63) if w < last_w else np.uint64(0)
        cd = bits[line + 1, w + 1] << np.uint64(63) if w < last_w else np.uint64(0)
        stop = ~bits[line, w] | (u & ~((u >> _ONE) | cu)) | (d & ~((d >> _ONE) | cd))
        stop &= first
        if stop != 0:
            p = (w << 6) + 63 - int(leading_zeros(stop))  # type: ignore[call-arg]
            if p <= goal_pos < pos:
                return goal_pos
            return p if _bit(bits, line, p) else -1
        first = _ALL
        w -= 1


@njit(cache=True)
def _jump_straight(
    hb: NDArray[np.uint64], vb: NDArray[np.uint64], r: int, c: int, dr: int, dc: int,
    gr: int, gc: int,
) -> tuple[int, int]:
    """Scan from ``(r, c)`` along a straight direction; the first jump point ``(row, col)`` or
    ``(-1, -1)`` when blocked first.

    A jump point is the goal ``(gr, gc)`` or a cell with a forced neighbour: moving along a row,
    a cell ``(r ± 1, c)`` that is enterable while ``(r ± 1, c − dc)`` is not (the previous cell
    could not have reached it diagonally without cutting a corner); columns likewise.
    """
    if dr == 0:
        goal_pos = gc + 1 if gr == r else -1
        if dc > 0:
            p = _scan_forward(hb, r + 1, c + 1, goal_pos)
        else:
            p = _scan_backward(hb, r + 1, c + 1, goal_pos)
        return (r, p - 1) if p >= 0 else (-1, -1)
    goal_pos = gr + 1 if gc == c else -1
    if dr > 0:
        p = _scan_forward(vb, c + 1, r + 1, goal_pos)
    else:
        p = _scan_backward(vb, c + 1, r + 1, goal_pos)
    return (p - 1, c) if p >= 0 else (-1, -1)


@njit(cache=True, inline="always")
def _sign(x: int) -> int:
    return (x > 0) - (x < 0)


@njit(cache=True)
def _jps_directions(
    enterable: NDArray[np.bool_], rows: int, cols: int, r: int, c: int, pdr: int, pdc: int,
    out: NDArray[np.int64],
) -> int:
    """The pruned directions ``(dr, dc)`` to scan from ``(r, c)`` reached along ``(pdr, pdc)``
    (``(0, 0)``: the start, all eight); returns their number, rows of ``out``."""
    n = 0
    if pdr == 0 and pdc == 0:
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                if dr != 0 or dc != 0:
                    out[n, 0] = dr
                    out[n, 1] = dc
                    n += 1
        return n
    if pdr != 0 and pdc != 0:
        out[0, 0], out[0, 1] = pdr, 0
        out[1, 0], out[1, 1] = 0, pdc
        out[2, 0], out[2, 1] = pdr, pdc
        return 3
    out[0, 0], out[0, 1] = pdr, pdc
    n = 1
    for s in (-1, 1):
        if pdr == 0:
            forced = _free(enterable, rows, cols, r + s, c) and not _free(
                enterable, rows, cols, r + s, c - pdc
            )
            if forced:
                out[n, 0], out[n, 1] = s, 0
                out[n + 1, 0], out[n + 1, 1] = s, pdc
                n += 2
        else:
            forced = _free(enterable, rows, cols, r, c + s) and not _free(
                enterable, rows, cols, r - pdr, c + s
            )
            if forced:
                out[n, 0], out[n, 1] = 0, s
                out[n + 1, 0], out[n + 1, 1] = pdr, s
                n += 2
    return n


@njit(cache=True, inline="always")
def _push_successor(
    heap: NDArray[np.int64], size: int, g: NDArray[np.float64], parent: NDArray[np.int32],
    via: NDArray[np.int32], mark: NDArray[np.int32], u: int, v: int, x: int, length: float,
    gen: int, gr: int, gc: int, cols: int,
) -> tuple[NDArray[np.int64], int]:
    """Relax ``u → v`` (through the turning cell ``x``, or directly when ``x < 0``) and push
    ``v`` if it improved; the heap (maybe grown) and its new size."""
    gv = _relax(g, parent, mark, _NO_COST, False, u, v, length, gen)
    if gv < 0:
        return heap, size
    via[v] = x
    h = _octile(v // cols - gr, v % cols - gc)
    if size == heap.shape[0]:
        heap = _heap_grown(heap, size)
    _heap_push(heap, size, _quantize(gv + h), _quantize(h), v)
    return heap, size + 1


_NO_COST = np.empty(0, dtype=np.float64)


@njit(cache=True)
def search_jps(
    enterable: NDArray[np.bool_],
    hb: NDArray[np.uint64],
    vb: NDArray[np.uint64],
    rows: int,
    cols: int,
    start: int,
    goal: int,
    g: NDArray[np.float64],
    parent: NDArray[np.int32],
    via: NDArray[np.int32],
    mark: NDArray[np.int32],
    gen: int,
) -> int:
    """Jump point search (Harabor & Grastien, AAAI 2011; the no-corner-cutting rules, block-based
    scans and intermediate pruning of their ICAPS 2014 follow-up) from ``start`` to ``goal`` on a
    unit-cost grid.

    A* over jump points only: from each expanded point the pruned directions are scanned. A
    straight scan (:func:`_jump_straight`, 64 cells per word of ``hb``/``vb``, the grid packed
    by :func:`pack_lines`) gives at most one successor. A diagonal scan is walked cell by cell;
    at every diagonal cell ``x`` the two straight scans along its components run, and the jump
    points they find become successors of the expanded point itself, through ``x``: ``x`` (an
    "intermediate" jump point of plain JPS) is never queued or expanded, which is where random
    maps spend most of plain JPS's heap work. Optimal on the Moving AI graph, like
    :func:`search`, with the same workspace contract plus ``via``: a successor's path from its
    ``parent`` is one straight or diagonal run (``via == -1``), or a diagonal run to the cell
    ``via`` and a straight run from it (see :func:`trace_jps`). Returns the number of expanded
    jump points.
    """
    open_ = 2 * gen
    closed = open_ + 1
    gr = goal // cols
    gc = goal % cols
    dirs = np.empty((8, 2), dtype=np.int64)
    heap = np.empty((256, 3), dtype=np.int64)
    size = 0
    n_closed = 0
    g[start] = 0.0
    parent[start] = start
    via[start] = -1
    mark[start] = open_
    h0 = _octile(start // cols - gr, start % cols - gc)
    _heap_push(heap, size, _quantize(h0), _quantize(h0), start)
    size += 1
    while size > 0:
        u = _heap_pop(heap, size)
        size -= 1
        if mark[u] == closed:
            continue
        mark[u] = closed
        n_closed += 1
        if u == goal:
            break
        ur = u // cols
        uc = u % cols
        p = via[u] if via[u] >= 0 else parent[u]  # the cell u was entered from, along a run
        n_dirs = _jps_directions(
            enterable, rows, cols, ur, uc, _sign(ur - p // cols), _sign(uc - p % cols), dirs
        )
        for j in range(n_dirs):
            dr = dirs[j, 0]
            dc = dirs[j, 1]
            if dr == 0 or dc == 0:
                vr, vc = _jump_straight(hb, vb, ur, uc, dr, dc, gr, gc)
                if vr >= 0:
                    heap, size = _push_successor(
                        heap, size, g, parent, via, mark, u, vr * cols + vc, -1,
                        float(abs(vr - ur) + abs(vc - uc)), gen, gr, gc, cols)
                continue
            r = ur
            c = uc
            k = 0
            while (
                _bit(hb, r + 1 + dr, c + 1 + dc)
                and _bit(hb, r + 1 + dr, c + 1)
                and _bit(hb, r + 1, c + 1 + dc)
            ):
                r += dr
                c += dc
                k += 1
                x = r * cols + c
                diag = k * SQRT2
                if x == goal:
                    heap, size = _push_successor(
                        heap, size, g, parent, via, mark, u, x, -1, diag, gen, gr, gc, cols)
                    break
                vr, vc = _jump_straight(hb, vb, r, c, 0, dc, gr, gc)
                if vr >= 0:
                    heap, size = _push_successor(
                        heap, size, g, parent, via, mark, u, vr * cols + vc, x,
                        diag + abs(vc - c), gen, gr, gc, cols)
                vr, vc = _jump_straight(hb, vb, r, c, dr, 0, gr, gc)
                if vr >= 0:
                    heap, size = _push_successor(
                        heap, size, g, parent, via, mark, u, vr * cols + vc, x,
                        diag + abs(vr - r), gen, gr, gc, cols)
    return n_closed


@njit(cache=True, inline="always")
def _run_steps(cols: int, a: int, b: int) -> int:
    return max(abs(a // cols - b // cols), abs(a % cols - b % cols))


@njit(cache=True)
def trace_jps(
    parent: NDArray[np.int32], via: NDArray[np.int32], cols: int, start: int, goal: int
) -> tuple[NDArray[np.int64], int]:
    """Every cell from ``start`` to ``goal`` of a :func:`search_jps` result, and the number of
    diagonal steps, filling in the straight or diagonal runs between consecutive jump points
    (and their turning cells ``via``)."""
    count = 1
    v = goal
    while v != start:
        p = parent[v]
        x = via[v]
        count += _run_steps(cols, v, p) if x < 0 else (
            _run_steps(cols, v, x) + _run_steps(cols, x, p))
        v = p
    cells = np.empty((count, 2), dtype=np.int64)
    diagonal = 0
    i = count - 1
    v = goal
    cells[i, 0] = v // cols
    cells[i, 1] = v % cols
    while v != start:
        x = via[v]
        for leg in range(1 if x < 0 else 2):
            a = v if leg == 0 else x  # the run from a back to p
            p = parent[v] if (x < 0 or leg == 1) else x
            r, c = a // cols, a % cols
            dr = _sign(p // cols - r)
            dc = _sign(p % cols - c)
            steps = _run_steps(cols, a, p)
            if dr != 0 and dc != 0:
                diagonal += steps
            for _ in range(steps):
                r += dr
                c += dc
                i -= 1
                cells[i, 0] = r
                cells[i, 1] = c
        v = parent[v]
    return cells, diagonal


# --------------------------------------------------------------------------- bucket Dijkstra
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
    head = np.full(n_buckets, -1, dtype=np.int64)
    capacity = 1024
    e_cell = np.empty(capacity, dtype=np.int64)
    e_next = np.empty(capacity, dtype=np.int64)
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
                        grown_c = np.empty(capacity, dtype=np.int64)
                        grown_n = np.empty(capacity, dtype=np.int64)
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


# --------------------------------------------------------------------------- inflation
@njit(cache=True)
def inflate_by_rows(
    occupied: NDArray[np.bool_], half_widths: NDArray[np.int64], out: NDArray[np.bool_]
) -> None:
    """Set ``out[r, c]`` where an occupied cell lies in row ``r + k − T`` within
    ``half_widths[k]`` columns of ``c`` (``T = (len(half_widths) − 1) / 2``; a negative half
    width: none in that row): the dilation of ``occupied`` by a disc given as row half widths.

    Per row, the column distance to the nearest occupied cell is found in two passes, so the
    work is O(rows · cols · (2T + 1)) whatever the disc's area.
    """
    rows, cols = occupied.shape
    t = (half_widths.size - 1) // 2
    far = 1 << 40  # farther than any half width: a row without occupied cells
    d1 = np.empty((rows, cols), dtype=np.int64)
    for r in range(rows):
        last = -far
        for c in range(cols):
            if occupied[r, c]:
                last = c
            d1[r, c] = c - last
        last = far
        for c in range(cols - 1, -1, -1):
            if occupied[r, c]:
                last = c
            if last - c < d1[r, c]:
                d1[r, c] = last - c
    for r in range(rows):
        for k in range(half_widths.size):
            rr = r + k - t
            w = half_widths[k]
            if rr < 0 or rr >= rows or w < 0:
                continue
            for c in range(cols):
                if d1[rr, c] <= w:
                    out[r, c] = True
