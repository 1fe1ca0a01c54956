"""The Gymnasium ``Env`` ``teamsearch/Search-v0``: one learning robot in a planned team."""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from teamsearch.envs.spaces import action_space, build_core, observation_space
from teamsearch.sim.config import ScenarioSpec

__all__ = ["SearchEnv"]


class SearchEnv(gym.Env[dict[str, NDArray[Any]], np.int64]):
    """Target search where the agent is ONE robot (``robot``, default the leader) of the team:
    it picks that robot's candidate slot, while its teammates follow the base planner.

    A policy trained here is run on every robot by the ``policy:PATH`` planner (shared
    parameters). Observation, action, reward and episode end as in
    :class:`~teamsearch.envs.parallel.SearchParallelEnv`; ``info`` holds ``action_mask`` and
    :meth:`action_masks` returns it (for sb3-contrib's ``MaskablePPO``). The options are the
    parallel env's, plus ``robot``: the index, in rank order, of the learning robot.
    """

    metadata = {"render_modes": []}  # noqa: RUF012

    def __init__(self, scenario: str | ScenarioSpec = "paper-13m-3r-v1", *, robot: int = 0,
                 **options: Any) -> None:
        self.core = build_core(scenario, **options)
        if not 0 <= robot < len(self.core.names):
            raise ValueError(f"robot must be in [0, {len(self.core.names)}), got {robot}")
        self.robot = robot
        self.robot_name = self.core.names[robot]
        self.observation_space = observation_space()  # type: ignore[assignment]
        self.action_space = action_space()
        self._mask = np.ones(self.action_space.n, np.int8)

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
        """The learning robot's slot choice; one simulator step."""
        out = self.core.step({self.robot_name: int(action)})
        obs, info = self._out(out.observations, out.info)
        return obs, out.reward, out.terminated, out.truncated, info

    def action_masks(self) -> NDArray[np.bool_]:
        """The valid slots now (``MaskablePPO`` calls this)."""
        return np.asarray(self._mask, dtype=bool)
