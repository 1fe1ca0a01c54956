"""Which cells the team can no longer look at: the planning view's consistency (no dead ends).

A cell stays to search only while some robot could still look at it. :class:`HiddenCells`
gives up on

- every free or unknown cell that no cell the team can reach sees
  (:func:`~teamsearch.planning.views.has_view`): the reachable cells are the known map's free
  and unknown cells 4-connected to the cells under the robots, with no clearance (whether a
  robot fits through a narrow gap is the planner's fallback's to judge: with the clearance
  here, one spurious wall cell beside a robot in a doorway cut it off from the whole map, and
  a lone robot gave up on willow_garage at 2 % coverage). A pocket behind a known wall, the
  unknown outside a closed building, is given up; every other unsearched cell of the planning
  view has a view some robot can drive to, and no planner heads for what it can never see
  (issue 14, item 5);
- the cells the looks rules flag
  (:meth:`~teamsearch.session.layers.SearchedLayer.unobservable_parts`): beside a known
  obstacle after ``unobservable_looks`` misses (at 1 m cells a robot standing at a view that
  the centres say sees such a cell may never observe it from its real pose); anywhere else
  only after ``backstop`` misses, whatever the geometry says. Looks are counted per sensing
  step, so an open corridor behind a wall that robots keep driving past gathers many misses in
  seconds although a robot that turned into it would see it at once (given up on after 50, on
  willow_garage 5 of 100 episodes ran to the time limit with the target in one).

A cell without a view keeps none as the team learns more (walls only appear, and the reachable
cells only shrink), so that verdict is kept; the verdicts within the sensor's reach of a wall
cell that disappears from the known map, or of a cell that joins the reachable ones (a robot
squeezed into another part of the building), are asked again.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from teamsearch.geometry.frame import Frame
from teamsearch.maps.grid import OccupancyMap
from teamsearch.maps.ops import disk_footprint
from teamsearch.planning.information import fov_half_width_cells
from teamsearch.planning.types import RobotSpec
from teamsearch.planning.views import has_view, reachable_cells
from teamsearch.sensing import Observation

__all__ = ["BACKSTOP_LOOKS_FACTOR", "HiddenCells"]

BACKSTOP_LOOKS_FACTOR = 10
"""A cell missed this many times ``unobservable_looks`` looks is given up on even while some
reachable cell still sees it (the session's ``backstop_looks``)."""


class HiddenCells:
    """The session's record of the cells that no reachable cell sees.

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
        """The cells given up on: every free or unknown cell no robot could see from where it
        can go, all of ``near``, and those of ``far`` missed ``backstop_looks`` times."""
        occ = known.occupied_mask
        given_up = near | (far & (missed >= self.backstop_looks))
        if not self._observers or not robots:
            self._occupied = occ.copy()
            return np.asarray(near | far)
        res = self._frame.resolution_m
        rng = max(r.range_m for r in robots) / res
        h = max(fov_half_width_cells(r.fov_half_width_m, res) for r in robots)
        xy = np.array(list(self._observers.values()), dtype=np.float64)
        reach = reachable_cells(known, 0.0,
                                _under(self._frame, xy, max(r.radius_m for r in robots)))
        # a wall cell that disappears opens only the rays through it, and a cell that joins
        # the reachable ones sees only cells within the sensor's reach of it: the verdicts
        # around them are asked again, the others kept
        changed = self._occupied & ~occ
        if self._reach is not None:
            changed |= reach & ~self._reach
        if changed.any():
            k = 2 * max(h, math.ceil(rng)) + 1
            self._no_view &= ~(ndimage.maximum_filter(changed.view(np.uint8), size=k) > 0)
        self._occupied = occ.copy()
        self._reach = reach
        todo = ~occ & ~reach & ~self._no_view
        # a cell farther than h from every reachable cell lies in no robot's square
        near_reach = ndimage.maximum_filter(reach.view(np.uint8), size=2 * h + 1) > 0
        self._no_view |= todo & ~near_reach
        cells = np.argwhere(todo & near_reach)
        blind = cells[~has_view(cells, reach, occ, h, rng)]
        self._no_view[blind[:, 0], blind[:, 1]] = True
        return np.asarray(given_up | self._no_view)


def _under(frame: Frame, xy: NDArray[np.float64], radius_m: float) -> NDArray[np.int64]:
    """The cell of each point of ``xy`` ``(N, 2)`` and the cells whose centres lie within
    ``radius_m`` of its centre (at least its 4-neighbours), inside the frame: where the robots
    are, whatever the map says of one cell."""
    disk = disk_footprint(max(radius_m, frame.resolution_m) / frame.resolution_m)
    disc = np.argwhere(disk) - disk.shape[0] // 2
    cells = (frame.world_to_cell_unchecked(xy)[:, None, :] + disc[None]).reshape(-1, 2)
    out: NDArray[np.int64] = cells[frame.contains_cell(cells)]
    return out
