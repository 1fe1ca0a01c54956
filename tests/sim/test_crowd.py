"""A specific person among look-alikes in the simulator (issue 16, item 1)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml

from teamsearch.errors import InputError
from teamsearch.sim import get_scenario, run_episode
from teamsearch.sim.loading import load_scenario
from teamsearch.sim.simulator import Simulator

ROOM = {"boundary": {"x_min_m": 0.0, "y_min_m": 0.0, "x_max_m": 6.0, "y_max_m": 4.0}}


def test_the_crowd_episode_ends_at_a_confirmed_find_of_the_target() -> None:
    sim = Simulator(get_scenario("crowd-25m-3r-v1"), "hierarchical", 2)
    res = sim.run()
    assert res.found and res.end_reason == "found"
    assert res.wrong_confirmation is False
    identity = sim._identity
    assert identity is not None and identity.confirmed is not None
    assert len(identity.people) == 10
    # the confirmed track is where the target is, and was confirmed at the find
    c = identity.confirmed
    assert abs(c.x_m - sim.target_xy[0]) < 1.5 and abs(c.y_m - sim.target_xy[1]) < 1.5
    assert identity.confirmed_s == res.time_to_find_s
    summary = res.to_summary()
    assert summary["wrong_confirmation"] is False
    assert summary["verification_looks"] == identity.verification_looks > 0


def test_same_seed_same_crowd_episode() -> None:
    a = run_episode("crowd-25m-3r-v1", seed=4).to_summary()
    b = run_episode("crowd-25m-3r-v1", seed=4).to_summary()
    for key in ("time_to_find_s", "wrong_confirmation", "verification_looks", "path_length_m"):
        assert a[key] == b[key]


def test_scenarios_without_a_crowd_report_no_confirmation() -> None:
    summary = run_episode("paper-13m-1r-v1", seed=0, max_time_s=5.0).to_summary()
    assert summary["wrong_confirmation"] is None and summary["verification_looks"] == 0


def _error(tmp_path: Path, data: Any) -> InputError:
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(data), encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_scenario(p)
    assert str(p) in str(info.value)
    return info.value


@pytest.mark.parametrize(
    ("data", "key", "reason"),
    [
        ({"target": {"score": {"mean": 1.5, "sigma": 0.1}}}, "target.score.mean", "1"),
        ({"crowd": {"count": 3, "look_alike": {"mean_score": -0.2}}},
         "crowd.look_alike.mean_score", "0"),
        ({"crowd": {"count": 3}}, None, "a crowd needs target.score"),
        ({"search": {"confirm_probability": 0.4}}, "search.confirm_probability", "0.5"),
    ],
)
def test_bad_crowd_keys_name_the_key(tmp_path: Path, data: dict[str, Any], key: str | None,
                                     reason: str) -> None:
    err = _error(tmp_path, {"world": ROOM, "agents_count": 1, **data})
    assert err.key == key
    assert reason in err.reason


def test_the_detector_triggered_baseline_confirms_on_the_first_high_score() -> None:
    sim = Simulator(get_scenario("crowd-25m-3r-triggered-v1"), "hierarchical", 0)
    res = sim.run()
    identity = sim._identity
    assert identity is not None and identity.confirmed is not None
    # the find is the step of the first report at or above 0.8, nothing weighed
    assert res.found and res.time_to_find_s == identity.confirmed_s
    assert res.to_summary()["time_to_confirmed_find_s"] == res.time_to_find_s
    assert res.wrong_confirmation is not None


def test_the_session_plans_with_the_tracks_worth_a_second_look() -> None:
    sim = Simulator(get_scenario("crowd-25m-3r-v1"), "hierarchical", 0)
    assert sim.session.identity is sim._identity.tracker  # type: ignore[union-attr]
    tracker = sim.session.identity
    assert tracker is not None
    while not sim.done and not tracker.worth_verifying():
        sim.step()
    assert tracker.worth_verifying(), "nobody worth a second look was ever seen"
    track, _ = tracker.worth_verifying()[0]
    view = sim.session.planning_view()
    cell = view.frame.point_to_cell(track.x_m, track.y_m)
    assert view.unsearched_mask[cell] and view.entropy_bits[cell] > 0


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("world:\n  boundary: {x_min_m: 0, y_min_m: 0, x_max_m: 6, y_max_m: 4}\n"
         "  obstacles: [{x_min_m: 0, y_min_m: 0, x_max_m: 6, y_max_m: 4}]\n"
         "agents_count: 1\ntarget: {score: {mean: 0.8, sigma: 0.1}}\ncrowd: {count: 3}\n",
         "world: no free cell"),
        ("world: {builtin: paper-13m}\nagents_count: 1\n"
         "target: {score: {mean: 1.3, sigma: 0.1}}\ncrowd: {count: 3}\n", "target.score.mean"),
        ("world: {builtin: paper-13m}\nagents_count: 1\nsearch: {confirm_score: -0.5}\n",
         "search.confirm_score"),
    ],
)
def test_bad_crowd_input_is_one_line_and_exit_2(text: str, needle: str, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    from teamsearch.cli import main

    path = tmp_path / "s.yaml"
    path.write_text(text, encoding="utf-8")
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and str(path) in err[0]
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())
