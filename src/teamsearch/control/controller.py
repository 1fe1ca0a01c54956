"""The path-following controllers' contract and the DWA state machine.

:class:`Controller` is the protocol the simulator drives (``set_path`` / ``command``);
:class:`DWAController` follows a path of waypoints with :func:`~teamsearch.control.dwa.dwa_step`
and recovers when the robot is stuck; :func:`lookahead_index` and :func:`projection_tracking`
pick the tracked point on a path (the pure-pursuit follower uses them too).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from teamsearch.control.clearance import ClearanceField, ray_clearance
from teamsearch.control.dwa import DWAConfig, dwa_step, dynamic_window, turn_speed_cap
from teamsearch.control.unicycle import UnicycleState, _wrap, unicycle_step

__all__ = [
    "ControlCommand",
    "Controller",
    "DWAController",
    "Mode",
    "lookahead_index",
    "projection_tracking",
]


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
    still ahead, checked against newly seen obstacles to trigger a replan), ``remaining_m``
    (the path length left: the next plan is asked for before the goal, see
    ``ControlSpec.replan_ahead_s``), ``mode`` and ``recoveries`` (reported in the metrics),
    and ``predict_others``: when true, :meth:`command` also takes the keyword
    ``others_velocity``, the other robots' ``(M, 2)`` velocities.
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

    @property
    def remaining_m(self) -> float:
        """Arc length of the path left from the robot's projection on it, m (0 when idle or
        arrived): the driver asks for the next plan before this reaches 0, so the robot
        never stops at a goal."""
        rest = self.remaining_waypoints_xy
        if len(rest) < 2:
            return 0.0
        return float(np.hypot(*np.diff(rest, axis=0).T).sum())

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
        need = min(self.config.robot_radius_m,
                   float(clearance.at([[x, y]])[0])) - 1e-9
        target = clearance.farthest_in_sight(wp, proj, target, x, y, need)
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

    @property
    def predict_others(self) -> bool:
        """Whether :meth:`command` uses the other robots' velocities
        (:attr:`DWAConfig.predict_others`)."""
        return self.config.predict_others

    def command(
        self, state: UnicycleState, clearance: ClearanceField, others_xy: NDArray[np.float64],
        *, others_velocity: NDArray[np.float64] | None = None,
    ) -> ControlCommand:
        """The next command (see the class docstring for the state machine); the other
        robots' velocities ``others_velocity`` are used with ``predict_others``."""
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
            cmd = dwa_step(state, goal, clearance, c, others, others_radius_m=self._other_r,
                           others_velocity=others_velocity)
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
                       speed_cap_mps=cap, others_velocity=others_velocity)
        self._stuck_count = self._stuck_count + 1 if cmd.stuck else 0
        if self._stuck_count >= self.stuck_steps or no_progress:
            self._start_recovery(state, target, clearance, others)
            return ControlCommand(cmd.v_mps, cmd.omega_rps, self._mode, True, False, self._index)
        return ControlCommand(cmd.v_mps, cmd.omega_rps, "track", False, False, self._index)

    def _enter(self, mode: Mode) -> None:
        self._mode = mode
        self._mode_steps = 0
        self._stuck_count = 0
