"""A specific person among look-alikes in the simulator (issue 16, item 1).

The simulated detector reports every person in a robot's view — each look-alike of the crowd
(:class:`~teamsearch.sim.people.Walkers`) at its position plus the detector's Gaussian noise,
the target where the robot's detector saw it — with an identity score drawn from that person's
model (a Gaussian truncated to [0, 1]): a look-alike sometimes scores high, the target sometimes
low. The session keeps the tracks of the people seen
(:class:`~teamsearch.session.tracking.IdentityTracker`, on ``session.identity``, which also
gives the planner their verification value); the episode's find is the confirmed track (at
``search.confirm_probability``, or the first report scoring ``search.confirm_score`` for the
detector-triggered baseline), and a *wrong confirmation* when that track is a look-alike's (the
simulator knows whose reports each track got).

The grid belief over a target not yet seen is corrected only by looks in which nobody was
reported (a view with a person in it says nothing about whether the target is elsewhere in it
until the tracks have decided who that person is).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from teamsearch.belief.tracks import ScoreModel, Track
from teamsearch.sensing import Observation
from teamsearch.session.tracking import IdentityTracker
from teamsearch.sim.people import Walkers
from teamsearch.sim.specs import ScenarioSpec

__all__ = ["IdentitySearch", "draw_score"]

TARGET = -1
"""The identity of the target's reports (look-alikes are 0..N-1)."""
NOBODY = -2
"""The identity of a false alarm's report."""
DEFAULT_SIGMA_M = 0.3


def draw_score(model: ScoreModel, rng: np.random.Generator) -> float:
    """One score from the truncated Gaussian (by rejection)."""
    while True:
        s = float(rng.normal(model.mean, model.sigma))
        if 0.0 <= s <= 1.0:
            return s


class IdentitySearch:
    """The crowd, the scored reports and the tracks of one episode.

    Args:
        spec: the scenario (its ``crowd``, ``target.score_*`` and ``search.confirm_probability``).
        free: the true map's free cells.
        region: where people are placed and walk to (the reachable region).
        rng: the generator of the crowd's placement and motion and of every score.
    """

    def __init__(self, spec: ScenarioSpec, free: NDArray[np.bool_], region: NDArray[np.bool_],
                 rng: np.random.Generator) -> None:
        crowd, target = spec.crowd, spec.target
        self._frame = spec.true_map.frame
        cells = np.argwhere(region & free)
        if crowd.count and len(cells) == 0:
            raise ValueError("the crowd has no free cell to stand on")
        pick = rng.choice(len(cells), size=crowd.count, replace=len(cells) < crowd.count) \
            if crowd.count else np.zeros(0, dtype=np.int64)
        self.people = Walkers(free, self._frame, self._frame.cell_to_world(cells[pick]),
                              crowd.motion, crowd.speed_mps, rng, region=region & free)
        look_alike = ScoreModel(crowd.look_alike_mean, crowd.look_alike_sigma)
        self.target_model = (ScoreModel(target.score_mean, target.score_sigma)
                             if target.score_mean is not None else look_alike)
        self.look_alike_model = look_alike
        self.tracker = IdentityTracker(
            self.target_model, look_alike, people=crowd.count + 1,
            confirm_probability=spec.search.confirm_probability,
            confirm_score=spec.search.confirm_score,
            speed_sigma_mps=max(crowd.speed_mps, target.speed_mps, 0.05))
        self.tracks = self.tracker.tracks
        self._reports_of: dict[int, dict[int, int]] = {}  # track → person → reports
        self._rng = rng
        self._scratch = np.zeros(self._frame.size, dtype=np.bool_)

    @property
    def confirmed(self) -> Track | None:
        """The confirmed track (None before the find)."""
        return self.tracker.confirmed

    @property
    def confirmed_s(self) -> float | None:
        """When it was confirmed, s."""
        return self.tracker.confirmed_s

    def person_of(self, track_id: int) -> int:
        """Whose reports most of the track's are (:data:`TARGET`, a look-alike's index, or
        :data:`NOBODY` for false alarms; the earliest on a tie)."""
        counts = self._reports_of[track_id]
        return max(counts, key=lambda person: counts[person])

    @property
    def wrong_confirmation(self) -> bool | None:
        """The confirmed track is not the target's (None before a confirmation)."""
        if self.confirmed is None:
            return None
        return self.person_of(self.confirmed.track_id) != TARGET

    @property
    def verification_looks(self) -> int:
        """Scored reports on tracks after their first one (second and later looks)."""
        return sum(max(0, t.scored_looks - 1) for t in self.tracks.tracks)

    def step(self, dt_s: float, robots_xy: NDArray[np.float64]) -> None:
        """Move the crowd."""
        self.people.step(dt_s, robots_xy)

    def sense(self, t_s: float, observations: list[Observation], saw_target: list[bool]
              ) -> list[Observation]:
        """Report every person in each robot's view to the tracks (``saw_target``: that
        robot's detector truly fired on the target); returns the looks for the grid belief."""
        cols = self._frame.cols
        xy = self.people.xy
        flat_people = None
        if len(xy):
            cells, inside = self._frame.world_to_cell_masked(xy)
            flat_people = np.where(inside, cells[:, 0] * cols + cells[:, 1], -1)
        looks: list[Observation] = []
        for obs, target_seen in zip(observations, saw_target):
            reports: list[tuple[float, float, float | None]] = []
            who: list[int] = []
            sigma = obs.spec.detection_sigma_m or DEFAULT_SIGMA_M
            if flat_people is not None and len(obs.cells):
                view = obs.cells[:, 0] * cols + obs.cells[:, 1]
                self._scratch[view] = True  # a lookup grid, not np.isin's sort
                hits = np.flatnonzero(self._scratch[flat_people] & (flat_people >= 0))
                self._scratch[view] = False
                for k in hits:
                    noise = self._rng.standard_normal(2) * sigma
                    reports.append((float(xy[k, 0] + noise[0]), float(xy[k, 1] + noise[1]),
                                    draw_score(self.look_alike_model, self._rng)))
                    who.append(int(k))
            if obs.detected and obs.detection_xy is not None:
                # the target, or a false alarm: to the team both are a person with a score
                model = self.target_model if target_seen else self.look_alike_model
                reports.append((*obs.detection_xy, draw_score(model, self._rng)))
                who.append(TARGET if target_seen else NOBODY)
            if reports:
                for track_id, person in zip(self.tracker.observe(t_s, reports, sigma_m=sigma),
                                            who):
                    counts = self._reports_of.setdefault(track_id, {})
                    counts[person] = counts.get(person, 0) + 1
            else:
                looks.append(obs)
        return looks
