# The search-quality suite of issue 8: unseen building maps, split BY WORLD into a `tune` half
# (tune the planners on it) and a `report` half (the only figures that go in the README).
# A suite's behaviour never changes under the same id: a change gets a new version.
# Every world is a scenario (a registered id, or an inline scenario mapping with the keys of
# `teamsearch.sim.config`); its robots are copied/trimmed to each team size (`--agents`),
# and each start mode is applied as `--start` would.
id: quality-v1
description: "Search quality on unseen buildings: 17 worlds (8 tune / 9 report), 1-10 robots, entry and random starts"
planners: [hierarchical, paper, independent, nearest-frontier, coordinated-frontier, lawnmower,
           random-frontier]
frontier_baselines: [nearest-frontier, coordinated-frontier]   # "the best frontier baseline"
agents: [1, 3, 5]
starts: [entry, random]
episodes: 30
seed: 0
quick:                       # for tuning: a few tune worlds, minutes on 2 cores
  worlds: [house-1eb932, tb3-world, paper-13m]
  agents: [3]
  starts: [entry]
  episodes: 6
  planners: [hierarchical, paper, nearest-frontier, coordinated-frontier]
worlds:
  # ------------------------------------------------------------------ tune
  - name: house-1eb932
    split: tune
    scenario: &house
      world: {data_map: floorplans/houseexpo_png/1eb932a28c3b80449c06b59a35fbf549.png}
      resolution_m: 0.1
      agents_count: 3
      max_time_s: 400
      dt_s: 0.2
  - name: house-4244ce
    split: tune
    scenario:
      <<: *house
      world: {data_map: floorplans/houseexpo_png/4244ce9026a4eb5e1dff61d805612849.png}
  - name: house-4fe59c
    split: tune
    scenario:
      <<: *house
      world: {data_map: floorplans/houseexpo_png/4fe59c031b761e642e2e1d66b0c68dcc.png}
  - name: tb3-world
    split: tune
    scenario: &tb3
      world: {data_map: rosmaps/turtlebot3_world/map.yaml}
      agent_defaults: {max_speed_mps: 0.22, max_yaw_rate_rps: 2.0, radius_m: 0.1,
                       fov_half_width_m: 0.8, range_m: 1.5}
      agents_count: 3
      max_time_s: 300
      dt_s: 0.2
  - name: depot
    split: tune
    scenario:
      world: {data_map: rosmaps/nav2_bringup/depot.yaml}
      resolution_m: 0.1
      agents_count: 3
      max_time_s: 400
      dt_s: 0.2
  - name: lse-arena
    split: tune
    scenario:
      world: {data_map: rosmaps/lse_arena/lse_arena.yaml}
      agent_defaults: {max_speed_mps: 0.3, radius_m: 0.1, fov_half_width_m: 0.6, range_m: 1.0}
      agents_count: 3
      max_time_s: 200
      dt_s: 0.2
  - name: 8room
    split: tune
    scenario:
      # 4 x 4 rooms of Moving AI room/8room_000 at 1 m per cell: 7 m rooms, 1 m doors
      world: {data_map: movingai/room/8room_000.map,
              crop: {x_min_m: 0, y_min_m: 0, x_max_m: 33, y_max_m: 33}}
      resolution_m: 1.0
      agents_count: 3
      max_time_s: 400
      dt_s: 0.2
  - name: paper-13m
    split: tune
    scenario: paper-13m-3r-v1
  # ------------------------------------------------------------------ report
  - name: house-5c4be7
    split: report
    scenario:
      <<: *house
      world: {data_map: floorplans/houseexpo_png/5c4be780b96b712ac871b4812ed81222.png}
  - name: house-68a295
    split: report
    scenario:
      <<: *house
      world: {data_map: floorplans/houseexpo_png/68a295672614b984936fc05b8e7ee6a4.png}
  - name: house-690efa
    split: report
    scenario:
      <<: *house
      world: {data_map: floorplans/houseexpo_png/690efad68335f9f8e7f2afcc6fb9176f.png}
  - name: tb3-sandbox
    split: report
    scenario:
      <<: *tb3
      world: {data_map: rosmaps/nav2_bringup/tb3_sandbox.yaml}
  - name: willow
    split: report
    scenario:
      # the Willow Garage office SLAM map, cropped to its known area, at 0.2 m per cell; its
      # 303 x 283 cells searched without coarsening (at the default cap the coarse search
      # grid closes its doors: every planner ended `exhausted` at 14 % coverage)
      world: {data_map: rosmaps/willow_garage/willow-2010-02-18-0.10.yaml}
      resolution_m: 0.2
      planner: {max_search_cells: 100000}
      agents_count: 3
      max_time_s: 600
      dt_s: 0.2
  - name: arena2
    split: report
    scenario: movingai-arena2-4r-v1
  - name: paper-25m
    split: report
    scenario: paper-25m-5r-v1
  - name: paper-35m
    split: report
    scenario: paper-35m-10r-v1
    agents: [1, 3, 5, 10]
  - name: apartment
    split: report
    scenario: apartment-2r-v1   # the heterogeneous team (1.0 + 0.3 m/s) at 2; copies of the HSR beyond
    agents: [1, 2, 3, 5]
