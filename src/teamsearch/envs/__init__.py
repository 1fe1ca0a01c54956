"""teamsearch.envs: learned search, trained over the same search session and simulator.

* :func:`parallel_env` — a PettingZoo ``ParallelEnv``, one agent per robot;
* ``gymnasium.make("teamsearch/Search-v0", **options)`` — a Gymnasium ``Env`` in which the
  agent is one robot of the team (its teammates follow the base planner), registered when
  this module is imported (or with ``gymnasium.make("teamsearch.envs:teamsearch/Search-v0")``).

Actions choose among the base planner's ranked candidate goals (``Discrete(8)``, with an
``action_mask``); paths and control stay the planner's and the controller's. The spaces are
documented in :mod:`teamsearch.planning.policy`, the episode loop in
:mod:`teamsearch.envs.core`. Needs ``gymnasium`` and ``pettingzoo``.

>>> import gymnasium, teamsearch.envs
>>> env = gymnasium.make("teamsearch/Search-v0", scenario="paper-13m-2r-v1")
>>> obs, info = env.reset(seed=1)
>>> sorted(obs), obs["local"].shape, int(info["action_mask"].sum()) > 1
(['action_mask', 'candidates', 'global', 'local', 'state', 'teammates'], (3, 16, 16), True)
"""

from __future__ import annotations

import gymnasium

from teamsearch.envs.core import RewardConfig, SearchCore
from teamsearch.envs.gym_env import SearchEnv
from teamsearch.envs.parallel import SearchParallelEnv, parallel_env
from teamsearch.envs.spaces import action_space, observation_space

__all__ = [
    "ENV_ID",
    "RewardConfig",
    "SearchCore",
    "SearchEnv",
    "SearchParallelEnv",
    "action_space",
    "observation_space",
    "parallel_env",
]

ENV_ID = "teamsearch/Search-v0"
"""The Gymnasium id of :class:`SearchEnv`."""

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="teamsearch.envs.gym_env:SearchEnv")
