"""Pure pursuit path tracking (Coulter 1992), a second :class:`~teamsearch.control.Controller`.

The robot steers on the circle through its position and the look-ahead point ``L`` metres
along the path: with ``α`` the bearing of that point relative to the heading, the curvature is
``κ = 2 sin α / L`` and the command ``ω = v κ``. The speed is the top speed, slowed on tight
curves (``v = v_max / (1 + k_κ |κ|)``) and near the goal, and both are clamped to the dynamic
window (accelerations), so it respects the same limits as the DWA. It does not plan around
obstacles: it stops (and asks for a new plan) when the straight stretch ahead is not clear by
the robot radius. Simpler and smoother than the DWA on clean paths; the DWA is the default.

Reference: R. C. Coulter, "Implementation of the Pure Pursuit Path Tracking Algorithm",
CMU-RI-TR-92-01, 1992.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from teamsearch.control.clearance import ClearanceField, ray_clearance
from teamsearch.control.controller import ControlCommand, Mode, _densify, lookahead_index
from teamsearch.control.dwa import DWAConfig, dynamic_window
from teamsearch.control.unicycle import UnicycleState, _wrap

__all__ = ["PurePursuitController"]


class PurePursuitController:
    """Follow a path by pure pursuit within the robot's limits.

    Args:
        config: the robot's limits (the DWA weights are unused).
        lookahead_m: ``L``, metres (> 0).
        goal_tolerance_m: distance at which the goal counts as reached, m.
        curvature_gain: ``k_κ``, how much curvature slows the robot (≥ 0), m.

    >>> from teamsearch.geometry import Frame
    >>> f = Frame(0.0, 0.0, 0.1, 40, 60)
    >>> field = ClearanceField.from_occupied(f, np.zeros(f.shape, bool))
    >>> pp = PurePursuitController(DWAConfig())
    >>> pp.set_path(np.array([[1.0, 2.0], [5.0, 2.0]]))
    >>> s = UnicycleState(1.0, 2.0, 0.0)
    >>> from teamsearch.control.unicycle import unicycle_step
    >>> for _ in range(80):
    ...     cmd = pp.command(s, field, np.zeros((0, 2)))
    ...     s = unicycle_step(s, cmd.v_mps, cmd.omega_rps, 0.1)
    >>> cmd.arrived, round(s.x_m, 1) >= 4.7
    (True, True)
    """

    def __init__(
        self,
        config: DWAConfig,
        *,
        lookahead_m: float = 0.8,
        goal_tolerance_m: float = 0.3,
        curvature_gain: float = 0.5,
    ) -> None:
        if lookahead_m <= 0 or goal_tolerance_m <= 0 or curvature_gain < 0:
            raise ValueError("lookahead_m and goal_tolerance_m must be > 0, curvature_gain >= 0")
        self.config = config
        self.lookahead_m = float(lookahead_m)
        self.goal_tolerance_m = float(goal_tolerance_m)
        self.curvature_gain = float(curvature_gain)
        self._path = np.zeros((0, 2))
        self._index = 0
        self._arrived = False

    @property
    def remaining_waypoints_xy(self) -> NDArray[np.float64]:
        """The path still ahead, ``(M, 2)``."""
        return self._path[:0] if self._arrived else self._path[self._index :]

    def set_path(self, waypoints_xy: NDArray[np.float64]) -> None:
        """Follow ``(N, 2)`` world waypoints (empty: stop)."""
        self._path = _densify(np.asarray(waypoints_xy, dtype=np.float64).reshape(-1, 2),
                              0.25 * self.lookahead_m)
        self._index = 0
        self._arrived = False

    def _stop(self, state: UnicycleState, replan: bool, arrived: bool) -> ControlCommand:
        v_lo, v_hi, w_lo, w_hi = dynamic_window(state, self.config)
        mode: Mode = "arrived" if arrived else ("idle" if not len(self._path) else "track")
        return ControlCommand(min(max(0.0, v_lo), v_hi), min(max(0.0, w_lo), w_hi), mode,
                              replan, arrived, self._index)

    def command(
        self, state: UnicycleState, clearance: ClearanceField, others_xy: NDArray[np.float64]
    ) -> ControlCommand:
        """The pure pursuit command, clamped to the dynamic window."""
        c = self.config
        if self._arrived or not len(self._path):
            return self._stop(state, False, self._arrived)
        p = self._path
        self._index = lookahead_index(p, self._index, state.x_m, state.y_m, self.lookahead_m)
        goal_dist = math.hypot(p[-1, 0] - state.x_m, p[-1, 1] - state.y_m)
        if goal_dist <= self.goal_tolerance_m:
            self._arrived = True
            return self._stop(state, True, True)
        tx, ty = p[self._index]
        alpha = _wrap(math.atan2(ty - state.y_m, tx - state.x_m) - state.theta_rad)
        kappa = 2.0 * math.sin(alpha) / max(math.hypot(tx - state.x_m, ty - state.y_m), 1e-6)
        v = c.max_speed_mps / (1.0 + self.curvature_gain * abs(kappa))
        v = min(v, math.sqrt(2.0 * c.max_accel_mps2 * goal_dist))  # brake for the goal
        if abs(alpha) > 0.5 * math.pi:
            v = 0.0  # target behind: turn in place
        # Safety stop: the straight stretch ahead (braking distance + radius) must be clear.
        reach = v * v / (2.0 * c.max_accel_mps2) + c.robot_radius_m + 0.1
        clear = ray_clearance(state.x_m, state.y_m, state.theta_rad, np.linspace(0.05, reach, 8),
                              clearance, others_xy, c.robot_radius_m)
        blocked = bool(np.any(clear < c.robot_radius_m)) and v > 0.0
        if blocked:
            v = 0.0
        w = v * kappa if v > 0.0 else math.copysign(c.max_yaw_rate_rps, alpha)
        v_lo, v_hi, w_lo, w_hi = dynamic_window(state, c)
        return ControlCommand(min(max(v, v_lo), v_hi), min(max(w, w_lo), w_hi), "track",
                              blocked, False, self._index)
