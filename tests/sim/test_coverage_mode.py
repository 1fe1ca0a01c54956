"""Coverage mode, the find-time bound and the path-following ratio on simulated episodes."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.errors import InputError
from teamsearch.experiments.bench import BenchTask
from teamsearch.experiments.episode import resolve_scenario, run_task
from teamsearch.sim import Simulator, run_episode, scenario_from_dict
from teamsearch.sim.metrics import COVERAGE_GOAL, find_time_lower_bound_s, path_following

HALL: dict[str, Any] = {
    "world": {"boundary": {"x_min_m": 0.0, "y_min_m": 0.0, "x_max_m": 8.0, "y_max_m": 6.0},
              "obstacles": [{"x_min_m": 3.0, "y_min_m": 0.0, "x_max_m": 3.3, "y_max_m": 4.0}]},
    "resolution_m": 0.1,
    "agents_count": 2,
    "mode": "coverage",
    "max_time_s": 120.0,
    "dt_s": 0.2,
}


def test_coverage_mode_runs_until_95_percent_seen_and_never_finds() -> None:
    spec = scenario_from_dict(HALL, source="hall.yaml")
    for seed in range(2):
        r = run_episode(spec, "hierarchical", seed)
        assert r.end_reason == "covered" and not r.found and r.detections == 0
        assert r.final_coverage >= COVERAGE_GOAL
        assert r.time_to_95_coverage_s == pytest.approx(r.sim_time_s)
        # (T_lb ignores what the team sees at t = 0, so on a small hall it may pass 1)
        assert r.coverage_efficiency == pytest.approx(r.t_lb_s / r.sim_time_s)
        # the episode stopped at the first step past the goal
        before = r.coverage_curve[r.coverage_curve[:, 0] < r.sim_time_s - 1e-9, 1]
        assert (before < COVERAGE_GOAL).all()
    sim = Simulator(spec, "nearest-frontier", 0)
    assert not spec.true_map.frame.contains_world([sim.target_xy])[0]  # no target in the world


def test_mode_override_and_validation() -> None:
    spec = resolve_scenario("paper-13m-3r-v1", None, None, "entry", None, "coverage")
    assert spec.mode == "coverage" and spec.resolved["mode"] == "coverage"
    with pytest.raises(InputError) as e:
        scenario_from_dict({**HALL, "decay_half_life_s": 10.0}, source="x.yaml")
    assert "continuous only" in str(e.value)
    with pytest.raises(InputError) as e:
        resolve_scenario("paper-13m-3r-v1", None, None, None, None, "forever")
    assert e.value.source == "--mode"


CORRIDOR: dict[str, Any] = {
    "world": {"boundary": {"x_min_m": 0.0, "y_min_m": 0.0, "x_max_m": 16.0, "y_max_m": 2.0}},
    "resolution_m": 0.1,
    "agents_count": 1,
    "start": {"mode": "entry", "entry_xy_m": [0.55, 1.05]},
    "max_time_s": 120.0,
    "dt_s": 0.2,
}


@settings(max_examples=4, deadline=None)
@given(seed=st.integers(0, 2**31))
def test_no_episode_mean_beats_the_find_bound_on_a_corridor(seed: int) -> None:
    spec = scenario_from_dict(CORRIDOR, source="corridor.yaml")
    a = spec.agents[0]
    bound = find_time_lower_bound_s(spec.reachable_free_area_m2, [a.fov_half_width_m],
                                    [a.max_speed_mps])
    times = []
    for k in range(3):
        r = run_episode(spec, "nearest-frontier", seed + k)
        assert r.found
        assert r.time_to_find_s is not None
        times.append(r.time_to_find_s)
    assert bound <= float(np.mean(times))


def test_bench_rows_carry_the_find_bound_and_the_path_ratio() -> None:
    task = BenchTask("paper-13m-3r-v1", "hierarchical", 3, 0, 11, 30.0)
    row = run_task(task)
    spec = resolve_scenario("paper-13m-3r-v1", 3, 30.0)
    bound = find_time_lower_bound_s(spec.reachable_free_area_m2,
                                    [a.fov_half_width_m for a in spec.agents],
                                    [a.max_speed_mps for a in spec.agents])
    assert row["find_bound_s"] == pytest.approx(bound)
    assert isinstance(row["path_driven_m"], float) and isinstance(row["path_planned_m"], float)
    assert row["path_ratio"] == pytest.approx(row["path_driven_m"] / row["path_planned_m"])
    # the driven length the ratio uses is the distance the robots drove while following plans
    total = sum(run_episode(spec, "hierarchical", 11).path_length_m.values())
    assert row["path_driven_m"] == pytest.approx(total, rel=0.02)


def test_path_following_of_a_robot_circling_in_place() -> None:
    from teamsearch.sim.metrics import History, PlanEvent

    t = np.arange(0.0, 10.0, 0.1)
    poses = np.zeros((len(t), 1, 3))
    poses[:, 0, 0] = 1.0 + 0.5 * np.cos(t)
    poses[:, 0, 1] = 0.5 * np.sin(t)
    plan = PlanEvent(0.0, ("start",), {"r": np.array([[1.5, 0.0], [6.0, 0.0]])}, {}, 1.0)
    h = History(("r",), t, poses, np.zeros((len(t), 2)), np.zeros(len(t), bool), (plan,), (),
                (1.0,))
    driven, planned = path_following(h)["r"]
    assert driven == pytest.approx(0.5 * 9.9, rel=0.01)
    assert planned < 0.6
