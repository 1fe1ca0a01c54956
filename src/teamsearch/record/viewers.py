"""Viewer configurations for the search topics: an RViz 2 config and a Foxglove layout.

Both show the same displays: the known map (``/map``), the entropy map and the target belief
(``/entropy_map``, ``/target_belief``, as cost maps), the searched layer, the true map
(``/truth/map``, hidden by default: what the robots did not know), every robot's pose, path,
goal and field of view in its figure colour, the candidate goals with their utilities and the
target estimate. The Foxglove layout adds the ``/events`` log.
"""

from __future__ import annotations

import json
from typing import Any

import yaml

from teamsearch.ros.params import RosParams

__all__ = ["foxglove_layout", "rviz_config"]


def _rgb(index: int) -> tuple[int, int, int]:
    from teamsearch.viz.palette import robot_color

    h = robot_color(index).lstrip("#")
    r, g, b = (int(h[k:k + 2], 16) for k in (0, 2, 4))
    return (r, g, b)


def _topic(name: str, latched: bool) -> dict[str, Any]:
    return {"Value": name, "Depth": 5, "History Policy": "Keep Last",
            "Reliability Policy": "Reliable",
            "Durability Policy": "Transient Local" if latched else "Volatile"}


def _map_display(name: str, topic: str, scheme: str, alpha: float, enabled: bool = True
                 ) -> dict[str, Any]:
    return {"Class": "rviz_default_plugins/Map", "Name": name, "Enabled": enabled,
            "Topic": _topic(topic, True), "Color Scheme": scheme, "Alpha": alpha,
            "Draw Behind": False}


def rviz_config(params: RosParams) -> str:
    """An RViz 2 (``.rviz``) config for the team in ``params``: Fixed Frame = the global
    frame, a top-down orthographic view."""
    displays: list[dict[str, Any]] = [
        {"Class": "rviz_default_plugins/Grid", "Name": "Grid", "Enabled": False},
        _map_display("Known map", "/map", "map", 1.0),
        _map_display("True map (ground truth)", "/truth/map", "map", 0.5, enabled=False),
        _map_display("Entropy (bright = unknown)", "/entropy_map", "costmap", 0.5),
        _map_display("Target belief", "/target_belief", "costmap", 0.6),
        _map_display("Searched", "/searched", "costmap", 0.4, enabled=False),
    ]
    for i, r in enumerate(params.ranked()):
        colour = "; ".join(str(c) for c in _rgb(i))
        displays += [
            {"Class": "rviz_default_plugins/Path", "Name": f"{r.name} plan", "Enabled": True,
             "Topic": _topic(r.resolved_plan_topic, True), "Color": colour, "Line Style": "Lines"},
            {"Class": "rviz_default_plugins/Pose", "Name": f"{r.name} pose", "Enabled": True,
             "Topic": _topic(r.resolved_pose_topic, False), "Color": colour,
             "Shape": "Arrow", "Shaft Length": 0.5, "Head Length": 0.2},
            {"Class": "rviz_default_plugins/Polygon", "Name": f"{r.name} field of view",
             "Enabled": True, "Topic": _topic(f"/{r.name}/fov", False), "Color": colour},
            {"Class": "rviz_default_plugins/Pose", "Name": f"{r.name} goal", "Enabled": True,
             "Topic": _topic(r.goal_topic, True), "Color": colour, "Shape": "Axes"},
        ]
    displays += [
        {"Class": "rviz_default_plugins/MarkerArray", "Name": "Candidate goals",
         "Enabled": True, "Topic": _topic("/" + params.candidates_topic.lstrip("/"), False)},
        {"Class": "rviz_default_plugins/PoseWithCovariance", "Name": "Target estimate",
         "Enabled": True, "Topic": _topic("/" + params.estimate_topic.lstrip("/"), True)},
    ]
    config = {
        "Panels": [{"Class": "rviz_common/Displays", "Name": "Displays"},
                   {"Class": "rviz_common/Time", "Name": "Time"}],
        "Visualization Manager": {
            "Class": "",
            "Displays": displays,
            "Enabled": True,
            "Global Options": {"Fixed Frame": params.global_frame, "Frame Rate": 30,
                               "Background Color": "48; 48; 48"},
            "Tools": [{"Class": "rviz_default_plugins/MoveCamera"},
                      {"Class": "rviz_default_plugins/Measure"}],
            "Views": {"Current": {"Class": "rviz_default_plugins/TopDownOrtho",
                                  "Name": "Current View", "Scale": 40.0, "X": 6.5,
                                  "Y": 6.5, "Angle": 0.0}},
        },
        "Window Geometry": {"Width": 1400, "Height": 900, "Displays": {"collapsed": False}},
    }
    head = "# RViz 2 config for a teamsearch search (teamsearch ros rviz-config)\n"
    return head + yaml.safe_dump(config, sort_keys=False)


def foxglove_layout(params: RosParams) -> str:
    """A Foxglove layout (JSON, *Layouts → Import*): a 3D panel on the global frame with
    the same displays as :func:`rviz_config`, and the ``/events`` log beside it."""
    topics: dict[str, Any] = {
        "/map": {"visible": True, "colorMode": "map"},
        "/truth/map": {"visible": False, "colorMode": "map", "alpha": 0.5},
        "/entropy_map": {"visible": True, "colorMode": "costmap", "alpha": 0.5},
        "/target_belief": {"visible": True, "colorMode": "costmap", "alpha": 0.6},
        "/searched": {"visible": False, "colorMode": "costmap", "alpha": 0.4},
        "/candidates": {"visible": True},
        "/target_estimate": {"visible": True},
        "/truth/target_pose": {"visible": False},
    }
    for i, r in enumerate(params.ranked()):
        red, green, blue = _rgb(i)
        colour = f"#{red:02x}{green:02x}{blue:02x}"
        topics[r.resolved_plan_topic] = {"visible": True, "lineWidth": 0.05,
                                         "gradient": [colour, colour]}
        topics[r.resolved_pose_topic] = {"visible": True, "color": colour, "type": "arrow"}
        topics[f"/{r.name}/fov"] = {"visible": True, "color": colour}
        topics[r.goal_topic] = {"visible": True, "color": colour, "type": "axis"}
    layout = {
        "configById": {
            "3D!search": {"followTf": params.global_frame, "followMode": "follow-none",
                          "scene": {"transforms": {"visible": False}},
                          "cameraState": {"perspective": False, "distance": 25,
                                          "targetOffset": [6.5, 6.5, 0], "phi": 0,
                                          "thetaOffset": 0},
                          "topics": topics},
            "RawMessages!events": {"topicPath": "/events.data", "diffEnabled": False},
        },
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1},
        "layout": {"first": "3D!search", "second": "RawMessages!events", "direction": "row",
                   "splitPercentage": 75},
    }
    return json.dumps(layout, indent=2) + "\n"
