"""The suite registry: every world loads, the split is by world, bad suite files are named."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml

from teamsearch.cli import main
from teamsearch.errors import InputError
from teamsearch.experiments.bench import BenchSettings, bench_tasks
from teamsearch.experiments.episode import resolve_scenario
from teamsearch.experiments.suites import (
    SUITE_DIR,
    get_suite,
    list_suites,
    load_suite,
    parse_cell_ref,
)

# The fixed split of issue 8 (briefs/split.md): the halves by world.
TUNE = {"house-1eb932", "house-4244ce", "house-4fe59c", "tb3-world", "depot", "lse-arena",
        "8room", "paper-13m"}
REPORT = {"house-5c4be7", "house-68a295", "house-690efa", "tb3-sandbox", "willow", "arena2",
          "paper-25m", "paper-35m", "apartment"}


def test_quality_v1_is_listed_and_split_by_world() -> None:
    assert "quality-v1" in list_suites()
    s = get_suite("quality-v1")
    halves: dict[str, set[str]] = {"tune": set(), "report": set()}
    for w in s.worlds:
        halves[w.split].add(w.name)
    assert halves["tune"] == TUNE and halves["report"] == REPORT
    assert not halves["tune"] & halves["report"]
    tune_refs = {c.world for c in s.select(split="tune").cells}
    report_refs = {c.world for c in s.select(split="report").cells}
    assert tune_refs == TUNE and report_refs == REPORT
    quick = s.select(quick=True)
    assert {c.world for c in quick.cells} <= TUNE
    assert s.world("paper-35m").agents == (1, 3, 5, 10)
    assert {n for w in s.worlds for n in w.agents} >= {1, 3, 5}
    assert set(s.starts) == {"entry", "random"}
    assert "hierarchical" in s.planners and "paper" in s.planners
    assert set(s.frontier_baselines) == {"nearest-frontier", "coordinated-frontier"}


@pytest.mark.parametrize("world", sorted(TUNE | REPORT))
def test_every_suite_world_loads_in_every_start_mode_and_team_size(world: str) -> None:
    s = get_suite("quality-v1")
    w = s.world(world)
    for start in s.starts:
        ref = f"quality-v1/{world}/{start}"
        for n in w.agents:
            spec = resolve_scenario(ref, n)
            assert spec.id == ref and len(spec.agents) == n
            assert spec.start.mode == start
            assert all(a.start_xy_m is None for a in spec.agents)
            assert spec.reachable_free_area_m2 > 1.0


def test_cell_refs_parse_only_for_known_suites() -> None:
    assert parse_cell_ref("quality-v1/willow/random") == ("quality-v1", "willow", "random")
    assert parse_cell_ref("quality-v1/willow/sideways") is None
    assert parse_cell_ref("nosuch-v1/willow/entry") is None
    with pytest.raises(InputError) as e:
        resolve_scenario("quality-v1/nowhere/entry")
    assert "nowhere" in str(e.value) and "willow" in str(e.value)


def test_suite_bench_tasks_use_each_cells_team_sizes() -> None:
    s = get_suite("quality-v1")
    sel = s.select(split="report", agents=(3, 10), starts=("entry",))
    settings = BenchSettings(tuple(c.ref for c in sel.cells), ("hierarchical",), None, 2, 0,
                             team_sizes=tuple(c.agents for c in sel.cells), suite=s.id)
    tasks = bench_tasks(settings)
    sizes = {(t.scenario, t.agents) for t in tasks}
    assert ("quality-v1/paper-35m/entry", 10) in sizes
    assert ("quality-v1/house-5c4be7/entry", 10) not in sizes
    assert all(t.override_agents for t in tasks)
    assert len(tasks) == 2 * len(sizes)
    assert BenchSettings.from_dict(settings.to_dict()) == settings


def _suite_file(tmp_path: Path, change: dict[str, Any]) -> Path:
    data = yaml.safe_load((SUITE_DIR / "quality-v1.yaml").read_text())
    data.update(change)
    data["id"] = "mine-v1"
    p = tmp_path / "mine-v1.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


@pytest.mark.parametrize(
    ("change", "word"),
    [
        ({"worlds": [{"name": "a", "split": "tune", "scenario": "paper-13m-3r-v1"},
                     {"name": "a", "split": "report", "scenario": "paper-25m-5r-v1"}],
          "quick": {"worlds": ["a"], "episodes": 1}}, "unique"),
        ({"quick": {"worlds": ["willow"], "episodes": 1}}, "report half"),
        ({"quick": {"worlds": ["atlantis"], "episodes": 1}}, "not a world"),
        ({"frontier_baselines": ["wavefront"]}, "not one of the planners"),
        ({"agents": [3, 3]}, "distinct"),
        ({"colour": "red"}, "colour"),
        ({"worlds": [{"name": "a", "split": "middle", "scenario": "x"}]}, "worlds[0].split"),
    ],
)
def test_bad_suite_files_are_one_error_naming_the_file(
    tmp_path: Path, change: dict[str, Any], word: str
) -> None:
    p = _suite_file(tmp_path, change)
    with pytest.raises(InputError) as e:
        load_suite(p)
    assert str(p) in str(e.value) and word in str(e.value)


def test_suites_command_lists_the_halves(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["suites"]) == 0
    out = capsys.readouterr().out
    assert "quality-v1" in out and "willow" in out and "report" in out and "--quick" in out


@pytest.mark.parametrize(
    ("argv", "word"),
    [
        (["bench", "--suite", "nosuch-v1"], "unknown suite"),
        (["bench", "--suite", "quality-v1", "--quick", "--split", "report"], "for tuning"),
        (["bench", "paper-13m-3r-v1", "--quick"], "needs --suite"),
        (["bench", "paper-13m-3r-v1", "--suite", "quality-v1"], "not both"),
        (["bench"], "--suite"),
        (["bench", "--suite", "quality-v1", "--agents", "7"], "no world"),
    ],
)
def test_bad_suite_flags_are_one_line(
    argv: list[str], word: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and word in err[0], err
    assert not (tmp_path / "o").exists()
