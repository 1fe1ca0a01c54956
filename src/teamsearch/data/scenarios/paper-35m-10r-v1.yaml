# The paper's n-agent case: 10 robots in a 35 m x 35 m area with rectangular obstacles.
id: paper-35m-10r-v1
description: "Paper 35 m x 35 m area, 10 robots at 1 m/s, static target (one-time search)"
world: {builtin: paper-35m}
agents_count: 10
agent_defaults: {max_speed_mps: 1.0, fov_half_width_m: 2.0, range_m: 3.0}
target: {motion: static}
mode: one-time
max_time_s: 400
dt_s: 0.2
replan_period_s: 2.0
