# Issue 16, item 1: the detector-triggered baseline of crowd-houseexpo-1eb932-3r-v1 (the same crowd
# of 10 walking look-alikes; found = the first report scoring >= 0.8, the target's mean). Not
# registered: run it as a file, `teamsearch bench benchmarks/scenarios/<this file>`.
id: crowd-houseexpo-1eb932-3r-triggered
description: "HouseExpo 1eb932, 3 robots, 10 look-alikes; found = first score >= 0.8 (baseline)"
world: {data_map: floorplans/houseexpo_png/1eb932a28c3b80449c06b59a35fbf549.png}
resolution_m: 0.1
agents_count: 3
target: {motion: static, score: {mean: 0.8, sigma: 0.15}}
crowd: {count: 10, motion: random-waypoints, speed_mps: 0.3,
        look_alike: {mean_score: 0.5, sigma: 0.15}}
search: {confirm_score: 0.8}
mode: one-time
max_time_s: 400
dt_s: 0.2
replan_period_s: 2.0
