"""How a team that tracks a localised target moves (continuous search, issue 16 item 2).

Two behaviours, chosen by :attr:`~teamsearch.session.SessionConfig.block_escapes`:

- **converge** (the paper's): every robot takes its shortest path to the belief's mean
  (:func:`~teamsearch.planning.track.plan_to_point`);
- **block escapes**: the robot nearest the mean keeps tracking it and every other robot goes
  to a cell the target could flee through, beyond the tracker's view, on the far side of the
  target (:func:`~teamsearch.planning.escape.escape_goals`); a robot with no such cell, or
  that cannot reach it, converges.

Either way, a robot that can reach neither keeps the planner's plan.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from teamsearch.belief import MotionModel, TargetBelief
from teamsearch.planning.escape import EscapeGoals, escape_goals
from teamsearch.planning.track import plan_to_point
from teamsearch.planning.types import PlannerConfig, PlanningView, RobotState, TeamPlan

__all__ = ["pursue"]


def pursue(
    view: PlanningView,
    states: Sequence[RobotState],
    plan: TeamPlan,
    belief: TargetBelief,
    motion: MotionModel,
    config: PlannerConfig,
    *,
    block_escapes: bool,
    horizon_s: float,
) -> tuple[TeamPlan, EscapeGoals | None]:
    """The tracking team's plan (module docstring) and the blocking cells it used (None when
    converging).

    ``plan`` is the planner's plan, kept for the robots that can reach no tracking goal.
    """
    frame = view.frame
    mean = belief.mean_xy()
    blocks = (escape_goals(view, states, belief.probabilities, motion, config,
                           horizon_s=horizon_s)
              if block_escapes and len(states) > 1 else None)
    by_name = {rp.robot: rp for rp in plan.plans}
    for state in states:
        cell = blocks.goal_of(state.name) if blocks is not None else None
        to_goal = None
        if cell is not None:
            goal = frame.cell_to_world(np.array([cell]))[0]
            to_goal = plan_to_point(view, state, (float(goal[0]), float(goal[1])), config)
        if to_goal is None or not to_goal.ok:
            to_goal = plan_to_point(view, state, mean, config)
        if to_goal.ok:
            by_name[state.name] = to_goal
    return replace(plan, plans=tuple(by_name.values())), blocks
