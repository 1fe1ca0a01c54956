"""Whether a planned path enters a known wall, checked on dense samples of its polyline."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from teamsearch.geometry.frame import Frame
from teamsearch.planning.reparam import densify

__all__ = ["dense_path_crosses"]


def dense_path_crosses(
    waypoints_xy: NDArray[np.float64], blocked: NDArray[np.bool_], frame: Frame
) -> bool:
    """Whether a path, sampled every quarter cell, enters a blocked cell (the first waypoint's
    cell, where the robot stands, does not count; points off the map count as blocked).

    >>> f = Frame(0, 0, 1.0, 1, 4); b = np.array([[False, False, True, False]])
    >>> dense_path_crosses(np.array([[0.5, 0.5], [3.5, 0.5]]), b, f)
    True
    >>> dense_path_crosses(np.array([[0.5, 0.5], [1.5, 0.5]]), b, f)
    False
    """
    wp = np.asarray(waypoints_xy, dtype=np.float64).reshape(-1, 2)
    if len(wp) < 2:
        return False
    pts = densify(wp, 0.25 * frame.resolution_m)
    cells, inside = frame.world_to_cell_masked(pts)
    own = frame.world_to_cell_unchecked(wp[:1])[0]
    away = ~((cells[:, 0] == own[0]) & (cells[:, 1] == own[1]))
    if not np.all(inside[away]):
        return True
    cells = cells[away & inside]
    return bool(np.any(blocked[cells[:, 0], cells[:, 1]]))
