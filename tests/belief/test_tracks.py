"""Tracks of people with the posterior that each is the person sought (issue 16, item 1)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import norm

from teamsearch.belief.tracks import ScoreModel, TrackSet

TARGET = ScoreModel(0.8, 0.15)
LOOK_ALIKE = ScoreModel(0.5, 0.15)


def _truncated_pdf(s: float, model: ScoreModel) -> float:
    """The truncated Gaussian density written out: φ((s − μ)/σ) / σ / (Φ((1 − μ)/σ) − Φ(−μ/σ))."""
    mass = norm.cdf((1 - model.mean) / model.sigma) - norm.cdf(-model.mean / model.sigma)
    return float(norm.pdf((s - model.mean) / model.sigma) / model.sigma / mass)


def _draw(rng: np.random.Generator, model: ScoreModel) -> float:
    while True:
        s = rng.normal(model.mean, model.sigma)
        if 0.0 <= s <= 1.0:
            return float(s)


reports = st.lists(
    st.lists(st.tuples(st.floats(0.0, 6.0), st.floats(0.0, 6.0),
                       st.one_of(st.none(), st.floats(0.0, 1.0))), max_size=4),
    max_size=25)


@settings(max_examples=80, deadline=None)
@given(frames=reports, people=st.one_of(st.none(), st.integers(1, 30)))
def test_posteriors_stay_in_unit_interval_and_sum_with_the_unseen_mass_to_one(
        frames: list[list[tuple[float, float, float | None]]], people: int | None) -> None:
    tracks = TrackSet(TARGET, LOOK_ALIKE, people=people, speed_sigma_mps=0.3)
    for i, frame in enumerate(frames):
        ids = tracks.observe(float(i), frame, sigma_m=0.3)
        assert len(ids) == len(frame) and len(set(ids)) == len(ids)  # one report per track
        post = [t.posterior for t in tracks.tracks]
        assert all(0.0 <= p <= 1.0 for p in post)
        assert 0.0 <= tracks.unseen_probability <= 1.0
        assert sum(post) + tracks.unseen_probability == pytest.approx(1.0, abs=1e-9)


def test_the_posterior_is_bayes_rule_over_the_hypotheses() -> None:
    """Two people of 11, three reports: the weights written out by hand."""
    tracks = TrackSet(TARGET, LOOK_ALIKE, people=11)
    tracks.observe(0.0, [(1.0, 1.0, 0.85), (5.0, 5.0, 0.45)], sigma_m=0.3)
    tracks.observe(1.0, [(1.1, 1.0, 0.9)], sigma_m=0.3)
    ratio = [_truncated_pdf(s, TARGET) / _truncated_pdf(s, LOOK_ALIKE) for s in (0.85, 0.45, 0.9)]
    w1 = (1 / 11) * ratio[0] * ratio[2]          # each new person: prior 1 / 11 of the mass
    w2 = (10 / 11) * (1 / 11) * ratio[1]         #   still unseen
    w0 = (10 / 11) ** 2
    total = w0 + w1 + w2
    got = [t.posterior for t in tracks.tracks]
    assert got == pytest.approx([w1 / total, w2 / total], rel=1e-9)
    assert tracks.unseen_probability == pytest.approx(w0 / total, rel=1e-9)
    assert [t.looks for t in tracks.tracks] == [2, 1]


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), looks=st.integers(1, 200))
def test_a_look_alike_with_the_targets_score_model_cannot_be_told_apart(seed: int, looks: int
                                                                        ) -> None:
    """When look-alikes score like the target, scores carry no information: the posterior of
    the one person seen stays its prior, 1 / people, however many looks."""
    rng = np.random.default_rng(seed)
    tracks = TrackSet(TARGET, TARGET, people=11)
    for i in range(looks):
        tracks.observe(float(i), [(2.0, 2.0, _draw(rng, TARGET))], sigma_m=0.3)
    assert len(tracks.tracks) == 1
    assert tracks.tracks[0].posterior == pytest.approx(1 / 11, abs=1e-9)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_a_look_alike_with_a_far_lower_mean_is_never_confirmed(seed: int) -> None:
    """A person scoring like a look-alike of mean 0.2 (the target's is 0.8), looked at 300
    times, never reaches confirm_probability 0.99, and its posterior ends near 0."""
    rng = np.random.default_rng(seed)
    low = ScoreModel(0.2, 0.15)
    tracks = TrackSet(TARGET, LOOK_ALIKE, people=11)
    for i in range(300):
        tracks.observe(float(i), [(2.0, 2.0, _draw(rng, low))], sigma_m=0.3)
        assert tracks.confirmed(0.99) is None
    assert tracks.tracks[0].posterior < 1e-6


def test_the_target_is_confirmed_among_look_alikes() -> None:
    """Ten look-alikes (mean 0.5) and the target (0.8), σ 0.15, each seen ten times: the
    target, and only it, is confirmed."""
    rng = np.random.default_rng(4)
    people = [(float(x), 0.0) for x in range(0, 22, 2)]  # 11 people 2 m apart, target last
    tracks = TrackSet(TARGET, LOOK_ALIKE, people=11)
    for i in range(10):
        frame = [(x, y, _draw(rng, TARGET if k == 10 else LOOK_ALIKE))
                 for k, (x, y) in enumerate(people)]
        tracks.observe(float(i), frame, sigma_m=0.3)
    confirmed = tracks.confirmed(0.99)
    assert confirmed is not None and (confirmed.x_m, confirmed.y_m) == pytest.approx((20.0, 0.0),
                                                                                    abs=0.3)


def test_reports_without_a_score_track_positions_but_change_no_posterior() -> None:
    tracks = TrackSet(TARGET, LOOK_ALIKE, new_track_prior=0.25, speed_sigma_mps=0.5)
    tracks.observe(0.0, [(1.0, 1.0, None)], sigma_m=0.3)
    for i in range(1, 6):  # walks 0.3 m per second to the east
        tracks.observe(float(i), [(1.0 + 0.3 * i, 1.0, None)], sigma_m=0.3)
    (track,) = tracks.tracks
    assert track.posterior == pytest.approx(0.25)
    assert track.looks == 6 and track.scored_looks == 0
    assert math.dist((track.x_m, track.y_m), (2.5, 1.0)) < 0.3


@pytest.mark.parametrize("score", [-0.1, 1.5, float("nan")])
def test_a_score_outside_the_unit_interval_is_refused_and_changes_nothing(score: float) -> None:
    tracks = TrackSet(TARGET, LOOK_ALIKE, people=3)
    tracks.observe(0.0, [(1.0, 1.0, 0.7)], sigma_m=0.3)
    before = tracks.tracks
    with pytest.raises(ValueError, match="score must lie in"):
        tracks.observe(1.0, [(1.0, 1.0, 0.8), (4.0, 4.0, score)], sigma_m=0.3)
    assert tracks.tracks == before


def test_no_track_is_confirmed_by_eliminating_the_others() -> None:
    """Ten people, nine ruled out by many low scores, the unseen mass spent on new tracks: the
    tenth's posterior nears 1, yet its one middling look is no evidence of its own."""
    tracks = TrackSet(TARGET, LOOK_ALIKE, new_track_prior=0.5)
    others = [(3.0 * k, 5.0) for k in range(1, 10)]
    tracks.observe(0.0, [(0.0, 0.0, 0.6)], sigma_m=0.3)
    for i in range(20):
        tracks.observe(float(i), [(x, y, 0.2) for x, y in others], sigma_m=0.3)
    first = tracks.tracks[0]
    assert first.posterior > 0.99
    assert tracks.confirmed(0.99) is None
    for i in range(20, 30):  # looked at again, scoring like the target: now confirmed
        tracks.observe(float(i), [(0.0, 0.0, 0.85)], sigma_m=0.3)
    confirmed = tracks.confirmed(0.99)
    assert confirmed is not None and confirmed.track_id == first.track_id


def test_a_frame_is_assigned_as_a_whole_not_nearest_first() -> None:
    """Two people 1 m apart, tracked; in the next frame the first report (0.45 m from the
    west track, 0.55 m from the east one) comes before the west person's own report (0.2 m
    west of it). Nearest-first, the first report would take the west track and the west
    person's report, 1.2 m from the east track, would start a third; the frame's best
    assignment gives each report the track it belongs to."""
    tracks = TrackSet(TARGET, LOOK_ALIKE, people=2)
    assert tracks.observe(0.0, [(0.0, 0.0, 0.9), (1.0, 0.0, 0.3)], sigma_m=0.3) == [0, 1]
    ids = tracks.observe(0.1, [(0.45, 0.0, 0.3), (-0.2, 0.0, 0.9)], sigma_m=0.3)
    assert ids == [1, 0]
    assert len(tracks.tracks) == 2
    west = tracks.tracks[0]
    assert west.looks == 2 and west.x_m < 0.0


@settings(max_examples=60, deadline=None)
@given(people=st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=1, max_size=6,
                       unique=True),
       order=st.randoms(use_true_random=False))
def test_the_assignment_does_not_depend_on_the_order_of_the_reports(people, order) -> None:
    """Reports of tracked people, shuffled: every report goes to the same track whatever its
    place in the frame (the least-cost assignment is one set of pairs)."""
    far = [p for i, p in enumerate(people)
           if all(math.dist(p, q) > 0.05 for q in people[:i])]
    a, b = TrackSet(TARGET, LOOK_ALIKE), TrackSet(TARGET, LOOK_ALIKE)
    first = [(x, y, 0.5) for x, y in far]
    a.observe(0.0, first, sigma_m=0.3)
    b.observe(0.0, first, sigma_m=0.3)
    nxt = [(x + 0.1, y - 0.05, 0.7) for x, y in far]
    perm = list(range(len(nxt)))
    order.shuffle(perm)
    ids_a = a.observe(1.0, nxt, sigma_m=0.3)
    ids_b = b.observe(1.0, [nxt[k] for k in perm], sigma_m=0.3)
    assert [ids_b[perm.index(k)] for k in range(len(nxt))] == ids_a
