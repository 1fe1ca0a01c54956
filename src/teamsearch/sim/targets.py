"""Several targets in the simulator (issue 16, item 3): ``targets: [...]`` and ``goal: all | any``.

The first entry of ``targets`` is the scenario's ``target`` (the simulator's own true target,
whose detections feed the team's belief as before); the others are
:class:`~teamsearch.sim.people.Walkers`, each with its own motion, started at its
``start_xy_m`` or on a random free cell of the robots' region (seeded). An extra target is
found at the first sensing step in which it stands in a cell of some robot's view and that
robot's detector fires (probability ``Pd``, drawn from this module's own generator): the same
rule as the first target, without its position noise.

**One belief, not one per target.** The team's belief is over "a target not yet found": for
targets with the same prior (uniform over where a target may be) and the same detector, the
posterior of every missing target after the same looks is the same grid (the prior times
``Π (1 − Pd)`` over the looks of each cell), so one grid represents them all, and an objective
summed over the ``k`` missing targets is ``k`` times the one-target objective: the planner's
choice is the same. The default objective (occupancy entropy over what is unsearched) does not
read the belief at all; the team sweeps until the goal is met.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from teamsearch.sensing import Observation
from teamsearch.sim.people import Walkers
from teamsearch.sim.specs import ScenarioSpec

__all__ = ["ExtraTargets"]


class ExtraTargets:
    """The targets of ``targets:`` after the first, and when each was found.

    Args:
        spec: the scenario (its ``extra_targets`` and ``goal``).
        free: the true map's free cells.
        region: where random starts and waypoints are drawn (the robots' reachable region).
        rng: the generator of their starts, motion and detections.
        robots_xy: ``(N, 2)`` the robots' starts: a random start lies outside every robot's
            first view (as the first target's, ``start.mode: random``), where the region
            allows.
    """

    def __init__(self, spec: ScenarioSpec, free: NDArray[np.bool_], region: NDArray[np.bool_],
                 rng: np.random.Generator, robots_xy: NDArray[np.float64]) -> None:
        frame = spec.true_map.frame
        self._frame = frame
        self.goal = spec.goal
        ok = region & free
        cx, cy = frame.cell_centers()
        hidden = ok.copy()
        for (x, y), a in zip(np.asarray(robots_xy).reshape(-1, 2), spec.agents):
            hidden &= (np.abs(cx - x) > a.fov_half_width_m) | (np.abs(cy - y) > a.fov_half_width_m)
        cells = np.argwhere(hidden if hidden.any() else ok)
        if len(cells) == 0:
            raise ValueError("no free cell for the targets")
        self.walkers: list[Walkers] = []
        for t in spec.extra_targets:
            if t.start_xy_m is None:
                start = frame.cell_to_world(cells[int(rng.integers(len(cells)))][None, :])[0]
            else:
                start = np.array(t.start_xy_m, dtype=np.float64)
            self.walkers.append(Walkers(
                free, frame, [start], t.motion, t.speed_mps if t.motion != "static" else 0.0,
                rng, region=region & free, view_range_m=t.view_range_m,
                headings_rad=None if t.heading_rad is None else [t.heading_rad]))
        self.found_s: list[float | None] = [None] * len(self.walkers)
        self._rng = rng

    @property
    def xy(self) -> NDArray[np.float64]:
        """``(K, 2)`` positions of the extra targets, metres."""
        return np.array([w.xy[0] for w in self.walkers], dtype=np.float64).reshape(-1, 2)

    def step(self, dt_s: float, robots_xy: NDArray[np.float64]) -> None:
        """Move the targets not found yet (a found target is reported and stays put)."""
        for w, t in zip(self.walkers, self.found_s):
            if t is None:
                w.step(dt_s, robots_xy)

    def sense(self, t_s: float, observations: Sequence[Observation]) -> None:
        """Mark the extra targets some robot's detector fires on in this step."""
        cols = self._frame.cols
        for k, w in enumerate(self.walkers):
            if self.found_s[k] is not None:
                continue
            cell = self._frame.cell_of_point(float(w.xy[0, 0]), float(w.xy[0, 1]))
            if cell is None:
                continue
            flat = cell[0] * cols + cell[1]
            for o in observations:
                if len(o.cells) and np.any(o.cells[:, 0] * cols + o.cells[:, 1] == flat) and (
                        self._rng.random() < o.spec.detection_probability):
                    self.found_s[k] = t_s
                    break

    def goal_met(self, first_found_s: float | None) -> bool:
        """``all``: the first target (found at ``first_found_s``) and every extra one are
        found; ``any``: one of them is."""
        times = [first_found_s, *self.found_s]
        if self.goal == "any":
            return any(t is not None for t in times)
        return all(t is not None for t in times)
