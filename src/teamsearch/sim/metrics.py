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
    "COVERAGE_GOAL",
    "EpisodeResult",
    "History",
    "PlanEvent",
    "Snapshot",
    "TimeDecomposition",
    "coverage_done",
    "coverage_efficiency",
    "coverage_lower_bound_s",
    "find_time_lower_bound_s",
    "path_following",
    "plan_time_stats",
    "subsample_curve",
    "time_decomposition",
]


COVERAGE_GOAL = 0.95
"""The covered share of the reachable free area that ends a ``mode: coverage`` episode (and
defines ``T_95``)."""


def coverage_done(mode: str, coverage: float) -> bool:
    """True when a ``mode: coverage`` episode is over: :data:`COVERAGE_GOAL` of the reachable
    free area seen (the simulator's end check; the other modes never end on coverage).

    >>> coverage_done("coverage", 0.95), coverage_done("coverage", 0.9)
    (True, False)
    >>> coverage_done("one-time", 1.0)
    False
    """
    return mode == "coverage" and coverage >= COVERAGE_GOAL - 1e-12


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
    return COVERAGE_GOAL * area_m2 / rate


def find_time_lower_bound_s(
    area_m2: float, fov_half_widths_m: Sequence[float], speeds_mps: Sequence[float]
) -> float:
    """``½ · A / Σ_i 2 w_i v_i``: no team finds a target uniform over the area ``A`` sooner
    on average (it sees at most ``R t`` of it by time ``t``, so
    ``E[T] ≥ ∫ (1 − R t / A) dt = A / 2R``), seconds. Find efficiency = this / measured mean.

    >>> find_time_lower_bound_s(100.0, [2.0, 1.0], [1.0, 0.5])
    10.0
    """
    return 0.5 * coverage_lower_bound_s(area_m2, fov_half_widths_m, speeds_mps) / COVERAGE_GOAL


@dataclass(frozen=True)
class TimeDecomposition:
    """Where a search's time goes: ``T / T_lb = (1 / speed) × (1 / sweep) × order`` (exact).

    With ``d_i`` the distance robot ``i`` drove by ``T``, ``v_i`` its top speed, ``a_i`` its
    field-of-view half-width and ``A_seen`` the reachable free area seen by ``T``:

    * ``speed_efficiency = Σ d_i / (T · Σ v_i)`` — execution: accelerating, turning, slowing
      near walls and robots, stopping at goals;
    * ``sweep_efficiency = A_seen / Σ 2 a_i d_i`` — overlap with what was already seen,
      occlusion, driving through known space;
    * ``order_factor = (T / T_lb) · speed · sweep`` — the rest: the order of the visits and
      the tail.

    It keeps the sums, so that :meth:`pooled` over episodes gives factors whose product is the
    mean of ``T / T_lb`` exactly.

    Attributes:
        time_s: ``T`` (summed over the episodes when pooled), s.
        time_ratio: ``T / T_lb`` (its mean when pooled).
        driven_m: ``Σ d_i``, m.
        swept_m2: ``Σ 2 a_i d_i``, m².
        seen_m2: ``A_seen``, m².
        top_speed_mps: ``Σ v_i``, m/s.
    """

    time_s: float
    time_ratio: float
    driven_m: float
    swept_m2: float
    seen_m2: float
    top_speed_mps: float

    @property
    def speed_efficiency(self) -> float | None:
        """``Σ d_i / (T · Σ v_i)`` (None when ``T`` is 0)."""
        den = self.time_s * self.top_speed_mps
        return self.driven_m / den if den > 0 else None

    @property
    def sweep_efficiency(self) -> float | None:
        """``A_seen / Σ 2 a_i d_i`` (None when nothing was driven)."""
        return self.seen_m2 / self.swept_m2 if self.swept_m2 > 0 else None

    @property
    def order_factor(self) -> float | None:
        """``(T / T_lb) · speed · sweep`` (None when either factor is)."""
        speed, sweep = self.speed_efficiency, self.sweep_efficiency
        return None if speed is None or sweep is None else self.time_ratio * speed * sweep

    def to_dict(self) -> dict[str, float]:
        """The sums, for a results row (:meth:`from_dict` reads them back)."""
        return {"time_s": self.time_s, "time_ratio": self.time_ratio, "driven_m": self.driven_m,
                "swept_m2": self.swept_m2, "seen_m2": self.seen_m2,
                "top_speed_mps": self.top_speed_mps}

    @classmethod
    def pooled(cls, parts: Sequence[TimeDecomposition]) -> TimeDecomposition | None:
        """The decomposition of the mean ``T / T_lb`` over episodes of one team: times,
        distances and areas summed, the ratio averaged (None for no episodes).

        >>> a = time_decomposition(20.0, 10.0, [8.0, 6.0], [1.0, 0.5], [1.0, 1.0], 21.0)
        >>> b = time_decomposition(10.0, 10.0, [5.0, 2.0], [1.0, 0.5], [1.0, 1.0], 9.0)
        >>> p = TimeDecomposition.pooled([a, b])
        >>> p.time_ratio, round(p.speed_efficiency * 45.0, 9), round(p.sweep_efficiency * 42, 9)
        (1.5, 21.0, 30.0)
        """
        if not parts:
            return None
        return cls(
            time_s=sum(p.time_s for p in parts),
            time_ratio=sum(p.time_ratio for p in parts) / len(parts),
            driven_m=sum(p.driven_m for p in parts),
            swept_m2=sum(p.swept_m2 for p in parts),
            seen_m2=sum(p.seen_m2 for p in parts),
            top_speed_mps=parts[0].top_speed_mps,
        )


def time_decomposition(
    time_s: float, t_lb_s: float, distances_m: Sequence[float], speeds_mps: Sequence[float],
    fov_half_widths_m: Sequence[float], seen_area_m2: float,
) -> TimeDecomposition:
    """Split ``T / T_lb`` into speed, sweep and order (:class:`TimeDecomposition`).

    Args:
        time_s: ``T``, s (≥ 0).
        t_lb_s: the bound ``T_lb``, s (> 0).
        distances_m: distance driven by each robot by ``T``, m.
        speeds_mps: each robot's top speed, m/s.
        fov_half_widths_m: each robot's field-of-view half-width, m.
        seen_area_m2: reachable free area seen by ``T``, m².

    >>> d = time_decomposition(20.0, 10.0, [8.0, 6.0], [1.0, 0.5], [1.0, 1.0], 21.0)
    >>> round(d.speed_efficiency, 4), d.sweep_efficiency, round(d.order_factor, 9)
    (0.4667, 0.75, 0.7)
    >>> abs(d.order_factor / (d.speed_efficiency * d.sweep_efficiency) - d.time_ratio) < 1e-12
    True
    """
    if not (t_lb_s > 0 and math.isfinite(t_lb_s)):
        raise ValueError(f"t_lb_s must be finite and > 0, got {t_lb_s}")
    return TimeDecomposition(
        time_s=float(time_s),
        time_ratio=float(time_s) / t_lb_s,
        driven_m=float(sum(distances_m)),
        swept_m2=float(sum(2.0 * a * d
                           for a, d in zip(fov_half_widths_m, distances_m, strict=True))),
        seen_m2=float(seen_area_m2),
        top_speed_mps=float(sum(speeds_mps)),
    )


def _arc_length_at(polyline: NDArray[np.float64], point: NDArray[np.float64]) -> float:
    """Arc length along ``polyline`` ``(N, 2)`` of the point of it nearest to ``point``."""
    a, b = polyline[:-1], polyline[1:]
    d = b - a
    seg = np.hypot(d[:, 0], d[:, 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.clip(np.einsum("ij,ij->i", point - a, d) / (seg * seg), 0.0, 1.0)
    u = np.where(seg > 0, u, 0.0)
    near = a + u[:, None] * d
    k = int(np.argmin(np.hypot(near[:, 0] - point[0], near[:, 1] - point[1])))
    return float(seg[:k].sum() + u[k] * seg[k])


def path_following(history: History) -> dict[str, tuple[float, float]]:
    """Per robot, ``(driven_m, planned_m)``: the distance driven while following a plan, and
    how far along the planned paths it got (between consecutive replans: the arc length of
    the path at the point nearest to where the robot ended, minus that where it started).

    ``driven / planned`` is 1 for a robot that follows its paths exactly and grows when it
    circles or wanders off them (the issue's "within 10 %" target is ≤ 1.1).

    >>> times = np.arange(4.0)
    >>> poses = np.zeros((4, 1, 3)); poses[:, 0, 0] = [0.0, 1.0, 1.0, 2.0]; poses[2, 0, 1] = 1.0
    >>> plan = PlanEvent(0.0, ("start",), {"r": np.array([[0.0, 0.0], [3.0, 0.0]])}, {}, 1.0)
    >>> h = History(("r",), times, poses, np.zeros((4, 2)), np.zeros(4, bool), (plan,), (), (1.0,))
    >>> driven, planned = path_following(h)["r"]
    >>> round(driven, 3), planned     # 1 + √2 + 1 m driven, 2 m along the path
    (3.414, 2.0)
    """
    out: dict[str, tuple[float, float]] = {}
    times = np.asarray(history.times_s)
    end_t = float(times[-1]) if len(times) else 0.0
    for j, name in enumerate(history.agents):
        driven = planned = 0.0
        events = [e for e in history.plans if name in e.waypoints_xy]
        for k, ev in enumerate(events):
            wp = np.asarray(ev.waypoints_xy[name], dtype=np.float64).reshape(-1, 2)
            t1 = events[k + 1].time_s if k + 1 < len(events) else end_t
            sel = (times >= ev.time_s - 1e-9) & (times <= t1 + 1e-9)
            xy = history.poses[sel, j, :2]
            if len(wp) < 2 or len(xy) < 2:
                continue
            step = np.diff(xy, axis=0)
            driven += float(np.hypot(step[:, 0], step[:, 1]).sum())
            planned += max(0.0, _arc_length_at(wp, xy[-1]) - _arc_length_at(wp, xy[0]))
        out[name] = (driven, planned)
    return out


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
        mode: ``one-time``, ``continuous`` or ``coverage``.
        found: a true detection happened (with identity scores: a track was confirmed).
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
        end_reason: ``found``, ``max-time``, ``exhausted`` (no robot had a plan left) or
            ``covered`` (``mode: coverage``: 95 % of the reachable free area seen).
        plan_ms: wall time of every team replanning, ms.
        replans: number of team replannings.
        recoveries: recovery manoeuvres started by the controllers.
        wall_s: wall time of the whole episode, s.
        path_length_m: distance driven per robot, m.
        entropy_curve: ``(N, 2)`` [time, total map entropy in bits].
        coverage_curve: ``(N, 2)`` [time, covered fraction of the reachable free area].
        config: the resolved configuration.
        history: per-step record, if asked for (not part of the summary).
        wrong_confirmation: with identity scores (a crowd): the confirmed track was a
            look-alike's (None: no identity scores, or nothing confirmed).
        verification_looks: with identity scores: scored reports on tracks after their first.
        time_to_find_each_s: with several targets (``targets:``), when each was found (None:
            not found); the summary has it as ``{"target<i>": s}`` and ``targets_found``.
            (The summary's ``time_to_confirmed_find_s`` is ``time_to_find_s`` when a track
            was confirmed, else None.)
        decomposition: :class:`TimeDecomposition` of the time to find (or, unfound, of the
            whole episode) over the find bound; in ``mode: coverage`` of ``T_95`` (or the
            whole episode) over ``T_lb``.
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
    decomposition: TimeDecomposition | None = None
    wrong_confirmation: bool | None = None
    verification_looks: int = 0
    time_to_find_each_s: tuple[float | None, ...] | None = None

    WALL_CLOCK_FIELDS = ("plan_ms", "wall_s")
    """Summary keys that depend on the machine, not on the seed."""

    def to_summary(self, *, max_curve_points: int = 500) -> dict[str, Any]:
        """The JSON-ready summary (issue 4's ``summary.json``); curves as [time, value] pairs."""

        def num(x: float | None) -> float | None:
            return None if x is None or not math.isfinite(x) else float(x)

        d = self.decomposition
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
            "speed_efficiency": num(d.speed_efficiency) if d else None,
            "sweep_efficiency": num(d.sweep_efficiency) if d else None,
            "order_factor": num(d.order_factor) if d else None,
            "decomposition": d.to_dict() if d else None,
            "time_to_confirmed_find_s": (None if self.wrong_confirmation is None
                                         else num(self.time_to_find_s)),
            "time_to_find_each_s": None if self.time_to_find_each_s is None else {
                f"target{i}": num(t) for i, t in enumerate(self.time_to_find_each_s)},
            "targets_found": None if self.time_to_find_each_s is None else sum(
                t is not None for t in self.time_to_find_each_s),
            "wrong_confirmation": self.wrong_confirmation,
            "verification_looks": int(self.verification_looks),
            "entropy_curve": subsample_curve(self.entropy_curve, max_curve_points).tolist(),
            "coverage_curve": subsample_curve(self.coverage_curve, max_curve_points).tolist(),
            "config": dict(self.config),
        }
