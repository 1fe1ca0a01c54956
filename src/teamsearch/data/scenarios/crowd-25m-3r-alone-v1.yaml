# Issue 16, item 1: the reference of crowd-25m-3r-v1 — the same person sought (identity scores
# ~ N(0.8, 0.15)), the same team and world, but nobody else in it: the find is still a
# confirmed track (search.confirm_probability), so the two times compare what the crowd costs.
id: crowd-25m-3r-alone-v1
description: "Paper 25 m area, 3 robots, the scored target with no look-alikes (one-time)"
world: {builtin: paper-25m}
agents_count: 3
agent_defaults: {max_speed_mps: 1.0, fov_half_width_m: 2.0, range_m: 3.0}
target: {motion: static, score: {mean: 0.8, sigma: 0.15}}
crowd: {count: 0}
search: {confirm_probability: 0.998}
mode: one-time
max_time_s: 400
dt_s: 0.2
replan_period_s: 2.0
