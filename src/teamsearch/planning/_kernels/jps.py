"""Jump point search with block-based jumps (Harabor & Grastien, ICAPS 2014) and its path
trace."""
from __future__ import annotations

import numpy as np
from numba import njit
from numba.cpython.unsafe.numbers import leading_zeros, trailing_zeros
from numpy.typing import NDArray

from teamsearch.planning._kernels.heap import (
    SQRT2,
    _heap_grown,
    _heap_pop,
    _heap_push,
    _octile,
    _quantize,
    _relax,
)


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
) -> int:
    """Relax ``u → v`` (through the turning cell ``x``, or directly when ``x < 0``) and push
    ``v`` if it improved; the heap's new size. The caller keeps a free slot in ``heap``
    (grown with :func:`_heap_grown` before the call), so no array is returned per push."""
    gv = _relax(g, parent, mark, _NO_COST, False, u, v, length, gen)
    if gv < 0:
        return size
    via[v] = x
    h = _octile(v // cols - gr, v % cols - gc)
    _heap_push(heap, size, _quantize(gv + h), _quantize(h), v)
    return size + 1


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
    heap = np.empty((3, 256), dtype=np.int64)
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
                    if size == heap.shape[1]:
                        heap = _heap_grown(heap, size)
                    size = _push_successor(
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
                if size + 2 > heap.shape[1]:  # room for this cell's (at most two) pushes
                    heap = _heap_grown(heap, size)
                if x == goal:
                    size = _push_successor(
                        heap, size, g, parent, via, mark, u, x, -1, diag, gen, gr, gc, cols)
                    break
                vr, vc = _jump_straight(hb, vb, r, c, 0, dc, gr, gc)
                if vr >= 0:
                    size = _push_successor(
                        heap, size, g, parent, via, mark, u, vr * cols + vc, x,
                        diag + abs(vc - c), gen, gr, gc, cols)
                vr, vc = _jump_straight(hb, vb, r, c, dr, 0, gr, gc)
                if vr >= 0:
                    size = _push_successor(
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
