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

The per-step math (:func:`unicycle_step`, :func:`dynamic_window`, :func:`dwa_step`) is pure;
:class:`DWAController` is the small state machine that follows a path of waypoints with it and
recovers when the robot is stuck.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from teamsearch.geometry.frame import Frame

__all__ = [
    "ClearanceField",
    "ControlCommand",
    "Controller",
    "DWACommand",
    "DWAConfig",
    "DWAController",
    "UnicycleState",
    "dwa_step",
    "dynamic_window",
    "turn_speed_cap",
    "unicycle_step",
]

_OMEGA_EPS = 1e-9


@dataclass(frozen=True)
class UnicycleState:
    """Pose and velocity of a unicycle robot.

    Attributes:
        x_m: world x, metres.
        y_m: world y, metres.
        theta_rad: heading, radians, counter-clockwise from +x.
        v_mps: forward speed, m/s (negative when backing up).
        omega_rps: yaw rate, rad/s.
    """

    x_m: float
    y_m: float
    theta_rad: float = 0.0
    v_mps: float = 0.0
    omega_rps: float = 0.0

    @property
    def xy(self) -> tuple[float, float]:
        """``(x_m, y_m)``."""
        return (self.x_m, self.y_m)


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def unicycle_step(
    state: UnicycleState, v_mps: float, omega_rps: float, dt_s: float
) -> UnicycleState:
    """Integrate the unicycle exactly over ``dt_s`` at constant ``(v, ω)``.

    ``ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω``; for ``ω ≠ 0`` the robot moves on an arc of radius
    ``v/ω``: ``x' = x + v/ω (sin(θ + ωΔt) − sin θ)``, ``y' = y − v/ω (cos(θ + ωΔt) − cos θ)``.

    Args:
        state: the pose now.
        v_mps: forward speed, m/s.
        omega_rps: yaw rate, rad/s.
        dt_s: time step, s (≥ 0).

    Returns:
        The new state, with ``v_mps``/``omega_rps`` set to the command.

    >>> s = unicycle_step(UnicycleState(0.0, 0.0, 0.0), 1.0, 0.0, 2.0)
    >>> (round(s.x_m, 6), round(s.y_m, 6))
    (2.0, 0.0)
    >>> s = unicycle_step(UnicycleState(0.0, 0.0, 0.0), 1.0, math.pi / 2, 1.0)
    >>> (round(s.x_m, 4), round(s.y_m, 4), round(s.theta_rad, 4))
    (0.6366, 0.6366, 1.5708)
    """
    if dt_s < 0:
        raise ValueError(f"dt_s must be >= 0, got {dt_s}")
    th = state.theta_rad
    if abs(omega_rps) < _OMEGA_EPS:
        x = state.x_m + v_mps * math.cos(th) * dt_s
        y = state.y_m + v_mps * math.sin(th) * dt_s
    else:
        r = v_mps / omega_rps
        x = state.x_m + r * (math.sin(th + omega_rps * dt_s) - math.sin(th))
        y = state.y_m - r * (math.cos(th + omega_rps * dt_s) - math.cos(th))
    return UnicycleState(x, y, _wrap(th + omega_rps * dt_s), float(v_mps), float(omega_rps))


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
            ``v_max / v̇_b`` so that "no collision in the rollout" implies "can stop".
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

    >>> DWAConfig(max_speed_mps=1.0).dt_s
    0.1
    """

    max_speed_mps: float = 1.0
    min_speed_mps: float = 0.0
    max_yaw_rate_rps: float = 1.5
    max_accel_mps2: float = 1.0
    max_yaw_accel_rps2: float = 3.0
    dt_s: float = 0.1
    predict_time_s: float = 1.5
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


@njit(cache=True)  # type: ignore[misc]
def _clear_at(
    px: float, py: float, lb: NDArray[np.float64], occ: NDArray[np.bool_],
    ox: float, oy: float, res: float, need: float,
) -> float:
    """Clearance of a point: exact near obstacles, the cheap lower bound far from them."""
    rows = int(lb.shape[0])
    cols = int(lb.shape[1])
    border: float = min(px - ox, ox + cols * res - px, py - oy, oy + rows * res - py)
    if border <= 0.0:
        return border
    c = math.floor((px - ox) / res)
    r = math.floor((py - oy) / res)
    c = min(max(c, 0), cols - 1)
    r = min(max(r, 0), rows - 1)
    here = float(lb[r, c])
    if here >= need:
        return here
    if occ[r, c]:
        return -min(px - (ox + c * res), ox + (c + 1) * res - px,
                    py - (oy + r * res), oy + (r + 1) * res - py)
    reach = need + 2.0 * res
    k = math.ceil(reach / res) + 1
    best = min(border, reach)
    for rr in range(max(0, r - k), min(rows, r + k + 1)):
        y_lo = oy + rr * res
        dy = max(y_lo - py, py - (y_lo + res), 0.0)
        if dy >= best:
            continue
        for cc in range(max(0, c - k), min(cols, c + k + 1)):
            if occ[rr, cc]:
                x_lo = ox + cc * res
                dx = max(x_lo - px, px - (x_lo + res), 0.0)
                d = math.hypot(dx, dy)
                if d < best:
                    best = d
    return max(best, here)


@njit(cache=True)  # type: ignore[misc]
def _clear_many(
    pts: NDArray[np.float64], lb: NDArray[np.float64], occ: NDArray[np.bool_],
    ox: float, oy: float, res: float, need: float,
) -> NDArray[np.float64]:
    out = np.empty(pts.shape[0])
    for i in range(pts.shape[0]):
        out[i] = _clear_at(pts[i, 0], pts[i, 1], lb, occ, ox, oy, res, need)
    return out


@njit(cache=True)  # type: ignore[misc]
def _lower_near(lb: NDArray[np.float64], cells: NDArray[np.int64], k: int, res: float) -> None:
    rows, cols = lb.shape
    s2 = math.sqrt(2.0)
    for n in range(cells.shape[0]):
        r0 = cells[n, 0]
        c0 = cells[n, 1]
        for r in range(max(0, r0 - k), min(rows, r0 + k + 1)):
            for c in range(max(0, c0 - k), min(cols, c0 + k + 1)):
                v = (math.hypot(r - r0, c - c0) - s2) * res
                if v < lb[r, c]:
                    lb[r, c] = v


@dataclass(frozen=True)
class ClearanceField:
    """Distance from a point to the nearest obstacle, for fast clearance look-ups.

    Obstacles are the occupied cells (squares) and the outside of the frame (the frame is the
    world's boundary). ``lower_bound_m[r, c] = (EDT(r, c) − √2)·res`` bounds from below the
    distance from ANY point of cell ``(r, c)`` (``EDT``: the Euclidean distance transform
    between cell centres, in cells: a point lies within half a diagonal of its cell's centre,
    and so does an obstacle's nearest point of the obstacle's centre). :meth:`at` returns the
    bound where it already exceeds ``exact_within_m`` and the exact point-to-square distance
    elsewhere, so tight passages are judged exactly; it is negative inside an obstacle or
    outside the frame (minus the depth).

    Attributes:
        frame: the grid.
        occupied: bool ``[row, col]`` obstacles (read-only).
        lower_bound_m: float64 ``[row, col]`` clearance lower bound, metres, capped at
            ``max_distance_m``.
        max_distance_m: the cap, metres.
    """

    frame: Frame
    occupied: NDArray[np.bool_]
    lower_bound_m: NDArray[np.float64]
    max_distance_m: float = 2.0

    @classmethod
    def from_occupied(
        cls, frame: Frame, occupied: ArrayLike, *, max_distance_m: float = 2.0
    ) -> ClearanceField:
        """Build from a boolean grid of obstacles (the KNOWN occupied cells, for DWA).

        The bound is capped at ``max_distance_m`` (clearance beyond it never matters to the
        controller), which lets :meth:`with_obstacles` update it locally.

        >>> f = Frame(0.0, 0.0, 1.0, 5, 5)
        >>> occ = np.zeros((5, 5), bool); occ[2, 0] = True
        >>> ClearanceField.from_occupied(f, occ).lower_bound_m[2].round(2).tolist()
        [-1.41, -0.41, 0.59, 0.59, -0.41]
        >>> ClearanceField.from_occupied(f, occ).at([[1.2, 2.5], [4.5, 2.5]]).tolist()
        [0.19999999999999996, 0.5]
        """
        occ = np.array(occupied, dtype=bool)
        if occ.shape != frame.shape:
            raise ValueError(f"occupied shape {occ.shape} != frame shape {frame.shape}")
        if not max_distance_m > 0:
            raise ValueError(f"max_distance_m must be > 0, got {max_distance_m}")
        padded = np.zeros((frame.rows + 2, frame.cols + 2), dtype=bool)
        padded[1:-1, 1:-1] = ~occ
        edt = ndimage.distance_transform_edt(padded)[1:-1, 1:-1]
        dist = (np.asarray(edt, dtype=np.float64) - math.sqrt(2.0)) * frame.resolution_m
        np.minimum(dist, max_distance_m, out=dist)
        dist.setflags(write=False)
        occ.setflags(write=False)
        return cls(frame, occ, dist, float(max_distance_m))

    def with_obstacles(self, cells: ArrayLike) -> ClearanceField:
        """A new field with the cells ``(K, 2)`` also occupied (this one is unchanged).

        Exact: ``lb ← min(lb, (‖c − o‖ − √2)·res)`` over the cells ``c`` within the cap of each
        new obstacle ``o``; cost ``O(K·(cap/res)²)``, far below a full transform when few
        obstacles are new.

        >>> f = Frame(0.0, 0.0, 1.0, 5, 5)
        >>> occ = np.zeros((5, 5), bool); occ[2, 0] = True
        >>> a = ClearanceField.from_occupied(f, np.zeros((5, 5), bool)).with_obstacles([[2, 0]])
        >>> bool(np.allclose(a.lower_bound_m, ClearanceField.from_occupied(f, occ).lower_bound_m))
        True
        """
        c = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        if not np.all(self.frame.contains_cell(c)):
            raise ValueError("obstacle cells off the grid")
        occ = self.occupied.copy()
        lb = self.lower_bound_m.copy()
        c = c[~occ[c[:, 0], c[:, 1]]]
        occ[c[:, 0], c[:, 1]] = True
        k = math.ceil(self.max_distance_m / self.frame.resolution_m + math.sqrt(2.0)) + 1
        _lower_near(lb, c, k, self.frame.resolution_m)
        occ.setflags(write=False)
        lb.setflags(write=False)
        return ClearanceField(self.frame, occ, lb, self.max_distance_m)

    def at(self, xy: ArrayLike, *, exact_within_m: float = 1.0) -> NDArray[np.float64]:
        """Clearance (m) at world points ``(N, 2)``: exact below ``exact_within_m``."""
        pts = np.ascontiguousarray(np.asarray(xy, dtype=np.float64).reshape(-1, 2))
        f = self.frame
        out: NDArray[np.float64] = _clear_many(pts, self.lower_bound_m, self.occupied,
                                               f.origin_x_m, f.origin_y_m, f.resolution_m,
                                               float(exact_within_m))
        return out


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
    others: NDArray[np.float64], other_r: float,
    radius: float, margin: float, cap: float, t_roll: float, step: float,
    v_max: float, wh: float, wc: float, wv: float, wp: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Score every ``(v, ω)`` pair; ``-inf`` marks an inadmissible one."""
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
                for m in range(others.shape[0]):
                    d = math.hypot(x - others[m, 0], y - others[m, 1]) - other_r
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
        speed_cap_mps: an extra upper bound on the forward speed (e.g. the speed at which the
            robot can still turn onto the goal, see :func:`turn_speed_cap`), clamped into
            the window (braking stays limited by the acceleration); with a cap below 5 % of
            ``max_speed_mps`` a rotation in place toward the goal is not "stuck".

    Returns:
        The chosen :class:`DWACommand`, always inside the dynamic window.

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
    other_r = c.robot_radius_m if others_radius_m is None else float(others_radius_m)
    if len(others):
        # robots beyond the rollout's reach plus the scored clearance cannot matter
        reach = (max(abs(v_lo), abs(v_hi)) * c.rollout_time_s + other_r + c.robot_radius_m
                 + c.safety_margin_m + c.clearance_cap_m)
        near = np.hypot(others[:, 0] - state.x_m, others[:, 1] - state.y_m) <= reach
        others = np.ascontiguousarray(others[near])
    f = clearance.frame
    v, w, score, n_ok, moving = _dwa_select(
        float(state.x_m), float(state.y_m), float(state.theta_rad), v_lo, v_hi, w_lo, w_hi,
        c.v_samples, c.omega_samples, float(goal_xy[0]), float(goal_xy[1]),
        clearance.lower_bound_m, clearance.occupied, f.origin_x_m, f.origin_y_m,
        f.resolution_m, others, other_r, c.robot_radius_m, c.safety_margin_m,
        c.clearance_cap_m, c.rollout_time_s, c.rollout_step_s, c.max_speed_mps,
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
    others: NDArray[np.float64], other_r: float,
    radius: float, margin: float, cap: float, t_roll: float, step: float,
    v_max: float, wh: float, wc: float, wv: float, wp: float,
) -> tuple[float, float, float, int, bool]:
    """Sample the window, score, pick: ``(v, ω, score, n_admissible, any_moving)``."""
    vs = _samples(v_lo, v_hi, nv)
    ws = _samples(w_lo, w_hi, nw)
    scores, clear = _rollout_scores(x0, y0, th0, vs, ws, gx, gy, lb, occ, ox, oy, res, others,
                                    other_r, radius, margin, cap, t_roll, step, v_max,
                                    wh, wc, wv, wp)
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


# ---------------------------------------------------------------------------------- controller
def ray_clearance(
    x_m: float, y_m: float, heading_rad: float, distances_m: NDArray[np.float64],
    clearance: ClearanceField, others_xy: NDArray[np.float64], others_radius_m: float,
) -> NDArray[np.float64]:
    """Clearance (m) at the points ``distances_m`` ahead along ``heading_rad``: to the known
    obstacles and to the other robots' discs of radius ``others_radius_m``.

    >>> from teamsearch.geometry import Frame
    >>> f = Frame(0.0, 0.0, 0.1, 20, 20)
    >>> field = ClearanceField.from_occupied(f, np.zeros(f.shape, bool))
    >>> ray_clearance(0.5, 1.0, 0.0, np.array([0.0, 0.5]), field, np.array([[1.5, 1.0]]), 0.2)
    array([0.5, 0.3])
    """
    pts = np.c_[x_m + distances_m * math.cos(heading_rad),
                y_m + distances_m * math.sin(heading_rad)]
    clear = clearance.at(pts)
    others = np.asarray(others_xy, dtype=np.float64).reshape(-1, 2)
    if len(others):
        d = np.hypot(pts[:, None, 0] - others[None, :, 0], pts[:, None, 1] - others[None, :, 1])
        clear = np.minimum(clear, d.min(axis=1) - others_radius_m)
    return clear


def lookahead_index(
    path_xy: NDArray[np.float64], index: int, x_m: float, y_m: float, lookahead_m: float
) -> int:
    """Index of the first path point from ``index`` on that lies farther than ``lookahead_m``
    from ``(x_m, y_m)`` (the last point if none): the points inside the look-ahead circle are
    consumed, and the tracked point never goes back along the path.

    >>> lookahead_index(np.array([[0.0, 0.0], [0.5, 0.0], [1.5, 0.0]]), 0, 0.0, 0.0, 1.0)
    2
    """
    d = np.hypot(path_xy[index:, 0] - x_m, path_xy[index:, 1] - y_m)
    far = np.nonzero(d > lookahead_m)[0]
    return min(index + (int(far[0]) if len(far) else len(d) - 1), len(path_xy) - 1)


def projection_tracking(
    path_xy: NDArray[np.float64], index: int, x_m: float, y_m: float, lookahead_m: float
) -> tuple[int, int]:
    """``(projection, target)`` path indices for a follower at ``(x_m, y_m)``.

    ``projection`` is the path point nearest the robot among those from ``index`` on that lie
    within 2·``lookahead_m`` of arc length (it never goes back along the path, and it cannot
    jump across a wall to a later stretch of the path that passes nearby, as "the first
    point outside the look-ahead circle" can); ``target`` is the first point at least
    ``lookahead_m`` of arc length beyond it (the last point if none).

    >>> p = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [1.5, 0.0], [1.5, 0.5], [1.0, 0.5]])
    >>> projection_tracking(p, 0, 0.9, 0.1, 1.0)   # the U-turn's far leg is near, not next
    (2, 4)
    """
    n = len(path_xy)
    if n == 0:
        return 0, 0
    seg = np.hypot(*np.diff(path_xy[index:], axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    window = int(np.searchsorted(arc, 2.0 * lookahead_m, side="right"))
    near = path_xy[index : index + max(window, 1)]
    k = int(np.argmin(np.hypot(near[:, 0] - x_m, near[:, 1] - y_m)))
    proj = index + k
    ahead = np.flatnonzero(arc[k:] - arc[k] >= lookahead_m - 1e-12)
    target = proj + int(ahead[0]) if ahead.size else n - 1
    return proj, target


def _densify(path_xy: NDArray[np.float64], spacing_m: float) -> NDArray[np.float64]:
    """The polyline resampled so consecutive points are at most ``spacing_m`` apart.

    The tracked point then slides along the path instead of jumping to a far corner (a
    straight line to a far corner may cut through the obstacle the path goes around).

    >>> _densify(np.array([[0.0, 0.0], [1.0, 0.0]]), 0.3).round(2)[:, 0].tolist()
    [0.0, 0.25, 0.5, 0.75, 1.0]
    """
    if len(path_xy) < 2:
        return path_xy.copy()
    seg = np.diff(path_xy, axis=0)
    n = np.maximum(1, np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / spacing_m)).astype(np.int64)
    parts = [path_xy[i] + seg[i] * (np.arange(n[i])[:, None] / n[i]) for i in range(len(seg))]
    return np.concatenate([*parts, path_xy[-1:]])


Mode = Literal["track", "rotate", "escape", "backup", "arrived", "idle"]
RECOVERY_MODES: tuple[Mode, ...] = ("rotate", "escape", "backup")


@dataclass(frozen=True)
class ControlCommand:
    """What a :class:`Controller` tells the robot to do this step.

    Attributes:
        v_mps: forward speed, m/s.
        omega_rps: yaw rate, rad/s.
        mode: the controller's mode (``track``, ``rotate``, ``escape``, ``backup``,
            ``arrived``, ``idle``).
        replan: True when the controller asks the planner for a new path (stuck, or arrived).
        arrived: True once the last waypoint is within the goal tolerance.
        waypoint_index: index of the waypoint being tracked.
    """

    v_mps: float
    omega_rps: float
    mode: Mode
    replan: bool
    arrived: bool
    waypoint_index: int


@runtime_checkable
class Controller(Protocol):
    """A local controller that follows a path of waypoints; plug in your own (pure pursuit…).

    The simulator calls :meth:`set_path` whenever a robot receives a new plan and
    :meth:`command` once per control period. The command must respect the robot's limits.
    Optional extras the simulator uses when present: ``remaining_waypoints_xy`` (the path
    still ahead, checked against newly seen obstacles to trigger a replan), ``mode`` and
    ``recoveries`` (reported in the metrics).
    """

    def set_path(self, waypoints_xy: NDArray[np.float64]) -> None:
        """Start following ``(N, 2)`` world waypoints (an empty array means stop)."""

    def command(
        self, state: UnicycleState, clearance: ClearanceField, others_xy: NDArray[np.float64]
    ) -> ControlCommand:
        """The next ``(v, ω)`` for ``state`` given the known obstacles and the other robots."""


class DWAController:
    """Waypoint follower over :func:`dwa_step`, with stuck detection and recovery.

    Tracking: the path is resampled every ``lookahead_m / 4``; the tracked point is the first
    path point farther than ``lookahead_m`` (points passed are consumed); the last one is the
    goal, reached within ``goal_tolerance_m``. Recovery, so that the robot never freezes:

    * ``track`` → recovery when :func:`dwa_step` reports ``stuck`` for ``stuck_steps``
      consecutive steps, or when the robot has not moved ``min_progress_m`` within
      ``progress_window_steps`` (a watchdog that survives new paths). ``replan=True`` is raised.
    * ``rotate`` in place toward the *escape heading*: of the headings ``bearing + k·π/8``
      (k = 0, ±1, …, ±8, nearest the path's bearing first), the first whose straight 0.5 m is
      clear by the robot radius plus margin; at most ``rotate_steps``.
    * ``escape``: DWA toward a point 1 m along that heading for ``escape_steps``, then
      ``track``.
    * ``backup`` (no heading is clear, or the escape is stuck too): reverse at
      ``backup_speed_mps`` for ``backup_steps`` while the space behind is clear, then ``track``.

    A new path (:meth:`set_path`) during a recovery lets it finish first.

    Args:
        config: DWA limits and weights of this robot.
        lookahead_m: distance of the tracked point ahead, m.
        goal_tolerance_m: distance at which the goal counts as reached, m.
        stuck_steps: consecutive stuck DWA steps that trigger recovery.
        rotate_steps: longest rotation in place, steps.
        escape_steps: length of the escape drive, steps.
        backup_steps: length of a back-up manoeuvre, steps.
        backup_speed_mps: back-up speed (> 0; driven backwards), m/s.
        progress_window_steps: window of the no-progress watchdog, steps.
        min_progress_m: displacement that counts as progress within the window, m.
        others_radius_m: disc radius of the other robots (default: this robot's); give their
            radius plus how far they may move in one period, since they are treated as still.
        turn_cap: while tracking, cap the speed at :func:`turn_speed_cap` of the tracked
            point, so the robot slows (or turns in place) where it could not make the turn
            and never orbits the point; False: the plain DWA (which drove 1–2 m loops).
        projection: track the path from the robot's projection on it
            (:func:`projection_tracking`), at the farthest point within the look-ahead that
            a straight, clear line reaches; False: the first point outside the look-ahead
            circle (which can lie across a wall, on a later stretch of the path).
    """

    def __init__(
        self,
        config: DWAConfig,
        *,
        lookahead_m: float = 1.0,
        goal_tolerance_m: float = 0.3,
        stuck_steps: int = 10,
        rotate_steps: int = 30,
        escape_steps: int = 10,
        backup_steps: int = 10,
        backup_speed_mps: float = 0.15,
        progress_window_steps: int = 60,
        min_progress_m: float = 0.2,
        others_radius_m: float | None = None,
        turn_cap: bool = True,
        projection: bool = True,
    ) -> None:
        if lookahead_m <= 0 or goal_tolerance_m <= 0 or backup_speed_mps <= 0:
            raise ValueError("lookahead_m, goal_tolerance_m and backup_speed_mps must be > 0")
        counts = (stuck_steps, rotate_steps, escape_steps, backup_steps, progress_window_steps)
        if min(counts) < 1:
            raise ValueError("step counts must be >= 1")
        self.config = config
        self.lookahead_m = float(lookahead_m)
        self.goal_tolerance_m = float(goal_tolerance_m)
        self.stuck_steps = int(stuck_steps)
        self.rotate_steps = int(rotate_steps)
        self.escape_steps = int(escape_steps)
        self.backup_steps = int(backup_steps)
        self.backup_speed_mps = float(backup_speed_mps)
        self.progress_window_steps = int(progress_window_steps)
        self.min_progress_m = float(min_progress_m)
        self.others_radius_m = others_radius_m
        self.turn_cap = bool(turn_cap)
        self.projection = bool(projection)
        self._tracked = 0
        self._waypoints = np.zeros((0, 2))
        self._index = 0
        self._mode: Mode = "idle"
        self._stuck_count = 0
        self._mode_steps = 0
        self._escape_heading = 0.0
        self._anchor: tuple[float, float] | None = None
        self._since_anchor = 0
        self.recoveries = 0
        """Number of recovery manoeuvres started since construction."""

    @property
    def _other_r(self) -> float:
        r = self.others_radius_m
        return self.config.robot_radius_m if r is None else float(r)

    @property
    def mode(self) -> Mode:
        """The current mode."""
        return self._mode

    @property
    def waypoints_xy(self) -> NDArray[np.float64]:
        """The (resampled) path being followed, ``(N, 2)``."""
        return self._waypoints

    @property
    def remaining_waypoints_xy(self) -> NDArray[np.float64]:
        """The path points not yet consumed, ``(M, 2)`` (empty when idle or arrived)."""
        if self._mode in ("idle", "arrived"):
            return self._waypoints[:0]
        return self._waypoints[self._index :]

    def set_path(self, waypoints_xy: NDArray[np.float64]) -> None:
        """Follow a new path (resampled); a recovery under way finishes first."""
        wp = _densify(np.asarray(waypoints_xy, dtype=np.float64).reshape(-1, 2),
                      0.25 * self.lookahead_m)
        wp.setflags(write=False)
        self._waypoints = wp
        self._index = 0
        if not len(wp):
            self._mode = "idle"
            self._anchor = None
        elif self._mode not in RECOVERY_MODES:
            self._mode = "track"
            self._stuck_count = 0
            self._mode_steps = 0

    def _target(
        self, x: float, y: float, clearance: ClearanceField
    ) -> tuple[NDArray[np.float64], float]:
        wp = self._waypoints
        goal = wp[-1]
        goal_dist = float(math.hypot(goal[0] - x, goal[1] - y))
        if not self.projection:
            self._index = lookahead_index(wp, self._index, x, y, self.lookahead_m)
            return wp[self._index], goal_dist
        proj, target = projection_tracking(wp, self._index, x, y, self.lookahead_m)
        self._index = proj
        # track the farthest point up to the look-ahead that the robot sees in a straight,
        # clear line (a corner of the path may hide the look-ahead point behind a wall)
        res = clearance.frame.resolution_m
        need = min(self.config.robot_radius_m,
                   float(clearance.at([[x, y]])[0])) - 1e-9
        while target > proj + 1:
            tx, ty = wp[target]
            n = max(2, math.ceil(math.hypot(tx - x, ty - y) / (0.5 * res)))
            f = np.linspace(0.0, 1.0, n + 1)[1:]
            pts = np.c_[x + f * (tx - x), y + f * (ty - y)]
            if float(clearance.at(pts).min()) >= need:
                break
            target -= 1
        self._tracked = target
        return wp[target], goal_dist

    def _brake(self, state: UnicycleState, mode: Mode, replan: bool) -> ControlCommand:
        v_lo, v_hi, w_lo, w_hi = dynamic_window(state, self.config)
        v = min(max(0.0, v_lo), v_hi)
        w = min(max(0.0, w_lo), w_hi)
        return ControlCommand(v, w, mode, replan, mode == "arrived", self._index)

    def _watchdog(self, state: UnicycleState) -> bool:
        """True when the robot has not moved ``min_progress_m`` in the window."""
        if self._anchor is None or math.hypot(state.x_m - self._anchor[0],
                                              state.y_m - self._anchor[1]) > self.min_progress_m:
            self._anchor = (state.x_m, state.y_m)
            self._since_anchor = 0
            return False
        self._since_anchor += 1
        if self._since_anchor >= self.progress_window_steps:
            self._since_anchor = 0
            return True
        return False

    def _clear_heading(
        self, state: UnicycleState, heading: float, clearance: ClearanceField,
        others: NDArray[np.float64],
    ) -> bool:
        c = self.config
        need = c.robot_radius_m + c.safety_margin_m
        here = ray_clearance(state.x_m, state.y_m, heading, np.zeros(1), clearance, others,
                             self._other_r)[0]
        clear = ray_clearance(state.x_m, state.y_m, heading, np.linspace(0.05, 0.5, 10),
                              clearance, others, self._other_r)
        # A robot already closer than ``need`` to something (two robots started side by
        # side, or met in a doorway) escapes along a heading that never brings it closer and
        # ends clear: otherwise no heading is ever clear and both robots wait for ever.
        return bool(np.all(clear >= min(need, here) - 1e-9) and clear[-1] >= need)

    def _start_recovery(
        self, state: UnicycleState, target: NDArray[np.float64], clearance: ClearanceField,
        others: NDArray[np.float64],
    ) -> None:
        self.recoveries += 1
        bearing = math.atan2(target[1] - state.y_m, target[0] - state.x_m)
        for k in (0, 1, -1, 2, -2, 3, -3, 4, -4, 5, -5, 6, -6, 7, -7, 8):
            h = _wrap(bearing + k * math.pi / 8)
            if self._clear_heading(state, h, clearance, others):
                self._escape_heading = h
                self._enter("rotate")
                return
        self._enter("backup")

    def command(
        self, state: UnicycleState, clearance: ClearanceField, others_xy: NDArray[np.float64]
    ) -> ControlCommand:
        """The next command (see the class docstring for the state machine)."""
        c = self.config
        others = np.asarray(others_xy, dtype=np.float64).reshape(-1, 2)
        if self._mode in ("idle", "arrived") or len(self._waypoints) == 0:
            self._anchor = None
            return self._brake(state, self._mode if len(self._waypoints) else "idle", False)
        target, goal_dist = self._target(state.x_m, state.y_m, clearance)
        if goal_dist <= self.goal_tolerance_m:
            self._mode = "arrived"
            return self._brake(state, "arrived", True)
        no_progress = self._watchdog(state)
        v_lo, v_hi, w_lo, w_hi = dynamic_window(state, c)
        if self._mode == "rotate":
            self._mode_steps += 1
            err = _wrap(self._escape_heading - state.theta_rad)
            if abs(err) > 0.15 and self._mode_steps <= self.rotate_steps:
                # Turn as fast as the window allows, slowing so as not to overshoot.
                w_des = math.copysign(min(c.max_yaw_rate_rps, abs(err) / c.dt_s), err)
                v = min(max(0.0, v_lo), v_hi)
                return ControlCommand(v, min(max(w_des, w_lo), w_hi), "rotate", False, False,
                                      self._index)
            self._enter("escape")
        if self._mode == "escape":
            self._mode_steps += 1
            h = self._escape_heading
            goal = (state.x_m + math.cos(h), state.y_m + math.sin(h))
            cmd = dwa_step(state, goal, clearance, c, others, others_radius_m=self._other_r)
            if cmd.stuck:
                self._enter("backup")
            elif self._mode_steps > self.escape_steps:
                self._enter("track")
            else:
                return ControlCommand(cmd.v_mps, cmd.omega_rps, "escape", False, False,
                                      self._index)
        if self._mode == "backup":
            self._mode_steps += 1
            behind = unicycle_step(state, -self.backup_speed_mps, 0.0, 0.5)
            clear_behind = float(clearance.at([[behind.x_m, behind.y_m]])[0])
            if len(others):
                d = np.hypot(others[:, 0] - behind.x_m, others[:, 1] - behind.y_m)
                clear_behind = min(clear_behind, float(d.min()) - self._other_r)
            if self._mode_steps > self.backup_steps or clear_behind < c.robot_radius_m:
                self._enter("track")
            else:
                # Backing up lies outside the forward window when min_speed_mps = 0; the
                # acceleration limit still bounds the change per step.
                v = max(-self.backup_speed_mps, min(state.v_mps, 0.0) - c.max_accel_mps2 * c.dt_s)
                return ControlCommand(min(v, v_hi), min(max(0.0, w_lo), w_hi), "backup", False,
                                      False, self._index)
        cap = turn_speed_cap(state, target, c.max_yaw_rate_rps) if self.turn_cap else None
        cmd = dwa_step(state, target, clearance, c, others, others_radius_m=self._other_r,
                       speed_cap_mps=cap)
        self._stuck_count = self._stuck_count + 1 if cmd.stuck else 0
        if self._stuck_count >= self.stuck_steps or no_progress:
            self._start_recovery(state, target, clearance, others)
            return ControlCommand(cmd.v_mps, cmd.omega_rps, self._mode, True, False, self._index)
        return ControlCommand(cmd.v_mps, cmd.omega_rps, "track", False, False, self._index)

    def _enter(self, mode: Mode) -> None:
        self._mode = mode
        self._mode_steps = 0
        self._stuck_count = 0
