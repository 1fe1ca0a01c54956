# teamsearch ROS 2 parameters for the paper's 13 m x 13 m area with three robots
# (scenario paper-13m-3r-v1). Used by:
#   teamsearch ros sim paper-13m-3r-v1 --params THIS     (simulated robots, publishes /clock)
#   teamsearch ros serve --params THIS                    (centralised search server)
#   teamsearch ros agent --name robot1 --rank 1 --params THIS   (one per robot, decentralised)
# `/**` is shared by every node; a section named after a node (teamsearch_server,
# teamsearch_agent, teamsearch_agent_<robot>, teamsearch_sim) overrides it for that node.
# Every key is checked: a typo is an error naming the key.
/**:
  ros__parameters:
    global_frame: map           # frame of the map, poses, plans, goals and detections
    use_sim_time: true          # follow /clock (published by `teamsearch ros sim`)
    robots:                     # keyed by robot name = its ROS namespace
      robot1:
        rank: 1                 # 1 = leader
        max_speed_mps: 1.0
        fov_half_width_m: 2.0   # half side of the square field of view
        range_m: 3.0
        radius_m: 0.2
        detection_probability: 0.95
        pose_type: PoseStamped  # /robot1/pose; Odometry -> /robot1/odom
      robot2:
        rank: 2
        max_speed_mps: 1.0
        fov_half_width_m: 2.0
        range_m: 3.0
        radius_m: 0.2
        detection_probability: 0.95
      robot3:
        rank: 3
        max_speed_mps: 1.0
        fov_half_width_m: 2.0
        range_m: 3.0
        radius_m: 0.2
        detection_probability: 0.95
    replan_period_s: 2.0        # replan at least this often (simulated seconds here)
    sense_period_s: 0.2         # fold the robots' fields of view into the maps this often
    goal_tolerance_m: 0.5
    replan_ahead_s: 1.0         # replan when a path has this long left at top speed (0: on arrival)
    pose_timeout_s: 3.0         # a robot silent this long is lost; its share goes to the others
    heartbeat_period_s: 0.5     # decentralised agents
    heartbeat_timeout_s: 2.0    # an agent silent this long: the ranks below move up
    plan_wait_timeout_s: 1.0    # a follower waits at most this long for its leaders' plans
    max_map_cells: 4000000      # larger OccupancyGrids are dropped with a warning
    planner:
      name: hierarchical        # teamsearch planners: hierarchical, nearest-frontier, ...
      config:                   # teamsearch.planning.PlannerConfig fields
        objective: occupancy
        horizon_s: 20.0
        sample_dt_s: 1.0
    belief:
      motion: static
    qos:
      sensor_reliability: best_effort   # pose and detection subscriptions
teamsearch_server:
  ros__parameters:
    publish_viz: true           # entropy_map, target_belief, candidates for RViz
