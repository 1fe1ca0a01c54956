"""The planning view's consistency (issue 14, item 5): every cell the session leaves to search
has a view some robot can drive to, and only the looks rules give up on a cell that has one
(session/hidden.py)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.geometry import Frame
from teamsearch.maps.grid import OccupancyMap
from teamsearch.planning.information import fov_half_width_cells
from teamsearch.planning.types import RobotSpec
from teamsearch.planning.views import reachable_cells
from teamsearch.sensing import Observation, SensorSpec, visible_cells
from teamsearch.session.hidden import HiddenCells

RES = 0.5


@st.composite
def _cases(draw: st.DrawFn) -> tuple[OccupancyMap, np.ndarray, RobotSpec]:
    rows = draw(st.integers(3, 14))
    cols = draw(st.integers(3, 14))
    occ = np.array(draw(st.lists(st.sampled_from([-1, 0, 0, 100]), min_size=rows * cols,
                                 max_size=rows * cols)), np.int8).reshape(rows, cols)
    n = draw(st.integers(1, 3))
    xy = np.array([[draw(st.floats(0.0, cols * RES - 1e-6)),
                    draw(st.floats(0.0, rows * RES - 1e-6))] for _ in range(n)])
    spec = RobotSpec("a", 1.0, draw(st.sampled_from([0.5, 1.0, 1.5])),
                     draw(st.sampled_from([1.0, 2.0, 5.0])), draw(st.sampled_from([0.0, 0.4])))
    return OccupancyMap(Frame(0.0, 0.0, RES, rows, cols), occ), xy, spec


def _brute_force_seen(known: OccupancyMap, xy: np.ndarray, spec: RobotSpec) -> np.ndarray:
    """The cells the sensor sees from the centre of some cell the robots can reach."""
    frame = known.frame
    own = frame.world_to_cell_unchecked(xy)
    under = [(r, c) for r, c in np.ndindex(frame.shape)
             if (((own - (r, c)) ** 2).sum(axis=1) * RES**2).min()
             <= max(spec.radius_m, RES) ** 2 + 1e-9]
    reach = reachable_cells(known, 0.0, np.array(under, dtype=np.int64).reshape(-1, 2))
    seen = reach.copy()
    h = fov_half_width_cells(spec.fov_half_width_m, RES)
    for x, y in frame.cell_to_world(np.argwhere(reach)):
        cells, _ = visible_cells(known.occupied_mask, frame, float(x), float(y), h * RES,
                                 spec.range_m)
        seen[cells[:, 0], cells[:, 1]] = True
    return seen


@settings(max_examples=120, deadline=None)
@given(_cases(), st.lists(st.tuples(st.integers(0, 13), st.integers(0, 13),
                                    st.sampled_from([-1, 0, 100])), max_size=12))
def test_every_cell_left_to_search_has_a_reachable_view_and_no_other_is_given_up(
        case: tuple[OccupancyMap, np.ndarray, RobotSpec],
        edits: list[tuple[int, int, int]]) -> None:
    """On random maps, with no cell flagged by the looks rules: a free or unknown cell is
    given up exactly when the sensor, placed at the centre of each cell connected to the cells
    under the robots (their own and those within their radius, at least the 4-neighbours) in
    turn, never has it in view (brute force), even where the robot's own cell is marked
    occupied: on a first map, and on the same map after walls appear and disappear (the
    verdicts kept from the first call must still hold)."""
    known, xy, spec = case
    frame = known.frame
    hidden = HiddenCells(frame, backstop_looks=10)
    sensor = SensorSpec(spec.fov_half_width_m, spec.range_m, 1.0)
    hidden.note([Observation(f"r{k}", float(x), float(y), sensor, np.zeros((0, 2)),
                             np.zeros(0, bool), detected=False) for k, (x, y) in enumerate(xy)])
    none = np.zeros(frame.shape, bool)
    missed = np.zeros(frame.shape, np.int32)
    occ = known.occupancy.copy()
    for step in range(2):
        if step:
            for r, c, v in edits:
                occ[r % frame.rows, c % frame.cols] = v
            known = OccupancyMap(frame, occ)
        got = hidden.hidden(none, none, missed, known, [spec])
        free = ~known.occupied_mask
        assert np.array_equal(got[free], ~_brute_force_seen(known, xy, spec)[free]), step


def test_the_looks_rules_still_give_up_on_cells_that_have_a_view() -> None:
    """Beside a wall after ``unobservable_looks`` (``near``), elsewhere after the backstop."""
    occ = np.zeros((6, 6), np.int8)
    known = OccupancyMap(Frame(0.0, 0.0, RES, 6, 6), occ)
    hidden = HiddenCells(known.frame, backstop_looks=10)
    hidden.note([Observation("r", 0.25, 0.25, SensorSpec(1.0, 3.0, 1.0), np.zeros((0, 2)),
                             np.zeros(0, bool), detected=False)])
    spec = RobotSpec("a", 1.0, 1.0, 3.0)
    near = np.zeros((6, 6), bool)
    near[2, 2] = True
    far = np.zeros((6, 6), bool)
    far[4, 4] = far[5, 5] = True
    missed = np.zeros((6, 6), np.int32)
    missed[4, 4], missed[5, 5] = 9, 10
    got = hidden.hidden(near, far, missed, known, [spec])
    assert got[2, 2] and got[5, 5] and not got[4, 4]
    assert got.sum() == 2  # the open room: every other cell has a view
