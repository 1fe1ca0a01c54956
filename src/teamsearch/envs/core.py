"""The search loop both environments share: a :class:`Simulator` whose goals a policy picks.

Every environment step is one simulator step (``dt_s`` of simulated time). Whenever the
simulator replans the team (a robot arrived, got stuck or is blocked, the replan period ran
out), the base planner's candidates fill each robot's :data:`K_CANDIDATES` slots and the
*next* step's actions choose among them (:func:`teamsearch.planning.policy.choose`), before
any robot moves: the chosen paths are applied at the pose the candidates were planned from.
Between two plans only slot 0 (keep the current goal) is valid, and any action keeps it.
An action naming an empty slot also keeps slot 0 (the base planner's choice), so
unmasked random actions are safe.

With ``decisions_only`` one environment step runs the simulator on to the next plan (or the
episode's end) and sums the rewards on the way, so every step is a decision: the form to
train on (no step is spent where the only valid action is "keep going").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from teamsearch.control.clearance import ClearanceField
from teamsearch.control.controller import ControlCommand
from teamsearch.control.unicycle import UnicycleState
from teamsearch.planning.policy import K_CANDIDATES, observe
from teamsearch.planning.types import TeamPlan
from teamsearch.sim.config import AgentSpec, ScenarioSpec
from teamsearch.sim.simulator import ControllerFactory, Simulator, default_controller

__all__ = ["RewardConfig", "SearchCore", "StepOutcome", "VelocityController"]

Observation = dict[str, NDArray[Any]]


@dataclass(frozen=True)
class RewardConfig:
    """The team reward of one step: the sum of these terms (each weight may be 0).

    Attributes:
        information: weight of the information gained: the drop, over the step, of the
            planner's value map (``max(H, 1 − searched)`` summed over the unsearched cells,
            bits), as a share of its value at the start: about 1 over a whole search.
        detection: reward when the target is first truly detected.
        time_per_s: reward per simulated second (negative: a time penalty).
        collision: reward per move rejected by the true map (negative: a penalty).
    """

    information: float = 1.0
    detection: float = 1.0
    time_per_s: float = -0.02
    collision: float = -0.5

    def __post_init__(self) -> None:
        for key in ("information", "detection", "time_per_s", "collision"):
            v = getattr(self, key)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ValueError(f"rewards.{key} must be a finite number, got {v!r}")


@dataclass(frozen=True)
class StepOutcome:
    """What one core step returns: observations (rank order), the team reward and the end."""

    observations: list[Observation]
    reward: float
    terminated: bool
    truncated: bool
    info: dict[str, Any]


class VelocityController:
    """The controller of a robot driven by direct ``(v, ω)`` actions: :meth:`command` returns
    the last :meth:`set_command`, held to the robot's speed, yaw-rate and acceleration limits
    (the true map still rejects a move into a wall: a collision). The planner's paths are
    ignored; the robot never asks for a replan."""

    def __init__(self, agent: AgentSpec, dt_s: float) -> None:
        self.agent = agent
        self.dt_s = dt_s
        self._v = 0.0
        self._omega = 0.0

    def set_command(self, v_mps: float, omega_rps: float) -> None:
        """The speed and yaw rate wanted from the next step on."""
        self._v, self._omega = float(v_mps), float(omega_rps)

    def set_path(self, waypoints_xy: NDArray[np.float64]) -> None:
        """Paths are not followed."""

    def command(self, state: UnicycleState, clearance: ClearanceField,
                others_xy: NDArray[np.float64]) -> ControlCommand:
        """The wanted ``(v, ω)`` within the limits reachable from ``state`` in one step."""
        a = self.agent
        dv, dw = a.max_accel_mps2 * self.dt_s, a.max_yaw_accel_rps2 * self.dt_s
        v = min(max(self._v, state.v_mps - dv, 0.0), state.v_mps + dv, a.max_speed_mps)
        w = min(max(self._omega, state.omega_rps - dw, -a.max_yaw_rate_rps),
                state.omega_rps + dw, a.max_yaw_rate_rps)
        return ControlCommand(v, w, "track", False, False, 0)


def _to_int8_mask(obs: Observation) -> Observation:
    obs["action_mask"] = obs["action_mask"].astype(np.int8)
    return obs


class SearchCore:
    """One seeded search episode stepped by slot choices.

    Args:
        spec: the scenario (with its team).
        planner: the base planner's registered name (it scores the candidates).
        rewards: the reward terms.
        max_steps: truncate after this many simulator steps (None: the scenario's
            ``max_time_s``).
        decisions_only: each :meth:`step` runs on to the next decision (see the module).
        velocity_robot: the name of a robot driven by :meth:`set_velocity` (a
            :class:`VelocityController`) instead of its paths, or None.
    """

    def __init__(self, spec: ScenarioSpec, *, planner: str = "hierarchical",
                 rewards: RewardConfig | None = None, max_steps: int | None = None,
                 decisions_only: bool = False, velocity_robot: str | None = None) -> None:
        if max_steps is not None and max_steps < 1:
            raise ValueError(f"max_steps must be >= 1, got {max_steps}")
        self.spec = spec
        self.planner = planner
        self.rewards = rewards or RewardConfig()
        self.max_steps = max_steps
        self.decisions_only = bool(decisions_only)
        self.names = tuple(a.name for a in spec.agents)
        if velocity_robot is not None and velocity_robot not in self.names:
            raise ValueError(f"velocity_robot {velocity_robot!r} is not one of {self.names}")
        self.velocity_robot = velocity_robot
        self.velocity: VelocityController | None = None
        self._sim: Simulator | None = None
        self._pending: TeamPlan | None = None
        self._value0 = 1.0
        self._value = 0.0

    @property
    def sim(self) -> Simulator:
        """The simulator (after :meth:`reset`)."""
        if self._sim is None:
            raise RuntimeError("call reset() first")
        return self._sim

    def reset(self, seed: int) -> tuple[list[Observation], dict[str, Any]]:
        """Start episode ``seed`` (the same seed gives the same episode)."""
        if self._sim is None:
            self._sim = Simulator(self.spec, self.planner, seed,
                                  controller_factory=self._controllers())
        else:
            self._sim.reset(seed)
        sim = self._sim
        self._pending = self._decision(replanned=sim.last_plan is not None)
        obs, value = self._observe()
        self._value0 = max(value, 1e-9)
        self._value = value
        return obs, self._info(0.0)

    def _controllers(self) -> ControllerFactory:
        def make(agent: AgentSpec, spec: ScenarioSpec) -> Any:
            if agent.name == self.velocity_robot:
                self.velocity = VelocityController(agent, spec.dt_s)
                return self.velocity
            return default_controller(agent, spec)

        return make

    def set_velocity(self, v_mps: float, omega_rps: float) -> None:
        """The ``velocity_robot``'s command for the next steps."""
        if self.velocity is None:
            raise RuntimeError("no velocity_robot (or reset() not called)")
        self.velocity.set_command(v_mps, omega_rps)

    def _decision(self, *, replanned: bool) -> TeamPlan | None:
        sim = self.sim
        if not replanned or sim.done or sim.session.tracking():
            return None
        return sim.last_plan

    def _observe(self) -> tuple[list[Observation], float]:
        sim = self.sim
        view = sim.planning_view()
        plan = self._pending if self._pending is not None else sim.last_plan
        obs = observe(view, sim.robot_states(), plan, decision=self._pending is not None)
        return [_to_int8_mask(o) for o in obs], float(view.entropy_bits.sum())

    def step(self, actions: dict[str, int]) -> StepOutcome:
        """Apply the robots' slot choices (name → slot; missing: 0), then one simulator step
        (with ``decisions_only``: steps up to the next decision)."""
        from teamsearch.planning.policy import choose

        sim = self.sim
        if sim.done and sim.steps == 0:  # the target was in view at the start: over at once
            obs, _ = self._observe()
            return StepOutcome(obs, 0.0, True, False, self._info(sim.time_s))
        if sim.done or self._over():
            raise RuntimeError("the episode is over; call reset()")
        if self._pending is not None:
            picks = {n: int(a) for n, a in actions.items() if 0 < int(a) < K_CANDIDATES}
            if picks:
                sim.apply_plan(choose(self._pending, picks), reason="policy")
        r = self.rewards
        reward = 0.0
        while True:
            found_before = sim.found
            info = sim.step()
            self._pending = self._decision(replanned=info.replanned)
            reward += r.time_per_s * self.spec.dt_s + r.collision * info.collisions
            if sim.found and not found_before:
                reward += r.detection
            if not self.decisions_only or self._pending is not None or sim.done or self._over():
                break
            # between decisions the value map is only needed for the reward: sum it here
            value = float(sim.planning_view().entropy_bits.sum())
            reward += r.information * (self._value - value) / self._value0
            self._value = value
        obs, value = self._observe()
        reward += r.information * (self._value - value) / self._value0
        self._value = value
        terminated = sim.done and sim.end_reason != "max-time"
        truncated = (sim.done and not terminated) or (self._over() and not sim.done)
        return StepOutcome(obs, float(reward), bool(terminated), bool(truncated),
                           self._info(info.time_s))

    def _over(self) -> bool:
        return self.max_steps is not None and self.sim.steps >= self.max_steps

    def _info(self, time_s: float) -> dict[str, Any]:
        sim = self.sim
        return {"time_s": time_s, "found": sim.found, "coverage": sim.coverage,
                "decision": self._pending is not None,
                "end_reason": sim.end_reason or ("max-steps" if self._over() else "")}
