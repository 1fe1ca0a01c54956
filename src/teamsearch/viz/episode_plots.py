"""Figures of one episode: the robots' trajectories on the map, entropy and coverage over time.

The trajectory figure follows the paper's (Kim, Gupta & Sentis, Fig. "n-agent search"): the
world, each robot's path in its own colour (:func:`~teamsearch.viz.palette.robot_color` by
rank), a ○ at its start and a × at its end, and the target. Cells still unknown to the team at
the end are shaded, so the figure also shows what the search covered.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from numpy.typing import NDArray

from teamsearch.maps.grid import OccupancyMap
from teamsearch.sim.metrics import EpisodeResult
from teamsearch.sim.specs import ScenarioSpec
from teamsearch.viz._io import new_figure, save_figure
from teamsearch.viz.palette import TARGET_COLOR, robot_color

UNSEEN_RGB = (0.84, 0.86, 0.90)
"""Colour of cells the team has not observed."""
FREE_RGB = (1.0, 1.0, 1.0)
OCCUPIED_RGB = (0.15, 0.15, 0.15)


def map_rgb(true_map: OccupancyMap, known: NDArray[np.int8] | None = None) -> NDArray[np.float64]:
    """``(rows, cols, 3)`` image: obstacles dark, free white, cells unknown to the team grey.

    Args:
        true_map: the true world.
        known: the team's map (-1 unknown, 0 free, 100 occupied) on the same frame, or
            ``None`` to draw the true world only.

    >>> from teamsearch.geometry import Frame
    >>> m = OccupancyMap(Frame(0, 0, 1.0, 1, 3), np.array([[0, 100, 0]], np.int8))
    >>> map_rgb(m, np.array([[0, 100, -1]], np.int8))[0, :, 0].round(2).tolist()
    [1.0, 0.15, 0.84]
    """
    img = np.empty((*true_map.shape, 3), dtype=np.float64)
    img[:] = FREE_RGB
    if known is not None:
        img[np.asarray(known) < 0] = UNSEEN_RGB
    img[true_map.occupied_mask] = OCCUPIED_RGB
    return img


def _history(result: EpisodeResult) -> Any:
    if result.history is None:
        raise ValueError("the episode was run without record_history=True")
    return result.history


def _path_start(ax: Any, xy: NDArray[np.float64], color: str, size: float, width: float) -> None:
    ax.plot(
        *xy,
        marker="o",
        markersize=size,
        markerfacecolor="none",
        markeredgecolor=color,
        markeredgewidth=width,
    )


def plot_trajectories(spec: ScenarioSpec, result: EpisodeResult, path: Path) -> Path:
    """The map with every robot's path, start (○) and end (×) marks, and the target.

    Args:
        spec: the scenario (true map, robots).
        result: an episode run with ``record_history=True``.
        path: the PNG to write (atomically).

    Returns:
        ``path``.

    Raises:
        ValueError: the result has no history.
    """
    hist = _history(result)
    frame = spec.true_map.frame
    known = hist.snapshots[-1].known if hist.snapshots else None
    aspect = frame.height_m / frame.width_m
    fig = new_figure(7.4, max(3.5, min(9.0, 5.6 * aspect + 1.0)))
    ax = fig.add_subplot()
    ax.imshow(
        map_rgb(spec.true_map, known), origin="lower", extent=frame.extent, interpolation="nearest"
    )
    handles: list[Any] = []
    for i, name in enumerate(hist.agents):
        xy = hist.poses[:, i, :2]
        color = robot_color(i)
        ax.plot(xy[:, 0], xy[:, 1], color=color, linewidth=1.8)
        _path_start(ax, xy[0], color, 9.0, 2.0)
        ax.plot(*xy[-1], marker="x", markersize=9, color=color, markeredgewidth=2.5)
        length = result.path_length_m.get(name)
        label = f"{name} ({length:.1f} m)" if length is not None else name
        handles.append(Line2D([], [], color=color, linewidth=1.8, label=label))
    txy = hist.target_xy
    moving = bool(len(txy) and np.ptp(txy, axis=0).max() > 1e-6)
    if moving:
        ax.plot(txy[:, 0], txy[:, 1], color=TARGET_COLOR, linestyle="--", linewidth=1.0)
        _path_start(ax, txy[0], TARGET_COLOR, 7.0, 1.5)
    if len(txy):
        ax.plot(
            *txy[-1],
            marker="*",
            markersize=16,
            color=TARGET_COLOR,
            markeredgecolor="black",
            markeredgewidth=0.6,
        )
    handles += [
        Line2D(
            [],
            [],
            marker="o",
            markerfacecolor="none",
            markeredgecolor="0.2",
            linestyle="none",
            label="start",
        ),
        Line2D([], [], marker="x", color="0.2", linestyle="none", label="end"),
        Line2D(
            [],
            [],
            marker="*",
            color=TARGET_COLOR,
            markeredgecolor="black",
            linestyle="none",
            markersize=12,
            label="target (at the end)",
        ),
        Patch(facecolor=OCCUPIED_RGB, label="obstacle"),
    ]
    if moving:
        handles.insert(
            -1, Line2D([], [], color=TARGET_COLOR, linestyle="--", label="target path (○ start)")
        )
    if known is not None:
        handles.append(
            Patch(facecolor=UNSEEN_RGB, edgecolor="0.6", label="still unknown to the team")
        )
    fig.legend(handles=handles, loc="outside right upper", fontsize=8, frameon=False)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    found = (
        f"found at {result.time_to_find_s:.1f} s"
        if result.found and result.time_to_find_s is not None
        else "target not found"
    )
    ax.set_title(
        f"{result.scenario} · {result.planner} · seed {result.seed}\n"
        f"{found}, {result.sim_time_s:.1f} s simulated",
        fontsize=10,
    )
    return save_figure(fig, path)


def plot_curves(summary: Mapping[str, Any], path: Path) -> Path:
    """Total map entropy (bits) and covered fraction of the reachable free area over time.

    Reads the ``entropy_curve`` and ``coverage_curve`` ``[time_s, value]`` pairs of an episode
    summary (:meth:`EpisodeResult.to_summary`); marks the time to find and 95 % coverage.

    Args:
        summary: the episode summary.
        path: the PNG to write (atomically).

    Returns:
        ``path``.
    """
    ent = np.asarray(summary.get("entropy_curve") or [], dtype=np.float64).reshape(-1, 2)
    cov = np.asarray(summary.get("coverage_curve") or [], dtype=np.float64).reshape(-1, 2)
    fig = new_figure(7.0, 5.4)
    ax_e, ax_c = fig.subplots(2, 1, sharex=True)
    ax_e.plot(ent[:, 0], ent[:, 1], color="#0072B2", linewidth=1.8)
    ax_e.set_ylabel("map entropy (bits)")
    ax_e.set_ylim(bottom=0)
    ax_c.plot(cov[:, 0], 100.0 * cov[:, 1], color="#009E73", linewidth=1.8)
    ax_c.axhline(95.0, color="0.5", linestyle=":", linewidth=1.0)
    ax_c.set_ylabel("covered free area (%)")
    ax_c.set_ylim(0, 102)
    ax_c.set_xlabel("time (simulated s)")
    t_find = summary.get("time_to_find_s")
    t_95 = summary.get("time_to_95_coverage_s")
    for ax in (ax_e, ax_c):
        ax.grid(True, alpha=0.3)
        if t_find is not None:
            ax.axvline(t_find, color=TARGET_COLOR, linestyle="--", linewidth=1.2)
    if t_95 is not None:
        ax_c.plot([t_95], [95.0], marker="o", color="0.3")
    handles = [Line2D([], [], color="0.5", linestyle=":", label="95 % coverage")]
    if t_find is not None:
        handles.insert(
            0,
            Line2D(
                [], [], color=TARGET_COLOR, linestyle="--", label=f"target found ({t_find:.1f} s)"
            ),
        )
    if t_95 is not None:
        handles.append(
            Line2D([], [], marker="o", color="0.3", linestyle="none", label=f"T_95 = {t_95:.1f} s")
        )
    ax_c.legend(handles=handles, loc="lower right", fontsize=8)
    eff = summary.get("coverage_efficiency")
    title = f"{summary.get('scenario', '')} · {summary.get('planner', '')}"
    if eff is not None:
        title += f" · coverage efficiency {eff:.2f}"
    ax_e.set_title(title, fontsize=10)
    return save_figure(fig, path)
