# Issue 16, item 1: a specific person among look-alikes on the paper's 25 m world. Ten people
# walk between random waypoints; the detector gives each person in view an identity score
# (look-alikes ~ N(0.5, 0.15), the person sought ~ N(0.8, 0.15), truncated to [0, 1]); the find
# is the first track whose posterior of being the target reaches confirm_probability.
id: crowd-25m-3r-v1
description: "Paper 25 m area, 3 robots, the target among 10 walking look-alikes (one-time)"
world: {builtin: paper-25m}
agents_count: 3
agent_defaults: {max_speed_mps: 1.0, fov_half_width_m: 2.0, range_m: 3.0}
target: {motion: static, score: {mean: 0.8, sigma: 0.15}}
crowd: {count: 10, motion: random-waypoints, speed_mps: 0.3,
        look_alike: {mean_score: 0.5, sigma: 0.15}}
search: {confirm_probability: 0.998}
mode: one-time
max_time_s: 400
dt_s: 0.2
replan_period_s: 2.0
