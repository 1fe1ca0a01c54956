"""Pure operations on :class:`~teamsearch.maps.grid.OccupancyMap`: crop, inflate, downsample.

Each returns a new map on a consistent frame and never modifies its argument. "Occupied"
means ``value ≥ 50`` (:attr:`OccupancyMap.occupied_mask`), "unknown" means -1.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from teamsearch.maps.grid import OCCUPIED, UNKNOWN, OccupancyMap


def known_bounds(mask: NDArray[np.bool_]) -> tuple[int, int, int, int] | None:
    """``(row0, col0, rows, cols)`` of the bounding box of True cells, or None if none.

    >>> known_bounds(np.array([[0, 0, 0], [0, 1, 1]], bool))
    (1, 1, 1, 2)
    """
    rows_any = np.flatnonzero(mask.any(axis=1))
    cols_any = np.flatnonzero(mask.any(axis=0))
    if rows_any.size == 0:
        return None
    r0, r1 = int(rows_any[0]), int(rows_any[-1]) + 1
    c0, c1 = int(cols_any[0]), int(cols_any[-1]) + 1
    return r0, c0, r1 - r0, c1 - c0


def crop_to_known(grid: OccupancyMap, margin_cells: int = 0) -> OccupancyMap:
    """The smallest window holding every known (non -1) cell, grown by ``margin_cells``
    on each side (clipped to the map); world coordinates of every cell are unchanged.

    Raises:
        ValueError: if ``margin_cells < 0`` or the map has no known cell.

    >>> from teamsearch.geometry import Frame
    >>> occ = np.full((4, 5), -1, np.int8); occ[1:3, 2] = 0
    >>> m = crop_to_known(OccupancyMap(Frame(0, 0, 0.5, 4, 5), occ))
    >>> m.shape, m.frame.origin_x_m, m.frame.origin_y_m
    ((2, 1), 1.0, 0.5)
    """
    if margin_cells < 0:
        raise ValueError(f"margin_cells must be >= 0, got {margin_cells}")
    box = known_bounds(~grid.unknown_mask)
    if box is None:
        raise ValueError(f"{grid.source}: map has no known cell to crop to")
    r0, c0, nr, nc = box
    rows, cols = grid.shape
    r0m, c0m = max(0, r0 - margin_cells), max(0, c0 - margin_cells)
    r1m, c1m = min(rows, r0 + nr + margin_cells), min(cols, c0 + nc + margin_cells)
    frame = grid.frame.subframe(r0m, c0m, r1m - r0m, c1m - c0m)
    return grid.with_occupancy(grid.occupancy[r0m:r1m, c0m:c1m], frame)


def obstacle_distance_m(
    grid: OccupancyMap, *, border_is_obstacle: bool = False
) -> NDArray[np.float64]:
    """Euclidean distance in metres from each cell centre to the nearest occupied cell centre
    (``scipy.ndimage.distance_transform_edt``); ``inf`` when the map has no obstacle.

    With ``border_is_obstacle`` the ring of cells just outside the map counts as occupied.
    """
    occupied = grid.occupied_mask
    res = grid.frame.resolution_m
    if border_is_obstacle:
        occupied = np.pad(occupied, 1, constant_values=True)
    if not occupied.any():
        return np.full(grid.shape, np.inf)
    dist = np.asarray(ndimage.distance_transform_edt(~occupied), dtype=np.float64) * res
    if border_is_obstacle:
        dist = dist[1:-1, 1:-1]
    return dist


_DILATION_MAX_CELLS = 3
"""Radii up to this many cells inflate by binary dilation with the disk footprint, which
``benchmarks/bench_maps.py`` measures faster than the EDT there; larger radii use the EDT.
Both give the same cells (``d ≤ r`` between cell centres)."""


def disk_footprint(radius_cells: float) -> NDArray[np.bool_]:
    """Offsets ``(i, j)`` with ``√(i² + j²) ≤ radius_cells`` as a centred boolean square.

    >>> disk_footprint(1.0).astype(int).tolist()
    [[0, 1, 0], [1, 1, 1], [0, 1, 0]]
    """
    k = int(np.floor(radius_cells + 1e-9))
    i, j = np.mgrid[-k : k + 1, -k : k + 1]
    disk: NDArray[np.bool_] = np.hypot(i, j) <= radius_cells + 1e-9
    return disk


def inflate(
    grid: OccupancyMap, radius_m: float, *, border_is_obstacle: bool = False
) -> OccupancyMap:
    """Grow obstacles by a robot radius: every cell whose centre lies within ``radius_m`` of
    an occupied cell's centre becomes occupied (100).

    ``d(c) = min_{o occupied} ‖centre(c) − centre(o)‖₂``; cells with ``d ≤ radius_m``
    (1e-9 m tolerance) are set to 100. ``d`` comes from an exact Euclidean distance
    transform (:func:`obstacle_distance_m`); for radii of at most three cells the same set is
    found faster by binary dilation with the disk :func:`disk_footprint`. Other cells keep
    their value, so an unknown cell stays unknown unless it is within the radius.

    Args:
        grid: the map.
        radius_m: inflation radius in metres, ≥ 0 (0 returns an equal map).
        border_is_obstacle: also inflate from the map's outer edge (a wall around the frame).

    >>> from teamsearch.geometry import Frame
    >>> occ = np.zeros((3, 3), np.int8); occ[1, 1] = 100
    >>> inflate(OccupancyMap(Frame(0, 0, 1.0, 3, 3), occ), 1.0).occupancy.tolist()
    [[0, 100, 0], [100, 100, 100], [0, 100, 0]]
    """
    if not math.isfinite(radius_m) or radius_m < 0:
        raise ValueError(f"radius_m must be finite and >= 0, got {radius_m}")
    radius_cells = radius_m / grid.frame.resolution_m
    if radius_cells <= _DILATION_MAX_CELLS:
        occupied = grid.occupied_mask
        pad = int(np.floor(radius_cells + 1e-9)) if border_is_obstacle else 0
        if pad:
            occupied = np.pad(occupied, pad, constant_values=True)
        near = ndimage.binary_dilation(occupied, structure=disk_footprint(radius_cells))
        if pad:
            near = near[pad:-pad, pad:-pad]
    else:
        dist = obstacle_distance_m(grid, border_is_obstacle=border_is_obstacle)
        near = dist <= radius_m + 1e-9
    out = np.array(grid.occupancy, copy=True)
    out[near] = OCCUPIED
    return grid.with_occupancy(out)


def downsample(grid: OccupancyMap, factor: int) -> OccupancyMap:
    """Merge ``factor × factor`` blocks into one cell of ``factor ×`` the resolution.

    Rule per block, in order: if any cell is occupied (≥ 50) the block takes the block's
    maximum value (an obstacle never becomes free); else if any cell is unknown the block is
    unknown (-1); else it takes the maximum (0 for all-free). When the shape is not a
    multiple of ``factor`` the last row/column of blocks extends past the map and is decided
    by the cells it does hold (the new frame is ``ceil(rows / factor)`` × ``ceil(cols / factor)``
    and may reach up to ``factor - 1`` source cells beyond the old extent).

    Raises:
        ValueError: if ``factor`` is not an integer ≥ 1.

    >>> from teamsearch.geometry import Frame
    >>> occ = np.array([[0, 0, -1, 0], [0, 100, 0, 0]], np.int8)
    >>> downsample(OccupancyMap(Frame(0, 0, 0.5, 2, 4), occ), 2).occupancy.tolist()
    [[100, -1]]
    """
    if int(factor) != factor or factor < 1:
        raise ValueError(f"factor must be an integer >= 1, got {factor}")
    f = int(factor)
    if f == 1:
        return grid
    rows, cols = grid.shape
    nr, nc = -(-rows // f), -(-cols // f)
    pad = np.full((nr * f, nc * f), -2, dtype=np.int16)  # -2: no source cell
    pad[:rows, :cols] = grid.occupancy
    blocks = pad.reshape(nr, f, nc, f).transpose(0, 2, 1, 3).reshape(nr, nc, f * f)
    block_max = blocks.max(axis=2)
    any_unknown = (blocks == UNKNOWN).any(axis=2)
    out = np.where((block_max < 50) & any_unknown, UNKNOWN, block_max).astype(np.int8)
    frame = grid.frame.with_shape(nr, nc, resolution_m=grid.frame.resolution_m * f)
    return grid.with_occupancy(out, frame)


def downsample_to(grid: OccupancyMap, resolution_m: float) -> OccupancyMap:
    """:func:`downsample` by the whole factor ``resolution_m / grid.frame.resolution_m``; the
    new frame's resolution is exactly ``resolution_m``.

    Raises:
        ValueError: if ``resolution_m`` is not a whole multiple (≥ 1, within 1e-6) of the
            map's resolution.
    """
    native = grid.frame.resolution_m
    ratio = resolution_m / native
    factor = round(ratio)
    if not math.isfinite(ratio) or factor < 1 or abs(ratio - factor) > 1e-6 * ratio:
        raise ValueError(
            f"must be a whole multiple (≥ 1) of the map's {native} m cells, got {resolution_m}"
        )
    coarse = downsample(grid, int(factor))
    return coarse.with_occupancy(
        coarse.occupancy, coarse.frame.with_shape(*coarse.shape, resolution_m=resolution_m)
    )


def unknown_as_occupied(grid: OccupancyMap) -> OccupancyMap:
    """The map with every unknown cell set to occupied (a "true world" from a SLAM map).

    >>> from teamsearch.geometry import Frame
    >>> m = OccupancyMap(Frame(0, 0, 1.0, 1, 3), np.array([[-1, 0, 100]], np.int8))
    >>> unknown_as_occupied(m).occupancy.tolist()
    [[100, 0, 100]]
    """
    out = np.where(grid.unknown_mask, OCCUPIED, grid.occupancy).astype(np.int8)
    return grid.with_occupancy(out)
