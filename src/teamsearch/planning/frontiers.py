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

__all__ = ["FrontierCluster", "frontier_clusters", "frontier_mask"]

_EIGHT = np.ones((3, 3), dtype=bool)
_FOUR = ndimage.generate_binary_structure(2, 1)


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


def frontier_mask(known: OccupancyMap, *, adjacency: int = 8) -> NDArray[np.bool_]:
    """Free cells with an unknown neighbour (4- or 8-adjacency).

    >>> from teamsearch.geometry import Frame
    >>> m = OccupancyMap(Frame(0, 0, 1.0, 1, 4), np.array([[0, 0, -1, 100]], np.int8))
    >>> frontier_mask(m).astype(int).tolist()
    [[0, 1, 0, 0]]
    """
    if adjacency not in (4, 8):
        raise ValueError(f"adjacency must be 4 or 8, got {adjacency!r}")
    structure = _EIGHT if adjacency == 8 else _FOUR
    near_unknown = ndimage.binary_dilation(known.unknown_mask, structure=structure)
    return np.asarray(known.free_mask & near_unknown, dtype=bool)


def frontier_clusters(
    known: OccupancyMap,
    min_cells: int = 3,
    *,
    adjacency: int = 8,
    passable: NDArray[np.bool_] | None = None,
    tile_cells: int | None = None,
    frontier: NDArray[np.bool_] | None = None,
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

    Returns:
        Clusters ordered by their first cell in row-major order (tiles: by cluster, then tile).

    >>> from teamsearch.geometry import Frame
    >>> occ = np.zeros((3, 6), np.int8); occ[:, 4:] = -1
    >>> [c.goal_cell for c in frontier_clusters(OccupancyMap(Frame(0, 0, 1.0, 3, 6), occ))]
    [(1, 3)]
    """
    if min_cells < 1:
        raise ValueError(f"min_cells must be ≥ 1, got {min_cells!r}")
    front = frontier_mask(known, adjacency=adjacency) if frontier is None else frontier
    labels, n = ndimage.label(front, structure=_EIGHT)
    if n == 0:
        return ()
    rows, cols = np.nonzero(labels)  # row-major
    lab = labels[rows, cols] - 1
    size = np.bincount(lab, minlength=n)
    keep = size[lab] >= min_cells
    rows, cols, lab = rows[keep], cols[keep], lab[keep]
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
    pieces = np.split(cells_all, np.cumsum(size)[:-1])
    ok = np.isfinite(dist2[best]).tolist()
    goal_r, goal_c = rows[best].tolist(), cols[best].tolist()
    sizes, crl, ccl = size.tolist(), cr.tolist(), cc.tolist()
    out = [  # one item per cluster, not per cell
        FrontierCluster(pieces[k], (goal_r[k], goal_c[k]), sizes[k], (crl[k], ccl[k]))
        for k in range(n) if ok[k]
    ]
    return tuple(out)
