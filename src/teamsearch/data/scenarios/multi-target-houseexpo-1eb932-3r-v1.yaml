# Issue 16, item 3, on a real floor plan: HouseExpo house 1eb932 (0.1 m cells), 3 robots, four
# static targets at random cells, goal: all (compare with --mode coverage on this scenario).
id: multi-target-houseexpo-1eb932-3r-v1
description: "HouseExpo 1eb932, 3 robots, 4 static targets, find all (one-time)"
world: {data_map: floorplans/houseexpo_png/1eb932a28c3b80449c06b59a35fbf549.png}
resolution_m: 0.1
agents_count: 3
targets: [{motion: static}, {motion: static}, {motion: static}, {motion: static}]
goal: all
mode: one-time
max_time_s: 600
dt_s: 0.2
replan_period_s: 2.0
