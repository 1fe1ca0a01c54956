"""The true target's motion in the simulated world: static, constant velocity reflecting off
walls, random waypoints along shortest paths, or an evader
(:class:`~teamsearch.sim.people.Walkers`). The robots never see this object; they see only
what their sensors report."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from teamsearch.planning.region import reachable_region
from teamsearch.sim.people import Walkers
from teamsearch.sim.specs import ScenarioSpec, agent_footprints

__all__: list[str] = []


class _TrueTarget:
    """The true target's motion (the robots never see this object)."""

    def __init__(self, spec: ScenarioSpec, xy: tuple[float, float], rng: np.random.Generator):
        self._spec = spec
        self._rng = rng
        self._passable = spec.true_map.passable()
        self.xy = np.array(xy, dtype=np.float64)
        heading = spec.target.heading_rad
        if heading is None:
            heading = float(rng.uniform(-math.pi, math.pi))
        self._v = spec.target.speed_mps * np.array([math.cos(heading), math.sin(heading)])
        self._path: NDArray[np.float64] = np.zeros((0, 2))
        region = reachable_region(spec.true_map, *agent_footprints(spec.agents),
                                  spec.agents_start_cell_hint())
        self._goals = np.argwhere(region & self._passable)
        self._evader = (Walkers(self._passable, spec.true_map.frame, [xy], "evasive",
                                spec.target.speed_mps, rng, region=region,
                                view_range_m=spec.target.view_range_m)
                        if spec.target.motion == "evasive" else None)

    def _free(self, xy: NDArray[np.float64]) -> bool:
        frame = self._spec.true_map.frame
        cells, inside = frame.world_to_cell_masked(xy.reshape(1, 2))
        return bool(inside[0]) and bool(self._passable[cells[0, 0], cells[0, 1]])

    def step(self, dt_s: float, robots_xy: NDArray[np.float64] | None = None) -> None:
        motion = self._spec.target.motion
        if motion == "static" or self._spec.target.speed_mps == 0.0:
            return
        if self._evader is not None:
            self._evader.step(dt_s, robots_xy)
            self.xy = self._evader.xy[0].copy()
            return
        if motion == "constant-velocity":
            nxt = self.xy + self._v * dt_s
            if not self._free(nxt):
                # Reflect: flip the component(s) whose move alone hits the wall.
                flip_x = not self._free(self.xy + np.array([self._v[0] * dt_s, 0.0]))
                flip_y = not self._free(self.xy + np.array([0.0, self._v[1] * dt_s]))
                if not (flip_x or flip_y):
                    flip_x = flip_y = True
                self._v = self._v * np.array([-1.0 if flip_x else 1.0, -1.0 if flip_y else 1.0])
                nxt = self.xy + self._v * dt_s
            if self._free(nxt):
                self.xy = nxt
            return
        self._waypoint_step(dt_s)

    def _waypoint_step(self, dt_s: float) -> None:
        from teamsearch.planning.paths import shortest_path

        frame = self._spec.true_map.frame
        budget = self._spec.target.speed_mps * dt_s
        for _ in range(4):
            if len(self._path) == 0:
                start = frame.point_to_cell(float(self.xy[0]), float(self.xy[1]))
                goal = self._goals[int(self._rng.integers(len(self._goals)))]
                path = shortest_path(self._passable, start, (int(goal[0]), int(goal[1])))
                if path is None or len(path.cells) < 2:
                    return
                self._path = frame.cell_to_world(path.cells[1:])
            while budget > 0 and len(self._path):
                d = self._path[0] - self.xy
                n = float(np.hypot(d[0], d[1]))
                if n <= budget:
                    self.xy = self._path[0].copy()
                    self._path = self._path[1:]
                    budget -= n
                else:
                    self.xy = self.xy + d / n * budget
                    budget = 0.0
            if budget <= 0:
                return
