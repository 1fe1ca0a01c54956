"""Several targets (issue 16, item 3): ``targets: [...]`` and ``goal: all | any``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml

from teamsearch.cli import main
from teamsearch.sim.loading import load_scenario
from teamsearch.sim.simulator import Simulator

BASE: dict[str, Any] = {
    "world": {"builtin": "paper-13m"}, "agents_count": 2, "max_time_s": 300, "dt_s": 0.2,
    "agent_defaults": {"max_speed_mps": 1.0, "fov_half_width_m": 2.0, "range_m": 3.0},
}
THREE = [{"motion": "static"}, {"motion": "static"},
         {"motion": "random-waypoints", "speed_mps": 0.3}]


def _sim(tmp_path: Path, seed: int, **data: Any) -> Simulator:
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump({**BASE, **data}), encoding="utf-8")
    return Simulator(load_scenario(p), "hierarchical", seed)


@pytest.mark.parametrize("seed", [0, 3])
def test_goal_all_ends_at_the_last_find_and_any_at_the_first(tmp_path: Path, seed: int) -> None:
    every = _sim(tmp_path, seed, targets=THREE, goal="all").run()
    each = every.time_to_find_each_s
    assert each is not None and len(each) == 3 and all(t is not None for t in each)
    assert every.end_reason == "found" and every.time_to_find_s == max(each)  # type: ignore
    first = _sim(tmp_path, seed, targets=THREE, goal="any").run()
    got = [t for t in first.time_to_find_each_s or () if t is not None]
    assert first.end_reason == "found" and first.time_to_find_s == min(got)
    # the same episode up to the first find: the same first find, and before the last
    assert first.time_to_find_s == min(each)  # type: ignore[type-var]
    assert first.time_to_find_s < every.time_to_find_s  # type: ignore[operator]
    summary = every.to_summary()
    assert summary["targets_found"] == 3
    assert summary["time_to_find_each_s"] == {f"target{i}": t for i, t in enumerate(each)}


def test_same_seed_same_targets(tmp_path: Path) -> None:
    a = _sim(tmp_path, 5, targets=THREE).run().time_to_find_each_s
    b = _sim(tmp_path, 5, targets=THREE).run().time_to_find_each_s
    assert a == b


def test_one_target_scenarios_report_no_per_target_times(tmp_path: Path) -> None:
    res = _sim(tmp_path, 0, max_time_s=5.0).run()
    assert res.time_to_find_each_s is None and res.to_summary()["targets_found"] is None


@pytest.mark.parametrize(
    ("data", "needle"),
    [
        ({"targets": [{"motion": "static"}, {"start_xy_m": [12.625, 6.625]}]},
         "targets[1].start_xy_m"),
        ({"targets": [{"start_xy_m": [99.0, 1.0]}]}, "targets[0].start_xy_m"),
        ({"target": {"motion": "static"}, "targets": [{"motion": "static"}]}, "not both"),
        ({"targets": []}, "targets"),
        ({"targets": [{"motion": "static"}], "goal": "most"}, "goal"),
    ],
)
def test_bad_targets_are_one_line_and_exit_2(data: dict[str, Any], needle: str, tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump({**BASE, **data}), encoding="utf-8")
    assert main(["run", str(p), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and str(p) in err[0], err
