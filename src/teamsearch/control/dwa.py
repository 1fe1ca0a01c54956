"""Dynamic Window Approach for a unicycle robot (Fox, Burgard and Thrun 1997).

One control step searches the velocity space ``(v, ω)`` restricted to the *dynamic window*

    V_d = {(v, ω) : v ∈ [v_c − v̇_b·Δt, v_c + v̇_a·Δt], ω ∈ [ω_c − ω̇·Δt, ω_c + ω̇·Δt]}

intersected with the velocity limits ``V_s`` and the *admissible* velocities ``V_a`` (those on
which the robot can stop before it meets an obstacle: ``v ≤ sqrt(2·dist(v, ω)·v̇_b)``). Every
sample is rolled out on its circular arc over ``predict_time_s`` and scored

    G(v, ω) = α·heading(v, ω) + β·dist(v, ω) + γ·velocity(v, ω) + δ·progress(v, ω),

each term scaled to ``[0, 1]``: ``heading = 1 − |Δθ|/π`` (angle between the bearing to the
target point and the heading once the robot has covered that distance, ``t = min(T, d_0/|v|)``),
``dist = min(clearance − r, cap)/cap`` (clearance from the known obstacles and the other robots
as discs, ``r`` the robot radius plus margin), ``velocity = v / v_max`` and
``progress = min(Δp·u, d_0) / (v_max·T)``, the displacement along the unit bearing ``u`` to the
target point (capped at its distance ``d_0``, so overshooting it is neither rewarded nor
punished).

Reference: D. Fox, W. Burgard, S. Thrun, "The Dynamic Window Approach to Collision Avoidance",
IEEE Robotics & Automation Magazine 4(1), 1997.

The scoring of one step is pure (:func:`dynamic_window`, :func:`dwa_step`, the numba kernels
:func:`_rollout_scores` and :func:`_dwa_select`); the unicycle model lives in
:mod:`teamsearch.control.unicycle`, the clearance field in :mod:`teamsearch.control.clearance`
and the state machine that follows a path with it (:class:`DWAController`) in
:mod:`teamsearch.control.controller`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from teamsearch.control.clearance import ClearanceField, _clear_at
from teamsearch.control.unicycle import UnicycleState, _wrap

__all__ = [
    "DWACommand",
    "DWAConfig",
    "dwa_step",
    "dynamic_window",
    "turn_speed_cap",
]


@dataclass(frozen=True)
class DWAConfig:
    """Limits and weights of the dynamic window controller.

    Attributes:
        max_speed_mps: forward speed limit, m/s (> 0).
        min_speed_mps: lowest speed the window may sample, m/s (≤ 0 allows backing up; the
            default 0 leaves backing up to the recovery behaviour).
        max_yaw_rate_rps: yaw rate limit, rad/s (> 0).
        max_accel_mps2: linear acceleration and braking limit, m/s² (> 0).
        max_yaw_accel_rps2: yaw acceleration limit, rad/s² (> 0).
        dt_s: control period, s (> 0).
        predict_time_s: rollout horizon, s; stretched internally to at least the braking time
            ``v_max / v̇_b`` so that "no collision in the rollout" implies "can stop". 1 s
            by default: with the 1 m look-ahead a longer rollout credits full speed with no
            more progress than a slower one, and its clearance term prefers the slower arc
            (1.5 s before; 1 s needs 0.91× and, on fresh seeds, 0.94× the time to find on
            the tune half of ``quality-v1``, speed 0.84 → 0.87, 0 collisions).
        v_samples: number of speed samples across the window (≥ 2).
        omega_samples: number of yaw-rate samples across the window (≥ 3, odd keeps ω = 0).
        heading_weight: α, weight of the heading term.
        clearance_weight: β, weight of the clearance term.
        speed_weight: γ, weight of the speed term.
        progress_weight: δ, weight of the distance gained on the target point.
        robot_radius_m: disc radius of the robot, m (≥ 0).
        safety_margin_m: extra clearance every admissible rollout keeps, m (≥ 0).
        clearance_cap_m: clearance beyond which the clearance term saturates, m (> 0).
        rollout_step_s: time between rollout points checked for collision, s (> 0).
        predict_others: move the other robots on along their velocity in the rollout,
            braking at ``max_accel_mps2`` (the most cautious way they can go on), instead of
            treating them as standing discs: a robot need not slow behind one driving away.

    >>> DWAConfig(max_speed_mps=1.0).dt_s
    0.1
    """

    max_speed_mps: float = 1.0
    min_speed_mps: float = 0.0
    max_yaw_rate_rps: float = 1.5
    max_accel_mps2: float = 1.0
    max_yaw_accel_rps2: float = 3.0
    dt_s: float = 0.1
    predict_time_s: float = 1.0
    v_samples: int = 7
    omega_samples: int = 15
    heading_weight: float = 0.4
    clearance_weight: float = 0.2
    speed_weight: float = 0.2
    progress_weight: float = 0.6
    robot_radius_m: float = 0.2
    safety_margin_m: float = 0.05
    clearance_cap_m: float = 1.0
    rollout_step_s: float = 0.1
    predict_others: bool = False

    def __post_init__(self) -> None:
        positive = ("max_speed_mps", "max_yaw_rate_rps", "max_accel_mps2", "max_yaw_accel_rps2",
                    "dt_s", "predict_time_s", "clearance_cap_m", "rollout_step_s")
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be finite and > 0, got {value}")
        non_negative = ("robot_radius_m", "safety_margin_m", "heading_weight", "clearance_weight",
                        "speed_weight", "progress_weight")
        for name in non_negative:
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {value}")
        if not (math.isfinite(self.min_speed_mps) and self.min_speed_mps < self.max_speed_mps):
            raise ValueError(
                f"min_speed_mps must be finite and < max_speed_mps, got {self.min_speed_mps}"
            )
        if self.v_samples < 2 or self.omega_samples < 3:
            raise ValueError("v_samples must be >= 2 and omega_samples >= 3")

    @property
    def rollout_time_s(self) -> float:
        """The horizon actually rolled out: ``max(predict_time_s, v_max / v̇_b)``, s."""
        return max(self.predict_time_s, self.max_speed_mps / self.max_accel_mps2)


def dynamic_window(state: UnicycleState, config: DWAConfig) -> tuple[float, float, float, float]:
    """The velocities reachable within one control period, ``V_s ∩ V_d``.

    ``v ∈ [max(v_min, v − a·Δt), min(v_max, v + a·Δt)]`` and
    ``ω ∈ [max(−ω_max, ω − ω̇·Δt), min(ω_max, ω + ω̇·Δt)]``. A current velocity outside the
    limits (e.g. after a change of config) is first clamped into them.

    Returns:
        ``(v_min_mps, v_max_mps, omega_min_rps, omega_max_rps)``.

    >>> dynamic_window(UnicycleState(0, 0, 0, 0.5, 0.0), DWAConfig(max_speed_mps=1.0))
    (0.4, 0.6, -0.30000000000000004, 0.30000000000000004)
    """
    c = config
    v = min(max(state.v_mps, c.min_speed_mps), c.max_speed_mps)
    w = min(max(state.omega_rps, -c.max_yaw_rate_rps), c.max_yaw_rate_rps)
    dv = c.max_accel_mps2 * c.dt_s
    dw = c.max_yaw_accel_rps2 * c.dt_s
    return (
        max(c.min_speed_mps, v - dv),
        min(c.max_speed_mps, v + dv),
        max(-c.max_yaw_rate_rps, w - dw),
        min(c.max_yaw_rate_rps, w + dw),
    )

@dataclass(frozen=True)
class DWACommand:
    """The result of one DWA step.

    Attributes:
        v_mps: chosen forward speed, m/s.
        omega_rps: chosen yaw rate, rad/s.
        score: objective ``G`` of the chosen sample (``-inf`` if no sample was admissible).
        stuck: True when no admissible sample moves the robot (``|v|`` below 5 % of
            ``max_speed_mps``), when none is admissible at all, or when the best one is about
            zero (``|v|`` and ``|ω|`` below 5 % of their limits: a local minimum of ``G``);
            the controller then recovers.
        admissible: number of admissible samples out of ``samples``.
        samples: number of ``(v, ω)`` samples tried.
    """

    v_mps: float
    omega_rps: float
    score: float
    stuck: bool
    admissible: int = 0
    samples: int = 0


@njit(cache=True)  # type: ignore[misc]
def _rollout_scores(
    x0: float, y0: float, th0: float,
    vs: NDArray[np.float64], ws: NDArray[np.float64],
    gx: float, gy: float,
    lb: NDArray[np.float64], occ: NDArray[np.bool_], ox: float, oy: float, res: float,
    others: NDArray[np.float64], others_v: NDArray[np.float64], other_r: float,
    other_brake: float,
    radius: float, margin: float, cap: float, t_roll: float, step: float,
    v_max: float, wh: float, wc: float, wv: float, wp: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Score every ``(v, ω)`` pair; ``-inf`` marks an inadmissible one.

    The other robots move on along their velocity ``others_v`` while braking at
    ``other_brake`` (the distance ``min(s·t − ½·b·t², s²/(2b))`` at speed ``s``): the most
    cautious forward motion they can make. Zero velocities keep them where they are.
    """
    nv = vs.shape[0]
    nw = ws.shape[0]
    n_t = max(1, math.ceil(t_roll / step - 1e-9))
    scores = np.empty((nv, nw))
    clear_out = np.empty((nv, nw))
    d0 = math.hypot(gx - x0, gy - y0)
    ux = (gx - x0) / d0 if d0 > 1e-12 else math.cos(th0)
    uy = (gy - y0) / d0 if d0 > 1e-12 else math.sin(th0)
    bearing0 = math.atan2(uy, ux)
    need_free = radius + margin
    # Clearance at the start: a robot already closer than it should be may still move as long
    # as it does not get any closer.
    c0 = _clear_at(x0, y0, lb, occ, ox, oy, res, need_free)
    for m in range(others.shape[0]):
        d = math.hypot(x0 - others[m, 0], y0 - others[m, 1]) - other_r
        if d < c0:
            c0 = d
    need = min(need_free, c0)
    n_o = others.shape[0]
    o_speed = np.empty(n_o)
    for m in range(n_o):
        o_speed[m] = math.hypot(others_v[m, 0], others_v[m, 1])
    # where the others are at each rollout time (the same for every sample)
    o_x = np.empty((n_t + 1, n_o))
    o_y = np.empty((n_t + 1, n_o))
    for k in range(n_t + 1):
        t = k * t_roll / n_t
        for m in range(n_o):
            sp = o_speed[m]
            if sp > 1e-9 and other_brake > 0.0:
                t_s = min(t, sp / other_brake)
                f = (sp * t_s - 0.5 * other_brake * t_s * t_s) / sp
            else:
                f = 0.0
            o_x[k, m] = others[m, 0] + others_v[m, 0] * f
            o_y[k, m] = others[m, 1] + others_v[m, 1] * f
    for i in range(nv):
        v = vs[i]
        # heading is judged when the robot would have covered the distance to the target
        t_h = t_roll if v == 0.0 else min(t_roll, d0 / abs(v))
        for j in range(nw):
            w = ws[j]
            min_clear = 1e18
            x = x0
            y = y0
            for k in range(n_t + 1):
                t = k * t_roll / n_t
                if k > 0:
                    if abs(w) < 1e-9:
                        x = x0 + v * math.cos(th0) * t
                        y = y0 + v * math.sin(th0) * t
                    else:
                        rr = v / w
                        x = x0 + rr * (math.sin(th0 + w * t) - math.sin(th0))
                        y = y0 - rr * (math.cos(th0 + w * t) - math.cos(th0))
                elif v != 0.0:
                    continue
                cl = _clear_at(x, y, lb, occ, ox, oy, res, need_free)
                for m in range(n_o):
                    d = math.hypot(x - o_x[k, m], y - o_y[k, m]) - other_r
                    if d < cl:
                        cl = d
                if cl < min_clear:
                    min_clear = cl
                if min_clear < need - 1e-12 and v != 0.0:
                    break
            clear_out[i, j] = min_clear
            # A rotation in place never brings the robot closer to anything.
            if min_clear < need - 1e-12 and v != 0.0:
                scores[i, j] = -np.inf
                continue
            dth = (bearing0 - (th0 + w * t_h) + math.pi) % (2.0 * math.pi) - math.pi
            heading = 1.0 - abs(dth) / math.pi
            clearance = min(max(min_clear - need_free, 0.0), cap) / cap
            speed = v / v_max
            # progress along the bearing to the target, overshoot neither rewarded nor punished
            progress = min((x - x0) * ux + (y - y0) * uy, d0) / (v_max * t_roll)
            scores[i, j] = wh * heading + wc * clearance + wv * speed + wp * progress
    return scores, clear_out


def dwa_step(
    state: UnicycleState,
    goal_xy: Sequence[float] | NDArray[np.float64] | tuple[float, float],
    clearance: ClearanceField,
    config: DWAConfig,
    others_xy: ArrayLike = (),
    *,
    others_radius_m: float | None = None,
    speed_cap_mps: float | None = None,
    others_velocity: ArrayLike | None = None,
) -> DWACommand:
    """One Dynamic Window Approach step: the best admissible ``(v, ω)`` toward ``goal_xy``.

    Samples a ``v_samples × omega_samples`` lattice spanning :func:`dynamic_window` (always
    including the current velocity's neighbourhood and ω = 0 when it lies inside), rolls every
    sample out on its arc over :attr:`DWAConfig.rollout_time_s`, rejects those whose disc
    (radius + margin) meets an obstacle of ``clearance`` or another robot's disc, and returns
    the argmax of ``G`` (module docstring). If no moving sample is admissible the command is
    the best rotation in place (``stuck=True``); if none at all is, it brakes as hard as the
    window allows toward the sample with the largest clearance (``stuck=True``).

    Args:
        state: the robot's pose and velocity.
        goal_xy: the point to drive toward (next waypoint or the goal), world metres.
        clearance: distance field of the KNOWN (inflation is the disc check itself) obstacles.
        config: limits and weights.
        others_xy: ``(M, 2)`` positions of the other robots, treated as discs.
        others_radius_m: their radius; defaults to ``config.robot_radius_m``.
        others_velocity: ``(M, 2)`` velocities of the other robots, m/s; with
            :attr:`DWAConfig.predict_others` the rollout moves them on along it, braking
            (module docstring of :func:`_rollout_scores`); else they stand still.
        speed_cap_mps: an extra upper bound on the forward speed (e.g. the speed at which the
            robot can still turn onto the goal, see :func:`turn_speed_cap`), clamped into
            the window (braking stays limited by the acceleration); with a cap below 5 % of
            ``max_speed_mps`` a rotation in place toward the goal is not "stuck".

    Returns:
        The chosen :class:`DWACommand`, always inside the dynamic window.

    >>> from teamsearch.geometry import Frame
    >>> f = Frame(0.0, 0.0, 0.1, 50, 50)
    >>> field = ClearanceField.from_occupied(f, np.zeros(f.shape, bool))
    >>> cmd = dwa_step(UnicycleState(1.0, 2.5, 0.0), (4.0, 2.5), field, DWAConfig())
    >>> cmd.v_mps > 0, abs(cmd.omega_rps) < 1e-9, cmd.stuck
    (True, True, False)
    """
    c = config
    v_lo, v_hi, w_lo, w_hi = dynamic_window(state, c)
    turning = False
    if speed_cap_mps is not None:
        v_hi = max(v_lo, min(v_hi, float(speed_cap_mps)))
        turning = speed_cap_mps < 0.05 * c.max_speed_mps
    others = np.asarray(others_xy, dtype=np.float64).reshape(-1, 2)
    if c.predict_others and others_velocity is not None:
        others_v = np.asarray(others_velocity, dtype=np.float64).reshape(-1, 2)
        if others_v.shape != others.shape:
            raise ValueError(f"others_velocity has shape {others_v.shape}, the positions "
                             f"{others.shape}")
    else:
        others_v = np.zeros_like(others)
    other_r = c.robot_radius_m if others_radius_m is None else float(others_radius_m)
    if len(others):
        # robots beyond the rollout's reach (theirs and ours) plus the scored clearance
        # cannot matter
        o_reach = np.hypot(others_v[:, 0], others_v[:, 1]) * c.rollout_time_s
        reach = (max(abs(v_lo), abs(v_hi)) * c.rollout_time_s + other_r + c.robot_radius_m
                 + c.safety_margin_m + c.clearance_cap_m)
        near = np.hypot(others[:, 0] - state.x_m, others[:, 1] - state.y_m) <= reach + o_reach
        others = np.ascontiguousarray(others[near])
        others_v = np.ascontiguousarray(others_v[near])
    f = clearance.frame
    v, w, score, n_ok, moving = _dwa_select(
        float(state.x_m), float(state.y_m), float(state.theta_rad), v_lo, v_hi, w_lo, w_hi,
        c.v_samples, c.omega_samples, float(goal_xy[0]), float(goal_xy[1]),
        clearance.lower_bound_m, clearance.occupied, f.origin_x_m, f.origin_y_m,
        f.resolution_m, others, others_v, other_r, c.max_accel_mps2, c.robot_radius_m,
        c.safety_margin_m, c.clearance_cap_m, c.rollout_time_s, c.rollout_step_s, c.max_speed_mps,
        c.heading_weight, c.clearance_weight, c.speed_weight, c.progress_weight,
    )
    n = c.v_samples * c.omega_samples
    if n_ok == 0:
        return DWACommand(v, w, float("-inf"), True, 0, n)
    # A best command of (about) zero is a local minimum of G: stuck as well.
    idle = abs(v) < 0.05 * c.max_speed_mps and abs(w) < 0.05 * c.max_yaw_rate_rps
    return DWACommand(v, w, score, (not (moving or turning)) or idle, n_ok, n)


def turn_speed_cap(
    state: UnicycleState, target_xy: Sequence[float] | NDArray[np.float64],
    max_yaw_rate_rps: float, *, behind_rad: float = 0.5 * math.pi,
) -> float:
    """The fastest forward speed at which the robot can still turn onto ``target_xy``, m/s.

    The arc from the robot through the target point has curvature κ = 2·sin α / d (α the
    target's bearing relative to the heading, d its distance): driving it needs
    |v·κ| ≤ ω_max, so v ≤ ω_max · d / (2 |sin α|). Faster, the robot cannot make the turn
    and orbits the point (the loops the path follower must not drive). A target more than
    ``behind_rad`` off the heading gives 0: turn in place first.

    >>> s = UnicycleState(0.0, 0.0, 0.0)
    >>> turn_speed_cap(s, (1.0, 1.0), 1.5) == 1.5 * math.sqrt(2) / (2 * math.sin(math.pi / 4))
    True
    >>> turn_speed_cap(s, (-1.0, 0.1), 1.5), turn_speed_cap(s, (2.0, 0.0), 1.5)
    (0.0, inf)
    """
    dx, dy = float(target_xy[0]) - state.x_m, float(target_xy[1]) - state.y_m
    d = math.hypot(dx, dy)
    if d < 1e-9:
        return 0.0
    alpha = _wrap(math.atan2(dy, dx) - state.theta_rad)
    if abs(alpha) > behind_rad:
        return 0.0
    sin_a = abs(math.sin(alpha))
    return math.inf if sin_a < 1e-12 else max_yaw_rate_rps * d / (2.0 * sin_a)


@njit(cache=True)  # type: ignore[misc]
def _samples(lo: float, hi: float, n: int) -> NDArray[np.float64]:
    """``n`` evenly spaced values over ``[lo, hi]``, the one nearest 0 snapped to 0 if inside."""
    out = np.linspace(lo, hi, n)
    if lo <= 0.0 <= hi:
        out[np.argmin(np.abs(out))] = 0.0
    return out


@njit(cache=True)  # type: ignore[misc]
def _dwa_select(
    x0: float, y0: float, th0: float, v_lo: float, v_hi: float, w_lo: float, w_hi: float,
    nv: int, nw: int, gx: float, gy: float,
    lb: NDArray[np.float64], occ: NDArray[np.bool_], ox: float, oy: float, res: float,
    others: NDArray[np.float64], others_v: NDArray[np.float64], other_r: float,
    other_brake: float,
    radius: float, margin: float, cap: float, t_roll: float, step: float,
    v_max: float, wh: float, wc: float, wv: float, wp: float,
) -> tuple[float, float, float, int, bool]:
    """Sample the window, score, pick: ``(v, ω, score, n_admissible, any_moving)``."""
    vs = _samples(v_lo, v_hi, nv)
    ws = _samples(w_lo, w_hi, nw)
    scores, clear = _rollout_scores(x0, y0, th0, vs, ws, gx, gy, lb, occ, ox, oy, res, others,
                                    others_v, other_r, other_brake, radius, margin, cap,
                                    t_roll, step, v_max, wh, wc, wv, wp)
    best = -np.inf
    bi, bj = 0, 0
    n_ok = 0
    moving = False
    best_clear = -np.inf
    cj = 0
    for i in range(nv):
        for j in range(nw):
            sc = scores[i, j]
            if clear[i, j] > best_clear:
                best_clear = clear[i, j]
                cj = j
            if np.isfinite(sc):
                n_ok += 1
                if abs(vs[i]) > 0.05 * v_max:
                    moving = True
                if sc > best:
                    best = sc
                    bi, bj = i, j
    if n_ok == 0:
        # Brake as hard as the window allows, turning toward the most open sample.
        v = vs[0] if abs(vs[0]) < abs(vs[nv - 1]) else vs[nv - 1]
        return v, ws[cj], -np.inf, 0, False
    return vs[bi], ws[bj], best, n_ok, moving

