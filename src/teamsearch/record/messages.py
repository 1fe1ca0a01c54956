"""ROS 2 standard messages without ROS: the ``rosbags`` typestore, topic names and builders.

The bag uses the topics and types of the live nodes (README "Topics"), resolved in the root
namespace, plus the ground truth a simulator knows under ``/truth/…`` and the run's own
parameters under ``/teamsearch/…``:

================================  =====================================  =====================
topic                             type                                   when
================================  =====================================  =====================
``/clock``                        rosgraph_msgs/msg/Clock                every step
``/<r>/pose``                     geometry_msgs/msg/PoseStamped          every step
``/tf``                           tf2_msgs/msg/TFMessage                 every step
                                  (``map → <r>/base_link``)
``/<r>/fov``                      geometry_msgs/msg/PolygonStamped       ``state_period_s``
``/target_estimate``              geometry_msgs/msg/PoseWithCovarianceSt ``state_period_s``
``/map``, ``/searched``,          nav_msgs/msg/OccupancyGrid             on change, at most
``/entropy_map``,                                                        every
``/target_belief``                                                       ``grid_period_s``
``/<r>/plan``                     nav_msgs/msg/Path                      each new plan
``/<r>/goal_pose``                geometry_msgs/msg/PoseStamped          each new goal
``/candidates``                   visualization_msgs/msg/MarkerArray     each team plan
``/detections``                   geometry_msgs/msg/PointStamped in      each step a detector
                                  ``<r>/base_link``                      fires
``/events``                       std_msgs/msg/String (one JSON object)  plans, finds, the end
``/truth/map``                    nav_msgs/msg/OccupancyGrid             once (t = 0)
``/truth/target_pose``            geometry_msgs/msg/PoseStamped          ``state_period_s``
                                                                         when it moved
``/teamsearch/params``            std_msgs/msg/String (parameters YAML)  once (t = 0)
``/teamsearch/run``               std_msgs/msg/String (JSON)             once (t = 0)
================================  =====================================  =====================

Time stamps are simulated time (t = 0 at the episode's start).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from teamsearch.geometry.frame import Frame

__all__ = [
    "GRID_TOPICS",
    "TYPES",
    "grid_msg",
    "make",
    "percent_grid",
    "pose_stamped",
    "robot_topics",
    "stamp",
    "typestore",
]

GLOBAL_FRAME = "map"

OCCUPANCY_GRID = "nav_msgs/msg/OccupancyGrid"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
STRING = "std_msgs/msg/String"

TYPES: dict[str, str] = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/map": OCCUPANCY_GRID,
    "/searched": OCCUPANCY_GRID,
    "/entropy_map": OCCUPANCY_GRID,
    "/target_belief": OCCUPANCY_GRID,
    "/target_estimate": "geometry_msgs/msg/PoseWithCovarianceStamped",
    "/candidates": "visualization_msgs/msg/MarkerArray",
    "/detections": "geometry_msgs/msg/PointStamped",
    "/events": STRING,
    "/truth/map": OCCUPANCY_GRID,
    "/truth/target_pose": POSE_STAMPED,
    "/teamsearch/params": STRING,
    "/teamsearch/run": STRING,
}
"""The team-wide topics and their types (the per-robot ones: :func:`robot_topics`)."""

GRID_TOPICS = ("/map", "/searched", "/entropy_map", "/target_belief")
"""The big grids: written when they change, at most every ``grid_period_s``."""

ROBOT_TYPES: dict[str, str] = {
    "pose": POSE_STAMPED,
    "plan": "nav_msgs/msg/Path",
    "goal_pose": POSE_STAMPED,
    "fov": "geometry_msgs/msg/PolygonStamped",
}


def robot_topics(name: str) -> dict[str, str]:
    """``{topic: type}`` of one robot: ``/<r>/pose``, ``/<r>/plan``, ``/<r>/goal_pose``,
    ``/<r>/fov``.

    >>> sorted(robot_topics("r1"))
    ['/r1/fov', '/r1/goal_pose', '/r1/plan', '/r1/pose']
    """
    return {f"/{name}/{leaf}": t for leaf, t in ROBOT_TYPES.items()}


@functools.cache
def typestore() -> Any:
    """The ROS 2 (Jazzy) message definitions of ``rosbags``."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def _default(node: tuple[Any, Any]) -> Any:
    from rosbags.interfaces import Nodetype

    kind, detail = node
    if kind == Nodetype.NAME:
        return make(detail)
    if kind == Nodetype.BASE:
        base = detail[0]
        if base == "string":
            return ""
        if base == "bool":
            return False
        return 0.0 if base.startswith("float") else 0
    if kind == Nodetype.ARRAY:
        (sub_kind, sub), length = detail
        if sub_kind == Nodetype.BASE and sub[0] != "string":
            return np.zeros(length, dtype=np.dtype(sub[0]))
        return [_default((sub_kind, sub)) for _ in range(length)]
    (sub_kind, sub), _ = detail  # a sequence
    if sub_kind == Nodetype.BASE and sub[0] != "string":
        return np.zeros(0, dtype=np.dtype(sub[0]) if sub[0] not in ("bool", "byte", "char")
                        else np.uint8)
    return []


@functools.cache
def _defaults(typename: str) -> tuple[Any, dict[str, Any]]:
    store = typestore()
    _, defs = store.fielddefs[typename]
    return store.types[typename], {name: _default(node) for name, node in defs}


def make(typename: str, **fields: Any) -> Any:
    """A message of ``typename`` with ``fields``, every other field at its zero value (the
    zero values are shared between messages: treat messages as read-only).

    >>> m = make("geometry_msgs/msg/Point", x=1.0)
    >>> (m.x, m.y, m.z)
    (1.0, 0.0, 0.0)
    """
    cls, defaults = _defaults(typename)
    return cls(**{**defaults, **fields})


def stamp(t_s: float) -> Any:
    """A ``builtin_interfaces/msg/Time`` of ``t_s`` seconds (≥ 0), nanoseconds rounded.

    >>> s = stamp(12.25); (s.sec, s.nanosec)
    (12, 250000000)
    """
    ns = round(t_s * 1e9)
    return typestore().types["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000,
                                                          nanosec=ns % 1_000_000_000)


def header(frame_id: str, t_s: float) -> Any:
    """A ``std_msgs/msg/Header``."""
    return typestore().types["std_msgs/msg/Header"](stamp=stamp(t_s), frame_id=frame_id)


def pose(x_m: float, y_m: float, yaw_rad: float) -> Any:
    """A planar ``geometry_msgs/msg/Pose`` (yaw about +z)."""
    t = typestore().types
    return t["geometry_msgs/msg/Pose"](
        position=t["geometry_msgs/msg/Point"](x=float(x_m), y=float(y_m), z=0.0),
        orientation=t["geometry_msgs/msg/Quaternion"](
            x=0.0, y=0.0, z=math.sin(0.5 * yaw_rad), w=math.cos(0.5 * yaw_rad)))


def pose_stamped(x_m: float, y_m: float, yaw_rad: float, t_s: float,
                 frame_id: str = GLOBAL_FRAME) -> Any:
    """A ``geometry_msgs/msg/PoseStamped``."""
    return typestore().types[POSE_STAMPED](header=header(frame_id, t_s),
                                           pose=pose(x_m, y_m, yaw_rad))


def percent_grid(values: NDArray[np.floating], scale_max: float | None = None,
                 unknown: NDArray[np.bool_] | None = None) -> NDArray[np.int8]:
    """A float grid as OccupancyGrid cell values: ``round(100 · v / scale_max)`` in 0..100
    (``scale_max`` defaults to the grid's maximum, 1 when that is 0); non-finite values and
    ``unknown`` cells are -1. As the live server shows the entropy map (bits, scale 1), the
    searched layer (scale 1) and the belief (scaled to its peak).

    >>> percent_grid(np.array([[0.0, 0.5, 1.0, np.nan]])).tolist()
    [[0, 50, 100, -1]]
    """
    v = np.asarray(values, dtype=np.float64)
    finite = np.isfinite(v)
    top = scale_max if scale_max is not None else (float(v[finite].max()) if finite.any()
                                                   else 0.0)
    if top <= 0:
        top = 1.0
    occ = np.clip(np.rint(np.where(finite, v, 0.0) * (100.0 / top)), 0, 100).astype(np.int8)
    occ[~finite] = -1
    if unknown is not None:
        occ[unknown] = -1
    return occ


def grid_msg(frame: Frame, occ: NDArray[np.int8], t_s: float,
             frame_id: str = GLOBAL_FRAME) -> Any:
    """A ``nav_msgs/msg/OccupancyGrid`` of an int8 ``[row, col]`` grid on ``frame``
    (row-major from the origin cell, as ROS lays it out)."""
    t = typestore().types
    info = t["nav_msgs/msg/MapMetaData"](
        map_load_time=stamp(t_s), resolution=float(frame.resolution_m), width=frame.cols,
        height=frame.rows, origin=pose(frame.origin_x_m, frame.origin_y_m, 0.0))
    data = np.ascontiguousarray(occ, dtype=np.int8).reshape(-1)
    return t[OCCUPANCY_GRID](header=header(frame_id, t_s), info=info, data=data)


def path_msg(waypoints_xy: NDArray[np.float64], t_s: float,
             frame_id: str = GLOBAL_FRAME) -> Any:
    """A ``nav_msgs/msg/Path``; each pose faces the next waypoint."""
    wp = np.asarray(waypoints_xy, dtype=np.float64).reshape(-1, 2)
    poses = []
    for i, (x, y) in enumerate(wp):
        nxt = wp[min(i + 1, len(wp) - 1)]
        prev = wp[max(i - 1, 0)]
        d = nxt - (wp[i] if i + 1 < len(wp) else prev)
        yaw = math.atan2(d[1], d[0]) if np.any(d) else 0.0
        poses.append(pose_stamped(x, y, yaw, t_s, frame_id))
    return typestore().types["nav_msgs/msg/Path"](header=header(frame_id, t_s), poses=poses)


def square_polygon(x_m: float, y_m: float, half_width_m: float, t_s: float,
                   frame_id: str = GLOBAL_FRAME) -> Any:
    """A ``geometry_msgs/msg/PolygonStamped``: the square field of view around a robot
    (axis-aligned, as the ray sensor's)."""
    t = typestore().types
    p32 = t["geometry_msgs/msg/Point32"]
    w = half_width_m
    pts = [p32(x=float(x_m + dx), y=float(y_m + dy), z=0.0)
           for dx, dy in ((-w, -w), (w, -w), (w, w), (-w, w))]
    return t["geometry_msgs/msg/PolygonStamped"](
        header=header(frame_id, t_s), polygon=t["geometry_msgs/msg/Polygon"](points=pts))


RGB = tuple[float, float, float]


def robot_rgb(names: Sequence[str]) -> dict[str, RGB]:
    """Each robot's colour in the figures (:func:`teamsearch.viz.palette.robot_color`, by
    rank order), as 0..1 RGB."""
    from teamsearch.viz.palette import robot_color

    out: dict[str, RGB] = {}
    for i, name in enumerate(names):
        h = robot_color(i).lstrip("#")
        out[name] = (int(h[0:2], 16) / 255.0, int(h[2:4], 16) / 255.0, int(h[4:6], 16) / 255.0)
    return out


def candidate_markers(candidates: Sequence[tuple[str, float, float, float, bool]],
                      colour: Mapping[str, RGB], t_s: float, frame_id: str = GLOBAL_FRAME
                      ) -> Any:
    """A ``visualization_msgs/msg/MarkerArray`` like the live server's ``candidates``: a
    ``DELETEALL``, then per candidate ``(robot, x, y, utility, chosen)`` a sphere (large and
    opaque when chosen) and a text with its utility, in the robot's ``colour``."""
    t = typestore().types
    marker = "visualization_msgs/msg/Marker"
    h = header(frame_id, t_s)
    out = [make(marker, header=h, action=3)]
    for i, (robot, x, y, utility, chosen) in enumerate(candidates):
        r, g, b = colour.get(robot, (0.5, 0.5, 0.5))
        size = 0.4 if chosen else 0.2
        out.append(make(marker, header=h, ns=f"{robot}/goals", id=i, type=2,
                        pose=pose(x, y, 0.0),
                        scale=t["geometry_msgs/msg/Vector3"](x=size, y=size, z=size),
                        color=t["std_msgs/msg/ColorRGBA"](r=r, g=g, b=b,
                                                          a=1.0 if chosen else 0.5)))
        out.append(make(marker, header=h, ns=f"{robot}/utility", id=i, type=9,
                        pose=pose(x, y, 0.0),
                        scale=t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.25),
                        color=t["std_msgs/msg/ColorRGBA"](r=r, g=g, b=b, a=1.0),
                        text=f"{robot} {utility:.2f}"))
    return t["visualization_msgs/msg/MarkerArray"](markers=out)
