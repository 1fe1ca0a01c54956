"""The viewer configurations: the RViz config (``teamsearch ros rviz-config``) and the shipped
Foxglove layout show the team's topics, and the shipped files are what the code generates."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from teamsearch.cli import main
from teamsearch.record.viewers import foxglove_layout, rviz_config
from teamsearch.ros.params import SERVER_NODE, RosParams, example_params_path, load_params

DATA = Path(__file__).resolve().parents[2] / "src" / "teamsearch" / "data"


def _params() -> RosParams:
    return load_params(example_params_path(), node_names=(SERVER_NODE,))


def test_rviz_config_shows_every_robot(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["ros", "rviz-config"]) == 0
    text = capsys.readouterr().out
    config = yaml.safe_load(text)
    manager = config["Visualization Manager"]
    assert manager["Global Options"]["Fixed Frame"] == "map"
    topics = {d["Topic"]["Value"]: d for d in manager["Displays"] if "Topic" in d}
    for r in _params().ranked():
        assert topics[f"/{r.name}/plan"]["Class"] == "rviz_default_plugins/Path"
        assert topics[f"/{r.name}/fov"]["Class"] == "rviz_default_plugins/Polygon"
    assert topics["/map"]["Topic"]["Durability Policy"] == "Transient Local"
    assert topics["/candidates"]["Class"] == "rviz_default_plugins/MarkerArray"
    assert not topics["/truth/map"]["Enabled"]  # ground truth hidden until asked for
    assert text == (DATA / "ros" / "search.rviz").read_text()


def test_shipped_foxglove_layout_is_generated() -> None:
    text = foxglove_layout(_params())
    layout = json.loads(text)
    panel = layout["configById"][layout["layout"]["first"]]
    assert panel["followTf"] == "map"
    assert {f"/{r.name}/pose" for r in _params().ranked()} <= set(panel["topics"])
    assert text == (DATA / "foxglove" / "teamsearch-layout.json").read_text()
    assert rviz_config(_params()).startswith("# RViz 2 config")
