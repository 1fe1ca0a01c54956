"""The PettingZoo ``ParallelEnv``: one agent per robot, all choosing at once."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from teamsearch.envs.spaces import action_space, build_core, observation_space
from teamsearch.sim.config import ScenarioSpec

__all__ = ["SearchParallelEnv", "parallel_env"]


class SearchParallelEnv(ParallelEnv[str, dict[str, Any], int]):  # type: ignore[misc]
    """Multi-robot target search, one agent per robot (named as the scenario's robots).

    Every agent observes its own :func:`~teamsearch.envs.spaces.observation_space` and acts
    with a candidate slot (``Discrete(8)``); all agents get the same team reward
    (:class:`~teamsearch.envs.core.RewardConfig`). The episode ends for every agent at once:
    ``terminations`` when the target is found (or the search is exhausted, or covered in
    coverage mode), ``truncations`` at the time limit or ``max_steps``. ``infos[agent]``
    carries ``action_mask``, ``time_s``, ``found``, ``coverage``, ``decision`` and
    ``end_reason``.

    Args:
        scenario: what to search (see :func:`~teamsearch.envs.spaces.build_core`).
        options: ``agents``, ``start``, ``max_time_s``, ``resolution_m``, ``planner``,
            ``rewards``, ``max_steps``, ``decisions_only``, ``render_mode`` (see
            :func:`~teamsearch.envs.spaces.build_core`).
    """

    metadata = {"name": "teamsearch_search_v0", "render_modes": [],  # noqa: RUF012
                "is_parallelizable": True}

    def __init__(self, scenario: str | ScenarioSpec = "paper-13m-3r-v1", **options: Any
                 ) -> None:
        self.render_mode = options.get("render_mode")
        self.core = build_core(scenario, **options)
        self.possible_agents = list(self.core.names)
        self.agents: list[str] = []
        self._obs_spaces = {a: observation_space() for a in self.possible_agents}
        self._act_spaces = {a: action_space() for a in self.possible_agents}
        self.observation_spaces = self._obs_spaces
        self.action_spaces = self._act_spaces
        self._rng = np.random.default_rng()

    def observation_space(self, agent: str) -> spaces.Space[Any]:
        """The agent's observation space."""
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space[Any]:
        """The agent's action space (the same object every call, so seeding it works)."""
        return self._act_spaces[agent]

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, dict[str, Any]], dict[str, dict[str, Any]]]:
        """Start an episode: ``seed`` picks it (the same seed, the same episode); without
        one the episode seed comes from the env's generator (seeded by the last seed)."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
            episode = int(seed)
        else:
            episode = int(self._rng.integers(2**31 - 1))
        obs, info = self.core.reset(episode)
        self.agents = list(self.possible_agents)
        return (dict(zip(self.agents, obs)),
                {a: {**info, "action_mask": o["action_mask"]} for a, o in zip(self.agents, obs)})

    def step(self, actions: dict[str, int]) -> tuple[
            dict[str, dict[str, Any]], dict[str, float], dict[str, bool], dict[str, bool],
            dict[str, dict[str, Any]]]:
        """Every agent's slot choice (missing agents keep slot 0)."""
        if not self.agents:
            raise RuntimeError("the episode is over; call reset()")
        out = self.core.step({a: int(v) for a, v in actions.items()})
        agents = self.agents
        obs = dict(zip(agents, out.observations))
        infos = {a: {**out.info, "action_mask": o["action_mask"]}
                 for a, o in zip(agents, out.observations)}
        rewards = {a: out.reward for a in agents}
        terms = {a: out.terminated for a in agents}
        truncs = {a: out.truncated for a in agents}
        if out.terminated or out.truncated:
            self.agents = []
        return obs, rewards, terms, truncs, infos

    def render(self) -> None:
        """No rendering here (``teamsearch run`` draws episodes)."""
        return None

    def close(self) -> None:
        """Nothing to release."""


def parallel_env(**options: Any) -> SearchParallelEnv:
    """A :class:`SearchParallelEnv` (PettingZoo's module convention), e.g.
    ``parallel_env(scenario="paper-13m-3r-v1", agents=2)``."""
    return SearchParallelEnv(**options)
