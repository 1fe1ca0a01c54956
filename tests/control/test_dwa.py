"""Dynamic Window Approach: kinematics, window, admissibility, recovery."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.control import (
    ClearanceField,
    ControlCommand,
    Controller,
    DWAConfig,
    DWAController,
    UnicycleState,
    dwa_step,
    dynamic_window,
    unicycle_step,
)
from teamsearch.geometry import Frame

FRAME = Frame(0.0, 0.0, 0.1, 40, 60)  # 6 m x 4 m


def _field(occ: np.ndarray, frame: Frame = FRAME) -> ClearanceField:
    return ClearanceField.from_occupied(frame, occ)


def _wall_at_x(x_m: float, frame: Frame = FRAME) -> np.ndarray:
    occ = np.zeros(frame.shape, bool)
    occ[:, int(x_m / frame.resolution_m)] = True
    return occ


# ------------------------------------------------------------------------------ kinematics
def test_unicycle_quarter_circle_matches_hand_computation() -> None:
    # v = 1 m/s, ω = π/2 rad/s for 1 s: a quarter of a circle of radius 2/π.
    s = unicycle_step(UnicycleState(1.0, 2.0, 0.0), 1.0, math.pi / 2, 1.0)
    r = 2 / math.pi
    assert s.x_m == pytest.approx(1.0 + r)
    assert s.y_m == pytest.approx(2.0 + r)
    assert s.theta_rad == pytest.approx(math.pi / 2)
    assert (s.v_mps, s.omega_rps) == (1.0, math.pi / 2)


@given(
    v=st.floats(-2, 2), w=st.floats(-3, 3), th=st.floats(-math.pi, math.pi),
    dt=st.floats(0.01, 1.0),
)
def test_unicycle_chord_never_exceeds_arc(v: float, w: float, th: float, dt: float) -> None:
    s = unicycle_step(UnicycleState(0.0, 0.0, th), v, w, dt)
    chord = math.hypot(s.x_m, s.y_m)
    assert chord <= abs(v) * dt + 1e-9
    if abs(w) < 1e-9:
        assert chord == pytest.approx(abs(v) * dt, abs=1e-9)
    # Two half steps land where one full step does (exact integration).
    half = unicycle_step(unicycle_step(UnicycleState(0.0, 0.0, th), v, w, dt / 2), v, w, dt / 2)
    assert (half.x_m, half.y_m) == pytest.approx((s.x_m, s.y_m), abs=1e-9)


# ------------------------------------------------------------------------------ window
def test_dynamic_window_is_limits_intersect_accelerations() -> None:
    cfg = DWAConfig(max_speed_mps=1.0, max_accel_mps2=2.0, max_yaw_rate_rps=1.0,
                    max_yaw_accel_rps2=5.0, dt_s=0.1)
    assert dynamic_window(UnicycleState(0, 0, 0, 0.95, 0.8), cfg) == pytest.approx(
        (0.75, 1.0, 0.3, 1.0))
    assert dynamic_window(UnicycleState(0, 0, 0, 0.0, 0.0), cfg) == pytest.approx(
        (0.0, 0.2, -0.5, 0.5))


def test_config_rejects_bad_values() -> None:
    with pytest.raises(ValueError, match="max_speed_mps"):
        DWAConfig(max_speed_mps=0.0)
    with pytest.raises(ValueError, match="min_speed_mps"):
        DWAConfig(max_speed_mps=1.0, min_speed_mps=1.5)
    with pytest.raises(ValueError, match="v_samples"):
        DWAConfig(v_samples=1)


obstacle_grids = st.lists(
    st.tuples(st.integers(0, 39), st.integers(0, 59)), min_size=0, max_size=40
)


@given(
    x=st.floats(0.5, 5.5), y=st.floats(0.5, 3.5), th=st.floats(-math.pi, math.pi),
    v=st.floats(-0.5, 1.5), w=st.floats(-2.0, 2.0),
    gx=st.floats(0.1, 5.9), gy=st.floats(0.1, 3.9),
    vmax=st.floats(0.2, 1.5), acc=st.floats(0.2, 3.0), wmax=st.floats(0.3, 2.0),
    cells=obstacle_grids,
)
def test_dwa_never_commands_outside_the_dynamic_window(
    x: float, y: float, th: float, v: float, w: float, gx: float, gy: float,
    vmax: float, acc: float, wmax: float, cells: list[tuple[int, int]],
) -> None:
    occ = np.zeros(FRAME.shape, bool)
    for r, c in cells:
        occ[r, c] = True
    cfg = DWAConfig(max_speed_mps=vmax, max_accel_mps2=acc, max_yaw_rate_rps=wmax,
                    min_speed_mps=-0.2)
    state = UnicycleState(x, y, th, v, w)
    cmd = dwa_step(state, (gx, gy), _field(occ), cfg, [[x + 1.0, y]])
    v_lo, v_hi, w_lo, w_hi = dynamic_window(state, cfg)
    assert v_lo - 1e-12 <= cmd.v_mps <= v_hi + 1e-12
    assert w_lo - 1e-12 <= cmd.omega_rps <= w_hi + 1e-12
    assert 0 <= cmd.admissible <= cmd.samples == cfg.v_samples * cfg.omega_samples


@given(px=st.floats(0.0, 5.999), py=st.floats(0.0, 3.999), cells=obstacle_grids)
def test_clearance_field_is_a_lower_bound_on_obstacle_distance(
    px: float, py: float, cells: list[tuple[int, int]]
) -> None:
    occ = np.zeros(FRAME.shape, bool)
    for r, c in cells:
        occ[r, c] = True
    got = float(_field(occ).at([[px, py]])[0])
    res = FRAME.resolution_m
    # Exact distance from the point to each occupied square and to the frame's outside.
    rr, cc = np.nonzero(occ)
    dx = np.maximum(np.maximum(cc * res - px, px - (cc + 1) * res), 0.0)
    dy = np.maximum(np.maximum(rr * res - py, py - (rr + 1) * res), 0.0)
    border = min(px, py, FRAME.width_m - px, FRAME.height_m - py)
    exact = min([border, *np.hypot(dx, dy).tolist()])
    assert got <= exact + 1e-9
    assert got >= exact - 2 * math.sqrt(2) * res - 1e-9  # and not uselessly loose


def _assert_commanded_arc_is_clear(
    state: UnicycleState, cmd_v: float, cmd_w: float, field: ClearanceField, cfg: DWAConfig
) -> None:
    """The chosen ``(v, ω)`` driven by the unicycle model over the rollout horizon, checked
    every ``rollout_step_s``: the disc (radius + margin) never meets an obstacle, or never gets
    closer than it started when it started too close."""
    need_free = cfg.robot_radius_m + cfg.safety_margin_m
    c0 = float(field.at([[state.x_m, state.y_m]], exact_within_m=need_free)[0])
    need = min(need_free, c0)
    n_t = math.ceil(cfg.rollout_time_s / cfg.rollout_step_s - 1e-9)
    times = np.arange(1, n_t + 1) * (cfg.rollout_time_s / n_t)
    pts = [unicycle_step(state, cmd_v, cmd_w, float(t)).xy for t in times]
    clear = field.at(np.array(pts), exact_within_m=need_free)
    assert np.all(clear >= need - 1e-9), (cmd_v, cmd_w, float(clear.min()), need)


@pytest.mark.parametrize(("rows", "turn"), [((16, 19), 1.0), ((21, 24), -1.0)])
def test_a_post_beside_the_line_is_passed_on_its_far_side(
    rows: tuple[int, int], turn: float
) -> None:
    """A 0.3 m post 0.1 m right (or left) of the robot's line, the goal straight ahead beyond
    it: driving on hits the post, so DWA must know which side each turning arc sweeps and
    swerve away from the post (left of a post on the right, counter-clockwise: ω > 0), on an
    arc that stays clear."""
    occ = np.zeros(FRAME.shape, bool)
    occ[rows[0]:rows[1], 18:21] = True  # x in [1.8, 2.1); y in [1.6, 1.9) or [2.1, 2.4)
    field = _field(occ)
    cfg = DWAConfig()
    state = UnicycleState(1.0, 2.0, 0.0, 0.5, 0.0)
    cmd = dwa_step(state, (4.5, 2.0), field, cfg)
    assert cmd.admissible > 0 and not cmd.stuck
    assert turn * cmd.omega_rps > 0.0
    _assert_commanded_arc_is_clear(state, cmd.v_mps, cmd.omega_rps, field, cfg)


@settings(max_examples=150, deadline=None)
@given(
    x=st.floats(0.5, 5.5), y=st.floats(0.5, 3.5), th=st.floats(-math.pi, math.pi),
    v=st.floats(0.0, 1.0), w=st.floats(-1.5, 1.5),
    gx=st.floats(0.1, 5.9), gy=st.floats(0.1, 3.9),
    blocks=st.lists(st.tuples(st.integers(0, 36), st.integers(0, 56)), min_size=1, max_size=8),
)
def test_the_commanded_arc_keeps_the_disc_clear(
    x: float, y: float, th: float, v: float, w: float, gx: float, gy: float,
    blocks: list[tuple[int, int]],
) -> None:
    occ = np.zeros(FRAME.shape, bool)
    for r, c in blocks:
        occ[r:r + 4, c:c + 4] = True  # 0.4 m squares
    field = _field(occ)
    cfg = DWAConfig()
    state = UnicycleState(x, y, th, v, w)
    cmd = dwa_step(state, (gx, gy), field, cfg)
    if cmd.admissible and cmd.v_mps != 0.0:
        _assert_commanded_arc_is_clear(state, cmd.v_mps, cmd.omega_rps, field, cfg)


def test_free_space_drives_straight_at_the_goal() -> None:
    cmd = dwa_step(UnicycleState(1.0, 2.0, 0.0, 0.5, 0.0), (5.0, 2.0),
                   _field(np.zeros(FRAME.shape, bool)), DWAConfig())
    assert cmd.v_mps == pytest.approx(0.6)
    assert cmd.omega_rps == 0.0
    assert not cmd.stuck


def test_closed_loop_never_touches_a_known_wall() -> None:
    """Driving at a goal behind a wall: the disc never meets the wall, the robot stops."""
    occ = _wall_at_x(3.0)
    field = _field(occ)
    cfg = DWAConfig(max_speed_mps=1.0, robot_radius_m=0.2)
    s = UnicycleState(1.0, 2.0, 0.0)
    for _ in range(150):
        cmd = dwa_step(s, (5.0, 2.0), field, cfg)
        s = unicycle_step(s, cmd.v_mps, cmd.omega_rps, cfg.dt_s)
        # wall cells span x in [3.0, 3.1): the disc must stay left of it
        assert s.x_m + cfg.robot_radius_m < 3.0
    assert abs(s.v_mps) < 0.2  # it ends up (nearly) stopped in front of the wall


def test_other_robots_are_avoided_as_discs() -> None:
    field = _field(np.zeros(FRAME.shape, bool))
    cfg = DWAConfig(robot_radius_m=0.2)
    s = UnicycleState(1.0, 2.0, 0.0, 0.0, 0.0)
    other = np.array([[2.0, 2.0]])
    for _ in range(100):
        cmd = dwa_step(s, (4.0, 2.0), field, cfg, other)
        s = unicycle_step(s, cmd.v_mps, cmd.omega_rps, cfg.dt_s)
        assert math.hypot(s.x_m - 2.0, s.y_m - 2.0) >= 0.4 - 1e-9


def test_starting_too_close_may_only_move_away() -> None:
    occ = _wall_at_x(3.0)
    cfg = DWAConfig(robot_radius_m=0.2)
    s = UnicycleState(2.9 - 0.12, 2.0, math.pi, 0.0, 0.0)  # 0.12 m from the wall, facing away
    cmd = dwa_step(s, (0.5, 2.0), _field(occ), cfg)
    assert cmd.v_mps > 0 and not cmd.stuck
    s_in = UnicycleState(2.9 - 0.12, 2.0, 0.0, 0.0, 0.0)  # facing the wall, goal behind it
    cmd_in = dwa_step(s_in, (5.0, 2.0), _field(occ), cfg)
    assert cmd_in.v_mps == 0.0 and cmd_in.stuck


# ------------------------------------------------------------------------------ controller
def test_controller_follows_waypoints_and_arrives() -> None:
    ctrl = DWAController(DWAConfig())
    assert isinstance(ctrl, Controller)
    field = _field(np.zeros(FRAME.shape, bool))
    ctrl.set_path(np.array([[1.0, 1.0], [3.0, 1.0], [3.0, 3.0]]))
    s = UnicycleState(1.0, 1.0, 0.0)
    for _step in range(300):
        cmd = ctrl.command(s, field, np.zeros((0, 2)))
        if cmd.arrived:
            break
        s = unicycle_step(s, cmd.v_mps, cmd.omega_rps, 0.1)
    assert cmd.arrived and cmd.replan, f"not arrived after {_step} steps at {s}"
    assert math.hypot(s.x_m - 3.0, s.y_m - 3.0) <= ctrl.goal_tolerance_m
    # once arrived it brakes and stays put
    assert ctrl.command(s, field, np.zeros((0, 2))).mode == "arrived"


def test_robot_facing_a_wall_recovers_and_asks_for_a_new_plan() -> None:
    """A robot in front of a wall with its goal behind it must not freeze: it signals
    ``replan`` within a couple of seconds, rotates toward its path and leaves the wall."""
    occ = _wall_at_x(3.0)
    field = _field(occ)
    cfg = DWAConfig(robot_radius_m=0.2)
    ctrl = DWAController(cfg, stuck_steps=10, rotate_steps=30, backup_steps=10)
    # path goes through the wall (planned on an older map)
    ctrl.set_path(np.array([[2.5, 2.0], [4.0, 2.0], [5.0, 2.0]]))
    s = UnicycleState(2.72, 2.0, 0.0)
    modes, replans, positions = [], 0, []
    for _ in range(60):
        cmd = ctrl.command(s, field, np.zeros((0, 2)))
        modes.append(cmd.mode)
        replans += cmd.replan
        s = unicycle_step(s, cmd.v_mps, cmd.omega_rps, cfg.dt_s)
        positions.append((s.x_m, s.y_m, s.theta_rad))
        assert s.x_m + cfg.robot_radius_m < 3.0
    assert replans >= 1
    assert "rotate" in modes or "backup" in modes
    assert ctrl.recoveries >= 1
    # the robot moved: it turned and/or backed away from the wall
    xs = [p[0] for p in positions]
    ths = [p[2] for p in positions]
    assert min(xs) < 2.72 - 0.05 or max(abs(t) for t in ths) > 0.5
    # a new path around the wall: it drives off
    ctrl.set_path(np.array([[s.x_m, s.y_m], [2.0, 3.5]]))
    start = (s.x_m, s.y_m)
    for _ in range(60):
        cmd = ctrl.command(s, field, np.zeros((0, 2)))
        s = unicycle_step(s, cmd.v_mps, cmd.omega_rps, cfg.dt_s)
    assert math.hypot(s.x_m - start[0], s.y_m - start[1]) > 0.8


def _pinned(ctrl: DWAController, state: UnicycleState, field: ClearanceField, steps: int,
            others: np.ndarray | None = None, resend: np.ndarray | None = None,
            ) -> list[ControlCommand]:
    """Commands to a robot that does not move (its wheels slip): the state never changes.
    With ``resend`` the same path is sent again every 5 steps, as periodic replans do."""
    cmds = []
    for k in range(steps):
        if resend is not None and k and k % 5 == 0:
            ctrl.set_path(resend)
        cmds.append(ctrl.command(state, field, np.zeros((0, 2)) if others is None else others))
    return cmds


def test_no_progress_watchdog_starts_a_recovery_when_dwa_sees_no_obstacle() -> None:
    """In open space DWA never reports ``stuck``; a robot that does not move anyway (wheels
    slipping) is caught by the watchdog after ``progress_window_steps`` steps, and only then,
    however often the same path is sent again."""
    field = _field(np.zeros(FRAME.shape, bool))
    path = np.array([[1.0, 2.0], [4.0, 2.0]])
    s = UnicycleState(1.0, 2.0, 0.0)
    for resend in (None, path):
        ctrl = DWAController(DWAConfig(), progress_window_steps=40, stuck_steps=5)
        ctrl.set_path(path)
        cmds = _pinned(ctrl, s, field, 60, resend=resend)
        first = next(k for k, c in enumerate(cmds) if c.replan)
        assert 39 <= first <= 41, first  # at the end of the 40-step window, not before
        assert all(c.mode == "track" and c.v_mps > 0 for c in cmds[:first])  # DWA drives on
        assert ctrl.recoveries == 1 and not cmds[first].arrived
        assert cmds[first + 1].mode in ("rotate", "escape", "backup")


def test_a_robot_that_creeps_forward_does_not_trip_the_watchdog() -> None:
    field = _field(np.zeros(FRAME.shape, bool))
    ctrl = DWAController(DWAConfig(), progress_window_steps=40, stuck_steps=5)
    ctrl.set_path(np.array([[1.0, 2.0], [5.0, 2.0]]))
    for k in range(200):  # 0.25 m every 30 steps: more than min_progress_m per window
        cmd = ctrl.command(UnicycleState(1.0 + 0.25 * (k // 30), 2.0, 0.0), field, np.zeros((0, 2)))
        assert not cmd.replan and cmd.mode == "track", k
    assert ctrl.recoveries == 0


def test_an_escape_blocked_by_another_robot_backs_up() -> None:
    """Recovery: the escape heading is clear when chosen; when another robot then stands in
    the way, the escape drive is stuck and the robot backs up instead."""
    field = _field(np.zeros(FRAME.shape, bool))
    cfg = DWAConfig(robot_radius_m=0.2)
    ctrl = DWAController(cfg, progress_window_steps=5, stuck_steps=5)
    ctrl.set_path(np.array([[1.0, 2.0], [4.0, 2.0]]))
    s = UnicycleState(1.0, 2.0, 0.0)
    cmds = _pinned(ctrl, s, field, 7)
    assert any(c.replan for c in cmds) and ctrl.recoveries == 1
    # it already faces the escape heading (the path's bearing, clear), so it escapes...
    assert ctrl.command(s, field, np.zeros((0, 2))).mode == "escape"
    # ...until a robot steps in front of it
    blocker = np.array([[1.0 + 0.42, 2.0]])
    cmd = ctrl.command(s, field, blocker)
    assert cmd.mode == "backup" and cmd.v_mps < 0.0
    behind = unicycle_step(s, cmd.v_mps, cmd.omega_rps, cfg.dt_s)
    assert math.hypot(behind.x_m - 1.42, behind.y_m - 2.0) > math.hypot(s.x_m - 1.42, 0.0)


@given(first=obstacle_grids, second=obstacle_grids)
def test_incremental_clearance_equals_a_full_rebuild(
    first: list[tuple[int, int]], second: list[tuple[int, int]]
) -> None:
    occ = np.zeros(FRAME.shape, bool)
    for r, c in first:
        occ[r, c] = True
    base = ClearanceField.from_occupied(FRAME, occ, max_distance_m=0.8)
    grown = base.with_obstacles(np.array(second, dtype=np.int64).reshape(-1, 2))
    for r, c in second:
        occ[r, c] = True
    full = ClearanceField.from_occupied(FRAME, occ, max_distance_m=0.8)
    assert np.array_equal(grown.occupied, full.occupied)
    np.testing.assert_allclose(grown.lower_bound_m, full.lower_bound_m, atol=1e-12)
    assert not np.shares_memory(grown.lower_bound_m, base.lower_bound_m)


walls = st.lists(st.tuples(st.integers(0, 39), st.integers(0, 59), st.integers(1, 12),
                           st.booleans()), min_size=1, max_size=6)


@settings(deadline=None)
@given(first=walls, second=walls)
def test_new_wall_cells_update_only_their_normal_lines_with_the_same_bits(
    first: list[tuple[int, int, int, bool]], second: list[tuple[int, int, int, bool]]
) -> None:
    """Along a wall the incremental update skips the window cells a neighbour of the new cell
    is nearer to: the field is bit-identical to the update over every window cell."""
    from teamsearch.control.clearance import _lower_near

    def cells(runs: list[tuple[int, int, int, bool]]) -> np.ndarray:
        out = [(min(r + i, 39), c) if down else (r, min(c + i, 59))
               for r, c, n, down in runs for i in range(n)]
        return np.array(out, dtype=np.int64).reshape(-1, 2)

    occ = np.zeros(FRAME.shape, bool)
    old = cells(first)
    occ[old[:, 0], old[:, 1]] = True
    base = ClearanceField.from_occupied(FRAME, occ, max_distance_m=0.8)
    grown = base.with_obstacles(cells(second))
    new = cells(second)
    new = new[~occ[new[:, 0], new[:, 1]]]
    every = base.lower_bound_m.copy()
    k = math.ceil(0.8 / FRAME.resolution_m + math.sqrt(2.0)) + 1
    _lower_near(every, np.zeros_like(occ), new, k, FRAME.resolution_m)  # no neighbour skipped
    assert np.array_equal(grown.lower_bound_m, every)


def _farthest_in_sight_loop(field: ClearanceField, wp: np.ndarray, lo: int, hi: int,
                            x: float, y: float, need: float) -> int:
    """The controller's former loop: a linspace and a clearance query per candidate."""
    res = field.frame.resolution_m
    while hi > lo + 1:
        tx, ty = wp[hi]
        n = max(2, math.ceil(math.hypot(tx - x, ty - y) / (0.5 * res)))
        f = np.linspace(0.0, 1.0, n + 1)[1:]
        if float(field.at(np.c_[x + f * (tx - x), y + f * (ty - y)]).min()) >= need:
            break
        hi -= 1
    return hi


@settings(deadline=None)
@given(first=obstacle_grids,
       path=st.lists(st.tuples(st.floats(0.05, 5.95), st.floats(0.05, 3.95)), min_size=1,
                     max_size=12),
       start=st.tuples(st.floats(0.05, 5.95), st.floats(0.05, 3.95)),
       need=st.floats(0.0, 0.3), on_grid=st.booleans())
def test_farthest_point_in_sight_is_the_former_loop_s(
    first: list[tuple[int, int]], path: list[tuple[float, float]], start: tuple[float, float],
    need: float, on_grid: bool,
) -> None:
    occ = np.zeros(FRAME.shape, bool)
    for r, c in first:
        occ[r, c] = True
    field = ClearanceField.from_occupied(FRAME, occ)
    x, y = start
    wp = np.array(path, dtype=np.float64)
    if on_grid:  # distances of whole half-cells: the sample count sits on its ceil's edge
        wp = np.array([[x + 0.05 * i, y] for i in range(len(path))])
        wp = wp[wp[:, 0] < 5.99]
    hi = len(wp) - 1
    assert (field.farthest_in_sight(wp, 0, hi, x, y, need)
            == _farthest_in_sight_loop(field, wp, 0, hi, x, y, need))


@pytest.mark.parametrize("predict", [False, True])
def test_two_robots_started_closer_than_their_grown_discs_both_get_going(predict: bool) -> None:
    """The simulator grows the other robots' discs by a step of their motion (0.2 + 0.2 m
    here), so two robots that start 0.1 m apart (the entry formation) are already "too
    close". Each one's path runs through the other: before the escape rule accepted headings
    that never bring the robot closer, no heading was ever clear and both waited for ever
    (16 s of a 3-robot team idle in a HouseExpo house)."""
    field = _field(np.zeros(FRAME.shape, bool))
    cfg = DWAConfig(robot_radius_m=0.2, dt_s=0.2, predict_others=predict)
    grown = 0.2 + 1.0 * cfg.dt_s
    a = DWAController(cfg, others_radius_m=grown)
    b = DWAController(cfg, others_radius_m=grown)
    sa, sb = UnicycleState(3.0, 2.25, -math.pi / 2), UnicycleState(3.0, 1.75, math.pi / 2)
    a.set_path(np.array([[3.0, 2.25], [3.0, 0.5]]))  # straight through b
    b.set_path(np.array([[3.0, 1.75], [3.0, 3.5]]))  # straight through a
    for _ in range(300):
        ca = a.command(sa, field, np.array([[sb.x_m, sb.y_m]]), others_velocity=_vel(sb))
        sa = unicycle_step(sa, ca.v_mps, ca.omega_rps, cfg.dt_s)
        cb = b.command(sb, field, np.array([[sa.x_m, sa.y_m]]), others_velocity=_vel(sa))
        sb = unicycle_step(sb, cb.v_mps, cb.omega_rps, cfg.dt_s)
        assert math.hypot(sa.x_m - sb.x_m, sa.y_m - sb.y_m) >= 0.4 - 1e-9  # never touch
        if ca.mode == "arrived" and cb.mode == "arrived":
            break
    assert a.mode == "arrived" and b.mode == "arrived", (sa, sb, a.mode, b.mode)


def _vel(s: UnicycleState) -> np.ndarray:
    return np.array([[s.v_mps * math.cos(s.theta_rad), s.v_mps * math.sin(s.theta_rad)]])


FREE_HALL = Frame(0.0, 0.0, 0.1, 40, 200)  # 20 m x 4 m


@pytest.mark.parametrize("predict", [False, True])
def test_a_follower_keeps_its_speed_behind_a_robot_driving_away_only_with_prediction(
    predict: bool,
) -> None:
    """Two robots in line, both at top speed, 1.2 m apart, the leader driving straight on.
    As still discs the leader blocks the follower's 1 s rollout, so it drops back to 0.7 m/s;
    moved on along its velocity (braking, the cautious case), it keeps to about top speed."""
    field = _field(np.zeros(FREE_HALL.shape, bool), FREE_HALL)
    cfg = DWAConfig(robot_radius_m=0.2, predict_others=predict)
    ctrl = DWAController(cfg, others_radius_m=0.3)
    ctrl.set_path(np.array([[1.0, 2.0], [19.0, 2.0]]))
    s = UnicycleState(1.0, 2.0, 0.0, 1.0, 0.0)
    lead = UnicycleState(2.2, 2.0, 0.0, 1.0, 0.0)
    speeds = []
    for _ in range(30):
        cmd = ctrl.command(s, field, np.array([[lead.x_m, lead.y_m]]), others_velocity=_vel(lead))
        s = unicycle_step(s, cmd.v_mps, cmd.omega_rps, cfg.dt_s)
        lead = unicycle_step(lead, 1.0, 0.0, cfg.dt_s)
        speeds.append(s.v_mps)
        assert lead.x_m - s.x_m >= 0.5 - 1e-9
    gap = lead.x_m - s.x_m
    if predict:
        assert np.mean(speeds) >= 0.97 and min(speeds) >= 0.85 and gap < 1.3
    else:
        assert np.mean(speeds) < 0.9 and min(speeds) < 0.75 and gap > 1.4


@settings(max_examples=60, deadline=None)
@given(x=st.floats(0.5, 5.5), y=st.floats(0.5, 3.5), th=st.floats(-math.pi, math.pi),
       v=st.floats(0.0, 1.0), ox=st.floats(0.5, 5.5), oy=st.floats(0.5, 3.5),
       ovx=st.floats(-1.0, 1.0), ovy=st.floats(-1.0, 1.0))
def test_prediction_changes_nothing_for_still_robots_and_is_ignored_when_off(
    x: float, y: float, th: float, v: float, ox: float, oy: float, ovx: float, ovy: float,
) -> None:
    field = _field(_wall_at_x(3.0))
    s = UnicycleState(x, y, th, v, 0.0)
    other = np.array([[ox, oy]])
    off = DWAConfig()
    on = DWAConfig(predict_others=True)
    base = dwa_step(s, (5.0, 2.0), field, off, other)
    assert dwa_step(s, (5.0, 2.0), field, off, other,
                    others_velocity=np.array([[ovx, ovy]])) == base
    assert dwa_step(s, (5.0, 2.0), field, on, other, others_velocity=np.zeros((1, 2))) == base
    assert dwa_step(s, (5.0, 2.0), field, on, other) == base
