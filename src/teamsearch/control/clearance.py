"""Clearance from the known obstacles: a capped distance field for fast look-ups.

:class:`ClearanceField` holds the lower bound of every cell's distance to the nearest obstacle
(the Euclidean distance transform) and answers exact point-to-square distances near obstacles
(:meth:`ClearanceField.at`, the numba kernel :func:`_clear_at` the DWA rollouts call too);
:func:`ray_clearance` samples it along a heading, the other robots as discs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from teamsearch.geometry.frame import Frame

__all__ = ["ClearanceField", "ray_clearance"]


@njit(cache=True)  # type: ignore[misc]
def _clear_at(
    px: float, py: float, lb: NDArray[np.float64], occ: NDArray[np.bool_],
    ox: float, oy: float, res: float, need: float,
) -> float:
    """Clearance of a point: exact near obstacles, the cheap lower bound far from them."""
    rows = int(lb.shape[0])
    cols = int(lb.shape[1])
    border: float = min(px - ox, ox + cols * res - px, py - oy, oy + rows * res - py)
    if border <= 0.0:
        return border
    c = math.floor((px - ox) / res)
    r = math.floor((py - oy) / res)
    c = min(max(c, 0), cols - 1)
    r = min(max(r, 0), rows - 1)
    here = float(lb[r, c])
    if here >= need:
        return here
    if occ[r, c]:
        return -min(px - (ox + c * res), ox + (c + 1) * res - px,
                    py - (oy + r * res), oy + (r + 1) * res - py)
    reach = need + 2.0 * res
    k = math.ceil(reach / res) + 1
    best = min(border, reach)
    for rr in range(max(0, r - k), min(rows, r + k + 1)):
        y_lo = oy + rr * res
        dy = max(y_lo - py, py - (y_lo + res), 0.0)
        if dy >= best:
            continue
        for cc in range(max(0, c - k), min(cols, c + k + 1)):
            if occ[rr, cc]:
                x_lo = ox + cc * res
                dx = max(x_lo - px, px - (x_lo + res), 0.0)
                d = math.hypot(dx, dy)
                if d < best:
                    best = d
    return max(best, here)


@njit(cache=True)  # type: ignore[misc]
def _clear_many(
    pts: NDArray[np.float64], lb: NDArray[np.float64], occ: NDArray[np.bool_],
    ox: float, oy: float, res: float, need: float,
) -> NDArray[np.float64]:
    out = np.empty(pts.shape[0])
    for i in range(pts.shape[0]):
        out[i] = _clear_at(pts[i, 0], pts[i, 1], lb, occ, ox, oy, res, need)
    return out


@njit(cache=True)  # type: ignore[misc]
def _farthest_clear(
    points: NDArray[np.float64], lo: int, hi: int, x: float, y: float, need: float,
    lb: NDArray[np.float64], occ: NDArray[np.bool_], ox: float, oy: float, res: float,
    exact_within: float, first_n: int,
) -> int:
    """The largest ``i`` in ``(lo, hi]`` whose segment from ``(x, y)`` keeps ``need`` of
    clearance at its samples, else ``lo + 1`` (or ``hi`` when ``hi <= lo + 1``); ``-(i + 2)``
    when the sample count of candidate ``i`` is too near an integer to trust this hypot (the
    caller counts it with Python's and passes it as ``first_n`` from ``hi = i``)."""
    i = hi
    while i > lo + 1:
        tx = points[i, 0]
        ty = points[i, 1]
        if i == hi and first_n > 0:
            n = first_n
        else:
            q = math.hypot(tx - x, ty - y) / (0.5 * res)
            if abs(q - round(q)) <= 1e-9 * max(1.0, q):
                return -(i + 2)
            n = max(2, math.ceil(q))
        step = 1.0 / n
        clear = True
        for k in range(1, n + 1):
            f = 1.0 if k == n else k * step  # np.linspace(0, 1, n + 1)[k], bit for bit
            if _clear_at(x + f * (tx - x), y + f * (ty - y), lb, occ, ox, oy, res,
                         exact_within) < need:
                clear = False
                break
        if clear:
            break
        i -= 1
    return i


@njit(cache=True)  # type: ignore[misc]
def _lower_near(lb: NDArray[np.float64], occ: NDArray[np.bool_], cells: NDArray[np.int64],
                k: int, res: float) -> None:
    """``lb ← min(lb, (‖c − o‖ − √2)·res)`` for each new obstacle ``o`` and cell ``c`` of its
    window, except where an occupied 4-neighbour ``n`` of ``o`` lies toward ``c`` (a row or
    column step toward it): ``‖c − n‖² ≤ ‖c − o‖² − 1``, so ``n`` (old, or new and itself
    applied, or dominated in turn by one nearer still) already gives a smaller value and the
    minimum is the same. Along a wall a new cell's window shrinks to its normal line."""
    rows, cols = lb.shape
    s2 = math.sqrt(2.0)
    m = k + 1
    table = np.empty((m, m))  # the value at offset (|dr|, |dc|), computed as before
    for i in range(m):
        for j in range(m):
            table[i, j] = (math.hypot(i, j) - s2) * res
    for n in range(cells.shape[0]):
        r0 = cells[n, 0]
        c0 = cells[n, 1]
        lo_r = r0 if r0 > 0 and occ[r0 - 1, c0] else r0 - k
        hi_r = r0 if r0 < rows - 1 and occ[r0 + 1, c0] else r0 + k
        lo_c = c0 if c0 > 0 and occ[r0, c0 - 1] else c0 - k
        hi_c = c0 if c0 < cols - 1 and occ[r0, c0 + 1] else c0 + k
        for r in range(max(0, lo_r), min(rows, hi_r + 1)):
            dr = abs(r - r0)
            for c in range(max(0, lo_c), min(cols, hi_c + 1)):
                v = table[dr, abs(c - c0)]
                if v < lb[r, c]:
                    lb[r, c] = v


@dataclass(frozen=True)
class ClearanceField:
    """Distance from a point to the nearest obstacle, for fast clearance look-ups.

    Obstacles are the occupied cells (squares) and the outside of the frame (the frame is the
    world's boundary). ``lower_bound_m[r, c] = (EDT(r, c) − √2)·res`` bounds from below the
    distance from ANY point of cell ``(r, c)`` (``EDT``: the Euclidean distance transform
    between cell centres, in cells: a point lies within half a diagonal of its cell's centre,
    and so does an obstacle's nearest point of the obstacle's centre). :meth:`at` returns the
    bound where it already exceeds ``exact_within_m`` and the exact point-to-square distance
    elsewhere, so tight passages are judged exactly; it is negative inside an obstacle or
    outside the frame (minus the depth).

    Attributes:
        frame: the grid.
        occupied: bool ``[row, col]`` obstacles (read-only).
        lower_bound_m: float64 ``[row, col]`` clearance lower bound, metres, capped at
            ``max_distance_m``.
        max_distance_m: the cap, metres.
    """

    frame: Frame
    occupied: NDArray[np.bool_]
    lower_bound_m: NDArray[np.float64]
    max_distance_m: float = 2.0

    @classmethod
    def from_occupied(
        cls, frame: Frame, occupied: ArrayLike, *, max_distance_m: float = 2.0
    ) -> ClearanceField:
        """Build from a boolean grid of obstacles (the KNOWN occupied cells, for DWA).

        The bound is capped at ``max_distance_m`` (clearance beyond it never matters to the
        controller), which lets :meth:`with_obstacles` update it locally.

        >>> f = Frame(0.0, 0.0, 1.0, 5, 5)
        >>> occ = np.zeros((5, 5), bool); occ[2, 0] = True
        >>> ClearanceField.from_occupied(f, occ).lower_bound_m[2].round(2).tolist()
        [-1.41, -0.41, 0.59, 0.59, -0.41]
        >>> ClearanceField.from_occupied(f, occ).at([[1.2, 2.5], [4.5, 2.5]]).tolist()
        [0.19999999999999996, 0.5]
        """
        occ = np.array(occupied, dtype=bool)
        if occ.shape != frame.shape:
            raise ValueError(f"occupied shape {occ.shape} != frame shape {frame.shape}")
        if not max_distance_m > 0:
            raise ValueError(f"max_distance_m must be > 0, got {max_distance_m}")
        padded = np.zeros((frame.rows + 2, frame.cols + 2), dtype=bool)
        padded[1:-1, 1:-1] = ~occ
        edt = ndimage.distance_transform_edt(padded)[1:-1, 1:-1]
        dist = (np.asarray(edt, dtype=np.float64) - math.sqrt(2.0)) * frame.resolution_m
        np.minimum(dist, max_distance_m, out=dist)
        dist.setflags(write=False)
        occ.setflags(write=False)
        return cls(frame, occ, dist, float(max_distance_m))

    def with_obstacles(self, cells: ArrayLike) -> ClearanceField:
        """A new field with the cells ``(K, 2)`` also occupied (this one is unchanged).

        Exact: ``lb ← min(lb, (‖c − o‖ − √2)·res)`` over the cells ``c`` within the cap of each
        new obstacle ``o``; cost ``O(K·(cap/res)²)``, far below a full transform when few
        obstacles are new.

        >>> f = Frame(0.0, 0.0, 1.0, 5, 5)
        >>> occ = np.zeros((5, 5), bool); occ[2, 0] = True
        >>> a = ClearanceField.from_occupied(f, np.zeros((5, 5), bool)).with_obstacles([[2, 0]])
        >>> bool(np.allclose(a.lower_bound_m, ClearanceField.from_occupied(f, occ).lower_bound_m))
        True
        """
        c = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        if not np.all(self.frame.contains_cell(c)):
            raise ValueError("obstacle cells off the grid")
        occ = self.occupied.copy()
        lb = self.lower_bound_m.copy()
        c = c[~occ[c[:, 0], c[:, 1]]]
        occ[c[:, 0], c[:, 1]] = True
        k = math.ceil(self.max_distance_m / self.frame.resolution_m + math.sqrt(2.0)) + 1
        _lower_near(lb, occ, c, k, self.frame.resolution_m)
        occ.setflags(write=False)
        lb.setflags(write=False)
        return ClearanceField(self.frame, occ, lb, self.max_distance_m)

    def farthest_in_sight(self, points: NDArray[np.float64], lo: int, hi: int, x_m: float,
                          y_m: float, need_m: float) -> int:
        """The largest index ``i`` in ``(lo, hi]`` such that the segment from ``(x_m, y_m)``
        to ``points[i]`` keeps at least ``need_m`` of clearance (:meth:`at`) at its samples,
        ``n = max(2, ⌈length / (res / 2)⌉)`` evenly spaced after its start; ``lo + 1`` when
        none does (``hi`` when ``hi ≤ lo + 1``).

        >>> f = Frame(0.0, 0.0, 1.0, 5, 5)
        >>> occ = np.zeros((5, 5), bool); occ[2, 2] = True
        >>> pts = np.array([[0.5, 2.5], [1.5, 2.5], [2.5, 3.5], [4.5, 2.5]])
        >>> ClearanceField.from_occupied(f, occ).farthest_in_sight(pts, 0, 3, 0.5, 2.5, 0.2)
        2
        """
        f = self.frame
        pts = np.ascontiguousarray(points, dtype=np.float64)
        first_n = 0
        while True:
            i = int(_farthest_clear(pts, int(lo), int(hi), float(x_m), float(y_m),
                                    float(need_m), self.lower_bound_m, self.occupied,
                                    f.origin_x_m, f.origin_y_m, f.resolution_m, 1.0, first_n))
            if i >= 0:
                return i
            # numba's hypot (libm) and Python's may differ in the last bit: at an integer
            # boundary count this candidate's samples with Python's, as the controller did
            hi = -i - 2
            tx, ty = pts[hi]
            first_n = max(2, math.ceil(math.hypot(tx - x_m, ty - y_m) / (0.5 * f.resolution_m)))

    def at(self, xy: ArrayLike, *, exact_within_m: float = 1.0) -> NDArray[np.float64]:
        """Clearance (m) at world points ``(N, 2)``: exact below ``exact_within_m``."""
        pts = np.ascontiguousarray(np.asarray(xy, dtype=np.float64).reshape(-1, 2))
        f = self.frame
        out: NDArray[np.float64] = _clear_many(pts, self.lower_bound_m, self.occupied,
                                               f.origin_x_m, f.origin_y_m, f.resolution_m,
                                               float(exact_within_m))
        return out



def ray_clearance(
    x_m: float, y_m: float, heading_rad: float, distances_m: NDArray[np.float64],
    clearance: ClearanceField, others_xy: NDArray[np.float64], others_radius_m: float,
) -> NDArray[np.float64]:
    """Clearance (m) at the points ``distances_m`` ahead along ``heading_rad``: to the known
    obstacles and to the other robots' discs of radius ``others_radius_m``.

    >>> from teamsearch.geometry import Frame
    >>> f = Frame(0.0, 0.0, 0.1, 20, 20)
    >>> field = ClearanceField.from_occupied(f, np.zeros(f.shape, bool))
    >>> ray_clearance(0.5, 1.0, 0.0, np.array([0.0, 0.5]), field, np.array([[1.5, 1.0]]), 0.2)
    array([0.5, 0.3])
    """
    pts = np.c_[x_m + distances_m * math.cos(heading_rad),
                y_m + distances_m * math.sin(heading_rad)]
    clear = clearance.at(pts)
    others = np.asarray(others_xy, dtype=np.float64).reshape(-1, 2)
    if len(others):
        d = np.hypot(pts[:, None, 0] - others[None, :, 0], pts[:, None, 1] - others[None, :, 1])
        clear = np.minimum(clear, d.min(axis=1) - others_radius_m)
    return clear

