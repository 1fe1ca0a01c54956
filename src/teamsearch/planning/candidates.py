"""Candidate generation and scoring shared by the team planner and its baselines.

One :class:`PlanContext` is built per team plan (Algorithm 1, lines 1–2): it computes the global
goals w_g (one waypoint per cell of the vertical cell decomposition of M[m = 0.5]), the local
goals w_l (one goal per frontier cluster), the per-cell value grid of the objective and, per
inflation radius, the cost-aware search grid. :meth:`PlanContext.candidates` then does lines 4–10
for one robot: ONE multi-goal Dijkstra search from the robot to all its goals
(:func:`~teamsearch.planning.paths.shortest_path_tree`), re-parameterisation of every path for
the robot's speed and coverage, and scoring

    U(s) = IG(s | C) − w_c · |s| / v_max

given the cells C already claimed (a :class:`~teamsearch.planning.information.ClaimLedger`).

Speed: the search is bounded to ``search_radius_factor · v_max · h`` metres of cost (far goals
are only searched for when nothing nearer is reachable), candidate counts are capped (nearest
goals first, by straight-line distance) and on maps larger than ``max_search_cells`` the search
runs on a coarsened grid (a coarse cell is blocked if any of its fine cells is); IG always uses
the full-resolution value grid.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from teamsearch.errors import PlanningError
from teamsearch.geometry.frame import Frame
from teamsearch.planning.decomposition import Decomposition, vertical_cell_decomposition
from teamsearch.planning.frontiers import FrontierCluster, frontier_clusters, frontier_mask
from teamsearch.planning.information import ClaimLedger, fov_half_width_cells
from teamsearch.planning.paths import GridPath, shortest_path_tree, traversal_cost
from teamsearch.planning.reparam import path_length_m, reparameterize
from teamsearch.planning.types import (
    Candidate,
    CandidateKind,
    PlannerConfig,
    PlanningView,
    RobotPlan,
    RobotState,
)

__all__ = [
    "PlanContext",
    "SearchGrid",
    "argmax_utility",
    "order_robots",
    "plan_from_candidate",
]


def order_robots(robots: Sequence[RobotState]) -> list[RobotState]:
    """Robots in hierarchy order: by ``spec.rank`` (1 = leader), ties by name.

    Raises:
        PlanningError: two robots share a name.
    """
    names = [r.spec.name for r in robots]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise PlanningError(f"robot names must be unique, repeated: {dup}")
    return sorted(robots, key=lambda r: (r.spec.rank, r.spec.name))


@dataclass(frozen=True)
class SearchGrid:
    """The grid one robot class searches on.

    Attributes:
        frame: the search frame (the view's frame, or coarsened by ``factor``).
        factor: coarsening factor f (1 = full resolution).
        passable: bool grid on ``frame`` (not occupied, inside the map).
        cost: cost multipliers on ``frame`` (``inf`` = blocked by inflation or policy).
        enterable_fine: full-resolution cells of finite cost (where goals may lie).
    """

    frame: Frame
    factor: int
    passable: NDArray[np.bool_]
    cost: NDArray[np.float64]
    enterable_fine: NDArray[np.bool_]


def _blocks(a: NDArray[np.generic], f: int, fill: float | bool) -> NDArray[np.generic]:
    """``a`` padded with ``fill`` to a multiple of f and viewed as (R, f, C, f) blocks."""
    rows, cols = a.shape
    R, C = -(-rows // f), -(-cols // f)
    pad = np.full((R * f, C * f), fill, dtype=a.dtype)
    pad[:rows, :cols] = a
    return pad.reshape(R, f, C, f)


def _coarse_passable(passable: NDArray[np.bool_], f: int) -> NDArray[np.bool_]:
    """A coarse cell is passable iff all its fine cells are (off-map cells are not)."""
    return np.asarray(_blocks(passable, f, False).all(axis=(1, 3)), dtype=bool)


def _coarse_cost(cost: NDArray[np.float64], f: int) -> NDArray[np.float64]:
    """A coarse cell costs the most of its fine cells (off-map: inf)."""
    return np.asarray(_blocks(cost, f, np.inf).max(axis=(1, 3)), dtype=np.float64)


class PlanContext:
    """Everything one team plan computes once and shares between robots (internal state of one
    pure planning call; never kept between calls)."""

    def __init__(
        self, view: PlanningView, config: PlannerConfig, robots: Sequence[RobotState]
    ) -> None:
        self.view = view
        self.config = config
        self.frame = view.frame
        self.value = view.value_grid(config.objective)
        self.factor = config.downsample_for(view.frame.shape)
        self._grids: dict[float, SearchGrid] = {}
        self.robots = order_robots(robots)
        self.starts = {r.spec.name: self.start_cell(r) for r in self.robots}
        # team-independent goals: a robot's candidates never depend on who else is planned
        self._frontiers: dict[tuple[int, float], tuple[FrontierCluster, ...]] = {}
        self.decomposition: Decomposition = vertical_cell_decomposition(
            view.known.unknown_mask, passable=self.grid(0.0).enterable_fine
        )
        self.global_goals = self.decomposition.waypoints()
        self.any_frontier = bool(
            np.any(frontier_mask(view.known, adjacency=config.frontier_adjacency)))

    def frontier_tile_cells(self, robot: RobotState) -> int:
        """Frontier split tile, cells: ``frontier_tile_m``, else the robot's FOV side."""
        tile_m = self.config.frontier_tile_m
        if tile_m is None:
            tile_m = 2.0 * robot.spec.fov_half_width_m
        return max(1, round(tile_m / self.frame.resolution_m) + 1)

    def frontiers(self, robot: RobotState) -> tuple[FrontierCluster, ...]:
        """Frontier clusters, tiled for the robot's FOV, with goals it can enter (cached)."""
        key = (self.frontier_tile_cells(robot), self.inflation_m(robot))
        if key not in self._frontiers:
            cfg = self.config
            self._frontiers[key] = frontier_clusters(
                self.view.known, cfg.min_frontier_cells, adjacency=cfg.frontier_adjacency,
                passable=self.grid(key[1]).enterable_fine, tile_cells=key[0],
            )
        return self._frontiers[key]

    def local_goals(self, robot: RobotState) -> NDArray[np.int64]:
        """``(L, 2)`` frontier goal cells of the robot."""
        return np.array([c.goal_cell for c in self.frontiers(robot)],
                        dtype=np.int64).reshape(-1, 2)

    # ------------------------------------------------------------------ grids
    def inflation_m(self, robot: RobotState) -> float:
        """Obstacle inflation for ``robot``: the config's, else the robot's radius."""
        r = self.config.inflation_radius_m
        return robot.spec.radius_m if r is None else r

    def grid(self, inflation_m: float) -> SearchGrid:
        """The (cached) search grid for one inflation radius."""
        key = float(inflation_m)
        if key not in self._grids:
            known = self.view.known
            cost = traversal_cost(known, inflation_radius_m=key,
                                  unknown_cost=self.config.unknown_cost)
            passable = known.passable(unknown_is_free=True)
            enterable = passable & np.isfinite(cost)
            f = self.factor
            if f == 1:
                grid = SearchGrid(self.frame, 1, passable, cost, enterable)
            else:
                frame = self.frame.with_shape(-(-self.frame.rows // f), -(-self.frame.cols // f),
                                              resolution_m=self.frame.resolution_m * f)
                grid = SearchGrid(frame, f, _coarse_passable(passable, f),
                                  _coarse_cost(cost, f), enterable)
            self._grids[key] = grid
        return self._grids[key]

    def start_cell(self, robot: RobotState) -> tuple[int, int]:
        """The robot's full-resolution cell.

        Raises:
            PlanningError: the robot is outside the map or on a known-occupied cell.
        """
        name, x, y = robot.spec.name, robot.x_m, robot.y_m
        if not bool(self.frame.contains_world([[x, y]])[0]):
            raise PlanningError(
                f"robot {name!r} at ({x:.3f}, {y:.3f}) m is outside the map {self.frame.extent}"
            )
        r, c = self.frame.point_to_cell(x, y)
        if self.view.known.occupied_mask[r, c]:
            raise PlanningError(
                f"robot {name!r} at ({x:.3f}, {y:.3f}) m starts inside an obstacle "
                f"(cell ({r}, {c}) is occupied in the known map)"
            )
        return r, c

    # ------------------------------------------------------------------ candidates
    def nearest(self, robot: RobotState, goals: NDArray[np.int64], cap: int) -> NDArray[np.int64]:
        """Indices of the ``cap`` goals nearest the robot (straight line; ties by index),
        excluding goals on the robot's own cell."""
        if goals.shape[0] == 0:
            return np.zeros(0, dtype=np.int64)
        sr, sc = self.starts[robot.spec.name]
        d2 = (goals[:, 0] - sr) ** 2 + (goals[:, 1] - sc) ** 2
        idx = np.flatnonzero(d2 > 0)
        order = idx[np.lexsort((idx, d2[idx]))]
        return order[:cap]

    def goal_set(self, robot: RobotState) -> tuple[NDArray[np.int64], list[CandidateKind]]:
        """The robot's capped goals: global (decomposition) first, then local (frontier)."""
        cfg = self.config
        gi = self.nearest(robot, self.global_goals, cfg.max_global_candidates)
        local = self.local_goals(robot)
        li = self.nearest(robot, local, cfg.max_local_candidates)
        goals = np.concatenate([self.global_goals[gi], local[li]]).reshape(-1, 2)
        kinds: list[CandidateKind] = ["global"] * gi.size
        kinds += ["local"] * li.size
        return goals.astype(np.int64), kinds

    def search_paths(
        self, robot: RobotState, goals: NDArray[np.int64]
    ) -> list[GridPath | None]:
        """Paths on the robot's search grid to each goal (full-resolution cells), by one
        bounded Dijkstra, widened to the whole map when no goal lies within the bound."""
        grid = self.grid(self.inflation_m(robot))
        f = grid.factor
        sr, sc = self.starts[robot.spec.name]
        start = (sr // f, sc // f)
        passable = grid.passable
        if not passable[start]:  # a coarse start block that also holds an obstacle
            passable = passable.copy()
            passable[start] = True
        if goals.shape[0] == 0:
            return []
        gs = goals // f
        spec = robot.spec
        bound = (self.config.search_radius_factor * spec.max_speed_mps * self.config.horizon_s
                 / grid.frame.resolution_m)
        tree = shortest_path_tree(passable, start, goals=gs, cost=grid.cost, max_length=bound)
        paths = list(tree.paths_to(gs))
        if all(p is None for p in paths):
            tree = shortest_path_tree(passable, start, goals=gs, cost=grid.cost)
            paths = list(tree.paths_to(gs))
        # a fine goal whose own cell is blocked for this robot is not reachable
        fine_ok = grid.enterable_fine[goals[:, 0], goals[:, 1]]
        return [p if ok else None for p, ok in zip(paths, fine_ok, strict=True)]

    def waypoints(self, robot: RobotState, path: GridPath, goal: NDArray[np.int64]) -> NDArray[
        np.float64
    ]:
        """World polyline: the robot, the path's corner cells after the start, the fine goal."""
        grid = self.grid(self.inflation_m(robot))
        pts = [np.array([[robot.x_m, robot.y_m]])]
        corners = path.corner_cells()
        if len(corners) > 1:
            pts.append(grid.frame.cell_to_world(corners[1:]))
        if grid.factor > 1 or len(corners) == 1:
            pts.append(self.frame.cell_to_world(goal.reshape(1, 2)))
        wp = np.concatenate(pts)
        keep = np.concatenate([[True], np.any(np.diff(wp, axis=0) != 0, axis=1)])
        out: NDArray[np.float64] = wp[keep]
        return out

    def sample_cells(self, samples_xy: NDArray[np.float64]) -> NDArray[np.int64]:
        """Full-resolution cells of world samples (clipped onto the grid)."""
        cells = self.frame.world_to_cell_unchecked(samples_xy)
        cells[:, 0] = np.clip(cells[:, 0], 0, self.frame.rows - 1)
        cells[:, 1] = np.clip(cells[:, 1], 0, self.frame.cols - 1)
        return cells

    def half_width(self, robot: RobotState) -> int:
        """The robot's FOV half-width in full-resolution cells."""
        return fov_half_width_cells(robot.spec.fov_half_width_m, self.frame.resolution_m)

    def score(
        self,
        robot: RobotState,
        kind: CandidateKind,
        goal: NDArray[np.int64],
        path: GridPath | None,
        waypoints_xy: NDArray[np.float64],
        ledger: ClaimLedger,
    ) -> Candidate:
        """Re-parameterise a path for the robot and score U = IG − w_c·|s|/v_max."""
        spec, cfg = robot.spec, self.config
        samples = reparameterize(waypoints_xy, spec.max_speed_mps, cfg.sample_dt_s,
                                 cfg.horizon_s)
        ig = ledger.gain(self.sample_cells(samples), self.half_width(robot))
        if cfg.objective == "target":
            ig *= spec.detection_probability
        length = path_length_m(waypoints_xy)
        cost = cfg.travel_cost_weight * length / spec.max_speed_mps
        return Candidate(kind, (int(goal[0]), int(goal[1])), path, waypoints_xy, samples,
                         ig, cost, ig - cost, length)

    def candidates(
        self,
        robot: RobotState,
        ledger: ClaimLedger,
        goals: NDArray[np.int64] | None = None,
        kinds: Sequence[CandidateKind] | None = None,
    ) -> tuple[Candidate, ...]:
        """Every reachable candidate of the robot, scored given ``ledger``'s claims."""
        if goals is None or kinds is None:
            goals, kinds = self.goal_set(robot)
        paths = self.search_paths(robot, goals)
        out: list[Candidate] = []
        for kind, goal, path in zip(kinds, goals, paths, strict=True):
            if path is None:
                continue
            out.append(self.score(robot, kind, goal, path, self.waypoints(robot, path, goal),
                                  ledger))
        return tuple(out)

    def claim(self, robot: RobotState, candidate: Candidate, ledger: ClaimLedger) -> None:
        """Add the candidate's FOV union to the claimed cells."""
        ledger.claim(self.sample_cells(candidate.samples_xy), self.half_width(robot))

    def no_plan_reason(self, robot: RobotState) -> str:
        """Why a robot has no candidate."""
        x, y = robot.x_m, robot.y_m
        if self.global_goals.shape[0] == 0 and not self.any_frontier:
            return "no candidate goal: the map has no frontier and no unknown cell left"
        return f"no candidate goal is reachable from ({x:.3f}, {y:.3f}) m"


def plan_from_candidate(
    robot: RobotState, candidates: tuple[Candidate, ...], chosen: int | None, reason: str = ""
) -> RobotPlan:
    """The :class:`RobotPlan` of a robot given its candidates and the chosen index."""
    if chosen is None:
        return RobotPlan(robot.spec.name, "no-plan", reason or "no candidate",
                         candidates=candidates)
    c = candidates[chosen]
    goal_xy = (float(c.waypoints_xy[-1, 0]), float(c.waypoints_xy[-1, 1]))
    return RobotPlan(robot.spec.name, "ok", "", c.waypoints_xy, goal_xy, c.utility,
                     c.information_gain_bits, c.cost, candidates, chosen)


def argmax_utility(candidates: Sequence[Candidate]) -> int | None:
    """Index of the highest utility; ties go to the first (global before local, nearer first)."""
    if not candidates:
        return None
    u = np.array([c.utility for c in candidates])
    return int(np.argmax(u))
