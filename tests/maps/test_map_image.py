"""Plain images and HouseExpo floor plans: crop of the 128 padding, obstacle-safe downsampling."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from teamsearch.errors import InputError
from teamsearch.maps import load_image_map, load_map

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"
HOUSES = sorted((DATA / "floorplans" / "houseexpo_png").glob("*.png"))


def test_all_six_houseexpo_plans_are_present() -> None:
    assert len(HOUSES) == 6


def block_any(mask: np.ndarray, f: int) -> np.ndarray:
    """Per f×f block (partial blocks at the far edges included): any True — by reduceat."""
    rows = np.add.reduceat(mask.astype(np.int64), np.arange(0, mask.shape[0], f), axis=0)
    return np.add.reduceat(rows, np.arange(0, mask.shape[1], f), axis=1) > 0


@pytest.mark.parametrize("path", HOUSES[:3], ids=[p.stem[:8] for p in HOUSES[:3]])
def test_houseexpo_crop_and_downsample_keep_every_wall(path: Path) -> None:
    px = np.asarray(Image.open(path))
    keep = np.argwhere(px != 128)
    (r0, c0), (r1, c1) = keep.min(axis=0), keep.max(axis=0) + 1
    crop = px[r0:r1, c0:c1][::-1]  # our row 0 is the image's bottom row

    native = load_image_map(path)  # load_map needs a resolution for any plain image
    assert native.frame.resolution_m == 0.01
    assert native.shape == crop.shape
    np.testing.assert_array_equal(native.occupied_mask, crop == 0)
    np.testing.assert_array_equal(native.free_mask, crop == 255)

    coarse = load_map(path, resolution_m=0.05)
    assert coarse.frame.resolution_m == 0.05
    assert coarse.shape == (-(-crop.shape[0] // 5), -(-crop.shape[1] // 5))
    np.testing.assert_array_equal(coarse.occupied_mask, block_any(crop == 0, 5))
    # A coarse cell is free only when its whole block is free space.
    np.testing.assert_array_equal(coarse.free_mask, ~block_any(crop != 255, 5))


def test_houseexpo_plan_touching_the_canvas_edge_is_cropped_on_rows_only() -> None:
    path = next(p for p in HOUSES if p.name.startswith("4244ce90"))
    m = load_image_map(path, resolution_m=0.1)
    px = np.asarray(Image.open(path))
    rows = np.flatnonzero((px != 128).any(axis=1))
    assert m.shape == (-(-(rows[-1] + 1 - rows[0]) // 10), -(-px.shape[1] // 10))


def test_plain_image_uses_the_caller_resolution(tmp_path: Path) -> None:
    p = tmp_path / "plain.png"
    # HouseExpo's values but no padded canvas side: a plain image, pixel = resolution_m.
    Image.fromarray(np.array([[255, 0], [128, 255]], np.uint8)).save(p)
    m = load_map(p, resolution_m=0.5)
    assert m.frame.resolution_m == 0.5 and m.shape == (2, 2)
    assert m.occupancy.tolist() == [[-1, 0], [0, 100]]


def test_grey_image_that_is_not_houseexpo(tmp_path: Path) -> None:
    p = tmp_path / "plain.pgm"
    Image.fromarray(np.array([[250, 250, 10, 205, 250, 250]], np.uint8)).save(p)
    m = load_map(p, resolution_m=0.2)
    assert m.frame.resolution_m == 0.2 and m.occupancy.tolist() == [[0, 0, 100, -1, 0, 0]]
    coarse = load_image_map(p, resolution_m=0.4, pixel_size_m=0.2)
    assert coarse.frame.resolution_m == 0.4 and coarse.occupancy.tolist() == [[0, 100, 0]]
    with pytest.raises(InputError, match="resolution_m"):
        load_image_map(p)  # a plain image needs its pixel size
    with pytest.raises(InputError, match="whole multiple"):
        load_image_map(p, resolution_m=0.3, pixel_size_m=0.2)


def test_jpeg_is_read(tmp_path: Path) -> None:
    p = tmp_path / "plan.jpg"
    a = np.full((20, 30), 255, np.uint8)
    a[5:15, 10:12] = 0
    Image.fromarray(a).save(p, quality=95)
    m = load_map(p, resolution_m=0.1)
    assert m.shape == (20, 30)
    assert m.occupied_mask[5:15, 10:12].all() and m.free_mask[:, :5].all()
