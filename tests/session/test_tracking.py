"""The session's tracks of scored people (session/tracking.py): confirmation, the
detector-triggered baseline and the value of a second look in the planner's view."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.belief.tracks import ScoreModel
from teamsearch.geometry.frame import Frame
from teamsearch.planning.types import PlanningView
from teamsearch.session.tracking import IdentityTracker, binary_entropy_bits

TARGET = ScoreModel(0.8, 0.15)
LOOK_ALIKE = ScoreModel(0.5, 0.15)


def _tracker(**kw: object) -> IdentityTracker:
    return IdentityTracker(TARGET, LOOK_ALIKE, people=11, **kw)  # type: ignore[arg-type]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=1, max_size=12))
def test_the_verification_gain_is_between_zero_and_the_tracks_entropy(scores: list[float]
                                                                      ) -> None:
    tr = _tracker()
    for k, s in enumerate(scores):
        tr.observe(float(k), [(1.0, 1.0, s)], sigma_m=0.3)
    track = tr.tracks.tracks[0]
    gain = tr.verification_gain_bits(track)
    assert 0.0 <= gain <= float(binary_entropy_bits(track.posterior)) + 1e-9


def test_an_uncertain_track_is_worth_more_than_a_ruled_out_one() -> None:
    tr = _tracker()
    tr.observe(0.0, [(1.0, 1.0, 0.8), (6.0, 6.0, 0.2)], sigma_m=0.3)
    for k in range(1, 6):
        tr.observe(float(k), [(6.0, 6.0, 0.2)], sigma_m=0.3)
    middling, ruled_out = tr.tracks.tracks
    assert tr.verification_gain_bits(middling) > 0.2
    assert tr.verification_gain_bits(ruled_out) < 0.01
    assert [t.track_id for t, _ in tr.worth_verifying()] == [middling.track_id]


def test_the_planners_view_gets_the_uncertain_track_as_a_place_to_search() -> None:
    frame = Frame(0.0, 0.0, 0.25, 40, 40)
    known = np.zeros(frame.shape, dtype=np.int8)
    view = PlanningView.from_arrays(frame, known)
    view = PlanningView(view.frame, view.known, view.entropy_bits,
                        unsearched=np.zeros(frame.shape, dtype=bool))
    tr = _tracker()
    tr.observe(0.0, [(5.0, 5.0, 0.8)], sigma_m=0.3)
    out = tr.augment(view, view_cells=256.0)
    cell = frame.point_to_cell(5.0, 5.0)
    assert out.unsearched_mask[cell] and not view.unsearched_mask[cell]
    gain = tr.verification_gain_bits(tr.tracks.tracks[0])
    assert out.entropy_bits.sum() == pytest.approx(gain * 256.0)
    far = frame.point_to_cell(1.0, 1.0)
    assert not out.unsearched_mask[far]
    for k in range(1, 20):  # looked at until confirmed: nothing left to verify
        tr.observe(float(k), [(5.0, 5.0, 0.9)], sigma_m=0.3)
    assert tr.confirmed is not None
    assert tr.augment(view, view_cells=256.0) is view


def test_confirmation_needs_the_probability_and_the_baseline_only_a_score() -> None:
    tr, trig = _tracker(), _tracker(confirm_score=0.8)
    for t in (tr, trig):
        t.observe(0.0, [(1.0, 1.0, 0.55), (4.0, 4.0, 0.83)], sigma_m=0.3)
    assert tr.confirmed is None
    assert trig.confirmed is not None and trig.confirmed.track_id == 1
    assert trig.confirmed_s == 0.0
    t = 1.0
    while tr.confirmed is None:  # good looks until the posterior reaches 0.998
        assert tr.tracks.tracks[1].posterior < 0.998
        tr.observe(t, [(4.0, 4.0, 0.85)], sigma_m=0.3)
        t += 1.0
    assert tr.confirmed.track_id == 1 and tr.confirmed_s == t - 1.0 >= 2.0
    assert tr.confirmed.posterior >= 0.998


@pytest.mark.parametrize("score", [-0.1, 1.2, float("nan")])
def test_a_score_outside_the_unit_interval_is_refused(score: float) -> None:
    tr = _tracker()
    with pytest.raises(ValueError, match="score must lie in"):
        tr.observe(0.0, [(1.0, 1.0, score)], sigma_m=0.3)
    assert tr.tracks.tracks == () and tr.confirmed is None


def test_bad_settings_are_refused() -> None:
    with pytest.raises(ValueError, match="confirm_probability"):
        _tracker(confirm_probability=0.5)
    with pytest.raises(ValueError, match="confirm_score"):
        _tracker(confirm_score=1.5)
