"""Bad input on the command line: one line on stderr, exit status 2, never a traceback."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from teamsearch.cli import main

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"


def _one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("teamsearch: error: "), err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        ([], "COMMAND"),
        (["fly"], "invalid choice"),
        (["bench", "paper-13m-1r-v1", "--episodes", "0"], "--episodes: must be > 0"),
        (["bench", "paper-13m-1r-v1", "--episodes", "two"], "--episodes"),
        (["bench", "paper-13m-1r-v1", "--agents", "0"], "--agents: must be > 0"),
        (["bench", "paper-13m-1r-v1", "--agents", "1,,2"], "--agents"),
        (["bench", "paper-13m-1r-v1", "--agents", "1,1"], "repeated"),
        (["bench", "paper-13m-1r-v1", "--agents", "-2"], "--agents"),
        (["bench", "paper-13m-1r-v1", "--workers", "0"], "--workers"),
        (["bench", "paper-13m-1r-v1", "--planners", "hierarchical,,x"], "--planners"),
        (["bench", "paper-13m-1r-v1", "--planners", "nope"], "unknown planner 'nope'"),
        (["bench", "paper-13m-1r-v1", "--scheduler", "nowhere"], "--scheduler"),
        (["bench"], "SCENARIO"),
        (["run", "paper-13m-1r-v1", "--seed", "-1"], "--seed: must be >= 0"),
        (["run", "paper-13m-1r-v1", "--seed", "1.5"], "--seed"),
        (["run", "paper-13m-1r-v1", "--max-time", "-3"], "--max-time"),
        (["run", "paper-13m-1r-v1", "--max-time", "nan"], "--max-time"),
        (["run", "paper-13m-1r-v1", "--max-time", "inf"], "--max-time"),
        (["run", "paper-13m-1r-v1", "--agents", "0"], "--agents"),
        (["run", "paper-13m-1r-v1", "--planner", "zzz"], "unknown planner 'zzz'"),
        (["run", "no-such-scenario-v9"], "neither a registered scenario nor an existing file"),
        (["run", "paper-13m-1r-v1", "--bogus"], "unrecognized arguments: --bogus"),
        (["demo", "--seed", "x"], "--seed"),
    ],
)
def test_bad_flags(argv: list[str], needle: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert needle in _one_error_line(captured.err)
    assert captured.out == ""


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("world: {builtin: paper-13m}\nagents_count: 2\nbogus: 1\n", "bogus: unknown key"),
        ("world: {builtin: paper-13m}\nagents_count: 0\n", "agents_count"),
        (
            "world: {builtin: paper-13m}\nagents:\n  - {name: a, max_speed_mps: -1}\n",
            "agents[0].max_speed_mps",
        ),
        ("world: {builtin: paper-13m}\nagents_count: 2\nmax_time_s: [1\n", "YAML"),
        ("world: {builtin: no-such-world}\nagents_count: 1\n", "no-such-world"),
    ],
)
def test_bad_scenario_file(
    text: str, needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _write(tmp_path / "scenario.yaml", text)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert str(path) in line and needle in line
    assert not (tmp_path / "out" / "summary.json").exists()


def test_missing_and_unreadable_maps(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", str(tmp_path / "absent.map")]) == 2
    assert "absent.map" in _one_error_line(capsys.readouterr().err)
    garbage = _write(tmp_path / "garbage.map", "type octile\nheight x\n")
    assert main(["run", str(garbage), "--out", str(tmp_path / "o")]) == 2
    assert "garbage.map" in _one_error_line(capsys.readouterr().err)
    assert main(["bench", str(garbage), "--out", str(tmp_path / "b")]) == 2
    assert "garbage.map" in _one_error_line(capsys.readouterr().err)
    assert not (tmp_path / "b" / "results.csv").exists()


def test_help_exits_zero(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--help"]) == 0
    assert "bench" in capsys.readouterr().out
    assert main(["bench", "--help"]) == 0
    assert "--scheduler" in capsys.readouterr().out


def _run_module(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "teamsearch", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=120,
    )


def test_python_m_teamsearch_missing_map(tmp_path: Path) -> None:
    proc = _run_module("run", "maps/missing.map", cwd=tmp_path)
    assert proc.returncode == 2
    assert "maps/missing.map" in _one_error_line(proc.stderr)
    assert proc.stdout == ""


def test_python_m_teamsearch_unknown_planner(tmp_path: Path) -> None:
    proc = _run_module("bench", "paper-13m-1r-v1", "--planners", "hierarchical,astar", cwd=tmp_path)
    assert proc.returncode == 2
    assert "unknown planner 'astar'" in _one_error_line(proc.stderr)
    assert not (tmp_path / "runs").exists()


def test_real_map_with_bad_resolution_flag_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    ros_map = DATA / "rosmaps" / "lse_arena" / "lse_arena.yaml"
    assert ros_map.exists()
    assert main(["run", str(ros_map), "--agents", "many"]) == 2
    assert "--agents" in _one_error_line(capsys.readouterr().err)
