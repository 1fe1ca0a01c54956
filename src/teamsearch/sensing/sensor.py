"""The simulated ray sensor: visible cells plus a noisy target detector.

A target whose cell is observed is detected with probability ``Pd``; when no target is
detected, a false alarm fires with probability ``Pfa`` at a uniformly chosen observed free
cell. With ``detection_sigma_m`` the reported position of a true detection is the target's
plus isotropic Gaussian noise of that standard deviation. The target belief uses the matching
likelihood (:meth:`teamsearch.belief.TargetBelief.update`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from teamsearch.errors import OutOfBoundsError
from teamsearch.geometry.frame import Frame
from teamsearch.maps.grid import OccupancyMap
from teamsearch.sensing.raycast import visible_cells

__all__ = ["Observation", "RaySensor", "Sensor", "SensorSpec"]


@njit(cache=True)
def _lists(cells: NDArray[np.int64], r: int, c: int) -> bool:  # pragma: no cover - compiled
    """Whether ``(r, c)`` is a row of ``cells``."""
    for k in range(cells.shape[0]):  # noqa: SIM110 (numba compiles no generator any())
        if cells[k, 0] == r and cells[k, 1] == c:
            return True
    return False


@dataclass(frozen=True)
class SensorSpec:
    """What a robot's sensor can see and how reliable its detector is.

    Attributes:
        fov_half_width_m: half side of the square field of view centred on the robot, metres
            (the paper's "coverage"), ≥ 0.
        range_m: maximum distance to an observed cell centre, metres, > 0 (``inf`` allowed).
        detection_probability: ``Pd``, probability of detecting a target in view, in [0, 1].
        false_alarm_probability: ``Pfa``, probability of a detection when none is in view,
            in [0, 1].
        detection_sigma_m: standard deviation, metres, of the position the detector reports
            around the true target (isotropic Gaussian), or ``None`` for a detector whose
            report carries no position (the paper's "the target is somewhere in view"). With a
            value, :class:`RaySensor` adds that noise to the reported position and
            :meth:`teamsearch.belief.TargetBelief.update` weighs the report with the matching
            Gaussian likelihood.

    >>> SensorSpec(2.0, 3.0, detection_probability=0.9).detection_probability
    0.9
    >>> SensorSpec(-1.0, 3.0)
    Traceback (most recent call last):
    ...
    ValueError: fov_half_width_m must be finite and >= 0, got -1.0
    """

    fov_half_width_m: float
    range_m: float
    detection_probability: float = 1.0
    false_alarm_probability: float = 0.0
    detection_sigma_m: float | None = None

    def __post_init__(self) -> None:
        w = float(self.fov_half_width_m)
        if not (math.isfinite(w) and w >= 0.0):
            raise ValueError(f"fov_half_width_m must be finite and >= 0, got {w}")
        rng = float(self.range_m)
        if not rng > 0.0:
            raise ValueError(f"range_m must be > 0, got {rng}")
        for name in ("detection_probability", "false_alarm_probability"):
            p = float(getattr(self, name))
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"{name} must lie in [0, 1], got {p}")
            object.__setattr__(self, name, p)
        object.__setattr__(self, "fov_half_width_m", w)
        object.__setattr__(self, "range_m", rng)
        sigma = self.detection_sigma_m
        if sigma is not None:
            sigma = float(sigma)
            if not (math.isfinite(sigma) and sigma > 0.0):
                raise ValueError(f"detection_sigma_m must be finite and > 0, got {sigma}")
            object.__setattr__(self, "detection_sigma_m", sigma)


@dataclass(frozen=True, eq=False)
class Observation:
    """One agent's observation at one instant.

    Attributes:
        agent: the agent's name.
        x_m: agent x when sensing, metres.
        y_m: agent y when sensing, metres.
        spec: the sensor that observed.
        cells: ``(K, 2)`` int64 ``[row, col]`` of the observed cells (read-only).
        occupied: ``(K,)`` bool, observed state of each cell (read-only).
        detected: whether the detector fired (a true detection or a false alarm).
        detection_xy: where the detector fired, world metres, or ``None``.
        false_alarm: ground truth, for metrics only: the detection was a false alarm. A
            filter must not use it.
    """

    agent: str
    x_m: float
    y_m: float
    spec: SensorSpec
    cells: NDArray[np.int64]
    occupied: NDArray[np.bool_]
    detected: bool
    detection_xy: tuple[float, float] | None = None
    false_alarm: bool = False

    def __post_init__(self) -> None:
        cells = np.array(self.cells, dtype=np.int64, copy=True).reshape(-1, 2)
        occupied = np.array(self.occupied, dtype=np.bool_, copy=True).reshape(-1)
        if occupied.shape[0] != cells.shape[0]:
            raise ValueError(
                f"cells ({cells.shape[0]}) and occupied ({occupied.shape[0]}) lengths differ"
            )
        if self.detected != (self.detection_xy is not None):
            raise ValueError("detection_xy must be given exactly when detected is True")
        cells.setflags(write=False)
        occupied.setflags(write=False)
        object.__setattr__(self, "cells", cells)
        object.__setattr__(self, "occupied", occupied)
        object.__setattr__(self, "detected", bool(self.detected))


@runtime_checkable
class Sensor(Protocol):
    """Anything that turns a true world and targets into an :class:`Observation`."""

    spec: SensorSpec

    def sense(
        self,
        true_map: OccupancyMap | NDArray[np.bool_],
        frame: Frame,
        x_m: float,
        y_m: float,
        targets_xy: ArrayLike,
        rng: np.random.Generator,
        *,
        agent: str = "agent",
    ) -> Observation:
        """Observe from ``(x_m, y_m)``."""
        ...


@dataclass(frozen=True)
class RaySensor:
    """The paper's simulated ray sensor with a ``Pd``/``Pfa`` target detector.

    >>> sensor = RaySensor(SensorSpec(1.0, 2.0))
    >>> obs = sensor.sense(np.zeros((5, 5), bool), Frame(0, 0, 1.0, 5, 5), 2.5, 2.5,
    ...                    [[3.2, 2.9]], np.random.default_rng(0), agent="r1")
    >>> obs.detected, obs.detection_xy, len(obs.cells)
    (True, (3.2, 2.9), 9)
    """

    spec: SensorSpec

    def sense(
        self,
        true_map: OccupancyMap | NDArray[np.bool_],
        frame: Frame,
        x_m: float,
        y_m: float,
        targets_xy: ArrayLike,
        rng: np.random.Generator,
        *,
        agent: str = "agent",
    ) -> Observation:
        """Observe the true map and detect targets from ``(x_m, y_m)``.

        Args:
            true_map: the true world: an :class:`OccupancyMap` (occupied AND unknown cells block
                rays, as a wall would) or a bool ``[row, col]`` grid (True = occupied).
            frame: the grid's frame.
            x_m: agent x, metres.
            y_m: agent y, metres.
            targets_xy: ``(T, 2)`` true target positions, metres (``T`` may be 0); targets
                off the map are never detected.
            rng: the generator; exactly ``T + 2`` uniforms (and, with
                ``detection_sigma_m``, 2 standard normals) are drawn per call whatever the
                outcome, so paired runs stay in step.
            agent: the agent's name, copied into the observation.

        Raises:
            OutOfBoundsError: the agent lies outside the map.
        """
        if isinstance(true_map, OccupancyMap):
            blocking = ~true_map.passable()
        else:
            blocking = np.asarray(true_map, dtype=np.bool_)
        cells, occupied = visible_cells(
            blocking, frame, x_m, y_m, self.spec.fov_half_width_m, self.spec.range_m
        )
        targets = np.asarray(targets_xy, dtype=np.float64).reshape(-1, 2)
        u_detect = rng.random(targets.shape[0])
        u_false = float(rng.random())
        u_pick = float(rng.random())
        sigma = self.spec.detection_sigma_m
        noise = rng.standard_normal(2) * sigma if sigma is not None else np.zeros(2)
        detection_xy: tuple[float, float] | None = None
        false_alarm = False
        if targets.shape[0]:
            if not np.all(np.isfinite(targets)):
                raise OutOfBoundsError("world points must be finite")
            for k, (tx, ty) in enumerate(targets.tolist()):
                # O(K) membership test per target: cheaper than a full-grid mask
                cell = frame.cell_of_point(tx, ty)
                if (cell is not None and u_detect[k] < self.spec.detection_probability
                        and _lists(cells, cell[0], cell[1])):
                    x, y = targets[k] + noise
                    detection_xy = (float(x), float(y))
                    break
        if detection_xy is None and u_false < self.spec.false_alarm_probability:
            free_cells = cells[~occupied]
            if len(free_cells):
                pick = min(int(u_pick * len(free_cells)), len(free_cells) - 1)
                x, y = frame.cell_to_world(free_cells[pick : pick + 1])[0]
                detection_xy = (float(x), float(y))
                false_alarm = True
        return Observation(
            agent=agent,
            x_m=float(x_m),
            y_m=float(y_m),
            spec=self.spec,
            cells=cells,
            occupied=occupied,
            detected=detection_xy is not None,
            detection_xy=detection_xy,
            false_alarm=false_alarm,
        )
