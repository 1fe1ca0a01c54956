"""Obstacle inflation by a footprint's row half-widths."""
from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray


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
