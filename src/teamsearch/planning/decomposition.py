"""Vertical cell decomposition of the unknown region M[m = 0.5], the global goals of Algorithm 1.

The sweep line moves along the columns (x). In each column the region is a set of vertical
intervals (maximal runs of region cells). An interval of column c continues the cell of an
interval of column c−1 only if the two overlap (share a row) and each overlaps no other interval
of the other column; otherwise a critical event (an obstacle appears or ends: split, merge, birth)
closes the cells on the left and opens new ones. The cells therefore partition the region
exactly, and each cell's vertical slice at any column is a single interval (a trapezoidal
decomposition on the grid). Cell ids follow sweep order (column, then row), which is also the
boustrophedon order the lawnmower baseline uses.

Each cell gets one waypoint: the passable grid cell in the cell or 8-adjacent to it that is nearest
the cell centroid (ties: first in row-major order), or None when there is none.

References: Kim, Gupta & Sentis, Sec. "Path Selection"; H. Choset, "Coverage of known spaces:
the boustrophedon cellular decomposition", Autonomous Robots 9, 2000.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np
from numpy.typing import NDArray

__all__ = ["DecompCell", "Decomposition", "vertical_cell_decomposition"]


@dataclass(frozen=True)
class DecompCell:
    """One cell of the decomposition, as one vertical interval per column it spans.

    Attributes:
        index: the cell id (sweep order).
        cols: ``(M,)`` int64 columns, increasing and consecutive.
        row_lo: ``(M,)`` first row of the interval in each column (inclusive).
        row_hi: ``(M,)`` last row (inclusive).
        area: number of grid cells.
        centroid_rc: mean ``(row, col)``.
        waypoint: ``(row, col)`` of the cell's waypoint, or None if no passable cell is near.
    """

    index: int
    cols: NDArray[np.int64]
    row_lo: NDArray[np.int64]
    row_hi: NDArray[np.int64]
    area: int
    centroid_rc: tuple[float, float]
    waypoint: tuple[int, int] | None

    @property
    def intervals(self) -> dict[int, tuple[int, int]]:
        """``{col: (row_lo, row_hi)}``, inclusive bounds."""
        return {
            int(c): (int(a), int(b))
            for c, a, b in zip(self.cols, self.row_lo, self.row_hi, strict=True)
        }

    def mask(self, shape: tuple[int, int]) -> NDArray[np.bool_]:
        """Boolean grid of this cell."""
        out = np.zeros(shape, dtype=bool)
        rows = np.arange(shape[0])[:, None]
        out[:, self.cols] = (rows >= self.row_lo) & (rows <= self.row_hi)
        return out


@dataclass(frozen=True)
class Decomposition:
    """The decomposition of a region into :class:`DecompCell` s.

    Attributes:
        shape: grid shape.
        cells: the cells in sweep order.
        labels: int32 grid, the cell id of each region cell and -1 elsewhere (read-only).
    """

    shape: tuple[int, int]
    cells: tuple[DecompCell, ...]
    labels: NDArray[np.int32]

    def mask(self, index: int) -> NDArray[np.bool_]:
        """Boolean grid of cell ``index``."""
        return np.asarray(self.labels == index, dtype=bool)

    def waypoints(self) -> NDArray[np.int64]:
        """``(W, 2)`` waypoints of the cells that have one, in cell order."""
        pts = [c.waypoint for c in self.cells if c.waypoint is not None]
        return np.array(pts, dtype=np.int64).reshape(-1, 2)


@nb.njit(cache=True)
def _sweep(region: NDArray[np.bool_]) -> tuple[
    NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], int
]:
    """Intervals (col, lo, hi) in sweep order and the cell id of each."""
    rows, cols = region.shape
    cap = (rows + 1) // 2 * cols + 1
    icol = np.empty(cap, np.int64)
    ilo = np.empty(cap, np.int64)
    ihi = np.empty(cap, np.int64)
    cid = np.empty(cap, np.int64)
    n = 0
    prev_start = 0
    prev_end = 0
    ncells = 0
    deg_prev = np.zeros(rows + 1, np.int64)
    for c in range(cols):
        start = n
        r = 0
        while r < rows:
            if region[r, c]:
                lo = r
                while r < rows and region[r, c]:
                    r += 1
                icol[n] = c
                ilo[n] = lo
                ihi[n] = r - 1
                n += 1
            else:
                r += 1
        end = n
        # overlap degrees between this column's and the previous column's intervals
        for k in range(prev_end - prev_start):
            deg_prev[k] = 0
        j = prev_start
        for i in range(start, end):
            while j < prev_end and ihi[j] < ilo[i]:
                j += 1
            k = j
            while k < prev_end and ilo[k] <= ihi[i]:
                deg_prev[k - prev_start] += 1
                k += 1
        j = prev_start
        for i in range(start, end):
            while j < prev_end and ihi[j] < ilo[i]:
                j += 1
            k = j
            deg = 0
            partner = -1
            while k < prev_end and ilo[k] <= ihi[i]:
                deg += 1
                partner = k
                k += 1
            if deg == 1 and deg_prev[partner - prev_start] == 1:
                cid[i] = cid[partner]
            else:
                cid[i] = ncells
                ncells += 1
        prev_start = start
        prev_end = end
    return icol[:n], ilo[:n], ihi[:n], cid[:n], ncells


@nb.njit(cache=True)
def _paint(
    shape0: int, shape1: int, icol: NDArray[np.int64], ilo: NDArray[np.int64],
    ihi: NDArray[np.int64], cid: NDArray[np.int64],
) -> NDArray[np.int32]:
    labels = np.full((shape0, shape1), -1, np.int32)
    for k in range(icol.size):
        for r in range(ilo[k], ihi[k] + 1):
            labels[r, icol[k]] = cid[k]
    return labels


@nb.njit(cache=True)
def _nearest_passable(
    labels: NDArray[np.int32], passable: NDArray[np.bool_], cr: NDArray[np.float64],
    cc: NDArray[np.float64], adjacent: bool,
) -> NDArray[np.int64]:
    """Per cell id, the passable grid cell in (or 8-adjacent to) it nearest its centroid."""
    rows, cols = labels.shape
    n = cr.size
    best = np.full(n, np.inf)
    out = np.full((n, 2), -1, np.int64)
    reach = 1 if adjacent else 0
    for r in range(rows):
        for c in range(cols):
            if not passable[r, c]:
                continue
            last = -1  # neighbours mostly share one label: test each run of it once
            for dr in range(-reach, reach + 1):
                rr = r + dr
                if rr < 0 or rr >= rows:
                    continue
                for dc in range(-reach, reach + 1):
                    cc2 = c + dc
                    if cc2 < 0 or cc2 >= cols:
                        continue
                    lab = labels[rr, cc2]
                    if lab < 0 or lab == last:
                        continue
                    last = lab
                    d = (r - cr[lab]) ** 2 + (c - cc[lab]) ** 2
                    if d < best[lab]:
                        best[lab] = d
                        out[lab, 0] = r
                        out[lab, 1] = c
    return out


def vertical_cell_decomposition(
    unknown_mask: NDArray[np.bool_], passable: NDArray[np.bool_] | None = None
) -> Decomposition:
    """Decompose the region ``unknown_mask`` (the paper's M[m = 0.5]) into vertical cells.

    Args:
        unknown_mask: boolean ``[row, col]`` grid of the region to decompose.
        passable: where a waypoint may lie (e.g. the robots' traversable cells); the waypoint is
            then the passable cell in or 8-adjacent to the cell nearest its centroid. Default:
            the nearest cell of the cell itself.

    Returns:
        The :class:`Decomposition`; cells are disjoint and their union is the region.

    >>> region = np.ones((5, 5), bool); region[2, 2] = False   # a square with a hole
    >>> len(vertical_cell_decomposition(region).cells)
    4
    """
    region = np.ascontiguousarray(unknown_mask, dtype=bool)
    if region.ndim != 2:
        raise ValueError(f"unknown_mask must be 2-D, got shape {region.shape}")
    shape = (int(region.shape[0]), int(region.shape[1]))
    icol, ilo, ihi, cid, ncells = _sweep(region)
    labels = _paint(shape[0], shape[1], icol, ilo, ihi, cid)
    labels.setflags(write=False)
    if ncells == 0:
        return Decomposition(shape, (), labels)
    length = (ihi - ilo + 1).astype(np.float64)
    area = np.bincount(cid, weights=length, minlength=ncells)
    cr = np.bincount(cid, weights=length * (ilo + ihi) / 2.0, minlength=ncells) / area
    cc = np.bincount(cid, weights=length * icol, minlength=ncells) / area
    if passable is None:
        way = _nearest_passable(labels, region, cr, cc, False)
    else:
        if passable.shape != shape:
            raise ValueError(f"passable shape {passable.shape} != region shape {shape}")
        way = _nearest_passable(labels, np.ascontiguousarray(passable, dtype=bool), cr, cc, True)
    order = np.argsort(cid, kind="stable")  # intervals of a cell stay in column order
    ends = np.cumsum(np.bincount(cid, minlength=ncells)).tolist()
    starts = [0, *ends[:-1]]
    split = []
    for a in (icol, ilo, ihi):
        v = a[order]
        v.setflags(write=False)  # cells hold read-only views of it
        split.append([v[i:j] for i, j in zip(starts, ends, strict=True)])
    wr, wc = way[:, 0].tolist(), way[:, 1].tolist()
    areas, crl, ccl = area.astype(np.int64).tolist(), cr.tolist(), cc.tolist()
    new, set_ = object.__new__, object.__setattr__
    cells = []
    for k in range(ncells):  # one item per decomposition cell; the frozen __init__, inlined
        c = new(DecompCell)
        set_(c, "__dict__", {"index": k, "cols": split[0][k], "row_lo": split[1][k],
                             "row_hi": split[2][k], "area": areas[k],
                             "centroid_rc": (crl[k], ccl[k]),
                             "waypoint": None if wr[k] < 0 else (wr[k], wc[k])})
        cells.append(c)
    return Decomposition(shape, tuple(cells), labels)
