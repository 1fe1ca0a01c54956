"""``teamsearch bench``: same rows serial / 2 processes / Dask, resume after kill -9 and Ctrl-C."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from teamsearch.cli import main
from teamsearch.experiments.bench import WALL_CLOCK_COLUMNS
from teamsearch.experiments.results import ResultsTable

BENCH = [
    "bench",
    "paper-13m-2r-v1",
    "--agents",
    "1,2",
    "--planners",
    "hierarchical,nearest-frontier",
    "--episodes",
    "3",
    "--seed",
    "21",
    "--max-time",
    "5",
]
TOTAL = 2 * 2 * 3


def _rows(out: Path) -> list[dict[str, Any]]:
    table = ResultsTable.open(out / "results.csv")
    return [{k: v for k, v in r.items() if k not in WALL_CLOCK_COLUMNS} for r in table.rows]


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("bench") / "serial"
    assert main([*BENCH, "--out", str(out)]) == 0
    return out


def test_serial_bench_outputs(reference: Path) -> None:
    rows = _rows(reference)
    assert len(rows) == TOTAL
    assert len({(r["planner"], r["agents"], r["episode"]) for r in rows}) == TOTAL
    # paired: the seed depends on the episode index only
    by_episode: dict[int, set[int]] = {}
    for r in rows:
        by_episode.setdefault(int(r["episode"]), set()).add(int(r["seed"]))
    assert all(len(seeds) == 1 for seeds in by_episode.values())
    assert len({next(iter(s)) for s in by_episode.values()}) == 3
    summary = json.loads((reference / "summary.json").read_text())
    groups = {(g["planner"], g["agents"]): g for g in summary["groups"]}
    assert set(groups) == {(p, n) for p in ("hierarchical", "nearest-frontier") for n in (1, 2)}
    for (planner, n), g in groups.items():
        mine = [r for r in rows if r["planner"] == planner and r["agents"] == n]
        found = [r for r in mine if r["found"]]
        assert g["episodes"] == 3 and g["found"] == len(found)
        assert g["success_rate"] == pytest.approx(len(found) / 3)
        if found:
            mean = sum(float(r["time_to_find_s"]) for r in found) / len(found)
            assert g["time_to_find_s"]["mean"] == pytest.approx(mean)
    for name in ("time_to_find.png", "coverage_efficiency.png", "bench.json"):
        assert (reference / name).exists()
    # throughput: every episode's CPU seconds, summed into episodes per CPU-minute
    cpu = [float(r["cpu_s"]) for r in ResultsTable.open(reference / "results.csv").rows]
    assert len(cpu) == TOTAL and all(c > 0 for c in cpu)
    speed = summary["throughput"]
    assert speed["episodes"] == TOTAL
    assert speed["episodes_per_cpu_minute"] == pytest.approx(60.0 * TOTAL / sum(cpu))


def test_two_workers_and_dask_give_the_serial_rows(reference: Path, tmp_path: Path) -> None:
    assert main([*BENCH, "--out", str(tmp_path / "pool"), "--workers", "2", "--no-plots"]) == 0
    assert _rows(tmp_path / "pool") == _rows(reference)
    dask = tmp_path / "dask"
    argv = [*BENCH, "--out", str(dask), "--scheduler", "local", "--workers", "2", "--no-plots"]
    assert main(argv) == 0
    assert _rows(dask) == _rows(reference)


CHILD = Path(__file__).with_name("bench_child.py")


def _interrupted(out: Path, after_rows: int, signum: int) -> subprocess.CompletedProcess[str]:
    """The bench in a child process that gets ``signum`` right after row ``after_rows``."""
    argv = [sys.executable, str(CHILD), str(after_rows), str(signum), *BENCH]
    return subprocess.run(
        [*argv, "--out", str(out), "--no-plots"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, timeout=600,
    )


def test_resume_after_kill_9(reference: Path, tmp_path: Path) -> None:
    out = tmp_path / "killed"
    proc = _interrupted(out, 2, signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    # every row on disk before the kill survives it, and nothing after it was written
    assert len(ResultsTable.open(out / "results.csv").rows) == 2
    assert not (out / "summary.json").exists()
    assert main([*BENCH, "--out", str(out), "--no-plots"]) == 0
    assert _rows(out) == _rows(reference)


def test_ctrl_c_exits_130_and_resumes(reference: Path, tmp_path: Path) -> None:
    out = tmp_path / "interrupted"
    proc = _interrupted(out, 1, signal.SIGINT)
    assert proc.returncode == 130, proc.stderr
    assert "Traceback" not in proc.stderr and "interrupted" in proc.stderr, proc.stderr
    csv = (out / "results.csv").read_text()
    assert csv.endswith("\n"), csv[-200:]  # no torn line after a Ctrl-C
    assert len(ResultsTable.open(out / "results.csv").rows) == 1
    assert not (out / "summary.json").exists()
    assert not [p for p in os.listdir(out) if p.startswith(".")]
    assert main([*BENCH, "--out", str(out), "--no-plots"]) == 0
    assert _rows(out) == _rows(reference)


def test_other_settings_in_the_same_out_are_refused(
    reference: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = [*BENCH, "--out", str(reference)]
    argv[argv.index("--seed") + 1] = "99"  # (more --episodes extend it: test_first_hour)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "other settings" in err[0] and "seed" in err[0]


def test_planners_all_runs_every_registered_planner(tmp_path: Path) -> None:
    from teamsearch.planning.registry import available_planners

    argv = ["bench", "paper-13m-1r-v1", "--planners", "all", "--episodes", "1", "--max-time", "1"]
    assert main([*argv, "--out", str(tmp_path / "all"), "--no-plots"]) == 0
    assert [r["planner"] for r in _rows(tmp_path / "all")] == list(available_planners())
