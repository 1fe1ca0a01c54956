"""The planning view's consistency: which cells a reachable cell sees (planning/views.py)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from teamsearch.geometry import Frame
from teamsearch.maps.grid import OccupancyMap
from teamsearch.planning.costgrid import traversal_cost
from teamsearch.planning.views import has_view, reachable_cells
from teamsearch.sensing import visible_cells

RES = 0.5


@st.composite
def _maps(draw: st.DrawFn) -> tuple[OccupancyMap, np.ndarray]:
    rows = draw(st.integers(3, 11))
    cols = draw(st.integers(3, 11))
    occ = np.array(draw(st.lists(st.sampled_from([-1, 0, 0, 100]), min_size=rows * cols,
                                 max_size=rows * cols)), np.int8).reshape(rows, cols)
    n = draw(st.integers(1, 3))
    starts = np.array([[draw(st.integers(0, rows - 1)), draw(st.integers(0, cols - 1))]
                       for _ in range(n)])
    return OccupancyMap(Frame(0.0, 0.0, RES, rows, cols), occ), starts


@settings(max_examples=150, deadline=None)
@given(_maps(), st.integers(0, 4), st.floats(0.5, 4.0))
def test_a_cell_has_a_view_exactly_when_the_sensor_at_some_reachable_cell_sees_it(
        case: tuple[OccupancyMap, np.ndarray], h: int, range_cells: float) -> None:
    """The kernel against the sensor itself: a ray sensor (square of half-width h cells,
    range, the known walls blocking) placed at the centre of every reachable cell in turn
    observes exactly the free and unknown cells that have a view."""
    known, starts = case
    occupied = known.occupied_mask
    reach = reachable_cells(known, 0.0, starts, frame_is_wall=False)
    seen = reach.copy()
    for x, y in known.frame.cell_to_world(np.argwhere(reach)):
        cells, _ = visible_cells(occupied, known.frame, float(x), float(y), h * RES,
                                 range_cells * RES)
        seen[cells[:, 0], cells[:, 1]] = True
    todo = np.argwhere(~occupied)
    got = has_view(todo, reach, occupied, h, range_cells)
    assert got.tolist() == seen[todo[:, 0], todo[:, 1]].tolist()


@settings(max_examples=150, deadline=None)
@given(_maps(), st.sampled_from([0.0, 0.3, 0.6]))
def test_the_reachable_cells_are_the_enterable_component_of_the_starts(
        case: tuple[OccupancyMap, np.ndarray], inflation_m: float) -> None:
    """Reachable cells are enterable (the planner's traversal cost is finite, unknown cells
    free), closed under 4-neighbours that are enterable, and each holds a path from a start
    (the start is reachable whenever it is enterable)."""
    known, starts = case
    reach = reachable_cells(known, inflation_m, starts)
    enterable = (known.passable(unknown_is_free=True)
                 & np.isfinite(traversal_cost(known, inflation_radius_m=inflation_m,
                                              frame_is_wall=True)))
    assert not np.any(reach & ~enterable)
    grown = ndimage.binary_dilation(reach) & enterable  # the 4-neighbours
    assert np.array_equal(grown, reach)
    on = enterable[starts[:, 0], starts[:, 1]]
    assert reach[starts[on, 0], starts[on, 1]].all()
    labels, n = ndimage.label(reach)
    assert set(range(1, n + 1)) <= set(labels[starts[:, 0], starts[:, 1]].tolist())
