"""Figures: palette, map and belief images, bench plots, curves, animation formats."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from PIL import Image

from teamsearch.errors import InputError
from teamsearch.experiments.episode import resolve_scenario, run_recorded
from teamsearch.geometry import Frame
from teamsearch.maps.grid import OccupancyMap
from teamsearch.sim.simulator import run_episode
from teamsearch.viz.animation import blend_belief, frame_steps, knowledge_rgb, save_animation
from teamsearch.viz.bench_plots import plot_coverage_efficiency, plot_time_to_find
from teamsearch.viz.episode_plots import (
    OCCUPIED_RGB,
    UNSEEN_RGB,
    map_rgb,
    plot_curves,
    plot_trajectories,
)
from teamsearch.viz.palette import TARGET_COLOR, robot_color, robot_colors


def test_palette_is_stable_and_distinct() -> None:
    colors = robot_colors(30)
    assert colors == robot_colors(30)
    assert colors[:3] == [robot_color(0), robot_color(1), robot_color(2)]
    assert len(set(colors[:20])) == 20
    assert TARGET_COLOR not in colors
    with pytest.raises(ValueError):
        robot_color(-1)


def test_map_image_by_hand() -> None:
    true = OccupancyMap(Frame(0, 0, 1.0, 1, 4), np.array([[0, 100, 0, 100]], np.int8))
    img = map_rgb(true, np.array([[0, 100, -1, -1]], np.int8))
    assert img[0, 0].tolist() == [1.0, 1.0, 1.0]
    assert img[0, 1].tolist() == list(OCCUPIED_RGB)
    assert img[0, 2].tolist() == list(UNSEEN_RGB)
    assert img[0, 3].tolist() == list(OCCUPIED_RGB)
    frame = knowledge_rgb(true, np.array([[0, 100, -1, -1]], np.int8), np.zeros((1, 4)))
    assert frame[0, 3].tolist() != list(OCCUPIED_RGB)  # a hidden obstacle is drawn apart


@given(arrays(np.float64, (4, 5), elements=st.floats(0, 1)), arrays(np.bool_, (4, 5)))
def test_belief_blend_stays_in_range_and_keeps_obstacles(
    belief: np.ndarray, occupied: np.ndarray
) -> None:
    base = np.full((4, 5, 3), 0.5)
    before = belief.copy()
    out = blend_belief(base, belief, occupied)
    assert out.shape == base.shape
    assert np.all((out >= 0) & (out <= 1))
    np.testing.assert_array_equal(out[occupied], base[occupied])
    np.testing.assert_array_equal(belief, before)
    zero = (belief == 0) & ~occupied
    np.testing.assert_array_equal(out[zero], base[zero])


@given(st.integers(0, 500), st.integers(2, 200))
def test_frame_steps_are_sorted_bounded_and_keep_the_ends(n: int, max_frames: int) -> None:
    steps = frame_steps(n, max_frames)
    assert len(steps) <= max(max_frames, 0) and steps == sorted(set(steps))
    if n:
        assert steps[0] == 0 and steps[-1] == n - 1
    else:
        assert steps == []


def _group(planner: str, agents: int, mean: float | None, eff: float | None) -> dict[str, Any]:
    def stat(m: float | None) -> dict[str, Any]:
        ci = None if m is None else 0.2 * m
        return {
            "n": 0 if m is None else 5,
            "mean": m,
            "median": m,
            "std": None,
            "ci_low": None if m is None or ci is None else m - ci,
            "ci_high": None if m is None or ci is None else m + ci,
        }

    return {
        "scenario": "s",
        "planner": planner,
        "agents": agents,
        "episodes": 5,
        "found": 0 if mean is None else 4,
        "success_rate": 0.0 if mean is None else 0.8,
        "time_to_find_s": stat(mean),
        "coverage_efficiency": stat(eff),
    }


def test_bench_plots_handle_missing_values(tmp_path: Path) -> None:
    groups = [
        _group("hierarchical", 1, 60.0, 0.4),
        _group("hierarchical", 2, 25.0, None),
        _group("lawnmower", 1, None, None),
        _group("lawnmower", 3, 30.0, 0.3),
    ]
    for fn, name in ((plot_time_to_find, "t.png"), (plot_coverage_efficiency, "c.png")):
        path = fn(groups, tmp_path / name)
        with Image.open(path) as im:
            assert im.format == "PNG" and im.width > 300 and im.height > 300
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.png", "t.png"]


@pytest.fixture(scope="module")
def recorded() -> tuple[Any, Any]:
    spec = resolve_scenario("paper-13m-2r-v1", None, 3.0)
    return spec, run_recorded(spec, "nearest-frontier", 2)


def test_episode_figures(recorded: tuple[Any, Any], tmp_path: Path) -> None:
    spec, result = recorded
    plot_trajectories(spec, result, tmp_path / "traj.png")
    plot_curves(result.to_summary(), tmp_path / "curves.png")
    for name in ("traj.png", "curves.png"):
        with Image.open(tmp_path / name) as im:
            assert im.format == "PNG"


def test_figures_need_a_history(tmp_path: Path) -> None:
    spec = resolve_scenario("paper-13m-1r-v1", None, 1.0)
    result = run_episode(spec, "nearest-frontier", 0)
    with pytest.raises(ValueError, match="record_history"):
        plot_trajectories(spec, result, tmp_path / "t.png")
    with pytest.raises(ValueError, match="record_history"):
        save_animation(spec, result, tmp_path / "a.gif")


def test_animation_formats(recorded: tuple[Any, Any], tmp_path: Path) -> None:
    spec, result = recorded
    seen: list[tuple[int, int]] = []
    path = save_animation(
        spec, result, tmp_path / "a.gif", max_frames=6, on_frame=lambda d, t: seen.append((d, t))
    )
    assert seen == [(k, 6) for k in range(1, 7)]
    with Image.open(path) as gif:
        assert gif.n_frames == 6
    with pytest.raises(InputError, match="avi"):
        save_animation(spec, result, tmp_path / "a.avi")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.gif"]
