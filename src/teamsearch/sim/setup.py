"""What a scenario's robots run with: each robot's DWA controller and the belief's motion model,
built from the frozen specs (the simulator's set-up; :mod:`teamsearch.envs` uses them too)."""

from __future__ import annotations

from teamsearch.belief import ConstantVelocityMotion, RandomWalkMotion, StaticMotion
from teamsearch.belief.motion import MotionModel
from teamsearch.control import Controller, DWAConfig, DWAController
from teamsearch.sim.specs import AgentSpec, ScenarioSpec

__all__ = ["default_controller", "motion_model"]


def default_controller(agent: AgentSpec, spec: ScenarioSpec) -> Controller:
    """A :class:`DWAController` from the agent's limits and the scenario's control tuning."""
    c = spec.control
    cfg = DWAConfig(
        max_speed_mps=agent.max_speed_mps,
        max_yaw_rate_rps=agent.max_yaw_rate_rps,
        max_accel_mps2=agent.max_accel_mps2,
        max_yaw_accel_rps2=agent.max_yaw_accel_rps2,
        dt_s=spec.dt_s,
        predict_time_s=c.predict_time_s,
        v_samples=c.v_samples,
        omega_samples=c.omega_samples,
        heading_weight=c.heading_weight,
        clearance_weight=c.clearance_weight,
        speed_weight=c.speed_weight,
        progress_weight=c.progress_weight,
        robot_radius_m=agent.radius_m,
        safety_margin_m=c.safety_margin_m,
        predict_others=c.predict_others,
        # Rollout points at most (r + margin) apart keep a thin wall from slipping between
        # two of them.
        rollout_step_s=max(spec.dt_s, min(0.25, (agent.radius_m + c.safety_margin_m)
                                          / agent.max_speed_mps)),
    )
    res = spec.true_map.frame.resolution_m
    # The others are rolled out as still discs: grow them by how far they can move in a step.
    others_r = max(a.radius_m + a.max_speed_mps * spec.dt_s for a in spec.agents)
    return DWAController(cfg, lookahead_m=max(c.lookahead_m, 2 * res),
                         others_radius_m=others_r,
                         goal_tolerance_m=max(c.goal_tolerance_m, res),
                         stuck_steps=max(3, round(1.0 / spec.dt_s)),
                         rotate_steps=max(5, round(3.0 / spec.dt_s)),
                         escape_steps=max(3, round(1.5 / spec.dt_s)),
                         backup_steps=max(3, round(1.0 / spec.dt_s)),
                         progress_window_steps=max(10, round(8.0 / spec.dt_s)))


def motion_model(spec: ScenarioSpec) -> MotionModel:
    m = spec.belief_motion
    if m.model == "static":
        return StaticMotion(m.sigma_m)
    if m.model == "constant-velocity":
        return ConstantVelocityMotion(m.vx_mps, m.vy_mps, m.sigma_m)
    return RandomWalkMotion(m.speed_sigma_mps)
