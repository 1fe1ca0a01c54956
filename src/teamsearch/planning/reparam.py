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

import numba as nb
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
    p = np.ascontiguousarray(np.asarray(path_xy, dtype=np.float64).reshape(-1, 2))
    out = np.empty((max_samples(p, speed_mps * sample_dt_s, speed_mps * horizon_s), 2))
    k = sample_polyline(p, speed_mps * sample_dt_s, speed_mps * horizon_s, out)
    return out[:k].copy()


@nb.njit(cache=True)
def max_samples(p: NDArray[np.float64], ds_m: float, reach_m: float) -> int:
    """Upper bound on the samples :func:`sample_polyline` writes for this path."""
    return 0 if p.shape[0] < 2 else int(np.floor(reach_m / ds_m + 1e-9)) + 1


@nb.njit(cache=True)
def sample_polyline(
    p: NDArray[np.float64], ds_m: float, reach_m: float, out: NDArray[np.float64]
) -> int:
    """Write the samples of polyline ``p`` into ``out`` and return their number.

    Samples at arc length ds, 2·ds, … ≤ min(|s|, reach); plus the end point when
    |s| ≤ reach and it is off the sample grid (tolerance 1e-9 m, so |s| = 10, ds = 2 gives five
    points). Zero-length segments are skipped.
    """
    n = p.shape[0]
    if n < 2:
        return 0
    total = 0.0
    for i in range(n - 1):
        total += np.hypot(p[i + 1, 0] - p[i, 0], p[i + 1, 1] - p[i, 1])
    lim = min(total, reach_m)
    k = int(np.floor(lim / ds_m + 1e-9))
    add_end = total > 0 and total <= reach_m + 1e-9 and (k == 0 or total - k * ds_m > 1e-9)
    m = k + (1 if add_end else 0)
    i = 0
    arc0 = 0.0
    seg = np.hypot(p[1, 0] - p[0, 0], p[1, 1] - p[0, 1])
    for j in range(m):
        s = (j + 1) * ds_m if j < k else total
        while (arc0 + seg < s or seg == 0.0) and i < n - 2:
            arc0 += seg
            i += 1
            seg = np.hypot(p[i + 1, 0] - p[i, 0], p[i + 1, 1] - p[i, 1])
        t = 0.0 if seg == 0.0 else min(1.0, max(0.0, (s - arc0) / seg))
        out[j, 0] = p[i, 0] + t * (p[i + 1, 0] - p[i, 0])
        out[j, 1] = p[i, 1] + t * (p[i + 1, 1] - p[i, 1])
    return m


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
