"""Whether two point sets come within a distance of each other (numba, early exit)."""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

__all__ = ["any_within"]


@njit(cache=True)
def _any_within(pts: NDArray[np.float64], centres: NDArray[np.float64], reach: float
                ) -> bool:  # pragma: no cover - compiled
    lo_x = lo_y = np.inf
    hi_x = hi_y = -np.inf
    for i in range(pts.shape[0]):
        lo_x, hi_x = min(lo_x, pts[i, 0]), max(hi_x, pts[i, 0])
        lo_y, hi_y = min(lo_y, pts[i, 1]), max(hi_y, pts[i, 1])
    lo_x, lo_y, hi_x, hi_y = lo_x - reach, lo_y - reach, hi_x + reach, hi_y + reach
    r2 = reach * reach
    for j in range(centres.shape[0]):
        cx = centres[j, 0]
        cy = centres[j, 1]
        if not (lo_x <= cx <= hi_x and lo_y <= cy <= hi_y):
            continue
        for i in range(pts.shape[0]):
            dx = pts[i, 0] - cx
            dy = pts[i, 1] - cy
            if dx * dx + dy * dy < r2:
                return True
    return False


def any_within(points: ArrayLike, centres: ArrayLike, reach: float) -> bool:
    """Whether some centre lies closer than ``reach`` to some point:
    ``(px − cx)² + (py − cy)² < reach²`` (the same sums as numpy's), over the centres inside
    the points' bounding box grown by ``reach``, stopping at the first.

    Args:
        points: ``(N, 2)`` points, N ≥ 1.
        centres: ``(M, 2)`` points (M may be 0).
        reach: the distance, same units.

    >>> any_within([[0.0, 0.0], [1.0, 0.0]], [[0.9, 0.1]], 0.25), any_within([[0.0, 0.0]], [], 1.0)
    (True, False)
    """
    pts = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 2))
    c = np.ascontiguousarray(np.asarray(centres, dtype=np.float64).reshape(-1, 2))
    return bool(_any_within(pts, c, float(reach)))
