"""Information gain over the union of FOV squares, with claimed cells."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from teamsearch.planning.information import (
    ClaimLedger,
    fov_half_width_cells,
    fov_mask,
    information_gain,
)

_shapes = st.tuples(st.integers(1, 15), st.integers(1, 15))


@st.composite
def _case(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    shape = draw(_shapes)
    value = draw(arrays(np.float64, shape, elements=st.floats(0.0, 1.0)))
    claimed = draw(arrays(np.bool_, shape))
    k = draw(st.integers(0, 6))
    rows = draw(st.lists(st.integers(0, shape[0] - 1), min_size=k, max_size=k))
    cols = draw(st.lists(st.integers(0, shape[1] - 1), min_size=k, max_size=k))
    cells = np.array([rows, cols], dtype=np.int64).T.reshape(-1, 2)
    return value, claimed, cells, draw(st.integers(0, 4))


def _reference(value: np.ndarray, claimed: np.ndarray, cells: np.ndarray, h: int) -> float:
    seen = np.zeros(value.shape, dtype=bool)
    for r, c in cells:
        seen[max(0, r - h) : r + h + 1, max(0, c - h) : c + h + 1] = True
    return float(value[seen & ~claimed].sum())


def test_hand_computed_union_counts_each_cell_once() -> None:
    value = np.arange(30, dtype=np.float64).reshape(5, 6)
    # squares at (1,1) and (3,2), h=1: rows 0-2 x cols 0-2 and rows 2-4 x cols 1-3
    expected = value[0:3, 0:3].sum() + value[3:5, 1:4].sum() + value[2, 3]
    assert information_gain([[1, 1], [3, 2]], 1, value) == pytest.approx(expected)
    claimed = np.zeros((5, 6), dtype=bool)
    claimed[2, :] = True
    assert information_gain([[1, 1], [3, 2]], 1, value, claimed) == pytest.approx(
        expected - value[2, 0:4].sum())
    assert information_gain(np.zeros((0, 2)), 3, value) == 0.0
    assert fov_half_width_cells(0.49, 0.5) == 0


@given(_case())
def test_ig_equals_reference_nonnegative_and_bounded(case: tuple) -> None:
    value, claimed, cells, h = case
    ig = information_gain(cells, h, value, claimed)
    ref = _reference(value, claimed, cells, h)
    assert ig == pytest.approx(ref, abs=1e-9)
    view = fov_mask(cells, h, value.shape)
    assert 0.0 <= ig <= float(value[view].sum()) + 1e-9
    # never counts a claimed cell: raising a claimed cell's value changes nothing
    bumped = np.where(claimed, value + 5.0, value)
    assert information_gain(cells, h, bumped, claimed) == pytest.approx(ig, abs=1e-9)


@given(_case(), _case())
def test_ledger_matches_recomputation_after_claims(a: tuple, b: tuple) -> None:
    value, _, cells_a, h = a
    _, _, cells_b, hb = b
    cells_b = np.minimum(cells_b, np.array(value.shape) - 1)
    led = ClaimLedger(value)
    led.claim(cells_a, h)
    assert np.array_equal(led.claimed, fov_mask(cells_a, h, value.shape))
    assert led.gain(cells_b, hb) == pytest.approx(
        information_gain(cells_b, hb, value, led.claimed), abs=1e-9)
    assert led.gain(cells_a, h) == pytest.approx(0.0, abs=1e-9)  # a claimed path gives nothing


def test_ledger_rejects_negative_values() -> None:
    with pytest.raises(ValueError, match="≥ 0"):
        ClaimLedger(-np.ones((2, 2)))


def test_occlusion_hides_cells_behind_known_walls() -> None:
    value = np.ones((5, 7))
    wall = np.zeros((5, 7), dtype=bool)
    wall[:, 3] = True
    # from (2, 1) with h = 3 the square spans cols 0-4: col 4 lies behind the wall, and the
    # wall's end cells (0, 3) and (4, 3) are reached only through a grid corner beside a wall
    # cell, which the sensor's ray test treats as blocked: 25 - 5 - 2 cells
    plain = information_gain([[2, 1]], 3, value)
    seen = information_gain([[2, 1]], 3, value, occupied_mask=wall)
    assert plain == 25.0 and seen == 18.0
    claimed = np.zeros((5, 7), dtype=bool)
    claimed[0, :] = True  # removes (0, 0), (0, 1), (0, 2)
    assert information_gain([[2, 1]], 3, value, claimed, occupied_mask=wall) == 15.0


@given(_case(), st.data())
def test_occlusion_never_adds_and_ledger_agrees(case: tuple, data: st.DataObject) -> None:
    value, claimed, cells, h = case
    occ = data.draw(arrays(np.bool_, value.shape))
    occ[cells[:, 0], cells[:, 1]] = False  # samples stand on free cells
    seen = information_gain(cells, h, value, claimed, occupied_mask=occ)
    assert -1e-12 <= seen <= information_gain(cells, h, value, claimed) + 1e-9
    led = ClaimLedger(value, occupied=occ)
    led.claim(cells[:1], h)
    # a claimed sample sees nothing new from the same spot; others agree with the function
    assert led.gain(cells[:1], h) == pytest.approx(0.0, abs=1e-12)
    got = led.gains(cells, np.array([0, len(cells)]), h)[0]
    assert got == pytest.approx(
        information_gain(cells, h, value, led.claimed, occupied_mask=occ), abs=1e-9)
