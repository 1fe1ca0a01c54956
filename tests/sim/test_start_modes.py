"""Start modes (``start: {mode: entry | random}``) and fair target placement."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.errors import InputError
from teamsearch.experiments.episode import resolve_scenario, with_team_size
from teamsearch.planning.region import planning_footprint_m
from teamsearch.sim import Simulator, scenario_from_dict
from teamsearch.sim.simulator import place_agents
from teamsearch.sim.specs import ScenarioSpec

HOUSE = "houseexpo-1eb932-3r-v1"

# An 8 m x 4 m hall with a closet east of x = 5 m behind a 0.5 m door: a 0.2 m robot's disc
# would fit through, but not with the planner's footprint (r + margin + (√2-1)·res/2). With a
# short-sighted sensor, the closet's far part is seen from nowhere the planner can go.
CLOSET: dict[str, Any] = {
    "world": {
        "boundary": {"x_min_m": 0.0, "y_min_m": 0.0, "x_max_m": 8.0, "y_max_m": 4.0},
        "obstacles": [
            {"x_min_m": 5.0, "y_min_m": 0.0, "x_max_m": 5.1, "y_max_m": 1.8},
            {"x_min_m": 5.0, "y_min_m": 2.3, "x_max_m": 5.1, "y_max_m": 4.0},
        ],
    },
    "resolution_m": 0.1,
    "agents_count": 2,
    "agent_defaults": {"radius_m": 0.2, "fov_half_width_m": 0.5, "range_m": 0.8},
    "max_time_s": 60.0,
}


def _spec(data: dict[str, Any]) -> ScenarioSpec:
    return scenario_from_dict(data, source="test.yaml")


def _cells(spec: ScenarioSpec, xy: Any) -> Any:
    return spec.true_map.frame.world_to_cell(np.asarray(xy, dtype=float).reshape(-1, 2))


def test_the_target_is_never_placed_where_no_enterable_cell_sees_it() -> None:
    for mode in ("random", "entry"):
        spec = _spec({**CLOSET, "start": {"mode": mode, "min_target_distance_m": 1.0}})
        frame = spec.true_map.frame
        cx, _ = frame.cell_centers()
        far_closet = spec.true_map.passable() & (cx > 6.0)
        assert far_closet.sum() > 100  # free space the old placement drew from
        region = spec.search_region()
        assert not (region.visible & far_closet).any()
        for seed in range(40):
            p = place_agents(spec, np.random.default_rng(seed))
            assert p.target_xy[0] < 6.0, (mode, seed, p.target_xy)
            (r, c), = _cells(spec, p.target_xy)
            assert region.visible[r, c]
            for i, (rr, cc) in enumerate(_cells(spec, p.poses[:, :2])):
                assert region.enterable[i][rr, cc]
    # the coverage denominator is what the team can see, not the closet behind the door
    free_m2 = spec.true_map.passable().sum() * 0.01
    assert spec.reachable_free_area_m2 < free_m2 - 1.0


def test_the_door_really_is_too_narrow_for_the_planner() -> None:
    spec = _spec(CLOSET)
    a = spec.agents[0]
    footprint = planning_footprint_m(a.radius_m, 0.1, spec.control.safety_margin_m)
    assert 2 * a.radius_m < 0.5 < 2 * footprint + 0.1  # the disc fits; the footprint not
    region = spec.search_region()
    cx, _ = spec.true_map.frame.cell_centers()
    assert not (region.enterable[0] & (cx > 5.0)).any()


def _check_entry_start(spec: ScenarioSpec, seed: int) -> None:
    p = place_agents(spec, np.random.default_rng(seed))
    xy = p.poses[:, :2]
    radii = np.array([a.radius_m for a in spec.agents])
    d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
    i, j = np.triu_indices(len(xy), 1)
    # non-overlapping discs, at least the gap apart, but close together
    assert (d[i, j] >= radii[i] + radii[j] + spec.start.gap_m - 1e-9).all()
    assert np.hypot(*(xy - xy[0]).T).max() <= 0.5 * len(xy) + 0.5
    region = spec.search_region()
    for k, (r, c) in enumerate(_cells(spec, xy)):
        assert region.enterable[k][r, c]
    (r, c), = _cells(spec, p.target_xy)
    assert region.visible[r, c]
    # the leader stands at the entry point; the target is >= 5 m from it
    assert np.hypot(*(np.asarray(p.target_xy) - xy[0])) >= spec.start.min_target_distance_m


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_entry_start_on_a_house_puts_the_team_together(seed: int) -> None:
    spec = resolve_scenario(HOUSE, 5, None, "entry")
    _check_entry_start(spec, seed)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 10))
def test_entry_start_on_the_paper_world(seed: int, n: int) -> None:
    spec = resolve_scenario("paper-35m-10r-v1", n, None, "entry")
    _check_entry_start(spec, seed)


def test_entry_start_is_paired_across_team_sizes_and_planners() -> None:
    big = resolve_scenario("paper-25m-5r-v1", None, None, "entry")
    for seed in range(5):
        p5 = place_agents(big, np.random.default_rng(seed))
        for n in (1, 3):
            pn = place_agents(with_team_size(big, n), np.random.default_rng(seed))
            assert pn.target_xy == p5.target_xy
            np.testing.assert_array_equal(pn.poses, p5.poses[:n])
    a = Simulator(big, "hierarchical", 3)
    b = Simulator(big, "nearest-frontier", 3)
    assert [(r.state.x_m, r.state.y_m) for r in a.robots] == [
        (r.state.x_m, r.state.y_m) for r in b.robots]
    assert a.target_xy == b.target_xy


def test_a_fixed_entry_point_is_used_and_checked() -> None:
    room = {"boundary": {"x_min_m": 0.0, "y_min_m": 0.0, "x_max_m": 10.0, "y_max_m": 4.0}}
    spec = _spec({"world": room, "resolution_m": 0.1, "agents_count": 3,
                  "start": {"mode": "entry", "entry_xy_m": [1.05, 2.05]}})
    for seed in range(5):
        p = place_agents(spec, np.random.default_rng(seed))
        assert tuple(p.poses[0, :2]) == pytest.approx((1.05, 2.05))
        assert p.target_xy[0] >= 1.05 + 5.0 - 2.0  # >= 5 m away in a 4 m wide hall
    with pytest.raises(InputError) as e:
        _spec({"world": room, "resolution_m": 0.1, "agents_count": 3,
               "start": {"mode": "entry", "entry_xy_m": [0.05, 2.0]}})
    assert e.value.key == "start.entry_xy_m"
    assert "footprint" in str(e.value)


def test_a_world_too_small_for_the_distance_puts_the_target_in_its_far_half() -> None:
    room = {"boundary": {"x_min_m": 0.0, "y_min_m": 0.0, "x_max_m": 3.0, "y_max_m": 2.0}}
    spec = _spec({"world": room, "resolution_m": 0.1, "agents_count": 1,
                  "start": {"mode": "entry", "entry_xy_m": [0.5, 0.5]}})
    for seed in range(10):
        p = place_agents(spec, np.random.default_rng(seed))
        far = np.hypot(2.95 - 0.5, 1.95 - 0.5)
        assert np.hypot(p.target_xy[0] - 0.5, p.target_xy[1] - 0.5) >= 0.5 * far - 1e-9


@pytest.mark.parametrize(
    ("start", "key"),
    [
        ({"mode": "entry", "entry_xy_m": "here"}, "start.entry_xy_m"),
        ({"mode": "walk"}, "start.mode"),
        ({"mode": "random", "entry_xy_m": [1.0, 1.0]}, "start"),
        ({"mode": "entry", "spread": 1.0}, "start.spread"),
        ({"mode": "entry", "gap_m": -1.0}, "start.gap_m"),
    ],
)
def test_bad_start_keys_are_named(start: dict[str, Any], key: str) -> None:
    with pytest.raises(InputError) as e:
        _spec({**CLOSET, "start": start})
    assert e.value.key is not None and e.value.key.startswith(key)


def test_entry_mode_refuses_fixed_robot_starts() -> None:
    data = {**CLOSET, "agents_count": None}
    data.pop("agents_count")
    data["agents"] = [{"start_xy_m": [1.0, 1.0]}, {}]
    with pytest.raises(InputError) as e:
        _spec({**data, "start": {"mode": "entry"}})
    assert "agents[0]" in str(e.value)


def test_start_override_drops_fixed_starts() -> None:
    demo = resolve_scenario("demo-3r-v1")
    assert all(a.start_xy_m is not None for a in demo.agents)
    entry = resolve_scenario("demo-3r-v1", None, None, "entry")
    assert entry.start.mode == "entry" and all(a.start_xy_m is None for a in entry.agents)
    assert entry.resolved["start"]["mode"] == "entry"
    rand = resolve_scenario("demo-3r-v1", None, None, "random")
    p = place_agents(rand, np.random.default_rng(0))
    assert not np.allclose(p.poses[:, :2], [[1.0, 0.75], [2.0, 0.75], [3.0, 0.75]])
    with pytest.raises(InputError) as e:
        resolve_scenario("demo-3r-v1", None, None, "sideways")
    assert e.value.source == "--start"
