"""Frontier detection and clustering (Yamauchi 1997), the local goals of Algorithm 1.

A frontier cell is a known-free cell adjacent (4- or 8-) to an unknown cell; frontier cells are
grouped into 8-connected clusters, clusters smaller than ``min_cells`` are dropped, and each
cluster is represented by one goal cell ON the cluster: the passable cluster cell nearest the
cluster centroid (ties: first in row-major order).

Reference: B. Yamauchi, "A frontier-based approach for autonomous exploration", CIRA 1997.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from teamsearch.maps.grid import OccupancyMap

__all__ = ["FrontierCluster", "frontier_clusters", "frontier_components", "frontier_mask"]

_EIGHT = np.ones((3, 3), dtype=bool)


@dataclass(frozen=True)
class FrontierCluster:
    """One cluster of frontier cells.

    Attributes:
        cells: ``(N, 2)`` int64 ``[row, col]`` of the cluster, row-major order (read-only).
        goal_cell: ``(row, col)`` of the representative goal, a passable cell of the cluster.
        size: number of cells N.
        centroid_rc: mean ``(row, col)`` of the cells (fractional).
    """

    cells: NDArray[np.int64]
    goal_cell: tuple[int, int]
    size: int
    centroid_rc: tuple[float, float]


def frontier_mask(
    known: OccupancyMap, *, adjacency: int = 8, unsearched: NDArray[np.bool_] | None = None
) -> NDArray[np.bool_]:
    """Free cells with an unknown neighbour (4- or 8-adjacency).

    With ``unsearched`` (the cells no field of view has covered yet, on a map that may know
    them already): the searched free cells with an unsearched neighbour. None: the unknown
    cells of ``known`` (then "searched" and "known" coincide).

    >>> from teamsearch.geometry import Frame
    >>> m = OccupancyMap(Frame(0, 0, 1.0, 1, 4), np.array([[0, 0, -1, 100]], np.int8))
    >>> frontier_mask(m).astype(int).tolist()
    [[0, 1, 0, 0]]
    >>> full = OccupancyMap(Frame(0, 0, 1.0, 1, 4), np.zeros((1, 4), np.int8))
    >>> frontier_mask(full, unsearched=np.array([[False, False, True, True]])).astype(int).tolist()
    [[0, 1, 0, 0]]
    """
    if adjacency not in (4, 8):
        raise ValueError(f"adjacency must be 4 or 8, got {adjacency!r}")
    if unsearched is None:
        return np.asarray(known.free_mask & _dilate(known.unknown_mask, adjacency), dtype=bool)
    if unsearched.shape != known.shape:
        raise ValueError(f"unsearched shape {unsearched.shape} != map shape {known.shape}")
    return np.asarray(known.free_mask & ~unsearched & _dilate(unsearched, adjacency), dtype=bool)


def _dilate(mask: NDArray[np.bool_], adjacency: int) -> NDArray[np.bool_]:
    """Binary dilation by the 3×3 square (8) or the cross (4), off-grid cells False: what
    ``ndimage.binary_dilation`` with that structure gives, in a few shifted ORs."""
    if adjacency == 8:  # the square is separable: rows, then columns
        rows = mask.copy()
        rows[:, 1:] |= mask[:, :-1]
        rows[:, :-1] |= mask[:, 1:]
        out = rows.copy()
        out[1:] |= rows[:-1]
        out[:-1] |= rows[1:]
        return out
    out = mask.copy()
    out[:, 1:] |= mask[:, :-1]
    out[:, :-1] |= mask[:, 1:]
    out[1:] |= mask[:-1]
    out[:-1] |= mask[1:]
    return out


def frontier_components(
    frontier: NDArray[np.bool_], min_cells: int
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp]]:
    """The cells of the 8-connected components of ``frontier`` with at least ``min_cells``
    cells, row-major: ``(rows, cols, label)`` with labels 0, 1, … in order of first cell (the
    labels of the dropped components are skipped, not reused).

    >>> f = np.zeros((3, 5), bool); f[0, 0] = True; f[:, 3] = True
    >>> [a.tolist() for a in frontier_components(f, 2)]
    [[0, 1, 2], [3, 3, 3], [1, 1, 1]]
    """
    labels, n = ndimage.label(frontier, structure=_EIGHT)
    if n == 0:
        empty = np.zeros(0, dtype=np.intp)
        return empty, empty, empty
    rows, cols = np.nonzero(labels)  # row-major
    lab = labels[rows, cols] - 1
    size = np.bincount(lab, minlength=n)
    keep = size[lab] >= min_cells
    return rows[keep], cols[keep], lab[keep]


def frontier_clusters(
    known: OccupancyMap,
    min_cells: int = 3,
    *,
    adjacency: int = 8,
    passable: NDArray[np.bool_] | None = None,
    tile_cells: int | None = None,
    frontier: NDArray[np.bool_] | None = None,
    components: tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp]] | None = None,
) -> tuple[FrontierCluster, ...]:
    """Cluster the frontier of ``known`` into goals.

    Args:
        known: the current occupancy estimate.
        min_cells: clusters with fewer cells are dropped (≥ 1).
        adjacency: 4 or 8, frontier definition (clustering is always 8-connected).
        passable: where a goal may lie (e.g. free space after inflation by the robot radius);
            default: every frontier cell. Clusters with no passable cell are dropped.
        tile_cells: split every kept cluster by a grid of square tiles of this side (cells),
            so that one long frontier (the rim of a room) offers several goals; None: no split.
        frontier: the :func:`frontier_mask` of ``known`` if already computed (not checked).
        components: :func:`frontier_components` of that mask and ``min_cells`` if already
            computed (not checked; then ``frontier`` is not needed).

    Returns:
        Clusters ordered by their first cell in row-major order (tiles: by cluster, then tile).

    >>> from teamsearch.geometry import Frame
    >>> occ = np.zeros((3, 6), np.int8); occ[:, 4:] = -1
    >>> [c.goal_cell for c in frontier_clusters(OccupancyMap(Frame(0, 0, 1.0, 3, 6), occ))]
    [(1, 3)]
    """
    if min_cells < 1:
        raise ValueError(f"min_cells must be ≥ 1, got {min_cells!r}")
    if components is None:
        front = frontier_mask(known, adjacency=adjacency) if frontier is None else frontier
        components = frontier_components(front, min_cells)
    rows, cols, lab = components
    if rows.size == 0:
        return ()
    key = lab.astype(np.int64)
    if tile_cells is not None:
        if tile_cells < 1:
            raise ValueError(f"tile_cells must be ≥ 1, got {tile_cells!r}")
        tiles_c = -(-known.shape[1] // tile_cells)
        tiles = (rows // tile_cells) * tiles_c + cols // tile_cells
        key = key * (int(tiles.max(initial=0)) + 1) + tiles
    _, lab = np.unique(key, return_inverse=True)  # compact ids, kept clusters only
    lab = lab.reshape(-1)
    if lab.size == 0:
        return ()
    n = int(lab.max()) + 1
    size = np.bincount(lab, minlength=n)
    cr = np.bincount(lab, weights=rows, minlength=n) / size
    cc = np.bincount(lab, weights=cols, minlength=n) / size
    dist2 = (rows - cr[lab]) ** 2 + (cols - cc[lab]) ** 2
    if passable is not None:
        if passable.shape != known.shape:
            raise ValueError(f"passable shape {passable.shape} != map shape {known.shape}")
        dist2 = np.where(passable[rows, cols], dist2, np.inf)
    # stable order: by label, then distance, then row-major position
    order = np.lexsort((np.arange(lab.size), dist2, lab))
    first = np.searchsorted(lab[order], np.arange(n))
    best = order[first]
    by_label = np.argsort(lab, kind="stable")
    cells_all = np.stack([rows, cols], axis=1).astype(np.int64)[by_label]
    cells_all.setflags(write=False)  # clusters hold read-only views of it
    ends = np.cumsum(size).tolist()
    pieces = [cells_all[i:j] for i, j in zip([0, *ends[:-1]], ends, strict=True)]
    ok = np.isfinite(dist2[best]).tolist()
    goal_r, goal_c = rows[best].tolist(), cols[best].tolist()
    sizes, crl, ccl = size.tolist(), cr.tolist(), cc.tolist()
    new, set_ = object.__new__, object.__setattr__
    out = []
    for k in range(n):  # one item per cluster, not per cell
        if ok[k]:  # the frozen __init__ without its per-field calls (the fields are built here)
            c = new(FrontierCluster)
            set_(c, "__dict__", {"cells": pieces[k], "goal_cell": (goal_r[k], goal_c[k]),
                                 "size": sizes[k], "centroid_rc": (crl[k], ccl[k])})
            out.append(c)
    return tuple(out)
