"""README.md's commands run top to bottom in one folder (``benchmarks/readme_commands.py``)."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "benchmarks" / "readme_commands.py"


def _runner() -> ModuleType:
    spec = importlib.util.spec_from_file_location("readme_commands", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_every_teamsearch_command_of_the_readme_is_run() -> None:
    rc = _runner()
    commands = rc.plan(REPO / "README.md")
    run = [c.text for c in commands if not c.action.startswith("skip")]
    # the README's commands as a user reads them, continuation lines joined, comments dropped
    for expected in (
        "teamsearch run ../shared/data/floorplans/houseexpo_png/"
        "5c4be780b96b712ac871b4812ed81222.png --resolution 0.1 --start entry --agents 3",
        "teamsearch bench --suite quality-v1 --split report --episodes 30 --workers 2 --dry-run",
        "teamsearch ros demo paper-25m-5r-v1 --seed 3 --time-scale 2",
        "teamsearch ros params paper-13m-3r-v1 --out team.yaml",
    ):
        assert expected in run, run
    # only installs, the whole suite and the "or instead" agent are left out
    skipped = {c.text: c.action for c in commands if c.action.startswith("skip")}
    assert all(a.startswith(("skip: installs", "skip: the whole", "skip: the alternative",
                             "skip: records a live", "skip: evaluates a bag logged",
                             "skip: trains a policy"))
               for a in skipped.values()), skipped
    assert "make test" in skipped and "teamsearch demo" not in skipped
    assert any(c.text.startswith("dask scheduler") and c.action == "background"
               for c in commands)
    assert any(c.text.startswith("teamsearch ros serve") and c.action == "server"
               for c in commands)
    # the headline command, continuation lines joined
    assert any(t.startswith("teamsearch bench --suite quality-v1 --split report --agents 3 "
                            "--start entry ") for t in run), run
    assert rc.shrink("teamsearch bench x --episodes 200 --out o", "1", "3") == (
        "teamsearch bench x --out o --episodes 1 --max-time 3")
    assert rc.shrink("teamsearch suites", "1", "3") == "teamsearch suites"


def test_the_fast_subset_leaves_out_only_ros_dask_and_the_benches_that_run() -> None:
    rc = _runner()
    full = rc.plan(REPO / "README.md")
    quick = rc.fast(full)
    assert [c.text for c in quick] == [c.text for c in full]
    left_out = {c.text for c in quick if c.action.startswith("skip: --fast")}
    assert left_out and all(t.startswith(("teamsearch ros demo", "teamsearch ros sim",
                                          "teamsearch ros serve", "dask "))
                            or "--scheduler tcp://" in t
                            or (t.startswith("teamsearch bench ") and "--dry-run" not in t)
                            for t in left_out), left_out
    ran = [c.text for c in quick if c.action == "run"]
    assert any(t.startswith("teamsearch bench ") and "--dry-run" in t for t in ran), ran
    assert any(t.startswith("teamsearch run ") for t in ran), ran
    assert rc.shrink("teamsearch run x --agents 2", None, "3", quick=True) == (
        "teamsearch run x --agents 2 --no-animation --max-time 3")
    assert rc.shrink("make demo", "1", "3", quick=True) == "teamsearch demo --no-animation"


def _run_readme(tmp_path: Path, *flags: str, episodes: str = "1") -> tuple[Path, str]:
    # a folder beside the shared data, as a clone of the repository is
    (tmp_path / "shared").symlink_to(REPO.parent / "shared")
    work = tmp_path / "clone"
    env = {**os.environ, "TEAMSEARCH_README_EPISODES": episodes,
           "TEAMSEARCH_README_MAX_TIME": "3"}
    proc = subprocess.run([sys.executable, str(SCRIPT), "--workdir", str(work), *flags],
                          env=env, capture_output=True, text=True, timeout=3600, check=False)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    assert ", 0 failed" in proc.stdout
    return work, proc.stdout


@pytest.mark.subset_of("test_the_readme_runs_top_to_bottom_in_one_folder")
@pytest.mark.timeout(300)
def test_the_readme_fast_subset_runs_top_to_bottom_in_one_folder(tmp_path: Path) -> None:
    work, out = _run_readme(tmp_path, "--fast", episodes="")  # the report half as written
    assert (work / "runs" / "demo" / "summary.json").exists()
    assert not (work / "runs" / "demo" / "animation.gif").exists()
    assert (work / "runs" / "one" / "summary.json").exists()
    assert (work / "team.yaml").exists()
    assert "12,180 episodes" in out  # the report half's size, printed by its --dry-run
    assert not list((work / "runs").glob("bench-*/results.csv"))


@pytest.mark.slow
@pytest.mark.ros
@pytest.mark.xdist_group("readme")  # in its own network namespace: beside the other ROS tests
@pytest.mark.timeout(3600)
def test_the_readme_runs_top_to_bottom_in_one_folder(tmp_path: Path) -> None:
    work, _ = _run_readme(tmp_path)
    assert (work / "runs" / "demo" / "summary.json").exists()
    assert (work / "team.yaml").exists()
