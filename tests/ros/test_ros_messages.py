"""Message validation and conversion (no DDS needed: only the message classes)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from geometry_msgs.msg import PointStamped, PoseWithCovarianceStamped
from hypothesis import given
from hypothesis import strategies as st
from nav_msgs.msg import OccupancyGrid
from std_msgs.msg import Header

from teamsearch.errors import InputError
from teamsearch.geometry.frame import Frame
from teamsearch.maps import load_map
from teamsearch.maps.grid import OccupancyMap
from teamsearch.ros.messages import (
    MapLimits,
    Pose2D,
    detection_from_point,
    heartbeat_from_msg,
    look_from_pose_array,
    occupancy_grid_from_map,
    occupancy_grid_from_values,
    occupancy_map_from_grid,
    odometry_msg,
    path_from_msg,
    path_msg,
    point_stamped_msg,
    pose_array_msg,
    pose_from_odometry,
    pose_from_pose_stamped,
    pose_from_pose_with_covariance,
    pose_stamped_msg,
    quaternion_from_yaw,
    s_to_stamp,
    stamp_to_s,
    yaw_from_quaternion,
)

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"


def _grid(rows: int = 2, cols: int = 3) -> OccupancyGrid:
    occ = np.zeros((rows, cols), np.int8)
    occ[0, 1] = 100
    occ[-1, -1] = -1
    return occupancy_grid_from_map(
        OccupancyMap(Frame(-1.0, 2.5, 0.5, rows, cols), occ), frame_id="map", t_s=4.0
    )


def _map(msg: OccupancyGrid, **kw: object) -> OccupancyMap:
    return occupancy_map_from_grid(msg, topic="map", global_frame="map", **kw)  # type: ignore[arg-type]


@given(
    rows=st.integers(1, 12),
    cols=st.integers(1, 12),
    res=st.sampled_from([0.01, 0.05, 0.1, 0.25, 1.0]),
    ox=st.floats(-50, 50),
    oy=st.floats(-50, 50),
    seed=st.integers(0, 2**16),
)
def test_map_grid_round_trip(
    rows: int, cols: int, res: float, ox: float, oy: float, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    occ = rng.choice(np.array([-1, 0, 100, 37], np.int8), size=(rows, cols))
    m = OccupancyMap(Frame(ox, oy, res, rows, cols), occ)
    msg = occupancy_grid_from_map(m, frame_id="map", t_s=1.5)
    assert (msg.info.width, msg.info.height) == (cols, rows)
    assert list(msg.data) == occ.ravel().tolist()  # row-major from the origin cell
    back = _map(msg)
    assert back.frame == m.frame
    np.testing.assert_array_equal(back.occupancy, m.occupancy)


def test_real_ros_map_round_trip_keeps_every_cell() -> None:
    m = load_map(DATA / "rosmaps" / "turtlebot3_world" / "map.yaml")
    back = _map(occupancy_grid_from_map(m, frame_id="map", t_s=0.0))
    assert back.frame == m.frame
    np.testing.assert_array_equal(back.occupancy, m.occupancy)
    # the README's counts for this map (trinary rule): 7939 free, 795 occupied
    assert (int(back.free_mask.sum()), int((back.occupancy == 100).sum())) == (7939, 795)


@pytest.mark.parametrize(
    ("mutate", "key", "words"),
    [
        (lambda g: setattr(g, "data", list(g.data)[:-1]), "data", "data has 5 values"),
        (lambda g: setattr(g.info, "resolution", float("nan")), "info.resolution", "finite"),
        (lambda g: setattr(g.info, "resolution", 0.0), "info.resolution", "finite"),
        (lambda g: setattr(g.header, "frame_id", "odom"), "header.frame_id", "global frame"),
        (lambda g: setattr(g.info.origin.orientation, "z", 0.3), "info.origin.orientation",
         "rotated origin"),
        (lambda g: setattr(g.info.origin.orientation, "x", 0.3), "info.origin.orientation",
         "rotated origin"),
        (lambda g: setattr(g.info.origin.orientation, "y", -0.3), "info.origin.orientation",
         "rotated origin"),
        (lambda g: setattr(g.info.origin.position, "x", math.inf), "info.origin", "not finite"),
        (lambda g: setattr(g.info, "width", 0), "info", "empty grid"),
    ],
)
def test_bad_grid_is_rejected_with_reason(mutate: object, key: str, words: str) -> None:
    g = _grid()
    mutate(g)  # type: ignore[operator]
    with pytest.raises(InputError) as err:
        _map(g)
    assert err.value.source == "map"
    assert err.value.key == key
    assert words in err.value.reason


@given(
    roll=st.floats(-math.pi / 2, math.pi / 2),
    pitch=st.floats(-math.pi / 2, math.pi / 2),
)
def test_a_tilted_map_origin_is_rejected(roll: float, pitch: float) -> None:
    """A grid whose plane is rolled or pitched out of the x-y plane (yaw 0) is not a 2-D map
    of the floor: rejected unless the tilt is within the tolerance."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    q = (sr * cp, cr * sp, -sr * sp, cr * cp)  # x, y, z, w of R_y(pitch) · R_x(roll)
    g = _grid()
    o = g.info.origin.orientation
    o.x, o.y, o.z, o.w = q
    tilt = math.hypot(q[0], q[1])  # the sine of half the angle between the grid's z and +z
    if tilt <= MapLimits().yaw_tolerance_rad:
        assert _map(g).frame == _map(_grid()).frame
        return
    with pytest.raises(InputError, match="rotated origin") as err:
        _map(g)
    assert err.value.key == "info.origin.orientation"


def test_map_limits() -> None:
    g = _grid(10, 10)
    with pytest.raises(InputError, match="100 cells exceeds the limit 99"):
        _map(g, limits=MapLimits(max_cells=99))
    with pytest.raises(InputError, match=r"resolution 0\.5 m outside"):
        _map(g, limits=MapLimits(max_resolution_m=0.2))
    assert _map(g, limits=MapLimits(max_cells=100)).frame.size == 100


def test_out_of_range_values_are_rejected() -> None:
    g = _grid()
    g.data = [0, 0, 0, 0, 0, -2]
    with pytest.raises(InputError, match=r"-1\.\.100"):
        _map(g)


def test_float_grid_scaling_and_unknown() -> None:
    f = Frame(0, 0, 1.0, 1, 4)
    v = np.array([[0.0, 0.25, 1.0, np.nan]])
    g = occupancy_grid_from_values(f, v, frame_id="map", t_s=0.0, scale_max=1.0)
    assert list(g.data) == [0, 25, 100, -1]
    g2 = occupancy_grid_from_values(f, np.array([[0.0, 0.1, 0.2, 0.4]]), frame_id="map", t_s=0.0)
    assert list(g2.data) == [0, 25, 50, 100]  # scaled to the peak


@given(yaw=st.floats(-math.pi + 1e-6, math.pi - 1e-6))
def test_yaw_quaternion_round_trip(yaw: float) -> None:
    assert yaw_from_quaternion(*quaternion_from_yaw(yaw)) == pytest.approx(yaw, abs=1e-9)


@given(t=st.floats(0, 1e6))
def test_stamp_round_trip(t: float) -> None:
    stamp = s_to_stamp(t)
    assert 0 <= stamp.nanosec < 1_000_000_000
    assert stamp_to_s(stamp) == pytest.approx(t, abs=1e-9)


def test_pose_validation() -> None:
    ok = pose_from_pose_stamped(
        pose_stamped_msg(1.0, -2.0, 0.5, frame_id="/map", t_s=3.25),
        topic="/r1/pose", global_frame="map",
    )
    assert (ok.x_m, ok.y_m, ok.stamp_s) == (1.0, -2.0, 3.25)
    assert ok.theta_rad == pytest.approx(0.5)
    for bad, words in [
        (pose_stamped_msg(float("nan"), 0.0, 0.0, frame_id="map", t_s=0.0), "not finite"),
        (pose_stamped_msg(0.0, math.inf, 0.0, frame_id="map", t_s=0.0), "not finite"),
        (pose_stamped_msg(0.0, 0.0, 0.0, frame_id="odom", t_s=0.0), "global frame"),
    ]:
        with pytest.raises(InputError, match=words) as err:
            pose_from_pose_stamped(bad, topic="/r1/pose", global_frame="map")
        assert err.value.source == "/r1/pose"
    zero_q = pose_stamped_msg(0.0, 0.0, 0.0, frame_id="map", t_s=0.0)
    zero_q.pose.orientation.w = 0.0
    with pytest.raises(InputError, match="quaternion is zero"):
        pose_from_pose_stamped(zero_q, topic="/r1/pose", global_frame="map")
    odom = odometry_msg(2.0, 3.0, -1.0, 0.5, 0.1, frame_id="map", child_frame_id="r1/base_link",
                        t_s=1.0)
    p = pose_from_odometry(odom, topic="/r1/odom", global_frame="map")
    assert (p.x_m, p.y_m) == (2.0, 3.0) and p.theta_rad == pytest.approx(-1.0)
    amcl = PoseWithCovarianceStamped()
    amcl.header.frame_id = "map"
    amcl.pose.pose = pose_stamped_msg(-4.0, 5.0, 2.0, frame_id="map", t_s=0.0).pose
    p = pose_from_pose_with_covariance(amcl, topic="/r1/amcl_pose", global_frame="map")
    assert (p.x_m, p.y_m) == (-4.0, 5.0) and p.theta_rad == pytest.approx(2.0)
    amcl.pose.pose.orientation.z = float("inf")
    with pytest.raises(InputError, match="orientation is not finite"):
        pose_from_pose_with_covariance(amcl, topic="/r1/amcl_pose", global_frame="map")


def test_path_round_trip_and_validation() -> None:
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
    msg = path_msg(xy, frame_id="map", t_s=2.0)
    assert [round(yaw_from_quaternion(q.x, q.y, q.z, q.w), 6)
            for q in (p.pose.orientation for p in msg.poses)] == [0.0, round(math.pi / 2, 6),
                                                                  round(math.pi / 2, 6)]
    np.testing.assert_array_equal(path_from_msg(msg, topic="p", global_frame="map"), xy)
    assert path_from_msg(path_msg(np.zeros((0, 2)), frame_id="map", t_s=0.0), topic="p",
                         global_frame="map").shape == (0, 2)
    msg.poses[1].pose.position.x = float("nan")
    with pytest.raises(InputError, match="not finite"):
        path_from_msg(msg, topic="p", global_frame="map")


def test_detection_conventions() -> None:
    frames = {"r1/base_link": "r1", "r2/base_link": "r2"}
    poses = {"r1": Pose2D(1.0, 2.0, math.pi / 2, 0.0)}

    def det(msg: PointStamped, robot: str | None) -> tuple[str, float, float]:
        d = detection_from_point(msg, topic="t", global_frame="map", robot=robot,
                                 robot_of_frame=frames, robot_poses=poses)
        return d.robot, round(d.x_m, 9), round(d.y_m, 9)

    # world-frame point on the robot's own topic
    assert det(point_stamped_msg(5.0, 6.0, frame_id="map", t_s=0.0), "r1") == ("r1", 5.0, 6.0)
    # body-frame point 1 m ahead of r1 facing +y: world (1, 3)
    assert det(point_stamped_msg(1.0, 0.0, frame_id="r1/base_link", t_s=0.0), None) == (
        "r1", 1.0, 3.0)
    with pytest.raises(InputError, match="unknown robot 'ghost'"):
        det(point_stamped_msg(0.0, 0.0, frame_id="ghost/base_link", t_s=0.0), None)
    with pytest.raises(InputError, match="unknown frame 'camera'"):
        det(point_stamped_msg(0.0, 0.0, frame_id="camera", t_s=0.0), "r1")
    with pytest.raises(InputError, match="names no robot"):
        det(point_stamped_msg(0.0, 0.0, frame_id="map", t_s=0.0), None)
    with pytest.raises(InputError, match="belongs to 'r2'"):
        det(point_stamped_msg(0.0, 0.0, frame_id="r2/base_link", t_s=0.0), "r1")
    with pytest.raises(InputError, match="no pose of 'r2'"):
        det(point_stamped_msg(0.0, 0.0, frame_id="r2/base_link", t_s=0.0), None)
    with pytest.raises(InputError, match="not finite"):
        det(point_stamped_msg(float("nan"), 0.0, frame_id="map", t_s=0.0), "r1")


def test_detector_looks_in_a_pose_array() -> None:
    """A PoseArray is one look: its positions are the detections (in the global frame or the
    robot's body frame), an empty array a look that saw nothing, stamped with the frame's time."""
    frames = {"r1/base_link": "r1", "r2/base_link": "r2"}
    poses = {"r1": Pose2D(1.0, 2.0, math.pi / 2, 0.0)}

    def look(points: list[tuple[float, float]], frame_id: str, robot: str = "r1"
             ) -> tuple[str, list[tuple[float, float]], float]:
        lk = look_from_pose_array(pose_array_msg(points, frame_id=frame_id, t_s=4.25), topic="t",
                                  global_frame="map", robot=robot, robot_of_frame=frames,
                                  robot_poses=poses)
        return lk.robot, [(round(x, 9), round(y, 9)) for x, y in lk.points_xy], lk.stamp_s

    assert look([], "map") == ("r1", [], 4.25)
    assert look([(5.0, 6.0), (7.0, 8.0)], "map") == ("r1", [(5.0, 6.0), (7.0, 8.0)], 4.25)
    assert look([(1.0, 0.0)], "r1/base_link") == ("r1", [(1.0, 3.0)], 4.25)
    with pytest.raises(InputError, match="belongs to 'r2'"):
        look([], "r2/base_link")
    with pytest.raises(InputError, match="unknown frame 'camera'"):
        look([], "camera")
    with pytest.raises(InputError, match="not finite") as err:
        look([(0.0, 0.0), (float("inf"), 0.0)], "map")
    assert err.value.key == "poses[1].position"


def test_bad_heartbeat() -> None:
    with pytest.raises(InputError, match="not 'name rank position'"):
        heartbeat_from_msg(Header(frame_id="robot1"), topic="/teamsearch/heartbeat")
