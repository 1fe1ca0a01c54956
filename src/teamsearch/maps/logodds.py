"""Log-odds occupancy grid and its entropy map (the paper's M).

Each cell holds the log-odds ``l = ln(p / (1 - p))`` of being occupied; the prior is
``p = 0.5`` (``l = 0``), the paper's unknown value ``M[m = 0.5]``. A sensor that saw a cell
occupied adds ``l_hit = ln(p_hit / (1 - p_hit))``; one that saw it free adds
``l_miss = ln(p_miss / (1 - p_miss))`` (negative), then ``l`` is clamped to ``[l_min, l_max]``
(Thrun, Burgard and Fox, *Probabilistic Robotics*, 2005, ch. 9, the inverse sensor model).
The per-cell entropy ``H(p) = -p log2 p - (1 - p) log2 (1 - p)`` bits is what the planner's
information gain sums (Kim, Gupta and Sentis, eq. 7).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from teamsearch.errors import OutOfBoundsError
from teamsearch.geometry.frame import Frame
from teamsearch.maps.grid import FREE, OCCUPIED, UNKNOWN, OccupancyMap

__all__ = [
    "InverseSensorModel",
    "OccupancyGridMap",
    "ScanLike",
    "binary_entropy_bits",
    "log_odds",
]


class ScanLike(Protocol):
    """What :meth:`OccupancyGridMap.integrate` reads: observed cells and their states.

    (:class:`teamsearch.sensing.Observation` is one; ``maps`` sits below ``sensing`` so it
    does not import it.)
    """

    @property
    def cells(self) -> NDArray[np.int64]:
        """``(K, 2)`` ``[row, col]``."""
        ...

    @property
    def occupied(self) -> NDArray[np.bool_]:
        """``(K,)`` observed states."""
        ...


def log_odds(p: float) -> float:
    """``ln(p / (1 - p))``, natural log-odds of a probability in ``(0, 1)``.

    >>> round(log_odds(0.9), 6)
    2.197225
    """
    return math.log(p / (1.0 - p))


def binary_entropy_bits(p: ArrayLike) -> NDArray[np.float64]:
    """Binary entropy ``H(p) = -p log2 p - (1-p) log2 (1-p)`` in bits, elementwise; ``H(0)=H(1)=0``.

    >>> binary_entropy_bits([0.5, 0.0, 1.0]).tolist()
    [1.0, 0.0, 0.0]
    """
    q = np.clip(np.asarray(p, dtype=np.float64), 0.0, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = -(q * np.log2(q) + (1.0 - q) * np.log2(1.0 - q))
    return np.where((q <= 0.0) | (q >= 1.0), 0.0, h)


def _entropy_of_log_odds(lo: NDArray[np.float64]) -> NDArray[np.float64]:
    """``H(p)`` bits of log-odds ``lo`` (``p = 1 / (1 + e^{-l})``; 1 bit exactly at ``l = 0``)."""
    return binary_entropy_bits(1.0 / (1.0 + np.exp(-lo)))


@dataclass(frozen=True)
class InverseSensorModel:
    """The inverse sensor model of a log-odds occupancy grid.

    With the defaults one observation makes a cell *known*: a hit gives ``p = p_hit = 0.9``,
    a miss ``p = p_miss = 0.1``, and a cell is known once ``p >= known_threshold = 0.8`` or
    ``p <= 1 - known_threshold``. The clamp ``|l| <= 4.6`` (``p`` in about ``[0.01, 0.99]``)
    keeps the map able to change its mind after a few contrary observations.

    Attributes:
        p_hit: probability that a cell the sensor saw occupied is occupied, in ``(0.5, 1)``.
        p_miss: probability that a cell the sensor saw free is occupied, in ``(0, 0.5)``.
        l_min: lower clamp of the log-odds (natural log), ``< 0``.
        l_max: upper clamp of the log-odds, ``> 0``.
        known_threshold: a cell is known-occupied when ``p >= known_threshold`` and
            known-free when ``p <= 1 - known_threshold``; in ``(0.5, 1)``.

    >>> m = InverseSensorModel()
    >>> round(m.l_hit, 3), round(m.l_miss, 3)
    (2.197, -2.197)
    >>> InverseSensorModel(p_hit=0.4)
    Traceback (most recent call last):
    ...
    ValueError: p_hit must lie in (0.5, 1), got 0.4
    """

    p_hit: float = 0.9
    p_miss: float = 0.1
    l_min: float = -4.6
    l_max: float = 4.6
    known_threshold: float = 0.8

    def __post_init__(self) -> None:
        for name, lo, hi in (
            ("p_hit", 0.5, 1.0),
            ("p_miss", 0.0, 0.5),
            ("known_threshold", 0.5, 1.0),
        ):
            value = float(getattr(self, name))
            if not (lo < value < hi):
                raise ValueError(f"{name} must lie in ({lo:g}, {hi:g}), got {value:g}")
            object.__setattr__(self, name, value)
        if not (math.isfinite(self.l_min) and self.l_min < 0.0):
            raise ValueError(f"l_min must be finite and < 0, got {self.l_min}")
        if not (math.isfinite(self.l_max) and self.l_max > 0.0):
            raise ValueError(f"l_max must be finite and > 0, got {self.l_max}")
        object.__setattr__(self, "l_min", float(self.l_min))
        object.__setattr__(self, "l_max", float(self.l_max))

    @property
    def l_hit(self) -> float:
        """Log-odds added by an occupied observation, ``ln(p_hit / (1 - p_hit))``."""
        return log_odds(self.p_hit)

    @property
    def l_miss(self) -> float:
        """Log-odds added by a free observation, ``ln(p_miss / (1 - p_miss))`` (< 0)."""
        return log_odds(self.p_miss)

    @property
    def l_known(self) -> float:
        """Log-odds magnitude from which a cell is known, ``ln(t / (1 - t))``."""
        return log_odds(self.known_threshold)


@njit(cache=True)
def _apply_update(
    logodds: NDArray[np.float64],
    seen: NDArray[np.bool_],
    rows: NDArray[np.int64],
    cols: NDArray[np.int64],
    occupied: NDArray[np.bool_],
    l_hit: float,
    l_miss: float,
    l_min: float,
    l_max: float,
) -> int:  # pragma: no cover - compiled
    """Returns the index of the first cell off the grid (nothing changed), or -1."""
    n_rows, n_cols = logodds.shape
    for k in range(rows.shape[0]):
        if rows[k] < 0 or rows[k] >= n_rows or cols[k] < 0 or cols[k] >= n_cols:
            return k
    # Sum every observation first, clamp once after: the result does not depend on their order.
    for k in range(rows.shape[0]):
        r = rows[k]
        c = cols[k]
        logodds[r, c] += l_hit if occupied[k] else l_miss
        seen[r, c] = True
    for k in range(rows.shape[0]):
        r = rows[k]
        c = cols[k]
        v = logodds[r, c]
        if v > l_max:
            logodds[r, c] = l_max
        elif v < l_min:
            logodds[r, c] = l_min
    return -1


@njit(cache=True)
def _newly_dirty(dirty: NDArray[np.bool_], rows: NDArray[np.int64], cols: NDArray[np.int64]
                 ) -> NDArray[np.int64]:  # pragma: no cover - compiled
    """Mark the cells dirty; return the flat indices of those that were not, each once."""
    n_cols = dirty.shape[1]
    out = np.empty(rows.shape[0], dtype=np.int64)
    n = 0
    for k in range(rows.shape[0]):
        if not dirty[rows[k], cols[k]]:
            dirty[rows[k], cols[k]] = True
            out[n] = rows[k] * n_cols + cols[k]
            n += 1
    return out[:n].copy()


class OccupancyGridMap:
    """A log-odds occupancy grid on a :class:`Frame`, updated from sensor observations.

    State carried over time: the log-odds array (prior 0, i.e. ``p = 0.5``) and the mask of
    cells ever observed.

    Args:
        frame: the grid's placement in the world.
        model: the inverse sensor model (defaults: :class:`InverseSensorModel`).

    >>> g = OccupancyGridMap(Frame(0.0, 0.0, 1.0, 2, 3))
    >>> g.update([[0, 0], [0, 1]], [True, False])
    >>> g.to_occupancy_map().occupancy.tolist()
    [[100, 0, -1], [-1, -1, -1]]
    >>> round(g.total_entropy_bits(), 3)  # 4 unknown cells at 1 bit + 2 at H(0.9)
    4.938
    """

    def __init__(self, frame: Frame, model: InverseSensorModel | None = None) -> None:
        self._frame = frame
        self._model = model if model is not None else InverseSensorModel()
        self._logodds = np.zeros(frame.shape, dtype=np.float64)
        self._seen = np.zeros(frame.shape, dtype=np.bool_)
        # H(p) per cell, built on the first entropy query and then refreshed at each query
        # on the cells updated since (each once; a decay, which changes every cell, drops it)
        self._entropy: NDArray[np.float64] | None = None
        self._dirty = np.zeros(frame.shape, dtype=np.bool_)
        self._dirty_cells: list[NDArray[np.int64]] = []

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_occupancy_map(
        cls, occupancy_map: OccupancyMap, model: InverseSensorModel | None = None
    ) -> OccupancyGridMap:
        """Seed a grid from an :class:`OccupancyMap` (e.g. a ROS ``OccupancyGrid``).

        ``-1`` becomes ``p = 0.5`` (unseen); a value ``v`` in ``0..100`` becomes
        ``p = v / 100``, converted to log-odds and clamped to ``[l_min, l_max]`` (so 0 and 100
        give the clamp bounds); those cells count as seen.

        >>> src = OccupancyMap(Frame(0, 0, 1.0, 1, 3), np.array([[-1, 0, 100]], np.int8))
        >>> g = OccupancyGridMap.from_occupancy_map(src)
        >>> g.to_occupancy_map().occupancy.tolist()
        [[-1, 0, 100]]
        """
        grid = cls(occupancy_map.frame, model)
        occ = occupancy_map.occupancy
        known = occ != UNKNOWN
        p = np.clip(occ.astype(np.float64) / 100.0, 1e-12, 1.0 - 1e-12)
        l_values = np.clip(np.log(p / (1.0 - p)), grid._model.l_min, grid._model.l_max)
        grid._logodds = np.where(known, l_values, 0.0)
        grid._seen = known.copy()
        return grid

    def copy(self) -> OccupancyGridMap:
        """An independent copy (same frame and model, copied arrays)."""
        other = OccupancyGridMap(self._frame, self._model)
        other._logodds = self._logodds.copy()
        other._seen = self._seen.copy()
        other._entropy = None if self._entropy is None else self._entropy.copy()
        other._dirty = self._dirty.copy()
        other._dirty_cells = list(self._dirty_cells)
        return other

    # ------------------------------------------------------------------ properties
    @property
    def frame(self) -> Frame:
        """The grid's frame."""
        return self._frame

    @property
    def model(self) -> InverseSensorModel:
        """The inverse sensor model."""
        return self._model

    @property
    def log_odds(self) -> NDArray[np.float64]:
        """Read-only view of the log-odds ``[row, col]`` array (natural log)."""
        view = self._logodds.view()
        view.setflags(write=False)
        return view

    # ------------------------------------------------------------------ updates
    def update(self, cells: ArrayLike, occupied: ArrayLike) -> None:
        """Integrate observed cells: ``l += l_hit`` if seen occupied else ``l_miss``; clamp.

        Every row of ``cells`` counts: a cell listed twice in one call (e.g. two robots'
        observations concatenated) gets both increments, and the clamp is applied once after
        the sum, so one call with the concatenation equals two calls when no clamp is hit,
        and the order of the rows never matters. A single sensor scan from
        :func:`teamsearch.sensing.visible_cells` lists each cell once.

        Args:
            cells: ``(K, 2)`` int ``[row, col]`` of the observed cells.
            occupied: ``(K,)`` bool, the state each cell was observed in.

        Raises:
            OutOfBoundsError: a cell lies off the grid.
            ValueError: shapes do not match.
        """
        c = np.asarray(cells)
        if c.size == 0:
            return
        c = c.reshape(-1, 2) if c.ndim == 1 else c
        occ = np.asarray(occupied, dtype=np.bool_).reshape(-1)
        if c.ndim != 2 or c.shape[1] != 2 or occ.shape[0] != c.shape[0]:
            raise ValueError(
                f"cells must be (K, 2) and occupied (K,), got {np.shape(cells)} and "
                f"{np.shape(occupied)}"
            )
        c = c.astype(np.int64, copy=False)
        rows, cols = np.ascontiguousarray(c[:, 0]), np.ascontiguousarray(c[:, 1])
        m = self._model
        bad = _apply_update(self._logodds, self._seen, rows, cols, np.ascontiguousarray(occ),
                            m.l_hit, m.l_miss, m.l_min, m.l_max)
        if bad >= 0:
            raise OutOfBoundsError(
                f"cell ({c[bad, 0]}, {c[bad, 1]}) is outside the grid {self._frame.shape}"
            )
        if self._entropy is not None:
            self._dirty_cells.append(_newly_dirty(self._dirty, rows, cols))

    def integrate(self, observations: Iterable[ScanLike]) -> None:
        """:meth:`update` with every observation's ``cells`` and ``occupied`` (any order).

        Accepts :class:`teamsearch.sensing.Observation` or anything with those two arrays.
        """
        scans = list(observations)
        if not scans:
            return
        self.update(
            np.concatenate([np.asarray(o.cells, dtype=np.int64).reshape(-1, 2) for o in scans]),
            np.concatenate([np.asarray(o.occupied, dtype=np.bool_).reshape(-1) for o in scans]),
        )

    def decay(self, dt_s: float, half_life_s: float) -> None:
        """Let certainty fade back toward ``p = 0.5``: ``l ← l · 2^(−dt_s / half_life_s)``.

        For continuous search of a moving target: after one half-life every cell's log-odds
        is halved, so a cell observed long ago becomes unknown again (``seen_mask`` keeps it).

        Args:
            dt_s: elapsed time, seconds (≥ 0).
            half_life_s: half-life of the log-odds, seconds (> 0; ``inf`` disables decay).
        """
        if not (math.isfinite(dt_s) and dt_s >= 0.0):
            raise ValueError(f"dt_s must be finite and >= 0, got {dt_s}")
        if not half_life_s > 0.0:
            raise ValueError(f"half_life_s must be > 0, got {half_life_s}")
        if dt_s == 0.0 or math.isinf(half_life_s):
            return
        self._logodds *= 2.0 ** (-dt_s / half_life_s)
        self._entropy = None
        self._forget_dirty()

    # ------------------------------------------------------------------ queries
    def probability(self) -> NDArray[np.float64]:
        """Occupancy probability ``p = 1 / (1 + e^{-l})`` per cell."""
        result: NDArray[np.float64] = 1.0 / (1.0 + np.exp(-self._logodds))
        return result

    def entropy_bits(
        self, *, known_as_zero: bool = False, where: NDArray[np.bool_] | None = None
    ) -> NDArray[np.float64]:
        """Binary entropy ``H(p)`` of each cell, bits (1 for unknown, → 0 as p → 0 or 1).

        Args:
            known_as_zero: give known cells 0 bits, the paper's ternary entropy map in which a
                known cell is 0.0 or 1.0 exactly.
            where: compute only these cells (a mask of the grid's shape); the others are 0.

        The per-cell values are kept between calls and refreshed only on the cells that
        :meth:`update` touches, so a query costs one pass over the grid.
        """
        cached = self._entropy_grid()
        if where is None:
            h = cached.copy()
        else:
            if where.shape != self._logodds.shape:
                raise ValueError(f"where has shape {where.shape}, the grid {self._logodds.shape}")
            h = np.where(where, cached, 0.0)
        if known_as_zero:
            h[self.known_mask()] = 0.0
        return h

    def _entropy_grid(self) -> NDArray[np.float64]:
        """The kept ``H(p)`` grid (built here when missing: cells at the prior ``l = 0`` are
        1 bit without a transcendental, so a mostly unexplored map costs little)."""
        if self._entropy is None:
            h = np.ones(self._logodds.shape, dtype=np.float64)
            cells = np.flatnonzero(self._logodds)
            h.ravel()[cells] = _entropy_of_log_odds(self._logodds.ravel()[cells])
            self._entropy = h
        elif self._dirty_cells:
            flat = self._forget_dirty()
            self._entropy.ravel()[flat] = _entropy_of_log_odds(self._logodds.ravel()[flat])
        return self._entropy

    def _forget_dirty(self) -> NDArray[np.int64]:
        """Clear the cells updated since the last entropy query; return them (flat, once)."""
        flat = (np.concatenate(self._dirty_cells) if self._dirty_cells
                else np.zeros(0, dtype=np.int64))
        self._dirty_cells = []
        self._dirty.ravel()[flat] = False
        return flat

    def total_entropy_bits(self, *, known_as_zero: bool = False) -> float:
        """Sum of :meth:`entropy_bits` over the grid, bits."""
        if known_as_zero:
            return float(self.entropy_bits(known_as_zero=True).sum())
        return float(self._entropy_grid().sum())

    def occupied_mask(self) -> NDArray[np.bool_]:
        """Cells known occupied: ``p >= known_threshold``."""
        return self._logodds >= self._model.l_known

    def free_mask(self) -> NDArray[np.bool_]:
        """Cells known free: ``p <= 1 - known_threshold``."""
        return self._logodds <= -self._model.l_known

    def known_mask(self) -> NDArray[np.bool_]:
        """Cells known free or occupied."""
        return np.abs(self._logodds) >= self._model.l_known

    def unknown_mask(self) -> NDArray[np.bool_]:
        """Cells not yet known: the paper's ``M[m = 0.5]``."""
        return ~self.known_mask()

    def seen_mask(self) -> NDArray[np.bool_]:
        """Cells observed at least once (not reset by :meth:`decay`)."""
        return self._seen.copy()

    def to_occupancy_map(self, source: str = "<occupancy grid>") -> OccupancyMap:
        """The ternary ROS view: -1 unknown, 0 known free, 100 known occupied."""
        occ = np.full(self._frame.shape, UNKNOWN, dtype=np.int8)
        occ[self.free_mask()] = FREE
        occ[self.occupied_mask()] = OCCUPIED
        return OccupancyMap(self._frame, occ, source)
