"""People that walk the true world: a crowd of look-alikes, an evasive target (issue 16).

People occlude nothing and collide with nothing (not with robots, not with each other), but
they move on the free cells of the true map only, at no more than their speed:

- ``static``: they stay where they were placed;
- ``constant-velocity``: a straight line at a random (or given) heading, reflected off walls;
- ``random-waypoints``: to a random free cell of their region along the shortest path, then
  the next one;
- ``evasive``: away from the nearest robot it can see (line of sight on the true map, within
  ``view_range_m``) — of 16 headings, the free one that leaves it farthest from the robots it
  sees — and otherwise wandering as ``random-waypoints``.

**Never through a wall.** Every move is made in sub-steps of at most half a cell along each
axis, and a sub-step is taken only when the whole 2 × 2 block of cells spanned by its start and
end is free: a segment shorter than a cell per axis stays inside that block, so no point of the
way ever lies in an occupied cell. A blocked sub-step ends the move for that step (a waypoint
walker replans, a constant-velocity walker reflects).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from teamsearch.geometry.frame import Frame
from teamsearch.planning.paths import shortest_path

__all__ = ["PeopleMotion", "Walkers"]

PeopleMotion = Literal["static", "constant-velocity", "random-waypoints", "evasive"]
_HEADINGS = 16


class Walkers:
    """People moving on the free cells of a true map; their state changes over time.

    Args:
        free: ``[row, col]`` cells a person may stand on (the true map's free cells).
        frame: the grid's frame.
        starts_xy: ``(N, 2)`` start positions, metres, each on a free cell.
        motion: how they move (module docstring).
        speed_mps: their speed limit, m/s (≥ 0).
        rng: the generator of their choices (headings, waypoints).
        region: the cells waypoints are drawn from (default: ``free``); each must be free.
        view_range_m: ``evasive``: how far a person sees a robot, metres.
        headings_rad: ``constant-velocity``: each person's heading (default: random).

    Raises:
        ValueError: a start off the free cells, a region with no free cell, a bad speed.
    """

    def __init__(self, free: ArrayLike, frame: Frame, starts_xy: ArrayLike, motion: PeopleMotion,
                 speed_mps: float, rng: np.random.Generator, *,
                 region: ArrayLike | None = None, view_range_m: float = 5.0,
                 headings_rad: ArrayLike | None = None) -> None:
        self._free = np.asarray(free, dtype=np.bool_)
        if self._free.shape != frame.shape:
            raise ValueError(f"free mask shape {self._free.shape} != frame shape {frame.shape}")
        if not (math.isfinite(speed_mps) and speed_mps >= 0):
            raise ValueError(f"speed_mps must be finite and >= 0, got {speed_mps}")
        self.frame = frame
        self.motion = motion
        self.speed_mps = float(speed_mps)
        self.view_range_m = float(view_range_m)
        self._rng = rng
        xy = np.array(starts_xy, dtype=np.float64).reshape(-1, 2)
        if len(xy) and not all(self._is_free(p) for p in xy):
            raise ValueError("a person starts off the free cells")
        self._xy = xy
        goals = self._free if region is None else np.asarray(region, bool) & self._free
        self._goals = np.argwhere(goals)
        if len(xy) and motion in ("random-waypoints", "evasive") and len(self._goals) == 0:
            raise ValueError("the region has no free cell for waypoints")
        if headings_rad is None:
            headings = rng.uniform(-math.pi, math.pi, len(xy))
        else:
            headings = np.asarray(headings_rad, dtype=np.float64).reshape(-1)
        self._heading = headings
        self._paths: list[NDArray[np.float64]] = [np.zeros((0, 2)) for _ in range(len(xy))]
        self.fleeing = np.zeros(len(xy), dtype=np.bool_)
        self._turns: list[list[NDArray[np.float64]]] = [[] for _ in range(len(xy))]

    @property
    def trails(self) -> list[NDArray[np.float64]]:
        """Per person, the way walked in the last :meth:`step`: ``(K, 2)`` points from where
        it was to where it is, with every turn between."""
        return [np.array(t, dtype=np.float64).reshape(-1, 2) for t in self._turns]

    @property
    def xy(self) -> NDArray[np.float64]:
        """``(N, 2)`` positions, metres (read-only)."""
        view = self._xy.view()
        view.setflags(write=False)
        return view

    def __len__(self) -> int:
        return len(self._xy)

    # ------------------------------------------------------------------ geometry
    def _cell(self, p: NDArray[np.float64]) -> tuple[int, int] | None:
        c = (p[0] - self.frame.origin_x_m) / self.frame.resolution_m
        r = (p[1] - self.frame.origin_y_m) / self.frame.resolution_m
        ri, ci = math.floor(r), math.floor(c)
        if 0 <= ri < self.frame.rows and 0 <= ci < self.frame.cols:
            return ri, ci
        return None

    def _is_free(self, p: NDArray[np.float64]) -> bool:
        cell = self._cell(p)
        return cell is not None and bool(self._free[cell])

    def _clear_step(self, a: NDArray[np.float64], b: NDArray[np.float64]) -> bool:
        """The 2 × 2 block of cells spanned by ``a`` and ``b`` (at most a cell apart per axis)
        is free."""
        ca, cb = self._cell(a), self._cell(b)
        if ca is None or cb is None:
            return False
        return bool(self._free[min(ca[0], cb[0]):max(ca[0], cb[0]) + 1,
                               min(ca[1], cb[1]):max(ca[1], cb[1]) + 1].all())

    def _walk(self, i: int, direction: NDArray[np.float64], dist_m: float) -> float:
        """Move person ``i`` up to ``dist_m`` along a unit ``direction``; returns the distance
        made (less when a sub-step is blocked)."""
        half = 0.5 * self.frame.resolution_m
        n = max(1, math.ceil(dist_m / half))
        step = direction * (dist_m / n)
        made = 0.0
        for _ in range(n):
            nxt = self._xy[i] + step
            if not self._clear_step(self._xy[i], nxt):
                break
            self._xy[i] = nxt
            made += dist_m / n
        if made > 0 and self._turns[i]:
            self._turns[i].append(self._xy[i].copy())
        return made

    def sees(self, i: int, robot_xy: NDArray[np.float64]) -> bool:
        """Whether person ``i`` sees a robot at ``robot_xy``: within ``view_range_m`` and no
        occupied cell on the segment (sampled every quarter cell)."""
        p = self._xy[i]
        d = float(np.hypot(*(robot_xy - p)))
        if d > self.view_range_m:
            return False
        n = max(2, math.ceil(d / (0.25 * self.frame.resolution_m)) + 1)
        for s in np.linspace(0.0, 1.0, n):
            cell = self._cell(p + s * (robot_xy - p))
            if cell is None or not self._free[cell]:
                return False
        return True

    # ------------------------------------------------------------------ motion
    def step(self, dt_s: float, robots_xy: ArrayLike | None = None) -> None:
        """Move everyone over ``dt_s`` seconds (``robots_xy``: ``(R, 2)``, for ``evasive``)."""
        if self.motion == "static" or self.speed_mps == 0.0 or dt_s <= 0:
            return
        budget = self.speed_mps * dt_s
        robots = np.zeros((0, 2)) if robots_xy is None else np.asarray(
            robots_xy, dtype=np.float64).reshape(-1, 2)
        self._turns = [[p.copy()] for p in self._xy]
        for i in range(len(self._xy)):
            if self.motion == "constant-velocity":
                self._straight(i, budget)
                continue
            if self.motion == "evasive":
                seen = [r for r in robots if self.sees(i, r)]
                self.fleeing[i] = bool(seen)
                if seen:
                    self._flee(i, np.array(seen), budget)
                    self._paths[i] = np.zeros((0, 2))
                    continue
            self._waypoints(i, budget)

    def _straight(self, i: int, budget: float) -> None:
        for _ in range(2):
            d = np.array([math.cos(self._heading[i]), math.sin(self._heading[i])])
            budget -= self._walk(i, d, budget)
            if budget <= 1e-12:
                return
            # reflect off the wall: flip the component(s) whose move alone is blocked
            probe = 0.5 * self.frame.resolution_m
            p = self._xy[i]
            flip_x = not self._clear_step(p, p + np.array([probe * np.sign(d[0]), 0.0]))
            flip_y = not self._clear_step(p, p + np.array([0.0, probe * np.sign(d[1])]))
            if not (flip_x or flip_y):
                flip_x = flip_y = True
            self._heading[i] = math.atan2(-d[1] if flip_y else d[1], -d[0] if flip_x else d[0])

    def _flee(self, i: int, seen: NDArray[np.float64], budget: float) -> None:
        angles = np.linspace(-math.pi, math.pi, _HEADINGS, endpoint=False)
        start = self._xy[i].copy()
        best, best_score = None, -math.inf
        trail, self._turns[i] = self._turns[i], []  # trial moves leave no trail
        for a in angles:
            d = np.array([math.cos(a), math.sin(a)])
            made = self._walk(i, d, budget)
            end = self._xy[i].copy()
            self._xy[i] = start
            if made < 0.5 * budget:
                continue
            score = float(np.min(np.hypot(seen[:, 0] - end[0], seen[:, 1] - end[1])))
            if score > best_score:
                best, best_score = end, score
        self._turns[i] = trail
        if best is not None:
            self._xy[i] = best
            trail.append(best.copy())

    def _waypoints(self, i: int, budget: float) -> None:
        for _ in range(3):
            path = self._paths[i]
            if len(path) == 0:
                path = self._new_path(i)
                if len(path) == 0:
                    return
            while budget > 1e-12 and len(path):
                d = path[0] - self._xy[i]
                n = float(np.hypot(d[0], d[1]))
                if n <= 1e-12:
                    path = path[1:]
                    continue
                go = min(n, budget)
                made = self._walk(i, d / n, go)
                budget -= made
                if made < go - 1e-9:
                    path = np.zeros((0, 2))  # blocked (a corner): plan again
                    break
                if n <= go + 1e-9:
                    path = path[1:]
            self._paths[i] = path
            if budget <= 1e-12:
                return

    def _new_path(self, i: int) -> NDArray[np.float64]:
        start = self._cell(self._xy[i])
        if start is None:
            return np.zeros((0, 2))
        goal = self._goals[int(self._rng.integers(len(self._goals)))]
        path = shortest_path(self._free, start, (int(goal[0]), int(goal[1])))
        if path is None or len(path.cells) < 2:
            return np.zeros((0, 2))
        # from the centre of its own cell (the way there stays in the cell), then cell centre
        # to cell centre: the path never cuts a corner, so every leg's 2 × 2 block is free
        return np.asarray(self.frame.cell_to_world(path.cells), dtype=np.float64)
