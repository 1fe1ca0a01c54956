"""The occupancy map value type, in the ROS ``nav_msgs/OccupancyGrid`` convention."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from teamsearch.geometry.frame import Frame

UNKNOWN: int = -1
"""Occupancy value of an unknown cell."""
FREE: int = 0
"""Occupancy value of a free cell."""
OCCUPIED: int = 100
"""Occupancy value of an occupied cell."""


def _read_only(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    mask.setflags(write=False)
    return mask


@dataclass(frozen=True, eq=False)
class OccupancyMap:
    """An immutable occupancy grid on a :class:`Frame`.

    Attributes:
        frame: where the grid lies in the world.
        occupancy: int8 ``[row, col]`` array; -1 unknown, 0 free, 100 occupied, 1..99 the
            occupancy probability in percent (``mode: scale`` maps). Stored read-only.
        source: the file it came from, or a description, for messages.

    >>> m = OccupancyMap(Frame(0, 0, 1.0, 2, 3), np.array([[0, 100, -1], [0, 0, 0]], np.int8))
    >>> int(m.free_mask.sum()), int(m.occupied_mask.sum()), int(m.unknown_mask.sum())
    (4, 1, 1)
    """

    frame: Frame
    occupancy: NDArray[np.int8]
    source: str = field(default="<memory>", compare=False)

    def __post_init__(self) -> None:
        occ = np.asarray(self.occupancy)
        if occ.shape != self.frame.shape:
            raise ValueError(f"occupancy shape {occ.shape} != frame shape {self.frame.shape}")
        if occ.dtype != np.int8:
            if occ.size and (occ.min() < -1 or occ.max() > 100):
                raise ValueError("occupancy values must lie in -1..100")
            occ = occ.astype(np.int8)
        elif occ.size and (occ.min() < -1 or occ.max() > 100):
            raise ValueError("occupancy values must lie in -1..100")
        occ = np.array(occ, dtype=np.int8, copy=True)
        occ.setflags(write=False)
        object.__setattr__(self, "occupancy", occ)

    def __eq__(self, other: object) -> bool:
        """Equal frames and equal values (``source`` is not compared)."""
        if not isinstance(other, OccupancyMap):
            return NotImplemented
        return self.frame == other.frame and np.array_equal(self.occupancy, other.occupancy)

    def __hash__(self) -> int:
        return hash((self.frame, self.occupancy.tobytes()))

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``."""
        return self.frame.shape

    @cached_property
    def free_mask(self) -> NDArray[np.bool_]:
        """Cells known to be free (value 0). Computed once, read-only."""
        return _read_only(np.equal(self.occupancy, FREE))

    @cached_property
    def occupied_mask(self) -> NDArray[np.bool_]:
        """Cells known to be occupied (value 100; scale maps: value ≥ 50). Computed once,
        read-only."""
        return _read_only(np.greater_equal(self.occupancy, 50))

    @cached_property
    def unknown_mask(self) -> NDArray[np.bool_]:
        """Cells of unknown state (value -1). Computed once, read-only."""
        return _read_only(np.equal(self.occupancy, UNKNOWN))

    def passable(self, *, unknown_is_free: bool = False) -> NDArray[np.bool_]:
        """Boolean ``[row, col]`` grid of cells a point robot may enter."""
        p = (self.occupancy >= 0) & (self.occupancy < 50)
        if unknown_is_free:
            p = p | self.unknown_mask
        return p

    def with_occupancy(
        self, occupancy: NDArray[np.int8], frame: Frame | None = None
    ) -> OccupancyMap:
        """A new map with other values (and optionally another frame), same source."""
        return OccupancyMap(frame or self.frame, occupancy, self.source)
