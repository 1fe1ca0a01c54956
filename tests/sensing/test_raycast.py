"""Ray-cast visibility: occlusion checked against an independent dense line sampling."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.errors import OutOfBoundsError
from teamsearch.geometry.frame import Frame
from teamsearch.maps import load_map
from teamsearch.sensing import visible_cells

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"

RES = 0.5
N = 12
FRAME = Frame(-1.0, 2.0, RES, N, N)


def _segment_blocked(
    occ: np.ndarray, a: np.ndarray, b: np.ndarray, target: tuple[int, int]
) -> bool:
    """Dense sampling in cell units: does the open segment a→b touch an occupied cell != target?"""
    t = np.linspace(0.0, 1.0, 2001)[1:-1]
    pts = a[None, :] + t[:, None] * (b - a)[None, :]
    cols = np.floor(pts[:, 0]).astype(int)
    rows = np.floor(pts[:, 1]).astype(int)
    hit = occ[rows, cols] & ~((rows == target[0]) & (cols == target[1]))
    return bool(hit.any())


def _face_points(u: float, v: float, r: int, c: int) -> list[np.ndarray]:
    """Points just inside the faces of cell (r, c) that are turned toward (u, v)."""
    pts = []
    along = [*np.linspace(c + 0.02, c + 0.98, 49), min(max(u, c + 0.25), c + 0.75)]
    if v < r or v > r + 1:
        fv = r + 1e-6 if v < r else r + 1 - 1e-6
        pts += [np.array([x, fv]) for x in along]
    along = [*np.linspace(r + 0.02, r + 0.98, 49), min(max(v, r + 0.25), r + 0.75)]
    if u < c or u > c + 1:
        fu = c + 1e-6 if u < c else c + 1 - 1e-6
        pts += [np.array([fu, y]) for y in along]
    return pts


grids = st.lists(st.booleans(), min_size=N * N, max_size=N * N).map(
    lambda bits: np.array(bits, dtype=bool).reshape(N, N)
)
positions = st.tuples(
    st.integers(0, N - 1), st.integers(0, N - 1), st.floats(0.0, 0.999), st.floats(0.0, 0.999)
)


@settings(max_examples=80, deadline=None)
@given(
    grids,
    positions,
    st.floats(0.0, 4.0),
    st.floats(0.1, 6.0),
    st.floats(0.0, 1.0),
)
def test_every_observed_cell_has_a_clear_line_of_sight(
    occ: np.ndarray,
    pos: tuple[int, int, float, float],
    half_w_m: float,
    range_m: float,
    density: float,
) -> None:
    r0, c0, fu, fv = pos
    occ = occ & (np.add.outer(np.arange(N), np.arange(N)) % 7 < 7 * density)
    occ[r0, c0] = False
    u, v = c0 + fu, r0 + fv
    x_m = FRAME.origin_x_m + u * RES
    y_m = FRAME.origin_y_m + v * RES
    cells, occupied = visible_cells(occ, FRAME, x_m, y_m, half_w_m, range_m)
    agent = np.array([u, v])
    listed = {tuple(cell) for cell in cells.tolist()}
    assert len(listed) == len(cells)  # no duplicates
    assert (r0, c0) in listed  # the agent's own cell, always
    np.testing.assert_array_equal(occupied, occ[cells[:, 0], cells[:, 1]])
    centres = cells[:, ::-1] + 0.5
    # Inside the square field of view and the range (cell centre, up to rounding).
    own = (cells[:, 0] == r0) & (cells[:, 1] == c0)
    assert np.all(np.abs(centres - agent)[~own] <= half_w_m / RES + 1e-6)
    assert np.all(np.hypot(*(centres - agent).T)[~own] <= range_m / RES + 1e-6)
    _assert_line_of_sight(occ, u, v, cells, occupied)


@settings(max_examples=60, deadline=None)
@given(grids, positions, st.integers(1, N - 1), st.booleans())
def test_nothing_behind_a_full_wall_is_observed(
    occ: np.ndarray, pos: tuple[int, int, float, float], wall: int, as_column: bool
) -> None:
    r0, c0, fu, fv = pos
    grid = occ.T.copy() if as_column else occ.copy()
    grid &= np.arange(N)[None, :] % 3 == 0  # sparse clutter
    if as_column:
        grid[:, wall] = True
        c0 = min(c0, wall - 1)
    else:
        grid[wall, :] = True
        r0 = min(r0, wall - 1)
    grid[r0, c0] = False
    x_m = FRAME.origin_x_m + (c0 + fu) * RES
    y_m = FRAME.origin_y_m + (r0 + fv) * RES
    cells, _ = visible_cells(grid, FRAME, x_m, y_m, 10.0, 20.0)
    beyond = cells[:, 1] > wall if as_column else cells[:, 0] > wall
    assert not beyond.any()


def _assert_line_of_sight(
    occ: np.ndarray, u: float, v: float, cells: np.ndarray, occupied: np.ndarray
) -> None:
    agent = np.array([u, v])
    for (r, c), is_occ in zip(cells.tolist(), occupied.tolist()):
        if (r, c) == (int(v), int(u)):
            continue
        clear = not _segment_blocked(occ, agent, np.array([c + 0.5, r + 0.5]), (r, c))
        if not clear and is_occ:
            clear = any(
                not _segment_blocked(occ, agent, p, (r, c)) for p in _face_points(u, v, r, c)
            )
        assert clear, f"cell {(r, c)} observed without a line of sight from {(u, v)}"


def test_line_of_sight_on_a_real_ros_map() -> None:
    true_map = load_map(DATA / "rosmaps" / "lse_arena" / "lse_arena.yaml")
    frame = true_map.frame
    occ = ~true_map.passable()
    assert int(occ.sum()) == 345  # the README's count: this map has no unknown cells
    rng = np.random.default_rng(5)
    free = np.argwhere(~occ)
    total_seen = 0
    for r, c in free[rng.choice(len(free), size=12, replace=False)]:
        u, v = c + rng.uniform(0.05, 0.95), r + rng.uniform(0.05, 0.95)
        x_m = frame.origin_x_m + u * frame.resolution_m
        y_m = frame.origin_y_m + v * frame.resolution_m
        cells, occupied = visible_cells(occ, frame, x_m, y_m, 0.75, 1.0)
        _assert_line_of_sight(occ, u, v, cells, occupied)
        total_seen += len(cells)
    assert total_seen > 12  # the sensor saw more than its own cells


def test_open_field_matches_square_and_disc_exactly() -> None:
    frame = Frame(0.0, 0.0, 1.0, 5, 5)
    free = np.zeros((5, 5), dtype=bool)
    cells, occ = visible_cells(free, frame, 2.5, 2.5, 1.0, 1.0)
    assert sorted(map(tuple, cells.tolist())) == [(1, 2), (2, 1), (2, 2), (2, 3), (3, 2)]
    assert not occ.any()
    cells, _ = visible_cells(free, frame, 2.5, 2.5, 1.0, 10.0)
    assert len(cells) == 9
    cells, _ = visible_cells(free, frame, 2.5, 2.5, 0.0, 10.0)
    assert cells.tolist() == [[2, 2]]
    # At the map corner the window is cut by the map edge, never wrapped.
    # Centres within 2 m of x = 0.2 are 0.5 and 1.5 only.
    cells, _ = visible_cells(free, frame, 0.2, 0.2, 2.0, 10.0)
    assert sorted(map(tuple, cells.tolist())) == [(r, c) for r in range(2) for c in range(2)]


def test_open_field_count_on_a_fine_grid() -> None:
    frame = Frame(0.0, 0.0, 0.1, 200, 200)
    free = np.zeros(frame.shape, dtype=bool)
    x, y, w, rng_m = 10.03, 9.97, 2.0, 2.5
    cells, _ = visible_cells(free, frame, x, y, w, rng_m)
    xs, ys = frame.cell_centers()
    expect = (np.abs(xs - x) <= w) & (np.abs(ys - y) <= w) & (np.hypot(xs - x, ys - y) <= rng_m)
    got = np.zeros(frame.shape, dtype=bool)
    got[cells[:, 0], cells[:, 1]] = True
    np.testing.assert_array_equal(got, expect)


def test_wall_seen_along_its_face_at_grazing_angles() -> None:
    frame = Frame(0.0, 0.0, 0.1, 200, 200)
    occ = np.zeros(frame.shape, dtype=bool)
    occ[100, :] = True
    cells, seen_occ = visible_cells(occ, frame, 10.05, 9.55, 2.0, 3.0)
    wall = cells[seen_occ]
    assert np.all(wall[:, 0] == 100)
    assert sorted(wall[:, 1].tolist()) == list(range(80, 121))  # every wall cell in the square
    assert not np.any(cells[:, 0] > 100)


def test_diagonal_wall_does_not_leak() -> None:
    frame = Frame(0.0, 0.0, 1.0, 6, 6)
    occ = np.zeros((6, 6), dtype=bool)
    for i in range(6):
        occ[i, 5 - i] = True  # an anti-diagonal of cells touching at corners
    cells, _ = visible_cells(occ, frame, 0.5, 0.5, 10.0, 20.0)
    assert not np.any(cells.sum(axis=1) > 5)


@pytest.mark.parametrize("dr", [-1, 1])
@pytest.mark.parametrize("dc", [-1, 1])
@pytest.mark.parametrize("side", ["row", "col"])
def test_a_ray_through_a_grid_corner_is_blocked_by_either_side_cell(
    dr: int, dc: int, side: str
) -> None:
    """From the centre of cell (3, 3) the diagonal ray to (3 + k·dr, 3 + k·dc) passes exactly
    through grid corners. One occupied cell beside the first corner blocks it (light does not
    slip past the obstacle's corner): the whole diagonal beyond is unseen, while with both
    side cells free every cell of it is seen."""
    frame = Frame(0.0, 0.0, 1.0, 7, 7)
    diagonal = [(3 + k * dr, 3 + k * dc) for k in (1, 2, 3)]
    free = np.zeros(frame.shape, dtype=bool)
    cells, _ = visible_cells(free, frame, 3.5, 3.5, 10.0, 20.0)
    seen = set(map(tuple, cells.tolist()))
    assert set(diagonal) <= seen
    occ = free.copy()
    occ[(3, 3 + dc) if side == "row" else (3 + dr, 3)] = True
    cells, _ = visible_cells(occ, frame, 3.5, 3.5, 10.0, 20.0)
    seen = set(map(tuple, cells.tolist()))
    assert not set(diagonal) & seen


def test_agent_inside_obstacle_and_outside_map() -> None:
    frame = Frame(0.0, 0.0, 1.0, 4, 4)
    occ = np.zeros((4, 4), dtype=bool)
    occ[1, 1] = True
    cells, state = visible_cells(occ, frame, 1.5, 1.5, 3.0, 3.0)
    assert cells.tolist() == [[1, 1]] and state.tolist() == [True]
    with pytest.raises(OutOfBoundsError):
        visible_cells(occ, frame, 4.0, 1.0, 1.0, 1.0)
    with pytest.raises(OutOfBoundsError):
        visible_cells(occ, frame, -0.1, 1.0, 1.0, 1.0)
    with pytest.raises(ValueError):
        visible_cells(occ[:3], frame, 1.0, 1.0, 1.0, 1.0)
    with pytest.raises(ValueError):
        visible_cells(occ, frame, 0.5, 0.5, -1.0, 1.0)


@settings(max_examples=60, deadline=None)
@given(
    st.floats(-0.99, 4.99), st.floats(2.01, 7.99), st.floats(0.0, 3.0), st.floats(0.05, 4.0)
)
def test_open_field_view_is_square_meet_disc_plus_own_cell(
    x_m: float, y_m: float, half_w_m: float, range_m: float
) -> None:
    free = np.zeros(FRAME.shape, dtype=bool)
    cells, occupied = visible_cells(free, FRAME, x_m, y_m, half_w_m, range_m)
    xs, ys = FRAME.cell_centers()
    dx, dy = np.abs(xs - x_m), np.abs(ys - y_m)
    expect = (dx <= half_w_m) & (dy <= half_w_m) & (np.hypot(dx, dy) <= range_m)
    expect[FRAME.point_to_cell(x_m, y_m)] = True
    got = np.zeros(FRAME.shape, dtype=bool)
    got[cells[:, 0], cells[:, 1]] = True
    # Cells whose centre lies within 1e-6 m of the boundary may go either way (rounding).
    edge = (
        (np.abs(dx - half_w_m) < 1e-6) | (np.abs(dy - half_w_m) < 1e-6)
        | (np.abs(np.hypot(dx, dy) - range_m) < 1e-6)
    )
    np.testing.assert_array_equal(got[~edge], expect[~edge])
    assert not occupied.any()


def _traced_view(occ: np.ndarray, u: float, v: float, half_w: float, range_c: float
                 ) -> set[tuple[int, int]]:
    """Every candidate cell traced (no shortcut): the centre ray, then the face rays of an
    occupied cell, with the kernel's own ray test."""
    from teamsearch.sensing.raycast import _ray_clear

    r0, c0 = int(np.floor(v)), int(np.floor(u))
    seen = {(r0, c0)}
    for r in range(occ.shape[0]):
        for c in range(occ.shape[1]):
            dx, dy = c + 0.5 - u, r + 0.5 - v
            if ((r, c) == (r0, c0) or abs(dx) > half_w + 1e-9 or abs(dy) > half_w + 1e-9
                    or dx * dx + dy * dy > range_c * range_c + 1e-9):
                continue
            ok = _ray_clear(occ, u, v, r0, c0, r, c, c + 0.5, r + 0.5)
            if not ok and occ[r, c]:
                fu, fv = min(max(u, c + 0.25), c + 0.75), min(max(v, r + 0.25), r + 0.75)
                if v < r or v > r + 1.0:
                    ok = _ray_clear(occ, u, v, r0, c0, r, c, fu, r + 1e-6 if v < r else
                                    r + 1.0 - 1e-6)
                if not ok and (u < c or u > c + 1.0):
                    ok = _ray_clear(occ, u, v, r0, c0, r, c, c + 1e-6 if u < c else
                                    c + 1.0 - 1e-6, fv)
            if ok:
                seen.add((r, c))
    return seen


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(st.integers(0, N - 1), st.integers(0, N - 1), st.integers(1, 5),
                          st.integers(1, 5)), min_size=1, max_size=6),
       positions, st.floats(0.5, 4.0), st.floats(0.5, 6.0))
def test_skipping_wall_insides_changes_no_view(
    blocks: list[tuple[int, int, int, int]], pos: tuple[int, int, float, float],
    half_w_m: float, range_m: float,
) -> None:
    """Filled blocks (cells inside them have 4 occupied neighbours): the view equals the one
    with every cell traced, and no inside cell is in it."""
    occ = np.zeros((N, N), dtype=bool)
    for r, c, h, w in blocks:
        occ[r:r + h, c:c + w] = True
    r0, c0, fu, fv = pos
    occ[r0, c0] = False
    u, v = c0 + fu, r0 + fv
    cells, _ = visible_cells(occ, FRAME, FRAME.origin_x_m + u * RES, FRAME.origin_y_m + v * RES,
                             half_w_m, range_m)
    got = {tuple(cell) for cell in cells.tolist()}
    assert got == _traced_view(occ, u, v, half_w_m / RES, range_m / RES)
    inside = occ.copy()
    inside[1:-1, 1:-1] &= occ[:-2, 1:-1] & occ[2:, 1:-1] & occ[1:-1, :-2] & occ[1:-1, 2:]
    inside[[0, -1], :] = False
    inside[:, [0, -1]] = False
    assert not any(inside[r, c] for r, c in got)
