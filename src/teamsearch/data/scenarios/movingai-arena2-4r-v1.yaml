# Real benchmark map: Moving AI dao/arena2 (281 x 209 cells) at 0.2 m per cell.
id: movingai-arena2-4r-v1
description: "Moving AI dao/arena2 at 0.2 m/cell (56 m x 42 m), 4 robots at 1 m/s"
world: {data_map: movingai/dao/arena2.map}
resolution_m: 0.2
agents_count: 4
agent_defaults: {fov_half_width_m: 3.0, range_m: 4.5}
target: {motion: static}
mode: one-time
max_time_s: 600
dt_s: 0.2
replan_period_s: 2.0
