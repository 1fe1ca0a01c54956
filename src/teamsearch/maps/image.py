"""Plain images (PNG/PGM/JPG, no YAML) as maps, including HouseExpo floor plans.

Pixels are read with the ``map_server`` trinary rule and its usual thresholds
(``p = 1 - v/255``; ``p > 0.65`` occupied, ``p < 0.196`` free, else unknown), so white is
free, black is occupied and mid-grey unknown. The image's bottom-left pixel is cell (0, 0) at
world (0, 0).

HouseExpo renders (Li et al., "HouseExpo: A Large-scale 2D Indoor Layout Dataset", IROS 2020)
are grey images of exactly the values 0 (walls and outside), 128 (canvas padding) and 255
(free) at 0.01 m per pixel. They are recognised by that value set and a canvas side that is
all padding (:func:`is_houseexpo`); the padding is cropped to
the bounding box of the non-128 pixels and the native pixel size defaults to 0.01 m, so
``load_image_map(png, resolution_m=0.05)`` downsamples 5 × 5 blocks, obstacle first
(:func:`teamsearch.maps.ops.downsample`): a wall never becomes free.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from teamsearch.errors import InputError
from teamsearch.geometry.frame import Frame
from teamsearch.maps.grid import OccupancyMap
from teamsearch.maps.ops import downsample_to, known_bounds
from teamsearch.maps.ros_yaml import (
    SAVE_FREE_THRESH,
    SAVE_OCCUPIED_THRESH,
    check_has_free_cell,
    decode_occupancy,
    open_image,
)

HOUSEEXPO_PIXEL_M: float = 0.01
"""Native pixel size of HouseExpo renders, metres."""
HOUSEEXPO_PADDING: int = 128
"""Grey level of HouseExpo canvas padding."""


def is_houseexpo(pixels: NDArray[np.uint8]) -> bool:
    """Whether a grey image looks like a HouseExpo render: its values are a subset of
    {0, 128, 255} and at least one whole side of the canvas is 128 padding.

    >>> is_houseexpo(np.array([[128, 128], [255, 0]], np.uint8))
    True
    >>> is_houseexpo(np.array([[255, 0], [128, 255]], np.uint8))  # no padded side
    False
    """
    counts = np.bincount(pixels.ravel(), minlength=256)
    others = counts.sum() - counts[0] - counts[HOUSEEXPO_PADDING] - counts[255]
    if others != 0:
        return False
    sides = (pixels[0], pixels[-1], pixels[:, 0], pixels[:, -1])
    return any(bool(np.all(side == HOUSEEXPO_PADDING)) for side in sides)


def load_image_map(
    path: str | Path,
    *,
    resolution_m: float | None = None,
    pixel_size_m: float | None = None,
    negate: bool = False,
) -> OccupancyMap:
    """Read a plain image as a map, cropping and downsampling HouseExpo renders.

    Args:
        path: PNG, PGM, JPG or any image pillow reads.
        resolution_m: cell side of the result, metres. For a plain image without
            ``pixel_size_m`` this is the pixel size (required). For HouseExpo, default 0.01.
        pixel_size_m: the image's own pixel size, metres (HouseExpo: 0.01 unless given).
            When ``resolution_m`` is a coarser whole multiple the map is downsampled.
        negate: black is free, white occupied.

    Returns:
        The map with origin (0, 0) at the lower-left corner of the (cropped) image.

    Raises:
        InputError: unreadable or zero-size image, missing or bad ``resolution_m``
            (≤ 0, or not a whole multiple of the pixel size), or no free cell.

    >>> import tempfile, os
    >>> from PIL import Image
    >>> d = tempfile.mkdtemp(); p = os.path.join(d, "h.png")
    >>> a = np.full((6, 8), 128, np.uint8); a[1:5, 2:4] = 255; a[1:5, 4:6] = 0; a[4, 2] = 0
    >>> Image.fromarray(a).save(p)
    >>> load_image_map(p, resolution_m=0.02).occupancy.tolist()
    [[100, 100], [0, 100]]
    >>> load_image_map(p).shape
    (4, 4)
    """
    src = str(path)
    for key, value in (("resolution_m", resolution_m), ("pixel_size_m", pixel_size_m)):
        if value is not None and (not math.isfinite(value) or value <= 0):
            raise InputError(src, f"must be finite and > 0, got {value}", key=key)
    img = open_image(Path(path), source=src)
    occ = decode_occupancy(
        img,
        mode="trinary",
        negate=negate,
        occupied_thresh=SAVE_OCCUPIED_THRESH,
        free_thresh=SAVE_FREE_THRESH,
    )
    houseexpo = img.mode == "L" and is_houseexpo(np.asarray(img, dtype=np.uint8))
    if houseexpo:
        box = known_bounds(np.asarray(img, dtype=np.uint8) != HOUSEEXPO_PADDING)
        if box is None:
            raise InputError(src, "image is all canvas padding (grey 128): no map in it")
        r0, c0, nr, nc = box
        occ = occ[r0 : r0 + nr, c0 : c0 + nc]
        if pixel_size_m is None:
            pixel_size_m = HOUSEEXPO_PIXEL_M
    if pixel_size_m is None:
        if resolution_m is None:
            raise InputError(
                src, "a plain image needs resolution_m, its metres per pixel", key="resolution_m"
            )
        pixel_size_m = resolution_m
    rows, cols = occ.shape
    grid = OccupancyMap(Frame(0.0, 0.0, pixel_size_m, rows, cols), np.flipud(occ), source=src)
    if resolution_m is not None:
        try:
            grid = downsample_to(grid, resolution_m)
        except ValueError as exc:
            raise InputError(src, str(exc), key="resolution_m") from exc
    check_has_free_cell(grid, src)
    return grid
