"""Motion models of the prediction step: exact shifts, spreads, walls and map edges."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.belief import (
    ConstantVelocityMotion,
    MotionModel,
    RandomWalkMotion,
    StaticMotion,
    TargetBelief,
    gaussian_shift_transition,
)
from teamsearch.geometry.frame import Frame

FRAME = Frame(-5.0, -5.0, 0.25, 40, 40)


def _point_belief(row: int, col: int) -> TargetBelief:
    p = np.zeros(FRAME.shape)
    p[row, col] = 1.0
    return TargetBelief(FRAME, p)


@settings(max_examples=30, deadline=None)
@given(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), st.floats(0.1, 1.5), st.floats(0.0, 0.3))
def test_constant_velocity_moves_the_mean_by_v_dt(
    vx: float, vy: float, dt_s: float, sigma_m: float
) -> None:
    belief = _point_belief(20, 20)
    x0, y0 = belief.mean_xy()
    belief.predict(dt_s, ConstantVelocityMotion(vx, vy, sigma_m))
    x1, y1 = belief.mean_xy()
    # Far from walls and edges the linear-interpolation shift and the blur keep the mean exact.
    assert x1 - x0 == pytest.approx(vx * dt_s, abs=1e-9)
    assert y1 - y0 == pytest.approx(vy * dt_s, abs=1e-9)


def test_constant_velocity_sub_cell_split() -> None:
    belief = _point_belief(10, 10)
    belief.predict(1.0, ConstantVelocityMotion(vx_mps=0.1, vy_mps=-0.5))  # 0.4 and -2 cells
    p = belief.probabilities
    assert p[8, 10] == pytest.approx(0.6) and p[8, 11] == pytest.approx(0.4)
    assert p.sum() == pytest.approx(1.0)


def test_random_walk_variance_grows_with_dt() -> None:
    belief = _point_belief(20, 20)
    belief.predict(4.0, RandomWalkMotion(speed_sigma_mps=0.25))  # σ = 0.5 m = 2 cells
    xs, ys = FRAME.cell_centers()
    p = belief.probabilities
    mx, my = belief.mean_xy()
    var_x = float((p * (xs - mx) ** 2).sum())
    var_y = float((p * (ys - my) ** 2).sum())
    assert var_x == pytest.approx(0.25, rel=0.02) and var_y == pytest.approx(0.25, rel=0.02)


def test_static_without_noise_is_identity_and_with_noise_spreads() -> None:
    rng = np.random.default_rng(0)
    belief = TargetBelief(FRAME, rng.random(FRAME.shape))
    before = belief.probabilities.copy()
    belief.predict(3.0, StaticMotion(0.0))
    np.testing.assert_allclose(belief.probabilities, before)
    point = _point_belief(20, 20)
    h0 = point.entropy_bits()
    point.predict(1.0, StaticMotion(0.5))
    assert point.entropy_bits() > h0 and point.map_cell() == (20, 20)


def test_mass_never_crosses_a_wall_and_stays_put_when_every_move_is_blocked() -> None:
    blocked = np.zeros(FRAME.shape, dtype=bool)
    blocked[:, 25] = True  # a full wall at column 25
    belief = _point_belief(20, 23)
    for _ in range(10):
        belief.predict(1.0, ConstantVelocityMotion(1.0, 0.0, 0.1), blocked)
    p = belief.probabilities
    assert p[:, 25:].sum() == 0.0
    assert p.sum() == pytest.approx(1.0)
    assert p[:, 24].sum() > 0.9  # pressed against the wall, not teleported
    wide = _point_belief(20, 24)
    wide.predict(1.0, StaticMotion(sigma_m=2.0), blocked)  # σ = 8 cells, wall 1 cell thick
    assert wide.probabilities[:, 25:].sum() == 0.0
    # A pure shift straight into a wall: nowhere allowed to go, the mass waits.
    cell = _point_belief(20, 24)
    cell.predict(1.0, ConstantVelocityMotion(0.25, 0.0, 0.0), blocked)
    assert cell.probabilities[20, 24] == pytest.approx(1.0)


def test_off_map_motion_does_not_leak() -> None:
    belief = _point_belief(0, 0)
    belief.predict(1.0, StaticMotion(1.0))
    assert belief.probabilities.sum() == pytest.approx(1.0)
    # Per-source normalisation: a target at the corner stays near the corner.
    assert belief.map_cell() == (0, 0)


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.booleans(), min_size=64, max_size=64),
    st.floats(-3.0, 3.0),
    st.floats(-3.0, 3.0),
    st.floats(0.0, 2.0),
)
def test_transition_keeps_mass_and_respects_allowed(
    bits: list[bool], d_rows: float, d_cols: float, sigma: float
) -> None:
    allowed = np.array(bits).reshape(8, 8)
    allowed[3, 3] = True
    p = np.where(allowed, 1.0, 0.0)
    before = p.copy()
    out = gaussian_shift_transition(p, allowed, d_rows, d_cols, sigma)
    np.testing.assert_array_equal(p, before)  # the argument is not modified
    assert np.all(out >= 0.0) and np.all(out[~allowed] == 0.0)
    assert out.sum() == pytest.approx(p.sum(), rel=1e-9)


def test_models_satisfy_protocol_and_validate() -> None:
    for m in (StaticMotion(0.1), ConstantVelocityMotion(1.0, 0.0), RandomWalkMotion(0.2)):
        assert isinstance(m, MotionModel)
    with pytest.raises(ValueError):
        StaticMotion(-1.0)
    with pytest.raises(ValueError):
        ConstantVelocityMotion(float("inf"), 0.0)
    with pytest.raises(ValueError):
        RandomWalkMotion(float("nan"))
    with pytest.raises(ValueError):
        _point_belief(1, 1).predict(-1.0, StaticMotion(0.1))


@settings(max_examples=60, deadline=None)
@given(
    st.integers(1, 30), st.integers(1, 30), st.floats(0.05, 3.0), st.integers(0, 2**32 - 1)
)
def test_fused_wall_blur_equals_the_step_by_step_moves(rows, cols, sigma_cells, seed) -> None:
    # The fused kernel must give exactly what the per-axis normalised three-tap moves give.
    from teamsearch.belief.motion import _StencilStep

    rng = np.random.default_rng(seed)
    allowed = rng.random((rows, cols)) > 0.3
    allowed[0, 0] = True
    allowed[-1, -1] = False  # some wall, so the walls path runs
    p = np.where(allowed, rng.random((rows, cols)), 0.0)
    variance = sigma_cells * sigma_cells
    n_blur = math.ceil(variance / (2.0 / 3.0))
    w = variance / n_blur / 2.0
    a = allowed.astype(np.float64)
    moves = [_StencilStep(a, [-1, 0, 1], [w, 1.0 - 2.0 * w, w], axis) for axis in (0, 1)]
    expected = p
    for _ in range(n_blur):
        for move in moves:
            expected = move(expected)
    got = gaussian_shift_transition(p, allowed, 0.0, 0.0, sigma_cells)
    np.testing.assert_array_equal(got, expected)
