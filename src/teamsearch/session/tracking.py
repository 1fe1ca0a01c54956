"""The people a search has seen, which of them is the person sought, and what a second look
at one of them is worth (issue 16, item 1).

A detector that reports every person in view with an identity score (how much they look like
the person sought) feeds an :class:`IdentityTracker`: the session's tracks
(:class:`~teamsearch.belief.tracks.TrackSet`), kept beside the grid belief over a target not
yet seen. **Found means confirmed**: the find is the first track confirmed at
``confirm_probability`` (its posterior, and the posterior its own evidence gives,
:meth:`~teamsearch.belief.tracks.TrackSet.confirmed`), or, with ``confirm_score`` set, the
first report scoring at least that (the *detector-triggered* baseline: what a plain system
that trusts its detector above a threshold does).

**Verifying vs exploring**, in the planner's currency: a track's value is the expected
reduction of the binary entropy of its posterior from one more scored look,
:meth:`IdentityTracker.verification_gain_bits` (the score drawn from the mixture the posterior
gives), times the cells of one field of view (``view_cells``), so resolving a whole bit of "is
this the one?" is worth as much as a fresh view of unknown space. :meth:`IdentityTracker.augment`
spreads that value over the cells within ``verify_radius_m`` of the track and counts them as
still to search, so the planner's frontier goals include the track and its information gain
weighs it against exploring on. Tracks ruled out or confirmed carry (almost) no value; tracks
not seen for ``forget_after_s`` are left alone (the person has walked on).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from teamsearch.belief.tracks import ScoreModel, Track, TrackSet
from teamsearch.planning.types import PlanningView

__all__ = ["IdentityTracker", "binary_entropy_bits"]

_SCORES = np.linspace(0.0, 1.0, 201)
"""Quadrature points of the expected entropy reduction."""
MIN_GAIN_BITS = 0.02
"""A track whose verification is worth less than this is left out of the planner's view."""


def binary_entropy_bits(p: NDArray[np.float64] | float) -> NDArray[np.float64]:
    """``h(p) = −p log2 p − (1 − p) log2 (1 − p)``, 0 at 0 and 1.

    >>> float(binary_entropy_bits(0.5))
    1.0
    """
    q = np.clip(np.asarray(p, dtype=np.float64), 1e-300, 1.0 - 1e-16)
    h = -(q * np.log2(q) + (1.0 - q) * np.log2(1.0 - q))
    return np.asarray(np.where((q <= 1e-300) | (q >= 1.0 - 1e-16), 0.0, h))


class IdentityTracker:
    """Scored reports → tracks → the confirmed find, and the tracks' value to the planner.

    Args:
        target, look_alike: score models of the person sought and of everybody else.
        people: how many people there are, target included (None: unknown).
        confirm_probability: the posterior a track needs to be the find (> 0.5).
        confirm_score: None, or the detector-triggered baseline's threshold: the first
            report scoring at least this is the find.
        speed_sigma_mps: random-walk motion of a person (the association gate grows with it).
        verify_radius_m: the cells within this of a track carry its verification value.
        forget_after_s: tracks not seen for longer carry none.

    >>> tr = IdentityTracker(ScoreModel(0.8, 0.15), ScoreModel(0.5, 0.15), people=11)
    >>> tr.observe(0.0, [(1.0, 1.0, 0.9)], sigma_m=0.3)
    [0]
    >>> round(tr.verification_gain_bits(tr.tracks.tracks[0]), 2) > 0.3, tr.confirmed is None
    (True, True)
    """

    def __init__(self, target: ScoreModel, look_alike: ScoreModel, *,
                 people: int | None = None, confirm_probability: float = 0.998,
                 confirm_score: float | None = None, speed_sigma_mps: float = 0.0,
                 verify_radius_m: float = 1.0, forget_after_s: float = 60.0) -> None:
        if not 0.5 < confirm_probability <= 1.0:
            raise ValueError(f"confirm_probability must lie in (0.5, 1], got "
                             f"{confirm_probability}")
        if confirm_score is not None and not 0.0 <= confirm_score <= 1.0:
            raise ValueError(f"confirm_score must lie in [0, 1], got {confirm_score}")
        self.tracks = TrackSet(target, look_alike, people=people,
                               speed_sigma_mps=speed_sigma_mps)
        self.confirm_probability = confirm_probability
        self.confirm_score = confirm_score
        self.verify_radius_m = verify_radius_m
        self.forget_after_s = forget_after_s
        self.confirmed: Track | None = None
        self.confirmed_s: float | None = None
        self.now_s = 0.0
        lt = np.array([target.log_likelihood(float(s)) for s in _SCORES])
        ll = np.array([look_alike.log_likelihood(float(s)) for s in _SCORES])
        self._pt, self._pl = np.exp(lt), np.exp(ll)
        self._llr = lt - ll
        self._ds = float(_SCORES[1] - _SCORES[0])

    def observe(self, t_s: float, reports: Sequence[tuple[float, float, float | None]], *,
                sigma_m: float) -> list[int]:
        """One robot's look: reports ``(x, y, score or None)``; a score outside [0, 1] is a
        ValueError and changes nothing. Returns each report's track id."""
        ids = self.tracks.observe(t_s, reports, sigma_m=sigma_m)
        self.now_s = max(self.now_s, t_s)
        if self.confirmed is None:
            if self.confirm_score is not None:
                hits = [i for i, (_, _, s) in zip(ids, reports)
                        if s is not None and s >= self.confirm_score]
                if hits:
                    self.confirmed = self.tracks.tracks[hits[0]]
            else:
                self.confirmed = self.tracks.confirmed(self.confirm_probability)
            if self.confirmed is not None:
                self.confirmed_s = t_s
        return ids

    def verification_gain_bits(self, track: Track) -> float:
        """``h(p) − E_s[h(p'(s))]``: the expected entropy reduction of the track's posterior
        ``p`` from one more scored look (``s`` from ``p·target + (1 − p)·look-alike``)."""
        p = track.posterior
        if not 0.0 < p < 1.0:
            return 0.0
        mix = p * self._pt + (1.0 - p) * self._pl
        logit = math.log(p) - math.log1p(-p) + self._llr
        post = 1.0 / (1.0 + np.exp(-np.clip(logit, -700, 700)))
        after = float(np.sum(mix * binary_entropy_bits(post)) * self._ds)
        return max(0.0, float(binary_entropy_bits(p)) - after)

    def worth_verifying(self) -> list[tuple[Track, float]]:
        """The tracks still worth a look, each with its gain in bits (none once confirmed)."""
        if self.confirmed is not None:
            return []
        out = []
        for t in self.tracks.tracks:
            if self.now_s - t.last_seen_s > self.forget_after_s:
                continue
            gain = self.verification_gain_bits(t)
            if gain >= MIN_GAIN_BITS:
                out.append((t, gain))
        return out

    def augment(self, view: PlanningView, view_cells: float) -> PlanningView:
        """``view`` with each track worth verifying as value ``gain · view_cells`` spread over
        its free cells within ``verify_radius_m``, those cells counted as still to search."""
        todo = self.worth_verifying()
        if not todo:
            return view
        frame = view.frame
        value = np.array(view.entropy_bits, dtype=np.float64)
        unsearched = np.array(view.unsearched_mask, dtype=bool)
        free = ~view.known.occupied_mask
        r = max(1, math.ceil(self.verify_radius_m / frame.resolution_m))
        changed = False
        for track, gain in todo:
            cell = frame.cell_of_point(track.x_m, track.y_m)
            if cell is None:
                continue
            r0, c0 = cell
            rows = slice(max(0, r0 - r), min(frame.rows, r0 + r + 1))
            cols = slice(max(0, c0 - r), min(frame.cols, c0 + r + 1))
            rr, cc = np.mgrid[rows, cols]
            near = ((rr - r0) ** 2 + (cc - c0) ** 2 <= r * r) & free[rows, cols]
            n = int(near.sum())
            if n == 0:
                continue
            block = value[rows, cols]
            block[near] = np.maximum(block[near], gain * view_cells / n)
            unsearched[rows, cols] |= near
            changed = True
        if not changed:
            return view
        return PlanningView(frame, view.known, value, view.target_probability,
                            unsearched=unsearched)
