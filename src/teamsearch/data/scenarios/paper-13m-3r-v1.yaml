# Kim, Gupta & Sentis, "Search Time": the 13 m x 13 m area with rectangular obstacles, three robots
# at 1 m/s. Starts and target are drawn from the run's seed.
id: paper-13m-3r-v1
description: "Paper 13 m x 13 m area, 3 robots at 1 m/s, static target (one-time search)"
world: {builtin: paper-13m}
agents_count: 3
agent_defaults: {max_speed_mps: 1.0, fov_half_width_m: 2.0, range_m: 3.0}
target: {motion: static}
mode: one-time
max_time_s: 400
dt_s: 0.2
replan_period_s: 2.0
