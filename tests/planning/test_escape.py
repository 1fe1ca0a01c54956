"""Blocking a tracked evader's escape routes (planning/escape.py, session/pursuit.py)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.belief.motion import RandomWalkMotion, StaticMotion
from teamsearch.belief.target import TargetBelief
from teamsearch.geometry import Frame
from teamsearch.planning.costgrid import traversal_cost
from teamsearch.planning.escape import escape_goals
from teamsearch.planning.paths import distance_field_from
from teamsearch.planning.types import (
    PlannerConfig,
    PlanningView,
    RobotSpec,
    RobotState,
    TeamPlan,
)
from teamsearch.session import SessionConfig
from teamsearch.session.pursuit import pursue

RES = 0.5


@st.composite
def _cases(draw: st.DrawFn) -> tuple[PlanningView, list[RobotState], np.ndarray, float]:
    rows, cols = draw(st.integers(4, 14)), draw(st.integers(4, 14))
    occ = np.array(draw(st.lists(st.sampled_from([-1, 0, 0, 0, 100]), min_size=rows * cols,
                                 max_size=rows * cols)), np.int8).reshape(rows, cols)
    frame = Frame(0.0, 0.0, RES, rows, cols)
    radius = draw(st.sampled_from([0.0, 0.3]))
    team = []
    for i in range(draw(st.integers(1, 4))):
        r, c = draw(st.integers(0, rows - 1)), draw(st.integers(0, cols - 1))
        spec = RobotSpec(f"r{i}", draw(st.floats(0.3, 2.0)), draw(st.floats(0.25, 2.0)),
                         draw(st.floats(0.5, 3.0)), radius, 1)
        team.append(RobotState(spec, (c + 0.5) * RES, (r + 0.5) * RES))
    p = np.array(draw(st.lists(st.sampled_from([0.0, 0.0, 0.0, 0.1, 1.0]),
                               min_size=rows * cols, max_size=rows * cols))).reshape(rows, cols)
    return PlanningView.from_arrays(frame, occ), team, p, draw(st.floats(0.0, 1.0))


@settings(max_examples=150, deadline=None)
@given(_cases(), st.floats(0.5, 10.0))
def test_blocking_goals_are_distinct_enterable_separated_and_the_tracker_is_nearest(
        case: tuple[PlanningView, list[RobotState], np.ndarray, float], horizon_s: float
) -> None:
    """Every blocking cell is enterable (the planner's inflation, unknown cells free), none is
    the tracker's cell or another robot's, all lie ``separation_m`` apart, and the tracker is
    a robot nearest (by path length) the cell its goal is."""
    view, team, p, speed = case
    motion = RandomWalkMotion(speed) if speed > 0 else StaticMotion()
    got = escape_goals(view, team, p, motion, PlannerConfig(), horizon_s=horizon_s)
    assert [name for name, _ in got.blocks] == [r.name for r in team if r.name != got.tracker]
    config = PlannerConfig()
    cost = traversal_cost(view.known, inflation_radius_m=team[0].spec.radius_m,
                          unknown_cost=config.unknown_cost, frame_is_wall=config.frame_is_wall)
    passable = view.known.passable(unknown_is_free=True)
    enterable = passable & np.isfinite(cost)
    goals = [cell for _, cell in got.blocks if cell is not None]
    if got.tracker is None:
        assert not goals
        return
    assert got.track_cell is not None and enterable[got.track_cell]
    sep = max(r.spec.range_m for r in team) / RES
    everyone = [got.track_cell, *goals]
    assert len(set(everyone)) == len(everyone)
    for i, a in enumerate(everyone):
        assert enterable[a]
        for b in everyone[i + 1:]:
            assert math.hypot(a[0] - b[0], a[1] - b[1]) >= sep - 1e-9
    field = distance_field_from(passable, got.track_cell, cost=cost)
    cells = [view.frame.point_to_cell(*r.xy) for r in team]
    dist = [field[c] for c in cells]
    assert dist[[r.name for r in team].index(got.tracker)] == min(dist)
    assert 0.0 <= got.leak_mass <= 1.0 + 1e-9


def _room() -> tuple[PlanningView, np.ndarray]:
    """A 4 m square room with a west and an east door (both 0.75 m) in a 20 m x 10 m hall;
    the target at the room's centre (10 m, 5 m)."""
    occ = np.zeros((40, 80), np.int8)
    occ[11, 31:50] = occ[29, 31:50] = 100
    occ[11:30, 31] = occ[11:30, 49] = 100
    occ[19:22, 31] = occ[19:22, 49] = 0
    p = np.zeros((40, 80))
    p[20, 40] = 1.0
    return PlanningView.from_arrays(Frame(0.0, 0.0, 0.25, 40, 80), occ), p


def _spec(name: str) -> RobotSpec:
    return RobotSpec(name, 1.0, 3.0, 3.0, 0.0, 1)


@pytest.mark.parametrize("side", ["west", "east"])
def test_the_blocker_goes_to_the_door_the_tracker_does_not_cover(side: str) -> None:
    """The tracker stands inside one door of a room (its view from the room's centre covers
    the room, not the halls behind the doors); the second robot, outside in the hall behind
    the tracker, is sent through the hall to the other door, not after the target."""
    view, p = _room()
    west = side == "west"
    tracker = RobotState(_spec("tracker"), 8.4 if west else 11.6, 5.1)
    blocker = RobotState(_spec("blocker"), 2.0 if west else 18.0, 5.1)
    got = escape_goals(view, [blocker, tracker], p, RandomWalkMotion(0.5), PlannerConfig(),
                       horizon_s=8.0)
    assert got.tracker == "tracker" and got.evader_side
    cell = got.goal_of("blocker")
    assert cell is not None
    assert (cell[1] > 49) if west else (cell[1] < 31)  # beyond the far door
    assert 14 <= cell[0] <= 26  # in front of it, not around the room's corners


def test_nothing_leaks_from_a_closed_room_so_the_blocker_converges() -> None:
    """With both doors shut the target cannot leave the tracker's view: no blocking cell, and
    the session's pursuit sends the second robot to the target like the tracker."""
    view, p = _room()
    occ = view.known.occupancy.copy()
    occ[19:22, 31] = occ[19:22, 49] = 100
    view = PlanningView.from_arrays(view.frame, occ)
    team = [RobotState(_spec("tracker"), 9.0, 5.1), RobotState(_spec("blocker"), 11.0, 5.1)]
    got = escape_goals(view, team, p, RandomWalkMotion(0.5), PlannerConfig(), horizon_s=8.0)
    assert got.leak_mass == 0.0 and got.goal_of("blocker") is None
    plan, _ = pursue(view, team, TeamPlan("test", ()), TargetBelief(view.frame, p),
                     RandomWalkMotion(0.5), PlannerConfig(), block_escapes=True, horizon_s=8.0)
    assert {rp.robot: rp.goal_xy for rp in plan.plans} == {
        "tracker": (10.125, 5.125), "blocker": (10.125, 5.125)}


def test_pursuit_without_blocking_converges_everyone_and_with_it_splits_the_team() -> None:
    """``block_escapes=False`` keeps the paper's behaviour (every robot to the mean);
    ``True`` gives the second robot a goal of its own, beyond the far door."""
    view, p = _room()
    team = [RobotState(_spec("tracker"), 8.4, 5.1), RobotState(_spec("blocker"), 2.0, 5.1)]
    args = (view, team, TeamPlan("test", ()), TargetBelief(view.frame, p), RandomWalkMotion(0.5),
            PlannerConfig())
    converge, none = pursue(*args, block_escapes=False, horizon_s=8.0)
    assert none is None
    assert {rp.goal_xy for rp in converge.plans} == {(10.125, 5.125)}
    block, blocks = pursue(*args, block_escapes=True, horizon_s=8.0)
    assert blocks is not None
    goals = {rp.robot: rp.goal_xy for rp in block.plans}
    assert goals["tracker"] == (10.125, 5.125) and goals["blocker"][0] > 12.25


def test_a_non_positive_escape_horizon_is_refused() -> None:
    with pytest.raises(ValueError, match="escape_horizon_s"):
        SessionConfig(escape_horizon_s=0.0)
    view, p = _room()
    with pytest.raises(ValueError, match="horizon_s"):
        escape_goals(view, [RobotState(_spec("a"), 1.0, 1.0)], p, StaticMotion(),
                     PlannerConfig(), horizon_s=-1.0)


def test_the_scenario_key_reaches_the_session(tmp_path: Path) -> None:
    """``search.block_escapes`` (default false) is the session's ``block_escapes``; a value
    that is not a boolean is refused naming the key."""
    from teamsearch.errors import InputError
    from teamsearch.sim.loading import load_scenario
    from teamsearch.sim.simulator import Simulator

    path = tmp_path / "s.yaml"
    base = ("world: {builtin: paper-25m}\nagents_count: 2\nmode: continuous\n"
            "decay_half_life_s: 30\ntarget: {motion: evasive, speed_mps: 0.5}\n")
    path.write_text(base)
    assert not load_scenario(path).search.block_escapes and not SessionConfig().block_escapes
    path.write_text(base + "search: {block_escapes: true}\n")
    assert Simulator(load_scenario(path), "hierarchical", 0).session.config.block_escapes
    path.write_text(base + "search: {block_escapes: sometimes}\n")
    with pytest.raises(InputError, match="block_escapes"):
        load_scenario(path)
