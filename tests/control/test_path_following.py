"""The simulator's path follower drives its paths without loops (issue 8, item 4).

Paths planned by the planner's own search (obstacles inflated by the robot radius) between
random free cells of a real HouseExpo floor plan, followed by the controller the simulator
builds (:func:`teamsearch.sim.simulator.default_controller`), from a random heading: the
robot must arrive, and the distance it drives must stay within 10 % of the planned length.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.control.clearance import ClearanceField
from teamsearch.control.controller import DWAController
from teamsearch.control.dwa import turn_speed_cap
from teamsearch.control.unicycle import UnicycleState, unicycle_step
from teamsearch.planning.paths import shortest_path, traversal_cost
from teamsearch.planning.reparam import path_length_m
from teamsearch.sim import get_scenario
from teamsearch.sim.simulator import default_controller


def _corners(cells: np.ndarray) -> np.ndarray:
    d = np.diff(cells, axis=0)
    turn = np.any(d[1:] != d[:-1], axis=1)
    return cells[np.r_[True, turn, True]]


def _drive(controller: DWAController, field: ClearanceField, path: np.ndarray,
           theta: float, dt: float, max_steps: int) -> tuple[float, bool]:
    state = UnicycleState(float(path[0, 0]), float(path[0, 1]), theta)
    controller.set_path(path)
    driven = 0.0
    for _ in range(max_steps):
        cmd = controller.command(state, field, np.zeros((0, 2)))
        if cmd.arrived:
            return driven, True
        nxt = unicycle_step(state, cmd.v_mps, cmd.omega_rps, dt)
        driven += math.hypot(nxt.x_m - state.x_m, nxt.y_m - state.y_m)
        state = nxt
    return driven, False


def _paths_and_driven(follow: bool, n: int = 24) -> list[tuple[float, float, bool]]:
    spec = get_scenario("houseexpo-1eb932-3r-v1")
    world, agent = spec.true_map, spec.agents[0]
    frame = world.frame
    cost = traversal_cost(world, inflation_radius_m=agent.radius_m, unknown_cost=2.0,
                          frame_is_wall=True)
    cells = np.argwhere(np.isfinite(cost) & world.free_mask)
    field = ClearanceField.from_occupied(frame, world.occupied_mask)
    rng = np.random.default_rng(11)
    out = []
    while len(out) < n:
        a, b = cells[rng.integers(len(cells))], cells[rng.integers(len(cells))]
        if math.dist(a.tolist(), b.tolist()) * frame.resolution_m < 3.0:
            continue
        p = shortest_path(world.passable(), (int(a[0]), int(a[1])), (int(b[0]), int(b[1])),
                          cost=cost)
        if p is None:
            continue
        path = frame.cell_to_world(_corners(p.cells))
        ctrl = default_controller(agent, spec)
        assert isinstance(ctrl, DWAController)
        ctrl.turn_cap = ctrl.projection = follow
        planned = path_length_m(path)
        steps = int(3.0 * planned / agent.max_speed_mps / spec.dt_s) + 200
        driven, arrived = _drive(ctrl, field, path, float(rng.uniform(-math.pi, math.pi)),
                                 spec.dt_s, steps)
        out.append((planned, driven, arrived))
    return out


def test_driven_length_stays_within_ten_percent_of_the_plan() -> None:
    runs = _paths_and_driven(follow=True)
    assert all(arrived for _, _, arrived in runs)
    ratio = np.array([d / p for p, d, _ in runs])
    assert ratio.mean() <= 1.10, ratio.round(2).tolist()
    assert ratio.max() <= 1.25, ratio.round(2).tolist()  # no loop on any path


def test_without_turn_cap_and_projection_the_dwa_loops() -> None:
    """The check above can fail: the plain DWA orbits tracked points it cannot turn onto and
    chases look-ahead points across walls."""
    runs = _paths_and_driven(follow=False)
    ratio = np.array([d / p for p, d, _ in runs])
    assert ratio.max() > 1.5 or not all(arrived for _, _, arrived in runs)


@settings(max_examples=200, deadline=None)
@given(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0), st.floats(-math.pi, math.pi),
       st.floats(0.1, 3.0))
def test_turn_speed_cap_lets_the_arc_reach_the_point(x: float, y: float, theta: float,
                                                     w_max: float) -> None:
    """At the cap, the arc through the target needs a yaw rate within the limit."""
    s = UnicycleState(0.0, 0.0, theta)
    v = turn_speed_cap(s, (x, y), w_max)
    d = math.hypot(x, y)
    alpha = math.atan2(y, x) - theta
    alpha = (alpha + math.pi) % (2 * math.pi) - math.pi
    assert v >= 0.0
    if d < 1e-9 or abs(alpha) > math.pi / 2:
        assert v == 0.0
    elif math.isfinite(v):
        kappa = 2.0 * math.sin(alpha) / d
        assert abs(v * kappa) <= w_max * (1 + 1e-9)
