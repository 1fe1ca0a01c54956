# Issue 16, item 2: an evasive target on the paper's 25 m world. It flees the nearest robot it
# sees (line of sight on the true map, within 5 m) at half the robots' speed, and otherwise
# wanders between random waypoints; the robots assume a random walk at its speed. Continuous
# search: once it is found the team tracks it (the session converges on the belief's mean).
id: evasive-25m-3r-v1
description: "Paper 25 m area, 3 robots at 1 m/s, an evader at 0.5 m/s, continuous search"
world: {builtin: paper-25m}
agents_count: 3
agent_defaults: {max_speed_mps: 1.0, fov_half_width_m: 2.0, range_m: 3.0}
target: {motion: evasive, speed_mps: 0.5, view_range_m: 5.0}
belief_motion: {model: random-walk, speed_sigma_mps: 0.5}
mode: continuous
decay_half_life_s: 30
max_time_s: 300
dt_s: 0.2
replan_period_s: 2.0
