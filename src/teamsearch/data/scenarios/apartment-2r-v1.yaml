# The paper's experiment: the 20 m x 10 m Anna Hiss Gymnasium apartment, a Unitree A1
# quadruped (1.0 m/s, leader) and a Toyota HSR mobile manipulator (0.3 m/s) with different
# sensor coverages.
id: apartment-2r-v1
description: "20 m x 10 m apartment: A1 quadruped 1.0 m/s + HSR manipulator 0.3 m/s"
world: {builtin: apartment-20x10}
agents:
  - {name: a1, rank: 1, max_speed_mps: 1.0, max_yaw_rate_rps: 1.5, max_accel_mps2: 1.0,
     radius_m: 0.25, fov_half_width_m: 2.0, range_m: 4.0, detection_probability: 0.95}
  - {name: hsr, rank: 2, max_speed_mps: 0.3, max_yaw_rate_rps: 0.8, max_accel_mps2: 0.3,
     max_yaw_accel_rps2: 1.5, radius_m: 0.22, fov_half_width_m: 1.5, range_m: 3.0,
     detection_probability: 0.9}
target: {motion: static}
mode: one-time
max_time_s: 400
dt_s: 0.2
replan_period_s: 2.0
