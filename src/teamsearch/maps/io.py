"""One entry point for every map format: :func:`load_map`, and :func:`save_map`.

Dispatch, by the path:

* ``builtin:<name>`` — an embedded world (:mod:`teamsearch.maps.builtin`);
* ``.yaml`` / ``.yml`` — a ROS ``map_server`` YAML when it has an ``image`` key
  (:mod:`teamsearch.maps.ros_yaml`), else a scenario-world YAML (:mod:`teamsearch.maps.world`);
* ``.map`` — a Moving AI grid (:mod:`teamsearch.maps.movingai`);
* any other suffix pillow decodes (``.png``, ``.pgm``, ``.jpg``, …) — a plain image
  (:mod:`teamsearch.maps.image`), HouseExpo padding cropped. Every plain image needs
  ``resolution_m``: a HouseExpo render is no exception (its 0.01 m pixels make a
  multi-million-cell grid nobody asked for; :func:`~teamsearch.maps.image.load_image_map`
  still reads one at its native pixel size).
"""

from __future__ import annotations

import math
from pathlib import Path

from teamsearch.errors import InputError
from teamsearch.fileio import read_yaml_mapping
from teamsearch.maps.builtin import BUILTIN_PREFIX, builtin_map
from teamsearch.maps.grid import OccupancyMap
from teamsearch.maps.image import load_image_map
from teamsearch.maps.movingai import load_movingai_map
from teamsearch.maps.ops import downsample_to
from teamsearch.maps.ros_yaml import load_ros_map, save_map
from teamsearch.maps.world import load_world_map

__all__ = ["load_map", "save_map"]

YAML_SUFFIXES = (".yaml", ".yml")
PLAIN_IMAGE_NEEDS_RESOLUTION = (
    "a plain image needs a resolution, its metres per cell (--resolution on the command line); "
    "a HouseExpo render has 0.01 m pixels: --resolution 0.1 downsamples it to 10 cm cells"
)
"""Why :func:`load_map` refuses a plain image without ``resolution_m`` (ROS PGM or HouseExpo
PNG alike)."""


def load_map(path: str | Path, *, resolution_m: float | None = None) -> OccupancyMap:
    """Read a map from any supported format (module docstring).

    Args:
        path: a file, or ``builtin:<name>``.
        resolution_m: cell side of the result in metres. Scenario worlds and built-ins are
            rasterised at it (default: the file's ``resolution_m``); Moving AI cells get it
            (default 1.0); plain images need it (HouseExpo: default 0.01 and coarser whole
            multiples downsample); a ROS map is downsampled to it when it is a whole
            multiple of the YAML's ``resolution`` (default: that resolution). Plain images
            need it, HouseExpo renders included (their pixels are 0.01 m: 0.1 is a cell
            robots plan on quickly).

    Returns:
        An :class:`OccupancyMap` (``-1`` unknown, ``0`` free, ``100`` occupied, ``1..99``
        scale values) with at least one free cell.

    Raises:
        InputError: anything wrong with the file, naming the file, the key and the reason.

    >>> load_map("builtin:paper-25m").shape
    (100, 100)
    """
    text = str(path)
    if resolution_m is not None and (not math.isfinite(resolution_m) or resolution_m <= 0):
        raise InputError(text, f"must be finite and > 0, got {resolution_m}", key="resolution_m")
    if text.startswith(BUILTIN_PREFIX):
        return builtin_map(text[len(BUILTIN_PREFIX) :], resolution_m=resolution_m)
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix in YAML_SUFFIXES:
        if "image" in read_yaml_mapping(p):
            return _at_resolution(load_ros_map(p), resolution_m, text)
        return load_world_map(p, resolution_m=resolution_m)
    if suffix == ".map":
        return load_movingai_map(p, resolution_m=resolution_m)
    if resolution_m is None:
        raise InputError(text, PLAIN_IMAGE_NEEDS_RESOLUTION, key="resolution_m")
    return load_image_map(p, resolution_m=resolution_m)


def _at_resolution(grid: OccupancyMap, resolution_m: float | None, source: str) -> OccupancyMap:
    if resolution_m is None:
        return grid
    try:
        return downsample_to(grid, resolution_m)
    except ValueError as exc:
        raise InputError(source, str(exc), key="resolution_m") from exc
