"""Scored detections over ROS (issue 16, item 1): the PointCloud2 convention, and the core's
tracks — ``found`` names the person sought, never the look-alike seen first."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from teamsearch.errors import InputError
from teamsearch.geometry.frame import Frame
from teamsearch.maps.grid import OccupancyMap
from teamsearch.planning.registry import make_planner
from teamsearch.ros.core import SearchCore
from teamsearch.ros.messages import Pose2D
from teamsearch.ros.params import RosParams
from teamsearch.ros.scored import ScoredLook, scored_cloud_msg, scored_look_from_cloud

KW = {"topic": "/r1/scored_detections", "global_frame": "map", "robot": "r1",
      "robot_of_frame": {"r1/base_link": "r1"},
      "robot_poses": {"r1": Pose2D(1.0, 1.0, math.pi / 2, 0.0)}}


def test_a_cloud_gives_each_person_and_score_in_the_global_frame() -> None:
    look = scored_look_from_cloud(scored_cloud_msg([(2.0, 0.0), (0.5, 0.5)], [0.25, 1.0],
                                                   frame_id="r1/base_link", t_s=4.0), **KW)
    assert look.robot == "r1" and look.stamp_s == 4.0
    (x0, y0, s0), (x1, y1, s1) = look.reports
    assert (x0, y0) == pytest.approx((1.0, 3.0))  # 2 m ahead of a robot facing +y
    assert (x1, y1) == pytest.approx((0.5, 1.5))
    assert (s0, s1) == pytest.approx((0.25, 1.0))


def test_no_score_field_or_a_nan_score_is_uninformative_and_an_empty_cloud_a_look() -> None:
    plain = scored_look_from_cloud(scored_cloud_msg([(1.0, 2.0)], None, frame_id="map",
                                                    t_s=0.0), **KW)
    assert plain.reports == ((1.0, 2.0, None),)
    nan = scored_look_from_cloud(scored_cloud_msg([(1.0, 2.0)], [float("nan")], frame_id="map",
                                                  t_s=0.0), **KW)
    assert nan.reports == ((1.0, 2.0, None),)
    empty = scored_look_from_cloud(scored_cloud_msg([], [], frame_id="map", t_s=0.0), **KW)
    assert empty.reports == ()


@pytest.mark.parametrize(("score", "needle"), [(1.5, "outside [0, 1]"),
                                                (-0.2, "outside [0, 1]"),
                                                (float("inf"), "outside [0, 1]")])
def test_a_score_outside_the_unit_interval_is_refused(score: float, needle: str) -> None:
    msg = scored_cloud_msg([(1.0, 2.0), (3.0, 3.0)], [0.5, score], frame_id="map", t_s=0.0)
    with pytest.raises(InputError) as info:
        scored_look_from_cloud(msg, **KW)
    assert needle in info.value.reason and info.value.key == "score"


def test_a_cloud_without_x_or_with_short_data_is_refused() -> None:
    msg = scored_cloud_msg([(1.0, 2.0)], [0.5], frame_id="map", t_s=0.0)
    msg.fields = msg.fields[1:]
    with pytest.raises(InputError, match="no field 'x'"):
        scored_look_from_cloud(msg, **KW)
    msg = scored_cloud_msg([(1.0, 2.0)], [0.5], frame_id="map", t_s=0.0)
    msg.width = 3
    with pytest.raises(InputError, match="bytes"):
        scored_look_from_cloud(msg, **KW)


def test_identity_params_are_validated() -> None:
    robots = {"r1": {"rank": 1, "max_speed_mps": 1.0, "fov_half_width_m": 1.0}}
    with pytest.raises(ValueError, match="mean"):
        RosParams.model_validate({"robots": robots,
                                  "identity": {"target": {"mean": 1.2, "sigma": 0.1}}})


def _core() -> SearchCore:
    robots = {"r1": {"rank": 1, "max_speed_mps": 1.0, "fov_half_width_m": 2.0,
                     "detection_sigma_m": 0.3}}
    params = RosParams.model_validate({"robots": robots, "identity": {"people": 4}})
    core = SearchCore(params, make_planner("hierarchical"), np.random.default_rng(0))
    frame = Frame(0.0, 0.0, 0.5, 20, 20)
    core.on_map(OccupancyMap(frame, np.zeros(frame.shape, np.int8)))
    core.on_pose("r1", Pose2D(2.0, 2.0, 0.0, 0.0), now_s=0.0)
    return core


def test_found_is_the_confirmed_person_not_the_look_alike_seen_first() -> None:
    core = _core()
    rng = np.random.default_rng(3)
    for k in range(8):  # a look-alike, seen first and long, some scores high
        core.on_scored_look(ScoredLook("r1", ((3.0, 2.0, float(np.clip(
            rng.normal(0.5, 0.15), 0, 1))),), 0.1 * k), 0.1 * k)
        assert core.confirmed() is None
    for k in range(8, 16):  # then the person sought beside it
        core.on_scored_look(ScoredLook("r1", ((3.0, 2.0, 0.45), (6.0, 3.0, 0.85)), 0.1 * k),
                            0.1 * k)
    track = core.confirmed()
    assert track is not None and track.x_m == pytest.approx(6.0, abs=0.2)
    assert track.y_m == pytest.approx(3.0, abs=0.2)


def test_a_look_that_saw_nobody_rules_the_view_out() -> None:
    core = _core()
    core.sense(0.0)
    before = core.belief.probabilities.copy()  # type: ignore[union-attr]
    core.on_scored_look(ScoredLook("r1", (), 0.0), 0.1)
    core.sense(0.25)
    p = core.belief.probabilities  # type: ignore[union-attr]
    cell = (4, 5)  # (2.25, 2.75): in r1's view
    assert p[cell] < 0.5 * before[cell]
    assert core.confirmed() is None


class _Publisher:
    def __init__(self) -> None:
        self.msgs: list[object] = []

    def publish(self, msg: object) -> None:
        self.msgs.append(msg)


def _node_state(core: SearchCore, events: list[dict[str, object]]) -> SimpleNamespace:
    """The state the server's and the agent's estimate step read (no rclpy node)."""
    logger = SimpleNamespace(info=lambda *_: None)
    return SimpleNamespace(core=core, params=core.params, found_emitted=False, bytes_sent=0,
                           _estimate_pub=_Publisher(), _emit=lambda **e: events.append(e),
                           node=SimpleNamespace(get_logger=lambda: logger))


def test_the_agents_and_the_server_name_the_confirmed_track_alike() -> None:
    """Issue 16 §1: ``found`` and ``target_estimate`` name the confirmed track, in the server
    and in every agent: nothing while only the look-alike is seen (even where the grid belief
    is concentrated on it), then the person sought's track, the same in both."""
    from teamsearch.ros.agent import SearchAgent
    from teamsearch.ros.server import SearchServer

    core = _core()
    server_events: list[dict[str, object]] = []
    agent_events: list[dict[str, object]] = []
    server, agent = _node_state(core, server_events), _node_state(core, agent_events)
    rng = np.random.default_rng(3)
    for k in range(8):
        score = float(np.clip(rng.normal(0.5, 0.15), 0, 1))
        core.on_scored_look(ScoredLook("r1", ((3.0, 2.0, score),), 0.1 * k), 0.1 * k)
        core.sense(0.1 * k)
        SearchServer._publish_estimate(server, 0.1 * k)  # type: ignore[arg-type]
        SearchAgent._estimate(agent, 0.1 * k)  # type: ignore[arg-type]
    assert core.reported() is None
    assert not server._estimate_pub.msgs and not agent._estimate_pub.msgs
    assert not server_events and not agent_events
    for k in range(8, 16):
        core.on_scored_look(ScoredLook("r1", ((3.0, 2.0, 0.45), (6.0, 3.0, 0.85)), 0.1 * k),
                            0.1 * k)
        core.sense(0.1 * k)
        SearchServer._publish_estimate(server, 0.1 * k)  # type: ignore[arg-type]
        SearchAgent._estimate(agent, 0.1 * k)  # type: ignore[arg-type]
    track = core.confirmed()
    assert track is not None
    assert server_events == agent_events
    assert len(agent_events) == 1 and agent_events[0]["track"] == track.track_id
    assert agent_events[0]["xy"] == pytest.approx([6.0, 3.0], abs=0.2)
    for pub in (server._estimate_pub, agent._estimate_pub):
        assert pub.msgs
        last = pub.msgs[-1].pose.pose.position  # type: ignore[attr-defined]
        assert (last.x, last.y) == pytest.approx((track.x_m, track.y_m))


def test_without_identity_the_report_is_the_belief() -> None:
    robots = {"r1": {"rank": 1, "max_speed_mps": 1.0, "fov_half_width_m": 2.0}}
    core = SearchCore(RosParams.model_validate({"robots": robots}), make_planner("hierarchical"),
                      np.random.default_rng(0))
    assert core.reported() is None  # no map yet
    frame = Frame(0.0, 0.0, 0.5, 20, 20)
    core.on_map(OccupancyMap(frame, np.zeros(frame.shape, np.int8)))
    rep, est = core.reported(), core.estimate()
    assert rep is not None and est is not None and rep.track is None
    assert rep.xy == est.mean_xy and rep.found == est.found
