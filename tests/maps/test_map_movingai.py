"""Moving AI .map files: the five benchmark maps, orientation, CRLF, coordinate helpers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from teamsearch.errors import InputError
from teamsearch.maps import (
    cell_to_movingai,
    load_map,
    load_movingai_grid,
    load_movingai_map,
    load_movingai_scenarios,
    movingai_to_cell,
)

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"
MAPS = [
    "dao/arena2.map",
    "maze/maze512-1-0.map",
    "random/random512-10-0.map",
    "room/8room_000.map",
    "street/Berlin_0_512.map",
]


def direct_count(path: Path) -> tuple[int, int, int]:
    """(height, width, passable) straight from the text, independently of the reader."""
    lines = path.read_text().splitlines()
    height = int(lines[1].split()[1])
    width = int(lines[2].split()[1])
    body = "".join(lines[4 : 4 + height])
    return height, width, sum(body.count(ch) for ch in ".GS")


@pytest.mark.parametrize("name", MAPS)
def test_benchmark_maps_dimensions_and_passable_counts(name: str) -> None:
    path = DATA / "movingai" / name
    height, width, n_passable = direct_count(path)
    grid = load_movingai_grid(path)
    assert grid.shape == (height, width)
    assert int(grid.sum()) == n_passable
    m = load_map(path)
    assert m.shape == (height, width) and m.frame.resolution_m == 1.0
    # The OccupancyMap is the file flipped: our row 0 is the file's last line.
    np.testing.assert_array_equal(m.passable(), grid[::-1])
    # The .scen reader against numpy's own parse; every start and goal passable, both orders.
    scen_path = path.with_suffix(".map.scen")
    table = np.loadtxt(scen_path, skiprows=1, usecols=(4, 5, 6, 7, 8), delimiter="\t", ndmin=2)
    scen = load_movingai_scenarios(scen_path)
    assert len(scen) == len(table) and (scen.width, scen.height) == (width, height)
    assert scen.map_name.endswith(path.name)
    np.testing.assert_array_equal(np.hstack([scen.start_xy, scen.goal_xy]), table[:, :4])
    np.testing.assert_array_equal(scen.optimal_length, table[:, 4])
    for xy, cells in ((scen.start_xy, scen.start_cells()), (scen.goal_xy, scen.goal_cells())):
        assert grid[xy[:, 1], xy[:, 0]].all()
        assert m.passable()[cells[:, 0], cells[:, 1]].all()


def test_berlin_has_crlf_and_no_final_newline() -> None:
    raw = (DATA / "movingai" / "street" / "Berlin_0_512.map").read_bytes()
    assert b"\r\n" in raw and not raw.endswith(b"\n")  # the case the reader must tolerate


def test_small_map_by_hand(tmp_path: Path) -> None:
    p = tmp_path / "t.map"
    p.write_bytes(b"type octile\r\nheight 3\r\nwidth 4\r\nmap\r\n.@GS\r\nOTW.\r\n....")
    grid = load_movingai_grid(p)
    assert grid.tolist() == [
        [True, False, True, True],
        [False, False, False, True],
        [True, True, True, True],
    ]
    m = load_movingai_map(p, resolution_m=0.5)
    assert m.frame.resolution_m == 0.5 and m.frame.extent == (0.0, 2.0, 0.0, 1.5)
    # Moving AI (x=1, y=0) is '@' in the top line: our cell (2, 1), world centre (0.75, 1.25).
    r, c = movingai_to_cell(1, 0, 3)[0]
    assert (r, c) == (2, 1) and m.occupancy[r, c] == 100
    assert m.frame.point_to_cell(0.75, 1.25) == (2, 1)


@given(st.integers(1, 600), st.data())
def test_coordinate_helpers_are_inverse(height: int, data: st.DataObject) -> None:
    ys = data.draw(st.lists(st.integers(0, height - 1), min_size=1, max_size=10))
    xs = data.draw(st.lists(st.integers(0, 600), min_size=len(ys), max_size=len(ys)))
    cells = movingai_to_cell(xs, ys, height)
    assert (cells[:, 0] >= 0).all() and (cells[:, 0] < height).all()
    np.testing.assert_array_equal(cell_to_movingai(cells, height), np.stack([xs, ys], axis=1))


def test_coordinate_helpers_reject_points_off_the_map() -> None:
    with pytest.raises(ValueError):
        movingai_to_cell(0, 5, height=5)
    with pytest.raises(ValueError):
        cell_to_movingai([[-1, 0]], height=5)


@pytest.mark.parametrize(
    ("text", "key_or_reason"),
    [
        (b"type octile\nheight 2\nwidth 2\nmap\n..\n", "height"),
        (b"type octile\nheight 2\nwidth 3\nmap\n..\n..\n", "width"),
        (b"type octile\nheight 1\nwidth 2\nmap\n.x\n", "unknown map character"),
        (b"type octile\nheight two\nwidth 2\nmap\n..\n", "height"),
        (b"type octile\nwidth 2\nmap\n..\n", "height"),
        (b"type octile\nheight 1\nwidth 2\n..\n", "expected 'type', 'height', 'width' or 'map'"),
        (b"type octile\nheight 1\nwidth 2\n", "no 'map' line"),
        (b"type octile\nheight 1\nwidth 2\nmap\n@@\n", "no free cell"),
    ],
)
def test_malformed_maps_raise_input_error(tmp_path: Path, text: bytes, key_or_reason: str) -> None:
    p = tmp_path / "bad.map"
    p.write_bytes(text)
    with pytest.raises(InputError) as err:
        load_map(p)
    assert str(p) in str(err.value) and key_or_reason in str(err.value)
    assert sorted(tmp_path.iterdir()) == [p]


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("", "version 1"),
        ("version 2\n0\ta.map\t2\t2\t0\t0\t1\t1\t1.4\n", "version 1"),
        ("version 1\n", "no problems"),
        ("version 1\n0\ta.map\t2\t2\t0\t0\t1\n", "line 2 has 7 fields"),
        ("version 1\n0\ta.map\t2\t2\t0\t0\t1\tone\t1.4\n", "not a number"),
        (
            "version 1\n0\ta.map\t2\t2\t0\t0\t1\t1\t1.4\n\n0\ta.map\t2\t2\t0\t2\t1\t1\t1\n",
            "line 4: start or goal outside the 2x2 map",
        ),
        ("version 1\n0\ta.map\t2\t2\t0\t0\t1\t1\t1.4\n0\tb.map\t2\t2\t0\t0\t1\t1\t1.4\n", "2 maps"),
    ],
)
def test_malformed_scenarios_raise_input_error(tmp_path: Path, text: str, reason: str) -> None:
    p = tmp_path / "bad.map.scen"
    p.write_text(text)
    with pytest.raises(InputError) as err:
        load_movingai_scenarios(p)
    assert str(p) in str(err.value) and reason in str(err.value)
