"""Frontier detection and clustering (Yamauchi 1997)."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy import ndimage

from teamsearch.geometry import Frame
from teamsearch.maps.grid import OccupancyMap
from teamsearch.planning.frontiers import frontier_clusters, frontier_components, frontier_mask


def _map(occ: np.ndarray) -> OccupancyMap:
    return OccupancyMap(Frame(0.0, 0.0, 1.0, *occ.shape), occ.astype(np.int8))


def test_two_clusters_and_small_one_dropped() -> None:
    occ = np.zeros((7, 9), dtype=np.int8)
    occ[:, 8] = -1          # a 7-cell frontier along column 7
    occ[0, 0] = -1          # unknown corner: frontier cells (0,1), (1,0), (1,1)
    occ[4, 2] = 100
    clusters = frontier_clusters(_map(occ), min_cells=4)
    assert len(clusters) == 1
    (c,) = clusters
    assert c.size == 7 and set(c.cells[:, 1].tolist()) == {7}
    assert c.goal_cell == (3, 7)
    assert len(frontier_clusters(_map(occ), min_cells=3)) == 2


def test_four_adjacency_excludes_diagonal_contacts() -> None:
    occ = np.zeros((3, 3), dtype=np.int8)
    occ[0, 0] = -1
    assert int(frontier_mask(_map(occ), adjacency=8).sum()) == 3
    assert int(frontier_mask(_map(occ), adjacency=4).sum()) == 2


def test_goal_respects_passable_and_tiles_split() -> None:
    occ = np.zeros((12, 4), dtype=np.int8)
    occ[:, 3] = -1
    passable = np.ones(occ.shape, dtype=bool)
    passable[4:8, :] = False
    (c,) = frontier_clusters(_map(occ), 3, passable=passable)
    assert c.goal_cell in {(3, 2), (8, 2)}
    tiles = frontier_clusters(_map(occ), 3, tile_cells=4)
    assert [t.size for t in tiles] == [4, 4, 4]
    assert [t.goal_cell for t in tiles] == [(1, 2), (5, 2), (9, 2)]


@given(arrays(np.int8, st.tuples(st.integers(2, 10), st.integers(2, 10)),
              elements=st.sampled_from([-1, 0, 100])), st.integers(1, 4))
def test_clusters_are_frontier_cells_with_goal_on_cluster(occ: np.ndarray, k: int) -> None:
    m = _map(occ)
    front = frontier_mask(m)
    seen = np.zeros(occ.shape, dtype=bool)
    for c in frontier_clusters(m, k):
        assert c.size >= k and c.size == len(c.cells)
        assert np.all(front[c.cells[:, 0], c.cells[:, 1]])
        assert not np.any(seen[c.cells[:, 0], c.cells[:, 1]])
        seen[c.cells[:, 0], c.cells[:, 1]] = True
        assert tuple(c.goal_cell) in {tuple(x) for x in c.cells.tolist()}
    # exactly the 8-connected frontier components of at least k cells are kept
    labels, n = ndimage.label(front, structure=np.ones((3, 3), dtype=bool))
    sizes = np.bincount(labels.ravel(), minlength=n + 1)
    big = front & (sizes[labels] >= k)
    assert np.array_equal(seen, big)


@given(arrays(np.int8, st.tuples(st.integers(1, 10), st.integers(1, 10)),
              elements=st.sampled_from([-1, 0, 100])), st.sampled_from([4, 8]))
def test_frontier_mask_is_free_cells_touching_unknown_by_brute_force(
    occ: np.ndarray, adjacency: int
) -> None:
    rows, cols = occ.shape
    steps = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1)
             if adjacency == 8 or abs(dr) + abs(dc) <= 1]
    expected = np.zeros(occ.shape, dtype=bool)
    for r in range(rows):
        for c in range(cols):
            expected[r, c] = occ[r, c] == 0 and any(
                0 <= r + dr < rows and 0 <= c + dc < cols and occ[r + dr, c + dc] == -1
                for dr, dc in steps)
    assert np.array_equal(frontier_mask(_map(occ), adjacency=adjacency), expected)


@given(arrays(np.int8, st.tuples(st.integers(2, 10), st.integers(2, 10)),
              elements=st.sampled_from([-1, 0, 100])), st.integers(1, 4),
       st.sampled_from([None, 2, 3]))
def test_precomputed_components_give_the_same_clusters(
    occ: np.ndarray, k: int, tile: int | None
) -> None:
    m = _map(occ)
    a = frontier_clusters(m, k, tile_cells=tile)
    b = frontier_clusters(m, k, tile_cells=tile,
                          components=frontier_components(frontier_mask(m), k))
    assert [(c.goal_cell, c.size, c.cells.tolist()) for c in a] == [
        (c.goal_cell, c.size, c.cells.tolist()) for c in b]
