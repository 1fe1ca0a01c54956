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
# Travel cost w_c (bits per second of travel) about half of what the leader's sweep can
# observe, 0.5 · 2 · fov_half_width · speed / res² (bits/s): with the default 1 bit/s the
# utility IG − c barely depends on distance and robots dither between far goals
# (benchmarks/results/sim.md).
planner: {travel_cost_weight: 70}
