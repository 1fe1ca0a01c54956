# The README's demo: a heterogeneous team (fast wide-view leader, medium, slow narrow-view
# follower), deployed together from the south-west corner, searches the paper's 13 m area for
# a static target at least 6 m away. Runs in a few seconds.
id: demo-3r-v1
description: "Demo: 3 heterogeneous robots (1.0 / 0.6 / 0.4 m/s) on the paper's 13 m area"
world: {builtin: paper-13m}
agents:
  - {name: scout, rank: 1, start_xy_m: [1.0, 0.75], start_theta_rad: 1.57,
     max_speed_mps: 1.0, fov_half_width_m: 2.0, range_m: 3.0, radius_m: 0.2}
  - {name: rover, rank: 2, start_xy_m: [2.0, 0.75], start_theta_rad: 1.57,
     max_speed_mps: 0.6, fov_half_width_m: 1.5, range_m: 2.5, radius_m: 0.25,
     max_accel_mps2: 0.6}
  - {name: crawler, rank: 3, start_xy_m: [3.0, 0.75], start_theta_rad: 1.57,
     max_speed_mps: 0.4, fov_half_width_m: 1.0, range_m: 2.0, radius_m: 0.2,
     max_accel_mps2: 0.5, false_alarm_probability: 0.002}
target: {motion: static, min_start_distance_m: 6.0}  # a real search, not a glance
mode: one-time
max_time_s: 300
dt_s: 0.2
replan_period_s: 2.0
