"""Validation and conversion between ROS 2 standard messages and teamsearch types.

Every ``*_from_*`` function checks its message and raises
:class:`~teamsearch.errors.InputError` with ``source`` = the topic and a reason; the nodes
catch it, drop the message with one rate-limited warning and keep running. Nothing here needs
a running ROS graph (only the message classes), so all of it is unit-tested without DDS.

Conventions (REP 103/105): x forward/east, y left/north, yaw counter-clockwise about z; a
``nav_msgs/OccupancyGrid`` is row-major from its origin cell, which is exactly a C-order
``[row, col]`` array on the :class:`~teamsearch.geometry.Frame` with that origin.
"""

from __future__ import annotations

import array
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import (
    Point,
    PointStamped,
    Pose,
    PoseArray,
    PoseStamped,
    PoseWithCovarianceStamped,
    Quaternion,
)
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from numpy.typing import ArrayLike, NDArray
from std_msgs.msg import Header

from teamsearch.errors import InputError
from teamsearch.geometry.frame import Frame
from teamsearch.maps.grid import OccupancyMap

# --------------------------------------------------------------------------- time and angles


def stamp_to_s(stamp: Time) -> float:
    """A ``builtin_interfaces/Time`` as float seconds.

    >>> stamp_to_s(s_to_stamp(12.25))
    12.25
    """
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def s_to_stamp(t_s: float) -> Time:
    """Float seconds (≥ 0) as a ``builtin_interfaces/Time``."""
    if not math.isfinite(t_s) or t_s < 0:
        raise ValueError(f"time must be finite and >= 0, got {t_s}")
    sec = math.floor(t_s)
    nanosec = round((t_s - sec) * 1e9)
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return Time(sec=int(sec), nanosec=int(nanosec))


def make_header(frame_id: str, t_s: float) -> Header:
    """A ``std_msgs/Header`` with ``frame_id`` and the stamp ``t_s`` seconds."""
    return Header(frame_id=frame_id, stamp=s_to_stamp(t_s))


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Yaw (rad, about +z) of a unit quaternion: ``atan2(2(wz + xy), 1 − 2(y² + z²))``.

    >>> round(yaw_from_quaternion(*quaternion_from_yaw(0.7)), 12)
    0.7
    """
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quaternion_from_yaw(yaw_rad: float) -> tuple[float, float, float, float]:
    """``(x, y, z, w)`` of the rotation by ``yaw_rad`` about +z: ``(0, 0, sin ψ/2, cos ψ/2)``."""
    return (0.0, 0.0, math.sin(0.5 * yaw_rad), math.cos(0.5 * yaw_rad))


def _quaternion_msg(yaw_rad: float) -> Quaternion:
    qx, qy, qz, qw = quaternion_from_yaw(yaw_rad)
    return Quaternion(x=qx, y=qy, z=qz, w=qw)


def _check_frame(topic: str, frame_id: str, global_frame: str) -> None:
    if frame_id.lstrip("/") != global_frame.lstrip("/"):
        raise InputError(
            topic,
            f"frame_id {frame_id!r} is not the global frame {global_frame!r}",
            key="header.frame_id",
        )


# --------------------------------------------------------------------------- maps


@dataclass(frozen=True)
class MapLimits:
    """What a received map may be.

    Attributes:
        max_cells: largest accepted ``width × height``.
        min_resolution_m / max_resolution_m: accepted metres per cell.
        yaw_tolerance_rad: largest accepted origin yaw (the grid must be axis-aligned).
    """

    max_cells: int = 4_000_000
    min_resolution_m: float = 0.005
    max_resolution_m: float = 5.0
    yaw_tolerance_rad: float = 1e-6


def occupancy_map_from_grid(
    msg: OccupancyGrid, *, topic: str, global_frame: str, limits: MapLimits | None = None
) -> OccupancyMap:
    """An :class:`OccupancyMap` from a ``nav_msgs/OccupancyGrid``.

    The frame is ``Frame(origin.x, origin.y, resolution, rows=height, cols=width)``;
    ``data[r·width + c]`` becomes ``occupancy[r, c]``.

    Raises:
        InputError: wrong frame id, resolution not finite / out of limits, empty or too large
            grid, ``len(data) != width·height``, a rotated origin, a non-finite origin, values
            outside -1..100.

    >>> g = occupancy_grid_from_map(
    ...     OccupancyMap(Frame(1.0, 2.0, 0.5, 2, 3), np.array([[0, 100, -1], [0, 0, 0]])),
    ...     frame_id="map", t_s=0.0)
    >>> m = occupancy_map_from_grid(g, topic="map", global_frame="map")
    >>> m.frame
    Frame(origin_x_m=1.0, origin_y_m=2.0, resolution_m=0.5, rows=2, cols=3)
    >>> m.occupancy.tolist()
    [[0, 100, -1], [0, 0, 0]]
    """
    lim = limits or MapLimits()
    _check_frame(topic, msg.header.frame_id, global_frame)
    info = msg.info
    res = float(info.resolution)
    if not math.isfinite(res) or res <= 0:
        raise InputError(
            topic, f"resolution must be finite and > 0, got {res}", key="info.resolution"
        )
    if not lim.min_resolution_m <= res <= lim.max_resolution_m:
        raise InputError(
            topic,
            f"resolution {res} m outside [{lim.min_resolution_m}, {lim.max_resolution_m}]",
            key="info.resolution",
        )
    width, height = int(info.width), int(info.height)
    if width <= 0 or height <= 0:
        raise InputError(topic, f"empty grid {width}x{height}", key="info")
    if width * height > lim.max_cells:
        raise InputError(
            topic,
            f"{width}x{height} = {width * height} cells exceeds the limit {lim.max_cells}",
            key="info",
        )
    if len(msg.data) != width * height:
        raise InputError(
            topic, f"data has {len(msg.data)} values, width x height = {width * height}", key="data"
        )
    o = info.origin
    origin = (
        o.position.x,
        o.position.y,
        o.position.z,
        o.orientation.x,
        o.orientation.y,
        o.orientation.z,
        o.orientation.w,
    )
    if not all(math.isfinite(v) for v in origin):
        raise InputError(topic, "origin is not finite", key="info.origin")
    q = o.orientation
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if norm == 0.0:
        # An all-zero quaternion is a common "unset"; read it as identity.
        yaw = 0.0
        tilt = 0.0
    else:
        yaw = yaw_from_quaternion(q.x / norm, q.y / norm, q.z / norm, q.w / norm)
        tilt = math.hypot(q.x, q.y) / norm
    if abs(yaw) > lim.yaw_tolerance_rad or tilt > lim.yaw_tolerance_rad:
        raise InputError(
            topic,
            f"rotated origin (yaw {yaw:.6f} rad) is not supported; publish an axis-aligned grid",
            key="info.origin.orientation",
        )
    data = np.frombuffer(memoryview(msg.data).cast("B"), dtype=np.int8).reshape(height, width)
    if data.size and (data.min() < -1 or data.max() > 100):
        raise InputError(topic, "values must lie in -1..100", key="data")
    frame = Frame(float(o.position.x), float(o.position.y), res, height, width)
    return OccupancyMap(frame, data, source=topic)


def occupancy_grid_from_map(map_: OccupancyMap, *, frame_id: str, t_s: float) -> OccupancyGrid:
    """A ``nav_msgs/OccupancyGrid`` of an :class:`OccupancyMap` (the inverse of the above)."""
    return _grid_msg(map_.frame, map_.occupancy, frame_id=frame_id, t_s=t_s)


def occupancy_grid_from_values(
    frame: Frame,
    values: NDArray[np.floating],
    *,
    frame_id: str,
    t_s: float,
    scale_max: float | None = None,
    unknown_mask: NDArray[np.bool_] | None = None,
) -> OccupancyGrid:
    """A float ``[row, col]`` grid shown as an OccupancyGrid (for RViz's Map display).

    Cell value ``round(100 · v / scale_max)`` clipped to 0..100 (``scale_max`` defaults to the
    grid's maximum, or 1 when that is 0); non-finite values and ``unknown_mask`` cells are -1.
    Used for the entropy map (bits, ``scale_max=1``) and the target belief (probability,
    scaled to its peak).

    >>> g = occupancy_grid_from_values(Frame(0, 0, 1.0, 1, 3), np.array([[0.0, 0.5, 1.0]]),
    ...     frame_id="map", t_s=0.0)
    >>> list(g.data)
    [0, 50, 100]
    """
    v = np.asarray(values, dtype=np.float64)
    finite = np.isfinite(v)
    top = float(np.max(v[finite])) if scale_max is None and finite.any() else (scale_max or 0.0)
    if top <= 0:
        top = 1.0
    scaled = np.where(finite, v, 0.0) * (100.0 / top)
    occ = np.clip(np.rint(scaled), 0, 100).astype(np.int8)
    occ[~finite] = -1
    if unknown_mask is not None:
        occ[unknown_mask] = -1
    return _grid_msg(frame, occ, frame_id=frame_id, t_s=t_s)


def _grid_msg(frame: Frame, occ: NDArray[np.int8], *, frame_id: str, t_s: float) -> OccupancyGrid:
    msg = OccupancyGrid()
    msg.header = make_header(frame_id, t_s)
    msg.info.map_load_time = msg.header.stamp
    msg.info.resolution = float(frame.resolution_m)
    msg.info.width = frame.cols
    msg.info.height = frame.rows
    msg.info.origin.position.x = frame.origin_x_m
    msg.info.origin.position.y = frame.origin_y_m
    msg.info.origin.orientation.w = 1.0
    msg.data = array.array("b", np.ascontiguousarray(occ, dtype=np.int8).tobytes())
    return msg


# --------------------------------------------------------------------------- poses


@dataclass(frozen=True)
class Pose2D:
    """A planar pose read from a message.

    Attributes:
        x_m, y_m: position in the global frame, metres.
        theta_rad: yaw about +z, radians.
        stamp_s: the message's header stamp, seconds.
    """

    x_m: float
    y_m: float
    theta_rad: float
    stamp_s: float


def _pose2d(topic: str, pose: Pose, stamp_s: float, key: str) -> Pose2D:
    p, q = pose.position, pose.orientation
    if not all(math.isfinite(v) for v in (p.x, p.y, p.z)):
        raise InputError(
            topic, f"position ({p.x}, {p.y}, {p.z}) is not finite", key=f"{key}.position"
        )
    if not all(math.isfinite(v) for v in (q.x, q.y, q.z, q.w)):
        raise InputError(topic, "orientation is not finite", key=f"{key}.orientation")
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if norm < 1e-9:
        raise InputError(topic, "orientation quaternion is zero", key=f"{key}.orientation")
    yaw = yaw_from_quaternion(q.x / norm, q.y / norm, q.z / norm, q.w / norm)
    return Pose2D(float(p.x), float(p.y), yaw, stamp_s)


def pose_from_pose_stamped(msg: PoseStamped, *, topic: str, global_frame: str) -> Pose2D:
    """A :class:`Pose2D` from a ``geometry_msgs/PoseStamped`` in the global frame.

    Raises:
        InputError: another frame id, a non-finite position or orientation, a zero quaternion.

    >>> m = pose_stamped_msg(1.0, 2.0, 0.0, frame_id="map", t_s=3.0)
    >>> pose_from_pose_stamped(m, topic="/r1/pose", global_frame="map")
    Pose2D(x_m=1.0, y_m=2.0, theta_rad=0.0, stamp_s=3.0)
    """
    _check_frame(topic, msg.header.frame_id, global_frame)
    return _pose2d(topic, msg.pose, stamp_to_s(msg.header.stamp), "pose")


def pose_from_odometry(msg: Odometry, *, topic: str, global_frame: str) -> Pose2D:
    """A :class:`Pose2D` from a ``nav_msgs/Odometry`` whose header frame is the global frame.

    (Odometry in an ``odom`` frame needs a map→odom transform; publish the localised pose, or
    set ``global_frame`` to the odometry frame if it is drift-free, e.g. in simulation.)
    """
    _check_frame(topic, msg.header.frame_id, global_frame)
    return _pose2d(topic, msg.pose.pose, stamp_to_s(msg.header.stamp), "pose.pose")


def pose_from_pose_with_covariance(
    msg: PoseWithCovarianceStamped, *, topic: str, global_frame: str
) -> Pose2D:
    """A :class:`Pose2D` from a ``geometry_msgs/PoseWithCovarianceStamped`` (Nav2 AMCL's
    ``amcl_pose``); the covariance is not used."""
    _check_frame(topic, msg.header.frame_id, global_frame)
    return _pose2d(topic, msg.pose.pose, stamp_to_s(msg.header.stamp), "pose.pose")


def pose_stamped_msg(
    x_m: float, y_m: float, theta_rad: float, *, frame_id: str, t_s: float
) -> PoseStamped:
    """A ``geometry_msgs/PoseStamped`` at ``(x, y)`` with yaw ``theta_rad``."""
    msg = PoseStamped()
    msg.header = make_header(frame_id, t_s)
    msg.pose.position.x = float(x_m)
    msg.pose.position.y = float(y_m)
    msg.pose.orientation = _quaternion_msg(theta_rad)
    return msg


def pose_with_covariance_msg(
    x_m: float, y_m: float, covariance_xy: ArrayLike, *, frame_id: str, t_s: float
) -> PoseWithCovarianceStamped:
    """A ``geometry_msgs/PoseWithCovarianceStamped`` at ``(x, y)`` (identity orientation)
    with the ``(2, 2)`` position covariance in the x/y block of the 6×6 row-major matrix
    (z, roll, pitch and yaw are unknown: a large variance on their diagonal).

    >>> m = pose_with_covariance_msg(1.0, 2.0, [[0.5, 0.1], [0.1, 0.2]], frame_id="map",
    ...                              t_s=0.0)
    >>> [round(float(v), 3) for v in (m.pose.covariance[0], m.pose.covariance[1],
    ...                        m.pose.covariance[6], m.pose.covariance[7])]
    [0.5, 0.1, 0.1, 0.2]
    """
    cov = np.asarray(covariance_xy, dtype=np.float64).reshape(2, 2)
    full = np.zeros((6, 6))
    full[:2, :2] = cov
    full[2, 2] = full[3, 3] = full[4, 4] = full[5, 5] = 1e6
    msg = PoseWithCovarianceStamped()
    msg.header = make_header(frame_id, t_s)
    msg.pose.pose.position.x = float(x_m)
    msg.pose.pose.position.y = float(y_m)
    msg.pose.pose.orientation = _quaternion_msg(0.0)
    msg.pose.covariance = [float(v) for v in full.ravel()]
    return msg


def odometry_msg(
    x_m: float,
    y_m: float,
    theta_rad: float,
    v_mps: float,
    omega_rps: float,
    *,
    frame_id: str,
    child_frame_id: str,
    t_s: float,
) -> Odometry:
    """A ``nav_msgs/Odometry`` (pose in ``frame_id``, twist in the body frame)."""
    msg = Odometry()
    msg.header = make_header(frame_id, t_s)
    msg.child_frame_id = child_frame_id
    msg.pose.pose.position.x = float(x_m)
    msg.pose.pose.position.y = float(y_m)
    msg.pose.pose.orientation = _quaternion_msg(theta_rad)
    msg.twist.twist.linear.x = float(v_mps)
    msg.twist.twist.angular.z = float(omega_rps)
    return msg


# --------------------------------------------------------------------------- paths


def path_msg(waypoints_xy: ArrayLike, *, frame_id: str, t_s: float) -> Path:
    """A ``nav_msgs/Path`` through world waypoints ``(N, 2)``; each pose faces the next one.

    >>> p = path_msg([[0, 0], [1, 0], [1, 1]], frame_id="map", t_s=1.0)
    >>> path_from_msg(p, topic="/r1/plan", global_frame="map").tolist()
    [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]
    """
    xy = np.asarray(waypoints_xy, dtype=np.float64).reshape(-1, 2)
    msg = Path()
    msg.header = make_header(frame_id, t_s)
    if len(xy) == 0:
        return msg
    d = np.diff(xy, axis=0)
    yaws = np.arctan2(d[:, 1], d[:, 0]) if len(d) else np.zeros(0)
    yaws = np.append(yaws, yaws[-1] if len(yaws) else 0.0)
    poses = []
    for (x, y), yaw in zip(xy.tolist(), yaws.tolist()):
        ps = PoseStamped()
        ps.header = msg.header
        ps.pose.position.x = x
        ps.pose.position.y = y
        ps.pose.orientation = _quaternion_msg(yaw)
        poses.append(ps)
    msg.poses = poses
    return msg


def path_from_msg(msg: Path, *, topic: str, global_frame: str) -> NDArray[np.float64]:
    """World waypoints ``(N, 2)`` of a ``nav_msgs/Path`` (N may be 0 = "stop").

    Raises:
        InputError: another frame id, a pose in another frame, a non-finite point.
    """
    _check_frame(topic, msg.header.frame_id, global_frame)
    xy = np.empty((len(msg.poses), 2), dtype=np.float64)
    for i, ps in enumerate(msg.poses):
        if ps.header.frame_id and ps.header.frame_id.lstrip("/") != global_frame.lstrip("/"):
            raise InputError(
                topic, f"pose {i} is in frame {ps.header.frame_id!r}", key=f"poses[{i}]"
            )
        xy[i, 0] = ps.pose.position.x
        xy[i, 1] = ps.pose.position.y
    if not np.all(np.isfinite(xy)):
        raise InputError(topic, "a waypoint is not finite", key="poses")
    return xy


# --------------------------------------------------------------------------- detections


@dataclass(frozen=True)
class Detection:
    """A target detection attributed to one robot, in the global frame.

    Attributes:
        robot: the robot that saw it.
        x_m, y_m: the target's position in the global frame, metres.
        stamp_s: header stamp, seconds.
    """

    robot: str
    x_m: float
    y_m: float
    stamp_s: float


@dataclass(frozen=True)
class DetectorLook:
    """One look of a robot's detector (a ``geometry_msgs/PoseArray`` on ``/<robot>/detections``),
    in the global frame.

    Attributes:
        robot: whose detector looked.
        points_xy: the detections in the frame, metres; empty: it looked and saw nothing.
        stamp_s: header stamp, seconds: the time of the frame the detector processed.
    """

    robot: str
    points_xy: tuple[tuple[float, float], ...]
    stamp_s: float


def _placed(
    topic: str,
    frame_id: str,
    points: Sequence[tuple[float, float]],
    *,
    global_frame: str,
    robot: str | None,
    robot_of_frame: dict[str, str],
    robot_poses: dict[str, Pose2D],
) -> tuple[str, list[tuple[float, float]]]:
    """``(robot, points in the global frame)`` of points given in ``frame_id`` (see
    :func:`detection_from_point` for the convention)."""
    fid = frame_id.lstrip("/")
    if fid == global_frame.lstrip("/"):
        if robot is None:
            raise InputError(
                topic,
                f"a detection in {global_frame!r} on the shared topic names no robot; "
                "use frame_id '<robot>/base_link' or the topic '/<robot>/detection'",
                key="header.frame_id",
            )
        return robot, [(float(x), float(y)) for x, y in points]
    owner = robot_of_frame.get(fid)
    if owner is None:
        prefix = fid.split("/", 1)[0]
        if robot is None and "/" in fid and prefix not in robot_of_frame.values():
            raise InputError(
                topic, f"detection from unknown robot {prefix!r}", key="header.frame_id"
            )
        raise InputError(
            topic,
            f"unknown frame {frame_id!r} (expected {global_frame!r} or a "
            "robot's base frame)",
            key="header.frame_id",
        )
    if robot is not None and owner != robot:
        raise InputError(
            topic, f"frame {fid!r} belongs to {owner!r}, not {robot!r}", key="header.frame_id"
        )
    pose = robot_poses.get(owner)
    if pose is None:
        raise InputError(topic, f"no pose of {owner!r} yet to place a body-frame detection")
    c, s = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
    return owner, [(pose.x_m + c * px - s * py, pose.y_m + s * px + c * py) for px, py in points]


def detection_from_point(
    msg: PointStamped,
    *,
    topic: str,
    global_frame: str,
    robot: str | None,
    robot_of_frame: dict[str, str],
    robot_poses: dict[str, Pose2D],
) -> Detection:
    """A :class:`Detection` from a ``geometry_msgs/PointStamped``.

    The convention (README, "Topics"):

    * on ``/<robot>/detection`` (``robot`` given): ``header.frame_id`` is the global frame (the
      point is the target in the world) or that robot's base frame (the point is relative to
      the robot, x forward, y left);
    * on the shared ``detections`` topic (``robot=None``): ``header.frame_id`` must be a robot's
      base frame (``<robot>/base_link``), which names the robot.

    The body-frame point ``(px, py)`` of a robot at ``(x, y, θ)`` is in the world
    ``(x + px cos θ − py sin θ, y + px sin θ + py cos θ)``.

    Args:
        robot_of_frame: base frame id (no leading ``/``) → robot name, for the team.
        robot_poses: the latest pose of each robot (needed for body-frame points).

    Raises:
        InputError: non-finite point, a frame that is neither the global frame nor a known
            robot's base frame, a robot that is not in the team, no pose yet for a body frame.
    """
    p = msg.point
    if not all(math.isfinite(v) for v in (p.x, p.y, p.z)):
        raise InputError(topic, "point is not finite", key="point")
    owner, [(x, y)] = _placed(topic, msg.header.frame_id, [(p.x, p.y)],
                              global_frame=global_frame, robot=robot,
                              robot_of_frame=robot_of_frame, robot_poses=robot_poses)
    return Detection(owner, x, y, stamp_to_s(msg.header.stamp))


def look_from_pose_array(
    msg: PoseArray,
    *,
    topic: str,
    global_frame: str,
    robot: str,
    robot_of_frame: dict[str, str],
    robot_poses: dict[str, Pose2D],
) -> DetectorLook:
    """A :class:`DetectorLook` from a ``geometry_msgs/PoseArray`` on ``/<robot>/detections``.

    One message per frame the detector processed, ``header.stamp`` = the frame's time; each
    pose's position is a detection (its orientation is ignored), in ``header.frame_id``: the
    global frame or the robot's base frame, as for :func:`detection_from_point`. An EMPTY
    array is a look that saw nothing: negative information, the belief drops in the view.

    Raises:
        InputError: a non-finite position, a frame that is neither the global frame nor the
            robot's base frame, no pose yet for a body-frame detection.

    >>> m = pose_array_msg([(1.0, 2.0)], frame_id="map", t_s=3.5)
    >>> look_from_pose_array(m, topic="/r1/detections", global_frame="map", robot="r1",
    ...                      robot_of_frame={}, robot_poses={})
    DetectorLook(robot='r1', points_xy=((1.0, 2.0),), stamp_s=3.5)
    """
    points = [(p.position.x, p.position.y, p.position.z) for p in msg.poses]
    for i, xyz in enumerate(points):
        if not all(math.isfinite(v) for v in xyz):
            raise InputError(topic, "position is not finite", key=f"poses[{i}].position")
    owner, placed = _placed(topic, msg.header.frame_id, [(x, y) for x, y, _ in points],
                            global_frame=global_frame, robot=robot,
                            robot_of_frame=robot_of_frame, robot_poses=robot_poses)
    return DetectorLook(owner, tuple(placed), stamp_to_s(msg.header.stamp))


def pose_array_msg(points_xy: Sequence[tuple[float, float]], *, frame_id: str, t_s: float
                   ) -> PoseArray:
    """A ``geometry_msgs/PoseArray`` of detections (identity orientations); empty: a look
    that saw nothing."""
    msg = PoseArray()
    msg.header = make_header(frame_id, t_s)
    poses = []
    for x, y in points_xy:
        pose = Pose()
        pose.position.x, pose.position.y = float(x), float(y)
        pose.orientation.w = 1.0
        poses.append(pose)
    msg.poses = poses
    return msg


def point_stamped_msg(x_m: float, y_m: float, *, frame_id: str, t_s: float) -> PointStamped:
    """A ``geometry_msgs/PointStamped``."""
    msg = PointStamped()
    msg.header = make_header(frame_id, t_s)
    msg.point = Point(x=float(x_m), y=float(y_m), z=0.0)
    return msg


# --------------------------------------------------------------------------- heartbeats


@dataclass(frozen=True)
class Heartbeat:
    """An agent's "I am alive" beacon on ``/teamsearch/heartbeat`` (a ``std_msgs/Header``).

    Encoded in ``frame_id`` as ``"<name> <rank> <position>"``, with the sender's clock in
    ``stamp``. ``position`` is its place in the live hierarchy (1 = acting leader).

    >>> hb = Heartbeat("robot2", 2, 1, 12.5)
    >>> heartbeat_from_msg(heartbeat_msg(hb), topic="hb") == hb
    True
    """

    name: str
    rank: int
    position: int
    stamp_s: float


def heartbeat_msg(hb: Heartbeat) -> Header:
    """The ``std_msgs/Header`` carrying ``hb``."""
    return make_header(f"{hb.name} {hb.rank} {hb.position}", hb.stamp_s)


def heartbeat_from_msg(msg: Header, *, topic: str) -> Heartbeat:
    """Decode a heartbeat; raises :class:`InputError` if ``frame_id`` is not ``name rank pos``."""
    parts = msg.frame_id.split()
    if len(parts) != 3 or not parts[1].isdigit() or not parts[2].isdigit():
        raise InputError(topic, f"heartbeat frame_id {msg.frame_id!r} is not 'name rank position'")
    return Heartbeat(parts[0], int(parts[1]), int(parts[2]), stamp_to_s(msg.stamp))
