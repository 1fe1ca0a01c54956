"""One robot's multi-goal search, as data: the grid a robot class searches on
(:class:`SearchGrid`, coarsened by :func:`_coarsen` on large maps) and the batch of its traced,
re-parameterised candidate paths (:class:`PathBatch`), with the numba kernels that fill them.
:class:`~teamsearch.planning.candidates.PlanContext` runs the searches and scores the paths.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, TypeVar

import numba as nb
import numpy as np
from numpy.typing import NDArray

from teamsearch.geometry.frame import Frame
from teamsearch.planning.paths import PreparedGrid
from teamsearch.planning.reparam import sample_polyline

__all__ = ["PathBatch", "SearchGrid"]


@dataclass(frozen=True)
class SearchGrid:
    """The grid one robot class searches on.

    Attributes:
        frame: the search frame (the view's frame, or coarsened by ``factor``).
        factor: coarsening factor f (1 = full resolution).
        passable: bool grid on ``frame`` (not occupied, inside the map).
        cost: cost multipliers on ``frame`` (``inf`` = blocked by inflation or policy).
        enterable_fine: full-resolution cells of finite cost (where goals may lie).
        prepared: ``passable`` and ``cost`` flattened and checked once for the searches.
    """

    frame: Frame
    factor: int
    passable: NDArray[np.bool_]
    cost: NDArray[np.float64]
    enterable_fine: NDArray[np.bool_]
    prepared: PreparedGrid


@nb.njit(cache=True)
def _coarsen(
    passable: NDArray[np.bool_], cost: NDArray[np.float64], f: int
) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """One pass over f×f blocks: a coarse cell is passable iff all its fine cells are, and
    costs the most of them; a block reaching off the map is blocked (inf)."""
    rows, cols = passable.shape
    R, C = -(-rows // f), -(-cols // f)
    cp = np.ones((R, C), dtype=np.bool_)
    cc = np.full((R, C), -np.inf)
    for r in range(rows):
        br = r // f
        for c in range(cols):
            bc = c // f
            if not passable[r, c]:
                cp[br, bc] = False
            if cost[r, c] > cc[br, bc]:
                cc[br, bc] = cost[r, c]
    if rows % f:
        cp[R - 1, :] = False
        cc[R - 1, :] = np.inf
    if cols % f:
        cp[:, C - 1] = False
        cc[:, C - 1] = np.inf
    return cp, cc


@dataclass(frozen=True)
class PathBatch:
    """The traced, re-parameterised paths of one robot to many goals (internal, read-only).

    Path k's cells are ``path_cells[path_offsets[k]:path_offsets[k+1]]`` on the search grid,
    its world polyline and samples likewise in ``waypoints_xy`` / ``samples_xy``.
    """

    goals: NDArray[np.int64]
    reached: NDArray[np.bool_]
    search_cost: NDArray[np.float64]
    path_cells: NDArray[np.int64]
    path_offsets: NDArray[np.int64]
    n_diagonal: NDArray[np.int64]
    waypoints_xy: NDArray[np.float64]
    waypoint_offsets: NDArray[np.int64]
    samples_xy: NDArray[np.float64]
    sample_offsets: NDArray[np.int64]
    sample_cells: NDArray[np.int64]
    length_m: NDArray[np.float64]

    def path_cells_of(self, k: int) -> NDArray[np.int64]:
        """The search-grid cells of path k."""
        return _ragged_part(self.path_cells, self.path_offsets, k)

    def waypoints(self, k: int) -> NDArray[np.float64]:
        """World polyline to goal k, starting at the robot."""
        return _ragged_part(self.waypoints_xy, self.waypoint_offsets, k)

    def samples(self, k: int) -> NDArray[np.float64]:
        """IG samples of path k."""
        return _ragged_part(self.samples_xy, self.sample_offsets, k)


_Scalar = TypeVar("_Scalar", bound=np.generic)


def _ragged_part(
    data: NDArray[_Scalar], offsets: NDArray[np.int64], k: int
) -> NDArray[_Scalar]:
    """Part k of a ragged array stored flat: ``data[offsets[k]:offsets[k + 1]]`` (a view)."""
    out: NDArray[_Scalar] = data[offsets[k] : offsets[k + 1]]
    return out


@nb.njit(cache=True)
def _nearest_goals(goals: NDArray[np.int64], sr: int, sc: int, cap: int) -> NDArray[np.int64]:
    """Indices of the ``cap`` goals nearest ``(sr, sc)`` by squared distance (ties: by index),
    goals on ``(sr, sc)`` excluded."""
    d2 = (goals[:, 0] - sr) ** 2 + (goals[:, 1] - sc) ** 2
    idx = np.flatnonzero(d2 > 0)
    order = idx[np.argsort(d2[idx], kind="mergesort")]  # stable: ties stay by index
    return order[:max(cap, 0)].copy()


@nb.njit(cache=True)
def _settled_distance(
    g: NDArray[np.float64], mark: NDArray[np.int32], closed: int, cells: NDArray[np.int64]
) -> NDArray[np.float64]:
    """``g`` of the flat cells settled in a workspace search (``mark == closed``), else inf."""
    out = np.full(cells.size, np.inf)
    for k in range(cells.size):
        if mark[cells[k]] == closed:
            out[k] = g[cells[k]]
    return out


@nb.njit(cache=True)
def _trace_and_sample(
    parent: NDArray[np.signedinteger[Any]], cols_s: int, start: int, goals_s: NDArray[np.int64],
    reached: NDArray[np.bool_], goals_fine: NDArray[np.int64], rx: float, ry: float,
    ox: float, oy: float, res_s: float, res_f: float, add_fine_goal: bool, rows_f: int,
    cols_f: int, ds_m: float, reach_m: float,
) -> tuple[
    NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], NDArray[np.float64],
    NDArray[np.int64], NDArray[np.float64], NDArray[np.int64], NDArray[np.int64],
    NDArray[np.float64],
]:
    """For every reached goal: trace the tree, build the world polyline (robot, corner cells
    after the start, the fine goal on a coarse grid), its length, its samples and their cells."""
    g = goals_s.size
    counts = np.zeros(g, np.int64)
    for k in range(g):
        if reached[k]:
            v = goals_s[k]
            n = 1
            while v != start:
                v = parent[v]
                n += 1
            counts[k] = n
    poff = np.zeros(g + 1, np.int64)
    woff = np.zeros(g + 1, np.int64)
    soff = np.zeros(g + 1, np.int64)
    for k in range(g):
        poff[k + 1] = poff[k] + counts[k]
    cells = np.empty((poff[g], 2), np.int64)
    ndiag = np.zeros(g, np.int64)
    kmax = int(np.floor(reach_m / ds_m + 1e-9)) + 1
    wp = np.empty((poff[g] + 2 * g, 2))
    smp = np.empty((kmax * g, 2))
    length = np.zeros(g)
    nw = 0
    ns = 0
    for k in range(g):
        woff[k] = nw
        soff[k] = ns
        if not reached[k]:
            continue
        a, n = poff[k], counts[k]
        v = goals_s[k]
        for i in range(n - 1, -1, -1):
            cells[a + i, 0] = v // cols_s
            cells[a + i, 1] = v % cols_s
            v = parent[v]
        w0 = nw
        wp[nw, 0] = rx
        wp[nw, 1] = ry
        nw += 1
        for i in range(1, n):
            dr = cells[a + i, 0] - cells[a + i - 1, 0]
            dc = cells[a + i, 1] - cells[a + i - 1, 1]
            if dr != 0 and dc != 0:
                ndiag[k] += 1
            corner = i == n - 1
            if not corner:
                corner = (cells[a + i + 1, 0] - cells[a + i, 0] != dr
                          or cells[a + i + 1, 1] - cells[a + i, 1] != dc)
            if corner:
                wp[nw, 0] = ox + (cells[a + i, 1] + 0.5) * res_s
                wp[nw, 1] = oy + (cells[a + i, 0] + 0.5) * res_s
                nw += 1
        if add_fine_goal or n == 1:
            wp[nw, 0] = ox + (goals_fine[k, 1] + 0.5) * res_f
            wp[nw, 1] = oy + (goals_fine[k, 0] + 0.5) * res_f
            nw += 1
        # drop repeated points (the robot at its cell centre, a coarse goal at the fine one)
        m = w0 + 1
        for i in range(w0 + 1, nw):
            if wp[i, 0] != wp[m - 1, 0] or wp[i, 1] != wp[m - 1, 1]:
                wp[m, 0] = wp[i, 0]
                wp[m, 1] = wp[i, 1]
                m += 1
        nw = m
        for i in range(w0, nw - 1):
            length[k] += np.hypot(wp[i + 1, 0] - wp[i, 0], wp[i + 1, 1] - wp[i, 1])
        ns += sample_polyline(wp[w0:nw], ds_m, reach_m, smp[ns:])
    woff[g] = nw
    soff[g] = ns
    sc = np.empty((ns, 2), np.int64)
    for i in range(ns):
        r = int(np.floor((smp[i, 1] - oy) / res_f))
        c = int(np.floor((smp[i, 0] - ox) / res_f))
        sc[i, 0] = min(max(r, 0), rows_f - 1)
        sc[i, 1] = min(max(c, 0), cols_f - 1)
    return cells, poff, ndiag, wp[:nw].copy(), woff, smp[:ns].copy(), soff, sc, length
