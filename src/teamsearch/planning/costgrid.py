"""Cost grids for cost-aware planning on a partially known map: :func:`traversal_cost` (per-cell
multipliers, ``inf`` inside an obstacle's inflation) and :func:`inflated_mask` (the blocked
cells). The searches that read them are in :mod:`teamsearch.planning.paths`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from teamsearch.maps.grid import OccupancyMap
from teamsearch.planning import _kernels

__all__ = ["inflated_mask", "traversal_cost"]


def traversal_cost(
    known: OccupancyMap, *, inflation_radius_m: float, unknown_cost: float = 2.0,
    frame_is_wall: bool = False, clearance_cost: float = 0.0, clearance_band_m: float = 0.0,
) -> NDArray[np.float64]:
    """Per-cell multiplier grid for cost-aware planning on a partially known map.

    ``c = inf`` on occupied cells and on cells whose centre is closer than
    ``inflation_radius_m + resolution_m / 2`` to an occupied cell's centre (a disc robot of that
    radius at the cell centre would overlap the occupied square's axis-aligned face; computed with
    a Euclidean distance transform), ``c = unknown_cost`` on other unknown cells (a robot planning
    optimistically may cross them, at a price), ``c = 1`` on free cells. ``inflation_radius_m = 0``
    blocks the occupied cells only. Unknown cells are not inflated. With ``frame_is_wall`` the
    outside of the frame counts as occupied too (as for a controller that treats the frame as
    the world's boundary): the cells within the same distance of the outside cells' centres are
    blocked as well.

    Use it with ``passable = known.passable(unknown_is_free=True)``: the cells that are passable but
    of infinite cost are the inflation band that ``start_escape`` lets a robot leave.

    With ``clearance_cost`` k > 0 the cells just outside the blocked band cost more, falling
    linearly from ``+k`` at its edge to nothing ``clearance_band_m`` farther out (a soft
    inflation, as Nav2's costmap decays its cost away from walls): shortest paths keep to the
    middle of corridors and doorways, where the controller drives at speed.

    Args:
        known: the robots' current map.
        inflation_radius_m: robot radius (plus any safety margin), metres, ≥ 0.
        unknown_cost: multiplier of unknown cells, ≥ 1 (``inf``: unknown cells are blocked).
        frame_is_wall: inflate from the frame's border too.

    Returns:
        ``(rows, cols)`` float64 grid, each value ≥ 1 or ``inf``.

    Raises:
        ValueError: ``inflation_radius_m`` < 0 or not finite, or ``unknown_cost`` < 1 or NaN.

    >>> from teamsearch.geometry.frame import Frame
    >>> from teamsearch.maps.grid import OccupancyMap
    >>> occ = np.array([[0, 0, 0, 0], [0, 0, 0, 100], [-1, -1, 0, 0]], dtype=np.int8)
    >>> known = OccupancyMap(Frame(0.0, 0.0, 0.5, 3, 4), occ)
    >>> traversal_cost(known, inflation_radius_m=0.5).tolist()
    [[1.0, 1.0, inf, inf], [1.0, 1.0, inf, inf], [2.0, 2.0, inf, inf]]
    >>> traversal_cost(known, inflation_radius_m=0.5, frame_is_wall=True).tolist()
    [[inf, inf, inf, inf], [inf, 1.0, inf, inf], [inf, inf, inf, inf]]
    """
    if not math.isfinite(inflation_radius_m) or inflation_radius_m < 0:
        raise ValueError(f"inflation_radius_m must be finite and >= 0, got {inflation_radius_m}")
    if math.isnan(unknown_cost) or unknown_cost < 1:
        raise ValueError(f"unknown_cost must be >= 1, got {unknown_cost}")
    if not (math.isfinite(clearance_cost) and clearance_cost >= 0
            and math.isfinite(clearance_band_m) and clearance_band_m >= 0):
        raise ValueError(f"clearance_cost and clearance_band_m must be finite and >= 0, got "
                         f"{clearance_cost}, {clearance_band_m}")
    occupied = known.occupied_mask
    cost = np.ones(known.shape, dtype=np.float64)
    cost[known.unknown_mask] = unknown_cost
    if occupied.any():
        cost[inflated_mask(occupied, known.frame.resolution_m, inflation_radius_m)] = np.inf
        if clearance_cost > 0 and clearance_band_m > 0:
            res = known.frame.resolution_m
            beyond = (ndimage.distance_transform_edt(~occupied) * res
                      - (inflation_radius_m + 0.5 * res))
            ramp = np.clip(1.0 - beyond / clearance_band_m, 0.0, 1.0)
            cost += clearance_cost * np.where(beyond >= 0, ramp, 0.0)
    if frame_is_wall:
        res = known.frame.resolution_m
        limit = inflation_radius_m + 0.5 * res
        rows, cols = known.shape
        # centre-to-centre distance, in cells, to the nearest cell just outside the frame
        dr = np.minimum(np.arange(1, rows + 1), np.arange(rows, 0, -1))
        dc = np.minimum(np.arange(1, cols + 1), np.arange(cols, 0, -1))
        cost[(dr[:, None] * res < limit) | (dc[None, :] * res < limit)] = np.inf
    return cost


_MAX_DISC_ROWS = 33
"""Above this many disc rows the inflation uses scipy's distance transform instead."""


def inflated_mask(
    occupied: NDArray[np.bool_], resolution_m: float, inflation_radius_m: float
) -> NDArray[np.bool_]:
    """Cells whose centre is closer than ``inflation_radius_m + resolution_m / 2`` to an
    occupied cell's centre (the blocked cells of :func:`traversal_cost`).

    Exactly ``edt(~occupied) · res < r + res / 2`` with ``edt`` the Euclidean distance
    transform in cells (scipy's): for a small disc it is evaluated as a dilation by the disc
    ``{(dr, dc) : √(dr² + dc²) · res < r + res / 2}`` (the same floating-point test, so the
    same cells), row by row in O(cells · disc rows); for a large one by the transform itself.

    >>> occ = np.zeros((3, 5), bool); occ[1, 2] = True
    >>> inflated_mask(occ, 1.0, 0.6).astype(int).tolist()   # √2 ≥ 0.6 + 0.5: no diagonals
    [[0, 0, 1, 0, 0], [0, 1, 1, 1, 0], [0, 0, 1, 0, 0]]
    """
    occ = np.ascontiguousarray(occupied, dtype=bool)
    if not occ.any():  # (scipy's transform has no background to measure from)
        return np.zeros(occ.shape, dtype=bool)
    res = float(resolution_m)
    limit = inflation_radius_m + 0.5 * res
    t = 0
    while np.sqrt(float((t + 1) * (t + 1))) * res < limit:
        t += 1
        if 2 * t + 1 > _MAX_DISC_ROWS:
            return np.asarray(ndimage.distance_transform_edt(~occ) * res < limit, dtype=bool)
    dr = np.abs(np.arange(-t, t + 1, dtype=np.int64))
    dc = np.arange(t + 1, dtype=np.int64)
    inside = np.sqrt((dr * dr).astype(np.float64)[:, None]
                     + (dc * dc).astype(np.float64)[None, :]) * res < limit
    # the test is monotone in |dc|: the half width is the number of True entries minus one
    half_widths = inside.sum(axis=1).astype(np.int64) - 1
    out = np.zeros(occ.shape, dtype=bool)
    _kernels.inflate_by_rows(occ, half_widths, out)
    return out
