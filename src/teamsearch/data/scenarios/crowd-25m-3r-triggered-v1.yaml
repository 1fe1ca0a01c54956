# Issue 16, item 1: the detector-triggered baseline of crowd-25m-3r-v1 — the same crowd of 10
# walking look-alikes, but the find is the first report whose identity score reaches 0.8 (the
# target's mean), as a plain system that trusts its detector above a threshold would call it.
id: crowd-25m-3r-triggered-v1
description: "Paper 25 m area, 3 robots, 10 look-alikes; found = first score >= 0.8 (baseline)"
world: {builtin: paper-25m}
agents_count: 3
agent_defaults: {max_speed_mps: 1.0, fov_half_width_m: 2.0, range_m: 3.0}
target: {motion: static, score: {mean: 0.8, sigma: 0.15}}
crowd: {count: 10, motion: random-waypoints, speed_mps: 0.3,
        look_alike: {mean_score: 0.5, sigma: 0.15}}
search: {confirm_score: 0.8}
mode: one-time
max_time_s: 400
dt_s: 0.2
replan_period_s: 2.0
