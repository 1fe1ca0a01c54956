"""``teamsearch evaluate`` on bags from elsewhere (a real ROS map, Odometry in an ``odom``
frame, TF-only robots, remapped topics) and on bad bags: one line, exit 2, no traceback."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("rosbags", reason="needs the record extra")
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import StoragePlugin

from teamsearch.cli import main
from teamsearch.maps import load_map
from teamsearch.maps.grid import OccupancyMap
from teamsearch.record import messages as rm
from teamsearch.record.reader import load_bag, read_bag

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"
TB3 = DATA / "rosmaps" / "turtlebot3_world" / "map.yaml"

PARAMS = """\
/**:
  ros__parameters:
    robots:
      robot1: {rank: 1, max_speed_mps: 0.5, fov_half_width_m: 1.0, range_m: 1.5,
               pose_type: Odometry}
      robot2: {rank: 2, max_speed_mps: 0.3, fov_half_width_m: 0.5}
"""

Msgs = Sequence[tuple[str, str, float, Any]]


def _write_bag(path: Path, messages: Msgs,
               storage: StoragePlugin = StoragePlugin.MCAP) -> Path:
    """A rosbag2 folder with ``(topic, type, t_s, message)`` rows, written by rosbags."""
    store = rm.typestore()
    with Writer(path, version=9, storage_plugin=storage) as w:
        conns: dict[str, Any] = {}
        for topic, msgtype, t_s, msg in messages:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msgtype, typestore=store)
            w.write(conns[topic], round(t_s * 1e9), store.serialize_cdr(msg, msgtype))
    return path


def _odom(x: float, y: float, yaw: float, t: float, frame: str = "odom") -> Any:
    pose = rm.make("geometry_msgs/msg/PoseWithCovariance", pose=rm.pose(x, y, yaw))
    return rm.make("nav_msgs/msg/Odometry", header=rm.header(frame, t), pose=pose)


def _tf(parent: str, child: str, x: float, y: float, yaw: float, t: float) -> Any:
    types = rm.typestore().types
    p = rm.pose(x, y, yaw)
    return types["tf2_msgs/msg/TFMessage"](transforms=[types[
        "geometry_msgs/msg/TransformStamped"](
        header=rm.header(parent, t), child_frame_id=child,
        transform=types["geometry_msgs/msg/Transform"](
            translation=rm.make("geometry_msgs/msg/Vector3", x=x, y=y),
            rotation=p.orientation))])


def _grid(m: OccupancyMap, t: float) -> Any:
    return rm.grid_msg(m.frame, m.occupancy, t)


def _real_robot_bag(path: Path, odom_xy: tuple[float, float] = (0.5, -0.25),
                    storage: StoragePlugin = StoragePlugin.MCAP) -> Path:
    """turtlebot3_world from map_server on /slam/map; robot1 drives 2 m along +x of its
    ``odom`` frame (map → odom shifted by ``odom_xy``) and detects something at 1.5 s;
    robot2 is seen only through /tf, driving 1 m along +y."""
    m = load_map(TB3)
    rows: list[tuple[str, str, float, Any]] = [
        ("/slam/map", rm.OCCUPANCY_GRID, 0.0, _grid(m, 0.0)),
        ("/tf_static", "tf2_msgs/msg/TFMessage", 0.0,
         _tf("map", "odom", odom_xy[0], odom_xy[1], 0.0, 0.0))]
    for k in range(21):
        t = 0.1 * k
        rows.append(("/robot1/odom", "nav_msgs/msg/Odometry", t, _odom(-2.0 + 0.1 * k, -0.5,
                                                                       0.0, t)))
        rows.append(("/tf", "tf2_msgs/msg/TFMessage", t,
                     _tf("map", "robot2/base_link", -1.5, 1.0 + 0.05 * k, math.pi / 2, t)))
    det = rm.make("geometry_msgs/msg/PointStamped", header=rm.header("robot1/base_link", 1.5),
                  point=rm.make("geometry_msgs/msg/Point", x=0.5))
    rows.append(("/robot1/detection", "geometry_msgs/msg/PointStamped", 1.5, det))
    rows.sort(key=lambda r: r[2])
    return _write_bag(path, rows, storage)


def _evaluate(bag: Path, out: Path, params: Path | None, *extra: str) -> int:
    argv = ["evaluate", str(bag), "--out", str(out)]
    if params is not None:
        argv += ["--params", str(params)]
    return main([*argv, *extra])


@pytest.fixture
def params(tmp_path: Path) -> Path:
    p = tmp_path / "team.yaml"
    p.write_text(PARAMS)
    return p


@pytest.mark.parametrize("storage", [StoragePlugin.MCAP, StoragePlugin.SQLITE3],
                         ids=["mcap", "sqlite3"])
def test_evaluate_a_bag_from_real_robots(tmp_path: Path, params: Path,
                                         storage: StoragePlugin,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    bag = _real_robot_bag(tmp_path / "bag", storage=storage)
    assert _evaluate(bag, tmp_path / "ev", params, "--topics", "/map:=/slam/map") == 0
    assert "wrote" in capsys.readouterr().out
    s = json.loads((tmp_path / "ev" / "summary.json").read_text())
    assert s["evaluate"]["pose_sources"] == {"robot1": "/robot1/odom", "robot2": "/tf"}
    assert s["evaluate"]["reference_map"] == "map"
    assert s["path_length_m"]["robot1"] == pytest.approx(2.0)
    assert s["path_length_m"]["robot2"] == pytest.approx(1.0)
    assert s["found"] and s["time_to_find_s"] == pytest.approx(1.5)
    assert s["sim_time_s"] == pytest.approx(2.0)
    assert 0 < s["final_coverage"] < 1 and s["time_to_95_coverage_s"] is None
    cov = np.array(s["coverage_curve"])
    assert np.all(np.diff(cov[:, 1]) >= 0) and np.all(np.diff(cov[:, 0]) > 0)
    assert s["evaluate"]["idle_time_s"] == {"robot1": 0.0, "robot2": 0.0}
    assert s["evaluate"]["fov_overlap"] == 0.0  # 1.5 m apart at least: no shared cell
    assert s["collisions"] is None  # a bag cannot tell


@settings(max_examples=15)
@given(x=st.floats(-3, 3), y=st.floats(-3, 3), yaw=st.floats(-math.pi, math.pi),
       px=st.floats(-1, 1), py=st.floats(-1, 1), pyaw=st.floats(-math.pi, math.pi))
def test_a_pose_in_odom_is_moved_into_the_map(tmp_path_factory: pytest.TempPathFactory,
                                              x: float, y: float, yaw: float, px: float,
                                              py: float, pyaw: float) -> None:
    m = load_map("builtin:paper-13m")
    bag = _write_bag(tmp_path_factory.mktemp("b") / "bag", [
        ("/map", rm.OCCUPANCY_GRID, 0.0, _grid(m, 0.0)),
        ("/tf", "tf2_msgs/msg/TFMessage", 0.0, _tf("map", "odom", x, y, yaw, 0.0)),
        ("/r/odom", "nav_msgs/msg/Odometry", 0.5, _odom(px, py, pyaw, 0.5))])
    track = read_bag(load_bag(bag), {"r": "r/base_link"}).tracks["r"]
    c, s = math.cos(yaw), math.sin(yaw)
    got = track.poses[0]
    assert got[:2] == pytest.approx([x + c * px - s * py, y + s * px + c * py], abs=1e-9)
    assert math.remainder(got[2] - (yaw + pyaw), 2 * math.pi) == pytest.approx(0, abs=1e-9)


def _one_error(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith("teamsearch: error: ")
    return lines[0]


def test_bag_with_no_map(tmp_path: Path, params: Path,
                         capsys: pytest.CaptureFixture[str]) -> None:
    bag = _write_bag(tmp_path / "bag", [("/robot1/odom", "nav_msgs/msg/Odometry", 0.0,
                                         _odom(0.0, 0.0, 0.0, 0.0, "map"))])
    assert _evaluate(bag, tmp_path / "ev", params) == 2
    assert "no map" in _one_error(capsys)
    assert not (tmp_path / "ev" / "summary.json").exists()


def test_unknown_message_type_on_the_map_topic(tmp_path: Path, params: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    bag = _write_bag(tmp_path / "bag", [("/map", rm.STRING, 0.0, rm.make(rm.STRING,
                                                                         data="hello"))])
    assert _evaluate(bag, tmp_path / "ev", params) == 2
    line = _one_error(capsys)
    assert "/map" in line and "unknown message type 'std_msgs/msg/String'" in line


def test_poses_in_a_frame_with_no_transform(tmp_path: Path, params: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    m = load_map(TB3)
    bag = _write_bag(tmp_path / "bag", [
        ("/map", rm.OCCUPANCY_GRID, 0.0, _grid(m, 0.0)),
        ("/robot1/odom", "nav_msgs/msg/Odometry", 0.1, _odom(0.0, 0.0, 0.0, 0.1)),
        ("/tf", "tf2_msgs/msg/TFMessage", 0.1, _tf("map", "robot2/base_link", 0, 0, 0, 0.1))])
    assert _evaluate(bag, tmp_path / "ev", params) == 2
    line = _one_error(capsys)
    assert "/robot1/odom" in line and "'odom'" in line and "no transform" in line


def test_missing_metadata_yaml(tmp_path: Path, params: Path,
                               capsys: pytest.CaptureFixture[str]) -> None:
    bag = _real_robot_bag(tmp_path / "bag")
    (bag / "metadata.yaml").unlink()
    assert _evaluate(bag, tmp_path / "ev", params) == 2
    assert "no metadata.yaml" in _one_error(capsys)


@pytest.mark.parametrize("keep_bytes", [5, 300])
def test_truncated_mcap(tmp_path: Path, params: Path, keep_bytes: int,
                        capsys: pytest.CaptureFixture[str]) -> None:
    bag = _real_robot_bag(tmp_path / "bag")
    (mcap_file,) = bag.glob("*.mcap")
    mcap_file.write_bytes(mcap_file.read_bytes()[:keep_bytes])  # inside the first chunk
    assert _evaluate(bag, tmp_path / "ev", params) == 2
    assert "truncated MCAP" in _one_error(capsys)


def test_not_a_bag_and_missing_params(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                      ) -> None:
    assert _evaluate(tmp_path / "nothing", tmp_path / "ev", None) == 2
    assert "does not exist" in _one_error(capsys)
    bag = _real_robot_bag(tmp_path / "bag")
    assert _evaluate(bag, tmp_path / "ev", None) == 2  # not a teamsearch bag: needs --params
    assert "--params" in _one_error(capsys)
    assert _evaluate(bag, tmp_path / "ev", None, "--topics", "/map") == 2
    assert "--topics" in _one_error(capsys)
