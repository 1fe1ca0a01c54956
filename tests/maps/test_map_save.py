"""save_map: exact round trips (trinary, scale, raw), map_saver pixel values, atomic writes."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from PIL import Image

from teamsearch.geometry import Frame
from teamsearch.maps import OccupancyMap, load_map, save_map

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"


@st.composite
def maps(draw: st.DrawFn, elements: st.SearchStrategy[int]) -> OccupancyMap:
    shape = draw(st.tuples(st.integers(1, 20), st.integers(1, 20)))
    occ = draw(arrays(np.int8, shape, elements=elements))
    occ.flat[draw(st.integers(0, occ.size - 1))] = 0  # a loadable map has a free cell
    res = draw(st.floats(1e-3, 5.0, allow_nan=False))
    x0 = draw(st.floats(-1e3, 1e3, allow_nan=False))
    y0 = draw(st.floats(-1e3, 1e3, allow_nan=False))
    return OccupancyMap(Frame(x0, y0, res, *shape), occ)


@settings(max_examples=60, deadline=None)
@given(maps(st.sampled_from([-1, 0, 100])))
def test_trinary_round_trip_is_exact(m: OccupancyMap) -> None:
    with tempfile.TemporaryDirectory() as d:
        image = save_map(m, Path(d) / "m.yaml")
        assert image.suffix == ".pgm"
        back = load_map(Path(d) / "m.yaml")
        assert back.frame == m.frame  # origin and resolution bit for bit
        np.testing.assert_array_equal(back.occupancy, m.occupancy)
        assert sorted(os.listdir(d)) == ["m.pgm", "m.yaml"]  # no temporary file left


@settings(max_examples=60, deadline=None)
@given(maps(st.integers(-1, 100)), st.sampled_from([None, "scale", "raw"]))
def test_scale_and_raw_round_trips_are_exact(m: OccupancyMap, mode: str | None) -> None:
    with tempfile.TemporaryDirectory() as d:
        save_map(m, Path(d) / "m.yaml", mode=mode)  # type: ignore[arg-type]
        back = load_map(Path(d) / "m.yaml")
        assert back == m


def test_map_saver_pixel_values_and_yaml(tmp_path: Path) -> None:
    occ = np.array([[0, 100, -1], [100, 0, 0]], np.int8)
    m = OccupancyMap(Frame(-3.5, 0.25, 0.05, 2, 3), occ)
    save_map(m, tmp_path / "out.yaml")
    px = np.asarray(Image.open(tmp_path / "out.pgm"))
    assert px.tolist() == [[0, 254, 254], [254, 0, 205]]  # image row 0 = our top row
    doc = yaml.safe_load((tmp_path / "out.yaml").read_text())
    assert doc == {
        "image": "out.pgm",
        "mode": "trinary",
        "resolution": 0.05,
        "origin": [-3.5, 0.25, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }


@pytest.mark.parametrize("name", ["lse_arena/lse_arena.yaml", "nav2_bringup/tb3_sandbox.yaml"])
def test_real_maps_round_trip(tmp_path: Path, name: str) -> None:
    m = load_map(DATA / "rosmaps" / name)
    save_map(m, tmp_path / "copy.yaml")
    assert load_map(tmp_path / "copy.yaml") == m


def test_failed_save_keeps_the_old_files(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    first = OccupancyMap(Frame(0, 0, 1.0, 1, 2), np.array([[0, 100]], np.int8))
    save_map(first, tmp_path / "m.yaml")
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}

    def broken_replace(src: str, dst: str) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken_replace)
    second = OccupancyMap(Frame(0, 0, 1.0, 1, 2), np.array([[100, 0]], np.int8))
    with pytest.raises(OSError, match="disk full"):
        save_map(second, tmp_path / "m.yaml")
    after = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    assert after == before  # old files intact, no temporary files left behind


def test_forced_trinary_thresholds_scale_values_at_50(tmp_path: Path) -> None:
    m = OccupancyMap(Frame(0, 0, 1.0, 1, 5), np.array([[-1, 0, 49, 50, 100]], np.int8))
    save_map(m, tmp_path / "t.yaml", mode="trinary")
    assert load_map(tmp_path / "t.yaml").occupancy.tolist() == [[-1, 0, 0, 100, 100]]
    with pytest.raises(ValueError, match=r"\.yaml or \.yml"):
        save_map(m, tmp_path / "t.pgm")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.pgm", "t.yaml"]
