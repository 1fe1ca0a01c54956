"""The searched layer: what the team's fields of view have covered, with the detector's Pd.

The map says what is free, occupied or unknown; the searched layer says where the team has
looked. On a map built by sensing the two coincide (a cell becomes known when it is seen); on
a prebuilt map (map_server, slam_toolbox) the whole building is known before anyone has looked
anywhere, and only this layer tells the planner where the target may still hide.

Per cell it keeps ``s(x) = 1 − Π_k (1 − Pd_k)`` over the looks ``k`` at that cell: the
probability that a static target there would have been detected by now.

It also counts, per cell, the sensing steps in which the cell lay inside some robot's field of
view (the square, within range) and still was not observed: a cell inside a thick wall or
behind a wall corner is never observed however often a robot stands next to it. Once such a
cell touches a known obstacle and has been missed often enough, the session stops treating it
as a place still to search (:meth:`SearchedLayer.unobservable`), so no planner is pinned to a
frontier that no look can ever resolve.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from teamsearch.errors import OutOfBoundsError
from teamsearch.geometry.frame import Frame
from teamsearch.sensing import Observation

__all__ = ["FAR_LOOKS_FACTOR", "SearchedLayer", "SweepLayer", "mark_new_obstacles",
           "resample_to_frame"]

FAR_LOOKS_FACTOR = 5
"""A cell missed by this many times ``unobservable_looks`` looks is unobservable even with no
known obstacle beside it."""


def resample_to_frame(
    values: NDArray[np.generic], old: Frame, new: Frame, fill: float | bool
) -> NDArray[np.generic]:
    """``values`` on ``old`` carried to ``new``: each new cell takes the old cell under its
    centre, or ``fill`` where the new frame reaches outside the old one (a SLAM map that grew).

    >>> a = np.array([[1.0, 2.0]])
    >>> resample_to_frame(a, Frame(0, 0, 1.0, 1, 2), Frame(0, 0, 1.0, 1, 3), 0.0).tolist()
    [[1.0, 2.0, 0.0]]
    """
    xs, ys = new.cell_centers()
    centres = np.stack([xs.ravel(), ys.ravel()], axis=1)
    cells, inside = old.world_to_cell_masked(centres)
    out = np.full(new.size, fill, dtype=values.dtype)
    out[inside] = values[cells[inside, 0], cells[inside, 1]]
    return out.reshape(new.shape)


def _on_frame(values: ArrayLike | None, frame: Frame, dtype: type, what: str) -> NDArray[Any]:
    """``values`` as a new ``dtype`` array of ``frame``'s shape (zeros when None)."""
    if values is None:
        return np.zeros(frame.shape, dtype=dtype)
    a: NDArray[Any] = np.array(values, dtype=dtype)
    if a.shape != frame.shape:
        raise ValueError(f"{what} shape {a.shape} != frame {frame.shape}")
    return a


@njit(cache=True)
def _new_obstacles(sensed: NDArray[np.bool_], obstacles: NDArray[np.bool_],
                   cells: NDArray[np.int64], occupied: NDArray[np.bool_]
                   ) -> NDArray[np.int64]:  # pragma: no cover - compiled
    n_cols = sensed.shape[1]
    out = np.empty(cells.shape[0], dtype=np.int64)
    n = 0
    for k in range(cells.shape[0]):
        r = cells[k, 0]
        c = cells[k, 1]
        if occupied[k] and not sensed[r, c]:
            sensed[r, c] = True
            if not obstacles[r, c]:
                obstacles[r, c] = True
                out[n] = r * n_cols + c
                n += 1
    return np.sort(out[:n])


def mark_new_obstacles(sensed: NDArray[np.bool_], obstacles: NDArray[np.bool_],
                       cells: NDArray[np.int64], occupied: NDArray[np.bool_]
                       ) -> NDArray[np.int64]:
    """Mark the cells seen occupied in ``sensed`` and ``obstacles`` (in place); return the
    ``(n, 2)`` cells new to ``obstacles``, each once, in row-major order.

    ``cells`` must lie on the grid (the map update that precedes this checks them).

    >>> sensed, obstacles = np.zeros((2, 2), bool), np.zeros((2, 2), bool)
    >>> cells = np.array([[1, 1], [0, 1], [1, 1], [0, 0]])
    >>> mark_new_obstacles(sensed, obstacles, cells, np.array([True, True, True, False])).tolist()
    [[0, 1], [1, 1]]
    """
    flat = _new_obstacles(sensed, obstacles, np.ascontiguousarray(cells, dtype=np.int64),
                          np.ascontiguousarray(occupied, dtype=np.bool_))
    n_cols = sensed.shape[1]
    return np.stack([flat // n_cols, flat % n_cols], axis=1)


@njit(cache=True)
def _fold_look(
    miss: NDArray[np.float64],
    missed: NDArray[np.int32],
    stamp: NDArray[np.int32],
    token: int,
    rows: NDArray[np.int64],
    cols: NDArray[np.int64],
    keep: float,
    r0: int,
    c0: int,
    h: int,
    res_m: float,
    range2_m2: float,
) -> int:  # pragma: no cover - compiled
    """One look: ``miss *= keep`` once per distinct listed cell, then +1 missed look on the
    cells of the square window of half-width ``h`` around ``(r0, c0)`` within range that the
    look did not list. ``stamp == token`` marks the listed cells (no per-look grid). Returns
    the index of the first cell off the grid (nothing changed), or -1."""
    n_rows, n_cols = miss.shape
    for k in range(rows.shape[0]):
        if rows[k] < 0 or rows[k] >= n_rows or cols[k] < 0 or cols[k] >= n_cols:
            return k
    for k in range(rows.shape[0]):
        r = rows[k]
        c = cols[k]
        if stamp[r, c] != token:
            stamp[r, c] = token
            miss[r, c] *= keep
    for r in range(max(r0 - h, 0), min(r0 + h + 1, n_rows)):
        for c in range(max(c0 - h, 0), min(c0 + h + 1, n_cols)):
            d2 = (r - r0) * (r - r0) + (c - c0) * (c - c0)
            if d2 * res_m * res_m <= range2_m2 and stamp[r, c] != token:
                missed[r, c] += 1
    return -1


class SearchedLayer:
    """``s(x)``, the probability that a target at ``x`` would have been detected so far.

    Args:
        frame: the grid.

    >>> from teamsearch.sensing import SensorSpec
    >>> layer = SearchedLayer(Frame(0, 0, 1.0, 1, 3))
    >>> o = Observation("r", 0.5, 0.5, SensorSpec(1.0, 1.0, 0.9), [[0, 0], [0, 1]],
    ...                 [False, False], detected=False)
    >>> layer.integrate([o, o])
    >>> layer.probability.round(3).tolist()
    [[0.99, 0.99, 0.0]]
    """

    def __init__(self, frame: Frame, values: ArrayLike | None = None,
                 missed_looks: ArrayLike | None = None) -> None:
        self._frame = frame
        searched = _on_frame(values, frame, np.float64, "searched layer")
        self._miss: NDArray[np.float64] = 1.0 - np.clip(searched, 0.0, 1.0)
        self._missed = _on_frame(missed_looks, frame, np.int32, "missed-looks")
        self._stamp = np.zeros(frame.shape, dtype=np.int32)  # see _fold_look
        self._token = 0

    @property
    def frame(self) -> Frame:
        """The grid's frame."""
        return self._frame

    @property
    def missed_looks(self) -> NDArray[np.int32]:
        """Per cell, the looks that had it in view (square, within range) and did not see
        it (read-only view)."""
        view = self._missed.view()
        view.setflags(write=False)
        return view

    @property
    def probability(self) -> NDArray[np.float64]:
        """``s(x)`` per cell, in [0, 1] (a new array)."""
        return 1.0 - self._miss

    def integrate(self, observations: Iterable[Observation]) -> None:
        """Fold looks in: ``1 − s ← (1 − s)(1 − Pd)`` on each observation's cells (a cell
        listed twice in one observation is looked at once), and count the missed looks: +1
        on the cells of each observation's field of view (square, within range) it did not
        see. Work per look is its window, not the grid.

        Raises:
            OutOfBoundsError: a listed cell or an observer lies off the grid.
        """
        f = self._frame
        res = f.resolution_m
        for obs in observations:
            r0, c0 = f.point_to_cell(obs.x_m, obs.y_m)
            if self._token >= np.iinfo(np.int32).max:
                self._stamp[:] = 0
                self._token = 0
            self._token += 1
            cells = obs.cells
            bad = _fold_look(self._miss, self._missed, self._stamp, self._token,
                             np.ascontiguousarray(cells[:, 0]),
                             np.ascontiguousarray(cells[:, 1]),
                             1.0 - obs.spec.detection_probability, r0, c0,
                             math.ceil(obs.spec.fov_half_width_m / res), res,
                             obs.spec.range_m ** 2)
            if bad >= 0:
                raise OutOfBoundsError(f"observation of {obs.agent!r}: cell "
                                       f"({cells[bad, 0]}, {cells[bad, 1]}) is off the grid "
                                       f"{f.shape}")

    def unobservable(self, obstacles: NDArray[np.bool_], min_looks: int) -> NDArray[np.bool_]:
        """Cells missed by at least ``min_looks`` looks that touch (8-neighbourhood) a cell of
        ``obstacles`` (the insides of walls and the cells behind their corners, which no
        field of view resolves), and any cell missed by ``FAR_LOOKS_FACTOR · min_looks``
        looks (hidden behind walls the map does not know yet, e.g. from where robots keep
        standing): the union of :meth:`unobservable_parts`. A room behind a wall keeps its
        value (its cells next to the wall aside) and is searched once a robot goes in."""
        near, far = self.unobservable_parts(obstacles, min_looks)
        return near | far

    def unobservable_parts(self, obstacles: NDArray[np.bool_], min_looks: int
                           ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """``(near, far)``: the cells :meth:`unobservable` gives up on beside ``obstacles``,
        and the other ones, missed ``FAR_LOOKS_FACTOR`` times as often (disjoint)."""
        far = (self._missed >= FAR_LOOKS_FACTOR * min_looks) & ~obstacles
        near = np.zeros(self._frame.shape, dtype=bool)
        cells = np.argwhere((self._missed >= min_looks) & ~obstacles)
        if cells.shape[0]:
            rows, cols = obstacles.shape
            touch = np.zeros(cells.shape[0], dtype=bool)
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    r, c = cells[:, 0] + dr, cells[:, 1] + dc
                    ok = (r >= 0) & (r < rows) & (c >= 0) & (c < cols)
                    touch[ok] |= obstacles[r[ok], c[ok]]
            near[cells[touch, 0], cells[touch, 1]] = True
        return near, far & ~near

    def decay(self, dt_s: float, half_life_s: float) -> None:
        """Searched cells become unsearched again with the given half-life (a moving target
        may have walked back in): ``s ← s · 2^(−dt/half_life)``."""
        keep = math.pow(0.5, dt_s / half_life_s)
        self._miss = 1.0 - (1.0 - self._miss) * keep

    def unsearched_mask(self, threshold: float) -> NDArray[np.bool_]:
        """Cells with ``s(x) < threshold``."""
        return np.asarray(self._miss > 1.0 - threshold)

    def reframed(self, frame: Frame) -> SearchedLayer:
        """The layer carried to a new frame (cells new to the map are unsearched)."""
        return SearchedLayer(frame, resample_to_frame(self.probability, self._frame, frame, 0.0),
                             resample_to_frame(self._missed, self._frame, frame, 0))


class SweepLayer:
    """The planner's view of where the team has looked, for detectors weaker than ``floor``.

    With a weak detector (Pd → 0) one look barely searches a cell (``s = 1 − (1 − Pd)^k``), so
    every cell keeps almost its whole value however often it was seen, all goals look alike
    and robots dither between far goals (or stand and replan). The planner therefore reads
    this layer instead of ``s``: each look counts with ``max(Pd, floor)``, so a sweep covers
    the building as a good detector would; when nothing is left to sweep while ``s`` still
    leaves cells unsearched, the sweep restarts from ``s`` (:meth:`restart`) and the robots
    sweep again. The belief and the published searched layer keep the true Pd.

    >>> from teamsearch.sensing import SensorSpec
    >>> layer = SweepLayer(Frame(0, 0, 1.0, 1, 2), floor=0.5)
    >>> o = Observation("r", 0.5, 0.5, SensorSpec(1.0, 1.0, 0.01), [[0, 0]], [False],
    ...                 detected=False)
    >>> layer.integrate([o])
    >>> layer.probability.tolist()
    [[0.5, 0.0]]
    """

    def __init__(self, frame: Frame, floor: float, miss: ArrayLike | None = None) -> None:
        if not 0.0 < floor <= 1.0:
            raise ValueError(f"floor must lie in (0, 1], got {floor!r}")
        self._frame = frame
        self.floor = float(floor)
        self._miss = (np.ones(frame.shape) if miss is None
                      else np.array(miss, dtype=np.float64).reshape(frame.shape))

    @property
    def probability(self) -> NDArray[np.float64]:
        """The swept probability per cell, in [0, 1] (a new array)."""
        return 1.0 - self._miss

    def integrate(self, observations: Iterable[Observation]) -> None:
        """Fold looks in with ``max(Pd, floor)`` (a cell listed twice in one look once)."""
        for obs in observations:
            if obs.cells.shape[0]:
                keep = 1.0 - max(obs.spec.detection_probability, self.floor)
                self._miss[obs.cells[:, 0], obs.cells[:, 1]] *= keep

    def restart(self, searched: SearchedLayer) -> None:
        """A new sweep: start again from the true searched layer."""
        self._miss = 1.0 - searched.probability

    def decay(self, dt_s: float, half_life_s: float) -> None:
        """As :meth:`SearchedLayer.decay`."""
        keep = math.pow(0.5, dt_s / half_life_s)
        self._miss = 1.0 - (1.0 - self._miss) * keep

    def unsearched_mask(self, threshold: float) -> NDArray[np.bool_]:
        """Cells swept less than ``threshold``."""
        return np.asarray(self._miss > 1.0 - threshold)

    def reframed(self, frame: Frame) -> SweepLayer:
        """The layer carried to a new frame (cells new to the map are unswept)."""
        return SweepLayer(frame, self.floor,
                          resample_to_frame(self._miss, self._frame, frame, 1.0))
