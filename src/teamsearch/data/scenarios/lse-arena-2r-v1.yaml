# Real SLAM map: the LSE arena (4 m x 3 m, ROS map_server YAML in ../shared/data).
id: lse-arena-2r-v1
description: "LSE arena SLAM map (4 m x 3 m), 2 small robots"
world: {data_map: rosmaps/lse_arena/lse_arena.yaml}
agent_defaults: {max_speed_mps: 0.3, radius_m: 0.1, fov_half_width_m: 0.6, range_m: 1.0}
agents_count: 2
target: {motion: static}
mode: one-time
max_time_s: 200
dt_s: 0.2
replan_period_s: 2.0
