"""The figures of ``teamsearch evaluate``: the same ``trajectories.png`` and ``curves.png`` as
``teamsearch run`` (drawn by :mod:`teamsearch.viz.episode_plots`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from teamsearch.maps.grid import OccupancyMap
from teamsearch.record.evaluate import Evaluation
from teamsearch.sim.metrics import EpisodeResult, History, Snapshot

if TYPE_CHECKING:
    from teamsearch.sim.config import ScenarioSpec

__all__ = ["plot_evaluation"]


@dataclass(frozen=True)
class _World:
    """What the trajectory plot reads of a scenario: its true map."""

    true_map: OccupancyMap


def _as_result(ev: Evaluation) -> EpisodeResult:
    s: dict[str, Any] = ev.summary
    names = tuple(ev.tracks)
    n = max((len(p) for p in ev.tracks.values()), default=0)
    poses = np.zeros((n, len(names), 3))
    for i, name in enumerate(names):  # robots with fewer poses hold their last one
        p = ev.tracks[name]
        if len(p):
            poses[:, i] = np.concatenate([p, np.repeat(p[-1:], n - len(p), axis=0)])
    target = np.zeros((0, 2)) if ev.target_xy is None else np.array([ev.target_xy])
    snaps = () if ev.known is None else (Snapshot(float(s["sim_time_s"]), ev.known,
                                                  np.zeros(ev.known.shape, np.float32)),)
    history = History(names, np.arange(n, dtype=np.float64), poses, target,
                      np.zeros(n, dtype=bool), (), snaps, (0.0,) * len(names))
    return EpisodeResult(
        scenario=s["scenario"] or s["evaluate"]["bag"], planner=s["planner"] or "bag",
        seed=int(s["seed"] or 0), mode=s["mode"] or "one-time", found=bool(s["found"]),
        time_to_find_s=s["time_to_find_s"], time_to_95_coverage_s=s["time_to_95_coverage_s"],
        coverage_efficiency=s["coverage_efficiency"], t_lb_s=s["t_lb_s"],
        final_coverage=s["final_coverage"], collisions=0, robot_contacts=0, false_alarms=0,
        detections=int(s["detections"]), fraction_in_view=0.0,
        mean_time_between_detections_s=None, sim_time_s=float(s["sim_time_s"]), steps=n,
        end_reason=s["end_reason"], plan_ms=np.zeros(0), replans=0, recoveries=0, wall_s=0.0,
        path_length_m=s["path_length_m"], entropy_curve=np.array(s["entropy_curve"]),
        coverage_curve=np.array(s["coverage_curve"]), config={}, history=history)


def plot_evaluation(ev: Evaluation, out_dir: Path) -> list[Path]:
    """Write ``trajectories.png`` and ``curves.png`` into ``out_dir``; returns their paths."""
    from teamsearch.viz.episode_plots import plot_curves, plot_trajectories

    world = cast("ScenarioSpec", _World(ev.reference_map))
    return [plot_trajectories(world, _as_result(ev), out_dir / "trajectories.png"),
            plot_curves(ev.summary, out_dir / "curves.png")]
