"""Grid Bayes filter: hand-computed posterior, invariants, priors and degenerate cases."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from teamsearch.belief import (
    ConstantVelocityMotion,
    RandomWalkMotion,
    StaticMotion,
    TargetBelief,
)
from teamsearch.errors import InputError, OutOfBoundsError
from teamsearch.geometry.frame import Frame
from teamsearch.sensing import Observation, SensorSpec

LINE = Frame(0.0, 0.0, 1.0, 1, 4)
NOISY = SensorSpec(1.0, 5.0, detection_probability=0.8, false_alarm_probability=0.1)


def _obs(
    cells: list[list[int]], detected: bool, spec: SensorSpec = NOISY, name: str = "a"
) -> Observation:
    xy = (0.5, 0.5) if detected else None
    return Observation(name, 0.5, 0.5, spec, cells, [False] * len(cells), detected, xy)


def test_bayes_update_matches_hand_computed_posterior() -> None:
    belief = TargetBelief(LINE, [[0.1, 0.2, 0.3, 0.4]])
    a_missed = _obs([[0, 0], [0, 1]], detected=False, name="a")
    b_found = _obs([[0, 1], [0, 2]], detected=True, name="b")
    result = belief.update([a_missed, b_found])
    # Likelihood per cell, P(z_a = miss | x) · P(z_b = detect | x), Pd = 0.8, Pfa = 0.1:
    #   x0: 0.2 · 0.1 = 0.02   x1: 0.2 · 0.8 = 0.16   x2: 0.9 · 0.8 = 0.72   x3: 0.9 · 0.1 = 0.09
    # prior × likelihood: 0.002, 0.032, 0.216, 0.036; evidence 0.286.
    expected = np.array([[0.002, 0.032, 0.216, 0.036]]) / 0.286
    np.testing.assert_allclose(belief.probabilities, expected, rtol=1e-12)
    assert result.evidence == pytest.approx(0.286)
    assert not result.reset
    assert belief.map_cell() == (0, 2)


def test_negative_information_lowers_mass_in_view() -> None:
    frame = Frame(0.0, 0.0, 1.0, 5, 5)
    belief = TargetBelief.uniform(frame)
    view = [[r, c] for r in range(2) for c in range(2)]
    before = belief.mass(np.array(view))
    belief.update([_obs(view, detected=False)])
    assert belief.mass(np.array(view)) < before
    # Exactly: 4 cells × 0.2 against 21 cells × 0.9.
    assert belief.mass(np.array(view)) == pytest.approx(4 * 0.2 / (4 * 0.2 + 21 * 0.9))


def test_detection_without_false_alarms_confines_the_target_to_the_view() -> None:
    spec = SensorSpec(1.0, 5.0, detection_probability=0.9, false_alarm_probability=0.0)
    belief = TargetBelief.uniform(LINE)
    belief.update([_obs([[0, 1], [0, 2]], True, spec), _obs([[0, 2], [0, 3]], True, spec)])
    np.testing.assert_allclose(belief.probabilities, [[0.0, 0.0, 1.0, 0.0]])


def test_all_mass_removed_resets_to_uniform_over_allowed() -> None:
    perfect = SensorSpec(1.0, 5.0)
    blocked = np.array([[False, True, False, False]])
    belief = TargetBelief.uniform(LINE)
    result = belief.update([_obs([[0, 0], [0, 2], [0, 3]], False, perfect)], blocked)
    assert result.reset and result.evidence == 0.0
    np.testing.assert_allclose(belief.probabilities, [[1 / 3, 0.0, 1 / 3, 1 / 3]])


def test_duplicate_cells_count_once_and_updates_equal_sequential() -> None:
    frame = Frame(0.0, 0.0, 1.0, 3, 3)
    prior = np.arange(1.0, 10.0).reshape(3, 3)
    once = TargetBelief(frame, prior)
    twice = TargetBelief(frame, prior)
    once.update([_obs([[0, 0], [1, 1]], False)])
    twice.update([_obs([[0, 0], [1, 1], [0, 0]], False)])
    np.testing.assert_allclose(once.probabilities, twice.probabilities)
    joint = TargetBelief(frame, prior)
    seq = TargetBelief(frame, prior)
    o1, o2 = _obs([[0, 0], [1, 1]], False), _obs([[1, 1], [2, 2]], True)
    joint.update([o1, o2])
    seq.update([o2])
    seq.update([o1])
    np.testing.assert_allclose(joint.probabilities, seq.probabilities, rtol=1e-12)


N_ROWS, N_COLS = 6, 7
GRID = Frame(-2.0, 1.0, 0.5, N_ROWS, N_COLS)
cells_st = st.lists(
    st.lists(st.integers(0, N_ROWS - 1), min_size=2, max_size=2).map(
        lambda rc: [rc[0], rc[1] % N_COLS]
    ),
    min_size=0,
    max_size=10,
)
obs_st = st.builds(
    lambda cells, det, pd, pfa: _obs(cells, det, SensorSpec(1.0, 5.0, pd, pfa)),
    cells_st,
    st.booleans(),
    st.floats(0.0, 1.0),
    st.floats(0.0, 1.0),
)
motion_st = st.one_of(
    st.builds(StaticMotion, st.floats(0.0, 1.0)),
    st.builds(
        ConstantVelocityMotion, st.floats(-2.0, 2.0), st.floats(-2.0, 2.0), st.floats(0.0, 0.5)
    ),
    st.builds(RandomWalkMotion, st.floats(0.0, 1.0)),
)
step_st = st.one_of(
    st.tuples(st.just("predict"), motion_st, st.floats(0.0, 2.0)),
    st.tuples(st.just("update"), st.lists(obs_st, min_size=0, max_size=3), st.just(0.0)),
)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.booleans(), min_size=N_ROWS * N_COLS, max_size=N_ROWS * N_COLS),
    st.lists(st.floats(0.0, 1.0), min_size=N_ROWS * N_COLS, max_size=N_ROWS * N_COLS),
    st.lists(step_st, min_size=1, max_size=6),
)
def test_belief_stays_a_distribution_off_blocked_cells(
    blocked_bits: list[bool], weights: list[float], steps: list
) -> None:
    blocked = np.array(blocked_bits).reshape(GRID.shape)
    blocked[0, 0] = False  # at least one allowed cell
    w = np.array(weights).reshape(GRID.shape) + 1e-3
    belief = TargetBelief.from_array(GRID, w, ~blocked)
    for kind, arg, dt_s in steps:
        if kind == "predict":
            belief.predict(dt_s, arg, blocked)
        else:
            belief.update(arg, blocked)
        p = belief.probabilities
        assert np.all(p >= 0.0)
        assert p.sum() == pytest.approx(1.0, abs=1e-9)
        assert np.all(p[blocked] == 0.0)
        assert -1e-12 <= belief.entropy_bits() <= math.log2(GRID.size) + 1e-9
        assert not blocked[belief.map_cell()]


def test_priors_uniform_masks_and_images(tmp_path: Path) -> None:
    frame = Frame(0.0, 0.0, 1.0, 2, 3)
    unknown = np.array([[True, False, True], [False, False, True]])
    b = TargetBelief.uniform(frame, unknown)
    np.testing.assert_allclose(b.probabilities, unknown / 3.0)
    assert b.entropy_bits() == pytest.approx(math.log2(3))
    with pytest.raises(ValueError):
        TargetBelief.uniform(frame, np.zeros((2, 3), bool))
    img = np.array([[0, 0, 255], [0, 85, 0]], dtype=np.uint8)  # top row of the image = row 1
    path = tmp_path / "prior.png"
    Image.fromarray(img).save(path)
    b = TargetBelief.from_image(path, frame)
    np.testing.assert_allclose(b.probabilities, [[0.0, 0.25, 0.0], [0.0, 0.0, 0.75]])
    with pytest.raises(InputError, match=r"prior\.png"):
        TargetBelief.from_image(path, Frame(0.0, 0.0, 1.0, 3, 3))
    (tmp_path / "junk.png").write_text("not an image")
    with pytest.raises(InputError, match=r"junk\.png"):
        TargetBelief.from_image(tmp_path / "junk.png", frame)
    with pytest.raises(InputError, match="positive"):
        TargetBelief.from_image(path, frame, mask=np.zeros((2, 3), bool))


def test_views_copy_and_mass() -> None:
    b = TargetBelief(LINE, [[1.0, 2.0, 3.0, 4.0]])
    with pytest.raises(ValueError):
        b.probabilities[0, 0] = 1.0
    c = b.copy()
    c.update([_obs([[0, 3]], False, SensorSpec(1.0, 1.0))])
    assert b.probabilities[0, 3] == pytest.approx(0.4) and c.probabilities[0, 3] == 0.0
    assert b.mass(np.array([[0, 1], [0, 1], [0, 2]])) == pytest.approx(0.5)
    assert b.mass(np.array([[True, False, False, True]])) == pytest.approx(0.5)
    assert b.detection_probability(np.array([[0, 3]]), NOISY) == pytest.approx(
        0.8 * 0.4 + 0.1 * 0.6
    )
    assert b.map_xy() == (3.5, 0.5)
    with pytest.raises(OutOfBoundsError):
        b.mass(np.array([[1, 0]]))
    with pytest.raises(ValueError):
        TargetBelief(LINE, [[0.0, 0.0, 0.0, 0.0]])
    with pytest.raises(ValueError):
        TargetBelief(LINE, [[1.0, -1.0, 0.0, 0.0]])


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.floats(0.01, 1.0), min_size=6, max_size=6),
    st.integers(1, 5),
    st.floats(0.0, 1.0),
    st.floats(0.0, 1.0),
)
def test_expected_information_gain_equals_expected_entropy_drop(
    weights: list[float], n_view: int, pd: float, pfa: float
) -> None:
    frame = Frame(0.0, 0.0, 1.0, 1, 6)
    spec = SensorSpec(1.0, 5.0, pd, pfa)
    prior = TargetBelief(frame, [weights])
    view = [[0, c] for c in range(n_view)]
    gain = prior.expected_information_gain_bits(view, spec)
    # I(x; z) = H(x) − Σ_z P(z) H(x | z), with both posteriors computed by the filter itself.
    p_detect = prior.detection_probability(np.array(view), spec)
    expected_h = 0.0
    for detected, p_z in ((True, p_detect), (False, 1.0 - p_detect)):
        if p_z > 1e-12:
            post = prior.copy()
            post.update([_obs(view, detected, spec)])
            expected_h += p_z * post.entropy_bits()
    assert gain == pytest.approx(prior.entropy_bits() - expected_h, abs=1e-9)
    assert 0.0 <= gain <= 1.0


def test_expected_information_gain_hand_value() -> None:
    b = TargetBelief.uniform(LINE)
    # m = 0.5: H_b(0.45) − 0.5 H_b(0.8) − 0.5 H_b(0.1) = 0.99277 − 0.36096 − 0.23450
    assert b.expected_information_gain_bits([[0, 0], [0, 1]], NOISY) == pytest.approx(
        0.3973123, abs=1e-6
    )


def test_tiny_false_alarm_probability_neither_overflows_nor_resets() -> None:
    spec = SensorSpec(1.0, 5.0, detection_probability=1.0, false_alarm_probability=5e-324)
    belief = TargetBelief.uniform(LINE)
    result = belief.update([_obs([[0, 0]], True, spec)] * 3)
    assert not result.reset
    np.testing.assert_allclose(belief.probabilities, [[1.0, 0.0, 0.0, 0.0]])
    assert result.evidence == pytest.approx(0.25)


def test_an_observation_with_a_cell_off_the_grid_is_refused_and_changes_nothing() -> None:
    b = TargetBelief(LINE, [[0.1, 0.2, 0.3, 0.4]])
    before = b.probabilities.copy()
    for detected in (False, True):
        with pytest.raises(OutOfBoundsError):
            b.update([_obs([[0, 1]], False), _obs([[0, 0], [0, 4]], detected)])
        np.testing.assert_array_equal(b.probabilities, before)
