# The paper's continuous search: a moving target in the 13 m area; the map's certainty decays
# back toward unknown so the robots keep revisiting. The robots assume a random walk while the
# target really moves at constant velocity, reflecting off walls.
id: paper-13m-3r-continuous-v1
description: "Paper 13 m area, 3 robots, constant-velocity target, continuous search with decay"
world: {builtin: paper-13m}
agents_count: 3
agent_defaults: {max_speed_mps: 1.0, fov_half_width_m: 2.0, range_m: 3.0}
target: {motion: constant-velocity, speed_mps: 0.3}
belief_motion: {model: random-walk, speed_sigma_mps: 0.3}
mode: continuous
decay_half_life_s: 30
max_time_s: 200
dt_s: 0.2
replan_period_s: 2.0
