"""Information gain of a sampled path, eq. (7) of Kim, Gupta & Sentis.

    IG(s) = Σ_{j ∈ ∪_i FOV(s^i) \\ C} v_j

where s^i are the path samples (:mod:`teamsearch.planning.reparam`), FOV(s^i) the square field of
view centred on the sample's cell, C the cells already claimed by higher-ranked robots' chosen
paths and v_j the per-cell value:

- ``occupancy`` objective (the paper): v_j = H(m_j) = −p log₂ p − (1−p) log₂(1−p), bits;
- ``target`` objective: v_j = Pd · p(x = j), the target-belief mass the path would observe
  times the detection probability (the expected probability of detecting the target).

Each cell counts once even when several samples see it (the union, not the sum the paper's
approximation writes, which double counts overlapping squares). By default the FOV is the
sensor's square WITHOUT occlusion: planning is optimistic about what walls hide, as in the paper.

Occlusion (optional, ``PlannerConfig.occlusion``): a cell of a square then counts only if the
segment between the centres of the sample's cell and of it crosses no known-occupied cell (the
ray test of :mod:`teamsearch.sensing.raycast`, so an obstacle is seen and what lies behind it is
not); it is evaluated by painting a stamp grid, O(K·(2h+1)²·h).

The square of half-width h cells around cell (r, c) is rows r−h..r+h × cols c−h..c+h clipped to
the grid, with h = ⌊fov_half_width_m / resolution_m⌋ (cells whose centre is within the half-width).

Evaluation uses per-row prefix sums P[r, c] = Σ_{c' < c} v_{r,c'}·[not claimed]: a candidate's
union is merged row by row into disjoint column intervals, each summed in O(1), so one candidate
costs O(K·(2h+1)) for K samples instead of O(K·(2h+1)²) cell visits.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from teamsearch.sensing.raycast import _ray_clear  # the sensor's own ray test, for consistency

__all__ = ["ClaimLedger", "fov_half_width_cells", "fov_mask", "information_gain"]


def fov_half_width_cells(fov_half_width_m: float, resolution_m: float) -> int:
    """h = ⌊fov_half_width_m / resolution_m⌋ (tolerant to rounding), cells.

    >>> fov_half_width_cells(1.0, 0.5), fov_half_width_cells(0.3, 0.1)
    (2, 3)
    """
    if not (math.isfinite(fov_half_width_m) and fov_half_width_m >= 0):
        raise ValueError(f"fov_half_width_m must be finite and ≥ 0, got {fov_half_width_m!r}")
    return math.floor(fov_half_width_m / resolution_m + 1e-9)


def _as_cells(samples_cells: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    c = np.asarray(samples_cells, dtype=np.int64).reshape(-1, 2)
    order = np.argsort(c[:, 1], kind="stable")  # kernels expect samples sorted by column
    return np.ascontiguousarray(c[order, 0]), np.ascontiguousarray(c[order, 1])


@nb.njit(cache=True)
def _row_prefix(value: NDArray[np.float64], claimed: NDArray[np.bool_]) -> NDArray[np.float64]:
    rows, cols = value.shape
    p = np.zeros((rows, cols + 1))
    for r in range(rows):
        acc = 0.0
        for c in range(cols):
            if not claimed[r, c]:
                acc += value[r, c]
            p[r, c + 1] = acc
    return p


@nb.njit(cache=True)
def _union_gain(
    prefix: NDArray[np.float64], rs: NDArray[np.int64], cs: NDArray[np.int64], h: int
) -> float:
    """Σ over the union of squares of prefix-row differences; samples sorted by column."""
    rows = prefix.shape[0]
    cols = prefix.shape[1] - 1
    k = rs.size
    if k == 0:
        return 0.0
    r0 = max(0, rs.min() - h)
    r1 = min(rows - 1, rs.max() + h)
    total = 0.0
    for r in range(r0, r1 + 1):
        lo_run = -1
        hi_run = -2
        for i in range(k):
            if abs(r - rs[i]) > h:
                continue
            lo = max(0, cs[i] - h)
            hi = min(cols - 1, cs[i] + h)
            if lo > hi:
                continue
            if lo > hi_run + 1:
                if hi_run >= lo_run >= 0:
                    total += prefix[r, hi_run + 1] - prefix[r, lo_run]
                lo_run = lo
                hi_run = hi
            elif hi > hi_run:
                hi_run = hi
        if hi_run >= lo_run >= 0:
            total += prefix[r, hi_run + 1] - prefix[r, lo_run]
    return total


@nb.njit(cache=True)
def _gains_batch(
    prefix: NDArray[np.float64], cells: NDArray[np.int64], offsets: NDArray[np.int64], h: int
) -> NDArray[np.float64]:
    """IG of each candidate ``k`` whose sample cells are ``cells[offsets[k]:offsets[k+1]]``."""
    n = offsets.size - 1
    out = np.zeros(n)
    for k in range(n):
        a, b = offsets[k], offsets[k + 1]
        if b <= a:
            continue
        sub = cells[a:b]
        order = np.argsort(sub[:, 1])
        out[k] = _union_gain(prefix, sub[order, 0].copy(), sub[order, 1].copy(), h)
    return out


@nb.njit(cache=True)
def _paint_union(
    mask: NDArray[np.bool_], rs: NDArray[np.int64], cs: NDArray[np.int64], h: int
) -> None:
    rows, cols = mask.shape
    for i in range(rs.size):
        for r in range(max(0, rs[i] - h), min(rows, rs[i] + h + 1)):
            for c in range(max(0, cs[i] - h), min(cols, cs[i] + h + 1)):
                mask[r, c] = True


@nb.njit(cache=True)
def _claim(
    prefix: NDArray[np.float64], claimed: NDArray[np.bool_], value: NDArray[np.float64],
    rs: NDArray[np.int64], cs: NDArray[np.int64], h: int,
) -> None:
    """Mark the union claimed and rebuild the prefix rows it touches."""
    if rs.size == 0:
        return
    _paint_union(claimed, rs, cs, h)
    rows, cols = value.shape
    c0 = max(0, cs.min() - h)
    for r in range(max(0, rs.min() - h), min(rows, rs.max() + h + 1)):
        acc = prefix[r, c0]
        for c in range(c0, cols):
            if not claimed[r, c]:
                acc += value[r, c]
            prefix[r, c + 1] = acc


@nb.njit(cache=True)
def _visible_union(
    occupied: NDArray[np.bool_], rs: NDArray[np.int64], cs: NDArray[np.int64], h: int,
    stamp: NDArray[np.int64], mark: int, value: NDArray[np.float64],
    claimed: NDArray[np.bool_], paint: bool,
) -> float:
    """Σ value over the cells of the squares visible from their sample (each once), skipping
    claimed cells; with ``paint`` the visible cells are marked claimed instead."""
    rows, cols = occupied.shape
    total = 0.0
    for i in range(rs.size):
        r0, c0 = rs[i], cs[i]
        for r in range(max(0, r0 - h), min(rows, r0 + h + 1)):
            for c in range(max(0, c0 - h), min(cols, c0 + h + 1)):
                if stamp[r, c] == mark:
                    continue
                if (r != r0 or c != c0) and not _ray_clear(
                        occupied, c0 + 0.5, r0 + 0.5, r0, c0, r, c, c + 0.5, r + 0.5):
                    continue
                stamp[r, c] = mark
                if paint:
                    claimed[r, c] = True
                elif not claimed[r, c]:
                    total += value[r, c]
    return total


@nb.njit(cache=True)
def _visible_gains_batch(
    occupied: NDArray[np.bool_], cells: NDArray[np.int64], offsets: NDArray[np.int64], h: int,
    stamp: NDArray[np.int64], mark0: int, value: NDArray[np.float64],
    claimed: NDArray[np.bool_],
) -> NDArray[np.float64]:
    n = offsets.size - 1
    out = np.zeros(n)
    for k in range(n):
        a, b = offsets[k], offsets[k + 1]
        out[k] = _visible_union(occupied, cells[a:b, 0].copy(), cells[a:b, 1].copy(), h, stamp,
                                mark0 + k, value, claimed, False)
    return out


def fov_mask(
    samples_cells: ArrayLike, half_width_cells: int, shape: tuple[int, int]
) -> NDArray[np.bool_]:
    """Union of the FOV squares of half-width h around the sample cells, as a boolean grid.

    >>> fov_mask([[1, 1]], 1, (3, 4)).astype(int).tolist()
    [[1, 1, 1, 0], [1, 1, 1, 0], [1, 1, 1, 0]]
    """
    if half_width_cells < 0:
        raise ValueError(f"half_width_cells must be ≥ 0, got {half_width_cells!r}")
    mask = np.zeros(shape, dtype=bool)
    rs, cs = _as_cells(samples_cells)
    _paint_union(mask, rs, cs, int(half_width_cells))
    return mask


def information_gain(
    samples_cells: ArrayLike,
    half_width_cells: int,
    value_grid: NDArray[np.float64],
    claimed_mask: NDArray[np.bool_] | None = None,
    occupied_mask: NDArray[np.bool_] | None = None,
) -> float:
    """IG(s): the value summed over the union of FOV squares, skipping claimed cells.

    With ``occupied_mask`` (the known obstacles) a cell of a square counts only if the segment
    from the sample's cell centre to its centre crosses no occupied cell before it (an obstacle
    is seen, what lies behind it is not): the occlusion-aware, less optimistic variant.

    Args:
        samples_cells: ``(K, 2)`` ``[row, col]`` of the path samples.
        half_width_cells: h, the FOV half-width in cells (≥ 0).
        value_grid: per-cell value v_j ≥ 0 (entropy in bits, or target mass).
        claimed_mask: cells already claimed by higher-ranked robots, or None.

    Returns:
        IG in the unit of ``value_grid`` (bits for entropy), ≥ 0.

    >>> v = np.ones((4, 4))
    >>> information_gain([[1, 1], [1, 2]], 1, v)   # two overlapping 3x3 squares: 12 cells
    12.0
    >>> claimed = np.zeros((4, 4), bool); claimed[0, :] = True
    >>> information_gain([[1, 1], [1, 2]], 1, v, claimed)
    8.0
    """
    value = np.ascontiguousarray(value_grid, dtype=np.float64)
    if half_width_cells < 0:
        raise ValueError(f"half_width_cells must be ≥ 0, got {half_width_cells!r}")
    claimed = (
        np.zeros(value.shape, dtype=bool) if claimed_mask is None
        else np.ascontiguousarray(claimed_mask, dtype=bool)
    )
    if claimed.shape != value.shape:
        raise ValueError(f"claimed_mask shape {claimed.shape} != value shape {value.shape}")
    rs, cs = _as_cells(samples_cells)
    if occupied_mask is not None:
        occ = np.ascontiguousarray(occupied_mask, dtype=bool)
        if occ.shape != value.shape:
            raise ValueError(f"occupied_mask shape {occ.shape} != value shape {value.shape}")
        stamp = np.zeros(value.shape, dtype=np.int64)
        return float(_visible_union(occ, rs, cs, int(half_width_cells), stamp, 1, value,
                                    claimed, False))
    return float(_union_gain(_row_prefix(value, claimed), rs, cs, int(half_width_cells)))


class ClaimLedger:
    """The cells claimed so far during one team plan, with fast IG queries.

    Holds the row prefix sums of the value grid with claimed cells zeroed; :meth:`claim` adds a
    chosen path's FOV union and rebuilds only the rows it touches. With ``occupied`` (known
    obstacles) the FOV is clipped by line of sight instead (see :func:`information_gain`),
    evaluated by painting a stamp grid. Used inside one planning call; the value grid is
    copied, never modified.

    >>> led = ClaimLedger(np.ones((4, 4)))
    >>> led.gain([[1, 1]], 1)
    9.0
    >>> led.claim([[1, 1]], 1); led.gain([[1, 2]], 1)
    3.0
    >>> wall = np.zeros((4, 4), bool); wall[:, 2] = True
    >>> ClaimLedger(np.ones((4, 4)), occupied=wall).gain([[1, 1]], 2)  # cols 0-1 + wall (1, 2)
    9.0
    """

    def __init__(
        self, value_grid: NDArray[np.float64], occupied: NDArray[np.bool_] | None = None
    ) -> None:
        self.value = np.array(value_grid, dtype=np.float64, copy=True, order="C")
        if self.value.ndim != 2:
            raise ValueError("value_grid must be 2-D")
        if self.value.size and (not np.all(np.isfinite(self.value)) or self.value.min() < 0):
            raise ValueError("value_grid must be finite and ≥ 0")
        self.claimed = np.zeros(self.value.shape, dtype=bool)
        self.occupied = None if occupied is None else np.ascontiguousarray(occupied, dtype=bool)
        if self.occupied is not None:
            if self.occupied.shape != self.value.shape:
                raise ValueError(f"occupied shape {self.occupied.shape} != value shape "
                                 f"{self.value.shape}")
            self._stamp = np.zeros(self.value.shape, dtype=np.int64)
            self._mark = 0
        else:
            self._prefix = _row_prefix(self.value, self.claimed)

    def reweighted(self, weights: NDArray[np.float64]) -> ClaimLedger:
        """A new ledger on ``value · weights`` with the cells claimed so far (this one is
        unchanged; claims made on either are not seen by the other).

        >>> led = ClaimLedger(np.ones((2, 3))); led.claim([[0, 0]], 0)
        >>> led.reweighted(np.full((2, 3), 0.5)).gain([[0, 1], [1, 1]], 1)
        2.5
        """
        w = np.asarray(weights, dtype=np.float64)
        if w.shape != self.value.shape:
            raise ValueError(f"weights shape {w.shape} != value shape {self.value.shape}")
        out = ClaimLedger(self.value * w, self.occupied)
        out.claimed = self.claimed.copy()
        if self.occupied is None:
            out._prefix = _row_prefix(out.value, out.claimed)
        return out

    def _marks(self, n: int) -> int:
        first = self._mark + 1
        self._mark += n
        return first

    def gain(self, samples_cells: ArrayLike, half_width_cells: int) -> float:
        """IG of the samples given the cells claimed so far."""
        rs, cs = _as_cells(samples_cells)
        h = int(half_width_cells)
        if self.occupied is not None:
            return float(_visible_union(self.occupied, rs, cs, h, self._stamp, self._marks(1),
                                        self.value, self.claimed, False))
        return float(_union_gain(self._prefix, rs, cs, h))

    def gains(
        self, cells: NDArray[np.int64], offsets: NDArray[np.int64], half_width_cells: int
    ) -> NDArray[np.float64]:
        """IG of many candidates at once: candidate k's samples are
        ``cells[offsets[k]:offsets[k+1]]``."""
        c = np.ascontiguousarray(cells, dtype=np.int64).reshape(-1, 2)
        o = np.ascontiguousarray(offsets, dtype=np.int64)
        h = int(half_width_cells)
        if self.occupied is not None:
            return _visible_gains_batch(self.occupied, c, o, h, self._stamp,
                                        self._marks(max(o.size - 1, 0)), self.value,
                                        self.claimed)
        return _gains_batch(self._prefix, c, o, h)

    def claim(self, samples_cells: ArrayLike, half_width_cells: int) -> None:
        """Add the FOV union of the samples to the claimed cells."""
        rs, cs = _as_cells(samples_cells)
        h = int(half_width_cells)
        if self.occupied is not None:
            _visible_union(self.occupied, rs, cs, h, self._stamp, self._marks(1), self.value,
                           self.claimed, True)
            return
        _claim(self._prefix, self.claimed, self.value, rs, cs, h)
