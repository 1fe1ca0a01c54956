"""Baseline team planners with the same :class:`~teamsearch.planning.types.Planner` interface.

Every baseline reuses the candidate machinery of :mod:`teamsearch.planning.candidates` (same
goals, same cost-aware multi-goal search, same IG and utility bookkeeping, so the numbers in
their plans are comparable); only the choice differs:

- ``nearest-frontier``: each robot goes to its nearest reachable frontier goal (shortest path),
  no coordination (Yamauchi 1998). Without frontiers it falls back to decomposition waypoints.
- ``coordinated-frontier`` (Burgard, Moors, Stachniss & Schneider, IEEE T-RO 21(3), 2005):
  robots in rank order pick argmax_t U_t − β·V_t, with V_t the path length normalised by the
  robot's longest candidate and β = 1; each target starts at U_t = 1 and after a robot picks t,
  every target t' loses P(‖t − t'‖) = max(0, 1 − ‖t − t'‖ / range) of utility (the probability
  that t' is seen from t, with the robot's sensor range).
- ``random-frontier``: a uniformly random reachable frontier goal (uses the rng).
- ``lawnmower``: a boustrophedon sweep: robots in rank order take the next decomposition cell in
  sweep order (see :mod:`~teamsearch.planning.decomposition`) that they can reach, and their path
  zig-zags through it in lanes 2h+1 cells apart (h the FOV half-width), staying inside the cell.
- ``independent`` is :class:`~teamsearch.planning.hierarchical.HierarchicalPlanner` with
  ``coordinate=False``.

Like the default planner, every baseline never gives up early (``PlannerConfig.fallback``, on
by default): a robot whose goals are all unreachable takes the default planner's fallback
candidates (its goals on finer, less inflated grids, else a view of an unsearched cell next to
a frontier), chosen by the baseline's own rule. So a baseline ends ``exhausted`` only when no
reachable view of an unsearched cell is left, as the default does, and the benchmarks compare
choices, not which planner gives up first.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from teamsearch.planning.candidates import PlanContext, plan_from_candidate
from teamsearch.planning.decomposition import DecompCell
from teamsearch.planning.information import ClaimLedger
from teamsearch.planning.types import (
    Candidate,
    CandidateKind,
    PlannerConfig,
    PlanningView,
    RobotPlan,
    RobotState,
    TeamPlan,
)

__all__ = [
    "CoordinatedFrontierPlanner",
    "LawnmowerPlanner",
    "NearestFrontierPlanner",
    "RandomFrontierPlanner",
    "boustrophedon_cells",
]

_BURGARD_BETA = 1.0


def _frontier_goals(
    ctx: PlanContext, robot: RobotState
) -> tuple[NDArray[np.int64], list[CandidateKind]]:
    """Capped frontier goals of the robot, or decomposition waypoints when there is none."""
    cfg = ctx.config
    local = ctx.local_goals(robot)
    if local.shape[0]:
        idx = ctx.nearest(robot, local, cfg.max_local_candidates)
        return local[idx], ["local"] * idx.size
    idx = ctx.nearest(robot, ctx.global_goals, cfg.max_global_candidates)
    return ctx.global_goals[idx], ["global"] * idx.size


def _candidates(ctx: PlanContext, robot: RobotState, ledger: ClaimLedger) -> tuple[Candidate, ...]:
    """The robot's frontier candidates; when none is reachable and ``PlannerConfig.fallback``
    is on (the default), the same fallback the default planner uses (its goals on finer,
    less inflated grids, else a view of an unsearched cell next to a frontier), so a baseline
    does not end ``exhausted`` while a reachable view is left."""
    goals, kinds = _frontier_goals(ctx, robot)
    cands = ctx.candidates(robot, ledger, goals, kinds)
    if not cands and ctx.config.fallback:
        cands = ctx.fallback_candidates(robot, ledger, goals, kinds)
    return cands


class _FrontierPlanner:
    """Shared loop: per robot, score frontier candidates and let :meth:`choose` pick one."""

    name = "frontier"

    def __init__(self, config: PlannerConfig | None = None) -> None:
        self.config = config or PlannerConfig()

    def choose(
        self, ctx: PlanContext, robot: RobotState, cands: tuple[Candidate, ...],
        rng: np.random.Generator,
    ) -> int | None:
        raise NotImplementedError

    def plan(
        self, view: PlanningView, robots: Sequence[RobotState], rng: np.random.Generator
    ) -> TeamPlan:
        """One frontier per robot (see the module docstring)."""
        ctx = PlanContext(view, self.config, robots)
        ledger = ctx.new_ledger()  # never claimed: these baselines ignore IG overlap
        plans: list[RobotPlan] = []
        for robot in ctx.robots:
            cands = _candidates(ctx, robot, ledger)
            best = self.choose(ctx, robot, cands, rng) if cands else None
            plans.append(plan_from_candidate(robot, cands, best, ctx.no_plan_reason(robot)))
        return TeamPlan(self.name, tuple(plans))


class NearestFrontierPlanner(_FrontierPlanner):
    """Each robot to its nearest reachable frontier (ties: first goal)."""

    name = "nearest-frontier"

    def choose(
        self, ctx: PlanContext, robot: RobotState, cands: tuple[Candidate, ...],
        rng: np.random.Generator,
    ) -> int | None:
        return int(np.argmin([c.length_m for c in cands]))


class RandomFrontierPlanner(_FrontierPlanner):
    """Each robot to a uniformly random reachable frontier (drawn from ``rng``)."""

    name = "random-frontier"

    def choose(
        self, ctx: PlanContext, robot: RobotState, cands: tuple[Candidate, ...],
        rng: np.random.Generator,
    ) -> int | None:
        return int(rng.integers(len(cands)))


class CoordinatedFrontierPlanner(_FrontierPlanner):
    """Burgard et al. 2005: utility minus normalised cost, utility discounted near taken goals."""

    name = "coordinated-frontier"

    def plan(
        self, view: PlanningView, robots: Sequence[RobotState], rng: np.random.Generator
    ) -> TeamPlan:
        """Greedy assignment in rank order with utility discounting."""
        ctx = PlanContext(view, self.config, robots)
        ledger = ctx.new_ledger()
        del rng
        res = view.frame.resolution_m
        taken: list[tuple[NDArray[np.float64], float]] = []  # (goal cell, range in cells)
        plans: list[RobotPlan] = []
        for robot in ctx.robots:
            cands = _candidates(ctx, robot, ledger)
            if not cands:
                plans.append(plan_from_candidate(robot, cands, None, ctx.no_plan_reason(robot)))
                continue
            cells = np.array([c.goal_cell for c in cands], dtype=np.float64)
            utility = np.ones(len(cands))
            for t, reach in taken:  # U(t') -= P(|t - t'|), P(d) = max(0, 1 - d / range)
                utility -= np.clip(1.0 - np.hypot(*(cells - t).T) / reach, 0.0, 1.0)
            lengths = np.array([c.length_m for c in cands])
            v = lengths / max(float(lengths.max()), 1e-12)
            best = int(np.argmax(utility - _BURGARD_BETA * v))
            plans.append(plan_from_candidate(robot, cands, best))
            taken.append((cells[best], max(robot.spec.range_m / res, 1e-12)))
        return TeamPlan(self.name, tuple(plans))


def boustrophedon_cells(cell: DecompCell, lane_cells: int) -> NDArray[np.int64]:
    """Zig-zag corner cells ``(M, 2)`` through one decomposition cell.

    Lanes are the columns ``cols[0] + lane/2, +lane, …`` (and the last column); each lane is
    swept over its whole interval, alternating up and down, and the moves between lanes step
    column by column inside the overlap of consecutive intervals, so every cell visited belongs
    to the decomposition cell.

    >>> import numpy as np
    >>> c = DecompCell(0, np.arange(4), np.zeros(4, np.int64), np.full(4, 2), 12, (1.0, 1.5), None)
    >>> boustrophedon_cells(c, 2).tolist()
    [[0, 1], [2, 1], [2, 3], [0, 3]]
    """
    lane = max(1, int(lane_cells))
    ncol = cell.cols.size
    lanes = list(range(min(lane // 2, ncol - 1), ncol, lane))
    if lanes[-1] != ncol - 1 and ncol - 1 - lanes[-1] > lane // 2:
        lanes.append(ncol - 1)
    lo, hi = cell.row_lo, cell.row_hi
    pts: list[tuple[int, int]] = []
    up = True
    prev = lanes[0]
    for k, j in enumerate(lanes):
        if k > 0:  # walk from lane `prev` at row r to lane j inside the cell
            r = pts[-1][0]
            for i in range(prev, j):
                a, b = max(lo[i], lo[i + 1]), min(hi[i], hi[i + 1])
                r2 = int(min(max(r, a), b))
                if r2 != r:
                    pts.append((r, int(cell.cols[i])))
                    pts.append((r2, int(cell.cols[i])))
                    r = r2
            pts.append((r, int(cell.cols[j])))
        first, last = (lo[j], hi[j]) if up else (hi[j], lo[j])
        if not pts or pts[-1] != (int(first), int(cell.cols[j])):
            pts.append((int(first), int(cell.cols[j])))
        pts.append((int(last), int(cell.cols[j])))
        up = not up
        prev = j
    out = np.array(pts, dtype=np.int64).reshape(-1, 2)
    keep = np.concatenate([[True], np.any(np.diff(out, axis=0) != 0, axis=1)])
    result: NDArray[np.int64] = out[keep]
    return result


def _lane_entry(
    cell: DecompCell, j: int, ok: NDArray[np.bool_], reach: int
) -> tuple[int, int]:
    """The lowest cell of lane ``j`` of ``cell`` that ``ok`` allows; else the allowed cell
    nearest the lane's lowest cell within ``reach`` cells (the FOV half-width: from there the
    robot sees the lane, e.g. a strip along the frame too thin to enter); else the lane's
    lowest cell (which the search then finds unreachable)."""
    col = int(cell.cols[j])
    lo = int(cell.row_lo[j])
    rows = np.arange(lo, cell.row_hi[j] + 1)
    good = rows[ok[rows, col]]
    if good.size:
        return int(good[0]), col
    r0, c0 = max(lo - reach, 0), max(col - reach, 0)
    rr, cc = np.nonzero(ok[r0 : lo + reach + 1, c0 : col + reach + 1])
    if rr.size:
        k = int(np.argmin((rr + r0 - lo) ** 2 + (cc + c0 - col) ** 2))
        return int(rr[k] + r0), int(cc[k] + c0)
    return lo, col


def _enterable_sweep(
    cell: DecompCell, sweep: NDArray[np.int64], ok: NDArray[np.bool_]
) -> NDArray[np.int64]:
    """The sweep's corner cells moved along their column to the nearest row of the cell's
    interval that ``ok`` allows (dropped when the column has none), so that the robot never
    aims at a cell inside an obstacle's or the frame's inflation band."""
    col0 = int(cell.cols[0])
    out: list[tuple[int, int]] = []
    for r, c in sweep.tolist():
        j = c - col0
        rows = np.arange(cell.row_lo[j], cell.row_hi[j] + 1)
        good = rows[ok[rows, c]]
        if good.size == 0:
            continue
        rr = int(good[np.argmin(np.abs(good - r))])
        if not out or out[-1] != (rr, c):
            out.append((rr, c))
    return np.array(out, dtype=np.int64).reshape(-1, 2)


class LawnmowerPlanner:
    """Boustrophedon coverage of the decomposition cells (see the module docstring)."""

    name = "lawnmower"

    def __init__(self, config: PlannerConfig | None = None) -> None:
        self.config = config or PlannerConfig()

    def plan(
        self, view: PlanningView, robots: Sequence[RobotState], rng: np.random.Generator
    ) -> TeamPlan:
        """Robots in rank order take the next reachable cell in sweep order."""
        del rng
        ctx = PlanContext(view, self.config, robots)
        ledger = ctx.new_ledger()
        cells = ctx.decomposition.cells
        taken: set[int] = set()
        plans: list[RobotPlan] = []
        for robot in ctx.robots:
            h = ctx.half_width(robot)
            lane = 2 * h + 1
            ok = ctx.grid(ctx.inflation_m(robot)).enterable_fine
            # a sweep starts at the bottom of its first lane (see boustrophedon_cells), at the
            # first cell of that lane the robot can enter (the interval's end may lie in the
            # inflation band of an obstacle or the frame), else next to it
            entries = np.array([_lane_entry(c, min(lane // 2, c.cols.size - 1), ok, h)
                                for c in cells], dtype=np.int64).reshape(-1, 2)
            batch = ctx.geometry(robot, entries)
            order = [i for i in range(len(cells)) if i not in taken] + sorted(taken)
            chosen = next((i for i in order if batch.reached[i]), None)
            if chosen is None:
                # no lane is reachable: the fallback (finer, less inflated grids for the lane
                # entries, else a view of an unsearched cell), nearest first
                cands = (ctx.fallback_candidates(robot, ledger, entries, ["global"] * len(cells))
                         if self.config.fallback else ())
                best = int(np.argmin([c.length_m for c in cands])) if cands else None
                plans.append(plan_from_candidate(robot, cands, best, ctx.no_plan_reason(robot)))
                continue
            taken.add(chosen)
            sweep = _enterable_sweep(cells[chosen], boustrophedon_cells(cells[chosen], lane), ok)
            wp = np.concatenate([batch.waypoints(chosen), view.frame.cell_to_world(sweep[1:])])
            cand = ctx.score(robot, "global", entries[chosen], batch.path_cells_of(chosen),
                             float(batch.search_cost[chosen]), wp, ledger)
            plans.append(plan_from_candidate(robot, (cand,), 0))
        return TeamPlan(self.name, tuple(plans))
