"""What a grid search returns: :class:`GridPath` (a path of cells with its length and cost) and
:class:`SearchTree` (one Dijkstra search's distances and shortest-path tree), and the cell
checks the searches share. The searches themselves are in :mod:`teamsearch.planning.paths`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from teamsearch.errors import OutOfBoundsError
from teamsearch.geometry.frame import Frame
from teamsearch.planning import _kernels

__all__ = ["SQRT2", "GridPath", "SearchTree"]

SQRT2: float = math.sqrt(2.0)
"""Length of a diagonal step, in cells."""


def _readonly(a: NDArray[np.generic]) -> None:
    a.setflags(write=False)


@dataclass(frozen=True)
class GridPath:
    """A path of grid cells, start and goal included.

    Attributes:
        cells: ``(N, 2)`` int64 ``(row, col)`` cells, ``N ≥ 1``; consecutive cells are king moves.
            Stored read-only.
        length: geometric length in cells, ``n_straight + √2 · n_diagonal`` (multiply by
            ``Frame.resolution_m`` for metres).
        cost: the search cost ``Σ |u v| · (c[u] + c[v]) / 2`` of the path (see the module
            docstring); when omitted (NaN) it equals ``length``, as without a cost grid.

    >>> p = GridPath(np.array([[0, 0], [1, 1], [1, 2]]), 1.0 + SQRT2)
    >>> p.start, p.goal, round(p.length, 4), p.cost == p.length
    ((0, 0), (1, 2), 2.4142, True)
    >>> p.cumulative_length().round(4).tolist()
    [0.0, 1.4142, 2.4142]
    """

    cells: NDArray[np.int64]
    length: float
    cost: float = field(default=math.nan)

    def __post_init__(self) -> None:
        cells = np.array(self.cells, dtype=np.int64, copy=True)
        if cells.ndim != 2 or cells.shape[1] != 2 or cells.shape[0] < 1:
            raise ValueError(f"cells must have shape (N >= 1, 2), got {np.shape(self.cells)}")
        _readonly(cells)
        object.__setattr__(self, "cells", cells)
        object.__setattr__(self, "length", float(self.length))
        cost = self.length if math.isnan(self.cost) else float(self.cost)
        object.__setattr__(self, "cost", cost)

    @classmethod
    def from_cells(cls, cells: ArrayLike, cost: NDArray[np.float64] | None = None) -> GridPath:
        """Build a path from its cells, computing the length (and the cost on a cost grid).

        Raises:
            ValueError: a step is not a king move.

        >>> GridPath.from_cells([[2, 2], [2, 3], [3, 4]]).length == 1 + SQRT2
        True
        """
        c = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        d = np.abs(np.diff(c, axis=0))
        if len(d) and np.any(d.max(axis=1) != 1):
            raise ValueError("consecutive cells must be king moves (8-neighbours)")
        step = np.where(d.sum(axis=1) == 2, SQRT2, 1.0)
        length = float(step.sum())
        if cost is None:
            return cls(c, length)
        cc = np.asarray(cost, dtype=np.float64)[c[:, 0], c[:, 1]]
        return cls(c, length, float(np.sum(step * 0.5 * (cc[:-1] + cc[1:]))))

    @property
    def start(self) -> tuple[int, int]:
        """``(row, col)`` of the first cell."""
        return int(self.cells[0, 0]), int(self.cells[0, 1])

    @property
    def goal(self) -> tuple[int, int]:
        """``(row, col)`` of the last cell."""
        return int(self.cells[-1, 0]), int(self.cells[-1, 1])

    def __len__(self) -> int:
        """Number of cells ``N``."""
        return int(self.cells.shape[0])

    def length_m(self, frame: Frame) -> float:
        """Length in metres on ``frame``."""
        return self.length * frame.resolution_m

    def cumulative_length(self) -> NDArray[np.float64]:
        """Arc length in cells at each cell, ``(N,)``, from 0 to :attr:`length`."""
        d = np.abs(np.diff(self.cells, axis=0))
        step = np.where(d.sum(axis=1) == 2, SQRT2, 1.0)
        return np.concatenate([[0.0], np.cumsum(step)])

    def corner_cells(self) -> NDArray[np.int64]:
        """The start, the cells where the direction changes and the goal, ``(M, 2)``.

        The same path with collinear intermediate cells removed: good waypoints.

        >>> GridPath.from_cells([[0, 0], [0, 1], [0, 2], [1, 3]]).corner_cells().tolist()
        [[0, 0], [0, 2], [1, 3]]
        """
        c = self.cells
        if len(c) <= 2:
            return c.copy()
        d = np.diff(c, axis=0)
        turn = np.any(d[1:] != d[:-1], axis=1)
        keep = np.concatenate([[True], turn, [True]])
        corners: NDArray[np.int64] = c[keep]
        return corners

    def to_world(self, frame: Frame) -> NDArray[np.float64]:
        """World ``[x, y]`` of the cell centres, ``(N, 2)`` metres."""
        return frame.cell_to_world(self.cells)


@dataclass(frozen=True, eq=False)
class SearchTree:
    """The result of one Dijkstra search from a start: distances and the shortest-path tree.

    Stored compactly (the ``K`` settled cells only), so a search that stopped early costs
    ``O(K)``, not ``O(rows · cols)``; the full grids :attr:`distance` and :attr:`parent` are
    built on first access. Prefer :meth:`distance_at`, :meth:`path_to` and :meth:`paths_to`.

    Attributes:
        start: ``(row, col)`` of the search's start.
        shape: ``(rows, cols)`` of the searched grid.
        settled: ``(K,)`` int64 flat indices ``row * cols + col`` of the settled cells, in the
            order they were settled: by unit buckets of distance (``⌊d⌋`` non-decreasing; within
            a bucket, any order). Read-only.
        settled_distance: ``(K,)`` their shortest-path costs (lengths in cells without a cost
            grid). Read-only.
        settled_parent: ``(K,)`` int64 flat index of each one's predecessor (the start is its
            own). Read-only.

    >>> from teamsearch.planning.paths import shortest_path_tree
    >>> free = np.ones((3, 4), dtype=bool)
    >>> tree = shortest_path_tree(free, (0, 0))
    >>> round(float(tree.distance[2, 3]), 6), tree.distance_at([[2, 3]]).round(6).tolist()
    (3.828427, [3.828427])
    >>> path = tree.path_to((2, 3))
    >>> path.start, path.goal, len(path), round(path.length, 6)
    ((0, 0), (2, 3), 4, 3.828427)
    """

    start: tuple[int, int]
    shape: tuple[int, int]
    settled: NDArray[np.int64]
    settled_distance: NDArray[np.float64]
    settled_parent: NDArray[np.int64]

    @cached_property
    def _sorted(self) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.int64]]:
        """Settled cells sorted by flat index, with their distances and parents."""
        by_cell = np.argsort(self.settled, kind="stable")
        return self.settled[by_cell], self.settled_distance[by_cell], self.settled_parent[by_cell]

    @cached_property
    def distance(self) -> NDArray[np.float64]:
        """``(rows, cols)`` float grid of the shortest-path costs; ``inf`` where the search did not
        settle the cell (unreachable, beyond ``max_length``, or not needed once all goals were
        settled). Read-only; built on first access."""
        d = np.full(self.shape[0] * self.shape[1], np.inf)
        d[self.settled] = self.settled_distance
        d = d.reshape(self.shape)
        _readonly(d)
        return d

    @cached_property
    def parent(self) -> NDArray[np.int64]:
        """``(rows, cols)`` int64 grid of each settled cell's predecessor (flat index; the start
        is its own); -1 where not settled. Read-only; built on first access."""
        p = np.full(self.shape[0] * self.shape[1], -1, dtype=np.int64)
        p[self.settled] = self.settled_parent
        p = p.reshape(self.shape)
        _readonly(p)
        return p

    @property
    def reached_mask(self) -> NDArray[np.bool_]:
        """Cells with a known shortest path (finite :attr:`distance`)."""
        m = np.zeros(self.shape[0] * self.shape[1], dtype=bool)
        m[self.settled] = True
        return m.reshape(self.shape)

    def distance_at(self, cells: ArrayLike) -> NDArray[np.float64]:
        """Distances ``(G,)`` of ``(G, 2)`` cells (``inf`` where not settled), in ``O(G log K)``.

        Raises:
            OutOfBoundsError: a cell is off the grid.
        """
        c = _cells(cells, self.shape, "cells")
        keys, dist, _ = self._sorted
        flat = c[:, 0] * self.shape[1] + c[:, 1]
        if keys.size == 0:
            return np.full(flat.size, np.inf)
        i = np.minimum(np.searchsorted(keys, flat), keys.size - 1)
        return np.where(keys[i] == flat, dist[i], np.inf)

    def path_to(self, cell: ArrayLike) -> GridPath | None:
        """The shortest path from :attr:`start` to ``cell``, or ``None`` if it was not settled.

        Raises:
            OutOfBoundsError: ``cell`` is off the grid.
        """
        r, c = _cell(cell, self.shape, "cell")
        d = float(self.distance_at([[r, c]])[0])
        if not math.isfinite(d):
            return None
        cols = self.shape[1]
        keys, _, parents = self._sorted
        start = self.start[0] * cols + self.start[1]
        return _path(parents, keys, cols, start, r * cols + c, d)

    def paths_to(self, cells: ArrayLike) -> tuple[GridPath | None, ...]:
        """:meth:`path_to` for each cell of ``(G, 2)`` cells."""
        return tuple(self.path_to(c) for c in _cells(cells, self.shape, "goals"))


def _cell(cell: ArrayLike, shape: tuple[int, int], what: str) -> tuple[int, int]:
    a = np.asarray(cell)
    if a.shape != (2,) or not (
        np.issubdtype(a.dtype, np.integer) or np.all(np.equal(np.floor(a), a))
    ):
        raise ValueError(f"{what} must be a (row, col) pair of integers, got {cell!r}")
    r, c = int(a[0]), int(a[1])
    if not (0 <= r < shape[0] and 0 <= c < shape[1]):
        raise OutOfBoundsError(f"{what} ({r}, {c}) is outside the grid {shape}")
    return r, c


def _cells(cells: ArrayLike, shape: tuple[int, int], what: str) -> NDArray[np.int64]:
    a = np.asarray(cells)
    if a.size == 0:
        return np.empty((0, 2), dtype=np.int64)
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"{what} must have shape (G, 2), got {a.shape}")
    if not np.issubdtype(a.dtype, np.integer) and not np.all(np.equal(np.floor(a), a)):
        raise ValueError(f"{what} must be integer cells")
    a = a.astype(np.int64)
    inside = (a[:, 0] >= 0) & (a[:, 0] < shape[0]) & (a[:, 1] >= 0) & (a[:, 1] < shape[1])
    if not np.all(inside):
        bad = a[~inside][0]
        raise OutOfBoundsError(f"{what}: cell ({bad[0]}, {bad[1]}) is outside the grid {shape}")
    return a


def _path(
    parents: NDArray[np.signedinteger[Any]],
    keys: NDArray[np.int64],
    cols: int,
    start: int,
    goal: int,
    cost: float,
) -> GridPath:
    cells, n_diag = _kernels.trace(parents, keys, cols, start, goal)
    n_steps = cells.shape[0] - 1
    return GridPath(cells, (n_steps - n_diag) + n_diag * SQRT2, cost)
