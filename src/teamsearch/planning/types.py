"""Value types of the planning layer: robots, the planner's input view, config and results.

Everything here is frozen; arrays are stored as read-only copies so that a plan can be kept,
compared and visualised after the maps it came from have moved on.

The utility the planners maximise (Kim, Gupta & Sentis, eq. 6) is, per robot i and candidate
path s,

    U(s) = IG(s) − c(s),      c(s) = w_c · (|s| / v_i) · R_i,      R_i = (2·a_i · v_i / δ²) · ν

with IG(s) in bits (eq. 7, see :mod:`teamsearch.planning.information`), |s| the path length in
metres, v_i the robot's top speed (m/s), a_i its field-of-view half-width (m), δ the grid
resolution (m/cell) and ν the largest value one cell can hold (1 bit for the ``occupancy``
objective). R_i is the robot's own maximal information rate, bits/s: the cells its FOV sweeps
per second when everything it sees is new. So c(s) is the travel time priced at the rate the
robot could gather information, in the same unit as IG, and the dimensionless w_c
(``travel_cost_weight``) is the share of that rate a goal must pay back: U is the same for the
same world at any resolution. The paper's U = IG − c form is kept; the normalisation of c and
the goal commitment (``goal_hysteresis``) are this project's additions.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from typing import Any, Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from teamsearch.geometry.frame import Frame
from teamsearch.maps.grid import OccupancyMap
from teamsearch.planning.config import Objective, PlannerConfig, Utility, _positive
from teamsearch.planning.paths import GridPath

CandidateKind = Literal["global", "local", "current"]
PlanStatus = Literal["ok", "no-plan"]

__all__ = [
    "Candidate",
    "Objective",
    "Planner",
    "PlannerConfig",
    "PlanningView",
    "RobotPlan",
    "RobotSpec",
    "RobotState",
    "TeamPlan",
    "Utility",
]


def _frozen_array(a: ArrayLike, dtype: Any, *, shape2: bool = False) -> NDArray[Any]:
    """A read-only C-contiguous copy of ``a`` (``(N, 2)`` when ``shape2``); an array that is
    already read-only with a read-only base (nobody can write it) is kept as it is."""
    if (isinstance(a, np.ndarray) and a.dtype == dtype and not a.flags.writeable
            and a.flags.c_contiguous and (not shape2 or (a.ndim == 2 and a.shape[1] == 2))
            and (a.base is None or (isinstance(a.base, np.ndarray)
                                    and not a.base.flags.writeable))):
        return a
    out = np.array(a, dtype=dtype, copy=True)
    if shape2:
        out = out.reshape(-1, 2)
    out = np.ascontiguousarray(out)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class RobotSpec:
    """What the planner needs to know about one robot (its "sensing capabilities" C_i).

    Attributes:
        name: unique robot name, used in plans and messages.
        max_speed_mps: top speed v_max, m/s (> 0); sets the sample spacing ds = v·Δt.
        fov_half_width_m: half the side of the square field of view, metres (≥ 0).
        range_m: sensor range, metres (> 0); the Burgard baseline uses it as visibility radius.
        radius_m: footprint radius, metres (≥ 0); obstacles are inflated by it.
        rank: place in the hierarchy, 1 = leader; lower ranks plan first.
        detection_probability: Pd of the target detector, scales the ``target`` objective.
        max_yaw_rate_rps: top turn rate, rad/s (> 0); prices a path's initial turn when
            ``PlannerConfig.turn_cost`` is on.

    >>> RobotSpec("r1", 1.0, 1.0, 2.0, 0.2, rank=1).rank
    1
    """

    name: str
    max_speed_mps: float
    fov_half_width_m: float
    range_m: float
    radius_m: float = 0.0
    rank: int = 1
    detection_probability: float = 1.0
    max_yaw_rate_rps: float = 1.5

    def __post_init__(self) -> None:
        if not self.name:
            raise ValueError("RobotSpec.name must be non-empty")
        _positive("max_speed_mps", self.max_speed_mps)
        _positive("max_yaw_rate_rps", self.max_yaw_rate_rps)
        _positive("range_m", self.range_m)
        for key in ("fov_half_width_m", "radius_m"):
            v = getattr(self, key)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{key} must be finite and ≥ 0, got {v!r}")
        if int(self.rank) != self.rank or self.rank < 1:
            raise ValueError(f"rank must be an integer ≥ 1, got {self.rank!r}")
        if not 0.0 <= self.detection_probability <= 1.0:
            raise ValueError(
                f"detection_probability must lie in [0, 1], got {self.detection_probability!r}"
            )


@dataclass(frozen=True)
class RobotState:
    """A robot's pose at planning time: world position in metres, heading in radians.

    ``goal_xy`` is the world goal (metres) the robot is following from its previous plan, or
    None; the hierarchical planner's goal commitment (``PlannerConfig.goal_hysteresis``) keeps
    it unless a new goal is clearly better. Leave it None when the robot is stuck or its path
    is blocked, so that it is free to choose anew.
    """

    spec: RobotSpec
    x_m: float
    y_m: float
    theta_rad: float = 0.0
    goal_xy: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.x_m) and math.isfinite(self.y_m)):
            raise ValueError(f"robot {self.spec.name!r}: position must be finite")
        g = self.goal_xy
        if g is not None and not (len(g) == 2 and all(math.isfinite(v) for v in g)):
            raise ValueError(f"robot {self.spec.name!r}: goal_xy must be two finite numbers")

    @property
    def name(self) -> str:
        """The robot's name (``spec.name``)."""
        return self.spec.name

    @property
    def xy(self) -> tuple[float, float]:
        """``(x_m, y_m)``."""
        return (self.x_m, self.y_m)


@dataclass(frozen=True)
class PlanningView:
    """The planner's frozen input: what the team knows at planning time.

    Attributes:
        frame: the grid placement shared by every array below.
        known: the current occupancy estimate (-1 unknown, 0 free, 100 occupied); unknown cells
            form the paper's M[m = 0.5].
        entropy_bits: binary occupancy entropy per cell, bits in [0, 1] (the value of the
            ``occupancy`` objective, eq. 7).
        target_probability: target belief p(x) per cell (sums to ≤ 1), or None; the value of
            the ``target`` objective.
        unsearched: bool grid of the cells the team still has to look at (no field of view
            has covered them yet), or None: the known map's unknown cells (``known``'s
            M[m = 0.5]), which is what the simulator means when the map holds only what the
            robots have seen. On a prebuilt map (fully known, nothing searched yet) it is the
            searched layer's complement. The planner draws its goals from it (decomposition
            region, frontiers, exhaustion: :attr:`unsearched_mask`); passability still comes
            from ``known``.

    >>> f = Frame(0.0, 0.0, 1.0, 2, 2)
    >>> v = PlanningView.from_arrays(f, np.array([[0, -1], [0, 100]]))
    >>> v.entropy_bits.tolist()
    [[0.0, 1.0], [0.0, 0.0]]
    """

    frame: Frame
    known: OccupancyMap
    entropy_bits: NDArray[np.float64]
    target_probability: NDArray[np.float64] | None = None
    unsearched: NDArray[np.bool_] | None = None

    def __post_init__(self) -> None:
        if self.known.frame != self.frame:
            raise ValueError("PlanningView: known.frame differs from frame")
        ent = _frozen_array(self.entropy_bits, np.float64)
        if ent.shape != self.frame.shape:
            raise ValueError(f"entropy_bits shape {ent.shape} != frame shape {self.frame.shape}")
        if ent.size and not (np.all(np.isfinite(ent)) and ent.min() >= 0.0):
            raise ValueError("entropy_bits must be finite and ≥ 0")
        object.__setattr__(self, "entropy_bits", ent)
        if self.target_probability is not None:
            tp = _frozen_array(self.target_probability, np.float64)
            if tp.shape != self.frame.shape:
                raise ValueError(
                    f"target_probability shape {tp.shape} != frame shape {self.frame.shape}"
                )
            if tp.size and not (np.all(np.isfinite(tp)) and tp.min() >= 0.0):
                raise ValueError("target_probability must be finite and ≥ 0")
            object.__setattr__(self, "target_probability", tp)
        if self.unsearched is not None:
            us = _frozen_array(self.unsearched, np.bool_)
            if us.shape != self.frame.shape:
                raise ValueError(f"unsearched shape {us.shape} != frame shape {self.frame.shape}")
            object.__setattr__(self, "unsearched", us)

    @property
    def unsearched_mask(self) -> NDArray[np.bool_]:
        """The cells still to look at: :attr:`unsearched`, else ``known.unknown_mask``.

        >>> f = Frame(0.0, 0.0, 1.0, 1, 3)
        >>> v = PlanningView.from_arrays(f, np.array([[0, -1, 0]]))
        >>> v.unsearched_mask.tolist()
        [[False, True, False]]
        >>> PlanningView.from_arrays(f, np.zeros((1, 3)), unsearched=[[1, 1, 0]]
        ...                          ).unsearched_mask.tolist()
        [[True, True, False]]
        """
        if self.unsearched is not None:
            return self.unsearched
        return self.known.unknown_mask

    @classmethod
    def from_arrays(
        cls,
        frame: Frame,
        occupancy: ArrayLike,
        *,
        entropy_bits: ArrayLike | None = None,
        target_probability: ArrayLike | None = None,
        unsearched: ArrayLike | None = None,
    ) -> PlanningView:
        """A view from a plain occupancy array; entropy defaults to 1 bit per unsearched cell
        (``unsearched``, else the unknown cells)."""
        known = OccupancyMap(frame, np.asarray(occupancy, dtype=np.int8), "<planning view>")
        us = None if unsearched is None else np.asarray(unsearched, dtype=bool)
        look = known.unknown_mask if us is None else us
        ent = look.astype(np.float64) if entropy_bits is None else entropy_bits
        tp = None if target_probability is None else np.asarray(target_probability, np.float64)
        return cls(frame, known, np.asarray(ent, dtype=np.float64), tp, us)

    @classmethod
    def from_maps(
        cls, grid_map: Any, belief: Any | None = None, *, known_as_zero: bool = False,
        unsearched: ArrayLike | None = None,
    ) -> PlanningView:
        """Build the view from an ``OccupancyGridMap`` and optionally a ``TargetBelief``.

        Args:
            grid_map: anything with ``.to_occupancy_map() -> OccupancyMap`` and
                ``.entropy_bits() -> float grid`` (``teamsearch.maps.logodds.OccupancyGridMap``).
            belief: anything with ``.probabilities`` on the same frame (``TargetBelief``).
            known_as_zero: give known cells 0 bits (the paper's ternary entropy map).
            unsearched: the cells still to look at (see the class), or None.
        """
        known = grid_map.to_occupancy_map()
        raw = grid_map.entropy_bits(known_as_zero=True) if known_as_zero else (
            grid_map.entropy_bits())
        ent = np.asarray(raw, dtype=np.float64)
        tp = None if belief is None else np.asarray(belief.probabilities, dtype=np.float64)
        us = None if unsearched is None else np.asarray(unsearched, dtype=bool)
        return cls(known.frame, known, ent, tp, us)

    def value_grid(self, objective: Objective) -> NDArray[np.float64]:
        """The per-cell value IG sums: entropy (bits) or target probability mass (without a
        ``target_probability``: the paper's prior, uniform over the unsearched cells)."""
        if objective == "occupancy":
            return self.entropy_bits
        if self.target_probability is None:
            todo = self.unsearched_mask
            n = int(np.count_nonzero(todo))
            return todo / float(n) if n else np.zeros(self.frame.shape)
        return self.target_probability


@dataclass(frozen=True)
class Candidate:
    """One scored candidate path of one robot.

    Attributes:
        kind: ``"global"`` (cell-decomposition waypoint), ``"local"`` (frontier goal) or
            ``"current"`` (the goal the robot was already following, see
            ``PlannerConfig.goal_hysteresis``).
        goal_cell: ``(row, col)`` of the goal on the view's frame.
        path_cells: ``(N, 2)`` cells of the searched path on the search grid (the view's grid,
            or its coarsening, see ``PlannerConfig.max_search_cells``); :attr:`path` wraps them.
        waypoints_xy: ``(N, 2)`` world ``[x, y]`` of the path, metres; the first row is the
            robot's own position.
        samples_xy: ``(K, 2)`` world points every ds along the first v_max·h metres (start
            excluded), where IG is evaluated.
        information_gain_bits: IG(s), bits (``target`` objective: probability mass × Pd).
        cost: c(s) = w_c·(|s|/v_i)·R_i, in the same unit as IG (see the module docstring).
        utility: U(s) = IG(s) − c(s).
        length_m: |s|, metres (of ``waypoints_xy``).
        sample_cells: ``(K, 2)`` view cells of the samples (FOV centres).
        search_cost: the search's weighted cost of ``path_cells`` (see ``traversal_cost``).
    """

    kind: CandidateKind
    goal_cell: tuple[int, int]
    path_cells: NDArray[np.int64]
    waypoints_xy: NDArray[np.float64]
    samples_xy: NDArray[np.float64]
    information_gain_bits: float
    cost: float
    utility: float
    length_m: float
    sample_cells: NDArray[np.int64] = field(default_factory=lambda: np.zeros((0, 2), np.int64))
    search_cost: float = math.nan

    def __post_init__(self) -> None:
        for key, dtype in (("path_cells", np.int64), ("waypoints_xy", np.float64),
                           ("samples_xy", np.float64), ("sample_cells", np.int64)):
            object.__setattr__(self, key, _frozen_array(getattr(self, key), dtype,
                                                        shape2=True))

    @classmethod
    def trusted(cls, *values: Any) -> Candidate:
        """Build from field values in declaration order WITHOUT validation or copies.

        For planners that pass read-only arrays they own (the batch kernels); anything else
        should call the normal constructor.
        """
        if len(values) != len(_CANDIDATE_FIELDS):
            raise TypeError(f"Candidate.trusted takes {len(_CANDIDATE_FIELDS)} values")
        obj = object.__new__(cls)
        obj.__dict__.update(zip(_CANDIDATE_FIELDS, values))  # bypasses the frozen __setattr__
        return obj

    @classmethod
    def trusted_many(
        cls, kind: Sequence[CandidateKind], goal_cell: Sequence[tuple[int, int]],
        path_cells: Sequence[NDArray[np.int64]], waypoints_xy: Sequence[NDArray[np.float64]],
        samples_xy: Sequence[NDArray[np.float64]], information_gain_bits: Sequence[float],
        cost: Sequence[float], utility: Sequence[float], length_m: Sequence[float],
        sample_cells: Sequence[NDArray[np.int64]], search_cost: Sequence[float],
    ) -> tuple[Candidate, ...]:
        """:meth:`trusted` for many candidates given column-wise (one sequence per field, all
        of one length), about twice as fast per candidate: the same trust rules."""
        new, set_ = object.__new__, object.__setattr__
        out = []
        for i in range(len(kind)):
            obj = new(cls)
            set_(obj, "__dict__", {
                "kind": kind[i], "goal_cell": goal_cell[i], "path_cells": path_cells[i],
                "waypoints_xy": waypoints_xy[i], "samples_xy": samples_xy[i],
                "information_gain_bits": information_gain_bits[i], "cost": cost[i],
                "utility": utility[i], "length_m": length_m[i], "sample_cells": sample_cells[i],
                "search_cost": search_cost[i],
            })
            out.append(obj)
        return tuple(out)

    @property
    def path(self) -> GridPath:
        """The search path as a :class:`~teamsearch.planning.paths.GridPath` (built on access)."""
        p = GridPath.from_cells(self.path_cells)
        return GridPath(p.cells, p.length, p.length if math.isnan(self.search_cost)
                        else self.search_cost)


_CANDIDATE_FIELDS = tuple(f.name for f in fields(Candidate))


@dataclass(frozen=True)
class RobotPlan:
    """The plan of one robot.

    Attributes:
        robot: robot name.
        status: ``"ok"`` or ``"no-plan"`` (then ``reason`` says why and the path is empty).
        reason: empty when ok.
        waypoints_xy: ``(N, 2)`` world path, metres, starting at the robot (empty if no plan).
        goal_xy: world ``(x, y)`` of the goal, or None.
        utility: U(s*) of the chosen path (0 when no plan).
        information_gain_bits: IG(s*) (0 when no plan).
        cost: c(s*) (0 when no plan).
        candidates: every candidate scored for this robot, in scoring order.
        chosen: index of the chosen candidate in ``candidates``, or None.
    """

    robot: str
    status: PlanStatus
    reason: str = ""
    waypoints_xy: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2)))
    goal_xy: tuple[float, float] | None = None
    utility: float = 0.0
    information_gain_bits: float = 0.0
    cost: float = 0.0
    candidates: tuple[Candidate, ...] = ()
    chosen: int | None = None

    def __post_init__(self) -> None:
        if self.status not in ("ok", "no-plan"):
            raise ValueError(f"RobotPlan.status must be 'ok' or 'no-plan', got {self.status!r}")
        object.__setattr__(self, "waypoints_xy", _frozen_array(self.waypoints_xy, np.float64,
                                                               shape2=True))

    @property
    def ok(self) -> bool:
        """True when the robot has a path."""
        return self.status == "ok"

    @property
    def chosen_candidate(self) -> Candidate | None:
        """The chosen :class:`Candidate`, or None."""
        return None if self.chosen is None else self.candidates[self.chosen]


@dataclass(frozen=True)
class TeamPlan:
    """One plan per robot, in rank order, from the planner named ``planner``."""

    planner: str
    plans: tuple[RobotPlan, ...]

    def for_robot(self, name: str) -> RobotPlan:
        """The plan of robot ``name``; KeyError if it is not in the team."""
        for p in self.plans:
            if p.robot == name:
                return p
        raise KeyError(f"no plan for robot {name!r}; robots: {[p.robot for p in self.plans]}")

    @property
    def total_information_gain_bits(self) -> float:
        """Σ_i IG(s*_i) over the robots with a plan."""
        return float(sum(p.information_gain_bits for p in self.plans))

    @property
    def total_utility(self) -> float:
        """Σ_i U(s*_i), the paper's team objective (eq. 6)."""
        return float(sum(p.utility for p in self.plans))


@runtime_checkable
class Planner(Protocol):
    """What the simulator, CLI and ROS node call: one team plan from one view.

    Robots are planned in ``spec.rank`` order (1 = leader, ties by name).
    """

    name: str

    def plan(
        self, view: PlanningView, robots: Sequence[RobotState], rng: np.random.Generator
    ) -> TeamPlan:
        """Plan one path per robot."""
        ...
