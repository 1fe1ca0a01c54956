"""The Gymnasium ``Env`` ``teamsearch/Search-v0``: one learning robot in a planned team."""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from teamsearch.envs.spaces import action_space, build_core, observation_space
from teamsearch.sim.config import ScenarioSpec

__all__ = ["SearchEnv"]


class SearchEnv(gym.Env[dict[str, NDArray[Any]], Any]):
    """Target search where the agent is ONE robot (``robot``, default the leader) of the team:
    it picks that robot's candidate slot, while its teammates follow the base planner.

    A policy trained here is run on every robot by the ``policy:PATH`` planner (shared
    parameters). Observation, action, reward and episode end as in
    :class:`~teamsearch.envs.parallel.SearchParallelEnv`; ``info`` holds ``action_mask`` and
    :meth:`action_masks` returns it (for sb3-contrib's ``MaskablePPO``). The options are the
    parallel env's, plus ``robot``: the index, in rank order, of the learning robot, and
    ``action_type``: ``"goal"`` (the default: a candidate slot, ``Discrete(8)``) or
    ``"velocity"`` (``Box(-1, 1, (2,))``: forward speed over the robot's top speed, clipped
    to ≥ 0, and yaw rate over its top yaw rate, held to its acceleration limits; the robot
    ignores its planned paths, which its teammates still plan around).
    """

    metadata = {"render_modes": []}  # noqa: RUF012

    def __init__(self, scenario: str | ScenarioSpec = "paper-13m-3r-v1", *, robot: int = 0,
                 action_type: str = "goal", **options: Any) -> None:
        if action_type not in ("goal", "velocity"):
            raise ValueError(f"action_type must be 'goal' or 'velocity', got {action_type!r}")
        self.core = build_core(scenario, **options)
        if not 0 <= robot < len(self.core.names):
            raise ValueError(f"robot must be in [0, {len(self.core.names)}), got {robot}")
        self.robot = robot
        self.robot_name = self.core.names[robot]
        self.action_type = action_type
        self.observation_space = observation_space()  # type: ignore[assignment]
        if action_type == "velocity":
            self.core.velocity_robot = self.robot_name
            self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        else:
            self.action_space = action_space()
        self._mask = np.ones(action_space().n, np.int8)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, NDArray[Any]], dict[str, Any]]:
        """Start an episode: ``seed`` picks it; without one, the env's ``np_random`` does."""
        super().reset(seed=seed)
        episode = int(seed) if seed is not None else int(self.np_random.integers(2**31 - 1))
        obs, info = self.core.reset(episode)
        return self._out(obs, info)

    def _out(self, obs: list[dict[str, NDArray[Any]]], info: dict[str, Any]
             ) -> tuple[dict[str, NDArray[Any]], dict[str, Any]]:
        mine = obs[self.robot]
        self._mask = mine["action_mask"]
        return mine, {**info, "action_mask": mine["action_mask"]}

    def step(self, action: Any) -> tuple[dict[str, NDArray[Any]], SupportsFloat, bool, bool,
                                         dict[str, Any]]:
        """The learning robot's slot choice (or velocity); one simulator step."""
        if self.action_type == "velocity":
            a = np.clip(np.asarray(action, dtype=np.float64).reshape(2), -1.0, 1.0)
            agent = self.core.spec.agents[self.robot]
            self.core.set_velocity(max(0.0, float(a[0])) * agent.max_speed_mps,
                                   float(a[1]) * agent.max_yaw_rate_rps)
            out = self.core.step({})
        else:
            out = self.core.step({self.robot_name: int(action)})
        obs, info = self._out(out.observations, out.info)
        return obs, out.reward, out.terminated, out.truncated, info

    def action_masks(self) -> NDArray[np.bool_]:
        """The valid slots now (``MaskablePPO`` calls this)."""
        return np.asarray(self._mask, dtype=bool)
