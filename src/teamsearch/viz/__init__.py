"""Figures and animations (matplotlib, Agg canvas; the only layer that imports matplotlib).

- :mod:`teamsearch.viz.palette`: one colour per robot, the same in every figure.
- :mod:`teamsearch.viz.episode_plots`: trajectories on the map; entropy and coverage curves.
- :mod:`teamsearch.viz.bench_plots`: time to find vs team size; coverage efficiency.
- :mod:`teamsearch.viz.animation`: GIF (or MP4 with ffmpeg) of a recorded episode.
"""

from teamsearch.viz.animation import save_animation
from teamsearch.viz.bench_plots import plot_coverage_efficiency, plot_time_to_find
from teamsearch.viz.episode_plots import plot_curves, plot_trajectories
from teamsearch.viz.palette import robot_color, robot_colors

__all__ = [
    "plot_coverage_efficiency",
    "plot_curves",
    "plot_time_to_find",
    "plot_trajectories",
    "robot_color",
    "robot_colors",
    "save_animation",
]
