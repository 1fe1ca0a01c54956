"""ROS map_server YAML + image: the six real maps, every mode and field, the row flip."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from teamsearch.maps import OccupancyMap, load_map, load_ros_map, read_ros_metadata

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"
ROSMAPS = DATA / "rosmaps"

# ../shared/data/README.md: size (width x height) px, m/px, free / occupied / unknown.
TABLE = [
    ("nav2_bringup/depot.yaml", (604, 307), 0.05, (179481, 5947, 0)),
    ("nav2_bringup/warehouse.yaml", (1006, 1674), 0.03, (1422292, 30951, 230801)),
    ("nav2_bringup/tb3_sandbox.yaml", (384, 384), 0.05, (7903, 870, 138683)),
    ("turtlebot3_world/map.yaml", (384, 384), 0.05, (7939, 795, 138722)),
    ("willow_garage/willow-2010-02-18-0.10.yaml", (566, 608), 0.10, (109207, 544, 234377)),
    ("lse_arena/lse_arena.yaml", (80, 60), 0.05, (4455, 345, 0)),
]


def counts(m: OccupancyMap) -> tuple[int, int, int]:
    return int(m.free_mask.sum()), int(m.occupied_mask.sum()), int(m.unknown_mask.sum())


@pytest.mark.parametrize(("name", "size", "res", "expected"), TABLE, ids=[t[0] for t in TABLE])
def test_real_map_counts_match_the_readme_exactly(
    name: str, size: tuple[int, int], res: float, expected: tuple[int, int, int]
) -> None:
    m = load_map(ROSMAPS / name)
    assert (m.frame.cols, m.frame.rows) == size
    assert m.frame.resolution_m == res
    assert counts(m) == expected
    assert m.source.endswith(name)


def test_origin_is_the_lower_left_pixel_and_rows_are_flipped() -> None:
    yaml_path = ROSMAPS / "nav2_bringup" / "tb3_sandbox.yaml"
    m = load_ros_map(yaml_path)
    assert (m.frame.origin_x_m, m.frame.origin_y_m) == (-10.0, -10.0)
    # Independent decoding with the README's rule p = (255 - v) / 255, image row 0 = top.
    v = np.asarray(Image.open(yaml_path.with_suffix(".pgm")), dtype=np.float64)
    p = (255.0 - v) / 255.0
    expected = np.where(p > 0.65, 100, np.where(p < 0.196, 0, -1))
    np.testing.assert_array_equal(m.occupancy, expected[::-1])
    # The world point of image pixel (row i from top, col j) maps to cell (H-1-i, j).
    i, j = np.argwhere(expected == 100)[0]
    x = -10.0 + (j + 0.5) * 0.05
    y = -10.0 + (v.shape[0] - 1 - i + 0.5) * 0.05
    r, c = m.frame.point_to_cell(x, y)
    assert m.occupancy[r, c] == 100


def write_map(
    folder: Path, pixels: np.ndarray, mode: str | None, image: str = "m.png", **keys: object
) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / image).parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(pixels).save(folder / image)
    lines = [f"image: {image}", "resolution: 0.5", "origin: [1.5, -2.0, 0.0]"]
    if mode is not None:
        lines.append(f"mode: {mode}")
    lines += [f"{k}: {v}" for k, v in keys.items()]
    path = folder / "m.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_trinary_defaults_and_frame(tmp_path: Path) -> None:
    px = np.array([[254, 0, 205], [255, 100, 200]], np.uint8)
    m = load_ros_map(write_map(tmp_path, px, None))
    # p = 1 - v/255: 254 → 0.004 free, 0 → 1 occupied, 205 → 0.196 unknown (not < 0.196),
    # 255 → 0 free, 100 → 0.608 unknown, 200 → 0.216 unknown; image row 0 becomes our row 1.
    assert m.occupancy.tolist() == [[0, -1, -1], [0, 100, -1]]
    assert (m.frame.origin_x_m, m.frame.origin_y_m, m.frame.resolution_m) == (1.5, -2.0, 0.5)


def test_negate_swaps_black_and_white(tmp_path: Path) -> None:
    px = np.array([[254, 0, 128]], np.uint8)
    m = load_ros_map(write_map(tmp_path, px, "trinary", negate=1))
    assert m.occupancy.tolist() == [[100, 0, -1]]


def test_scale_mode_values_and_transparency(tmp_path: Path) -> None:
    grey = np.array([[255, 0, 153, 153]], np.uint8)
    alpha = np.array([[255, 255, 255, 0]], np.uint8)
    px = np.stack([grey, alpha], axis=2)
    m = load_ros_map(write_map(tmp_path, px, "scale", occupied_thresh=0.8, free_thresh=0.2))
    # 153 → p = 0.4 → rint((0.4 - 0.2) / 0.6 · 100) = rint(33.3) = 33; transparent → unknown.
    assert m.occupancy.tolist() == [[0, 100, 33, -1]]


def test_raw_mode_keeps_values_0_to_100(tmp_path: Path) -> None:
    px = np.array([[0, 37, 100, 101, 255]], np.uint8)
    m = load_ros_map(write_map(tmp_path, px, "raw"))
    assert m.occupancy.tolist() == [[0, 37, 100, -1, -1]]


def test_colour_and_alpha_average_as_nav2(tmp_path: Path) -> None:
    rgb = np.array([[[255, 0, 0], [255, 255, 0], [254, 254, 254]]], np.uint8)
    m = load_ros_map(write_map(tmp_path / "rgb", rgb, None))
    # means 85 (p 0.667 occupied), 170 (p 0.333 unknown), 254 (free)
    assert m.occupancy.tolist() == [[100, -1, 0]]
    rgba = np.array([[[254, 254, 254, 255], [254, 254, 254, 0]]], np.uint8)
    m = load_ros_map(write_map(tmp_path / "rgba", rgba, "trinary"))
    # trinary averages alpha in: (3·254 + 0) / 4 = 190.5 → p 0.253 → unknown
    assert m.occupancy.tolist() == [[0, -1]]


def test_image_path_is_relative_to_the_yaml(tmp_path: Path) -> None:
    px = np.array([[254, 0]], np.uint8)
    path = write_map(tmp_path / "maps", px, None, image="img/deep.pgm")
    meta = read_ros_metadata(path)
    assert meta.image_path == tmp_path / "maps" / "img" / "deep.pgm"
    assert load_map(path).occupancy.tolist() == [[0, 100]]
    absolute = tmp_path / "abs.yaml"
    absolute.write_text(f"image: {meta.image_path}\nresolution: 1.0\norigin: [0, 0, 0]\n")
    assert load_map(absolute).occupancy.tolist() == [[0, 100]]


def test_load_map_downsamples_a_ros_map_to_a_coarser_multiple() -> None:
    fine = load_map(ROSMAPS / "lse_arena" / "lse_arena.yaml")
    coarse = load_map(ROSMAPS / "lse_arena" / "lse_arena.yaml", resolution_m=0.1)
    assert coarse.shape == (30, 40) and coarse.frame.resolution_m == 0.1
    blocks = fine.occupied_mask.reshape(30, 2, 40, 2).any(axis=(1, 3))
    np.testing.assert_array_equal(coarse.occupied_mask, blocks)


def test_sixteen_bit_grey_and_integer_yaml_numbers(tmp_path: Path) -> None:
    px = np.array([[65535, 0, 32768]], np.uint16)
    Image.fromarray(px).save(tmp_path / "deep.png")
    assert Image.open(tmp_path / "deep.png").mode.startswith("I")
    (tmp_path / "deep.yaml").write_text(
        "image: deep.png\nresolution: 1\norigin: [2, 3, 0]\nnegate: false\n"
    )
    m = load_map(tmp_path / "deep.yaml")
    # shade = v / 65535: 1 → free, 0 → occupied, 0.5 → p 0.5 unknown
    assert m.occupancy.tolist() == [[0, 100, -1]]
    assert (m.frame.resolution_m, m.frame.origin_x_m, m.frame.origin_y_m) == (1.0, 2.0, 3.0)
