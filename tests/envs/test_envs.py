"""The Gymnasium and PettingZoo environments: official checkers, seeding, spaces, masks."""

from __future__ import annotations

import functools
from typing import Any

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st
from pettingzoo.test import parallel_api_test, parallel_seed_test

import teamsearch.envs as envs
from teamsearch.envs import SearchEnv, parallel_env
from teamsearch.planning.policy import K_CANDIDATES, ranked_candidates

SCENARIO = "paper-13m-3r-v1"
HOUSE = "quality-v1/house-1eb932/entry"  # a HouseExpo floor plan from ../shared/data


def test_pettingzoo_parallel_api_test() -> None:
    parallel_api_test(parallel_env(scenario=SCENARIO, max_steps=40), num_cycles=120)


def test_pettingzoo_parallel_seed_test() -> None:
    parallel_seed_test(lambda: parallel_env(scenario=SCENARIO, max_steps=40), num_cycles=60)


def test_gymnasium_check_env_and_make() -> None:
    env = gymnasium.make(envs.ENV_ID, scenario=SCENARIO, max_steps=40)
    check_env(env.unwrapped)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert info["action_mask"].dtype == np.int8
    env.close()
    # the module:id form imports the package itself
    assert gymnasium.make("teamsearch.envs:teamsearch/Search-v0").spec.id == envs.ENV_ID


def test_make_vec_async_runs_two_workers() -> None:
    vec = gymnasium.make_vec(envs.ENV_ID, num_envs=2, vectorization_mode="async",
                             scenario="paper-13m-2r-v1", max_steps=25)
    try:
        obs, _ = vec.reset(seed=[3, 4])
        assert obs["local"].shape == (2, 3, 16, 16)
        assert not np.array_equal(obs["state"][0], obs["state"][1])  # two different episodes
        for _ in range(3):
            obs, reward, *_ = vec.step(np.zeros(2, dtype=np.int64))
        assert reward.shape == (2,) and np.all(np.isfinite(reward))
    finally:
        vec.close()


def _rollout(seed: int, steps: int = 60) -> list[Any]:
    env = parallel_env(scenario=SCENARIO)
    obs, infos = env.reset(seed=seed)
    for i, a in enumerate(env.possible_agents):
        env.action_space(a).seed(100 + i)
    trace: list[Any] = [obs]
    for _ in range(steps):
        if not env.agents:
            break
        acts = {a: env.action_space(a).sample(mask=infos[a]["action_mask"]) for a in env.agents}
        obs, rewards, terms, truncs, infos = env.step(acts)
        trace.append((acts, obs, rewards, terms, truncs))
    return trace


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b)
    return bool(a == b)


def test_same_seed_same_rollout_different_seed_differs() -> None:
    first = _rollout(5)
    assert _same(first, _rollout(5))
    assert not _same(first, _rollout(6))


def test_unseeded_reset_draws_from_the_seeded_generator() -> None:
    a, b = SearchEnv(SCENARIO), SearchEnv(SCENARIO)
    a.reset(seed=9)
    b.reset(seed=9)
    oa, _ = a.reset()
    ob, _ = b.reset()
    assert _same(oa, ob)


@functools.cache
def _house_env() -> SearchEnv:
    return SearchEnv(HOUSE, max_steps=400)


@settings(max_examples=6)
@given(seed=st.integers(0, 2**16), actions=st.lists(st.integers(0, K_CANDIDATES - 1),
                                                    min_size=1, max_size=25))
def test_observations_stay_in_their_spaces(seed: int, actions: list[int]) -> None:
    """On a real floor plan, whatever slots are drawn (valid or not): every observation lies
    in the declared space and the reward is finite."""
    env = _house_env()
    obs, _ = env.reset(seed=seed)
    assert env.observation_space.contains(obs)
    for a in actions:
        obs, reward, term, trunc, _ = env.step(a)
        assert env.observation_space.contains(obs), {k: (v.min(), v.max()) for k, v in obs.items()}
        assert np.isfinite(reward)
        if term or trunc:
            break


def test_mask_marks_exactly_the_valid_candidates_and_a_slot_drives_the_robot() -> None:
    env = SearchEnv(SCENARIO, robot=1)
    obs, info = env.reset(seed=2)
    sim = env.core.sim
    name = env.robot_name
    decisions = between = 0
    for _ in range(200):
        plan = sim.last_plan
        assert plan is not None
        usable = [c for c in plan.for_robot(name).candidates if len(c.waypoints_xy)]
        mask = info["action_mask"]
        if info["decision"]:
            decisions += 1
            ranked = ranked_candidates(plan.for_robot(name))
            assert mask.tolist() == [1] * len(ranked) + [0] * (K_CANDIDATES - len(ranked))
            assert len(ranked) == min(K_CANDIDATES, len(usable))
            k = len(ranked) - 1  # the last valid slot: the robot must follow that candidate
            goal = tuple(float(v) for v in ranked[k].waypoints_xy[-1])
            obs, _, term, trunc, info = env.step(k)
            assert sim.session.goal_of(name) == goal or info["decision"]
        else:
            between += 1
            assert mask.tolist() == [1] + [0] * (K_CANDIDATES - 1)
            assert obs["candidates"][0, 0] == 1.0  # slot 0 shows the goal being followed
            obs, _, term, trunc, info = env.step(0)
        if term or trunc:
            break
    assert decisions >= 2 and between >= 2


def test_decisions_only_steps_are_all_decisions() -> None:
    env = SearchEnv(SCENARIO, decisions_only=True)
    obs, info = env.reset(seed=4)
    steps = env.core.sim.steps
    for _ in range(6):
        obs, _, term, trunc, info = env.step(0)
        if term or trunc:
            break
        assert info["decision"] and obs["action_mask"].sum() > 1
        assert env.core.sim.steps > steps  # the simulator ran on to the next plan
        steps = env.core.sim.steps


def test_reward_terms_and_bad_options() -> None:
    env = SearchEnv(SCENARIO, rewards={"information": 0.0, "detection": 0.0,
                                       "collision": 0.0, "time_per_s": -1.0})
    env.reset(seed=1)
    _, reward, *_ = env.step(0)
    assert reward == pytest.approx(-env.core.spec.dt_s)  # only the time penalty is left
    with pytest.raises(ValueError, match="unknown reward terms"):
        SearchEnv(SCENARIO, rewards={"speed": 1.0})
    with pytest.raises(ValueError, match="robot must be"):
        SearchEnv(SCENARIO, robot=3)


def test_team_size_option_and_other_worlds() -> None:
    env = parallel_env(scenario=SCENARIO, agents=2)
    assert env.possible_agents == ["robot1", "robot2"]
    obs, _ = env.reset(seed=0)
    assert obs["robot1"]["teammates"][:, 0].tolist() == [1.0] + [0.0] * 8
    house = parallel_env(scenario=HOUSE, agents=4)
    assert len(house.possible_agents) == 4


def test_velocity_action_drives_the_robot_within_its_limits() -> None:
    env = gymnasium.make(envs.ENV_ID, scenario=SCENARIO, action_type="velocity",
                         max_steps=60).unwrapped
    assert isinstance(env, SearchEnv)
    check_env(env)
    env.reset(seed=3)
    sim = env.core.sim
    robot = sim.robots[0]
    agent = robot.spec
    dt = env.core.spec.dt_s
    speeds = []
    for _ in range(8):
        before = (robot.state.x_m, robot.state.y_m)
        collisions = sim.collisions
        env.step(np.array([1.0, 0.0], np.float32))
        moved = float(np.hypot(robot.state.x_m - before[0], robot.state.y_m - before[1]))
        if sim.collisions == collisions:
            speeds.append(moved / dt)
    # accelerates at most max_accel per step, never past its top speed
    assert speeds and all(s <= agent.max_speed_mps + 1e-9 for s in speeds)
    assert speeds[0] <= agent.max_accel_mps2 * dt + 1e-9
    env.step(np.array([-1.0, 1.0], np.float32))  # no backing up; turns at most the yaw limit
    assert robot.state.v_mps >= 0.0 and abs(robot.state.omega_rps) <= agent.max_yaw_rate_rps
    with pytest.raises(ValueError, match="action_type"):
        SearchEnv(SCENARIO, action_type="torque")
