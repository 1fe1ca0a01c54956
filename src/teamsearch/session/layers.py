"""The searched layer: what the team's fields of view have covered, with the detector's Pd.

The map says what is free, occupied or unknown; the searched layer says where the team has
looked. On a map built by sensing the two coincide (a cell becomes known when it is seen); on
a prebuilt map (map_server, slam_toolbox) the whole building is known before anyone has looked
anywhere, and only this layer tells the planner where the target may still hide.

Per cell it keeps ``s(x) = 1 − Π_k (1 − Pd_k)`` over the looks ``k`` at that cell: the
probability that a static target there would have been detected by now.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from teamsearch.geometry.frame import Frame
from teamsearch.sensing import Observation

__all__ = ["SearchedLayer", "resample_to_frame"]


def resample_to_frame(
    values: NDArray[np.generic], old: Frame, new: Frame, fill: float | bool
) -> NDArray[np.generic]:
    """``values`` on ``old`` carried to ``new``: each new cell takes the old cell under its
    centre, or ``fill`` where the new frame reaches outside the old one (a SLAM map that grew).

    >>> a = np.array([[1.0, 2.0]])
    >>> resample_to_frame(a, Frame(0, 0, 1.0, 1, 2), Frame(0, 0, 1.0, 1, 3), 0.0).tolist()
    [[1.0, 2.0, 0.0]]
    """
    xs, ys = new.cell_centers()
    centres = np.stack([xs.ravel(), ys.ravel()], axis=1)
    cells, inside = old.world_to_cell_masked(centres)
    out = np.full(new.size, fill, dtype=values.dtype)
    out[inside] = values[cells[inside, 0], cells[inside, 1]]
    return out.reshape(new.shape)


class SearchedLayer:
    """``s(x)``, the probability that a target at ``x`` would have been detected so far.

    Args:
        frame: the grid.

    >>> from teamsearch.sensing import SensorSpec
    >>> layer = SearchedLayer(Frame(0, 0, 1.0, 1, 3))
    >>> o = Observation("r", 0.5, 0.5, SensorSpec(1.0, 1.0, 0.9), [[0, 0], [0, 1]],
    ...                 [False, False], detected=False)
    >>> layer.integrate([o, o])
    >>> layer.probability.round(3).tolist()
    [[0.99, 0.99, 0.0]]
    """

    def __init__(self, frame: Frame, values: ArrayLike | None = None) -> None:
        self._frame = frame
        if values is None:
            self._miss = np.ones(frame.shape, dtype=np.float64)
        else:
            v = np.asarray(values, dtype=np.float64)
            if v.shape != frame.shape:
                raise ValueError(f"searched layer shape {v.shape} != frame {frame.shape}")
            self._miss = 1.0 - np.clip(v, 0.0, 1.0)

    @property
    def frame(self) -> Frame:
        """The grid's frame."""
        return self._frame

    @property
    def probability(self) -> NDArray[np.float64]:
        """``s(x)`` per cell, in [0, 1] (a new array)."""
        return 1.0 - self._miss

    def integrate(self, observations: Iterable[Observation]) -> None:
        """Fold looks in: ``1 − s ← (1 − s)(1 − Pd)`` on each observation's cells (a cell
        listed twice in one observation is looked at once)."""
        for obs in observations:
            if obs.cells.shape[0]:
                self._miss[obs.cells[:, 0], obs.cells[:, 1]] *= (
                    1.0 - obs.spec.detection_probability)

    def decay(self, dt_s: float, half_life_s: float) -> None:
        """Searched cells become unsearched again with the given half-life (a moving target
        may have walked back in): ``s ← s · 2^(−dt/half_life)``."""
        keep = math.pow(0.5, dt_s / half_life_s)
        self._miss = 1.0 - (1.0 - self._miss) * keep

    def unsearched_mask(self, threshold: float) -> NDArray[np.bool_]:
        """Cells with ``s(x) < threshold``."""
        return np.asarray(self._miss > 1.0 - threshold)

    def reframed(self, frame: Frame) -> SearchedLayer:
        """The layer carried to a new frame (cells new to the map are unsearched)."""
        return SearchedLayer(frame, resample_to_frame(self.probability, self._frame, frame, 0.0))
