"""How long a bench or an episode will take, before it runs: the expected simulated time of
an episode and a rough wall-time model per robot and per cell (``run`` and ``bench`` print it,
and the bench hands the longest episodes to its workers first)."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["WALL_S_PER_EPISODE", "WALL_S_PER_SIM_S_PER_CELL", "WALL_S_PER_SIM_S_PER_ROBOT",
           "estimate_episode_wall_s", "expected_sim_s", "format_duration"]

WALL_S_PER_SIM_S_PER_ROBOT: float = 0.01
"""The episode cost that grows with the team: sensing, fusion and planning per robot, wall
seconds per simulated second per robot (2 shared cores, AMD EPYC; see
:func:`estimate_episode_wall_s`)."""
WALL_S_PER_SIM_S_PER_CELL: float = 0.8e-6
"""The episode cost that grows with the map: belief prediction, entropy and coverage over
every cell, wall seconds per simulated second per cell (same machine)."""
WALL_S_PER_EPISODE: float = 0.2
"""Set-up of one episode (placement, reachable region, first plan), wall seconds."""
_EXPECTED_FIND_BOUNDS: float = 3.0
"""A one-time search is expected to end near this many find bounds (the bench's measured find
efficiency is about 0.3–0.5), a coverage run near this many ``T_lb``."""


def expected_sim_s(spec: Any) -> float:
    """The simulated seconds an episode of ``spec`` is expected to last: its time limit for a
    continuous search; for a one-time (coverage) search, :data:`_EXPECTED_FIND_BOUNDS` times
    the find bound ½ · A / Σ 2 a_i v_i (``T_lb`` = 0.95 · A / Σ 2 a_i v_i), capped by the limit
    (A: the map's free area)."""
    frame = spec.true_map.frame
    area_m2 = float(np.count_nonzero(spec.true_map.free_mask)) * frame.resolution_m ** 2
    sweep = sum(2.0 * a.fov_half_width_m * a.max_speed_mps for a in spec.agents)
    if spec.mode == "continuous" or sweep <= 0:
        return float(spec.max_time_s)
    bound = (0.95 if spec.mode == "coverage" else 0.5) * area_m2 / sweep
    return float(min(spec.max_time_s, _EXPECTED_FIND_BOUNDS * bound))


def estimate_episode_wall_s(spec: Any, *, sim_s: float | None = None) -> float:
    """A rough wall time of one episode of ``spec`` on one core, seconds: set-up plus
    ``sim_s`` (default :func:`expected_sim_s`) times a cost per simulated second that grows
    with the team and with the map's cells (the constants above, fitted on the demo, a 512 ×
    512 Moving AI map and a HouseExpo render at 0.01 m; right within about a factor 2).

    >>> from teamsearch.sim import get_scenario
    >>> s = get_scenario("demo-3r-v1")
    >>> 0.2 < estimate_episode_wall_s(s, sim_s=60.0) < 5.0
    True
    """
    sim = expected_sim_s(spec) if sim_s is None else float(sim_s)
    rows, cols = spec.true_map.frame.shape
    per_sim_s = (WALL_S_PER_SIM_S_PER_ROBOT * len(spec.agents)
                 + WALL_S_PER_SIM_S_PER_CELL * rows * cols)
    return float(WALL_S_PER_EPISODE + sim * per_sim_s)


def format_duration(seconds: float) -> str:
    """``42 s``, ``3.5 min``, ``2.1 h``: a duration for a person.

    >>> format_duration(42.0), format_duration(210.0), format_duration(7600.0)
    ('42 s', '3.5 min', '2.1 h')
    """
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 90 * 60:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"
