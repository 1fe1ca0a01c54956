"""Candidate generation and scoring shared by the team planner and its baselines.

One :class:`PlanContext` is built per team plan (Algorithm 1, lines 1–2): it computes the global
goals w_g (one waypoint per cell of the vertical cell decomposition of M[m = 0.5]), the local
goals w_l (one goal per frontier cluster), the per-cell value grid of the objective and, per
inflation radius, the cost-aware search grid. :meth:`PlanContext.candidates` then does lines 4–10
for one robot: ONE multi-goal Dijkstra search from the robot to all its goals
(:func:`~teamsearch.planning.paths.shortest_path_tree`), re-parameterisation of every path for
the robot's speed and coverage, and scoring

    U(s) = IG(s | C) − c(s),      c(s) = w_c · (|s| / v_i) · R_i

given the cells C already claimed (a :class:`~teamsearch.planning.information.ClaimLedger`),
with R_i the robot's maximal information rate (:meth:`PlanContext.information_rate`, see
:mod:`teamsearch.planning.types`). When the robot reports the goal it is following
(``RobotState.goal_xy``), that goal is one more candidate of kind ``"current"``, and
:meth:`PlanContext.choose` gives it the commitment bonus ``goal_hysteresis · R_i · h``.

Speed: the search is bounded to ``search_radius_factor · v_max · h`` metres of cost (far goals
are only searched for when nothing nearer is reachable), candidate counts are capped (nearest
goals first, by straight-line distance) and on maps larger than ``max_search_cells`` the search
runs on a coarsened grid (a coarse cell is blocked if any of its fine cells is); IG always uses
the full-resolution value grid. Per team plan, each search grid is checked and flattened once
(:func:`~teamsearch.planning.paths.prepare_grid`) and every robot's search then reads its
distances and parents straight from the search workspace
(:func:`~teamsearch.planning.paths.search_prepared`), so a robot costs its search, not
O(rows · cols); the frontier components are labelled once for every tile size.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from teamsearch.errors import PlanningError
from teamsearch.planning.decomposition import Decomposition, vertical_cell_decomposition
from teamsearch.planning.frontiers import (
    FrontierCluster,
    frontier_clusters,
    frontier_components,
    frontier_mask,
)
from teamsearch.planning.information import ClaimLedger, fov_half_width_cells
from teamsearch.planning.pathbatch import (
    PathBatch,
    SearchGrid,
    _coarsen,
    _nearest_goals,
    _settled_distance,
    _trace_and_sample,
)
from teamsearch.planning.paths import (
    prepare_grid,
    search_prepared,
    shortest_path_tree,
    traversal_cost,
)
from teamsearch.planning.reparam import path_length_m, reparameterize
from teamsearch.planning.types import (
    Candidate,
    CandidateKind,
    PlannerConfig,
    PlanningView,
    RobotPlan,
    RobotState,
)
from teamsearch.sensing.raycast import visible_cells

__all__ = [
    "SQUEEZES",
    "PathBatch",
    "PlanContext",
    "SearchGrid",
    "argmax_utility",
    "order_robots",
    "plan_from_candidate",
]


SQUEEZES = (0.75, 0.5)
"""The clearances the planner tries last, as shares of a robot's inflation (the last grids
of :meth:`PlanContext.fallback_candidates`). A robot can drive through a doorway whose jambs
were still unknown when it planned; once they are seen, the full inflation (the radius, the
controller's safety margin and ``(√2 − 1)·res/2`` on top) can close that doorway behind it, and
the robot would be shut in (3 of 100 episodes on one held-out house). At 0.75 a 45° corridor
of willow_garage at 0.2 m cells stayed cut: its inflated walls leave a staircase of cells
linked only diagonally, and a diagonal step needs both orthogonal neighbours free (a lone
robot gave up at 2–10 % coverage in 9 of 20 episodes); at 0.5 the corridor is open. The
controller keeps the robot's true clearance whatever the path."""

_FALLBACK_CLOSER_CELLS = 4.0
"""A robot that falls back (``PlannerConfig.fallback``) goes to the view minimising its path
cost plus this many times the view's distance (cells) to the unsearched cell it looks at."""
_FALLBACK_VIEWS_TRIED = 64
"""How many of those views (best first) are ray-cast on the known walls to find one that sees
an unsearched cell."""


TURN_PROBE_M = 0.5
"""A path's heading is the bearing from its start to its first point this far (m) from it."""


def initial_turn_rad(waypoints_xy: NDArray[np.float64], heading_rad: float) -> float:
    """|Δθ| ∈ [0, π] between ``heading_rad`` and a path's heading: the bearing from its first
    point to its first point at least :data:`TURN_PROBE_M` away (its last, if none; 0 for a
    path of one point).

    >>> round(initial_turn_rad(np.array([[0.0, 0.0], [0.1, 0.0], [0.0, 2.0]]), 0.0), 4)
    1.5708
    >>> initial_turn_rad(np.array([[0.0, 0.0], [-1.0, 0.0]]), 0.5 * math.pi)
    1.5707963267948966
    """
    if len(waypoints_xy) < 2:
        return 0.0
    d = np.hypot(waypoints_xy[1:, 0] - waypoints_xy[0, 0], waypoints_xy[1:, 1] - waypoints_xy[0, 1])
    far = np.flatnonzero(d >= TURN_PROBE_M)
    k = 1 + (int(far[0]) if far.size else len(d) - 1)
    dx, dy = waypoints_xy[k] - waypoints_xy[0]
    if dx == 0.0 and dy == 0.0:
        return 0.0
    return abs((math.atan2(dy, dx) - heading_rad + math.pi) % (2.0 * math.pi) - math.pi)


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
        self.robots = order_robots(robots)
        # coarse search cells no wider than the narrowest robot (PlannerConfig.max_search_cells)
        self.factor = config.downsample_for(
            view.frame.shape, view.frame.resolution_m,
            2.0 * min((r.spec.radius_m for r in self.robots), default=math.inf))
        self._grids: dict[tuple[float, int], SearchGrid] = {}
        self._occupied = view.known.occupied_mask
        self.starts = self.start_cells(self.robots)
        # team-independent goals: a robot's candidates never depend on who else is planned
        self._frontiers: dict[tuple[int, float], tuple[FrontierCluster, ...]] = {}
        self._local_goals: dict[tuple[int, float], NDArray[np.int64]] = {}
        self._components: tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp]] | None
        self._components = None
        self._labels3: NDArray[np.int32] | None = None
        self._fallback: tuple[NDArray[np.bool_], NDArray[np.int32]] | None = None
        self.decomposition: Decomposition = vertical_cell_decomposition(
            view.unsearched_mask,
            passable=view.known.passable(unknown_is_free=math.isfinite(config.unknown_cost)),
        )
        self.global_goals = self.decomposition.waypoints()
        self.frontier = frontier_mask(view.known, adjacency=config.frontier_adjacency,
                                      unsearched=view.unsearched)
        self.any_frontier = bool(self.frontier.any())
        self.value_per_cell = self._value_per_cell()

    def _value_per_cell(self) -> float:
        """ν, the value of one fully informative cell: 1 bit (``occupancy``), or the mean
        belief over the cells that still hold target mass (``target``; 0 when none does)."""
        if self.config.objective == "occupancy":
            return 1.0
        support = int(np.count_nonzero(self.value > 0.0))
        return float(self.value.sum()) / support if support else 0.0

    def information_rate(self, robot: RobotState) -> float:
        """R_i = 2·a_i·v_i/δ² · ν (· Pd for ``target``), bits/s: the robot's most informative
        sweep (FOV width a_i ≥ δ/2 moving at top speed over cells worth ν each).

        The unit in which travel cost and goal commitment are priced (see
        :class:`~teamsearch.planning.types.PlannerConfig`).
        """
        spec, res = robot.spec, self.frame.resolution_m
        width_m = 2.0 * max(spec.fov_half_width_m, 0.5 * res)
        rate = width_m * spec.max_speed_mps / res**2 * self.value_per_cell
        if self.config.objective == "target":
            rate *= spec.detection_probability
        return rate

    def commitment_bits(self, robot: RobotState) -> float:
        """The current goal's bonus in :meth:`choose`: ``goal_hysteresis · R_i · horizon_s``
        (``goal_hysteresis · R_i`` for the ``rate`` utility, which is in bits/s)."""
        cfg = self.config
        bonus = cfg.goal_hysteresis * self.information_rate(robot)
        return bonus if cfg.utility == "rate" else bonus * cfg.horizon_s

    def current_goal(self, robot: RobotState) -> NDArray[np.int64]:
        """``(0 or 1, 2)``: the cell of the robot's reported goal, when goal commitment is on,
        the goal lies on the map and the robot is farther from it than its FOV half-width
        (nearer, it sees the goal's surroundings already and is free to move on)."""
        g = robot.goal_xy
        none = np.zeros((0, 2), np.int64)
        if g is None or self.config.goal_hysteresis <= 0.0:
            return none
        reach_m = max(robot.spec.fov_half_width_m, self.frame.resolution_m)
        if math.hypot(g[0] - robot.x_m, g[1] - robot.y_m) <= reach_m:
            return none
        cells, inside = self.frame.world_to_cell_masked(np.array([g], dtype=np.float64))
        if not inside[0] or tuple(cells[0].tolist()) == self.starts[robot.spec.name]:
            return none
        return cells.astype(np.int64).reshape(1, 2)

    def choose(self, robot: RobotState, candidates: Sequence[Candidate],
               allowed: Sequence[bool] | None = None) -> int | None:
        """argmax U with the ``"current"`` candidate's commitment bonus (see
        :func:`argmax_utility`), over the ``allowed`` candidates when any is allowed."""
        if allowed is not None and any(allowed) and not all(allowed):
            keep = [i for i, ok in enumerate(allowed) if ok]
            best = argmax_utility([candidates[i] for i in keep], self.commitment_bits(robot))
            return None if best is None else keep[best]
        return argmax_utility(candidates, self.commitment_bits(robot))

    def new_ledger(self) -> ClaimLedger:
        """An empty :class:`ClaimLedger` on the objective's value grid (occlusion-aware when
        ``config.occlusion``)."""
        return ClaimLedger(self.value, self._occupied if self.config.occlusion else None)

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
            if self._components is None:  # shared by every tile size and inflation
                self._components = frontier_components(self.frontier, cfg.min_frontier_cells)
            self._frontiers[key] = frontier_clusters(
                self.view.known, cfg.min_frontier_cells, adjacency=cfg.frontier_adjacency,
                passable=self.grid(key[1]).enterable_fine, tile_cells=key[0],
                components=self._components,
            )
        return self._frontiers[key]

    def local_goals(self, robot: RobotState) -> NDArray[np.int64]:
        """``(L, 2)`` frontier goal cells of the robot (cached)."""
        key = (self.frontier_tile_cells(robot), self.inflation_m(robot))
        if key not in self._local_goals:
            self._local_goals[key] = np.array(
                [c.goal_cell for c in self.frontiers(robot)], dtype=np.int64).reshape(-1, 2)
        return self._local_goals[key]

    # ------------------------------------------------------------------ grids
    def inflation_m(self, robot: RobotState) -> float:
        """Obstacle inflation for ``robot``: the config's, else the robot's radius."""
        r = self.config.inflation_radius_m
        return robot.spec.radius_m if r is None else r

    def grid(self, inflation_m: float, factor: int | None = None) -> SearchGrid:
        """The (cached) search grid for one inflation radius (coarsened by ``factor``, default
        the config's for this map)."""
        f = self.factor if factor is None else int(factor)
        key = (float(inflation_m), f)
        if key not in self._grids:
            known = self.view.known
            cfg = self.config
            cost = traversal_cost(known, inflation_radius_m=key[0], unknown_cost=cfg.unknown_cost,
                                  frame_is_wall=cfg.frame_is_wall,
                                  clearance_cost=cfg.clearance_cost,
                                  clearance_band_m=cfg.clearance_band_m)
            passable = known.passable(unknown_is_free=True)
            enterable = passable & np.isfinite(cost)
            frame = self.frame
            if f > 1:
                frame = frame.with_shape(-(-frame.rows // f), -(-frame.cols // f),
                                         resolution_m=frame.resolution_m * f)
                passable, cost = _coarsen(passable, cost, f)
            grid = SearchGrid(frame, f, passable, cost, enterable, prepare_grid(passable, cost))
            self._grids[key] = grid
        return self._grids[key]

    def start_cells(self, robots: Sequence[RobotState]) -> dict[str, tuple[int, int]]:
        """The robots' full-resolution cells, by name.

        Raises:
            PlanningError: a robot is outside the map or on a known-occupied cell.
        """
        if not robots:
            return {}
        xy = np.array([[r.x_m, r.y_m] for r in robots], dtype=np.float64)
        cells, inside = self.frame.world_to_cell_masked(xy)
        out: dict[str, tuple[int, int]] = {}
        for robot, (r, c), ok in zip(robots, cells.tolist(), inside.tolist(), strict=True):
            name, x, y = robot.spec.name, robot.x_m, robot.y_m
            if not ok:
                raise PlanningError(f"robot {name!r} at ({x:.3f}, {y:.3f}) m is outside the "
                                    f"map {self.frame.extent}")
            if self._occupied[r, c]:
                raise PlanningError(
                    f"robot {name!r} at ({x:.3f}, {y:.3f}) m starts inside an obstacle "
                    f"(cell ({r}, {c}) is occupied in the known map)"
                )
            out[name] = (r, c)
        return out

    # ------------------------------------------------------------------ candidates
    def nearest(self, robot: RobotState, goals: NDArray[np.int64], cap: int) -> NDArray[np.int64]:
        """Indices of the ``cap`` goals nearest the robot (straight line; ties by index),
        excluding goals on the robot's own cell."""
        sr, sc = self.starts[robot.spec.name]
        return _nearest_goals(goals, sr, sc, cap)

    def goal_set(self, robot: RobotState) -> tuple[NDArray[np.int64], list[CandidateKind]]:
        """The robot's capped goals: global (decomposition) first, then local (frontier),
        then its current goal (:meth:`current_goal`, kind ``"current"``) if any."""
        cfg = self.config
        gi = self.nearest(robot, self.global_goals, cfg.max_global_candidates)
        local = self.local_goals(robot)
        li = self.nearest(robot, local, cfg.max_local_candidates)
        cur = self.current_goal(robot)
        goals = np.concatenate([self.global_goals[gi], local[li], cur]).reshape(-1, 2)
        kinds: list[CandidateKind] = ["global"] * gi.size
        kinds += ["local"] * li.size
        kinds += ["current"] * cur.shape[0]
        return goals.astype(np.int64), kinds

    def search(
        self, robot: RobotState, goals: NDArray[np.int64], grid: SearchGrid | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.signedinteger[Any]]]:
        """One Dijkstra from the robot towards the goals (full-resolution cells) on its search
        grid, bounded by ``search_radius_factor · v_max · h``; widened to the whole map when no
        goal lies within the bound.

        Returns:
            ``(distance, parent)``: the search cost of each goal's search-grid cell (``inf``
            where not settled), and a flat parent array of the search grid that is valid along
            the shortest paths to the settled goals (the start is its own parent). ``parent``
            may be a view of this thread's search workspace: use it before the next search.
        """
        grid = grid or self.grid(self.inflation_m(robot))
        f = grid.factor
        sr, sc = self.starts[robot.spec.name]
        start = (sr // f, sc // f)
        gs = goals // f
        spec = robot.spec
        bound = (self.config.search_radius_factor * spec.max_speed_mps * self.config.horizon_s
                 / grid.frame.resolution_m)
        # a goal farther than the bound in a straight line cannot be settled within it: leave
        # it out, so that the search stops as soon as every goal in range is settled
        near = np.hypot(gs[:, 0] - start[0], gs[:, 1] - start[1]) <= bound
        cols_s = grid.frame.cols
        gflat = gs[:, 0] * cols_s + gs[:, 1]
        start_flat = start[0] * cols_s + start[1]
        if grid.prepared.enterable[start_flat]:
            # the lean path: the grid was checked once, results are read from the workspace
            for sub, limit in ((gflat[near], bound), (gflat, math.inf)):
                if sub.size == 0:
                    continue
                ws = search_prepared(grid.prepared, start_flat, sub, limit)
                assert ws is not None
                dist = _settled_distance(ws.g, ws.mark, ws.closed, gflat)
                if limit == math.inf or np.any(np.isfinite(dist)):
                    return dist, ws.parent
        passable = grid.passable
        if not passable[start]:  # a coarse start block that also holds an obstacle
            passable = passable.copy()
            passable[start] = True
        if np.any(near):
            tree = shortest_path_tree(passable, start, goals=gs[near], cost=grid.cost,
                                      max_length=bound)
            dist = tree.distance_at(gs)
            if np.any(np.isfinite(dist)):
                return dist, tree.parent.reshape(-1)
        tree = shortest_path_tree(passable, start, goals=gs, cost=grid.cost)
        return tree.distance_at(gs), tree.parent.reshape(-1)

    def geometry(
        self, robot: RobotState, goals: NDArray[np.int64], grid: SearchGrid | None = None
    ) -> PathBatch:
        """Search, then trace, re-parameterise and locate the samples of every goal's path
        (on ``grid``, default the robot's own search grid)."""
        goals = np.ascontiguousarray(goals, dtype=np.int64).reshape(-1, 2)
        grid = grid or self.grid(self.inflation_m(robot))
        dist, parent = self.search(robot, goals, grid)
        f = grid.factor
        gs = goals // f
        # a fine goal whose own cell is blocked for this robot is not reachable
        reached = np.isfinite(dist) & grid.enterable_fine[goals[:, 0], goals[:, 1]]
        cols_s = grid.frame.cols
        spec, cfg, fr = robot.spec, self.config, self.frame
        sr, sc = self.starts[robot.spec.name]
        start = (sr // f) * cols_s + sc // f
        out = _trace_and_sample(
            parent, cols_s, start, gs[:, 0] * cols_s + gs[:, 1], reached,
            goals, robot.x_m, robot.y_m, fr.origin_x_m, fr.origin_y_m,
            grid.frame.resolution_m, fr.resolution_m, f > 1, fr.rows, fr.cols,
            spec.max_speed_mps * cfg.sample_dt_s, spec.max_speed_mps * cfg.horizon_s,
        )
        for a in out:
            a.setflags(write=False)
        return PathBatch(goals, reached, np.where(reached, dist, np.inf), *out)

    def sample_cells(self, samples_xy: NDArray[np.float64]) -> NDArray[np.int64]:
        """Full-resolution cells of world samples (clipped onto the grid)."""
        cells = self.frame.world_to_cell_unchecked(samples_xy)
        cells[:, 0] = np.clip(cells[:, 0], 0, self.frame.rows - 1)
        cells[:, 1] = np.clip(cells[:, 1], 0, self.frame.cols - 1)
        return cells

    def half_width(self, robot: RobotState) -> int:
        """The robot's FOV half-width in full-resolution cells."""
        return fov_half_width_cells(robot.spec.fov_half_width_m, self.frame.resolution_m)

    def _price(self, robot: RobotState, ig: NDArray[np.float64], length_m: NDArray[np.float64],
               turn_s: NDArray[np.float64] | float = 0.0,
               ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(IG, cost) with Pd applied for the target objective; c = w_c·(|s|/v_i + t_turn)·R_i
        (``t_turn`` = 0 unless ``PlannerConfig.turn_cost``)."""
        spec, cfg = robot.spec, self.config
        if cfg.objective == "target":
            ig = ig * spec.detection_probability
        rate = self.information_rate(robot)
        return ig, cfg.travel_cost_weight * rate * (length_m / spec.max_speed_mps + turn_s)

    def turn_s(self, robot: RobotState, waypoints_xy: NDArray[np.float64],
               offsets: NDArray[np.int64]) -> NDArray[np.float64]:
        """Per path (``waypoints_xy[offsets[k]:offsets[k+1]]``): the time to turn from the
        robot's heading onto it, |Δθ| / ω_max, s (zeros unless ``PlannerConfig.turn_cost``)."""
        out = np.zeros(len(offsets) - 1)
        if not self.config.turn_cost:
            return out
        for k in range(len(out)):
            wp = waypoints_xy[offsets[k] : offsets[k + 1]]
            out[k] = initial_turn_rad(wp, robot.theta_rad) / robot.spec.max_yaw_rate_rps
        return out

    def utilities(self, robot: RobotState, ig: NDArray[np.float64], cost: NDArray[np.float64],
                  length_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """U per candidate: IG − c (``difference``) or IG / (|s|/v_i + Δt) (``rate``)."""
        if self.config.utility == "rate":
            out: NDArray[np.float64] = ig / (length_m / robot.spec.max_speed_mps
                                             + self.config.sample_dt_s)
            return out
        return ig - cost

    def score(
        self,
        robot: RobotState,
        kind: CandidateKind,
        goal: NDArray[np.int64],
        path_cells: NDArray[np.int64],
        search_cost: float,
        waypoints_xy: NDArray[np.float64],
        ledger: ClaimLedger,
    ) -> Candidate:
        """Re-parameterise one polyline for the robot and score U = IG − c (see ``_price``)."""
        cfg = self.config
        samples = reparameterize(waypoints_xy, robot.spec.max_speed_mps, cfg.sample_dt_s,
                                 cfg.horizon_s)
        cells = self.sample_cells(samples)
        ig0 = ledger.gain(cells, self.half_width(robot))
        length = path_length_m(waypoints_xy)
        turn = self.turn_s(robot, waypoints_xy, np.array([0, len(waypoints_xy)]))
        ig, cost = self._price(robot, np.array([ig0]), np.array([length]), turn)
        util = self.utilities(robot, ig, cost, np.array([length]))
        return Candidate(kind, (int(goal[0]), int(goal[1])), path_cells, waypoints_xy, samples,
                         float(ig[0]), float(cost[0]), float(util[0]), length,
                         cells, search_cost)

    def candidates(
        self,
        robot: RobotState,
        ledger: ClaimLedger,
        goals: NDArray[np.int64] | None = None,
        kinds: Sequence[CandidateKind] | None = None,
        batch: PathBatch | None = None,
    ) -> tuple[Candidate, ...]:
        """Every reachable candidate of the robot, scored given ``ledger``'s claims
        (``batch``: the geometry of ``goals`` if already computed)."""
        if goals is None or kinds is None:
            goals, kinds = self.goal_set(robot)
        if goals.shape[0] == 0:
            return ()
        b = self.geometry(robot, goals) if batch is None else batch
        ig, cost = self._price(robot, ledger.gains(b.sample_cells, b.sample_offsets,
                                                   self.half_width(robot)), b.length_m,
                               self.turn_s(robot, b.waypoints_xy, b.waypoint_offsets))
        util = self.utilities(robot, ig, cost, b.length_m)
        keep = np.flatnonzero(b.reached)
        ks = keep.tolist()
        po, wo, so = b.path_offsets.tolist(), b.waypoint_offsets.tolist(), b.sample_offsets.tolist()
        pc, wp, sp, scs = b.path_cells, b.waypoints_xy, b.samples_xy, b.sample_cells
        return Candidate.trusted_many(
            [kinds[k] for k in ks], [tuple(g) for g in goals[keep].tolist()],
            [pc[po[k] : po[k + 1]] for k in ks], [wp[wo[k] : wo[k + 1]] for k in ks],
            [sp[so[k] : so[k + 1]] for k in ks], ig[keep].tolist(), cost[keep].tolist(),
            util[keep].tolist(), b.length_m[keep].tolist(), [scs[so[k] : so[k + 1]] for k in ks],
            b.search_cost[keep].tolist(),
        )

    def claim(self, robot: RobotState, candidate: Candidate, ledger: ClaimLedger) -> None:
        """Add the candidate's FOV union to the claimed cells."""
        ledger.claim(candidate.sample_cells, self.half_width(robot))

    # ------------------------------------------------------------------ team allocation
    def region_labels(self, cells: NDArray[np.int64]) -> NDArray[np.int64]:
        """The decomposition cell of each goal cell ``(G, 2)``: its own label inside the
        unsearched region, else the largest label of its 8 neighbours (a frontier goal lies
        just outside the region), else -1."""
        if self._labels3 is None:
            lab = self.decomposition.labels
            self._labels3 = ndimage.maximum_filter(lab, size=3, mode="constant", cval=-1)
        lab = self.decomposition.labels[cells[:, 0], cells[:, 1]].astype(np.int64)
        near = self._labels3[cells[:, 0], cells[:, 1]].astype(np.int64)
        out: NDArray[np.int64] = np.where(lab >= 0, lab, near)
        return out

    def allocation_weights(
        self, batches: dict[str, PathBatch]
    ) -> dict[str, NDArray[np.float64]]:
        """Speed-aware allocation (``PlannerConfig.allocation_share``): per robot, a weight
        per cell, 1 where no other robot reaches the cell's decomposition cell more than
        ``allocation_slack_s`` sooner (travel time |s|/v along each robot's own search to its
        candidate goals there), ``allocation_share`` where one does."""
        cfg = self.config
        n_cells = len(self.decomposition.cells)
        names = [r.spec.name for r in self.robots]
        times = np.full((len(names), n_cells + 1), np.inf)  # last column: no label
        for i, robot in enumerate(self.robots):
            b = batches[robot.spec.name]
            if not b.goals.shape[0]:
                continue
            lab = self.region_labels(b.goals)
            lab = np.where(lab >= 0, lab, n_cells)
            t = np.where(b.reached, b.length_m / robot.spec.max_speed_mps, np.inf)
            np.minimum.at(times[i], lab, t)
        times[:, n_cells] = np.inf
        best = times.min(axis=0)
        labels = self.decomposition.labels
        out: dict[str, NDArray[np.float64]] = {}
        for i, name in enumerate(names):
            lose = np.isfinite(best) & (times[i] > best + cfg.allocation_slack_s)
            w_lab = np.where(lose, cfg.allocation_share, 1.0)
            w_lab[n_cells] = 1.0
            out[name] = w_lab[np.where(labels >= 0, labels, n_cells)]
        return out

    # ------------------------------------------------------------------ never give up
    def fallback_candidates(
        self, robot: RobotState, ledger: ClaimLedger, goals: NDArray[np.int64],
        kinds: Sequence[CandidateKind],
    ) -> tuple[Candidate, ...]:
        """Candidates of a robot whose regular goals (``goals``, ``kinds``: its
        :meth:`goal_set`) are all unreachable (see ``PlannerConfig.fallback``): those goals on
        the full-resolution grid (a coarsened grid closes narrow doorways) with the clearance
        reduced to the robot's radius, then to the shares ``SQUEEZES`` of it, else one view of
        an unsearched cell next to a frontier (any cluster size): within half the robot's FOV
        half-width of the cell, the first by path cost plus nearness to the cell that sees it
        past the known walls. Empty: no unsearched cell is left that the robot can reach or
        see."""
        inflation = self.inflation_m(robot)
        # an inflation of the radius keeps every cell centre at least the radius from the
        # nearest obstacle's edge: where the robot fits (the simulator's placement rule)
        least = min(inflation, robot.spec.radius_m)
        grids = [self.grid(infl, f)
                 for infl in dict.fromkeys((inflation, least, *(k * least for k in SQUEEZES)))
                 for f in dict.fromkeys((self.factor, 1))
                 if (infl, f) != (inflation, self.factor)]
        if goals.shape[0]:
            for grid in grids:
                cands = self.candidates(robot, ledger, goals, kinds,
                                        batch=self.geometry(robot, goals, grid))
                if cands:
                    return cands
        if not self.any_frontier:
            return ()
        grid = grids[-1] if grids else self.grid(inflation)
        todo, gap = self._fallback_targets()
        # within half the FOV of it: the robot stops up to its goal tolerance short of the
        # view, and the cell must still be in its square then
        h = max(self.half_width(robot) // 2, 1)
        views = np.argwhere((gap <= h) & grid.enterable_fine).astype(np.int64)
        sr, sc = self.starts[robot.spec.name]
        views = views[(views[:, 0] != sr) | (views[:, 1] != sc)]
        if not views.shape[0]:
            return ()
        dist, _ = self.search(robot, views, grid)
        reach = np.flatnonzero(np.isfinite(dist))
        if not reach.size:
            return ()
        # the view to go to: near the robot AND near the unsearched cell. A view at the edge
        # of the square may not see it (occlusion, the range's corners), and the utility
        # would keep the robot there for the optimistic gain of cells it can never see:
        # one cell closer to the unsearched cell is worth FALLBACK_CLOSER_CELLS of travel.
        key = dist[reach] + _FALLBACK_CLOSER_CELLS * gap[views[reach, 0], views[reach, 1]]
        order = reach[np.argsort(key, kind="stable")]
        # the first of them that sees an unsearched cell, rays stopping at known walls and at
        # unknown cells (a view behind the end of a wall is near the cell and blind to it)
        known = self.view.known
        walls = known.occupied_mask | known.unknown_mask
        spec = robot.spec
        pick = order[:1]
        for k in order[:_FALLBACK_VIEWS_TRIED]:
            x, y = self.frame.cell_to_world(views[k][None, :])[0]
            cells, _ = visible_cells(walls, self.frame, float(x), float(y),
                                     spec.fov_half_width_m, spec.range_m)
            if todo[cells[:, 0], cells[:, 1]].any():
                pick = np.array([k])
                break
        goals = views[pick]
        return self.candidates(robot, ledger, goals, ["local"],
                               batch=self.geometry(robot, goals, grid))

    def _fallback_targets(self) -> tuple[NDArray[np.bool_], NDArray[np.int32]]:
        """The unsearched cells next to a frontier (not the frontier cells: a view at the edge
        of the square leaves the unsearched cell just outside it) and each cell's chessboard
        distance to the nearest of them: the same for every robot, computed once per plan."""
        if self._fallback is None:
            todo = self.view.unsearched_mask & ndimage.binary_dilation(
                self.frontier, structure=np.ones((3, 3), bool))
            self._fallback = (todo, ndimage.distance_transform_cdt(~todo, metric="chessboard"))
        return self._fallback

    def no_plan_reason(self, robot: RobotState) -> str:
        """Why a robot has no candidate."""
        x, y = robot.x_m, robot.y_m
        if self.global_goals.shape[0] == 0 and not self.any_frontier:
            return "no candidate goal: the map has no frontier and no unsearched cell left"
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


def argmax_utility(candidates: Sequence[Candidate], commitment_bits: float = 0.0) -> int | None:
    """Index of the highest utility; ties go to the first (global before local, nearer first).

    With ``commitment_bits`` > 0 every ``"current"`` candidate (the goal the robot follows)
    counts ``commitment_bits`` more, and wins ties: another goal is chosen only when its U
    beats the current goal's by more than the bonus. The bonus steers the choice only; each
    candidate's ``utility`` stays U = IG − c.

    >>> from teamsearch.planning.types import Candidate
    >>> def cand(kind, u):
    ...     z = np.zeros((1, 2))
    ...     return Candidate(kind, (0, 0), z.astype(np.int64), z, z, u, 0.0, u, 0.0)
    >>> cands = [cand("local", 10.0), cand("current", 9.0)]
    >>> argmax_utility(cands), argmax_utility(cands, commitment_bits=1.0)
    (0, 1)
    """
    if not candidates:
        return None
    u = np.array([c.utility for c in candidates])
    if commitment_bits > 0.0:
        current = np.array([c.kind == "current" for c in candidates])
        if current.any():
            u = u + commitment_bits * current
            best = float(u.max())
            hits = np.flatnonzero(current & (u >= best))
            if hits.size:
                return int(hits[0])
    return int(np.argmax(u))
