"""Which of the cells the looks rules give up on really are out of every robot's sight.

:meth:`~teamsearch.session.layers.SearchedLayer.unobservable_parts` flags cells that many looks
had in their field of view without observing them: beside a known obstacle (the inside of a
wall, a cell behind a corner) after ``unobservable_looks`` misses, anywhere after
``FAR_LOOKS_FACTOR`` times as many. Looks are counted per sensing step, so an open corridor
behind a wall that robots keep driving past gathers the far count in seconds although a robot
that turned into it would see it at once; given up on, such a corridor is never searched (on
willow_garage 5 of 100 episodes ran to the time limit with the target in one, on arena2 one
ended ``exhausted``). :class:`HiddenCells` keeps such a far cell to search while
:func:`~teamsearch.planning.views.has_view` finds a cell the team can reach that sees it (on
the known map, with the planner's most permissive clearance), and gives it up otherwise, or
once it has been missed ``backstop`` times whatever the geometry says (the sensor, casting from
the robot's exact pose, may never resolve a cell that a ray between centres reaches). The cells
beside obstacles are given up on as before: at 1 m cells a robot standing at a view that the
centres say sees one of them may never observe it, and would stand there until the backstop.

A cell without a view keeps none as the team learns more (walls only appear, and the reachable
cells only shrink), so that verdict is kept; it is dropped when a wall cell disappears from the
known map or the reachable cells grow (a robot squeezed into another part of the building).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
from numpy.typing import NDArray

from teamsearch.geometry.frame import Frame
from teamsearch.maps.grid import OccupancyMap
from teamsearch.planning.information import fov_half_width_cells
from teamsearch.planning.types import RobotSpec
from teamsearch.planning.views import SQUEEZE, has_view, reachable_cells
from teamsearch.sensing import Observation

__all__ = ["BACKSTOP_LOOKS_FACTOR", "HiddenCells"]

BACKSTOP_LOOKS_FACTOR = 10
"""A cell missed this many times ``unobservable_looks`` looks is given up on even while some
reachable cell still sees it (the session's ``backstop_looks``)."""


class HiddenCells:
    """The session's record of the flagged cells that no reachable cell sees.

    Args:
        frame: the session's grid.
        backstop_looks: a cell missed this many times is hidden whatever its view (≥ 1).
    """

    def __init__(self, frame: Frame, backstop_looks: int) -> None:
        self._frame = frame
        self.backstop_looks = int(backstop_looks)
        self._no_view = np.zeros(frame.shape, dtype=bool)
        self._occupied = np.zeros(frame.shape, dtype=bool)
        self._reach: NDArray[np.bool_] | None = None
        self._observers: dict[str, tuple[float, float]] = {}

    def note(self, observations: Iterable[Observation]) -> None:
        """Remember where each robot last looked from (the reachable cells start there)."""
        for o in observations:
            self._observers[o.agent] = (o.x_m, o.y_m)

    def hidden(self, near: NDArray[np.bool_], far: NDArray[np.bool_],
               missed: NDArray[np.int32], known: OccupancyMap,
               robots: Sequence[RobotSpec]) -> NDArray[np.bool_]:
        """The cells given up on: all of ``near``, and those of ``far`` that no robot could
        see from where it can go or that were missed ``backstop_looks`` times."""
        occ = known.occupied_mask
        if np.any(self._occupied & ~occ):
            self._no_view[:] = False
            self._reach = None
        self._occupied = occ.copy()
        backstop = far & (missed >= self.backstop_looks)
        todo = far & ~self._no_view & ~backstop
        if not self._observers or not robots:
            return np.asarray(near | far)
        if not todo.any():
            return np.asarray(near | (far & (self._no_view | backstop)))
        xy = np.array(list(self._observers.values()), dtype=np.float64)
        starts, inside = self._frame.world_to_cell_masked(xy)
        res = self._frame.resolution_m
        reach = reachable_cells(known, SQUEEZE * min(r.radius_m for r in robots),
                                starts[inside])
        if self._reach is not None and np.any(reach & ~self._reach):
            self._no_view[:] = False
            todo = far & ~backstop
        self._reach = reach
        cells = np.argwhere(todo)
        h = max(fov_half_width_cells(r.fov_half_width_m, res) for r in robots)
        rng = max(r.range_m for r in robots) / res
        seen = has_view(cells, reach, occ, h, rng)
        blind = cells[~seen]
        self._no_view[blind[:, 0], blind[:, 1]] = True
        return np.asarray(near | (far & (self._no_view | backstop)))
