"""Scenario files: validation errors name the file, the key path and the reason."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from teamsearch.errors import InputError
from teamsearch.sim import load_scenario, scenario_from_dict, scenario_from_map
from teamsearch.sim.loading import DATA_ENV
from teamsearch.sim.specs import AGENT_DEFAULTS

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"

ROOM = {"boundary": {"x_min_m": 0.0, "y_min_m": 0.0, "x_max_m": 6.0, "y_max_m": 4.0}}
TWO_ROOMS = {**ROOM, "obstacles": [{"x_min_m": 2.9, "y_min_m": 0.0, "x_max_m": 3.1,
                                    "y_max_m": 4.0}]}


def _write(tmp_path: Path, data: Any, name: str = "scenario.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data), encoding="utf-8")
    return p


def _error(tmp_path: Path, data: Any) -> InputError:
    p = _write(tmp_path, data)
    with pytest.raises(InputError) as info:
        load_scenario(p)
    assert info.value.source == str(p)
    assert str(p) in str(info.value)
    return info.value


def test_minimal_file_resolves_documented_defaults(tmp_path: Path) -> None:
    spec = load_scenario(_write(tmp_path, {"world": ROOM, "agents_count": 2,
                                           "resolution_m": 0.1}))
    assert spec.id == "scenario"
    assert spec.true_map.shape == (40, 60)
    assert [a.name for a in spec.agents] == ["robot1", "robot2"]
    assert [a.rank for a in spec.agents] == [1, 2]
    a = spec.agents[0]
    assert (a.max_speed_mps, a.fov_half_width_m, a.radius_m) == (1.0, 2.0, 0.2)
    assert a.max_speed_mps == AGENT_DEFAULTS["max_speed_mps"]
    assert a.start_xy_m is None and spec.target.start_xy_m is None
    assert spec.mode == "one-time" and spec.decay_half_life_s is None
    assert spec.belief_motion.model == "static"
    # the resolved configuration is JSON-ready and complete
    assert spec.resolved["agents"][1]["name"] == "robot2"
    assert spec.resolved["map"]["shape"] == [40, 60]


def test_agents_sorted_by_rank_and_defaults_apply(tmp_path: Path) -> None:
    spec = load_scenario(_write(tmp_path, {
        "world": ROOM, "resolution_m": 0.1,
        "agent_defaults": {"max_speed_mps": 0.5},
        "agents": [{"name": "slow", "rank": 2}, {"name": "lead", "rank": 1,
                                                 "max_speed_mps": 1.2}],
        "mode": "continuous", "target": {"motion": "constant-velocity", "speed_mps": 0.2},
    }))
    assert [a.name for a in spec.agents] == ["lead", "slow"]
    assert [a.max_speed_mps for a in spec.agents] == [1.2, 0.5]
    assert spec.decay_half_life_s == 30.0  # continuous default
    assert spec.belief_motion.model == "random-walk"


@pytest.mark.parametrize(
    ("data", "key", "reason"),
    [
        ({"world": ROOM, "agents": [{"name": "a"}, {"name": "b", "speed": 1}]},
         "agents[1].speed", "unknown key"),
        ({"world": ROOM, "agents": [{"max_speed_mps": -1.0}]},
         "agents[0].max_speed_mps", "greater than 0"),
        ({"world": ROOM, "agents": [{"max_speed_mps": "fast"}]},
         "agents[0].max_speed_mps", "valid number"),
        ({"world": ROOM, "agents": [{"start_xy_m": [1.0]}]},
         "agents[0].start_xy_m", "[x, y]"),
        ({"world": ROOM, "agents_count": 1, "target": {"start_xy_m": "somewhere"}},
         "target.start_xy_m", "[x, y]"),
        ({"world": ROOM, "agents_count": 1, "mode": "sometimes"}, "mode", "one-time"),
        ({"world": ROOM, "agents_count": 1, "target": {"motion": "evasive",
                                                        "view_range_m": 0.0}},
         "target.view_range_m", "greater than 0"),
        ({"world": ROOM, "agents_count": 1, "target": {"motion": "sneaky"}},
         "target.motion", "evasive"),
        ({"world": ROOM, "agents_count": 1, "planner": {"bogus": 1}}, "planner.bogus",
         "unknown key"),
        ({"world": ROOM, "agents_count": 1, "planner": {"horizon_s": -1.0}},
         "planner.horizon_s", "> 0"),
        ({"world": ROOM, "agents": [{"name": "a"}, {"name": "a"}]}, "agents[1].name",
         "duplicate"),
        ({"world": ROOM, "agents": [{"rank": 1}, {"rank": 3}]}, "agents", "ranks"),
        ({"world": {"builtin": "no-such-world"}, "agents_count": 1}, "world.builtin",
         "unknown"),
        ({"world": {**ROOM, "builtin": "paper-13m"}, "agents_count": 1}, "world",
         "exactly one"),
        ({"world": ROOM, "agents_count": 1, "decay_half_life_s": 10.0},
         None, "continuous"),
        ({"world": ROOM, "agents_count": 1, "agents": [{}]}, None, "exactly one of agents"),
    ],
)
def test_bad_values_name_the_key(
    tmp_path: Path, data: dict[str, Any], key: str | None, reason: str
) -> None:
    err = _error(tmp_path, data)
    assert err.key == key
    assert reason in err.reason


def test_start_inside_an_obstacle_is_an_error(tmp_path: Path) -> None:
    err = _error(tmp_path, {"world": TWO_ROOMS, "resolution_m": 0.1,
                            "agents": [{"start_xy_m": [3.0, 2.0]}]})
    assert err.key == "agents[0].start_xy_m" and "inside an obstacle" in err.reason


def test_start_closer_than_the_radius_is_an_error(tmp_path: Path) -> None:
    err = _error(tmp_path, {"world": TWO_ROOMS, "resolution_m": 0.1,
                            "agents": [{"start_xy_m": [2.8, 2.0], "radius_m": 0.3}]})
    assert err.key == "agents[0].start_xy_m" and "radius" in err.reason


def test_unreachable_start_and_target_are_errors(tmp_path: Path) -> None:
    err = _error(tmp_path, {"world": TWO_ROOMS, "resolution_m": 0.1,
                            "agents": [{"start_xy_m": [1.0, 2.0]}, {"start_xy_m": [5.0, 2.0]}]})
    assert err.key == "agents[1].start_xy_m" and "not reachable" in err.reason
    err = _error(tmp_path, {"world": TWO_ROOMS, "resolution_m": 0.1,
                            "agents": [{"start_xy_m": [1.0, 2.0]}],
                            "target": {"start_xy_m": [5.0, 2.0]}})
    assert err.key == "target.start_xy_m" and "not reachable" in err.reason
    err = _error(tmp_path, {"world": ROOM, "resolution_m": 0.1, "agents_count": 1,
                            "target": {"start_xy_m": [7.0, 1.0]}})
    assert err.key == "target.start_xy_m" and "outside" in err.reason


def test_not_yaml_missing_file_and_not_a_mapping(tmp_path: Path) -> None:
    p = tmp_path / "broken.yaml"
    p.write_text("world: [unclosed", encoding="utf-8")
    with pytest.raises(InputError, match="YAML does not parse at line 1"):
        load_scenario(p)
    with pytest.raises(InputError, match="file does not exist"):
        load_scenario(tmp_path / "absent.yaml")
    with pytest.raises(InputError, match="must be a mapping"):
        scenario_from_dict([1, 2], source="list.yaml")


def test_relative_map_path_starts_at_the_yaml(tmp_path: Path) -> None:
    (tmp_path / "maps").mkdir()
    (tmp_path / "maps" / "room.yaml").write_text(yaml.safe_dump({**TWO_ROOMS,
                                                                 "resolution_m": 0.1}))
    spec = load_scenario(_write(tmp_path, {"world": {"map": "maps/room.yaml"},
                                           "agents_count": 1}))
    assert spec.true_map.shape == (40, 60)
    err = _error(tmp_path, {"world": {"map": "maps/missing.yaml"}, "agents_count": 1})
    assert err.key == "world.map" and "does not exist" in err.reason


def test_missing_shared_data_folder_is_a_clear_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(DATA_ENV, str(tmp_path / "nowhere"))
    err = _error(tmp_path, {"world": {"data_map": "rosmaps/lse_arena/lse_arena.yaml"},
                            "agents_count": 1})
    assert err.key == "world.data_map" and "missing" in err.reason and DATA_ENV in err.reason


def test_scenario_from_a_real_ros_map() -> None:
    spec = scenario_from_map(DATA / "rosmaps" / "lse_arena" / "lse_arena.yaml", agents=2)
    assert len(spec.agents) == 2
    assert spec.true_map.frame.resolution_m == pytest.approx(0.05)
    # unknown cells became walls; the free cells are those of the map (README: 4455 free)
    assert int(spec.true_map.free_mask.sum()) == 4455
    assert not np.any(spec.true_map.unknown_mask)


def test_resolve_scenario_accepts_ids_files_and_bare_maps(tmp_path: Path) -> None:
    from teamsearch.sim import resolve_scenario

    assert resolve_scenario("demo-3r-v1").id == "demo-3r-v1"
    scen = _write(tmp_path, {"world": ROOM, "resolution_m": 0.1, "agents_count": 2})
    assert len(resolve_scenario(str(scen)).agents) == 2
    world = tmp_path / "world.yaml"  # a scenario-world YAML (no `world:` key): a bare map
    world.write_text(yaml.safe_dump({**TWO_ROOMS, "resolution_m": 0.1}), encoding="utf-8")
    spec = resolve_scenario(str(world), agents=4)
    assert len(spec.agents) == 4 and all(a.start_xy_m is None for a in spec.agents)
    with pytest.raises(InputError, match="neither a registered scenario"):
        resolve_scenario("no-such-thing-v1")
    with pytest.raises(InputError) as info:
        resolve_scenario("demo-3r-v1", agents=5)
    assert info.value.key == "--agents"


def test_prior_sets_the_beliefs_support(tmp_path: Path) -> None:
    base = {"world": TWO_ROOMS, "resolution_m": 0.1, "agents_count": 1}
    everywhere = load_scenario(_write(tmp_path, {**base, "prior": "unknown"}, "a.yaml"))
    free = load_scenario(_write(tmp_path, {**base, "prior": "free-and-unknown"}, "b.yaml"))
    assert everywhere.search_mask.all()
    np.testing.assert_array_equal(free.search_mask, ~free.true_map.occupied_mask)
    assert int((~free.search_mask).sum()) == 2 * 40  # the wall: 2 columns × 40 rows


def test_resolution_of_a_map_file_must_be_a_whole_multiple(tmp_path: Path) -> None:
    spec = load_scenario(_write(tmp_path, {"world": {"builtin": "paper-13m"}, "agents_count": 1,
                                           "resolution_m": 0.5}))
    assert spec.true_map.frame.resolution_m == pytest.approx(0.5)
    err = _error(tmp_path, {"world": {"builtin": "paper-13m"}, "agents_count": 1,
                            "resolution_m": 0.1})
    assert err.key == "resolution_m" and "whole multiple" in err.reason
