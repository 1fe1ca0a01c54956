"""Tracks of the people a team has seen, each with the posterior that it is the person sought.

A detector that reports every person in view with an identity score ``s ∈ [0, 1]`` (how much
the person looks like the one sought) cannot be trusted on one report: a look-alike sometimes
scores high and the target sometimes low. The team therefore keeps a *track* per person seen
(its position, filtered over the reports) and weighs the hypotheses

    H_i: track i is the target (every other track a look-alike),   H_0: the target is unseen,

with weights ``w_0 + Σ_i w_i = 1``. A report of score ``s`` on track ``i`` multiplies ``w_i`` by
the likelihood ratio ``L(s) = p_target(s) / p_look-alike(s)`` (both truncated Gaussians on
[0, 1], :class:`ScoreModel`), then the weights are renormalised: under every other hypothesis
the report is a look-alike's, so their common factor cancels. A report without a score is
uninformative (``L = 1``). A new track takes the share ``ρ`` of the unseen mass, the prior that
a person seen for the first time is the target: ``ρ = 1 / people`` when the number of people is
known, else ``new_track_prior`` (not ``1 / (people not yet tracked)``: a person who walked out
of view and back may get a second track, so the tracks do not count the people).

**Confirmation** needs the track's own evidence: its posterior has reached
``confirm_probability`` p AND so has ``ρΛ / (ρΛ + 1 − ρ)``, the posterior its own likelihood
ratio ``Λ = Π L`` gives from its prior against "not this one". A track is never confirmed
merely because the others were ruled out (with duplicate tracks, elimination would name
whoever is left).

Association (one frame at a time): the frame's reports are assigned to the tracks within
``gate_sigmas`` standard deviations of their predicted positions (the position variance plus
the report's), at most one report per track, so that the summed squared distances (in those
standard deviations) are least; a report left without a track starts a new one. A track's
position is a Kalman filter with a random-walk motion of ``speed_sigma_mps`` per √s.

>>> tracks = TrackSet(ScoreModel(0.8, 0.15), ScoreModel(0.5, 0.15), people=11)
>>> tracks.observe(0.0, [(1.0, 1.0, 0.85), (5.0, 5.0, 0.45)], sigma_m=0.3)
[0, 1]
>>> [round(t.posterior, 3) for t in tracks.tracks], round(tracks.unseen_probability, 3)
([0.633, 0.003], 0.364)
>>> _ = tracks.observe(1.0, [(1.1, 1.0, 0.9)], sigma_m=0.3)   # a second look sharpens it
>>> round(tracks.best().posterior, 3)
0.982
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.special import ndtr

__all__ = ["ScoreModel", "Track", "TrackSet"]


@dataclass(frozen=True)
class ScoreModel:
    """The identity scores a detector gives one kind of person: a Gaussian of ``mean`` and
    ``sigma`` truncated to [0, 1].

    >>> round(ScoreModel(0.8, 0.15).log_likelihood(0.8), 3)
    1.074
    """

    mean: float
    sigma: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mean) and 0.0 <= self.mean <= 1.0):
            raise ValueError(f"score mean must lie in [0, 1], got {self.mean}")
        if not (math.isfinite(self.sigma) and self.sigma > 0.0):
            raise ValueError(f"score sigma must be finite and > 0, got {self.sigma}")

    @cached_property
    def _log_norm(self) -> float:
        """``log(σ·√(2π)·(Φ((1 − μ)/σ) − Φ(−μ/σ)))``: the truncated density's normaliser."""
        mass = float(ndtr((1.0 - self.mean) / self.sigma) - ndtr(-self.mean / self.sigma))
        return math.log(self.sigma * math.sqrt(2.0 * math.pi) * mass)

    def log_likelihood(self, score: float) -> float:
        """``log p(score)`` under this model (scores outside [0, 1] have density 0)."""
        if not 0.0 <= score <= 1.0:
            return -math.inf
        z = (score - self.mean) / self.sigma
        return -0.5 * z * z - self._log_norm


@dataclass(frozen=True)
class Track:
    """One person the team has seen.

    Attributes:
        track_id: its number (in order of creation).
        x_m, y_m: filtered position, metres.
        variance_m2: variance of each coordinate of the position, m².
        posterior: the probability that this person is the target.
        looks: how many reports it has had.
        scored_looks: how many of them carried a score.
        last_seen_s: time of its latest report, seconds.
        prior: ``ρ``, its prior of being the target when it was created.
        log_bayes_factor: ``log Λ``, the sum of its reports' log likelihood ratios.
    """

    track_id: int
    x_m: float
    y_m: float
    variance_m2: float
    posterior: float
    looks: int
    scored_looks: int
    last_seen_s: float
    prior: float = 0.5
    log_bayes_factor: float = 0.0

    def own_posterior(self) -> float:
        """``ρΛ / (ρΛ + 1 − ρ)``: the posterior from its own evidence alone."""
        if self.prior >= 1.0:
            return 1.0
        log_odds = math.log(self.prior) - math.log1p(-self.prior) + self.log_bayes_factor
        return 1.0 / (1.0 + math.exp(-log_odds)) if log_odds > -700 else 0.0


class TrackSet:
    """The people seen and the posterior of each being the target (module docstring).

    Args:
        target: score model of the person sought.
        look_alike: score model of everybody else.
        people: how many people there are, target included (None: unknown).
        new_track_prior: ``ρ`` when ``people`` is None, in (0, 1).
        gate_sigmas: association gate, standard deviations (> 0).
        speed_sigma_mps: random-walk motion of a person, m/s per √s (≥ 0).
    """

    def __init__(self, target: ScoreModel, look_alike: ScoreModel, *, people: int | None = None,
                 new_track_prior: float = 0.5, gate_sigmas: float = 3.0,
                 speed_sigma_mps: float = 0.0) -> None:
        if people is not None and people < 1:
            raise ValueError(f"people must be >= 1, got {people}")
        if not 0.0 < new_track_prior < 1.0:
            raise ValueError(f"new_track_prior must lie in (0, 1), got {new_track_prior}")
        if not (math.isfinite(gate_sigmas) and gate_sigmas > 0):
            raise ValueError(f"gate_sigmas must be finite and > 0, got {gate_sigmas}")
        if not (math.isfinite(speed_sigma_mps) and speed_sigma_mps >= 0):
            raise ValueError(f"speed_sigma_mps must be finite and >= 0, got {speed_sigma_mps}")
        self.target = target
        self.look_alike = look_alike
        self.people = people
        self.new_track_prior = new_track_prior
        self.gate_sigmas = gate_sigmas
        self.speed_sigma_mps = speed_sigma_mps
        self._tracks: list[Track] = []
        self._log_w: list[float] = []  # log weight of H_i per track, unnormalised
        self._log_w0 = 0.0             # log weight of H_0

    # ------------------------------------------------------------------ views
    @property
    def tracks(self) -> tuple[Track, ...]:
        """Every track, oldest first, with its current posterior."""
        post = self._posteriors()
        return tuple(replace(t, posterior=p) for t, p in zip(self._tracks, post[1:]))

    @property
    def unseen_probability(self) -> float:
        """``P(H_0)``: the target is none of the tracks."""
        return self._posteriors()[0]

    def best(self) -> Track | None:
        """The track most likely to be the target (None before the first report)."""
        if not self._tracks:
            return None
        post = self._posteriors()  # one Track built, not all of them (the first on a tie)
        i = max(range(len(self._tracks)), key=lambda k: post[k + 1])
        return replace(self._tracks[i], posterior=post[i + 1])

    def confirmed(self, confirm_probability: float) -> Track | None:
        """The track whose posterior and own posterior have both reached
        ``confirm_probability`` (> 0.5: at most one; module docstring), else None."""
        best = self.best()
        if best is None or best.posterior < confirm_probability:
            return None
        return best if best.own_posterior() >= confirm_probability else None

    def _posteriors(self) -> list[float]:
        logs = [self._log_w0, *self._log_w]
        top = max(logs)
        w = [math.exp(v - top) for v in logs]
        total = sum(w)
        return [v / total for v in w]

    # ------------------------------------------------------------------ updates
    def log_likelihood_ratio(self, score: float | None) -> float:
        """``log L(s) = log p_target(s) − log p_look-alike(s)``; 0 without a score."""
        if score is None:
            return 0.0
        if not (math.isfinite(score) and 0.0 <= score <= 1.0):
            raise ValueError(f"score must lie in [0, 1], got {score}")
        return self.target.log_likelihood(score) - self.look_alike.log_likelihood(score)

    def observe(self, t_s: float, reports: Sequence[tuple[float, float, float | None]], *,
                sigma_m: float) -> list[int]:
        """Fold in one frame's reports ``(x, y, score or None)`` (position noise ``sigma_m``);
        returns the track id each report went to."""
        if not (math.isfinite(sigma_m) and sigma_m > 0):
            raise ValueError(f"sigma_m must be finite and > 0, got {sigma_m}")
        for x, y, score in reports:
            if not (math.isfinite(x) and math.isfinite(y)):
                raise ValueError(f"report position ({x}, {y}) is not finite")
            self.log_likelihood_ratio(score)  # validates before anything changes
        r2 = sigma_m * sigma_m
        match = self._associate(t_s, reports, r2)
        out: list[int] = []
        for j, (x, y, score) in enumerate(reports):
            best = match.get(j)
            llr = self.log_likelihood_ratio(score)
            scored = int(score is not None)
            if best is None:
                self._new_track(t_s, x, y, r2, llr, scored)
                best = len(self._tracks) - 1
            else:
                t = self._tracks[best]
                var = self._predicted_variance(t, t_s)
                k = var / (var + r2)  # Kalman gain, both coordinates
                self._tracks[best] = replace(
                    t, x_m=t.x_m + k * (x - t.x_m), y_m=t.y_m + k * (y - t.y_m),
                    variance_m2=(1.0 - k) * var, looks=t.looks + 1,
                    scored_looks=t.scored_looks + scored, last_seen_s=t_s,
                    log_bayes_factor=t.log_bayes_factor + llr)
                self._log_w[best] += llr
            out.append(self._tracks[best].track_id)
        return out

    def _associate(self, t_s: float, reports: Sequence[tuple[float, float, float | None]],
                   r2: float) -> dict[int, int]:
        """Report index → track index: the assignment of the frame's reports to the tracks
        within their gates that minimises the summed squared Mahalanobis distance (at most
        one report per track). Nearest-first in report order would let the first of two
        people passing each other take the other's track, and with it their scores."""
        n_r, n_t = len(reports), len(self._tracks)
        if n_r == 0 or n_t == 0:
            return {}
        d2 = np.full((n_r, n_t), np.inf)
        for i, t in enumerate(self._tracks):
            var = self._predicted_variance(t, t_s)
            for j, (x, y, _) in enumerate(reports):
                d2[j, i] = ((x - t.x_m) ** 2 + (y - t.y_m) ** 2) / (var + r2)
        gate = self.gate_sigmas ** 2
        inside = d2 <= gate
        if not inside.any():
            return {}
        # outside the gate costs more than any set of gated pairs: those are left unmatched
        cost = np.where(inside, d2, gate * (n_r + 1) + 1.0)
        rows, cols = linear_sum_assignment(cost)
        return {int(j): int(i) for j, i in zip(rows, cols) if inside[j, i]}

    def _predicted_variance(self, track: Track, t_s: float) -> float:
        """The track's position variance at ``t_s``: its filtered variance plus the random
        walk since it was last seen, m²."""
        return track.variance_m2 + self.speed_sigma_mps ** 2 * max(0.0, t_s - track.last_seen_s)

    def _new_track(self, t_s: float, x: float, y: float, variance_m2: float, llr: float,
                   scored: int) -> None:
        rho = self.new_track_prior if self.people is None else 1.0 / self.people
        # w_new = ρ·w_0, w_0 ← (1 − ρ)·w_0, in logs (ρ = 1: nobody else to be)
        log_new = self._log_w0 + math.log(rho)
        self._log_w0 = -math.inf if rho >= 1.0 else self._log_w0 + math.log1p(-rho)
        self._tracks.append(Track(len(self._tracks), x, y, variance_m2, 0.0, 1, scored, t_s,
                                  rho, llr))
        self._log_w.append(log_new + llr)
