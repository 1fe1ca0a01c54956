# Issue 16, item 1, on a real floor plan: HouseExpo house 4244ce (0.1 m cells), 3 robots, the
# person sought (identity scores ~ N(0.8, 0.15)) among 10 look-alikes (~ N(0.5, 0.15)) walking
# between random waypoints at 0.3 m/s; found = a track confirmed at confirm_probability.
id: crowd-houseexpo-4244ce-3r-v1
description: "HouseExpo 4244ce, 3 robots, the target among 10 walking look-alikes (one-time)"
world: {data_map: floorplans/houseexpo_png/4244ce9026a4eb5e1dff61d805612849.png}
resolution_m: 0.1
agents_count: 3
target: {motion: static, score: {mean: 0.8, sigma: 0.15}}
crowd: {count: 10, motion: random-waypoints, speed_mps: 0.3,
        look_alike: {mean_score: 0.5, sigma: 0.15}}
mode: one-time
max_time_s: 400
dt_s: 0.2
replan_period_s: 2.0
