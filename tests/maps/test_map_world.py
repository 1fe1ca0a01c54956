"""Scenario-world YAML rasterisation and the built-in worlds."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from teamsearch.errors import InputError
from teamsearch.maps import (
    Rect,
    builtin_map,
    builtin_world_names,
    builtin_world_spec,
    inflate,
    load_map,
    rasterize_world,
)

WORLD = """\
name: two-rooms
resolution_m: 0.5
boundary: {x_min_m: -1.0, y_min_m: 2.0, x_max_m: 3.0, y_max_m: 4.0}
obstacles:
  - {x_min_m: 0.0, y_min_m: 2.0, x_max_m: 0.5, y_max_m: 3.0}
  - {x_min_m: 2.9, y_min_m: 3.9, x_max_m: 5.0, y_max_m: 9.0}   # thin, sticks out
"""


def test_world_yaml_rasterised_by_hand(tmp_path: Path) -> None:
    p = tmp_path / "w.yaml"
    p.write_text(WORLD)
    m = load_map(p)
    assert m.frame.shape == (4, 8) and (m.frame.origin_x_m, m.frame.origin_y_m) == (-1.0, 2.0)
    expected = np.zeros((4, 8), np.int8)
    expected[0:2, 2] = 100  # x 0..0.5 is col 2; y 2..3 rows 0-1
    expected[3, 7] = 100  # the thin corner overlaps only the last cell, clipped to the map
    np.testing.assert_array_equal(m.occupancy, expected)
    assert load_map(p, resolution_m=0.25).shape == (8, 16)


def test_decimal_edges_snap_to_cell_boundaries() -> None:
    b = Rect(x_min_m=0.0, y_min_m=0.0, x_max_m=1.0, y_max_m=0.3)
    # 0.3 / 0.1 = 2.9999999999999996 in floating point: still the edge of cell 3.
    m = rasterize_world(b, [Rect(x_min_m=0.3, y_min_m=0.0, x_max_m=0.6, y_max_m=0.1)], 0.1)
    assert m.shape == (3, 10)
    assert np.flatnonzero(m.occupied_mask[0]).tolist() == [3, 4, 5]
    assert not m.occupied_mask[1:].any()


@settings(max_examples=100, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(0, 9.9), st.floats(0, 9.9), st.floats(0.01, 3), st.floats(0.01, 3)),
        max_size=6,
    ),
    st.sampled_from([0.1, 0.25, 0.5, 1.0]),
)
def test_every_obstacle_point_lies_in_an_occupied_cell(
    rects: list[tuple[float, float, float, float]], res: float
) -> None:
    b = Rect(x_min_m=0.0, y_min_m=0.0, x_max_m=10.0, y_max_m=10.0)
    obstacles = [Rect(x_min_m=x, y_min_m=y, x_max_m=x + w, y_max_m=y + h) for x, y, w, h in rects]
    m = rasterize_world(b, obstacles, res)
    for o in obstacles:
        xs = np.linspace(o.x_min_m, min(o.x_max_m, 10.0), 7)[:-1] + 1e-6
        ys = np.linspace(o.y_min_m, min(o.y_max_m, 10.0), 7)[:-1] + 1e-6
        pts = np.array([(x, y) for x in xs for y in ys])
        cells, inside = m.frame.world_to_cell_masked(pts)
        assert m.occupied_mask[cells[inside, 0], cells[inside, 1]].all()
    # ... and a cell whose centre is over a cell away from every obstacle is free.
    xc, yc = m.frame.cell_centers()
    far = np.ones(m.shape, bool)
    for o in obstacles:
        far &= ~(
            (xc > o.x_min_m - res)
            & (xc < o.x_max_m + res)
            & (yc > o.y_min_m - res)
            & (yc < o.y_max_m + res)
        )
    assert m.free_mask[far].all()


def test_builtin_world_names_and_sizes() -> None:
    assert builtin_world_names() == ("apartment-20x10", "paper-13m", "paper-25m", "paper-35m")
    sizes = {
        "paper-13m": ((52, 52), 0.25),
        "paper-25m": ((100, 100), 0.25),
        "paper-35m": ((140, 140), 0.25),
        "apartment-20x10": ((100, 200), 0.1),
    }
    for name, (shape, res) in sizes.items():
        m = builtin_map(name)
        assert m.shape == shape and m.frame.resolution_m == res
        assert m.frame.origin_x_m == 0.0 and m.frame.origin_y_m == 0.0
        assert load_map(f"builtin:{name}") == m
        assert builtin_world_spec(name).name == name
        assert 0 < m.occupied_mask.mean() < 0.3


@pytest.mark.parametrize("name", ["apartment-20x10", "paper-13m", "paper-25m", "paper-35m"])
def test_builtin_free_space_is_one_region_after_inflation(name: str) -> None:
    inflated = inflate(builtin_map(name), 0.25)
    # 8-connected moves without corner cutting reach exactly the 4-connected component (a
    # diagonal step needs both orthogonal neighbours free), so label 4-connected.
    _, n = ndimage.label(inflated.passable())
    assert n == 1


def test_apartment_doors_are_at_least_one_metre() -> None:
    spec = builtin_world_spec("apartment-20x10")
    wall = sorted(
        (o.x_min_m, o.x_max_m) for o in spec.obstacles if (o.y_min_m, o.y_max_m) == (2.0, 2.15)
    )
    gaps = [b[0] - a[1] for a, b in itertools.pairwise(wall)]
    assert len(gaps) == 3 and min(gaps) >= 1.0


def test_builtin_resolution_override_and_errors() -> None:
    assert builtin_map("paper-13m", resolution_m=0.5).shape == (26, 26)
    with pytest.raises(InputError, match="whole number"):
        builtin_map("paper-13m", resolution_m=0.3)
    with pytest.raises(InputError) as err:
        load_map("builtin:nowhere")
    assert "builtin:nowhere" in str(err.value) and "paper-13m" in str(err.value)


def test_empty_obstacles_entry_means_none(tmp_path: Path) -> None:
    p = tmp_path / "open.yaml"
    p.write_text("boundary: {x_min_m: 0, y_min_m: 0, x_max_m: 2, y_max_m: 1}\nobstacles:\n")
    m = load_map(p)
    assert m.shape == (4, 8) and m.free_mask.all()  # default resolution 0.25 m
