"""``teamsearch run`` and ``teamsearch demo``: the files they write and what is in them."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from PIL import Image

from teamsearch.cli import main

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"

REQUIRED = {
    "scenario",
    "planner",
    "seed",
    "found",
    "time_to_find_s",
    "time_to_95_coverage_s",
    "coverage_efficiency",
    "collisions",
    "sim_time_s",
    "steps",
    "plan_ms",
    "wall_s",
    "path_length_m",
    "entropy_curve",
    "coverage_curve",
    "config",
}


def _summary(out: Path) -> dict[str, Any]:
    data: dict[str, Any] = json.loads((out / "summary.json").read_text())
    return data


def _table_value(text: str, label: str) -> str:
    """The value column of the printed table's row ``label``."""
    rows = [line for line in text.splitlines() if line.startswith(label + "  ")]
    assert len(rows) == 1, (label, text)
    return rows[0][len(label):].strip()


def _result_table_says_what_the_summary_says(text: str, s: dict[str, Any]) -> None:
    assert _table_value(text, "target found") == ("yes" if s["found"] else "no")
    t = s["time_to_find_s"]
    assert _table_value(text, "time to find") == ("-" if t is None else f"{t:.1f} s (simulated)")
    eff = s["coverage_efficiency"]
    assert _table_value(text, "coverage efficiency").split(" ")[0] == (
        "-" if eff is None else f"{eff:.2f}")
    assert _table_value(text, "collisions") == str(s["collisions"])


def _no_temp_files(out: Path) -> None:
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]


def test_run_writes_summary_figures_and_animation(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    argv = ["run", "paper-13m-2r-v1", "--planner", "nearest-frontier", "--seed", "4"]
    assert main([*argv, "--max-time", "4", "--out", str(out)]) == 0
    s = _summary(out)
    assert set(s) >= REQUIRED
    assert (s["scenario"], s["planner"], s["seed"]) == ("paper-13m-2r-v1", "nearest-frontier", 4)
    assert set(s["plan_ms"]) == {"median", "p95", "max", "count"}
    assert len(s["path_length_m"]) == 2
    assert s["sim_time_s"] <= 4.0 + 1e-9
    assert s["config"]["max_time_s"] == 4.0
    assert all(len(p) == 2 for p in s["entropy_curve"] + s["coverage_curve"])
    assert s["found"] == (s["time_to_find_s"] is not None)
    for name in ("trajectories.png", "curves.png"):
        with Image.open(out / name) as im:
            assert im.format == "PNG" and im.width > 400
    with Image.open(out / "animation.gif") as gif:
        assert gif.format == "GIF" and gif.n_frames > 3
    _no_temp_files(out)
    text = capsys.readouterr().out
    assert f"wrote {out}/: " in text and "summary.json" in text
    _result_table_says_what_the_summary_says(text, s)


def test_run_is_deterministic_and_agents_override(tmp_path: Path) -> None:
    outs = [tmp_path / "a", tmp_path / "b"]
    for out in outs:
        argv = ["run", "paper-13m-1r-v1", "--agents", "3", "--seed", "9", "--max-time", "3"]
        assert main([*argv, "--no-animation", "--out", str(out)]) == 0
    a, b = (_summary(o) for o in outs)
    assert not (outs[0] / "animation.gif").exists()
    for s in (a, b):
        s.pop("wall_s")
        s.pop("plan_ms")
    assert a == b
    assert len(a["path_length_m"]) == 3
    assert [r["rank"] for r in a["config"]["agents"]] == [1, 2, 3]


def test_run_on_a_real_map_places_default_robots(tmp_path: Path) -> None:
    ros_map = DATA / "rosmaps" / "lse_arena" / "lse_arena.yaml"
    out = tmp_path / "lse"
    argv = ["run", str(ros_map), "--agents", "2", "--max-time", "2", "--no-animation"]
    assert main([*argv, "--out", str(out)]) == 0
    s = _summary(out)
    assert len(s["path_length_m"]) == 2
    assert s["collisions"] == 0


def test_demo_prints_the_table(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--no-animation"]) == 0
    text = capsys.readouterr().out
    s = _summary(out)
    assert s["scenario"] == "demo-3r-v1" and set(s) >= REQUIRED
    # one row per robot of the scenario, with its rank, speed and distance driven
    for agent in s["config"]["agents"]:
        name = agent["name"]
        cols = _table_value(text, name).split()
        assert cols[0] == str(agent["rank"])
        assert cols[1:3] == [f"{agent['max_speed_mps']:.2f}", "m/s"]
        assert cols[-2:] == [f"{s['path_length_m'][name]:.1f}", "m"]
    assert {a["name"] for a in s["config"]["agents"]} == {"scout", "rover", "crawler"}
    _result_table_says_what_the_summary_says(text, s)
    assert (out / "trajectories.png").exists() and (out / "curves.png").exists()


def test_mp4_needs_ffmpeg(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from teamsearch.viz.animation import ffmpeg_available

    out = tmp_path / "mp4"
    argv = ["run", "paper-13m-1r-v1", "--max-time", "2", "--video", "mp4", "--out", str(out)]
    if ffmpeg_available():
        assert main(argv) == 0
        assert (out / "animation.mp4").stat().st_size > 0
    else:
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "ffmpeg" in err[0]
        assert not out.exists()


def test_scenarios_and_planners_list_the_registries(capsys: pytest.CaptureFixture[str]) -> None:
    from teamsearch.planning.registry import available_planners
    from teamsearch.sim.scenarios import list_scenarios

    assert main(["scenarios"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:4] == ["id", "map", "agents", "mode"]
    listed = {line.split()[0] for line in lines[2:]}
    assert listed == set(list_scenarios())
    row = next(line for line in lines if line.startswith("paper-13m-3r-v1 "))
    assert " 3 " in row and "one-time" in row and "13x13 m" in row
    assert main(["planners"]) == 0
    assert capsys.readouterr().out.split() == list(available_planners())
