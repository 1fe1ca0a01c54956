"""Map operations: crop, EDT inflation against a brute-force reference, downsampling rules."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from teamsearch.geometry import Frame
from teamsearch.maps import (
    OccupancyMap,
    crop_to_known,
    downsample,
    downsample_to,
    inflate,
    unknown_as_occupied,
)

values = st.sampled_from([-1, 0, 100])
scale_values = st.one_of(values, st.integers(-1, 100))


@st.composite
def maps(draw: st.DrawFn, elements: st.SearchStrategy[int] = values) -> OccupancyMap:
    shape = draw(st.tuples(st.integers(1, 17), st.integers(1, 17)))
    occ = draw(arrays(np.int8, shape, elements=elements))
    res = draw(st.sampled_from([0.05, 0.1, 0.25, 1.0]))
    return OccupancyMap(Frame(draw(st.integers(-5, 5)) * 0.5, -1.0, res, *shape), occ)


@settings(max_examples=150, deadline=None)
@given(maps(scale_values), st.integers(1, 6))
def test_downsample_block_rule_and_never_frees_an_obstacle(m: OccupancyMap, f: int) -> None:
    before = m.occupancy.copy()
    d = downsample(m, f)
    np.testing.assert_array_equal(m.occupancy, before)  # argument untouched
    rows, cols = m.shape
    assert d.shape == (-(-rows // f), -(-cols // f))
    assert d.frame.resolution_m == pytest.approx(m.frame.resolution_m * f)
    assert (d.frame.origin_x_m, d.frame.origin_y_m) == (m.frame.origin_x_m, m.frame.origin_y_m)
    for r in range(d.shape[0]):
        for c in range(d.shape[1]):
            block = m.occupancy[r * f : (r + 1) * f, c * f : (c + 1) * f]
            if (block >= 50).any():
                assert d.occupancy[r, c] == block.max()
            elif (block == -1).any():
                assert d.occupancy[r, c] == -1
            else:
                assert d.occupancy[r, c] == block.max()
    # Every occupied fine cell lies in an occupied coarse cell (world position preserved).
    cells = np.argwhere(m.occupied_mask)
    if cells.size:
        coarse = d.frame.world_to_cell(m.frame.cell_to_world(cells))
        assert d.occupied_mask[coarse[:, 0], coarse[:, 1]].all()


def test_downsample_to_needs_a_whole_multiple() -> None:
    m = OccupancyMap(Frame(0, 0, 0.05, 4, 4), np.zeros((4, 4), np.int8))
    assert downsample_to(m, 0.1).frame.resolution_m == 0.1
    assert downsample_to(m, 0.05).shape == (4, 4)
    for bad in (0.07, 0.01):
        with pytest.raises(ValueError, match="whole multiple"):
            downsample_to(m, bad)
    with pytest.raises(ValueError):
        downsample(m, 0)


def brute_force_inflate(m: OccupancyMap, radius_m: float) -> np.ndarray:
    occ = np.argwhere(m.occupied_mask)
    out = m.occupancy.copy()
    if occ.size == 0:
        return out
    res = m.frame.resolution_m
    for r, c in np.ndindex(m.shape):
        d = np.sqrt(((occ - [r, c]) ** 2).sum(axis=1)).min() * res
        if d <= radius_m + 1e-9:
            out[r, c] = 100
    return out


@settings(max_examples=80, deadline=None)
@given(maps(), st.floats(0.0, 1.5))
def test_inflate_matches_brute_force_distance(m: OccupancyMap, radius_m: float) -> None:
    before = m.occupancy.copy()
    got = inflate(m, radius_m)
    np.testing.assert_array_equal(got.occupancy, brute_force_inflate(m, radius_m))
    np.testing.assert_array_equal(m.occupancy, before)
    # Unknown cells far from obstacles stay unknown; obstacles never shrink.
    assert (got.occupied_mask | ~m.occupied_mask).all()
    changed = got.occupancy != m.occupancy
    assert (got.occupancy[changed] == 100).all()


def test_inflate_by_hand_and_with_border() -> None:
    occ = np.full((5, 5), -1, np.int8)
    occ[2, 2] = 100
    occ[0, 0] = 0
    m = OccupancyMap(Frame(0, 0, 0.5, 5, 5), occ)
    got = inflate(m, 0.5).occupancy
    expected = occ.copy()
    expected[[1, 2, 2, 3], [2, 1, 3, 2]] = 100  # 4-neighbours at 0.5 m; diagonals at 0.71 m
    np.testing.assert_array_equal(got, expected)
    wall = inflate(
        OccupancyMap(Frame(0, 0, 1.0, 3, 4), np.zeros((3, 4), np.int8)),
        1.0,
        border_is_obstacle=True,
    )
    assert wall.occupancy.tolist() == [[100] * 4, [100, 0, 0, 100], [100] * 4]
    assert inflate(m, 0.0) == m
    with pytest.raises(ValueError):
        inflate(m, -0.1)


@pytest.mark.parametrize(("res", "radius_m"), [(1.0, 2.0), (0.1, 0.5), (0.1, 0.05)])
def test_border_inflation_both_methods(res: float, radius_m: float) -> None:
    # radius 2 cells (dilation path), 5 cells (distance transform path), half a cell (none).
    m = OccupancyMap(Frame(0, 0, res, 12, 12), np.zeros((12, 12), np.int8))
    got = inflate(m, radius_m, border_is_obstacle=True).occupied_mask
    k = round(radius_m / res)  # rows 0..k-1 lie within the radius of the outside ring
    expected = np.ones((12, 12), bool)
    expected[k : 12 - k, k : 12 - k] = False
    np.testing.assert_array_equal(got, expected)
    assert not inflate(m, radius_m).occupied_mask.any()


@settings(max_examples=100, deadline=None)
@given(maps(), st.integers(0, 4))
def test_crop_to_known_keeps_every_known_cell_in_place(m: OccupancyMap, margin: int) -> None:
    if not (~m.unknown_mask).any():
        with pytest.raises(ValueError):
            crop_to_known(m, margin)
        return
    c = crop_to_known(m, margin)
    known = np.argwhere(~m.unknown_mask)
    xy = m.frame.cell_to_world(known)
    inner = c.frame.world_to_cell(xy)
    np.testing.assert_array_equal(
        c.occupancy[inner[:, 0], inner[:, 1]], m.occupancy[known[:, 0], known[:, 1]]
    )
    lo, hi = known.min(axis=0), known.max(axis=0)
    expected_rows = min(m.shape[0], hi[0] + 1 + margin) - max(0, lo[0] - margin)
    expected_cols = min(m.shape[1], hi[1] + 1 + margin) - max(0, lo[1] - margin)
    assert c.shape == (expected_rows, expected_cols)


def test_crop_real_padding_example() -> None:
    occ = np.full((6, 7), -1, np.int8)
    occ[2:4, 3:5] = [[0, 100], [0, 0]]
    m = OccupancyMap(Frame(-1.0, 2.0, 0.5, 6, 7), occ)
    c = crop_to_known(m, margin_cells=1)
    assert c.shape == (4, 4)
    assert (c.frame.origin_x_m, c.frame.origin_y_m) == (0.0, 2.5)
    assert c.occupancy[1:3, 1:3].tolist() == [[0, 100], [0, 0]]


@given(maps())
def test_unknown_as_occupied(m: OccupancyMap) -> None:
    u = unknown_as_occupied(m)
    assert not u.unknown_mask.any()
    np.testing.assert_array_equal(u.occupied_mask, m.occupied_mask | m.unknown_mask)
    np.testing.assert_array_equal(u.free_mask, m.free_mask)
