"""ROS 2 adapter: search server, decentralised agents and simulated robots over ROS.

The only package of teamsearch that imports rclpy (install ``teamsearch[ros]`` or use a system
ROS 2). Entry points are the ``teamsearch ros ...`` subcommands (:mod:`teamsearch.ros.cli`);
the pieces that need no running ROS graph are :mod:`~teamsearch.ros.params` (the parameters
file), :mod:`~teamsearch.ros.messages` (validation and conversion),
:mod:`~teamsearch.ros.ratelimit` and :mod:`~teamsearch.ros.core` (the search state).
See docs/ros.md.
"""
