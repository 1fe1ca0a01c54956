"""Where an episode starts: the robots' poses and the target's start, drawn from the seed
(:func:`place_agents`; the start modes ``random`` and ``entry`` of
:class:`~teamsearch.sim.specs.StartSpec`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from teamsearch.planning.region import fits_mask
from teamsearch.sim.specs import AgentSpec, ScenarioSpec

__all__ = ["Placement", "place_agents"]


@dataclass(frozen=True)
class Placement:
    """Initial poses ``(N, 3)`` ``[x, y, θ]`` in rank order and the target start ``(x, y)``."""

    poses: NDArray[np.float64]
    target_xy: tuple[float, float]


def place_agents(spec: ScenarioSpec, rng: np.random.Generator) -> Placement:
    """Fill in random starts and target, drawn from ``rng`` (see
    :meth:`~teamsearch.sim.specs.ScenarioSpec.search_region`).

    The target lies in a free cell some robot can see from a cell it can enter as the planner
    inflates obstacles (so a search never ends short of it behind a doorway too narrow for
    the planner).

    ``mode: coverage`` has no target: the target stands one cell off the map's lower-left
    corner, where no sensor sees it.

    ``start.mode: random``: a random target lies outside the initial field of view of every
    robot with a fixed start (or at least ``target.min_start_distance_m`` from it, when the
    scenario sets that). A random robot start is a cell the robot can enter, at least
    ``r_i + r_j + 0.1`` m from the robots placed before it, whose field of view does not
    contain the target (or is ``min_start_distance_m`` away from it).

    ``start.mode: entry``: one entry point (fixed, or a cell every robot can enter, drawn
    from the seed); a random target at least ``start.min_target_distance_m`` from it (when no
    cell is that far: in the farther half of the distances the world offers); the robots in
    rank order at the enterable cells nearest the entry point along free paths, each disc at
    least ``start.gap_m`` from those placed before it.

    Each draw has its own child stream of ``rng`` (the target first, then robot 1, 2, …; the
    entry point from a child of the target's stream), so the first k robots and the target are
    placed identically in a team of k or of more robots: episodes with the same seed are
    paired across team sizes as well as across planners.
    """
    m = spec.true_map
    frame = m.frame
    found = spec.search_region()
    cx, cy = frame.cell_centers()
    target_rng, *robot_rngs = rng.spawn(1 + len(spec.agents))
    t = spec.target
    st = spec.start

    def hidden_from(x: float, y: float, fov_half_width_m: float) -> NDArray[np.bool_]:
        if t.min_start_distance_m is not None:
            return np.asarray(np.hypot(cx - x, cy - y) >= t.min_start_distance_m)
        return np.asarray((np.abs(cx - x) > fov_half_width_m)
                          | (np.abs(cy - y) > fov_half_width_m))

    def draw(mask: NDArray[np.bool_], stream: np.random.Generator) -> tuple[float, float]:
        cells = np.argwhere(mask)
        r, c = cells[int(stream.integers(len(cells)))]
        return float(cx[r, c]), float(cy[r, c])

    def heading(a: AgentSpec, stream: np.random.Generator) -> float:
        if a.start_theta_rad is not None:
            return a.start_theta_rad
        return float(stream.uniform(-math.pi, math.pi))

    ok_target = found.visible & m.passable()
    # mode: coverage has no target: it stands one cell off the map's corner, seen by nobody
    off_map = (frame.origin_x_m - frame.resolution_m, frame.origin_y_m - frame.resolution_m)
    poses = np.zeros((len(spec.agents), 3))
    if st.mode == "entry":
        if st.entry_xy_m is not None:
            entry = st.entry_xy_m
        else:
            entry = draw(found.core if found.core.any() else ok_target,
                         target_rng.spawn(1)[0])
        if spec.mode == "coverage":
            target = off_map
        elif t.start_xy_m is not None:
            target = (float(t.start_xy_m[0]), float(t.start_xy_m[1]))
        else:
            d = np.where(ok_target, np.hypot(cx - entry[0], cy - entry[1]), -1.0)
            far = d >= st.min_target_distance_m
            if not far.any():
                far = d >= 0.5 * float(d.max())
            target = draw(far, target_rng)
        entry_cell = frame.point_to_cell(*entry)
        geodesic: dict[int, NDArray[np.float64]] = {}
        for i, (a, stream) in enumerate(zip(spec.agents, robot_rngs)):
            enter = found.enterable[i]
            key = id(enter)
            if key not in geodesic:
                geodesic[key] = _entry_distance(enter, entry_cell)
            dist = geodesic[key]
            ok = np.isfinite(dist)
            for j in range(i):
                gap = a.radius_m + spec.agents[j].radius_m + st.gap_m
                ok &= np.hypot(cx - poses[j, 0], cy - poses[j, 1]) >= gap
            if not ok.any():  # a crowded entry: any enterable cell clear of the others
                ok = enter.copy()
            r, c = np.unravel_index(int(np.argmin(np.where(ok, dist, np.inf))), dist.shape)
            poses[i] = (float(cx[r, c]), float(cy[r, c]), heading(a, stream))
        return Placement(poses, target)
    if spec.mode == "coverage":
        target = off_map
    elif t.start_xy_m is not None:
        target = (float(t.start_xy_m[0]), float(t.start_xy_m[1]))
    else:
        hidden = ok_target.copy()
        for a in spec.agents:
            if a.start_xy_m is not None:
                hidden &= hidden_from(a.start_xy_m[0], a.start_xy_m[1], a.fov_half_width_m)
        target = draw(hidden if hidden.any() else ok_target, target_rng)
    for i, (a, stream) in enumerate(zip(spec.agents, robot_rngs)):
        if a.start_xy_m is not None:
            x, y = a.start_xy_m
        else:
            ok = found.enterable[i].copy()
            if not ok.any():
                ok = found.visible & fits_mask(m, a.radius_m)
            for j in range(i):
                d = np.hypot(cx - poses[j, 0], cy - poses[j, 1])
                far = ok & (d >= a.radius_m + spec.agents[j].radius_m + 0.1)
                ok = far if far.any() else ok
            unseen = ok & hidden_from(target[0], target[1], a.fov_half_width_m)
            x, y = draw(unseen if unseen.any() else ok, stream)
        poses[i] = (x, y, heading(a, stream))
    return Placement(poses, target)


def _entry_distance(enterable: NDArray[np.bool_], entry_cell: tuple[int, int]
                    ) -> NDArray[np.float64]:
    """Path length (cells, octile, no corner cutting) from the entry cell within
    ``enterable`` (inf where it cannot be reached)."""
    from teamsearch.planning.paths import distance_field_from

    if not enterable[entry_cell]:  # an entry cell outside this robot's enterable cells
        passable = enterable.copy()
        passable[entry_cell] = True
        return distance_field_from(passable, entry_cell)
    return distance_field_from(enterable, entry_cell)
