"""Frame: world↔cell round trips, half-open cells, out-of-bounds as mask or error."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.errors import OutOfBoundsError
from teamsearch.geometry import Frame

finite = st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False)


@st.composite
def frames(draw: st.DrawFn) -> Frame:
    res = draw(st.floats(1e-3, 10.0, allow_nan=False))
    return Frame(
        draw(finite), draw(finite), res, draw(st.integers(1, 60)), draw(st.integers(1, 60))
    )


@st.composite
def dyadic_frames(draw: st.DrawFn) -> Frame:
    """Frames whose arithmetic is exact in binary floating point: cell edges are exact."""
    res = 2.0 ** draw(st.integers(-4, 3))
    x0 = draw(st.integers(-64, 64)) * 0.25
    y0 = draw(st.integers(-64, 64)) * 0.25
    return Frame(x0, y0, res, draw(st.integers(1, 40)), draw(st.integers(1, 40)))


@settings(max_examples=200, deadline=None)
@given(frames(), st.data())
def test_cell_to_centre_to_cell_is_identity(frame: Frame, data: st.DataObject) -> None:
    rows = data.draw(st.lists(st.integers(0, frame.rows - 1), min_size=1, max_size=20))
    cols = data.draw(
        st.lists(st.integers(0, frame.cols - 1), min_size=len(rows), max_size=len(rows))
    )
    cells = np.stack([rows, cols], axis=1)
    centres = frame.cell_to_world(cells)
    np.testing.assert_array_equal(frame.world_to_cell(centres), cells)


@settings(max_examples=200, deadline=None)
@given(frames(), st.lists(st.tuples(finite, finite), min_size=1, max_size=30))
def test_cell_holds_its_point_and_mask_agrees(frame: Frame, pts: list[tuple[float, float]]) -> None:
    xy = np.array(pts)
    cells, inside = frame.world_to_cell_masked(xy)
    np.testing.assert_array_equal(inside, frame.contains_world(xy))
    assert np.all(cells[~inside] == -1)
    res = frame.resolution_m
    tol = 1e-9 * (1.0 + np.abs(xy).max())
    for (x, y), (r, c), ok in zip(xy, cells, inside, strict=True):
        if not ok:
            continue  # never clamped: outside points keep no cell
        assert frame.origin_x_m + c * res - tol <= x < frame.origin_x_m + (c + 1) * res + tol
        assert frame.origin_y_m + r * res - tol <= y < frame.origin_y_m + (r + 1) * res + tol


@settings(max_examples=200, deadline=None)
@given(dyadic_frames(), st.data())
def test_half_open_edges(frame: Frame, data: st.DataObject) -> None:
    r = data.draw(st.integers(0, frame.rows - 1))
    c = data.draw(st.integers(0, frame.cols - 1))
    res = frame.resolution_m
    lower = (frame.origin_x_m + c * res, frame.origin_y_m + r * res)
    assert frame.point_to_cell(*lower) == (r, c)  # the lower edge belongs to the cell
    upper_x = frame.origin_x_m + (c + 1) * res  # ... the upper edge to the next one
    upper_y = frame.origin_y_m + (r + 1) * res
    if c + 1 < frame.cols:
        assert frame.point_to_cell(upper_x, lower[1]) == (r, c + 1)
    else:
        assert not frame.contains_world([[upper_x, lower[1]]])[0]
        with pytest.raises(OutOfBoundsError):
            frame.point_to_cell(upper_x, lower[1])
    if r + 1 < frame.rows:
        assert frame.point_to_cell(lower[0], upper_y) == (r + 1, c)
    else:
        assert not frame.contains_world([[lower[0], upper_y]])[0]


@settings(max_examples=100, deadline=None)
@given(dyadic_frames(), st.floats(1e-6, 1e3), st.sampled_from(["left", "right", "below", "above"]))
def test_outside_is_masked_or_raises_never_clamped(frame: Frame, d: float, side: str) -> None:
    x0, x1, y0, y1 = frame.extent
    xm, ym = (x0 + x1) / 2, (y0 + y1) / 2
    point = {
        "left": (x0 - d, ym),
        "right": (x1 + d, ym),
        "below": (xm, y0 - d),
        "above": (xm, y1 + d),
    }[side]
    cells, inside = frame.world_to_cell_masked([point])
    assert not inside[0] and cells[0].tolist() == [-1, -1]
    with pytest.raises(OutOfBoundsError):
        frame.world_to_cell([point])


def test_non_finite_and_far_points_are_outside() -> None:
    f = Frame(0.0, 0.0, 0.5, 4, 6)
    pts = [[np.nan, 1.0], [np.inf, 1.0], [1e300, 1.0], [-1e300, -1e300]]
    np.testing.assert_array_equal(f.contains_world(pts), [False] * 4)
    _, inside = f.world_to_cell_masked([[1e300, 1.0], [-1e300, 0.1]])
    assert not inside.any()
    with pytest.raises(OutOfBoundsError):
        f.world_to_cell([[np.nan, 0.0]])


def test_cell_to_world_rejects_cells_off_the_grid() -> None:
    f = Frame(1.0, -2.0, 0.25, 3, 5)
    np.testing.assert_allclose(
        f.cell_to_world([[0, 0], [2, 4]]), [[1.125, -1.875], [2.125, -1.375]]
    )
    for bad in ([3, 0], [0, 5], [-1, 0]):
        with pytest.raises(OutOfBoundsError):
            f.cell_to_world([bad])


def test_subframe_keeps_world_positions() -> None:
    f = Frame(1.0, 2.0, 0.5, 10, 8)
    sub = f.subframe(3, 2, 4, 5)
    cells = np.array([[0, 0], [3, 4]])
    np.testing.assert_allclose(sub.cell_to_world(cells), f.cell_to_world(cells + np.array([3, 2])))
    with pytest.raises(OutOfBoundsError):
        f.subframe(8, 0, 4, 1)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_resolution_rejected(bad: float) -> None:
    with pytest.raises(ValueError, match="resolution_m"):
        Frame(0.0, 0.0, bad, 2, 2)
