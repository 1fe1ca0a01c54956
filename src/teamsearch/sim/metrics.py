"""Episode metrics: coverage efficiency, plan-time statistics, curves and the result record.

Coverage efficiency (issue 4) compares the time ``T_95`` a team needed to observe 95 % of the
reachable free area ``A`` with the time a perfect team would need, sweeping with no overlap
and no turning::

    T_lb = 0.95 · A / Σ_i (2 · w_i · v_i),      efficiency = T_lb / T_95 ∈ (0, 1],

``w_i`` the field-of-view half-width (m) and ``v_i`` the top speed (m/s) of robot ``i``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "EpisodeResult",
    "History",
    "PlanEvent",
    "Snapshot",
    "coverage_efficiency",
    "coverage_lower_bound_s",
    "plan_time_stats",
    "subsample_curve",
]


def coverage_lower_bound_s(
    area_m2: float, fov_half_widths_m: Sequence[float], speeds_mps: Sequence[float]
) -> float:
    """``T_lb = 0.95 · A / Σ_i 2 w_i v_i``, seconds.

    >>> coverage_lower_bound_s(100.0, [2.0, 1.0], [1.0, 0.5])
    19.0
    """
    rate = sum(2.0 * w * v for w, v in zip(fov_half_widths_m, speeds_mps, strict=True))
    if rate <= 0:
        raise ValueError("the team sweeps no area (Σ 2·w·v = 0)")
    return 0.95 * area_m2 / rate


def coverage_efficiency(t_lb_s: float, t_95_s: float | None) -> float | None:
    """``T_lb / T_95``, or None when 95 % coverage was not reached.

    >>> coverage_efficiency(19.0, 38.0)
    0.5
    """
    if t_95_s is None:
        return None
    return t_lb_s / max(t_95_s, 1e-12)


def plan_time_stats(plan_ms: ArrayLike) -> dict[str, float | int | None]:
    """``{median, p95, max, count}`` of planning times in ms (None values when count = 0).

    >>> plan_time_stats([1.0, 2.0, 3.0, 4.0, 5.0])
    {'median': 3.0, 'p95': 4.8, 'max': 5.0, 'count': 5}
    """
    a = np.asarray(plan_ms, dtype=np.float64).ravel()
    if a.size == 0:
        return {"median": None, "p95": None, "max": None, "count": 0}
    return {
        "median": float(np.median(a)),
        "p95": float(np.percentile(a, 95)),
        "max": float(a.max()),
        "count": int(a.size),
    }


def subsample_curve(curve: ArrayLike, max_points: int = 500) -> NDArray[np.float64]:
    """At most ``max_points`` rows of a ``(N, 2)`` ``[time, value]`` curve, evenly spaced,
    always keeping the first and the last.

    >>> subsample_curve(np.c_[np.arange(10.0), np.arange(10.0)], 4)[:, 0].tolist()
    [0.0, 3.0, 6.0, 9.0]
    """
    c = np.asarray(curve, dtype=np.float64).reshape(-1, 2)
    if len(c) <= max_points:
        return c
    idx = np.unique(np.round(np.linspace(0, len(c) - 1, max_points)).astype(np.int64))
    return c[idx]


@dataclass(frozen=True)
class PlanEvent:
    """One team replanning: when, why, each robot's chosen waypoints and candidate goals."""

    time_s: float
    reasons: tuple[str, ...]
    waypoints_xy: Mapping[str, NDArray[np.float64]]
    candidate_goals_xy: Mapping[str, NDArray[np.float64]]
    plan_ms: float


@dataclass(frozen=True)
class Snapshot:
    """The team's knowledge at one time: known map (-1/0/100) and target belief."""

    time_s: float
    known: NDArray[np.int8]
    belief: NDArray[np.float32]


@dataclass(frozen=True)
class History:
    """What happened, step by step, for plots and animations (memory-bounded).

    Attributes:
        agents: robot names, in rank order (the columns of ``poses``).
        times_s: ``(T,)`` times of the recorded steps, s (every step; past
            :data:`teamsearch.sim.simulator.MAX_HISTORY_STEPS` records, every 2nd, 4th, …).
        poses: ``(T, N, 3)`` ``[x_m, y_m, theta_rad]`` of each robot.
        target_xy: ``(T, 2)`` true target position.
        in_view: ``(T,)`` True when the target lay in some robot's observed cells.
        plans: the replanning events (at most ``max_plan_events``, then every other dropped).
        snapshots: known map and belief every ``snapshot_every_steps`` steps (bounded).
        fov_half_width_m: per robot, for drawing the fields of view.
    """

    agents: tuple[str, ...]
    times_s: NDArray[np.float64]
    poses: NDArray[np.float64]
    target_xy: NDArray[np.float64]
    in_view: NDArray[np.bool_]
    plans: tuple[PlanEvent, ...]
    snapshots: tuple[Snapshot, ...]
    fov_half_width_m: tuple[float, ...]


@dataclass(frozen=True)
class EpisodeResult:
    """The outcome of one simulated episode (see :meth:`to_summary` for the JSON form).

    Attributes:
        scenario: scenario id.
        planner: planner name.
        seed: the run's seed.
        mode: ``one-time`` or ``continuous``.
        found: a true detection happened.
        time_to_find_s: simulated time of the first true detection (None if none).
        time_to_95_coverage_s: time when 95 % of the reachable free area had been seen.
        coverage_efficiency: ``T_lb / T_95`` (None if 95 % was not reached).
        t_lb_s: the lower bound ``T_lb``.
        final_coverage: fraction of the reachable free area seen by the end.
        collisions: steps rejected because a robot would have entered an occupied true cell.
        robot_contacts: steps in which two robots' discs overlapped.
        false_alarms: detections reported where the target was not.
        detections: true detection events (a new event after a step without one).
        fraction_in_view: fraction of steps with the target in some robot's view.
        mean_time_between_detections_s: mean gap between detection events (None if < 2).
        sim_time_s: simulated time at the end.
        steps: number of steps.
        end_reason: ``found``, ``max-time`` or ``exhausted`` (no robot had a plan left).
        plan_ms: wall time of every team replanning, ms.
        replans: number of team replannings.
        recoveries: recovery manoeuvres started by the controllers.
        wall_s: wall time of the whole episode, s.
        path_length_m: distance driven per robot, m.
        entropy_curve: ``(N, 2)`` [time, total map entropy in bits].
        coverage_curve: ``(N, 2)`` [time, covered fraction of the reachable free area].
        config: the resolved configuration.
        history: per-step record, if asked for (not part of the summary).
    """

    scenario: str
    planner: str
    seed: int
    mode: str
    found: bool
    time_to_find_s: float | None
    time_to_95_coverage_s: float | None
    coverage_efficiency: float | None
    t_lb_s: float
    final_coverage: float
    collisions: int
    robot_contacts: int
    false_alarms: int
    detections: int
    fraction_in_view: float
    mean_time_between_detections_s: float | None
    sim_time_s: float
    steps: int
    end_reason: str
    plan_ms: NDArray[np.float64] = field(repr=False)
    replans: int
    recoveries: int
    wall_s: float
    path_length_m: Mapping[str, float]
    entropy_curve: NDArray[np.float64] = field(repr=False)
    coverage_curve: NDArray[np.float64] = field(repr=False)
    config: Mapping[str, Any] = field(repr=False)
    history: History | None = field(default=None, repr=False, compare=False)

    WALL_CLOCK_FIELDS = ("plan_ms", "wall_s")
    """Summary keys that depend on the machine, not on the seed."""

    def to_summary(self, *, max_curve_points: int = 500) -> dict[str, Any]:
        """The JSON-ready summary (issue 4's ``summary.json``); curves as [time, value] pairs."""

        def num(x: float | None) -> float | None:
            return None if x is None or not math.isfinite(x) else float(x)

        return {
            "scenario": self.scenario,
            "planner": self.planner,
            "seed": int(self.seed),
            "mode": self.mode,
            "found": bool(self.found),
            "time_to_find_s": num(self.time_to_find_s),
            "time_to_95_coverage_s": num(self.time_to_95_coverage_s),
            "coverage_efficiency": num(self.coverage_efficiency),
            "t_lb_s": num(self.t_lb_s),
            "final_coverage": float(self.final_coverage),
            "collisions": int(self.collisions),
            "robot_contacts": int(self.robot_contacts),
            "false_alarms": int(self.false_alarms),
            "detections": int(self.detections),
            "fraction_in_view": float(self.fraction_in_view),
            "mean_time_between_detections_s": num(self.mean_time_between_detections_s),
            "sim_time_s": float(self.sim_time_s),
            "steps": int(self.steps),
            "end_reason": self.end_reason,
            "replans": int(self.replans),
            "recoveries": int(self.recoveries),
            "plan_ms": plan_time_stats(self.plan_ms),
            "wall_s": float(self.wall_s),
            "path_length_m": {k: float(v) for k, v in self.path_length_m.items()},
            "entropy_curve": subsample_curve(self.entropy_curve, max_curve_points).tolist(),
            "coverage_curve": subsample_curve(self.coverage_curve, max_curve_points).tolist(),
            "config": dict(self.config),
        }
