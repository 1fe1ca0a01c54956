"""Scenario references, team-size overrides and one bench task on the real simulator."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from teamsearch.errors import InputError
from teamsearch.experiments.bench import BenchTask, episode_seed
from teamsearch.experiments.episode import (
    resolve_scenario,
    run_recorded,
    run_task,
    team_size,
    with_max_time,
    with_team_size,
)
from teamsearch.sim.simulator import Simulator, run_episode

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"


def test_fewer_robots_keep_the_leaders() -> None:
    spec = resolve_scenario("demo-3r-v1")
    two = with_team_size(spec, 2)
    assert [a.name for a in two.agents] == [a.name for a in spec.agents[:2]]
    assert [a["name"] for a in two.resolved["agents"]] == ["scout", "rover"]
    assert len(spec.agents) == 3  # the argument is not modified


def test_more_robots_copy_the_last_with_random_starts() -> None:
    spec = resolve_scenario("demo-3r-v1")
    five = with_team_size(spec, 5)
    assert [a.rank for a in five.agents] == [1, 2, 3, 4, 5]
    assert len({a.name for a in five.agents}) == 5
    last = spec.agents[-1]
    for extra in five.agents[3:]:
        assert extra.start_xy_m is None
        assert extra.max_speed_mps == last.max_speed_mps
        assert extra.fov_half_width_m == last.fov_half_width_m
    assert five.resolved["team_size_override"] == {"from": 3, "to": 5}


def test_override_errors_name_the_flag() -> None:
    spec = resolve_scenario("paper-13m-1r-v1")
    with pytest.raises(InputError, match="--agents"):
        with_team_size(spec, 0)
    with pytest.raises(InputError, match="--max-time"):
        with_max_time(spec, -1.0)


def test_bare_map_gets_the_asked_team() -> None:
    ros_map = str(DATA / "rosmaps" / "lse_arena" / "lse_arena.yaml")
    spec = resolve_scenario(ros_map, 4, 3.0)
    assert len(spec.agents) == 4 and spec.max_time_s == 3.0
    assert team_size(ros_map) == 3


def test_paired_episodes_share_starts_and_target_across_planners() -> None:
    spec = resolve_scenario("paper-13m-3r-v1")
    seed = episode_seed(3, 1)

    def placement(planner: str, s: int) -> tuple[np.ndarray, tuple[float, float]]:
        sim = Simulator(spec, planner, s)
        xy = np.array([[r.state.x_m, r.state.y_m] for r in sim.robots])
        return xy, sim.target_xy

    a_xy, a_t = placement("hierarchical", seed)
    b_xy, b_t = placement("nearest-frontier", seed)
    _c_xy, c_t = placement("hierarchical", episode_seed(3, 2))
    np.testing.assert_array_equal(a_xy, b_xy)
    assert a_t == b_t
    assert a_t != c_t


def test_run_task_row_and_recording_do_not_change_the_episode() -> None:
    task = BenchTask("paper-13m-2r-v1", "nearest-frontier", 1, 0, episode_seed(0, 0), 3.0)
    row = run_task(task)
    assert (row["scenario"], row["planner"], row["agents"], row["episode"]) == task.key
    assert row["seed"] == task.seed
    assert "plan_ms_median" in row and "entropy_curve" not in row
    spec = resolve_scenario("paper-13m-2r-v1", 1, 3.0)
    plain = run_episode(spec, "nearest-frontier", task.seed).to_summary()
    recorded = run_recorded(spec, "nearest-frontier", task.seed)
    assert recorded.history is not None and len(recorded.history.snapshots) >= 2
    assert recorded.history.snapshots[-1].time_s == pytest.approx(recorded.sim_time_s)
    rec = recorded.to_summary()
    for s in (plain, rec):
        s.pop("wall_s")
        s.pop("plan_ms")
    assert rec == plain
    assert row["time_to_find_s"] == plain["time_to_find_s"]
    assert row["steps"] == plain["steps"]


def test_recorded_run_reports_progress_in_simulated_time_while_it_runs(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Progress comes from a helper thread during the run, not only at the end: the planner's
    second call waits (on an event, generous deadline) until progress has been reported."""
    import threading

    from teamsearch.planning import registry
    from teamsearch.planning.registry import make_planner

    reported = threading.Event()
    calls: list[tuple[float, bool]] = []

    def on_time(t: float) -> None:
        calls.append((t, threading.current_thread() is threading.main_thread()))
        if t > 0:
            reported.set()

    class _WaitsForProgress:
        name = "test-waits-for-progress"

        def __init__(self, config: Any) -> None:
            self.inner = make_planner("nearest-frontier", config)
            self.n = 0

        def plan(self, view: Any, robots: Any, rng: np.random.Generator) -> Any:
            self.n += 1
            if self.n == 2:
                reported.wait(timeout=120.0)
            return self.inner.plan(view, robots, rng)

    # registered for this test only (the registry has no public removal)
    monkeypatch.setitem(registry._REGISTRY, _WaitsForProgress.name, _WaitsForProgress)
    spec = resolve_scenario("paper-13m-2r-v1", 2, 4.0)
    result = run_recorded(spec, _WaitsForProgress.name, 1, on_time=on_time, poll_s=0.001)
    assert reported.is_set(), "no progress was reported while the episode ran"
    during = [t for t, main in calls if not main]
    assert during and 0.0 < min(t for t in during if t > 0) < result.sim_time_s
    times = [t for t, _ in calls]
    assert times == sorted(times) and all(0.0 <= t <= 4.0 + 1e-9 for t in times)
    assert calls[-1] == (pytest.approx(result.sim_time_s), True)  # the final time, at the end
