"""Visible cells of the paper's simulated ray sensor, by exact grid ray casting (numba).

The field of view ``F(x, y)`` is the square of half-width ``w`` centred on the agent,
intersected with the disc of radius ``range_m``: a cell is a candidate when its centre
``(cx, cy)`` satisfies ``|cx − x| ≤ w``, ``|cy − y| ≤ w`` and ``√((cx−x)² + (cy−y)²) ≤ range``.
A candidate is observed when the segment from the agent to its centre crosses no occupied cell
before reaching it (Amanatides and Woo, "A fast voxel traversal algorithm for ray tracing",
Eurographics 1987). An occupied candidate is also observed (as occupied) when the segment to
a point of a face turned to the agent is clear (the face point nearest the agent, kept a quarter
cell from the corners), so a wall seen at a grazing angle is seen along its face; cells behind
an obstacle are not. A ray passing exactly through a grid corner is blocked if either cell
beside the corner is occupied, so light never slips between two diagonal obstacle cells.
An occupied cell whose four neighbours are occupied (the inside of a wall) is never observed:
it is skipped without tracing, which is what the traces would conclude.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from teamsearch.errors import OutOfBoundsError
from teamsearch.geometry.frame import Frame

__all__ = ["visible_cells"]

_EPS = 1e-9


@njit(cache=True)
def _ray_clear(
    occ: NDArray[np.bool_],
    u: float,
    v: float,
    r0: int,
    c0: int,
    r1: int,
    c1: int,
    tu: float,
    tv: float,
) -> bool:  # pragma: no cover - compiled
    """True when the segment ``(u, v) → (tu, tv)`` crosses no occupied cell before ``(r1, c1)``.

    Coordinates are in cell units (column, row); ``(r0, c0)`` holds ``(u, v)`` and
    ``(r1, c1)`` holds ``(tu, tv)``. A crossing exactly through a grid corner (within 1e-9)
    is blocked if either side cell is occupied.
    """
    du = tu - u
    dv = tv - v
    step_c = 1 if du > 0 else (-1 if du < 0 else 0)
    step_r = 1 if dv > 0 else (-1 if dv < 0 else 0)
    if step_c != 0:
        t_max_c = ((c0 + 1.0 if step_c > 0 else float(c0)) - u) / du
        t_delta_c = abs(1.0 / du)
    else:
        t_max_c = np.inf
        t_delta_c = np.inf
    if step_r != 0:
        t_max_r = ((r0 + 1.0 if step_r > 0 else float(r0)) - v) / dv
        t_delta_r = abs(1.0 / dv)
    else:
        t_max_r = np.inf
        t_delta_r = np.inf
    r = r0
    c = c0
    for _ in range(abs(r1 - r0) + abs(c1 - c0) + 1):
        if r == r1 and c == c1:
            return True
        if abs(t_max_c - t_max_r) <= 1e-9:
            if occ[r, c + step_c] or occ[r + step_r, c]:
                return False
            c += step_c
            r += step_r
            t_max_c += t_delta_c
            t_max_r += t_delta_r
        elif t_max_c < t_max_r:
            c += step_c
            t_max_c += t_delta_c
        else:
            r += step_r
            t_max_r += t_delta_r
        if r == r1 and c == c1:
            return True
        if occ[r, c]:
            return False
    # Rounding left the traversal beside the target: treat as not observed.
    return False


@njit(cache=True)
def _visible_kernel(
    occ: NDArray[np.bool_], u: float, v: float, half_w: float, range_c: float
) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:  # pragma: no cover - compiled
    rows, cols = occ.shape
    r0 = int(np.floor(v))
    c0 = int(np.floor(u))
    if occ[r0, c0]:
        out = np.empty((1, 2), dtype=np.int64)
        out[0, 0] = r0
        out[0, 1] = c0
        return out, np.ones(1, dtype=np.bool_)
    reach = min(half_w, range_c) + _EPS
    rmin = max(0, int(np.floor(v - reach - 0.5)))
    rmax = min(rows - 1, int(np.ceil(v + reach - 0.5)))
    cmin = max(0, int(np.floor(u - reach - 0.5)))
    cmax = min(cols - 1, int(np.ceil(u + reach - 0.5)))
    n_max = (rmax - rmin + 1) * (cmax - cmin + 1) + 1
    out = np.empty((n_max, 2), dtype=np.int64)
    state = np.empty(n_max, dtype=np.bool_)
    out[0, 0] = r0
    out[0, 1] = c0
    state[0] = False
    n = 1
    range2 = range_c * range_c + _EPS
    inset = 1e-6
    # Summed-area table of the window: a ray whose bounding box of cells holds no obstacle
    # (other than its target) is clear without tracing it, the common case in open space.
    wr = rmax - rmin + 1
    wc = cmax - cmin + 1
    sat = np.zeros((wr + 1, wc + 1), dtype=np.int32)
    for i in range(wr):
        acc = 0
        for j in range(wc):
            acc += 1 if occ[rmin + i, cmin + j] else 0
            sat[i + 1, j + 1] = sat[i, j + 1] + acc
    for r in range(rmin, rmax + 1):
        dy = r + 0.5 - v
        if abs(dy) > half_w + _EPS:
            continue
        for c in range(cmin, cmax + 1):
            if r == r0 and c == c0:
                continue
            dx = c + 0.5 - u
            if abs(dx) > half_w + _EPS or dx * dx + dy * dy > range2:
                continue
            if (occ[r, c] and 0 < r < rows - 1 and 0 < c < cols - 1 and occ[r - 1, c]
                    and occ[r + 1, c] and occ[r, c - 1] and occ[r, c + 1]):
                # Inside a wall (its 4 neighbours occupied): every ray into it enters through
                # a neighbour (or a corner beside two), so no trace below can be clear.
                continue
            ra, rb = (r0, r) if r0 <= r else (r, r0)
            ca, cb = (c0, c) if c0 <= c else (c, c0)
            ra -= rmin
            rb -= rmin - 1
            ca -= cmin
            cb -= cmin - 1
            in_box = sat[rb, cb] - sat[ra, cb] - sat[rb, ca] + sat[ra, ca]
            if occ[r, c]:
                in_box -= 1
            seen = in_box == 0 or _ray_clear(occ, u, v, r0, c0, r, c, c + 0.5, r + 0.5)
            if not seen and occ[r, c]:
                # An obstacle is also seen through a face turned to the agent (a wall at a
                # grazing angle): aim at the face point nearest the agent, kept a quarter
                # cell from the face's corners.
                fu = min(max(u, c + 0.25), c + 0.75)
                fv = min(max(v, r + 0.25), r + 0.75)
                if v < r or v > r + 1.0:
                    face_v = r + inset if v < r else r + 1.0 - inset
                    seen = _ray_clear(occ, u, v, r0, c0, r, c, fu, face_v)
                if not seen and (u < c or u > c + 1.0):
                    face_u = c + inset if u < c else c + 1.0 - inset
                    seen = _ray_clear(occ, u, v, r0, c0, r, c, face_u, fv)
            if seen:
                out[n, 0] = r
                out[n, 1] = c
                state[n] = occ[r, c]
                n += 1
    return out[:n].copy(), state[:n].copy()


def visible_cells(
    occupied_grid: NDArray[np.bool_],
    frame: Frame,
    x_m: float,
    y_m: float,
    fov_half_width_m: float,
    range_m: float,
) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
    """Cells a ray sensor at ``(x_m, y_m)`` observes on the true map, with their state.

    The agent's own cell is always observed (it is listed even when the field of view is
    smaller than a cell). An agent standing inside an obstacle sees only its own cell (as
    occupied). Cells are listed once each: the agent's cell first, then the rest row-major.

    Args:
        occupied_grid: bool ``[row, col]`` TRUE occupancy (True blocks rays), on ``frame``.
        frame: the grid's frame.
        x_m: agent x, metres.
        y_m: agent y, metres.
        fov_half_width_m: half side of the square field of view, metres (≥ 0).
        range_m: maximum Euclidean distance from the agent to an observed cell centre, metres.

    Returns:
        ``(cells, occupied)``: ``(K, 2)`` int64 ``[row, col]`` and ``(K,)`` bool.

    Raises:
        OutOfBoundsError: the agent lies outside the map.
        ValueError: the grid does not match the frame, or a width or range is negative.

    >>> occ = np.zeros((3, 5), dtype=bool); occ[1, 3] = True
    >>> cells, seen_occupied = visible_cells(occ, Frame(0, 0, 1.0, 3, 5), 0.5, 1.5, 4.0, 4.0)
    >>> sorted(map(tuple, cells[seen_occupied].tolist()))   # the wall cell is seen ...
    [(1, 3)]
    >>> bool(((cells[:, 0] == 1) & (cells[:, 1] == 4)).any())  # ... what is behind it is not
    False
    """
    occ = np.asarray(occupied_grid)
    if occ.shape != frame.shape:
        raise ValueError(f"occupied_grid shape {occ.shape} != frame shape {frame.shape}")
    if not (np.isfinite(fov_half_width_m) and fov_half_width_m >= 0.0):
        raise ValueError(f"fov_half_width_m must be finite and >= 0, got {fov_half_width_m}")
    if not (range_m >= 0.0):
        raise ValueError(f"range_m must be >= 0, got {range_m}")
    res = frame.resolution_m
    # Cell units, the frame's half-open convention (scalar arithmetic: this is the hot path).
    u = (x_m - frame.origin_x_m) / res
    v = (y_m - frame.origin_y_m) / res
    if not (0.0 <= u < frame.cols and 0.0 <= v < frame.rows):
        raise OutOfBoundsError(
            f"agent at ({x_m:.3f}, {y_m:.3f}) m is outside the map {frame.extent}"
        )
    # Guard the floor against rounding at the upper edge of the map.
    u = min(u, frame.cols - 1e-9)
    v = min(v, frame.rows - 1e-9)
    half_w = fov_half_width_m / res
    range_c = min(float(range_m) / res, float(frame.rows + frame.cols))
    cells, state = _visible_kernel(
        np.ascontiguousarray(occ, dtype=np.bool_), float(u), float(v), float(half_w), range_c
    )
    return cells, state
