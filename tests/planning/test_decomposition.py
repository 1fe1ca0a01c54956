"""Vertical cell decomposition: known shapes and the exact-partition property."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from teamsearch.planning.decomposition import vertical_cell_decomposition


def _rect_with_hole() -> np.ndarray:
    region = np.ones((8, 10), dtype=bool)
    region[3:5, 4:7] = False
    return region


def test_rectangle_with_one_hole_gives_four_cells() -> None:
    d = vertical_cell_decomposition(_rect_with_hole())
    assert len(d.cells) == 4
    # left block, the two strips above and below the hole, right block
    assert [c.area for c in d.cells] == [32, 9, 9, 24]
    assert d.cells[1].intervals == {4: (0, 2), 5: (0, 2), 6: (0, 2)}
    assert d.cells[2].intervals == {4: (5, 7), 5: (5, 7), 6: (5, 7)}
    assert d.cells[0].cols.tolist() == [0, 1, 2, 3]
    assert d.cells[3].cols.tolist() == [7, 8, 9]


def test_full_rectangle_is_one_cell_and_empty_region_none() -> None:
    d = vertical_cell_decomposition(np.ones((4, 6), dtype=bool))
    assert len(d.cells) == 1 and d.cells[0].area == 24
    assert d.cells[0].waypoint in {(1, 2), (1, 3), (2, 2), (2, 3)}
    assert vertical_cell_decomposition(np.zeros((3, 3), dtype=bool)).cells == ()


def test_u_shape_merge_and_split() -> None:
    # two prongs joined at the right: 2 cells on the left (a split cell start), merge into 1
    region = np.zeros((5, 6), dtype=bool)
    region[0, :] = True
    region[4, :] = True
    region[:, 5] = True
    d = vertical_cell_decomposition(region)
    assert len(d.cells) == 3
    assert d.cells[0].intervals == {c: (0, 0) for c in range(5)}
    assert d.cells[1].intervals == {c: (4, 4) for c in range(5)}
    assert d.cells[2].intervals == {5: (0, 4)}


def test_waypoint_is_passable_and_touches_cell() -> None:
    region = _rect_with_hole()
    passable = np.zeros_like(region)
    passable[:, 0] = True  # only the leftmost column may hold waypoints
    d = vertical_cell_decomposition(region, passable=passable)
    assert d.cells[0].waypoint is not None and d.cells[0].waypoint[1] == 0
    # the other cells neither contain nor touch column 0
    assert all(c.waypoint is None for c in d.cells[1:])


@given(arrays(np.bool_, st.tuples(st.integers(1, 12), st.integers(1, 12))))
def test_cells_partition_the_region_exactly(region: np.ndarray) -> None:
    d = vertical_cell_decomposition(region)
    union = np.zeros(region.shape, dtype=int)
    for k, cell in enumerate(d.cells):
        m = cell.mask(region.shape)
        union += m
        assert np.array_equal(m, d.mask(k))
        assert int(m.sum()) == cell.area
        # each vertical slice is one interval, over consecutive columns
        assert np.all(np.diff(cell.cols) == 1)
        for c in cell.cols:
            rows = np.flatnonzero(m[:, c])
            assert rows.size and np.all(np.diff(rows) == 1)
        # a cell is 4-connected: consecutive column intervals overlap
        assert np.all(np.maximum(cell.row_lo[1:], cell.row_lo[:-1])
                      <= np.minimum(cell.row_hi[1:], cell.row_hi[:-1]))
        assert cell.waypoint is not None and m[cell.waypoint]
    assert np.array_equal(union, region.astype(int))
