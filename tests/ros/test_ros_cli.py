"""``teamsearch ros ...``: one-line errors with exit 2, the params and demo command lines."""

from __future__ import annotations

from pathlib import Path

import pytest

from teamsearch.cli import main
from teamsearch.ros.cli import demo_commands
from teamsearch.ros.params import SERVER_NODE, load_params


def test_bad_params_file_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    robots: {r1: {rank: 1, max_speed_mps: 1.0, "
                   "fov_half_width_m: 1.0, colour: red}}\n")
    assert main(["ros", "serve", "--params", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err == f"teamsearch: error: {bad}: robots.r1.colour: unknown key\n"


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["ros", "sim", "no-such-scenario"], "neither a registered scenario"),
        (["ros", "sim", "paper-13m-3r-v1", "--time-scale", "0"], "must be > 0"),
        (["ros", "agent", "--name", "r1", "--rank", "0", "--params", "x.yaml"], "must be >= 1"),
        (["ros", "serve", "--params", "/no/such/file.yaml"], "file does not exist"),
    ],
)
def test_bad_flags(argv: list[str], words: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1


def test_params_command_writes_a_loadable_file(tmp_path: Path) -> None:
    out = tmp_path / "team.yaml"
    assert main(["ros", "params", "paper-13m-3r-v1", "--out", str(out)]) == 0
    p = load_params(out, node_names=(SERVER_NODE,))
    assert [r.name for r in p.ranked()] == ["robot1", "robot2", "robot3"]
    assert p.use_sim_time and p.replan_period_s == 2.0
    assert p.robot("robot1").fov_half_width_m == 2.0


def test_demo_launches_sim_plus_server_or_one_agent_per_robot(tmp_path: Path) -> None:
    params = load_params(
        Path(__file__).resolve().parents[2] / "src/teamsearch/data/ros/paper-13m-3r-v1.yaml",
        node_names=(),
    )
    central = demo_commands(tmp_path / "p.yaml", "paper-13m-3r-v1", seed=3, time_scale=2.0,
                            max_time_s=None, agents=None)
    assert list(central) == ["sim", "serve"]
    assert central["sim"][-6:] == ["--seed", "3", "--params", str(tmp_path / "p.yaml"),
                                   "--time-scale", "2.0"]
    decentral = demo_commands(tmp_path / "p.yaml", "paper-13m-3r-v1", seed=3, time_scale=2.0,
                              max_time_s=50.0, agents=params)
    assert list(decentral) == ["sim", "agent:robot1", "agent:robot2", "agent:robot3"]
    assert decentral["agent:robot2"][-5:] == ["robot2", "--rank", "2", "--params",
                                              str(tmp_path / "p.yaml")]
    assert decentral["sim"][-2:] == ["--max-time", "50.0"]
