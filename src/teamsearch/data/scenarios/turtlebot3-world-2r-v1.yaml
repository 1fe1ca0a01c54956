# Real SLAM map: the TurtleBot3 world (ROS map_server YAML in ../shared/data); unknown cells
# are walls. Two TurtleBot3 Burgers (0.22 m/s, 0.105 m radius).
id: turtlebot3-world-2r-v1
description: "TurtleBot3 world SLAM map, 2 TurtleBot3 Burgers (0.22 m/s)"
world: {data_map: rosmaps/turtlebot3_world/map.yaml}
agent_defaults: {max_speed_mps: 0.22, max_yaw_rate_rps: 2.0, max_accel_mps2: 1.0,
                 radius_m: 0.1, fov_half_width_m: 0.8, range_m: 1.5}
agents_count: 2
target: {motion: static}
mode: one-time
max_time_s: 300
dt_s: 0.2
replan_period_s: 2.0
