# Issue 16, item 3: several targets. Four static targets at random free cells of the paper's
# 25 m world, 3 robots; the episode ends when all four were found (goal: all). Compare its time
# with the same team's time to 95 % coverage (`--mode coverage` on this scenario).
id: multi-target-25m-3r-v1
description: "Paper 25 m area, 3 robots, 4 static targets, find all (one-time)"
world: {builtin: paper-25m}
agents_count: 3
agent_defaults: {max_speed_mps: 1.0, fov_half_width_m: 2.0, range_m: 3.0}
targets: [{motion: static}, {motion: static}, {motion: static}, {motion: static}]
goal: all
mode: one-time
max_time_s: 600
dt_s: 0.2
replan_period_s: 2.0
