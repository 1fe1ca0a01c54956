# Issue 16, item 2, on a real floor plan: HouseExpo house 1eb932 (0.1 m cells), 3 robots at
# 1 m/s, an evader at 0.5 m/s (flees the nearest robot it sees within 5 m, else wanders);
# continuous search, the belief spreading as a random walk at the evader's speed.
id: evasive-houseexpo-1eb932-3r-v1
description: "HouseExpo 1eb932, 3 robots, an evader at 0.5 m/s (continuous)"
world: {data_map: floorplans/houseexpo_png/1eb932a28c3b80449c06b59a35fbf549.png}
resolution_m: 0.1
agents_count: 3
target: {motion: evasive, speed_mps: 0.5, view_range_m: 5.0}
belief_motion: {model: random-walk, speed_sigma_mps: 0.5}
mode: continuous
max_time_s: 300
dt_s: 0.2
replan_period_s: 2.0
