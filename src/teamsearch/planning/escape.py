"""Blocking a tracked evader's escape routes (issue 16, item 2): who tracks, who blocks where.

Once a moving target is localised, the robot nearest the belief's mean (by path length on the
known map) keeps tracking it; every other robot goes to a cell the target could flee through.
:func:`escape_goals` finds those cells from what the team believes, cheaply and
deterministically:

1. **predicted mass**: the belief predicted ``horizon_s`` ahead with the team's motion model
   (on a copy; walls respected as in eq. 1);
2. **the leak**: the predicted mass on cells the tracker would not see from the mean (the
   sensor's square view of ``fov_half_width_m`` within ``range_m``, rays stopped by known
   walls) — where the target goes when it leaves the tracker's view;
3. **the evader's side**: the leak weighed by how much nearer the mean a cell is than the
   tracker, ``max(0, d_tracker − d_mean)`` (path lengths on the known map: a target fleeing
   the tracker runs to the far side); when no leaking cell is nearer the mean, the leak;
4. **the cut**: the highest-mass cells of it, each at least ``separation_m`` from the
   tracker's goal and from every goal chosen before (so the blockers close different
   routes), assigned to the other robots by least total path length.

Blockers for which no such cell exists (nothing leaks: the target cannot leave the tracker's
view before the horizon, or the leak is out of reach) get no goal, and the caller converges
them on the mean as before. Cost: two Dijkstra fields, one prediction, one view cast and one
goal-limited Dijkstra per blocker (a few milliseconds on a 100 × 100 grid).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from teamsearch.belief.motion import MotionModel
from teamsearch.planning.paths import distance_field_from, shortest_path_tree, traversal_cost
from teamsearch.planning.types import PlannerConfig, PlanningView, RobotState
from teamsearch.sensing.raycast import visible_cells

__all__ = ["EscapeGoals", "escape_goals"]

_MAX_EXACT_ASSIGNMENT = 4
"""Blockers up to this many are assigned by trying every permutation; more, greedily."""


@dataclass(frozen=True)
class EscapeGoals:
    """Who tracks the target and where the others block.

    Attributes:
        tracker: the robot that keeps tracking (nearest the mean), or None when no robot can
            reach the mean.
        track_cell: the enterable cell nearest the mean (the tracker's goal), ``(row, col)``.
        blocks: ``(robot, cell or None)`` for every other robot, in the order of ``robots``;
            None: no escape cell for it.
        leak_mass: the predicted belief mass outside the tracker's view (0–1).
        evader_side: the blocking cells were drawn from the evader's side of the leak (not
            from the whole leak).
    """

    tracker: str | None
    track_cell: tuple[int, int] | None
    blocks: tuple[tuple[str, tuple[int, int] | None], ...]
    leak_mass: float
    evader_side: bool

    def goal_of(self, robot: str) -> tuple[int, int] | None:
        """The robot's blocking cell (None for the tracker and for a robot with none)."""
        return dict(self.blocks).get(robot)


def escape_goals(
    view: PlanningView,
    robots: Sequence[RobotState],
    probabilities: NDArray[np.float64],
    motion: MotionModel,
    config: PlannerConfig,
    *,
    horizon_s: float = 4.0,
    separation_m: float | None = None,
) -> EscapeGoals:
    """The tracker and the blocking cells of a team tracking a target (module docstring).

    Args:
        view: the planning view (its known map; unknown cells count as free).
        robots: the team (the tracker is one of them).
        probabilities: the target belief on ``view.frame``.
        motion: the team's motion model of the target (its prediction over ``horizon_s``).
        config: the planner's settings (inflation, unknown cost) the paths are planned with.
        horizon_s: how far ahead the belief is predicted, s (> 0).
        separation_m: the least distance between two goals, m (None: the largest ``range_m``
            of the team).

    >>> from teamsearch.belief.motion import RandomWalkMotion
    >>> from teamsearch.geometry import Frame
    >>> from teamsearch.planning.types import RobotSpec
    >>> occ = np.zeros((20, 40), np.int8)
    >>> v = PlanningView.from_arrays(Frame(0, 0, 0.5, 20, 40), occ)
    >>> spec = lambda n: RobotSpec(n, 1.0, 1.0, 1.5, 0.0, 1)
    >>> team = [RobotState(spec("a"), 4.0, 5.0), RobotState(spec("b"), 1.0, 5.0)]
    >>> p = np.zeros((20, 40)); p[10, 10] = 1.0  # the target at (5.25, 5.25)
    >>> g = escape_goals(v, team, p, RandomWalkMotion(0.5), PlannerConfig(), horizon_s=8.0)
    >>> g.tracker, g.evader_side, g.goal_of("b")[1] > 10  # b blocks beyond the target
    ('a', True, True)
    """
    if not horizon_s > 0 or not math.isfinite(horizon_s):
        raise ValueError(f"horizon_s must be > 0, got {horizon_s}")
    frame = view.frame
    names = [r.name for r in robots]
    p = np.asarray(probabilities, dtype=np.float64)
    if p.shape != frame.shape:
        raise ValueError(f"probabilities have shape {p.shape}, the frame {frame.shape}")
    inflation = (max((r.spec.radius_m for r in robots), default=0.0)
                 if config.inflation_radius_m is None else config.inflation_radius_m)
    cost = traversal_cost(view.known, inflation_radius_m=inflation,
                          unknown_cost=config.unknown_cost, frame_is_wall=config.frame_is_wall)
    passable = view.known.passable(unknown_is_free=True)
    enterable = passable & np.isfinite(cost)
    none = EscapeGoals(None, None, tuple((n, None) for n in names), 0.0, False)
    total = float(p.sum())
    if not robots or not enterable.any() or not total > 0:
        return none
    xs, ys = frame.cell_centers()
    mx, my = float((p * xs).sum() / total), float((p * ys).sum() / total)
    d2 = np.where(enterable, (xs - mx) ** 2 + (ys - my) ** 2, math.inf)
    mr, mc = (int(v) for v in np.unravel_index(int(np.argmin(d2)), d2.shape))
    track_cell = (mr, mc)
    res = frame.resolution_m
    from_mean = distance_field_from(passable, track_cell, cost=cost) * res
    cells, inside = frame.world_to_cell_masked(np.array([r.xy for r in robots], np.float64))
    robot_cells = [(int(c[0]), int(c[1])) if ok else None for c, ok in zip(cells, inside)]
    to_mean = [from_mean[c] if c is not None else math.inf for c in robot_cells]
    best = int(np.argmin(to_mean))  # ties: the first robot in ``robots``
    if not math.isfinite(to_mean[best]):
        return none
    tracker = robots[best]
    others = [i for i in range(len(robots)) if i != best]
    blocks: dict[str, tuple[int, int] | None] = {n: None for n in names if n != tracker.name}

    # 1. predicted mass; 2. the leak beyond the tracker's view from the mean
    allowed = passable & ~view.known.occupied_mask
    pred = np.asarray(motion.transition(np.where(allowed, p / total, 0.0), frame, horizon_s,
                                        allowed), dtype=np.float64)
    pred = np.where(allowed & np.isfinite(pred), np.maximum(pred, 0.0), 0.0)
    if pred.sum() > 0:
        pred /= pred.sum()
    seen = np.zeros(frame.shape, dtype=bool)
    vis, _ = visible_cells(view.known.occupied_mask, frame, float(xs[mr, mc]),
                           float(ys[mr, mc]), tracker.spec.fov_half_width_m,
                           tracker.spec.range_m)
    seen[vis[:, 0], vis[:, 1]] = True
    leak = np.where(seen | ~enterable | ~np.isfinite(from_mean), 0.0, pred)
    leak_mass = float(leak.sum())
    # 3. the evader's side: where the target gets before the tracker
    score, evader_side = leak, False
    tracker_cell = robot_cells[best]
    if tracker_cell is not None and leak_mass > 0:
        with np.errstate(invalid="ignore"):  # inf - inf where neither reaches
            ahead = distance_field_from(passable, tracker_cell, cost=cost) * res - from_mean
        side = np.where(np.isfinite(ahead), np.maximum(ahead, 0.0), 0.0)
        if (leak * side).sum() > 0:
            score, evader_side = leak * side, True
    if not others or not leak_mass > 0:
        return EscapeGoals(tracker.name, track_cell, tuple(blocks.items()), leak_mass, False)
    # 4. the best-separated high-mass cells
    sep = (max(r.spec.range_m for r in robots) if separation_m is None else separation_m)
    flat = np.flatnonzero(score > 0)
    order = flat[np.lexsort((flat, -score.ravel()[flat]))]
    cand = np.stack(np.unravel_index(order, frame.shape), axis=1)
    chosen: list[tuple[int, int]] = []
    taken = [track_cell]
    for r, c in cand:
        if len(chosen) == len(others):
            break
        if all((r - a) ** 2 + (c - b) ** 2 >= (sep / res) ** 2 for a, b in taken):
            chosen.append((int(r), int(c)))
            taken.append((int(r), int(c)))
    assigned = _assign([robot_cells[i] for i in others], chosen, passable, cost)
    for i, goal in zip(others, assigned):
        blocks[robots[i].name] = goal
    return EscapeGoals(tracker.name, track_cell, tuple(blocks.items()), leak_mass, evader_side)


def _assign(
    starts: Sequence[tuple[int, int] | None], goals: Sequence[tuple[int, int]],
    passable: NDArray[np.bool_], cost: NDArray[np.float64],
) -> list[tuple[int, int] | None]:
    """Each start's goal (or None), the goals used at most once, least total path length
    first, then the most goals reached (exact for a few starts, greedy beyond)."""
    if not goals:
        return [None] * len(starts)
    g = np.array(goals, dtype=np.int64)
    dist = np.full((len(starts), len(goals)), math.inf)
    for i, s in enumerate(starts):
        if s is None:
            continue
        dist[i] = shortest_path_tree(passable, s, goals=g, cost=cost).distance_at(g)
    n, k = dist.shape
    if n <= _MAX_EXACT_ASSIGNMENT:
        best: tuple[int, float, tuple[int | None, ...]] | None = None
        slots: list[int | None] = [*range(k), *([None] * n)]
        for perm in itertools.permutations(slots, n):
            used = [(i, j) for i, j in enumerate(perm) if j is not None]
            if any(not math.isfinite(dist[i, j]) for i, j in used):
                continue
            key = (-len(used), float(sum(dist[i, j] for i, j in used)), perm)
            if best is None or key[:2] < best[:2]:
                best = key
        picks = best[2] if best is not None else (None,) * n
    else:
        free: set[int] = set(range(k))
        out: list[int | None] = [None] * n
        for flat in np.argsort(dist, axis=None, kind="stable"):
            i, j = divmod(int(flat), k)
            if out[i] is None and j in free and math.isfinite(dist[i, j]):
                out[i] = j
                free.discard(j)
        picks = tuple(out)
    return [goals[j] if j is not None else None for j in picks]
