"""One frozen object for world↔cell conversion.

Arrays are indexed ``[row, col]``; row grows with y and col with x, so a C-order
flattening matches ``nav_msgs/OccupancyGrid.data`` (row-major from the origin cell).
Cells are half-open: cell ``(r, c)`` covers
``[x0 + c·res, x0 + (c+1)·res) × [y0 + r·res, y0 + (r+1)·res)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from teamsearch.errors import OutOfBoundsError


@dataclass(frozen=True)
class Frame:
    """A grid placed in the world.

    Attributes:
        origin_x_m: world x of the lower-left corner of cell (0, 0), metres.
        origin_y_m: world y of that corner, metres.
        resolution_m: cell side, metres per cell (> 0).
        rows: number of rows (along y).
        cols: number of columns (along x).

    >>> f = Frame(0.0, 0.0, 0.5, rows=4, cols=6)
    >>> f.world_to_cell([[1.2, 0.7]]).tolist()
    [[1, 2]]
    >>> f.cell_to_world([[1, 2]]).tolist()
    [[1.25, 0.75]]
    """

    origin_x_m: float
    origin_y_m: float
    resolution_m: float
    rows: int
    cols: int

    def __post_init__(self) -> None:
        if not np.isfinite(self.resolution_m) or self.resolution_m <= 0:
            raise ValueError(f"resolution_m must be finite and > 0, got {self.resolution_m}")
        if not (np.isfinite(self.origin_x_m) and np.isfinite(self.origin_y_m)):
            raise ValueError("origin must be finite")
        if int(self.rows) != self.rows or int(self.cols) != self.cols:
            raise ValueError("rows and cols must be integers")
        if self.rows <= 0 or self.cols <= 0:
            raise ValueError(f"shape must be positive, got ({self.rows}, {self.cols})")
        object.__setattr__(self, "rows", int(self.rows))
        object.__setattr__(self, "cols", int(self.cols))
        object.__setattr__(self, "resolution_m", float(self.resolution_m))
        object.__setattr__(self, "origin_x_m", float(self.origin_x_m))
        object.__setattr__(self, "origin_y_m", float(self.origin_y_m))

    # ------------------------------------------------------------------ shape and extent
    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``, the shape of every array on this frame."""
        return (self.rows, self.cols)

    @property
    def size(self) -> int:
        """Number of cells."""
        return self.rows * self.cols

    @property
    def width_m(self) -> float:
        """Extent along x, metres."""
        return self.cols * self.resolution_m

    @property
    def height_m(self) -> float:
        """Extent along y, metres."""
        return self.rows * self.resolution_m

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)`` in metres (matplotlib's ``extent`` order)."""
        return (
            self.origin_x_m,
            self.origin_x_m + self.width_m,
            self.origin_y_m,
            self.origin_y_m + self.height_m,
        )

    def with_shape(self, rows: int, cols: int, *, resolution_m: float | None = None) -> Frame:
        """The same origin with another shape (and optionally resolution)."""
        res = self.resolution_m if resolution_m is None else resolution_m
        return Frame(self.origin_x_m, self.origin_y_m, res, rows, cols)

    def subframe(self, row0: int, col0: int, rows: int, cols: int) -> Frame:
        """The frame of the window ``[row0:row0+rows, col0:col0+cols]`` of this one."""
        if row0 < 0 or col0 < 0 or row0 + rows > self.rows or col0 + cols > self.cols:
            raise OutOfBoundsError(f"window {(row0, col0, rows, cols)} outside frame {self.shape}")
        return Frame(
            self.origin_x_m + col0 * self.resolution_m,
            self.origin_y_m + row0 * self.resolution_m,
            self.resolution_m,
            rows,
            cols,
        )

    # ------------------------------------------------------------------ conversions
    def contains_world(self, xy: ArrayLike) -> NDArray[np.bool_]:
        """Mask of the points ``(N, 2)`` of ``[x, y]`` that fall in some cell.

        Decided by the same floor division as :meth:`world_to_cell_unchecked`, so the mask
        always agrees with :meth:`world_to_cell_masked`, even for points within rounding
        error of the extent's edge; non-finite points are outside.
        """
        p = _as_points(xy)
        finite = np.isfinite(p).all(axis=1)
        inside = np.zeros(p.shape[0], dtype=np.bool_)
        if finite.any():
            inside[finite] = self.contains_cell(self.world_to_cell_unchecked(p[finite]))
        return inside

    def contains_cell(self, cells: ArrayLike) -> NDArray[np.bool_]:
        """Mask of the cells ``(N, 2)`` of ``[row, col]`` that lie on the grid."""
        c = _as_cells(cells)
        return (c[:, 0] >= 0) & (c[:, 0] < self.rows) & (c[:, 1] >= 0) & (c[:, 1] < self.cols)

    def world_to_cell_unchecked(self, xy: ArrayLike) -> NDArray[np.int64]:
        """``[row, col]`` of each point by floor division, with no bounds check.

        Points outside the grid give cells outside ``[0, rows) × [0, cols)``; use
        :meth:`contains_cell` on the result, or :meth:`world_to_cell_masked`.
        """
        p = _as_points(xy)
        if not np.all(np.isfinite(p)):
            raise OutOfBoundsError("world points must be finite")
        col = np.floor((p[:, 0] - self.origin_x_m) / self.resolution_m)
        row = np.floor((p[:, 1] - self.origin_y_m) / self.resolution_m)
        # Far-away points: keep them far away (and outside) instead of overflowing int64.
        rc = np.clip(np.stack([row, col], axis=1), -_FAR_CELLS, _FAR_CELLS)
        cells: NDArray[np.int64] = rc.astype(np.int64)
        return cells

    def world_to_cell_masked(
        self, xy: ArrayLike
    ) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
        """Cells of the points and the mask of those inside; outside rows are ``-1``."""
        cells = self.world_to_cell_unchecked(xy)
        inside = self.contains_cell(cells)
        cells[~inside] = -1
        return cells, inside

    def world_to_cell(self, xy: ArrayLike) -> NDArray[np.int64]:
        """Cells ``(N, 2)`` of ``[row, col]`` of world points; raises if any is outside."""
        cells, inside = self.world_to_cell_masked(xy)
        if not np.all(inside):
            bad = _as_points(xy)[~inside][0]
            raise OutOfBoundsError(
                f"point ({bad[0]:.3f}, {bad[1]:.3f}) m is outside the map extent {self.extent}"
            )
        return cells

    def point_to_cell(self, x_m: float, y_m: float) -> tuple[int, int]:
        """``(row, col)`` of one world point; raises if outside."""
        cell = self.cell_of_point(x_m, y_m)
        if cell is not None:
            return cell
        r, c = self.world_to_cell([[x_m, y_m]])[0]  # outside: raises with the point
        return int(r), int(c)

    def cell_of_point(self, x_m: float, y_m: float) -> tuple[int, int] | None:
        """``(row, col)`` of one world point, ``None`` outside (or not finite): the floor
        rule of :meth:`world_to_cell_unchecked` in scalar arithmetic, for hot loops."""
        x, y = float(x_m), float(y_m)
        if not (math.isfinite(x) and math.isfinite(y)):
            return None
        c = math.floor((x - self.origin_x_m) / self.resolution_m)
        r = math.floor((y - self.origin_y_m) / self.resolution_m)
        return (r, c) if 0 <= r < self.rows and 0 <= c < self.cols else None

    def cell_to_world(self, cells: ArrayLike) -> NDArray[np.float64]:
        """World ``[x, y]`` of each cell's centre; raises if any cell is off the grid."""
        c = _as_cells(cells)
        if not np.all(self.contains_cell(c)):
            bad = c[~self.contains_cell(c)][0]
            raise OutOfBoundsError(f"cell ({bad[0]}, {bad[1]}) is outside the grid {self.shape}")
        x = self.origin_x_m + (c[:, 1] + 0.5) * self.resolution_m
        y = self.origin_y_m + (c[:, 0] + 0.5) * self.resolution_m
        return np.stack([x, y], axis=1)

    def cell_centers(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(X, Y)`` arrays of shape ``(rows, cols)`` with every cell centre."""
        xs = self.origin_x_m + (np.arange(self.cols) + 0.5) * self.resolution_m
        ys = self.origin_y_m + (np.arange(self.rows) + 0.5) * self.resolution_m
        return np.meshgrid(xs, ys)

    def metres_to_cells(self, length_m: float) -> float:
        """A length in metres expressed in cells."""
        return length_m / self.resolution_m


_FAR_CELLS = float(2**62)
"""Cell indices are limited to ±2**62 before the cast to int64 (still far off any grid)."""


def _as_points(xy: ArrayLike) -> NDArray[np.float64]:
    p = np.asarray(xy, dtype=np.float64)
    if p.ndim == 1:
        p = p.reshape(1, -1)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"expected points of shape (N, 2), got {np.shape(xy)}")
    return p


def _as_cells(cells: ArrayLike) -> NDArray[np.int64]:
    c = np.asarray(cells)
    if c.ndim == 1:
        c = c.reshape(1, -1)
    if c.ndim != 2 or c.shape[1] != 2:
        raise ValueError(f"expected cells of shape (N, 2), got {np.shape(cells)}")
    if c.dtype.kind == "f" and not np.all(np.equal(np.floor(c), c)):
        raise ValueError("cells must be integers")
    return c.astype(np.int64)
