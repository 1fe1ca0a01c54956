"""The scenario-world YAML: a rectangular boundary with axis-aligned rectangular obstacles.

The paper's simulations (Kim, Gupta & Sentis, Sec. IV-A) search rectangular areas with
rectangular static obstacles. A world file says that in metres::

    name: corridor            # optional
    description: two rooms    # optional
    resolution_m: 0.25
    boundary: {x_min_m: 0, y_min_m: 0, x_max_m: 13, y_max_m: 13}
    obstacles:
      - {x_min_m: 4, y_min_m: 0, x_max_m: 4.5, y_max_m: 6}

Rasterisation: the frame IS the boundary (cells outside it do not exist; the border is free
unless an obstacle covers it). Cell ``(r, c)`` covers ``[x0 + c·res, x0 + (c+1)·res) ×
[y0 + r·res, y0 + (r+1)·res)``; it is occupied when it overlaps an obstacle with positive
area, so an obstacle thinner than a cell still blocks one cell and no obstacle is lost.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from teamsearch.errors import InputError
from teamsearch.fileio import read_yaml_mapping
from teamsearch.geometry.frame import Frame
from teamsearch.maps.grid import FREE, OCCUPIED, OccupancyMap
from teamsearch.validation import input_error_from_validation

_EPS_CELLS = 1e-9
"""Tolerance, in cells, for an edge that should fall on a cell boundary (0.3 / 0.1 ≠ 3)."""


class Rect(BaseModel):
    """An axis-aligned rectangle in metres, ``x_min_m < x_max_m`` and ``y_min_m < y_max_m``."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)

    x_min_m: float = Field(allow_inf_nan=False)
    y_min_m: float = Field(allow_inf_nan=False)
    x_max_m: float = Field(allow_inf_nan=False)
    y_max_m: float = Field(allow_inf_nan=False)

    @model_validator(mode="after")
    def _ordered(self) -> Rect:
        if not self.x_max_m > self.x_min_m:
            raise ValueError(f"x_max_m ({self.x_max_m}) must be > x_min_m ({self.x_min_m})")
        if not self.y_max_m > self.y_min_m:
            raise ValueError(f"y_max_m ({self.y_max_m}) must be > y_min_m ({self.y_min_m})")
        return self

    @property
    def width_m(self) -> float:
        """Extent along x, metres."""
        return self.x_max_m - self.x_min_m

    @property
    def height_m(self) -> float:
        """Extent along y, metres."""
        return self.y_max_m - self.y_min_m


class WorldSpec(BaseModel):
    """A scenario world: boundary, obstacles and the default resolution (all metres).

    Attributes:
        boundary: the searched area; it becomes the map's frame.
        obstacles: rectangles; they may overlap each other and stick out of the boundary,
            but not lie wholly outside it.
        resolution_m: cell side used when the caller gives none (> 0).
        name: optional short name.
        description: optional free text.
    """

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)

    boundary: Rect
    obstacles: tuple[Rect, ...] = ()
    resolution_m: float = Field(default=0.25, gt=0, allow_inf_nan=False)
    name: str | None = None
    description: str | None = None

    @model_validator(mode="before")
    @classmethod
    def _obstacle_list(cls, data: Any) -> Any:
        # YAML gives a list (or nothing after ``obstacles:``); strict mode wants the tuple
        # the frozen model stores.
        if isinstance(data, Mapping) and "obstacles" in data:
            obstacles = data["obstacles"]
            if obstacles is None:
                return {**data, "obstacles": ()}
            if isinstance(obstacles, list):
                return {**data, "obstacles": tuple(obstacles)}
            if not isinstance(obstacles, tuple):
                raise ValueError(f"obstacles must be a list of rectangles, got {obstacles!r:.40}")
        return data

    @model_validator(mode="after")
    def _obstacles_touch_boundary(self) -> WorldSpec:
        b = self.boundary
        for i, o in enumerate(self.obstacles):
            if (
                o.x_min_m >= b.x_max_m
                or o.x_max_m <= b.x_min_m
                or (o.y_min_m >= b.y_max_m or o.y_max_m <= b.y_min_m)
            ):
                raise ValueError(f"obstacles[{i}] lies wholly outside the boundary")
        return self


def parse_world_spec(data: Mapping[str, Any], source: str) -> WorldSpec:
    """Validate a mapping (e.g. an inline ``world:`` block) as a :class:`WorldSpec`.

    Raises:
        InputError: naming ``source``, the key path and the reason.
    """
    try:
        return WorldSpec.model_validate(dict(data))
    except ValidationError as exc:
        raise input_error_from_validation(source, exc) from exc


def load_world_spec(path: str | Path) -> WorldSpec:
    """Read and validate a scenario-world YAML file (``yaml.safe_load``)."""
    return parse_world_spec(read_yaml_mapping(Path(path)), str(path))


def _cells_along(length_m: float, resolution_m: float, what: str) -> int:
    n = length_m / resolution_m
    rounded = round(n)
    if rounded < 1 or abs(n - rounded) > 1e-6 * max(1.0, n):
        raise ValueError(
            f"boundary {what} {length_m} m is not a whole number of {resolution_m} m cells"
        )
    return int(rounded)


def rasterize_world(
    boundary: Rect, obstacles: Sequence[Rect], resolution_m: float, *, source: str = "<world>"
) -> OccupancyMap:
    """Rasterise rectangles onto a grid whose frame is the boundary.

    A cell is occupied iff it overlaps some obstacle with positive area:
    ``c ∈ [⌊(x_min − x0)/res⌋, ⌈(x_max − x0)/res⌉)`` and likewise for rows, clipped to the
    grid (edges within 1e-9 cell of a cell boundary are snapped to it). Every other cell is
    free.

    Args:
        boundary: the area; its width and height must be whole multiples of ``resolution_m``.
        obstacles: rectangles in metres.
        resolution_m: cell side in metres, > 0.
        source: description for messages and :attr:`OccupancyMap.source`.

    Raises:
        ValueError: bad resolution, or a boundary that is not a whole number of cells.

    >>> b = Rect(x_min_m=0, y_min_m=0, x_max_m=3, y_max_m=2)
    >>> m = rasterize_world(b, [Rect(x_min_m=1, y_min_m=0.5, x_max_m=1.2, y_max_m=2)], 1.0)
    >>> m.occupancy.tolist()
    [[0, 100, 0], [0, 100, 0]]
    """
    if not math.isfinite(resolution_m) or resolution_m <= 0:
        raise ValueError(f"resolution_m must be finite and > 0, got {resolution_m}")
    cols = _cells_along(boundary.width_m, resolution_m, "width")
    rows = _cells_along(boundary.height_m, resolution_m, "height")
    frame = Frame(boundary.x_min_m, boundary.y_min_m, resolution_m, rows, cols)
    occ = np.full((rows, cols), FREE, dtype=np.int8)
    for o in obstacles:  # one slice assignment per rectangle, not per cell
        c0 = math.floor((o.x_min_m - frame.origin_x_m) / resolution_m + _EPS_CELLS)
        c1 = math.ceil((o.x_max_m - frame.origin_x_m) / resolution_m - _EPS_CELLS)
        r0 = math.floor((o.y_min_m - frame.origin_y_m) / resolution_m + _EPS_CELLS)
        r1 = math.ceil((o.y_max_m - frame.origin_y_m) / resolution_m - _EPS_CELLS)
        c0, c1 = max(c0, 0), min(max(c1, c0 + 1), cols)
        r0, r1 = max(r0, 0), min(max(r1, r0 + 1), rows)
        occ[r0:r1, c0:c1] = OCCUPIED
    return OccupancyMap(frame, occ, source=source)


def world_map(
    spec: WorldSpec, *, resolution_m: float | None = None, source: str | None = None
) -> OccupancyMap:
    """Rasterise a :class:`WorldSpec` at ``resolution_m`` (default ``spec.resolution_m``).

    Raises:
        InputError: a bad resolution, a boundary that is not a whole number of cells, or a
            world with no free cell; ``source`` (default the spec's name) is named.
    """
    src = source or spec.name or "<world>"
    res = spec.resolution_m if resolution_m is None else resolution_m
    try:
        grid = rasterize_world(spec.boundary, spec.obstacles, res, source=src)
    except ValueError as exc:
        raise InputError(src, str(exc), key="resolution_m") from exc
    if not grid.passable().any():
        raise InputError(src, "obstacles cover the whole boundary: the map has no free cell")
    return grid


def load_world_map(path: str | Path, *, resolution_m: float | None = None) -> OccupancyMap:
    """Read a scenario-world YAML file and rasterise it (see :func:`world_map`)."""
    return world_map(load_world_spec(path), resolution_m=resolution_m, source=str(path))
