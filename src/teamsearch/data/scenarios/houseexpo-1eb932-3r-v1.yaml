# Real floor plan: a HouseExpo house (0.01 m pixels, downsampled to 0.1 m cells).
id: houseexpo-1eb932-3r-v1
description: "HouseExpo floor plan 1eb932a2, 3 robots at 1 m/s"
world: {data_map: floorplans/houseexpo_png/1eb932a28c3b80449c06b59a35fbf549.png}
resolution_m: 0.1
agents_count: 3
target: {motion: static}
mode: one-time
max_time_s: 400
dt_s: 0.2
replan_period_s: 2.0
