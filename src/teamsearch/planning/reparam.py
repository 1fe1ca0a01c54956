"""Re-parameterisation of a path by a robot's capability ("speed and coverage").

Candidate paths have different lengths, so the planner compares them over the same time horizon
h: the robot covers v·h metres, and it samples the path every ds = v·Δt metres, where it will
take a look with its own field of view (Kim, Gupta & Sentis, Sec. "Path Selection": for |s| = 10
and ds = 2, five points). The start point is EXCLUDED (what the robot sees from where it stands is
already in the map); the samples are at arc lengths ds, 2·ds, … ≤ min(|s|, v·h), and when the
path ends inside the horizon its end point is added if it is not already the last sample, so that
every candidate looks at its goal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ReparameterizedPath",
    "densify",
    "path_length_m",
    "reparameterize",
    "reparameterize_for",
]


@dataclass(frozen=True)
class ReparameterizedPath:
    """Samples of a path for one robot.

    Attributes:
        samples_xy: ``(K, 2)`` world points, metres (read-only).
        fov_half_width_m: the robot's field-of-view half-width attached to every sample.
        ds_m: sample spacing v·Δt, metres.
    """

    samples_xy: NDArray[np.float64]
    fov_half_width_m: float
    ds_m: float


def path_length_m(path_xy: ArrayLike) -> float:
    """Σ ‖p_{i+1} − p_i‖ of a polyline, metres.

    >>> path_length_m([[0, 0], [3, 4], [3, 5]])
    6.0
    """
    p = np.asarray(path_xy, dtype=np.float64).reshape(-1, 2)
    return float(np.hypot(*np.diff(p, axis=0).T).sum()) if len(p) > 1 else 0.0


def densify(path_xy: ArrayLike, step_m: float) -> NDArray[np.float64]:
    """The polyline's vertices plus points every ≤ ``step_m`` metres along each segment.

    Used to check which cells a path crosses (e.g. ``frame.world_to_cell(densify(p, res/4))``).

    >>> densify([[0.0, 0.0], [1.0, 0.0]], 0.5).tolist()
    [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]]
    """
    if not (math.isfinite(step_m) and step_m > 0):
        raise ValueError(f"step_m must be finite and > 0, got {step_m!r}")
    p = np.asarray(path_xy, dtype=np.float64).reshape(-1, 2)
    if len(p) < 2:
        return p.copy()
    seg = np.hypot(*np.diff(p, axis=0).T)
    n = np.maximum(1, np.ceil(seg / step_m).astype(np.int64))
    idx = np.repeat(np.arange(len(seg)), n)
    t = (np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
    pts = p[idx] + t[:, None] * (p[idx + 1] - p[idx])
    return np.concatenate([pts, p[-1:]])


def reparameterize(
    path_xy: ArrayLike, speed_mps: float, sample_dt_s: float, horizon_s: float
) -> NDArray[np.float64]:
    """Points every ds = v·Δt metres along a polyline, up to v·h metres (start excluded).

    Args:
        path_xy: ``(N, 2)`` world polyline, metres; row 0 is the robot.
        speed_mps: the robot's speed v, m/s (> 0).
        sample_dt_s: Δt, seconds (> 0).
        horizon_s: h, seconds (> 0).

    Returns:
        ``(K, 2)`` samples with K = ⌊min(|s|, v·h)/ds⌋ (+1 for the end point when the path ends
        inside the horizon off the sample grid).

    >>> reparameterize([[0.0, 0.0], [10.0, 0.0]], 2.0, 1.0, 10.0)[:, 0].tolist()
    [2.0, 4.0, 6.0, 8.0, 10.0]
    >>> reparameterize([[0.0, 0.0], [10.0, 0.0]], 1.0, 3.0, 5.0)[:, 0].tolist()
    [3.0]
    """
    for name, v in (("speed_mps", speed_mps), ("sample_dt_s", sample_dt_s),
                    ("horizon_s", horizon_s)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be finite and > 0, got {v!r}")
    p = np.asarray(path_xy, dtype=np.float64).reshape(-1, 2)
    if len(p) < 2:
        return np.zeros((0, 2))
    seg = np.hypot(*np.diff(p, axis=0).T)
    arc = np.concatenate(([0.0], np.cumsum(seg)))
    total = float(arc[-1])
    ds = speed_mps * sample_dt_s
    reach = min(total, speed_mps * horizon_s)
    # small tolerance so that |s| = 10, ds = 2 gives exactly five points
    k = math.floor(reach / ds + 1e-9)
    s = ds * np.arange(1, k + 1, dtype=np.float64)
    if total <= speed_mps * horizon_s + 1e-9 and total > 0 and (k == 0 or total - s[-1] > 1e-9):
        s = np.append(s, total)
    if s.size == 0:
        return np.zeros((0, 2))
    x = np.interp(s, arc, p[:, 0])
    y = np.interp(s, arc, p[:, 1])
    return np.stack([x, y], axis=1)


def reparameterize_for(
    path_xy: ArrayLike,
    speed_mps: float,
    fov_half_width_m: float,
    sample_dt_s: float,
    horizon_s: float,
) -> ReparameterizedPath:
    """:func:`reparameterize` with the robot's field of view attached."""
    s = reparameterize(path_xy, speed_mps, sample_dt_s, horizon_s)
    s.setflags(write=False)
    return ReparameterizedPath(s, float(fov_half_width_m), speed_mps * sample_dt_s)
