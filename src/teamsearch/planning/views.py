"""Which cells the team can still see: the planning view's consistency (no dead ends).

A cell is worth planning for only if some robot can look at it: some cell the robot can enter
and reach sees it, through what the team knows. On the known map (unknown cells free, as the
planner plans on them), with an inflation (``traversal_cost``; the session uses none):

    reach  = the enterable cells 4-connected to a cell under some robot
    view(x) ⇔ x ∈ reach, or some v ∈ reach has x in its square field of view (half-width h,
              range R) and the segment between the centres of v and x crosses no
              known-occupied cell (the sensor's own ray test)

:func:`has_view` decides it for a list of cells (the kernel scans each cell's square from the
nearest ring out and stops at the first view); :func:`reachable_cells` gives ``reach``. The
session gives up on every cell without a view
(:class:`~teamsearch.session.hidden.HiddenCells`), and keeps a region behind a corner that
robots keep driving past to search while a robot could still go and see it
(tests/planning/test_views.py checks the kernel against the sensor itself).
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from teamsearch.maps.grid import OccupancyMap
from teamsearch.planning.costgrid import traversal_cost
from teamsearch.sensing.raycast import _ray_clear

__all__ = ["has_view", "reachable_cells"]


def reachable_cells(
    known: OccupancyMap, inflation_m: float, starts: NDArray[np.int64], *,
    unknown_cost: float = 2.0, frame_is_wall: bool = True,
) -> NDArray[np.bool_]:
    """The cells a robot of inflation ``inflation_m`` can enter on ``known`` (unknown cells
    free, the planner's ``traversal_cost`` rule) that are 4-connected to a cell of ``starts``
    ``(S, 2)`` (a start on a blocked cell selects nothing).

    >>> from teamsearch.geometry import Frame
    >>> occ = np.zeros((3, 5), np.int8); occ[:, 2] = 100
    >>> m = OccupancyMap(Frame(0, 0, 1.0, 3, 5), occ)
    >>> reachable_cells(m, 0.0, np.array([[1, 0]]), frame_is_wall=False).astype(int).tolist()
    [[1, 1, 0, 0, 0], [1, 1, 0, 0, 0], [1, 1, 0, 0, 0]]
    """
    cost = traversal_cost(known, inflation_radius_m=inflation_m, unknown_cost=unknown_cost,
                          frame_is_wall=frame_is_wall)
    enterable = known.passable(unknown_is_free=True) & np.isfinite(cost)
    labels, _ = ndimage.label(enterable)  # 4-connected: the planner never cuts a corner
    s = np.asarray(starts, dtype=np.int64).reshape(-1, 2)
    rows, cols = known.shape
    inside = (s[:, 0] >= 0) & (s[:, 0] < rows) & (s[:, 1] >= 0) & (s[:, 1] < cols)
    ids = np.unique(labels[s[inside, 0], s[inside, 1]])
    out: NDArray[np.bool_] = np.isin(labels, ids[ids > 0])
    return out


@nb.njit(cache=True)
def _has_view(
    rs: NDArray[np.int64], cs: NDArray[np.int64], reach: NDArray[np.bool_],
    occupied: NDArray[np.bool_], h: int, range2: float,
) -> NDArray[np.bool_]:  # pragma: no cover - compiled
    rows, cols = reach.shape
    out = np.zeros(rs.size, dtype=np.bool_)
    for i in range(rs.size):
        r, c = rs[i], cs[i]
        if reach[r, c]:
            out[i] = True
            continue
        found = False
        for d in range(1, h + 1):  # rings of growing chessboard distance
            if found or d * d > range2:
                break
            for vr in range(max(0, r - d), min(rows, r + d + 1)):
                edge = vr == r - d or vr == r + d
                step = 1 if edge else 2 * d
                vc = c - d
                while vc <= c + d:
                    if 0 <= vc < cols and reach[vr, vc]:
                        dr, dc = vr - r, vc - c
                        if dr * dr + dc * dc <= range2 and _ray_clear(
                                occupied, vc + 0.5, vr + 0.5, vr, vc, r, c, c + 0.5, r + 0.5):
                            found = True
                            break
                    vc += step
                if found:
                    break
        out[i] = found
    return out


def has_view(
    cells: NDArray[np.int64], reach: NDArray[np.bool_], occupied: NDArray[np.bool_],
    half_width_cells: int, range_cells: float,
) -> NDArray[np.bool_]:
    """Per cell of ``cells`` ``(K, 2)``: whether it lies in ``reach`` or a cell of ``reach``
    sees it (square of half-width ``half_width_cells``, centre distance ≤ ``range_cells``, the
    segment between the centres clear of ``occupied``).

    >>> reach = np.zeros((3, 7), bool); reach[:, :2] = True
    >>> occ = np.zeros((3, 7), bool); occ[:, 4] = True
    >>> has_view(np.array([[1, 3], [1, 5], [1, 6]]), reach, occ, 3, 10.0).tolist()
    [True, False, False]
    """
    c = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    # writable C arrays whatever comes in: one compiled specialisation (a read-only map's
    # mask would be another type to numba, compiled again on a warm cache)
    rs, cs = np.require(c[:, 0], np.int64, ("C", "W")), np.require(c[:, 1], np.int64, ("C", "W"))
    out: NDArray[np.bool_] = _has_view(
        rs, cs, np.require(reach, np.bool_, ("C", "W")), np.require(occupied, np.bool_, ("C", "W")),
        int(half_width_cells), float(range_cells) ** 2)
    return out
