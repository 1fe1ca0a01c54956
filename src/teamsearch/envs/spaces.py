"""The observation and action spaces of one robot, and the scenario options of both envs."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from teamsearch.envs.core import RewardConfig, SearchCore
from teamsearch.planning.policy import K_CANDIDATES, OBSERVATION_BOUNDS, OBSERVATION_SHAPES
from teamsearch.sim.config import ScenarioSpec

__all__ = ["action_space", "build_core", "observation_space", "resolve_options"]


def observation_space() -> spaces.Dict:
    """One robot's observation (see :mod:`teamsearch.planning.policy`): float32 boxes, and
    ``action_mask`` an int8 box of 0/1."""
    boxes: dict[str, spaces.Space[Any]] = {}
    for key, shape in OBSERVATION_SHAPES.items():
        lo, hi = OBSERVATION_BOUNDS[key]
        dtype = np.int8 if key == "action_mask" else np.float32
        boxes[key] = spaces.Box(lo, hi, shape, dtype)
    return spaces.Dict(boxes)


def action_space() -> spaces.Discrete:
    """One robot's action: a candidate slot, ``Discrete(K_CANDIDATES)``."""
    return spaces.Discrete(K_CANDIDATES)


def resolve_options(scenario: str | ScenarioSpec, *, agents: int | None = None,
                    start: str | None = None, max_time_s: float | None = None,
                    resolution_m: float | None = None, rewards: RewardConfig | dict[str, float]
                    | None = None) -> tuple[ScenarioSpec, RewardConfig]:
    """The scenario (a spec, a registered id, a scenario file, a map file or a suite cell
    ``<suite>/<world>/<start>``, with a team size, start mode and time limit) and the rewards
    (a :class:`RewardConfig` or a mapping of its fields)."""
    from teamsearch.experiments.episode import resolve_scenario, with_max_time, with_team_size

    if isinstance(scenario, ScenarioSpec):
        spec = scenario if agents is None else with_team_size(scenario, agents)
        if start is not None:
            spec = spec.with_start_mode(start)  # type: ignore[arg-type]
        if max_time_s is not None:
            spec = with_max_time(spec, max_time_s)
    else:
        spec = resolve_scenario(scenario, agents, max_time_s, start, resolution_m)
    if isinstance(rewards, dict):
        unknown = sorted(set(rewards) - set(RewardConfig.__dataclass_fields__))
        if unknown:
            raise ValueError(f"unknown reward terms {unknown}; "
                             f"known: {sorted(RewardConfig.__dataclass_fields__)}")
        rewards = RewardConfig(**rewards)
    return spec, rewards or RewardConfig()


def build_core(scenario: str | ScenarioSpec = "paper-13m-3r-v1", *, agents: int | None = None,
               start: str | None = None, max_time_s: float | None = None,
               resolution_m: float | None = None, planner: str = "hierarchical",
               rewards: RewardConfig | dict[str, float] | None = None,
               max_steps: int | None = None, decisions_only: bool = False,
               render_mode: str | None = None) -> SearchCore:
    """The episode loop of both environments from their options.

    Args:
        scenario: a registered scenario id, a scenario file, a map file, a suite cell or a
            :class:`ScenarioSpec` (default ``paper-13m-3r-v1``).
        agents: team size (robots copied/trimmed as ``--agents`` does), or None.
        start: ``entry`` or ``random`` start mode override, or None.
        max_time_s: simulated time limit override, or None.
        resolution_m: cell side of a bare map file, or None.
        planner: the base planner that scores the candidates.
        rewards: a :class:`RewardConfig` or a mapping of its fields.
        max_steps: truncate after this many simulator steps, or None.
        decisions_only: one step runs on to the next decision (the form to train on; see
            :mod:`teamsearch.envs.core`).
        render_mode: None (rendering is the viz layer's: ``teamsearch run`` draws episodes).
    """
    if render_mode is not None:
        raise ValueError(f"render_mode {render_mode!r} is not supported (use None)")
    spec, reward_cfg = resolve_options(scenario, agents=agents, start=start,
                                       max_time_s=max_time_s, resolution_m=resolution_m,
                                       rewards=rewards)
    return SearchCore(spec, planner=planner, rewards=reward_cfg, max_steps=max_steps,
                      decisions_only=decisions_only)
