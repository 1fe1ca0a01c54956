"""The ROS parameters file: schema, sections, errors naming the key, round trip."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from teamsearch.errors import InputError
from teamsearch.ros.params import (
    SERVER_NODE,
    RosParams,
    dump_params,
    example_params_path,
    load_params,
    params_from_document,
    write_params,
)

ROBOT = {"rank": 1, "max_speed_mps": 1.0, "fov_half_width_m": 2.0}


def _doc(**params: object) -> dict[str, object]:
    return {"/**": {"ros__parameters": {"robots": {"r1": ROBOT}, **params}}}


def test_example_file_loads_for_every_node() -> None:
    path = example_params_path()
    server = load_params(path, node_names=(SERVER_NODE,))
    agent = load_params(path, node_names=("teamsearch_agent", "teamsearch_agent_robot2"))
    assert [r.name for r in server.ranked()] == ["robot1", "robot2", "robot3"]
    assert server.robot("robot2").rank == 2
    assert server.replan_period_s == 2.0 and server.use_sim_time
    assert agent.robot("robot1").resolved_pose_topic == "/robot1/pose"
    assert agent.robot("robot3").goal_topic == "/robot3/goal_pose"


def test_node_section_overrides_wildcard_and_merges_nested() -> None:
    doc = _doc(replan_period_s=4.0, qos={"pose_depth": 3})
    doc[SERVER_NODE] = {"ros__parameters": {"replan_period_s": 1.5, "qos": {"map_depth": 2}}}
    p = params_from_document(doc, node_names=(SERVER_NODE,))
    assert p.replan_period_s == 1.5
    assert (p.qos.pose_depth, p.qos.map_depth) == (3, 2)
    assert params_from_document(doc, node_names=("other",)).replan_period_s == 4.0


@pytest.mark.parametrize(
    ("params", "key", "words"),
    [
        ({"replan_perid_s": 1.0}, "replan_perid_s", "unknown key"),
        ({"replan_period_s": -1.0}, "replan_period_s", "greater than 0"),
        ({"robots": {"r1": {**ROBOT, "colour": "red"}}}, "robots.r1.colour", "unknown key"),
        ({"robots": {"r1": {**ROBOT, "pose_type": "Pose"}}}, "robots.r1.pose_type", "PoseStamped"),
        ({"robots": {"r1": {"rank": 1, "max_speed_mps": 1.0}}}, "robots.r1.fov_half_width_m",
         "required"),
        ({"robots": {"r1": {**ROBOT, "max_speed_mps": float("nan")}}},
         "robots.r1.max_speed_mps", "finite"),
        ({"robots": {"r1": {**ROBOT, "detector_rate_hz": 0.0}}},
         "robots.r1.detector_rate_hz", "greater than 0"),
    ],
)
def test_bad_value_names_file_and_key(params: dict[str, object], key: str, words: str) -> None:
    with pytest.raises(InputError) as err:
        params_from_document(_doc(**params), node_names=(), source="team.yaml")
    assert err.value.source == "team.yaml"
    assert err.value.key == key
    assert words in err.value.reason


def test_team_rules() -> None:
    two = {"a": ROBOT, "b": ROBOT}
    with pytest.raises(InputError, match="ranks must be unique"):
        params_from_document(_doc(robots=two), node_names=())
    with pytest.raises(InputError, match="not a valid ROS name"):
        params_from_document(_doc(robots={"9lives": ROBOT}), node_names=())
    with pytest.raises(InputError, match="at least one robot"):
        params_from_document(_doc(robots={}), node_names=())


def test_file_errors_are_input_errors(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="file does not exist"):
        load_params(tmp_path / "missing.yaml", node_names=())
    bad = tmp_path / "bad.yaml"
    bad.write_text("a: [1, 2\n")
    with pytest.raises(InputError, match="YAML does not parse at line"):
        load_params(bad, node_names=())
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text(yaml.safe_dump({"teamsearch_sim": {"ros__parameters": {}}}))
    with pytest.raises(InputError, match="no section for this node"):
        load_params(wrong, node_names=(SERVER_NODE,))
    flat = tmp_path / "flat.yaml"
    flat.write_text(yaml.safe_dump({"/**": {"robots": {}}}))
    with pytest.raises(InputError, match="ros__parameters"):
        load_params(flat, node_names=())


@given(
    n=st.integers(1, 5),
    period=st.floats(0.1, 100.0, allow_nan=False),
    speeds=st.lists(st.floats(0.05, 5.0), min_size=5, max_size=5),
)
def test_dump_load_round_trip(n: int, period: float, speeds: list[float]) -> None:
    robots = {
        f"robot{i + 1}": {"rank": n - i, "max_speed_mps": speeds[i], "fov_half_width_m": 1.0}
        for i in range(n)
    }
    p = RosParams.model_validate({"robots": robots, "replan_period_s": period})
    again = params_from_document(yaml.safe_load(dump_params(p)), node_names=())
    assert again == p


def test_write_params_is_atomic_and_loadable(tmp_path: Path) -> None:
    p = params_from_document(_doc(), node_names=())
    out = tmp_path / "p.yaml"
    write_params(p, out)
    assert load_params(out, node_names=()) == p
    assert [f.name for f in tmp_path.iterdir()] == ["p.yaml"]
