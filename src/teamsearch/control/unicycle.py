"""Unicycle kinematics: the robot's pose and velocity and their exact integration.

``ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω`` at constant ``(v, ω)`` over a step (:func:`unicycle_step`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["UnicycleState", "unicycle_step"]

_OMEGA_EPS = 1e-9
_OMEGA_CHORD = 1e-3  # below it, the chord form of the arc (no cancellation)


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
    elif abs(omega_rps) < _OMEGA_CHORD:
        # the same arc as its chord, 2·(v/ω)·sin(ωΔt/2) along θ + ωΔt/2: the difference of
        # sines below loses ~v/ω·1e-16 m to cancellation, 1e-7 m at ω = 1e-9
        half = 0.5 * omega_rps * dt_s
        chord = 2.0 * v_mps * math.sin(half) / omega_rps
        x = state.x_m + chord * math.cos(th + half)
        y = state.y_m + chord * math.sin(th + half)
    else:
        r = v_mps / omega_rps
        x = state.x_m + r * (math.sin(th + omega_rps * dt_s) - math.sin(th))
        y = state.y_m - r * (math.cos(th + omega_rps * dt_s) - math.cos(th))
    return UnicycleState(x, y, _wrap(th + omega_rps * dt_s), float(v_mps), float(omega_rps))
