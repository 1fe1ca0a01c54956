# Issue 16, item 3, on a real floor plan: HouseExpo house 4244ce (0.1 m cells), 3 robots, four
# static targets at random cells, goal: all (compare with --mode coverage on this scenario).
id: multi-target-houseexpo-4244ce-3r-v1
description: "HouseExpo 4244ce, 3 robots, 4 static targets, find all (one-time)"
world: {data_map: floorplans/houseexpo_png/4244ce9026a4eb5e1dff61d805612849.png}
resolution_m: 0.1
agents_count: 3
targets: [{motion: static}, {motion: static}, {motion: static}, {motion: static}]
goal: all
mode: one-time
max_time_s: 600
dt_s: 0.2
replan_period_s: 2.0
