# The paper's n-agent case: 5 robots in a 25 m x 25 m area with rectangular obstacles.
id: paper-25m-5r-v1
description: "Paper 25 m x 25 m area, 5 robots at 1 m/s, static target (one-time search)"
world: {builtin: paper-25m}
agents_count: 5
agent_defaults: {max_speed_mps: 1.0, fov_half_width_m: 2.0, range_m: 3.0}
target: {motion: static}
mode: one-time
max_time_s: 400
dt_s: 0.2
replan_period_s: 2.0
