"""The shared search session: two layers, replanning that cannot storm, checked plans."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.belief import StaticMotion
from teamsearch.geometry import Frame
from teamsearch.maps import load_map
from teamsearch.maps.grid import OccupancyMap
from teamsearch.planning.registry import make_planner
from teamsearch.planning.types import RobotPlan, RobotSpec, TeamPlan
from teamsearch.sensing import Observation, SensorSpec, visible_cells
from teamsearch.session import SearchSession, SessionConfig, dense_path_crosses
from teamsearch.session.hidden import BACKSTOP_LOOKS_FACTOR
from teamsearch.session.layers import FAR_LOOKS_FACTOR

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"
SPEC = RobotSpec("r1", 1.0, 1.0, 1.5, 0.1, 1)
SENSOR = SensorSpec(1.0, 1.5, 0.9)


def _session(frame: Frame, known: OccupancyMap | None = None, **cfg: float) -> SearchSession:
    return SearchSession(frame, [SPEC], make_planner("hierarchical"), np.random.default_rng(0),
                         motion=StaticMotion(0.0), config=SessionConfig(**cfg),
                         known_map=known)


def _look(session: SearchSession, walls: np.ndarray, x: float, y: float) -> Observation:
    cells, occ = visible_cells(walls, session.frame, x, y, SENSOR.fov_half_width_m,
                               SENSOR.range_m)
    return Observation("r1", x, y, SENSOR, cells, occ, detected=False)


def _corridor() -> tuple[Frame, OccupancyMap]:
    frame = Frame(0.0, 0.0, 0.25, 12, 40)  # 10 m × 3 m, a wall splits it lengthwise
    occ = np.zeros(frame.shape, np.int8)
    occ[6, :32] = 100
    return frame, OccupancyMap(frame, occ)


def test_the_first_plan_waits_for_the_first_sensing_step() -> None:
    frame, known = _corridor()
    session = _session(frame, known)
    assert session.replan_reasons(0.0, {"r1": (0.5, 0.5)}) == ()
    session.integrate([_look(session, known.occupied_mask, 0.5, 0.5)], 0.0)
    assert session.replan_reasons(0.0, {"r1": (0.5, 0.5)}) == ("start",)


def test_events_inside_the_minimum_interval_wait_and_are_served_later() -> None:
    frame, known = _corridor()
    session = _session(frame, known, min_replan_interval_s=0.5, replan_period_s=100.0)
    session.integrate([_look(session, known.occupied_mask, 0.5, 0.5)], 0.0)
    session.plan(0.0, {"r1": (0.5, 0.5, 0.0)}, ("start",))
    session.request_replan("r1:arrived")
    for t in (0.1, 0.2, 0.3, 0.4):
        assert session.replan_reasons(t, {"r1": (0.5, 0.5)}) == ()
    assert session.replan_reasons(0.5, {"r1": (0.5, 0.5)}) == ("r1:arrived",)
    # a storm of events still gives at most one plan per interval
    plans = 0
    for k in range(1, 101):
        t = 0.5 + 0.05 * k
        session.request_replan("r1:stuck")
        if session.replan_reasons(t, {"r1": (0.5, 0.5)}):
            session.plan(t, {"r1": (0.5, 0.5, 0.0)}, ("r1:stuck",))
            plans += 1
    assert plans <= 5 * 2 + 1  # 5 s of events, two plans per second at most


def test_a_robot_that_joins_after_the_first_plan_is_planned_at_once_and_once() -> None:
    """Inside the minimum interval, a robot no plan has included yet is planned at once (a
    clock held until every robot has a path must not wait on the interval), once: after
    that cycle, failed or not, it waits like any other event."""
    frame, known = _corridor()
    second = dataclasses.replace(SPEC, name="r2", rank=2)
    session = SearchSession(frame, [SPEC, second], make_planner("hierarchical"),
                            np.random.default_rng(0), motion=StaticMotion(0.0),
                            config=SessionConfig(min_replan_interval_s=0.5,
                                                 replan_period_s=100.0), known_map=known)
    session.integrate([_look(session, known.occupied_mask, 0.5, 0.5)], 0.0)
    session.plan(0.0, {"r1": (0.5, 0.5, 0.0)}, ("start",))
    both = {"r1": (0.5, 0.5), "r2": (1.0, 0.5)}
    session.request_replan("team-changed")
    assert session.replan_reasons(0.0, both) == ("r2:joined", "team-changed")
    session.mark_planned(0.0)  # that plan failed (e.g. r2 reported inside a wall): no storm
    assert session.replan_reasons(0.1, both) == ()
    session.plan(0.0, {"r1": (0.5, 0.5, 0.0), "r2": (1.0, 0.5, 0.0)}, ("r2:joined",))
    assert session.plans_of("r2") == 1
    session.request_replan("r1:arrived")
    for t in (0.1, 0.2, 0.4):
        assert session.replan_reasons(t, both) == ()
    assert session.replan_reasons(0.5, both) == ("r1:arrived",)


def test_known_walls_never_block_a_path_but_new_obstacles_do() -> None:
    frame, known = _corridor()
    session = _session(frame, known)
    session.integrate([_look(session, known.occupied_mask, 0.5, 0.5)], 0.0)
    path = np.array([[0.5, 0.5], [9.5, 0.5]])
    session.set_path("r1", path)
    assert not session.blocked("r1", (0.5, 0.5))  # the known wall runs beside it
    # a new obstacle on the path: the (SLAM) map now shows it
    occ = known.occupancy.copy()
    occ[2, 20] = 100
    session.set_map(OccupancyMap(frame, occ))
    assert session.blocked("r1", (0.5, 0.5))
    assert not session.blocked("r1", (9.4, 0.5))  # behind the robot now


# obstacles anywhere from 1 m on (the robot stands at 0.5 m; its own cell never blocks it)
_cells_st = st.lists(st.tuples(st.integers(0, 11), st.integers(4, 39)), max_size=6)


@settings(max_examples=60, deadline=None)
@given(before=_cells_st, steps=st.lists(_cells_st, min_size=1, max_size=3))
def test_a_sensed_obstacle_blocks_a_path_only_when_it_is_new_and_on_it(
    before: list[tuple[int, int]], steps: list[list[tuple[int, int]]]
) -> None:
    """A map built by sensing: the path runs along y = 1.5 m from x = 0.5 to 9.5 m. After each
    step it is blocked iff some obstacle sensed after it was planned has its centre within
    ¾ of a cell (0.1875 m) of the path; obstacles sensed before never block it."""
    frame = Frame(0.0, 0.0, 0.25, 12, 40)
    session = _session(frame)

    def sense(cells: list[tuple[int, int]]) -> None:
        arr = np.array(cells, dtype=np.int64).reshape(-1, 2)
        session.integrate([Observation("r1", 0.5, 1.5, SENSOR, arr,
                                       np.ones(len(arr), dtype=bool), detected=False)], 0.1)

    sense(before)
    session.set_path("r1", np.array([[0.5, 1.5], [9.5, 1.5]]))
    known_then = set(before)
    new: set[tuple[int, int]] = set()
    for cells in steps:
        sense(cells)
        new |= set(cells) - known_then
        centres = frame.cell_to_world(np.array(sorted(new), dtype=np.int64).reshape(-1, 2))
        near = (np.abs(centres[:, 1] - 1.5) < 0.1875) & (np.hypot(
            np.maximum(centres[:, 0] - 9.5, 0.0), centres[:, 1] - 1.5) < 0.1875)
        assert session.blocked("r1", (0.5, 1.5)) == bool(near.any()), sorted(new)


@settings(max_examples=60, deadline=None)
@given(before=_cells_st, walls=_cells_st)
def test_a_map_received_after_the_plan_blocks_it_only_with_walls_new_since_the_plan(
    before: list[tuple[int, int]], walls: list[tuple[int, int]]
) -> None:
    """A map built by sensing until the plan, then a (SLAM) map arrives: a new obstacle epoch,
    so the obstacles the path knew are rebuilt from the old epoch's log. The path along
    y = 1.5 m is blocked iff a wall of the new map that was not sensed before the plan has its
    centre within ¾ of a cell of it; the obstacles sensed before never block it."""
    frame = Frame(0.0, 0.0, 0.25, 12, 40)
    session = _session(frame)
    arr = np.array(before, dtype=np.int64).reshape(-1, 2)
    session.integrate([Observation("r1", 0.5, 1.5, SENSOR, arr, np.ones(len(arr), dtype=bool),
                                   detected=False)], 0.1)
    session.set_path("r1", np.array([[0.5, 1.5], [9.5, 1.5]]))
    occ = np.zeros(frame.shape, np.int8)
    for r, c in walls:
        occ[r, c] = 100
    session.set_map(OccupancyMap(frame, occ))
    new = np.array(sorted(set(walls) - set(before)), dtype=np.int64).reshape(-1, 2)
    centres = frame.cell_to_world(new)
    near = (np.abs(centres[:, 1] - 1.5) < 0.1875) & (centres[:, 0] < 9.5 + 0.1875)
    assert session.blocked("r1", (0.5, 1.5)) == bool(near.any()), sorted(map(tuple, new))


_xy_st = st.tuples(st.floats(-5, 5, allow_subnormal=False), st.floats(-5, 5, allow_subnormal=False))


@settings(max_examples=150, deadline=None)
@given(waypoints=st.lists(_xy_st, min_size=1, max_size=8), robots=st.lists(_xy_st, min_size=1,
       max_size=4), step=st.sampled_from([0.01, 0.05, 0.125, 0.3]))
def test_the_rest_of_a_path_is_the_densified_polyline_from_the_robot_bit_for_bit(
    waypoints: list[tuple[float, float]], robots: list[tuple[float, float]], step: float
) -> None:
    """The blocked check's samples (made once per path, then sliced) are the very numbers of
    ``densify([xy, w_i, …], step)[1:]`` with ``w_i`` the waypoint after the nearest one, for
    every robot position along a path and after the path changes."""
    from teamsearch.planning.reparam import densify
    from teamsearch.session.session import _Track

    track = _Track(SPEC)
    for wps in (waypoints, waypoints[::-1]):
        track.waypoints_xy = np.asarray(wps, dtype=np.float64).reshape(-1, 2)
        wp = track.waypoints_xy
        for xy in robots:
            i = int(np.argmin(np.hypot(wp[:, 0] - xy[0], wp[:, 1] - xy[1]))) + 1
            want = (densify(np.vstack([[xy], wp[i:]]), step)[1:] if i < len(wp)
                    else np.zeros((0, 2)))
            got = track.rest_of_path(xy, step)
            assert got.shape == want.shape and np.array_equal(got, want)


def test_a_plan_that_crosses_a_known_wall_between_waypoints_is_rejected() -> None:
    frame, known = _corridor()
    walls = known.occupied_mask
    through = np.array([[1.0, 0.5], [1.0, 2.5]])  # waypoints both free, the segment is not
    assert dense_path_crosses(through, walls, frame)
    session = _session(frame, known)
    plan = TeamPlan("x", (RobotPlan("r1", "ok", "", through, (1.0, 2.5)),))
    applied = session.apply(plan, 0.0)
    assert not applied.for_robot("r1").ok and session.rejected_paths == 1
    around = np.array([[1.0, 0.5], [9.5, 0.5], [9.5, 2.5]])
    ok = session.apply(TeamPlan("x", (RobotPlan("r1", "ok", "", around, (9.5, 2.5)),)), 1.0)
    assert ok.for_robot("r1").ok and session.goal_of("r1") == (9.5, 2.5)


def test_a_prebuilt_map_is_known_but_not_searched() -> None:
    frame, known = _corridor()
    session = _session(frame, known)
    view = session.planning_view()
    assert view.unsearched is not None
    np.testing.assert_array_equal(view.unsearched, known.free_mask)
    np.testing.assert_array_equal(view.value_grid("occupancy") > 0, known.free_mask)
    obs = _look(session, known.occupied_mask, 0.5, 0.5)
    session.integrate([obs, obs], 0.0)
    view = session.planning_view()
    seen = obs.cells[~obs.occupied]
    assert not view.unsearched[seen[:, 0], seen[:, 1]].any()
    assert view.known == known  # sensing never replaces the prebuilt map


def test_a_growing_map_carries_the_searched_layer() -> None:
    frame, known = _corridor()
    session = _session(frame, known)
    obs = _look(session, known.occupied_mask, 0.5, 0.5)
    session.integrate([obs], 0.0)
    before = session.searched.probability
    bigger = Frame(-1.0, -1.0, 0.25, 20, 48)
    occ = np.full(bigger.shape, -1, np.int8)
    occ[4:16, 4:44] = known.occupancy
    assert session.set_map(OccupancyMap(bigger, occ))
    after = session.searched.probability
    np.testing.assert_allclose(after[4:16, 4:44], before)
    assert after.sum() == pytest.approx(before.sum())
    assert session.belief.probabilities.sum() == pytest.approx(1.0)


def test_a_fully_known_real_map_is_swept() -> None:
    """turtlebot3_world, fully known: the team still gets plans into unsearched free space."""
    m = load_map(DATA / "rosmaps" / "turtlebot3_world" / "map.yaml")
    session = _session(m.frame, m)
    free = np.argwhere(m.free_mask)
    r, c = free[len(free) // 2]
    x, y = m.frame.cell_to_world([[r, c]])[0]
    session.integrate([_look(session, m.occupied_mask, x, y)], 0.0)
    plan = session.plan(0.0, {"r1": (float(x), float(y), 0.0)}, ("start",))
    rp = plan.for_robot("r1")
    assert rp.ok, rp.reason
    goal = rp.goal_xy
    assert goal is not None and np.hypot(goal[0] - x, goal[1] - y) > SENSOR.fov_half_width_m
    assert not dense_path_crosses(rp.waypoints_xy, m.occupied_mask, m.frame)


def test_continuous_search_keeps_the_found_target_in_view() -> None:
    """Issue 9: after the first detection the team converges on the moving target."""
    from teamsearch.sim.scenarios import resolve_scenario
    from teamsearch.sim.simulator import Simulator

    spec = resolve_scenario("paper-13m-3r-continuous-v1")
    fractions = []
    for seed in range(3):
        sim = Simulator(spec, "hierarchical", seed, record_history=True)
        result = sim.run(90.0)
        assert result.time_to_find_s is not None
        h = result.history
        assert h is not None
        fractions.append(float(h.in_view[h.times_s >= result.time_to_find_s].mean()))
    assert min(fractions) >= 0.6, fractions


def test_the_simulator_searches_a_prebuilt_map_with_the_same_two_layers() -> None:
    """``search: {known_map: true}``: the team starts with the true map; only the searched layer
    tells it where to look, and it still finds the target every time."""
    from teamsearch.sim.scenarios import resolve_scenario
    from teamsearch.sim.simulator import Simulator

    spec = resolve_scenario("turtlebot3-world-2r-v1")
    known = spec.with_overrides(search=dataclasses.replace(spec.search, known_map=True))
    for seed in range(3):
        sim = Simulator(known, "hierarchical", seed)
        assert sim.session.prebuilt_map is not None
        view = sim.planning_view()
        assert view.unsearched is not None and not view.known.unknown_mask.any()
        result = sim.run()
        assert result.end_reason == "found", (seed, result.end_reason)
        assert result.collisions == 0


def test_the_search_is_exhausted_only_when_nothing_is_left_to_search() -> None:
    frame = Frame(0.0, 0.0, 0.1, 20, 20)  # a 2 m room, fully known
    known = OccupancyMap(frame, np.zeros(frame.shape, np.int8))
    spec = RobotSpec("r1", 1.0, 2.0, 3.0, 0.1, 1)
    session = SearchSession(frame, [spec], make_planner("hierarchical"),
                            np.random.default_rng(0), motion=StaticMotion(0.0),
                            config=SessionConfig(exhausted_rounds=3, sweep_floor=0.3),
                            known_map=known)
    pose = {"r1": (1.0, 1.0, 0.0)}
    # one look searches a cell to s = 0.3 < 0.5; Pd = 0.3 is not below the sweep floor, so
    # the team does not sweep again once everything is searched
    look = SensorSpec(2.0, 3.0, 0.3)
    cells, occ = visible_cells(known.occupied_mask, frame, 1.0, 1.0, 2.0, 3.0)
    session.integrate([Observation("r1", 1.0, 1.0, look, cells, occ, detected=False)], 0.0)
    assert session.planning_view().unsearched.any()  # type: ignore[union-attr]
    session.plan(0.0, pose)
    assert not session.exhausted
    session.integrate([Observation("r1", 1.0, 1.0, look, cells, occ, detected=False)], 0.2)
    assert not session.planning_view().unsearched.any()  # type: ignore[union-attr]
    for k in range(3):
        plan = session.plan(1.0 + k, pose)
        assert not any(p.ok for p in plan.plans)
    assert session.exhausted


def test_a_prebuilt_map_decides_the_walls_a_door_that_opens_is_open() -> None:
    frame, known = _corridor()
    session = _session(frame, known)
    door = known.occupancy.copy()
    door[6, 35] = 100  # the gap at the wall's end, closed
    closed = OccupancyMap(frame, door)
    session.set_map(closed)
    obs = _look(session, closed.occupied_mask, 8.9, 1.0)
    assert obs.occupied.any()
    session.integrate([obs], 0.0)
    assert session.obstacles[6, 35]
    session.set_map(known)  # the SLAM map now shows it open
    assert not session.obstacles[6, 35]


def test_a_cell_looked_at_is_searched_even_when_the_map_still_calls_it_unknown() -> None:
    """Rays that both hit and pass a cell beside a wall leave its log-odds near 0: the map
    keeps calling it unknown, yet the team has looked at it. It must stop being a frontier
    and stop being worth anything (a planner was pinned beside such cells for 340 s)."""
    frame = Frame(0.0, 0.0, 0.25, 8, 8)
    session = _session(frame)  # a sensed map
    cell = np.array([[4, 4]])
    for hit in (True, False, True, False, True, False):  # contradicting looks
        session.integrate([Observation("r1", 1.125, 1.125, SENSOR, cell, [hit],
                                       detected=False)], 0.0)
    assert session.known_map().unknown_mask[4, 4]  # the map cannot decide…
    view = session.planning_view()
    assert not view.unsearched_mask[4, 4]  # …but the cell was searched
    assert view.entropy_bits[4, 4] == 0.0
    assert view.unsearched_mask[0, 7] and view.entropy_bits[0, 7] > 0  # never looked at


def test_a_cell_walled_in_on_every_side_stops_counting_as_unsearched_once_seen_so() -> None:
    """A cell inside a ring of known walls has no view from anywhere the robot can go: it is
    given up as soon as the ring is known (no planner could ever look at it), while a cell
    missed as often that lies in the open stays to search."""
    frame = Frame(0.0, 0.0, 0.25, 8, 8)
    session = _session(frame, unobservable_looks=3)
    # seen as walls: the ring around (2, 5); (2, 5) inside it and (6, 6) are never seen
    ring = np.array([[r, c] for r in (1, 2, 3) for c in (4, 5, 6) if (r, c) != (2, 5)])
    look = Observation("r1", 0.625, 0.625, SensorSpec(2.0, 3.0, 0.9), ring,
                       np.ones(len(ring), bool), detected=False)
    assert session.planning_view().unsearched_mask[2, 5]
    session.integrate([look], 0.0)
    view = session.planning_view()
    assert not view.unsearched_mask[2, 5] and view.entropy_bits[2, 5] == 0.0
    assert view.unsearched_mask[6, 6]  # as often missed, but in the open
    assert not view.unsearched_mask[2, 4]  # the wall itself is known
    # the count goes with the layer when the map grows
    for _ in range(2):
        session.integrate([look], 0.0)
    grown = session.searched.reframed(Frame(0.0, 0.0, 0.25, 8, 10))
    walls = np.pad(session.known_map().occupied_mask, ((0, 0), (0, 2)))
    assert grown.unobservable(walls, 3)[2, 5] and not grown.unobservable(walls, 3)[6, 6]


def test_a_cell_robots_keep_missing_stays_to_search_while_a_robot_could_see_it() -> None:
    """Looks are counted per sensing step: a cell in the square of a robot that stands (or
    keeps passing) where a wall hides it gathers FAR_LOOKS_FACTOR·unobservable_looks misses
    in seconds. While a cell the team can reach sees it, it stays to search (the corridor
    behind a wall that willow_garage's robots drove past for 600 s); given up on only once
    no reachable cell sees it, or after BACKSTOP_LOOKS_FACTOR·unobservable_looks misses
    (a cell beside a known obstacle: after unobservable_looks, as before)."""
    frame = Frame(0.0, 0.0, 0.25, 8, 8)
    session = _session(frame, unobservable_looks=3)
    wall = np.array([[r, 3] for r in range(0, 6)])  # a wall the robot stands beside
    look = Observation("r1", 0.625, 0.625, SensorSpec(2.0, 3.0, 0.9), wall,
                       np.ones(len(wall), bool), detected=False)
    for _ in range(3 * FAR_LOOKS_FACTOR):
        session.integrate([look], 0.0)
    # (2, 4) touches the wall and (6, 6) does not: both missed 15 times, both visible from
    # the unknown cells past the wall's end, which the robot can reach. The cell beside the
    # wall is given up on (the near rule, 3 looks); the open one stays.
    assert session.searched.missed_looks[2, 4] == session.searched.missed_looks[6, 6] == 15
    view = session.planning_view()
    assert not view.unsearched_mask[2, 4] and view.unsearched_mask[6, 6]
    for _ in range(3 * (BACKSTOP_LOOKS_FACTOR - FAR_LOOKS_FACTOR) - 1):
        session.integrate([look], 0.0)
    assert session.planning_view().unsearched_mask[6, 6]
    session.integrate([look], 0.0)
    assert not session.planning_view().unsearched_mask[6, 6]


def test_a_cell_the_team_can_no_longer_reach_a_view_of_is_given_up() -> None:
    """The same open cell, once the wall is known to close its side of the map off (the
    robot is walled in), has no view left: it is given up at once, missed or not, and a wall
    that disappears from the map again brings it back."""
    frame = Frame(0.0, 0.0, 0.25, 8, 8)
    session = _session(frame, unobservable_looks=3)
    half = np.array([[r, 3] for r in range(6)])  # the wall's lower part: a way round is left
    look = Observation("r1", 0.625, 0.625, SensorSpec(2.0, 3.0, 0.9), half,
                       np.ones(len(half), bool), detected=False)
    session.integrate([look], 0.0)
    assert session.planning_view().unsearched_mask[6, 6]
    wall = np.array([[r, 3] for r in range(8)])  # wall to wall: the right side is closed
    look = Observation("r1", 0.625, 0.625, SensorSpec(2.0, 3.0, 0.9), wall,
                       np.ones(len(wall), bool), detected=False)
    session.integrate([look], 0.0)
    assert session.searched.missed_looks[6, 6] == 2
    assert not session.planning_view().unsearched_mask[6, 6]
    # the wall's middle turns out free (say, a door that opened): the cell is back
    door = Observation("r1", 0.625, 0.625, SensorSpec(2.0, 3.0, 0.9), np.array([[4, 3]]),
                       np.zeros(1, bool), detected=False)
    for _ in range(6):
        session.integrate([door], 0.0)
    assert not session.known_map().occupied_mask[4, 3]
    assert session.planning_view().unsearched_mask[6, 6]


def _missed_reference(frame: Frame, looks: list[Observation]) -> np.ndarray:
    """The missed-look rule written over the whole grid: +1 on every cell of a look's square
    window (half-width ⌈w / δ⌉ cells) whose centre-to-centre distance to the observer's cell
    is within range, unless the look lists it."""
    rr, cc = np.indices(frame.shape)
    out = np.zeros(frame.shape, np.int32)
    for o in looks:
        r0, c0 = frame.point_to_cell(o.x_m, o.y_m)
        h = int(np.ceil(o.spec.fov_half_width_m / frame.resolution_m))
        foot = ((np.abs(rr - r0) <= h) & (np.abs(cc - c0) <= h)
                & (((rr - r0) ** 2 + (cc - c0) ** 2) * frame.resolution_m ** 2
                   <= o.spec.range_m ** 2))
        foot[o.cells[:, 0], o.cells[:, 1]] = False
        out += foot
    return out


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(0.0, 2.99), st.floats(0.0, 1.99), st.floats(0.1, 1.2),
                          st.floats(0.2, 2.0), st.floats(0.0, 1.0),
                          st.lists(st.tuples(st.integers(0, 7), st.integers(0, 11)),
                                   max_size=20)),
                min_size=1, max_size=5))
def test_the_searched_layer_folds_each_look_over_its_window_only(looks: list) -> None:
    """s(x) = 1 − Π(1 − Pd) over the looks that list x (a cell listed twice in one look
    counts once), and the missed looks equal the whole-grid rule, for looks anywhere on a
    small grid (windows cut by its edges, cells listed outside the field of view)."""
    from teamsearch.session.layers import SearchedLayer

    frame = Frame(0.0, 0.0, 0.25, 8, 12)
    layer = SearchedLayer(frame)
    obs = [Observation("r", x, y, SensorSpec(w, rng, pd), np.array(cells, np.int64).reshape(-1, 2),
                       [False] * len(cells), detected=False)
           for x, y, w, rng, pd, cells in looks]
    layer.integrate(obs)
    miss = np.ones(frame.shape)
    for o in obs:
        listed = np.zeros(frame.shape, bool)
        listed[o.cells[:, 0], o.cells[:, 1]] = True
        miss[listed] *= 1.0 - o.spec.detection_probability
    np.testing.assert_array_equal(layer.probability, 1.0 - miss)
    np.testing.assert_array_equal(layer.missed_looks, _missed_reference(frame, obs))


def test_a_look_with_a_cell_off_the_grid_is_refused_and_changes_nothing() -> None:
    from teamsearch.errors import OutOfBoundsError
    from teamsearch.session.layers import SearchedLayer

    frame = Frame(0.0, 0.0, 0.25, 8, 12)
    layer = SearchedLayer(frame)
    bad = Observation("r", 0.5, 0.5, SENSOR, [[0, 0], [8, 0]], [False, False], detected=False)
    with pytest.raises(OutOfBoundsError, match="off the grid"):
        layer.integrate([bad])
    assert not layer.probability.any() and not layer.missed_looks.any()


def test_the_reasons_served_at_once_are_a_parameter() -> None:
    """A decentralised agent's ``position-changed`` passes the interval where the session's
    default set (``joined`` only) makes it wait."""
    frame, known = _corridor()
    for at_once, served in ((SessionConfig.replan_at_once, ()),
                            (frozenset({"joined", "position-changed"}),
                             ("r1:arrived", "position-changed"))):
        config = SessionConfig(min_replan_interval_s=0.5, replan_period_s=100.0,
                               replan_at_once=at_once)
        session = SearchSession(frame, [SPEC], make_planner("hierarchical"),
                                np.random.default_rng(0), motion=StaticMotion(0.0),
                                config=config, known_map=known)
        session.integrate([_look(session, known.occupied_mask, 0.5, 0.5)], 0.0)
        session.plan(0.0, {"r1": (0.5, 0.5, 0.0)}, ("start",))
        session.request_replan("r1:arrived")
        session.request_replan("position-changed")
        assert session.replan_reasons(0.2, {"r1": (0.5, 0.5)}) == served
        assert session.admits(0.2, ["position-changed"]) == bool(served)
        assert session.admits(0.5, ["r1:arrived"])
