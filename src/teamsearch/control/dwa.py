"""Dynamic Window Approach for a unicycle robot (Fox, Burgard and Thrun 1997).

One control step searches the velocity space ``(v, ω)`` restricted to the *dynamic window*

    V_d = {(v, ω) : v ∈ [v_c − v̇_b·Δt, v_c + v̇_a·Δt], ω ∈ [ω_c − ω̇·Δt, ω_c + ω̇·Δt]}

intersected with the velocity limits ``V_s`` and the *admissible* velocities ``V_a`` (those on
which the robot can stop before it meets an obstacle: ``v ≤ sqrt(2·dist(v, ω)·v̇_b)``). Every
sample is rolled out on its circular arc over ``predict_time_s`` and scored

    G(v, ω) = α·heading(v, ω) + β·dist(v, ω) + γ·velocity(v, ω) + δ·progress(v, ω),

each term scaled to ``[0, 1]``: ``heading = 1 − |Δθ|/π`` (angle between the final heading and
the bearing to the target point), ``dist = min(clearance, cap)/cap`` (clearance from the known
inflated map and the other robots as discs), ``velocity = v / v_max`` and
``progress = (d_0 − d_T) / (v_max·T)``, the distance gained on the target point.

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


@dataclass(frozen=True)
class ClearanceField:
    """Distance from each cell to the nearest obstacle, for fast clearance look-ups.

    ``distance_m[r, c] = (EDT(r, c) − √2)·res`` is a lower bound on the distance from ANY point
    of cell ``(r, c)`` to the nearest occupied cell or to the outside of the frame (the frame is
    the world's boundary), ``EDT`` being the Euclidean distance transform between cell centres,
    in cells: a point lies within half a diagonal of its centre, and so does the obstacle's
    nearest point of its own centre. Values are negative on and next to obstacles (occupied
    cells ``−√2·res``, their side neighbours ``(1 − √2)·res``), which lets the controller tell
    "moving away" from "moving in" when it starts too close. Points outside the frame: −inf.

    Attributes:
        frame: the grid.
        distance_m: float64 ``[row, col]`` clearance lower bound, metres.
    """

    frame: Frame
    distance_m: NDArray[np.float64]

    @classmethod
    def from_occupied(cls, frame: Frame, occupied: ArrayLike) -> ClearanceField:
        """Build from a boolean grid of obstacles (the KNOWN occupied cells, for DWA).

        >>> f = Frame(0.0, 0.0, 1.0, 5, 5)
        >>> occ = np.zeros((5, 5), bool); occ[2, 0] = True
        >>> ClearanceField.from_occupied(f, occ).distance_m[2].round(2).tolist()
        [-1.41, -0.41, 0.59, 0.59, -0.41]
        """
        occ = np.asarray(occupied, dtype=bool)
        if occ.shape != frame.shape:
            raise ValueError(f"occupied shape {occ.shape} != frame shape {frame.shape}")
        padded = np.zeros((frame.rows + 2, frame.cols + 2), dtype=bool)
        padded[1:-1, 1:-1] = ~occ
        edt = ndimage.distance_transform_edt(padded)[1:-1, 1:-1]
        dist = (np.asarray(edt, dtype=np.float64) - math.sqrt(2.0)) * frame.resolution_m
        dist.setflags(write=False)
        return cls(frame, dist)

    def at(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Clearance lower bound (m) at world points ``(N, 2)``; −inf outside the frame."""
        cells, inside = self.frame.world_to_cell_masked(xy)
        out = np.full(len(cells), -np.inf)
        out[inside] = self.distance_m[cells[inside, 0], cells[inside, 1]]
        return out


@dataclass(frozen=True)
class DWACommand:
    """The result of one DWA step.

    Attributes:
        v_mps: chosen forward speed, m/s.
        omega_rps: chosen yaw rate, rad/s.
        score: objective ``G`` of the chosen sample (``-inf`` if no sample was admissible).
        stuck: True when no admissible sample moves the robot (``|v|`` below 5 % of
            ``max_speed_mps``) or none is admissible at all; the controller then recovers.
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
    dist: NDArray[np.float64], ox: float, oy: float, res: float,
    others: NDArray[np.float64], other_r: float,
    radius: float, margin: float, cap: float, t_roll: float, step: float,
    v_max: float, wh: float, wc: float, wv: float, wp: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Score every ``(v, ω)`` pair; ``-inf`` marks an inadmissible one."""
    nv = vs.shape[0]
    nw = ws.shape[0]
    rows, cols = dist.shape
    n_t = max(1, math.ceil(t_roll / step - 1e-9))
    scores = np.empty((nv, nw))
    clear_out = np.empty((nv, nw))
    d0 = math.hypot(gx - x0, gy - y0)
    need_free = radius + margin
    # Clearance at the start: a robot already closer than it should be may still move as long
    # as it does not get any closer.
    c0 = -1e18
    r0 = math.floor((y0 - oy) / res)
    q0 = math.floor((x0 - ox) / res)
    if 0 <= r0 < rows and 0 <= q0 < cols:
        c0 = dist[r0, q0]
    for m in range(others.shape[0]):
        d = math.hypot(x0 - others[m, 0], y0 - others[m, 1]) - other_r
        if d < c0:
            c0 = d
    need = min(need_free, c0)
    for i in range(nv):
        v = vs[i]
        for j in range(nw):
            w = ws[j]
            min_clear = 1e18
            x = x0
            y = y0
            th = th0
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
                    th = th0 + w * t
                c = math.floor((x - ox) / res)
                r = math.floor((y - oy) / res)
                cl = -1e+18 if r < 0 or r >= rows or c < 0 or c >= cols else dist[r, c]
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
            bearing = math.atan2(gy - y, gx - x)
            dth = (bearing - th + math.pi) % (2.0 * math.pi) - math.pi
            heading = 1.0 - abs(dth) / math.pi
            clearance = min(max(min_clear - need_free, 0.0), cap) / cap
            speed = v / v_max
            d_t = math.hypot(gx - x, gy - y)
            progress = (d0 - d_t) / (v_max * t_roll)
            scores[i, j] = wh * heading + wc * clearance + wv * speed + wp * progress
    return scores, clear_out


def dwa_step(
    state: UnicycleState,
    goal_xy: Sequence[float] | NDArray[np.float64],
    clearance: ClearanceField,
    config: DWAConfig,
    others_xy: ArrayLike = (),
    *,
    others_radius_m: float | None = None,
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
    vs = np.linspace(v_lo, v_hi, c.v_samples)
    ws = np.linspace(w_lo, w_hi, c.omega_samples)
    if w_lo < 0.0 < w_hi:
        ws[np.argmin(np.abs(ws))] = 0.0
    if v_lo <= 0.0 <= v_hi:
        vs[np.argmin(np.abs(vs))] = 0.0
    others = np.asarray(others_xy, dtype=np.float64).reshape(-1, 2)
    other_r = c.robot_radius_m if others_radius_m is None else float(others_radius_m)
    f = clearance.frame
    g = np.asarray(goal_xy, dtype=np.float64).reshape(2)
    scores, clear = _rollout_scores(
        float(state.x_m), float(state.y_m), float(state.theta_rad), vs, ws,
        float(g[0]), float(g[1]), clearance.distance_m, f.origin_x_m, f.origin_y_m,
        f.resolution_m, others, other_r, c.robot_radius_m, c.safety_margin_m,
        c.clearance_cap_m, c.rollout_time_s, c.rollout_step_s, c.max_speed_mps,
        c.heading_weight, c.clearance_weight, c.speed_weight, c.progress_weight,
    )
    n = scores.size
    ok = np.isfinite(scores)
    n_ok = int(ok.sum())
    if n_ok == 0:
        i, j = np.unravel_index(int(np.argmax(clear)), clear.shape)
        # Brake: the admissible set is empty, so slow down as hard as the window allows.
        v = vs[0] if abs(vs[0]) < abs(vs[-1]) else vs[-1]
        return DWACommand(float(v), float(ws[j]), float("-inf"), True, 0, n)
    i, j = np.unravel_index(int(np.argmax(scores)), scores.shape)
    v = float(vs[i])
    moving = bool(np.any(ok & (np.abs(vs)[:, None] > 0.05 * c.max_speed_mps)))
    return DWACommand(v, float(ws[j]), float(scores[i, j]), not moving, n_ok, n)


# ---------------------------------------------------------------------------------- controller
Mode = Literal["track", "rotate", "backup", "arrived", "idle"]


@dataclass(frozen=True)
class ControlCommand:
    """What a :class:`Controller` tells the robot to do this step.

    Attributes:
        v_mps: forward speed, m/s.
        omega_rps: yaw rate, rad/s.
        mode: the controller's mode (``track``, ``rotate``, ``backup``, ``arrived``, ``idle``).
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
    """

    def set_path(self, waypoints_xy: NDArray[np.float64]) -> None:
        """Start following ``(N, 2)`` world waypoints (an empty array means stop)."""

    def command(
        self, state: UnicycleState, clearance: ClearanceField, others_xy: NDArray[np.float64]
    ) -> ControlCommand:
        """The next ``(v, ω)`` for ``state`` given the known obstacles and the other robots."""


class DWAController:
    """Waypoint follower over :func:`dwa_step`, with stuck detection and recovery.

    Tracking: the target point is the first waypoint farther than ``lookahead_m`` (waypoints
    passed within it are consumed); the last one is the goal, reached within ``goal_tolerance_m``.
    Recovery state machine, so the robot never freezes:

    ``track`` —(``stuck`` for ``stuck_steps`` steps, or no progress of ``min_progress_m`` in
    ``progress_window_steps``)→ ``rotate`` in place toward the bearing of the target point for at
    most ``rotate_steps`` —(still stuck)→ ``backup`` at ``backup_speed_mps`` for ``backup_steps``
    (if the space behind is clear) → ``track``, with ``replan=True`` raised on entering recovery.

    Args:
        config: DWA limits and weights of this robot.
        lookahead_m: distance of the tracked point ahead, m.
        goal_tolerance_m: distance at which the goal counts as reached, m.
        stuck_steps: consecutive stuck DWA steps that trigger recovery.
        rotate_steps: longest rotation in place, steps.
        backup_steps: length of a back-up manoeuvre, steps.
        backup_speed_mps: back-up speed (> 0; driven backwards), m/s.
        progress_window_steps: window over which progress toward the goal is checked.
        min_progress_m: progress below which the robot counts as stuck over the window.
    """

    def __init__(
        self,
        config: DWAConfig,
        *,
        lookahead_m: float = 0.6,
        goal_tolerance_m: float = 0.3,
        stuck_steps: int = 10,
        rotate_steps: int = 30,
        backup_steps: int = 10,
        backup_speed_mps: float = 0.15,
        progress_window_steps: int = 60,
        min_progress_m: float = 0.2,
    ) -> None:
        if lookahead_m <= 0 or goal_tolerance_m <= 0 or backup_speed_mps <= 0:
            raise ValueError("lookahead_m, goal_tolerance_m and backup_speed_mps must be > 0")
        if min(stuck_steps, rotate_steps, backup_steps, progress_window_steps) < 1:
            raise ValueError("step counts must be >= 1")
        self.config = config
        self.lookahead_m = float(lookahead_m)
        self.goal_tolerance_m = float(goal_tolerance_m)
        self.stuck_steps = int(stuck_steps)
        self.rotate_steps = int(rotate_steps)
        self.backup_steps = int(backup_steps)
        self.backup_speed_mps = float(backup_speed_mps)
        self.progress_window_steps = int(progress_window_steps)
        self.min_progress_m = float(min_progress_m)
        self._waypoints = np.zeros((0, 2))
        self._index = 0
        self._mode: Mode = "idle"
        self._stuck_count = 0
        self._mode_steps = 0
        self._best_dist = math.inf
        self._since_progress = 0
        self.recoveries = 0
        """Number of recovery manoeuvres started since construction."""

    @property
    def mode(self) -> Mode:
        """The current mode."""
        return self._mode

    @property
    def waypoints_xy(self) -> NDArray[np.float64]:
        """The path being followed, ``(N, 2)``."""
        return self._waypoints

    @property
    def remaining_waypoints_xy(self) -> NDArray[np.float64]:
        """The waypoints not yet consumed, ``(M, 2)`` (empty when idle or arrived)."""
        if self._mode in ("idle", "arrived"):
            return self._waypoints[:0]
        return self._waypoints[self._index :]

    def set_path(self, waypoints_xy: NDArray[np.float64]) -> None:
        """Follow a new path; resets tracking and the recovery state."""
        wp = np.asarray(waypoints_xy, dtype=np.float64).reshape(-1, 2).copy()
        wp.setflags(write=False)
        self._waypoints = wp
        self._index = 0
        self._mode = "track" if len(wp) else "idle"
        self._stuck_count = 0
        self._mode_steps = 0
        self._best_dist = math.inf
        self._since_progress = 0

    def _target(self, x: float, y: float) -> tuple[NDArray[np.float64], float]:
        wp = self._waypoints
        d = np.hypot(wp[self._index :, 0] - x, wp[self._index :, 1] - y)
        far = np.nonzero(d > self.lookahead_m)[0]
        # Consume waypoints inside the lookahead circle, never go back along the path.
        self._index = min(self._index + (int(far[0]) if len(far) else len(d) - 1), len(wp) - 1)
        goal = wp[-1]
        return wp[self._index], float(math.hypot(goal[0] - x, goal[1] - y))

    def _brake(self, state: UnicycleState, mode: Mode, replan: bool) -> ControlCommand:
        v_lo, v_hi, w_lo, w_hi = dynamic_window(state, self.config)
        v = min(max(0.0, v_lo), v_hi)
        w = min(max(0.0, w_lo), w_hi)
        arrived = mode == "arrived"
        return ControlCommand(v, w, mode, replan, arrived, self._index)

    def command(
        self, state: UnicycleState, clearance: ClearanceField, others_xy: NDArray[np.float64]
    ) -> ControlCommand:
        """The next command (see the class docstring for the state machine)."""
        c = self.config
        if self._mode in ("idle", "arrived") or len(self._waypoints) == 0:
            return self._brake(state, self._mode if len(self._waypoints) else "idle", False)
        target, goal_dist = self._target(state.x_m, state.y_m)
        if goal_dist <= self.goal_tolerance_m:
            self._mode = "arrived"
            return self._brake(state, "arrived", True)
        # Progress watchdog: a robot circling without getting closer also counts as stuck.
        if goal_dist < self._best_dist - self.min_progress_m:
            self._best_dist = goal_dist
            self._since_progress = 0
        else:
            self._since_progress += 1
        v_lo, v_hi, w_lo, w_hi = dynamic_window(state, c)
        if self._mode == "rotate":
            self._mode_steps += 1
            bearing = math.atan2(target[1] - state.y_m, target[0] - state.x_m)
            err = _wrap(bearing - state.theta_rad)
            probe = dwa_step(state, target, clearance, c, others_xy)
            if (abs(err) < 0.2 and not probe.stuck) or self._mode_steps > self.rotate_steps:
                if probe.stuck:
                    self._enter("backup")
                    return self.command(state, clearance, others_xy)
                self._enter("track")
                return ControlCommand(probe.v_mps, probe.omega_rps, "track", False, False,
                                      self._index)
            w_des = math.copysign(c.max_yaw_rate_rps, err) if abs(err) > 1e-3 else 0.0
            v = min(max(0.0, v_lo), v_hi)
            return ControlCommand(v, min(max(w_des, w_lo), w_hi), "rotate", False, False,
                                  self._index)
        if self._mode == "backup":
            self._mode_steps += 1
            behind = unicycle_step(state, -self.backup_speed_mps, 0.0, 0.5)
            clear_behind = float(clearance.at([[behind.x_m, behind.y_m]])[0])
            others = np.asarray(others_xy, dtype=np.float64).reshape(-1, 2)
            if len(others):
                d = np.hypot(others[:, 0] - behind.x_m, others[:, 1] - behind.y_m)
                clear_behind = min(clear_behind, float(d.min()) - c.robot_radius_m)
            if self._mode_steps > self.backup_steps or clear_behind < c.robot_radius_m:
                self._enter("track")
                self._stuck_count = 0
            else:
                v = min(max(-self.backup_speed_mps, v_lo - c.max_accel_mps2 * c.dt_s), v_hi)
                # Backing up is outside the forward window when min_speed_mps = 0; the
                # accelerations still bound the change per step.
                v = max(v, state.v_mps - c.max_accel_mps2 * c.dt_s)
                return ControlCommand(v, min(max(0.0, w_lo), w_hi), "backup", False, False,
                                      self._index)
        cmd = dwa_step(state, target, clearance, c, others_xy)
        self._stuck_count = self._stuck_count + 1 if cmd.stuck else 0
        if self._stuck_count >= self.stuck_steps or (
            self._since_progress >= self.progress_window_steps
        ):
            self.recoveries += 1
            self._since_progress = 0
            self._best_dist = goal_dist
            self._enter("rotate")
            return ControlCommand(cmd.v_mps, cmd.omega_rps, "rotate", True, False, self._index)
        return ControlCommand(cmd.v_mps, cmd.omega_rps, "track", False, False, self._index)

    def _enter(self, mode: Mode) -> None:
        self._mode = mode
        self._mode_steps = 0
        self._stuck_count = 0
