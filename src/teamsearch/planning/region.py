"""Where a team can go and what it can see on the true map: the search-region geometry.

The cells each robot's centre may enter as the planner inflates obstacles
(:func:`planning_footprint_m`, the planner's own :func:`~teamsearch.planning.paths.traversal_cost`
rule), the free cells some robot sees from them (ray casts of :mod:`teamsearch.sensing`), and
the free cells a disc fits in (:func:`fits_mask`). The simulator places starts and targets with
them and counts coverage over them. Robots are given as footprints in metres (disc radius, field
of view half-width and range), so this module needs nothing of the scenario specs.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from teamsearch.maps import ops
from teamsearch.maps.grid import OccupancyMap
from teamsearch.planning.paths import traversal_cost
from teamsearch.sensing import visible_cells

__all__ = [
    "SearchRegion",
    "fits_mask",
    "free_clearance_m",
    "planning_footprint_m",
    "reachable_region",
    "search_region",
]


# ============================================================================ geometry checks
def free_clearance_m(true_map: OccupancyMap) -> NDArray[np.float64]:
    """Distance from each cell centre to the nearest blocked cell's edge (or the frame), m."""
    free = true_map.passable()
    padded = np.zeros((free.shape[0] + 2, free.shape[1] + 2), dtype=bool)
    padded[1:-1, 1:-1] = free
    edt = np.asarray(ndimage.distance_transform_edt(padded), dtype=np.float64)[1:-1, 1:-1]
    return (edt - 0.5) * true_map.frame.resolution_m


def fits_mask(true_map: OccupancyMap, radius_m: float) -> NDArray[np.bool_]:
    """Free cells whose centre is at least ``radius_m`` from every obstacle."""
    return true_map.passable() & (free_clearance_m(true_map) >= radius_m)


def planning_footprint_m(radius_m: float, resolution_m: float, safety_margin_m: float,
                         inflation_radius_m: float | None = None) -> float:
    """The obstacle inflation the planner uses for a robot of disc radius ``radius_m``:
    ``r + margin + (√2 − 1)·res/2`` (or the planner's explicit ``inflation_radius_m``).

    The planner blocks cells whose centre is within ``R + res/2`` of an obstacle cell's
    centre; a square obstacle's nearest point may be ``res/√2`` nearer than its centre, so
    this ``R`` keeps every path cell centre ``r + margin`` from obstacles, the clearance the
    DWA controller insists on. The simulator gives the planner exactly this radius.

    >>> round(planning_footprint_m(0.2, 0.1, 0.05), 4)
    0.2707
    """
    if inflation_radius_m is not None:
        return float(inflation_radius_m)
    return radius_m + safety_margin_m + (math.sqrt(2) - 1) * resolution_m / 2


@dataclass(frozen=True)
class SearchRegion:
    """Where a team can go and what it can see, on the TRUE map (read-only masks).

    Attributes:
        enterable: per robot (rank order), the cells its centre may occupy as the planner
            inflates obstacles (:func:`planning_footprint_m`, the frame a wall when the
            planner says so), restricted to the 4-connected component that holds the team
            (4-connected: the planner's moves never cut a corner, so a diagonal-only contact
            is no passage).
        core: the enterable cells of the robot with the largest footprint (every robot can
            reach them; entry points are drawn here).
        visible: free cells some robot sees (ray cast on the true map, its own square field
            of view and range) from some cell it may enter: where a target can be found.
    """

    enterable: tuple[NDArray[np.bool_], ...]
    core: NDArray[np.bool_]
    visible: NDArray[np.bool_]


_REGION_CACHE: dict[tuple[Any, ...], SearchRegion] = {}
_REGION_CACHE_SIZE = 16


def _components4(mask: NDArray[np.bool_]) -> tuple[NDArray[np.int32], int]:
    labels, n = ndimage.label(mask)  # the default structure is 4-connected
    return np.asarray(labels, dtype=np.int32), int(n)


def _enterable_cells(true_map: OccupancyMap, footprint_m: float, frame_is_wall: bool
                     ) -> NDArray[np.bool_]:
    """Free cells of finite planning cost: the planner's own ``traversal_cost`` rule."""
    cost = traversal_cost(true_map, inflation_radius_m=footprint_m, frame_is_wall=frame_is_wall)
    return true_map.passable() & np.isfinite(cost)


def _seen_from(true_map: OccupancyMap, cells: NDArray[np.bool_], footprint_m: float,
               fov_half_width_m: float, range_m: float) -> NDArray[np.bool_]:
    """Free cells a sensor (square FOV, range, ray cast on the true map) sees from some cell
    of ``cells``.

    Free cells within ``footprint + 1.5 cells`` of ``cells`` along free space (the band along
    the walls) count as seen without a ray cast; every farther free cell of the same free
    components is tested by a cast from it (sight is symmetric) for a cell of ``cells``.
    """
    free = true_map.passable()
    res = true_map.frame.resolution_m
    steps = max(1, math.ceil(footprint_m / res + 1.5))
    near = np.asarray(ndimage.binary_dilation(cells, structure=np.ones((3, 3), dtype=bool),
                                              iterations=steps, mask=free), dtype=bool)
    labels, _ = ndimage.label(free, structure=np.ones((3, 3), dtype=bool))
    ids = np.unique(labels[cells])
    far = np.argwhere(np.isin(labels, ids[ids > 0]) & free & ~near)
    seen: NDArray[np.bool_] = (near | cells) & free
    if len(far) and fov_half_width_m > 0:
        blocked = ~free
        for (r, c), (x, y) in zip(far, true_map.frame.cell_to_world(far)):
            vis, occ = visible_cells(blocked, true_map.frame, float(x), float(y),
                                     fov_half_width_m, range_m)
            vis = vis[~occ]
            if cells[vis[:, 0], vis[:, 1]].any():
                seen[r, c] = True
    return seen


_WORK_RESOLUTION_M = 0.05
"""Finer maps are searched for their region on a copy downsampled to about this cell side
(obstacles win), then expanded: a conservative region at a bounded cost."""


def search_region(
    true_map: OccupancyMap,
    radii_m: Sequence[float],
    sensors_m: Sequence[tuple[float, float]],
    seed_cell: tuple[int, int] | None = None,
    *,
    safety_margin_m: float = 0.05,
    inflation_radius_m: float | None = None,
    frame_is_wall: bool = True,
) -> SearchRegion:
    """The cells each robot can enter and the free cells the team can see (cached).

    The team's component is the one holding ``seed_cell`` (a fixed start or entry point) in
    the largest robot's enterable cells, else the largest such component; if that robot fits
    nowhere, the smallest robot's. Placement draws starts from :attr:`SearchRegion.enterable`
    and targets from :attr:`SearchRegion.visible`, and coverage counts the visible cells, so a
    target never sits where the planner cannot send a robot near enough to see it.

    Args:
        true_map: the true world.
        radii_m: each robot's disc radius, m, in rank order.
        sensors_m: each robot's ``(fov_half_width_m, range_m)``, m, in the same order.
        seed_cell: the cell that selects the team's component, if any.
        safety_margin_m, inflation_radius_m: as :func:`planning_footprint_m`.
        frame_is_wall: the outside of the frame blocks the planner (as it does the controller).

    Raises:
        ValueError: ``radii_m`` and ``sensors_m`` differ in length.
    """
    radii = tuple(float(r) for r in radii_m)
    sensors = tuple((float(w), float(r)) for w, r in sensors_m)
    if len(radii) != len(sensors):
        raise ValueError(f"{len(radii)} radii but {len(sensors)} sensors")
    res = true_map.frame.resolution_m
    feet = tuple(planning_footprint_m(r, res, safety_margin_m, inflation_radius_m)
                 for r in radii)
    digest = hashlib.blake2b(np.ascontiguousarray(true_map.passable()).tobytes(),
                             digest_size=16).hexdigest()
    frame = true_map.frame
    key = (digest, frame.origin_x_m, frame.origin_y_m, res, true_map.shape, seed_cell, feet,
           sensors, frame_is_wall)
    hit = _REGION_CACHE.get(key)
    if hit is not None:
        return hit
    factor = int(_WORK_RESOLUTION_M / res + 1e-9)
    if factor >= 2:
        region = _coarse_region(true_map, factor, radii, sensors, seed_cell, safety_margin_m,
                                inflation_radius_m, frame_is_wall)
    else:
        region = _search_region(true_map, feet, sensors, seed_cell, frame_is_wall)
    if len(_REGION_CACHE) >= _REGION_CACHE_SIZE:
        _REGION_CACHE.pop(next(iter(_REGION_CACHE)))
    _REGION_CACHE[key] = region
    return region


def _coarse_region(true_map: OccupancyMap, factor: int, radii_m: tuple[float, ...],
                   sensors_m: tuple[tuple[float, float], ...],
                   seed_cell: tuple[int, int] | None, safety_margin_m: float,
                   inflation_radius_m: float | None, frame_is_wall: bool) -> SearchRegion:
    coarse = ops.downsample(true_map, factor)
    seed = None if seed_cell is None else (seed_cell[0] // factor, seed_cell[1] // factor)
    cr = search_region(coarse, radii_m, sensors_m, seed, safety_margin_m=safety_margin_m,
                       inflation_radius_m=inflation_radius_m, frame_is_wall=frame_is_wall)
    rows, cols = true_map.shape
    free = true_map.passable()
    block = np.ones((factor, factor), dtype=bool)

    def fine(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
        out = np.kron(mask, block)[:rows, :cols] & free
        out.setflags(write=False)
        return out

    return SearchRegion(tuple(fine(e) for e in cr.enterable), fine(cr.core), fine(cr.visible))


def _search_region(true_map: OccupancyMap, feet: tuple[float, ...],
                   sensors: tuple[tuple[float, float], ...], seed_cell: tuple[int, int] | None,
                   frame_is_wall: bool) -> SearchRegion:
    masks: dict[float, NDArray[np.bool_]] = {f: _enterable_cells(true_map, f, frame_is_wall)
                                             for f in sorted(set(feet))}
    order = sorted(set(feet), reverse=True)
    core = np.zeros(true_map.shape, dtype=bool)
    for f in order:  # the largest footprint that fits somewhere
        labels, n = _components4(masks[f])
        if n == 0:
            continue
        if seed_cell is not None and labels[seed_cell] > 0:
            lab = int(labels[seed_cell])
        else:
            counts = np.bincount(labels.ravel())
            counts[0] = 0
            lab = int(np.argmax(counts))
        core = labels == lab
        break
    per: dict[float, NDArray[np.bool_]] = {}
    for f in order:
        labels, _ = _components4(masks[f])
        ids = np.unique(labels[core])
        per[f] = np.isin(labels, ids[ids > 0]) if core.any() else np.zeros_like(core)
    visible = np.zeros(true_map.shape, dtype=bool)
    for f, (w, r) in sorted(set(zip(feet, sensors))):
        visible |= _seen_from(true_map, per[f], f, w, r)
    for a in (core, visible, *per.values()):
        a.setflags(write=False)
    return SearchRegion(tuple(per[f] for f in feet), core, visible)


def reachable_region(
    true_map: OccupancyMap,
    radii_m: Sequence[float],
    sensors_m: Sequence[tuple[float, float]],
    seed_cell: tuple[int, int] | None,
    *,
    safety_margin_m: float = 0.05,
    inflation_radius_m: float | None = None,
    frame_is_wall: bool = True,
) -> NDArray[np.bool_]:
    """The free cells the team can see from where it can go: :attr:`SearchRegion.visible`
    of :func:`search_region` (the coverage denominator and the target's support)."""
    return search_region(true_map, radii_m, sensors_m, seed_cell, safety_margin_m=safety_margin_m,
                         inflation_radius_m=inflation_radius_m,
                         frame_is_wall=frame_is_wall).visible
