"""What a new user hits in the first hour (issue 19): each test runs the real ``teamsearch``
command in a subprocess, in a fresh folder, as a user would."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

from teamsearch.experiments.bench import summarize_rows
from teamsearch.experiments.results import ResultsTable
from teamsearch.experiments.suites import get_suite

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"
HOUSE = DATA / "floorplans" / "houseexpo_png" / "5c4be780b96b712ac871b4812ed81222.png"
ROS_PGM = DATA / "rosmaps" / "turtlebot3_world" / "map.pgm"
ROOMS = DATA / "movingai" / "room" / "8room_000.map"


def _cli(*args: str, cwd: Path, prelude: str = "", timeout: float = 1800
         ) -> subprocess.CompletedProcess[str]:
    """``python -m teamsearch ARGS`` in ``cwd`` (``prelude``: Python run first, e.g. to make a
    package unimportable as on an install without it). A hang is ended by the test's own time
    limit (pytest-timeout, scaled by the machine's load); ``timeout`` is only the backstop (180 s
    failed these seconds-long commands at load 20)."""
    code = f"{prelude}\nimport sys\nfrom teamsearch.cli import main\nsys.exit(main(sys.argv[1:]))"
    cmd = [sys.executable, "-c", code, *args] if prelude else [
        sys.executable, "-m", "teamsearch", *args]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=cwd, timeout=timeout)


def _one_error_line(proc: subprocess.CompletedProcess[str]) -> str:
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("teamsearch: error: "), proc.stderr
    return lines[0]


def _table_value(text: str, label: str) -> str:
    rows = [ln for ln in text.splitlines() if ln.startswith(label + "  ")]
    assert len(rows) == 1, (label, text)
    return rows[0][len(label):].strip()


def _notes_before_simulating(args: list[str], cwd: Path) -> list[str]:
    """Start ``teamsearch ARGS``, read its notes up to the first table, then Ctrl-C it (what a
    user told "this takes half an hour" does): the notes, and exit 130 with nothing written."""
    # a test run started in the background (`cmd &`) ignores SIGINT, and a child inherits
    # that: the user's Ctrl-C must reach this one
    proc = subprocess.Popen([sys.executable, "-m", "teamsearch", *args], cwd=cwd, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert proc.stdout is not None
    notes, head = [], []
    try:
        for line in proc.stdout:
            head.append(line)
            if line.startswith("note: "):
                notes.append(line[len("note: "):].strip())
            if line.strip() == "" and len(head) > 2:  # the blank line before the simulation
                break
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130 and "Traceback" not in err, err
    return notes


# ------------------------------------------------------------------ 1. plain images
@pytest.mark.parametrize("image", [HOUSE, ROS_PGM], ids=["houseexpo-png", "ros-pgm"])
def test_every_plain_image_needs_a_resolution(image: Path, tmp_path: Path) -> None:
    line = _one_error_line(_cli("run", str(image), cwd=tmp_path))
    assert image.name in line and "needs a resolution" in line and "--resolution" in line
    assert not (tmp_path / "runs").exists()


def test_a_grid_of_minutes_is_announced_with_the_resolution_that_fixes_it(
        tmp_path: Path) -> None:
    notes = _notes_before_simulating(["run", str(HOUSE), "--resolution", "0.02"], tmp_path)
    size = [n for n in notes if "1128 x 770 cells at 0.02 m" in n]
    assert len(size) == 1, notes
    assert "--resolution 0.04" in size[0] and "min of wall time" in size[0], size
    assert not (tmp_path / "runs" / f"{HOUSE.stem}-hierarchical-s0" / "summary.json").exists()


def test_a_world_the_time_limit_cannot_cover_is_announced(tmp_path: Path) -> None:
    notes = _notes_before_simulating(["run", str(ROOMS)], tmp_path)
    assert any("512 x 512 cells at 1 m" in n and "--max-time" in n for n in notes), notes
    sliver = [n for n in notes if "perfect sweep" in n]
    assert len(sliver) == 1 and "at most 1.7 %" in sliver[0], notes


# ------------------------------------------------------------------ 2. a Moving AI map as given
def test_a_moving_ai_map_given_directly_is_searched_until_the_time_limit(tmp_path: Path) -> None:
    # before issue 19 every robot's path was rejected (it cut a wall of its coarse start
    # block) and the episode ended `exhausted` at 36.5 s with 0.08 % coverage
    proc = _cli("run", str(ROOMS), "--max-time", "40", "--no-animation", "--out", "r",
                cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert s["end_reason"] == "max-time" and s["sim_time_s"] == pytest.approx(40.0)
    assert s["final_coverage"] > 0.001
    assert _table_value(proc.stdout, "search ended") == (
        f"time limit at 40.0 s, {100 * s['final_coverage']:.1f} % of the reachable free "
        "area seen")


@pytest.mark.parametrize(("mode", "words"), [
    ("one-time", "target found"), ("coverage", "95 % of the reachable free area seen")])
def test_the_result_table_names_the_end_in_words(mode: str, words: str, tmp_path: Path) -> None:
    proc = _cli("run", "paper-13m-3r-v1", "--mode", mode, "--no-animation", "--out", "r",
                cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert s["end_reason"] == ("found" if mode == "one-time" else "covered")
    assert _table_value(proc.stdout, "search ended").startswith(
        f"{words} at {s['sim_time_s']:.1f} s, {100 * s['final_coverage']:.1f} %")


# ------------------------------------------------------------------ 3. the base install
def test_matplotlib_is_part_of_the_base_install() -> None:
    # [project] dependencies (tomllib is Python >= 3.11 only; the list is one plain block)
    text = (REPO / "pyproject.toml").read_text()
    base = text.split("\ndependencies = [", 1)[1].split("\n]", 1)[0]
    assert any(ln.strip().startswith('"matplotlib>=') for ln in base.splitlines()), base


def test_without_matplotlib_run_keeps_its_results_and_skips_the_figures(tmp_path: Path) -> None:
    # an install that lost matplotlib (a system Python, --no-deps): `import matplotlib` fails
    proc = _cli("run", "paper-13m-2r-v1", "--max-time", "3", "--out", "r", cwd=tmp_path,
                prelude="import sys; sys.modules['matplotlib'] = None")
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    skipped = [ln for ln in proc.stdout.splitlines() if "figures skipped" in ln]
    assert len(skipped) == 1 and "teamsearch[viz]" in skipped[0]
    assert sorted(p.name for p in (tmp_path / "r").iterdir()) == ["summary.json"]
    assert _table_value(proc.stdout, "search ended").startswith("time limit at 3.0 s")


# ------------------------------------------------------------------ 4. bench folders
BENCH = ["bench", "paper-13m-1r-v1", "--max-time", "4", "--no-plots"]


def _rows(folder: Path) -> list[dict[str, Any]]:
    wall = {"wall_s", "plan_ms_median", "plan_ms_p95", "plan_ms_max", "plan_ms_mean"}
    return [{k: v for k, v in r.items() if k not in wall}
            for r in ResultsTable.open(folder / "results.csv").rows]


def test_benches_of_the_readme_get_their_own_folders_and_extend(tmp_path: Path) -> None:
    one = _cli(*BENCH, "--episodes", "2", cwd=tmp_path)
    cov = _cli(*BENCH, "--episodes", "2", "--mode", "coverage", cwd=tmp_path)
    assert one.returncode == 0 and cov.returncode == 0, (one.stderr, cov.stderr)
    folders = sorted((tmp_path / "runs").iterdir())
    assert len(folders) == 2 and all(f.name.startswith("bench-paper-13m-1r-v1-") for f in folders)
    assert any("coverage" in f.name for f in folders)
    first = next(f for f in folders if "coverage" not in f.name)
    before = _rows(first)
    more = _cli(*BENCH, "--episodes", "3", cwd=tmp_path)
    assert more.returncode == 0, more.stderr
    assert f"resuming: 2 of 3 episodes already in runs/{first.name}" in more.stdout
    after = _rows(first)
    assert [r["episode"] for r in after] == [0, 1, 2] and after[:2] == before
    settings = json.loads((first / "bench.json").read_text())["settings"]
    assert settings["episodes"] == 3


def test_fewer_episodes_than_a_folder_holds_is_one_line(tmp_path: Path) -> None:
    assert _cli(*BENCH, "--episodes", "2", "--out", "b", cwd=tmp_path).returncode == 0
    line = _one_error_line(_cli(*BENCH, "--episodes", "1", "--out", "b", cwd=tmp_path))
    assert "holds 2 episodes per combination" in line and "--episodes 2" in line


# ------------------------------------------------------------------ 5. the size of a bench
def test_dry_run_prints_the_episode_count_and_an_estimate_and_runs_nothing(
        tmp_path: Path) -> None:
    sel = get_suite("quality-v1").select(quick=True)
    expected = sum(len(c.agents) for c in sel.cells) * len(sel.planners) * sel.episodes
    proc = _cli("bench", "--suite", "quality-v1", "--quick", "--workers", "2", "--dry-run",
                cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    line = proc.stdout.strip().splitlines()[-1]
    assert line.startswith(f"bench: {expected:,} episodes ("), line
    assert " on 2 workers (a rough estimate); into runs/bench-quality-v1-quick-" in line
    assert not (tmp_path / "runs").exists()


# ------------------------------------------------------------------ 6. documented, now there
def test_coverage_benches_have_a_p90_and_a_worst() -> None:
    rows = [{"scenario": "s", "planner": "p", "agents": 1, "episode": k, "found": False,
             "end_reason": "covered", "time_to_95_coverage_s": t}
            for k, t in enumerate([10.0, 20.0, 30.0])]
    t = summarize_rows(rows)[0]["time_to_95_coverage_s"]
    assert t["worst"] == 30.0 and t["p90"] == pytest.approx(28.0)
    rows[1]["time_to_95_coverage_s"] = None  # an episode that never covered: never
    assert summarize_rows(rows)[0]["time_to_95_coverage_s"]["worst"] is None


def test_an_unknown_flag_points_to_the_subcommands_help(tmp_path: Path) -> None:
    assert "(see 'teamsearch run --help')" in _one_error_line(
        _cli("run", "paper-13m-1r-v1", "--bogus", cwd=tmp_path))
    assert "(see 'teamsearch ros sim --help')" in _one_error_line(
        _cli("ros", "sim", "paper-13m-1r-v1", "--quiet", "--bogus", cwd=tmp_path))


@pytest.mark.parametrize("command", ["sim", "demo"])
def test_ros_sim_and_demo_take_quiet(command: str, tmp_path: Path) -> None:
    proc = _cli("ros", command, "--help", cwd=tmp_path)
    assert proc.returncode == 0 and "--quiet" in proc.stdout, proc.stderr
    if command == "demo":
        assert "default 3" in " ".join(proc.stdout.split())


def test_ros_params_has_the_comments_of_the_shipped_file_and_loads(tmp_path: Path) -> None:
    from teamsearch.ros.params import AGENT_NODE, load_params

    proc = _cli("ros", "params", "paper-13m-2r-v1", "--out", "team.yaml", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    text = (tmp_path / "team.yaml").read_text()
    assert text.startswith("# teamsearch ROS 2 parameters for the team of scenario "
                           "paper-13m-2r-v1")
    assert "rank: 1               # 1 = leader" in text and "# follow /clock" in text
    data = yaml.safe_load(text)["/**"]["ros__parameters"]
    assert sorted(data["robots"]) == ["robot1", "robot2"]
    assert load_params(tmp_path / "team.yaml", node_names=(AGENT_NODE,)).robots



def test_the_demo_warms_up_only_its_kind_and_a_later_warm_up_the_rest(tmp_path: Path) -> None:
    code = ("from teamsearch.experiments.warmup import DEMO_SCOPE, warm_up, warm_up_scenarios\n"
            "total = sum(len(p) for _, p in warm_up_scenarios())\n"
            "a = warm_up(DEMO_SCOPE); b = warm_up(); c = warm_up()\n"
            "print(a.episodes, b.episodes, total, c is b)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr
    demo, rest, total, same = proc.stdout.split()
    assert (int(demo), int(rest), same) == (1, int(total) - 1, "True")
