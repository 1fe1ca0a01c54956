"""The simulator: determinism, one-time and continuous search, collisions, metrics, history."""

from __future__ import annotations

import json
import math
import pickle
from typing import Any

import numpy as np
import pytest

from teamsearch.control import ControlCommand, UnicycleState
from teamsearch.control.clearance import ClearanceField
from teamsearch.planning.types import RobotPlan, TeamPlan
from teamsearch.sim import EpisodeResult, Simulator, get_scenario, run_episode, scenario_from_dict
from teamsearch.sim.metrics import coverage_lower_bound_s
from teamsearch.sim.simulator import place_agents
from teamsearch.sim.specs import AgentSpec, ScenarioSpec

ROOM = {"boundary": {"x_min_m": 0.0, "y_min_m": 0.0, "x_max_m": 6.0, "y_max_m": 4.0}}


def _strip_wall_clock(summary: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in summary.items() if k not in EpisodeResult.WALL_CLOCK_FIELDS}


def test_same_seed_same_summary_and_reset_replays() -> None:
    spec = get_scenario("demo-3r-v1")
    a = run_episode(spec, "hierarchical", 7, max_time_s=20.0).to_summary()
    b = run_episode(spec, "hierarchical", 7, max_time_s=20.0).to_summary()
    assert _strip_wall_clock(a) == _strip_wall_clock(b)
    assert a["plan_ms"]["count"] == b["plan_ms"]["count"]
    sim = Simulator(spec, "hierarchical", 1)
    sim.run(max_time_s=5.0)
    sim.reset(seed=7)
    c = sim.run(max_time_s=20.0).to_summary()
    assert _strip_wall_clock(c) == _strip_wall_clock(a)


def test_placement_depends_on_the_seed_and_is_shared_across_planners() -> None:
    spec = get_scenario("paper-13m-3r-v1")

    def starts(planner: str, seed: int) -> tuple[Any, ...]:
        sim = Simulator(spec, planner, seed)
        return (tuple((r.state.x_m, r.state.y_m, r.state.theta_rad) for r in sim.robots),
                sim.target_xy)

    assert starts("hierarchical", 3) == starts("nearest-frontier", 3)
    assert starts("hierarchical", 3) != starts("hierarchical", 4)


def test_placement_is_paired_across_team_sizes() -> None:
    # The target and robot i come from their own streams: a 2-robot team of seed s starts
    # where the first two robots of the 3-robot team of seed s start, facing the same target.
    two, three = get_scenario("paper-13m-2r-v1"), get_scenario("paper-13m-3r-v1")
    for seed in range(5):
        p2 = place_agents(two, np.random.default_rng(seed))
        p3 = place_agents(three, np.random.default_rng(seed))
        assert p2.target_xy == p3.target_xy
        np.testing.assert_array_equal(p2.poses, p3.poses[:2])
        # and no robot starts with the target in its field of view
        fov = np.array([a.fov_half_width_m for a in three.agents])
        d = np.abs(p3.poses[:, :2] - np.asarray(p3.target_xy))
        assert not ((d[:, 0] <= fov) & (d[:, 1] <= fov)).any()


# Seeds whose search lasts long enough for every robot to drive (seed 1 ends after 3.8 s).
@pytest.mark.parametrize("seed", [0, 2])
def test_one_time_search_finds_a_static_target(seed: int) -> None:
    spec = get_scenario("paper-13m-3r-v1")
    res = run_episode(spec, "hierarchical", seed, record_history=True)
    assert res.found and res.end_reason == "found"
    assert res.time_to_find_s is not None and 0 < res.time_to_find_s < spec.max_time_s
    assert res.sim_time_s == pytest.approx(res.time_to_find_s)
    assert res.collisions == 0
    # at the moment of detection the target lay in some robot's square field of view
    assert res.history is not None
    pose = res.history.poses[-1]
    tx, ty = res.history.target_xy[-1]
    fov = np.array([a.fov_half_width_m for a in spec.agents])
    inside = (np.abs(pose[:, 0] - tx) <= fov + 1e-9) & (np.abs(pose[:, 1] - ty) <= fov + 1e-9)
    assert inside.any()
    # every robot drove and stayed in free space of the TRUE map
    frame = spec.true_map.frame
    cells = frame.world_to_cell(res.history.poses[:, :, :2].reshape(-1, 2))
    assert spec.true_map.passable()[cells[:, 0], cells[:, 1]].all()
    assert all(v > 1.0 for v in res.path_length_m.values())


def test_summary_is_json_ready_with_issue_fields() -> None:
    res = run_episode("demo-3r-v1", "hierarchical", 2, max_time_s=15.0)
    s = res.to_summary()
    json.dumps(s)
    for key in ("scenario", "planner", "seed", "found", "time_to_find_s", "time_to_95_coverage_s",
                "coverage_efficiency", "collisions", "sim_time_s", "steps", "plan_ms", "wall_s",
                "path_length_m", "entropy_curve", "coverage_curve", "config",
                "fraction_in_view", "detections", "mean_time_between_detections_s"):
        assert key in s
    assert set(s["plan_ms"]) == {"median", "p95", "max", "count"}
    assert s["scenario"] == "demo-3r-v1" and s["planner"] == "hierarchical"
    assert set(s["path_length_m"]) == {"scout", "rover", "crawler"}
    cov = np.array(s["coverage_curve"])
    ent = np.array(s["entropy_curve"])
    assert len(cov) <= 500 and cov[-1, 0] == pytest.approx(s["sim_time_s"])
    assert np.all(np.diff(cov[:, 1]) >= 0) and 0 < cov[-1, 1] <= 1
    # one-time search, perfect ray sensor: the map entropy never rises
    assert np.all(np.diff(ent[:, 1]) <= 1e-9)
    assert s["config"]["agents"][0]["name"] == "scout"
    # the lower bound follows its formula over the reachable free area
    spec = get_scenario("demo-3r-v1")
    t_lb = coverage_lower_bound_s(spec.reachable_free_area_m2,
                                  [a.fov_half_width_m for a in spec.agents],
                                  [a.max_speed_mps for a in spec.agents])
    assert s["t_lb_s"] == pytest.approx(t_lb)
    assert pickle.loads(pickle.dumps(res)).to_summary()["steps"] == s["steps"]
    assert pickle.loads(pickle.dumps(run_episode)) is run_episode


def test_continuous_search_runs_to_the_time_limit_with_decay() -> None:
    spec = get_scenario("paper-13m-3r-continuous-v1").with_overrides(max_time_s=40.0)
    res = Simulator(spec, "hierarchical", 0, record_history=True).run()
    assert res.mode == "continuous" and res.end_reason == "max-time"
    assert res.sim_time_s == pytest.approx(40.0)
    assert res.history is not None
    moved = np.hypot(*(res.history.target_xy[-1] - res.history.target_xy[0]))
    assert moved > 0.5  # 0.3 m/s for 40 s, reflecting off walls
    ent = res.entropy_curve[:, 1]
    assert np.any(np.diff(ent) > 0)  # certainty decays back toward unknown
    assert res.collisions == 0 and res.robot_contacts == 0


def test_continuous_search_counts_each_sighting_once() -> None:
    """With a perfect detector (P_d = 1, no false alarm) a detection event is a step where the
    target comes into view after a step where it was not: the counts, the fraction of time in
    view and the mean gap follow from the recorded in-view flags."""
    spec = scenario_from_dict({
        "world": ROOM, "resolution_m": 0.1, "mode": "continuous", "max_time_s": 40.0,
        "agents": [{"name": "r", "start_xy_m": [0.5, 0.5], "detection_probability": 1.0,
                    "false_alarm_probability": 0.0, "fov_half_width_m": 1.0, "range_m": 1.5}],
        "target": {"motion": "random-waypoints", "speed_mps": 0.6, "start_xy_m": [5.0, 3.0]},
    }, source="sightings.yaml")
    res = Simulator(spec, "hierarchical", 3, record_history=True).run()
    h = res.history
    assert h is not None and res.end_reason == "max-time"
    view = h.in_view
    rising = np.flatnonzero(view & ~np.concatenate([[False], view[:-1]]))
    assert len(rising) >= 2, "the setup must give several sightings"
    assert res.detections == len(rising)
    assert res.found and res.time_to_find_s == pytest.approx(h.times_s[rising[0]])
    assert res.fraction_in_view == pytest.approx(view.mean())
    assert 0.0 < res.fraction_in_view < 1.0
    assert res.mean_time_between_detections_s == pytest.approx(
        float(np.diff(h.times_s[rising]).mean()))


class _Blind:
    """A controller that ignores obstacles: full speed straight ahead."""

    def __init__(self, speed: float) -> None:
        self.speed = speed

    def set_path(self, waypoints_xy: np.ndarray) -> None:
        pass

    def command(self, state: UnicycleState, clearance: ClearanceField,
                others_xy: np.ndarray) -> ControlCommand:
        return ControlCommand(self.speed, 0.0, "track", False, False, 0)


def test_collisions_are_rejected_and_counted() -> None:
    spec = scenario_from_dict({
        "world": ROOM, "resolution_m": 0.1,
        "agents": [{"name": "r", "start_xy_m": [3.0, 2.0], "start_theta_rad": 0.0}],
        "target": {"start_xy_m": [0.5, 0.5]}, "max_time_s": 6.0,
    }, source="blind.yaml")

    def blind(agent: AgentSpec, _: ScenarioSpec) -> _Blind:
        return _Blind(agent.max_speed_mps)

    sim = Simulator(spec, "nearest-frontier", 0, controller_factory=blind, record_history=True)
    res = sim.run()
    assert res.collisions > 0
    assert res.history is not None
    assert res.history.poses[:, 0, 0].max() < 6.0  # never left the world
    assert res.path_length_m["r"] == pytest.approx(3.0 - 0.05, abs=0.11)


def test_false_alarms_are_counted_and_do_not_end_the_search() -> None:
    spec = scenario_from_dict({
        "world": {**ROOM, "obstacles": [{"x_min_m": 2.9, "y_min_m": 0.0, "x_max_m": 3.1,
                                         "y_max_m": 3.0}]},
        "resolution_m": 0.1,
        "agents": [{"name": "r", "start_xy_m": [1.0, 1.0], "false_alarm_probability": 0.5,
                    "fov_half_width_m": 0.8, "range_m": 1.2}],
        "target": {"start_xy_m": [5.5, 0.5]}, "max_time_s": 3.0,
    }, source="fa.yaml")
    res = run_episode(spec, "nearest-frontier", 0)
    assert res.false_alarms > 3
    assert not res.found and res.end_reason == "max-time"


def test_history_is_memory_bounded() -> None:
    spec = get_scenario("demo-3r-v1")
    sim = Simulator(spec, "hierarchical", 0, record_history=True, snapshot_every_steps=1,
                    max_snapshots=8)
    res = sim.run(max_time_s=10.0)
    h = res.history
    assert h is not None
    assert len(h.snapshots) < 8
    assert h.poses.shape == (res.steps + 1, 3, 3)
    assert h.snapshots[0].known.shape == spec.true_map.shape
    assert h.snapshots[-1].belief.dtype == np.float32
    assert math.isclose(float(h.snapshots[-1].belief.sum()), 1.0, rel_tol=1e-4)
    assert h.plans and h.plans[0].reasons == ("start",)
    assert set(h.plans[0].waypoints_xy) == set(h.agents)


def test_step_after_the_end_raises() -> None:
    spec = get_scenario("demo-3r-v1").with_overrides(max_time_s=0.4)
    sim = Simulator(spec, "hierarchical", 0)
    sim.run()
    assert sim.done
    with pytest.raises(RuntimeError, match="reset"):
        sim.step()


@pytest.mark.parametrize("motion", ["constant-velocity", "random-waypoints"])
def test_moving_targets_stay_in_free_space_and_move(motion: str) -> None:
    spec = scenario_from_dict({
        "world": {**ROOM, "obstacles": [{"x_min_m": 2.9, "y_min_m": 0.0, "x_max_m": 3.1,
                                         "y_max_m": 3.0}]},
        "resolution_m": 0.1, "mode": "continuous", "max_time_s": 30.0,
        "agents": [{"name": "r", "start_xy_m": [0.5, 3.5], "detection_probability": 0.5}],
        "target": {"motion": motion, "speed_mps": 0.8, "start_xy_m": [4.5, 1.0]},
    }, source="moving.yaml")
    res = Simulator(spec, "nearest-frontier", 5, record_history=True).run()
    assert res.history is not None
    path = res.history.target_xy
    cells = spec.true_map.frame.world_to_cell(path)
    assert spec.true_map.passable()[cells[:, 0], cells[:, 1]].all()
    steps = np.hypot(*np.diff(path, axis=0).T)
    assert steps.max() <= 0.8 * spec.dt_s + 1e-9  # never faster than its speed
    assert steps.sum() > 0.5 * 0.8 * 30.0  # and it keeps moving (reflects, re-targets)
    moving = steps > 1e-9
    vx = np.sign(np.diff(path[:, 0])[moving])
    vy = np.sign(np.diff(path[:, 1])[moving])
    if motion == "constant-velocity":
        # straight lines between reflections: the heading changes only at a wall, where a
        # velocity component flips sign, and it does flip (the room is 6 m, 24 m are driven)
        assert np.count_nonzero(np.diff(vx)) + np.count_nonzero(np.diff(vy)) >= 2
    else:
        # it starts right of the wall (x 2.9..3.1 m, open above y = 3 m) and gets to its left:
        # round the wall's end, never through it
        assert path[0, 0] > 3.1 and (path[:, 0] < 2.9).any()
        crossing = np.flatnonzero((path[:-1, 0] >= 2.9) & (path[1:, 0] < 2.9))
        assert (path[crossing, 1] > 3.0).all()


def test_a_constant_velocity_target_reflects_off_a_wall_like_a_billiard_ball() -> None:
    spec = scenario_from_dict({
        "world": ROOM, "resolution_m": 0.1, "mode": "continuous", "max_time_s": 4.0,
        "agents": [{"name": "r", "start_xy_m": [0.5, 3.5], "detection_probability": 0.5}],
        "target": {"motion": "constant-velocity", "speed_mps": 1.0, "heading_rad": 0.5,
                   "start_xy_m": [4.5, 1.0]},
    }, source="billiard.yaml")
    h = Simulator(spec, "nearest-frontier", 0, record_history=True).run().history
    assert h is not None
    d = np.diff(h.target_xy, axis=0)
    d = d[np.hypot(d[:, 0], d[:, 1]) > 1e-9]
    before = d[0] / np.hypot(*d[0])
    np.testing.assert_allclose(before, [math.cos(0.5), math.sin(0.5)], atol=1e-9)
    turned = np.flatnonzero(np.abs(d[:, 0] / np.hypot(d[:, 0], d[:, 1]) - before[0]) > 1e-6)
    assert len(turned), "it never reached the wall x = 6 m"
    # the first wall it meets is x = 6 m (at y of about 1.8 m): vx flips, vy is kept
    after = d[turned[-1]] / np.hypot(*d[turned[-1]])
    np.testing.assert_allclose(after, [-before[0], before[1]], atol=1e-9)
    assert h.target_xy[:, 0].max() < 6.0


def test_with_overrides_updates_the_resolved_configuration() -> None:
    spec = get_scenario("demo-3r-v1").with_overrides(max_time_s=12.0)
    assert spec.max_time_s == 12.0 and spec.resolved["max_time_s"] == 12.0
    assert get_scenario("demo-3r-v1").resolved["max_time_s"] == 300.0


def test_a_weak_detector_does_not_give_up_on_a_room_it_has_only_glanced_at() -> None:
    # P_d = 0.001: a look barely searches a cell (s = 1 − 0.999^k), so the room stays to be
    # searched and the robot keeps looking instead of ending 'exhausted' after a glance.
    spec = scenario_from_dict({
        "world": {"boundary": {"x_min_m": 0.0, "y_min_m": 0.0, "x_max_m": 2.0, "y_max_m": 2.0}},
        "resolution_m": 0.1, "max_time_s": 20.0,
        "agents": [{"name": "r", "start_xy_m": [1.0, 1.0], "detection_probability": 0.001}],
        "target": {"start_xy_m": [1.85, 1.85]},
    }, source="tiny.yaml")
    res = run_episode(spec, "hierarchical", 0)
    assert res.final_coverage == 1.0  # the 2 m room fits in the 2 m half-width view
    assert not res.found
    assert res.end_reason == "max-time" and res.replans > 3


def test_a_plugged_in_pure_pursuit_controller_finds_the_target() -> None:
    from teamsearch.control import DWAConfig, PurePursuitController

    def pure_pursuit(agent: AgentSpec, spec: ScenarioSpec) -> PurePursuitController:
        return PurePursuitController(DWAConfig(
            max_speed_mps=agent.max_speed_mps, max_yaw_rate_rps=agent.max_yaw_rate_rps,
            max_accel_mps2=agent.max_accel_mps2, max_yaw_accel_rps2=agent.max_yaw_accel_rps2,
            dt_s=spec.dt_s, robot_radius_m=agent.radius_m))

    spec = get_scenario("paper-13m-3r-v1")
    res = Simulator(spec, "hierarchical", 0, controller_factory=pure_pursuit).run()
    assert res.found and res.collisions == 0


def _room_team(n_robots: int = 2) -> ScenarioSpec:
    # (almost) no detection, no periodic replanning and no plan asked before arrival: the
    # plans are the test's
    agents = [{"name": "r1", "start_xy_m": [1.0, 1.0], "detection_probability": 1e-9},
              {"name": "r2", "start_xy_m": [1.0, 3.0], "detection_probability": 1e-9}]
    return scenario_from_dict({
        "world": ROOM, "resolution_m": 0.1, "max_time_s": 60.0, "replan_period_s": 1000.0,
        "control": {"replan_ahead_s": 0.0}, "agents": agents[:n_robots],
        "target": {"start_xy_m": [5.5, 0.5]},
    }, source="room.yaml")


def _xy(sim: Simulator) -> dict[str, tuple[float, float]]:
    poses = sim.result().history
    assert poses is not None
    return {name: (float(poses.poses[-1, i, 0]), float(poses.poses[-1, i, 1]))
            for i, name in enumerate(poses.agents)}


def test_apply_plan_drives_the_planned_robots_and_leaves_the_others_on_their_paths() -> None:
    sim = Simulator(_room_team(), "nearest-frontier", 0, record_history=True)
    for _ in range(5):
        sim.step()
    r2_moving = _xy(sim)["r2"]
    # a remote planner sends r1 to (4.5, 1.0) and says nothing about r2
    here = _xy(sim)["r1"]
    goal = (4.5, 1.0)
    sim.apply_plan(TeamPlan("remote", (RobotPlan("r1", "ok", "", np.array([here, goal]), goal),)),
                   reason="remote")
    h = sim.result().history
    assert h is not None and h.plans[-1].reasons == ("remote",)
    assert set(h.plans[-1].waypoints_xy) == {"r1"}
    for _ in range(60):  # 3.5 m at 1 m/s, with room to accelerate and brake
        sim.step()
        if math.dist(_xy(sim)["r1"], goal) <= 0.3:
            break
    assert math.dist(_xy(sim)["r1"], goal) <= 0.3, _xy(sim)
    assert math.dist(_xy(sim)["r2"], r2_moving) > 0.5  # r2 kept following its own path
    # r1's arrival replans the team (r2 too); after it, a "no-plan" for r2 stops it where it is
    def last_reasons() -> tuple[str, ...]:
        history = sim.result().history
        assert history is not None
        return history.plans[-1].reasons

    for _ in range(40):  # r2's own arrival replans r1 onto a new goal on the way
        if "r1:arrived" in last_reasons():
            break
        sim.step()
    assert "r1:arrived" in last_reasons()
    sim.apply_plan(TeamPlan("remote", (RobotPlan("r2", "no-plan", "told to stop"),)))
    for _ in range(10):  # braking
        sim.step()
    stopped = _xy(sim)["r2"]
    for _ in range(20):
        sim.step()
    assert math.dist(_xy(sim)["r2"], stopped) < 1e-6


def test_replan_plans_the_team_now_and_the_robot_follows_the_new_plan() -> None:
    sim = Simulator(_room_team(1), "nearest-frontier", 0, record_history=True)
    sim.step()
    # sent off by hand toward the top-left corner, then replanned by the planner
    detour = (1.0, 3.5)
    sim.apply_plan(TeamPlan("remote", (RobotPlan("r1", "ok", "", np.array([_xy(sim)["r1"], detour]),
                                                 detour),)))
    for _ in range(3):
        sim.step()
    h = sim.result().history
    assert h is not None
    n_before = len(h.plans)
    plan = sim.replan("operator")
    h = sim.result().history
    assert h is not None and len(h.plans) == n_before + 1
    assert h.plans[-1].reasons == ("operator",) and h.plans[-1].time_s == pytest.approx(sim.time_s)
    (p,) = plan.plans
    assert p.robot == "r1" and p.ok and p.goal_xy is not None
    assert math.dist(p.goal_xy, detour) > 1.0  # the planner's goal, not the hand-sent one
    closest = math.inf
    for _ in range(150):
        sim.step()
        closest = min(closest, math.dist(_xy(sim)["r1"], p.goal_xy))
        if h.plans[-1] is not sim.result().history.plans[-1]:  # type: ignore[union-attr]
            break  # the robot arrived (or got stuck) and the simulator replanned
    assert closest <= 0.35, (closest, p.goal_xy)


def _goal_events(ahead_s: float) -> tuple[list[tuple[float, float]], int]:
    """(speed when the next plan was asked for, v/v_max; arrivals) of one robot on the 13 m
    world with ``control.replan_ahead_s = ahead_s``."""
    import dataclasses

    spec = get_scenario("paper-13m-1r-v1")
    # the paper's 10 s horizon: goals near enough to reach several in 45 s
    spec = dataclasses.replace(spec, control=dataclasses.replace(spec.control,
                                                                 replan_ahead_s=ahead_s),
                               planner=dataclasses.replace(spec.planner, horizon_s=10.0))
    sim = Simulator(spec, "hierarchical", 3, record_history=True)
    res = sim.run(max_time_s=45.0)
    assert res.history is not None
    h = res.history
    v = np.hypot(*np.diff(h.poses[:, 0, :2], axis=0).T) / np.diff(h.times_s)
    asked = []
    arrivals = 0
    for event in h.plans:
        arrivals += "robot1:arrived" in event.reasons
        if "robot1:approaching" in event.reasons:
            k = int(np.searchsorted(h.times_s, event.time_s)) - 1
            asked.append((event.time_s, float(v[k - 1]) / spec.agents[0].max_speed_mps))
    return asked, arrivals


def test_the_next_plan_is_asked_for_before_the_goal_and_the_robot_drives_on() -> None:
    # With replan_ahead_s the robot asks for its next plan 1.5 s of driving before its goal,
    # at speed, and the new path replaces the old one before the goal: it never arrives.
    asked, arrivals = _goal_events(1.5)
    assert len(asked) >= 3
    assert all(frac > 0.5 for _, frac in asked)
    assert arrivals == 0
    # without it, the same robot reaches its goals and asks only then
    asked0, arrivals0 = _goal_events(0.0)
    assert asked0 == [] and arrivals0 >= 2


def _longest_still_s(times: np.ndarray, xy: np.ndarray, within_m: float = 0.5) -> float:
    """The longest stretch of time a robot stayed within ``within_m`` of one spot."""
    longest, j = 0.0, 0
    for k in range(len(times)):
        while np.hypot(*(xy[k] - xy[j])) > within_m:
            j += 1
        longest = max(longest, float(times[k] - times[j]))
    return longest


def test_a_weak_detector_keeps_the_robot_sweeping_the_whole_world() -> None:
    # Issue 14 item 6: with Pd = 0.001 every cell keeps almost all its value however often it
    # was seen; the planner then dithered between far goals or stood replanning. The sweep
    # layer counts each look as a Pd-0.5 look for planning (the belief keeps 0.001) and sweeps
    # again when done, so the robot covers the world and keeps going.
    import dataclasses

    spec = get_scenario("paper-13m-1r-v1")
    agents = tuple(dataclasses.replace(a, detection_probability=0.001) for a in spec.agents)
    spec = dataclasses.replace(spec, agents=agents, max_time_s=150.0)
    res = run_episode(spec, "hierarchical", 1, record_history=True)
    assert res.end_reason == "max-time" and not res.found
    assert res.final_coverage >= 0.95
    assert res.history is not None
    h = res.history
    assert _longest_still_s(h.times_s, h.poses[:, 0, :2]) < 20.0
    # it drove on after the first sweep: the last third of the time still moved it
    late = h.times_s > 100.0
    assert np.hypot(*np.diff(h.poses[late, 0, :2], axis=0).T).sum() > 10.0
