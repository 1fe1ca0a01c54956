"""The hierarchical information-theoretic team planner (Kim, Gupta & Sentis, Algorithm 1).

    w_g ← waypoints of the vertical cell decomposition of M[m = 0.5]
    w_l ← goals of the frontier clusters
    for robots n = 1..N in rank order (1 = leader):
        S_n ← paths from robot n to w_g ∪ w_l          (one multi-goal Dijkstra)
        Ŝ_n ← reparameterize(S_n, speed_n, coverage_n)
        U(s) = IG(s | S*_{1..n−1}) − c(s)          for s ∈ Ŝ_n
        s*_n ← argmax U;  claim the FOV union of s*_n for the robots below

so a follower never gains from cells its leaders will already see, which spreads the team over
the map (the hierarchical Bayesian model of eq. 3: each robot's decision is conditioned on the
expected observations of the robots above it). The team objective is Σ_n U(s*_n) (eq. 6).

Deterministic: ties in U go to the first candidate (global before local, nearer goals first).

What is the paper and what is ours: the loop above, the candidates (decomposition waypoints and
frontier goals), the re-parameterisation, IG with the leaders' claims and U = IG − c are the
paper's. Two additions, both in :class:`~teamsearch.planning.types.PlannerConfig`: the travel
cost c(s) = w_c · (|s|/v_n) · R_n is priced at the robot's own maximal information rate R_n
(so one dimensionless w_c works at every resolution and speed), and goal commitment: a robot
that reports the goal it follows (``RobotState.goal_xy``) keeps it unless another candidate's
U is higher by more than ``goal_hysteresis · R_n · h`` (``goal_hysteresis=0`` is the paper's
memoryless argmax). The default configuration also never gives up early (``fallback``: a
robot with no candidate retries with less clearance, then goes to a view of what is left); the
``paper`` preset does not. ``PlannerConfig.assignment="greedy"`` (off by default) replaces the
rank order: every round the robot whose best path is worth most chooses next.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from teamsearch.planning.candidates import PathBatch, PlanContext, plan_from_candidate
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

__all__ = ["HierarchicalPlanner"]


class HierarchicalPlanner:
    """Algorithm 1. With ``coordinate=False`` every robot plans as if alone (``independent``).

    Args:
        config: planner options (default :class:`PlannerConfig`).
        coordinate: whether followers skip the cells claimed by higher-ranked robots.
        name: the registry name reported in :class:`TeamPlan`.

    >>> from teamsearch.geometry import Frame
    >>> from teamsearch.planning.types import RobotSpec
    >>> occ = np.zeros((10, 10), np.int8); occ[:, 6:] = -1
    >>> view = PlanningView.from_arrays(Frame(0.0, 0.0, 1.0, 10, 10), occ)
    >>> robot = RobotState(RobotSpec("a", 1.0, 1.0, 2.0), 1.5, 4.5)
    >>> plan = HierarchicalPlanner().plan(view, [robot], np.random.default_rng(0))
    >>> plan.for_robot("a").status, plan.for_robot("a").information_gain_bits > 0
    ('ok', True)
    """

    def __init__(
        self, config: PlannerConfig | None = None, *, coordinate: bool = True,
        name: str = "hierarchical",
    ) -> None:
        self.config = config or PlannerConfig()
        self.coordinate = coordinate
        self.name = name

    def plan(
        self, view: PlanningView, robots: Sequence[RobotState], rng: np.random.Generator
    ) -> TeamPlan:
        """One path per robot; ``rng`` is unused (the planner is deterministic).

        Raises:
            PlanningError: a robot starts outside the map or inside a known obstacle, or two
                robots share a name.
        """
        del rng
        cfg = self.config
        ctx = PlanContext(view, cfg, robots)
        ledger = ctx.new_ledger()
        goal_sets = {r.spec.name: ctx.goal_set(r) for r in ctx.robots}
        batches: dict[str, PathBatch] = {}
        weights: dict[str, NDArray[np.float64]] = {}
        team = self.coordinate and len(ctx.robots) > 1
        greedy = team and cfg.assignment == "greedy"
        allocate = team and cfg.allocation_share < 1.0
        if greedy or allocate:
            # every robot's paths, searched once (the greedy order scores them every round)
            batches = {r.spec.name: ctx.geometry(r, goal_sets[r.spec.name][0])
                       for r in ctx.robots}
        if allocate:
            weights = ctx.allocation_weights(batches)
        # distinct goals: the cells within the FOV half-width of the goals chosen above
        goal_zone = np.zeros(view.frame.shape, dtype=bool)
        plans: dict[str, RobotPlan] = {}
        remaining = list(ctx.robots)
        while remaining:
            trials = [(robot, self._choose(ctx, robot, ledger, weights, goal_sets, batches,
                                           goal_zone, bool(plans)))
                      for robot in (remaining if greedy else remaining[:1])]
            # greedy: the robot whose best path is worth most goes first (ties: rank order)
            k = max(range(len(trials)), key=lambda i: (_value(*trials[i][1]), -i))
            robot, (cands, best) = trials[k]
            remaining.remove(robot)
            plans[robot.spec.name] = plan_from_candidate(robot, cands, best,
                                                         ctx.no_plan_reason(robot))
            if best is not None and self.coordinate:
                ctx.claim(robot, cands[best], ledger)
                h = ctx.half_width(robot)
                r, c = cands[best].goal_cell
                goal_zone[max(r - h, 0): r + h + 1, max(c - h, 0): c + h + 1] = True
        return TeamPlan(self.name, tuple(plans[r.spec.name] for r in ctx.robots))

    def _choose(
        self, ctx: PlanContext, robot: RobotState, ledger: ClaimLedger,
        weights: dict[str, NDArray[np.float64]],
        goal_sets: dict[str, tuple[NDArray[np.int64], list[CandidateKind]]],
        batches: dict[str, PathBatch], goal_zone: NDArray[np.bool_], has_leaders: bool,
    ) -> tuple[tuple[Candidate, ...], int | None]:
        """The robot's candidates given the claims so far, and the index of its choice."""
        cfg = self.config
        name = robot.spec.name
        led = ledger.reweighted(weights[name]) if name in weights else ledger
        goals, kinds = goal_sets[name]
        batch = batches.get(name)
        if cfg.tail_spread and self.coordinate and has_leaders and batch is None and len(goals):
            batch = batches[name] = ctx.geometry(robot, goals)
        cands = ctx.candidates(robot, led, goals, kinds, batch=batch)
        if not cands and cfg.fallback:
            cands = ctx.fallback_candidates(robot, led, goals, kinds)
        allowed = None
        if cfg.distinct_goals and self.coordinate and cands:
            taken = ledger.claimed | goal_zone
            allowed = [not taken[c.goal_cell] for c in cands]
        best = ctx.choose(robot, cands, allowed)
        if (cfg.tail_spread and self.coordinate and has_leaders and best is not None
                and batch is not None and cands[best].information_gain_bits <= 0.0):
            # nothing left for this robot once its leaders' claims are taken (the tail):
            # rather than follow them to the nearest goal, it takes the best goal none of
            # them is heading for, valued without their claims
            own = ctx.candidates(robot, ctx.new_ledger(), goals, kinds, batch=batch)
            free = [not goal_zone[c.goal_cell] for c in own]
            if len(own) == len(cands) and any(free):
                spread = ctx.choose(robot, own, free)
                if spread is not None and own[spread].information_gain_bits > 0.0:
                    cands, best = own, spread
        return cands, best


def _value(cands: Sequence[Candidate], best: int | None) -> float:
    """The utility of a robot's choice (−∞ without one)."""
    return -np.inf if best is None else cands[best].utility
