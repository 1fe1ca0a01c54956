"""What the search nodes report about the target: ``target_estimate`` and the ``found`` event,
the same in the server and the agents (:meth:`teamsearch.ros.core.SearchCore.reported`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Reported", "found_event"]


@dataclass(frozen=True)
class Reported:
    """What a node publishes on ``target_estimate`` and in its ``found`` event.

    Attributes:
        xy: the position, metres; covariance: ``(2, 2)``, m².
        probability: the belief's mass within ``found_radius_m``, or the track's posterior.
        found: the ``found`` event has fired (a confirmed track is found).
        track: the confirmed track's id (with ``identity``), else None.
    """

    xy: tuple[float, float]
    covariance: NDArray[np.float64]
    probability: float
    found: bool
    track: int | None


def found_event(rep: Reported, t_s: float) -> dict[str, object]:
    """The fields of the ``found`` event (``track``: the confirmed track, with ``identity``).

    >>> found_event(Reported((1.0, 2.0), np.eye(2), 0.97, True, 3), 5.0)
    {'event': 'found', 't_s': 5.0, 'xy': [1.0, 2.0], 'probability': 0.97, 'track': 3}
    """
    event: dict[str, object] = {"event": "found", "t_s": t_s,
                                "xy": [round(v, 3) for v in rep.xy],
                                "probability": round(rep.probability, 4)}
    if rep.track is not None:
        event["track"] = rep.track
    return event
