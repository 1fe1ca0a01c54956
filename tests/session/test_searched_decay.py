"""The searched layer's decay: searched cells fade back to unsearched with a half-life."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.geometry import Frame
from teamsearch.session.layers import SearchedLayer

FRAME = Frame(0.0, 0.0, 1.0, 3, 4)

searched_values = st.lists(st.floats(0.0, 1.0), min_size=FRAME.size, max_size=FRAME.size).map(
    lambda v: np.array(v).reshape(FRAME.shape))
durations_s = st.floats(0.0, 50.0)
half_lives_s = st.floats(0.1, 20.0)


@settings(max_examples=60, deadline=None)
@given(s=searched_values, half_life_s=half_lives_s, periods=st.integers(0, 4))
def test_after_n_half_lives_the_searched_probability_is_halved_n_times(
    s: np.ndarray, half_life_s: float, periods: int
) -> None:
    layer = SearchedLayer(FRAME, s)
    layer.decay(periods * half_life_s, half_life_s)
    np.testing.assert_allclose(layer.probability, s * 0.5**periods, rtol=1e-12, atol=1e-15)


@settings(max_examples=60, deadline=None)
@given(s=searched_values, a_s=durations_s, b_s=durations_s, half_life_s=half_lives_s)
def test_decaying_in_two_steps_equals_decaying_once_over_their_sum(
    s: np.ndarray, a_s: float, b_s: float, half_life_s: float
) -> None:
    """An exponential decay composes: decay(a) then decay(b) is decay(a + b); and it only
    fades (never sharpens) the layer."""
    two = SearchedLayer(FRAME, s)
    two.decay(a_s, half_life_s)
    after_a = two.probability
    assert np.all(after_a <= s + 1e-15)
    two.decay(b_s, half_life_s)
    once = SearchedLayer(FRAME, s)
    once.decay(a_s + b_s, half_life_s)
    np.testing.assert_allclose(two.probability, once.probability, rtol=1e-9, atol=1e-15)
    assert np.all(two.probability <= after_a + 1e-15)


def test_a_longer_wait_leaves_less_searched() -> None:
    layer_short = SearchedLayer(FRAME, np.full(FRAME.shape, 0.8))
    layer_long = SearchedLayer(FRAME, np.full(FRAME.shape, 0.8))
    layer_short.decay(1.0, 4.0)
    layer_long.decay(8.0, 4.0)
    assert layer_long.probability[0, 0] == pytest.approx(0.2)  # two half-lives: 0.8 / 4
    assert layer_short.probability[0, 0] == pytest.approx(0.8 * 2 ** -0.25)
