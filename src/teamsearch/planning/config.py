"""The team planner's options (:class:`PlannerConfig`) and the paper preset.

Re-exported by :mod:`teamsearch.planning.types`, where the other planning value types live.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any, Literal

Objective = Literal["occupancy", "target"]
Utility = Literal["difference", "rate"]
Assignment = Literal["rank", "greedy"]

__all__ = ["Assignment", "Objective", "PlannerConfig", "Utility"]


def _positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


@dataclass(frozen=True)
class PlannerConfig:
    """Options shared by every planner (validated on construction).

    Attributes:
        objective: ``"occupancy"`` (the default and the paper: occupancy entropy, eq. 7, bits;
            valued as max(H, 1 − searched) by the search session) or ``"target"``
            (target-belief probability mass the path would observe, scaled by Pd: the expected
            probability of detecting the target along the path; measured, not adopted).
        horizon_s: planning horizon h, seconds: only the first v_max·h metres of a path are
            sampled for IG. 20 s by default (the paper preset: 10 s); on the tune half of
            ``quality-v1`` (3 robots, 128 paired episodes) 20 s needs 0.92× the time of 10 s
            [95 % bootstrap 0.86, 0.99]: it sees farther along a path (sweep 0.61 → 0.65).
        sample_dt_s: Δt between IG samples, seconds; samples every ds = v_max·Δt metres.
        travel_cost_weight: w_c, dimensionless (≥ 0), in c(s) = w_c · (|s|/v_i) · R_i with
            R_i = 2·a_i·v_i/δ² · ν the robot's maximal information rate, bits/s (a_i its FOV
            half-width, m, at least δ/2; δ the resolution, m; ν = 1 bit for ``occupancy``, the
            mean belief of the cells still holding target mass for ``target``, times Pd).
            c(s) is thus "the information the robot could have gathered in the travel time,
            times w_c": a goal is worth going to only if the path pays back a share w_c of
            the best possible rate. Independent of the resolution and the robot's units; the
            default 1.0 was tuned on the 13 m scenario, 1–3 robots
            (``benchmarks/results/planner-quality.md``).
        goal_hysteresis: goal commitment, dimensionless (≥ 0; 0 = the paper's memoryless
            argmax). When a robot reports the goal it is following (``RobotState.goal_xy``), that
            goal is scored again as a ``"current"`` candidate and a different goal is chosen
            only if its utility beats the current one's by more than
            ``goal_hysteresis · R_i · horizon_s`` bits (a share of the most a horizon can
            yield), so robots stop dithering between goals of nearly equal utility. The current
            goal is dropped once the robot is within its FOV half-width of it, and when the goal
            is no longer reachable. Our addition, not in the paper.
        min_frontier_cells: frontier clusters smaller than this are dropped.
        frontier_tile_m: kept clusters are split by square tiles of this side, metres, so a
            long frontier offers several local goals; None: one FOV (2·half-width) of the
            widest robot.
        frontier_adjacency: 4 or 8, how a free cell must touch an unknown one to be a frontier.
        unknown_cost: per-cell cost multiplier (≥ 1) of unknown cells in the search, ``inf``
            to forbid them (robots then plan only through known free space).
        inflation_radius_m: obstacle inflation, metres; ``None`` uses each robot's radius.
        max_global_candidates: cap on decomposition waypoints scored per robot (nearest first).
        max_local_candidates: cap on frontier goals scored per robot (nearest first).
        max_search_cells: when the map has more cells than this, the path search runs on a
            grid coarsened by the smallest integer factor that brings it under the cap (blocked
            if any fine cell is blocked, so coarse paths stay collision-free); IG is always
            evaluated on the full-resolution grid. Never coarser than the team's narrowest
            robot (a coarse cell at most its diameter): a wider one closes the doorways the
            robot fits through and holds the robot and the wall beside it, so the path's first
            leg cuts the wall (a Moving AI map at 1 m cells: every path rejected, issue 19).
        search_downsample: force this coarsening factor instead (1 = exact search).
        frame_is_wall: the outside of the frame is an obstacle the search keeps the robot's
            inflation radius from (as the simulator's controller does: the frame is the world's
            boundary); False lets paths run along the frame's edge.
        occlusion: clip each FOV square by line of sight through the known obstacles when
            computing IG (slower; default off, the paper's optimistic square).
        search_radius_factor: each robot's search first stops at a path cost of
            factor · v_max · h metres (the horizon is all IG can use; farther goals only cost
            more); only when no goal lies within it is the whole map searched (> 0).
        utility: ``"difference"`` (the paper's U = IG − c) or ``"rate"``: information per
            second, U = IG / (|s|/v_i + Δt) (bits/s; ``travel_cost_weight`` is then unused
            and the commitment bonus is ``goal_hysteresis · R_i``).
        distinct_goals: a follower never takes a goal inside the claimed fields of view of
            the robots above it (nor within the FOV half-width of their goals) while another
            reachable candidate exists (issue 9).
        fallback: never give up early (on by default; off in the paper preset): a robot
            without a reachable candidate retries on the full-resolution grid with the
            clearance reduced to its radius, then heads for a reachable view of an unsearched
            cell next to a searched free one (any frontier cluster size), near the robot and
            the cell, that sees the cell past the known walls; ``no-plan`` only when none is
            left.
        allocation_share: speed-aware team allocation: the share (0–1) of its value a cell
            keeps for a robot that another robot reaches sooner in travel time (each at its
            own speed), more than ``allocation_slack_s`` sooner. Times are measured per
            decomposition cell (to its waypoint, along each robot's own search): a
            time-weighted Voronoi partition of the unsearched space. 1 = no allocation (the
            paper: only the claims of the higher ranks split the team).
        allocation_slack_s: the margin of that comparison, seconds (≥ 0): robots that reach a
            region within it of each other share it (robots starting together share all).
        turn_cost: price the turn onto a path as travel time: the path's heading
            (toward its point ``TURN_PROBE_M`` ahead) differs from the robot's by Δθ, which
            takes |Δθ| / ω_max (``RobotSpec.max_yaw_rate_rps``) to turn through, charged at
            the robot's information rate like the driving time. Our addition.
        clearance_cost, clearance_band_m: a soft inflation (≥ 0): cells up to
            ``clearance_band_m`` beyond the inflation cost up to ``clearance_cost`` more per
            cell (:func:`~teamsearch.planning.costgrid.traversal_cost`), so paths keep to the
            middle of corridors and doors. 0: off (the paper). Our addition.
        tail_spread: a follower left nothing new by its leaders' claims goes to the best goal
            (valued without the claims) that no leader's goal zone holds, instead of following
            them to the nearest goal. Our addition.
        assignment: the order in which the robots choose: ``"rank"`` (the paper's hierarchy,
            leader first) or ``"greedy"``: every round each robot not yet planned scores its
            candidates against the claims so far and the one whose best path is worth most
            (U) chooses next (ties by rank). Greedy scores ``N(N+1)/2`` candidate sets
            instead of ``N`` (the paths are searched once). Our addition.

    >>> PlannerConfig(horizon_s=5.0).horizon_s
    5.0
    >>> PlannerConfig(sample_dt_s=0.0)
    Traceback (most recent call last):
    ...
    ValueError: PlannerConfig.sample_dt_s must be a finite number > 0, got 0.0
    """

    objective: Objective = "occupancy"
    horizon_s: float = 20.0
    sample_dt_s: float = 1.0
    travel_cost_weight: float = 1.0
    goal_hysteresis: float = 0.05
    min_frontier_cells: int = 3
    frontier_tile_m: float | None = None
    frontier_adjacency: int = 8
    unknown_cost: float = 2.0
    inflation_radius_m: float | None = None
    max_global_candidates: int = 16
    max_local_candidates: int = 16
    max_search_cells: int = 65_536
    search_downsample: int | None = None
    search_radius_factor: float = 1.5
    frame_is_wall: bool = True
    occlusion: bool = False
    utility: Utility = "difference"
    distinct_goals: bool = False
    fallback: bool = True
    allocation_share: float = 1.0
    allocation_slack_s: float = 2.0
    turn_cost: bool = False
    clearance_cost: float = 0.0
    clearance_band_m: float = 0.5
    tail_spread: bool = False
    assignment: Assignment = "rank"

    def __post_init__(self) -> None:
        if self.assignment not in ("rank", "greedy"):
            raise ValueError(f"PlannerConfig.assignment must be 'rank' or 'greedy', "
                             f"got {self.assignment!r}")
        if self.objective not in ("occupancy", "target"):
            raise ValueError(
                f"PlannerConfig.objective must be 'occupancy' or 'target', got {self.objective!r}"
            )
        for key in ("horizon_s", "sample_dt_s", "search_radius_factor"):
            try:
                _positive(key, getattr(self, key))
            except ValueError as e:
                raise ValueError(f"PlannerConfig.{e}") from None
        for key in ("travel_cost_weight", "goal_hysteresis", "clearance_cost",
                    "clearance_band_m"):
            w = getattr(self, key)
            if not (isinstance(w, (int, float)) and math.isfinite(w) and w >= 0):
                raise ValueError(f"PlannerConfig.{key} must be finite and ≥ 0, got {w!r}")
        if self.frontier_adjacency not in (4, 8):
            raise ValueError(
                f"PlannerConfig.frontier_adjacency must be 4 or 8, got {self.frontier_adjacency!r}"
            )
        if math.isnan(self.unknown_cost) or self.unknown_cost < 1.0:
            raise ValueError(
                f"PlannerConfig.unknown_cost must be ≥ 1 (or inf), got {self.unknown_cost!r}"
            )
        t = self.frontier_tile_m
        if t is not None and not (math.isfinite(t) and t > 0):
            raise ValueError(f"PlannerConfig.frontier_tile_m must be > 0 or None, got {t!r}")
        r = self.inflation_radius_m
        if r is not None and not (math.isfinite(r) and r >= 0):
            raise ValueError(f"PlannerConfig.inflation_radius_m must be ≥ 0 or None, got {r!r}")
        for key in ("min_frontier_cells", "max_global_candidates", "max_local_candidates",
                    "max_search_cells"):
            v = getattr(self, key)
            if int(v) != v or v < 1:
                raise ValueError(f"PlannerConfig.{key} must be an integer ≥ 1, got {v!r}")
        d = self.search_downsample
        if d is not None and (int(d) != d or d < 1):
            raise ValueError(f"PlannerConfig.search_downsample must be an integer ≥ 1, got {d!r}")
        if self.utility not in ("difference", "rate"):
            raise ValueError(
                f"PlannerConfig.utility must be 'difference' or 'rate', got {self.utility!r}"
            )
        for key in ("distinct_goals", "fallback", "frame_is_wall", "occlusion", "turn_cost",
                    "tail_spread"):
            if not isinstance(getattr(self, key), bool):
                raise ValueError(f"PlannerConfig.{key} must be true or false, "
                                 f"got {getattr(self, key)!r}")
        a = self.allocation_share
        if not (isinstance(a, (int, float)) and 0.0 <= a <= 1.0):
            raise ValueError(f"PlannerConfig.allocation_share must lie in [0, 1], got {a!r}")
        sl = self.allocation_slack_s
        if not (isinstance(sl, (int, float)) and math.isfinite(sl) and sl >= 0):
            raise ValueError(f"PlannerConfig.allocation_slack_s must be finite and ≥ 0, "
                             f"got {sl!r}")

    @classmethod
    def paper(cls, **overrides: Any) -> PlannerConfig:
        """The paper preset: Kim, Gupta & Sentis's Algorithm 1 as this project first
        implemented it (occupancy entropy, IG − c with the rate-priced travel cost, goal
        commitment 0.05, no team allocation, no fallbacks). The ``paper`` planner uses it;
        ``overrides`` replace single fields.

        >>> PlannerConfig.paper().objective, PlannerConfig.paper(horizon_s=5.0).horizon_s
        ('occupancy', 5.0)
        """
        return cls(**{**_PAPER_VALUES, **overrides})

    def as_paper(self) -> PlannerConfig:
        """This config with every field still at its default value set to the paper preset's
        value (fields given explicitly, e.g. by a scenario's ``planner:`` keys, are kept): what
        the ``paper`` planner runs with.

        >>> PlannerConfig(horizon_s=5.0).as_paper() == PlannerConfig.paper(horizon_s=5.0)
        True
        """
        changes = {k: v for k, v in _PAPER_VALUES.items()
                   if getattr(self, k) == _DEFAULT_VALUES[k] and getattr(self, k) != v}
        return replace(self, **changes) if changes else self

    def downsample_for(self, shape: tuple[int, int], cell_m: float = 0.0,
                       max_cell_m: float = math.inf) -> int:
        """The search coarsening factor f for a grid of ``shape`` (see ``max_search_cells``),
        at most ``max_cell_m / cell_m`` (coarse cells no wider than ``max_cell_m``; ≥ 1).

        >>> PlannerConfig(max_search_cells=10_000).downsample_for((1000, 1000))
        10
        >>> PlannerConfig(max_search_cells=10_000).downsample_for((1000, 1000), 0.1, 0.4)
        4
        >>> PlannerConfig(max_search_cells=10_000).downsample_for((1000, 1000), 1.0, 0.4)
        1
        """
        if self.search_downsample is not None:
            return int(self.search_downsample)
        n = shape[0] * shape[1]
        f = 1
        while math.ceil(shape[0] / f) * math.ceil(shape[1] / f) > self.max_search_cells:
            f += 1
        if cell_m > 0 and math.isfinite(max_cell_m):
            f = min(f, max(1, math.floor(max_cell_m / cell_m + 1e-9)))
        return f if n > self.max_search_cells else 1


_PAPER_VALUES: dict[str, Any] = {
    "objective": "occupancy",
    "horizon_s": 10.0,
    "sample_dt_s": 1.0,
    "travel_cost_weight": 1.0,
    "goal_hysteresis": 0.05,
    "min_frontier_cells": 3,
    "frontier_tile_m": None,
    "frontier_adjacency": 8,
    "unknown_cost": 2.0,
    "inflation_radius_m": None,
    "max_global_candidates": 16,
    "max_local_candidates": 16,
    "max_search_cells": 65_536,
    "search_downsample": None,
    "search_radius_factor": 1.5,
    "frame_is_wall": True,
    "occlusion": False,
    "utility": "difference",
    "distinct_goals": False,
    "fallback": False,
    "allocation_share": 1.0,
    "allocation_slack_s": 2.0,
    "clearance_cost": 0.0,
    "clearance_band_m": 0.5,
    "tail_spread": False,
}
"""The paper preset (:meth:`PlannerConfig.paper`): every field, at the values the default
``hierarchical`` planner had before this project's search-quality work (issue 8)."""

_DEFAULT_VALUES: dict[str, Any] = {f.name: f.default for f in fields(PlannerConfig)}
