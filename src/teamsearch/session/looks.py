"""Which looks of a robot's detector the target belief may use as evidence.

A detector that runs on its own (a camera person detector at 10 Hz) tells the team about its
looks in one of two ways:

- **explicit looks**: every processed frame is reported, with the frame's time, as the list of
  detections in it; an EMPTY list means "looked, saw nothing" (negative information);
- **positives only**: a message only when something is seen. Silence then means either "looked
  and saw nothing" or "did not look" (the detector lags, dropped frames, a message in flight),
  and nothing in the messages tells the two apart. Reading every sensing step without a message
  as a look that saw nothing erases the belief of a target the detector is still seeing (with
  ``Pd = 1`` one such step rules the whole view out). So silence counts only for a detector
  with a configured rate ``f``: a look is assumed every ``1 / f`` seconds, and one counts as
  "saw nothing" once ``grace_periods / f`` seconds have passed after it with no message at all
  from that detector. Without a rate (the default) silence is no evidence: the belief changes
  only with the detections.

:class:`DetectorLooks` keeps that ledger per robot; :meth:`DetectorLooks.take` returns the looks
due at a sensing step, which the caller turns into
:class:`~teamsearch.sensing.Observation` objects at the robot's pose at each look
(:meth:`~teamsearch.session.SearchSession.integrate`'s ``looks``).

>>> ledger = DetectorLooks({"r1": 10.0, "r2": None})
>>> ledger.start("r1", 0.0); ledger.start("r2", 0.0)
>>> ledger.positive("r2", 0.05, (1.0, 2.0), received_s=0.06)
>>> [(look.t_s, look.detections_xy) for look in ledger.take("r2", 1.0)]
[(0.05, ((1.0, 2.0),))]
>>> [look.detections_xy for look in ledger.take("r1", 0.45)]   # looks at 0.1 and 0.2 s missed
[(), ()]
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

__all__ = ["DetectorLooks", "Look"]

MAX_INFERRED_LOOKS = 50
"""At most this many silent looks are inferred for one robot at one sensing step (after a long
pause of the caller the oldest are dropped: with ``Pd`` near 1 a few already decide)."""


@dataclass(frozen=True)
class Look:
    """One look of a robot's detector.

    Attributes:
        robot: whose detector looked.
        t_s: when (the frame's stamp for a reported look; the assumed time of an inferred
            one), seconds on the clock of the caller's messages.
        detections_xy: what it reported, world metres; empty: it looked and saw nothing.
        inferred: the look was not reported but inferred from the detector's rate.
    """

    robot: str
    t_s: float
    detections_xy: tuple[tuple[float, float], ...]
    inferred: bool = False


@dataclass
class _Ledger:
    rate_hz: float | None
    accounted_s: float | None = None  # looks up to this receipt time are accounted for
    pending: list[Look] = field(default_factory=list)


class DetectorLooks:
    """The looks of each robot's detector, reported or inferred from its rate.

    Args:
        rates_hz: robot name → the rate its detector looks at, Hz, for a detector that sends
            positives only (None: silence is no evidence).
        grace_periods: a silent look counts as "saw nothing" this many periods after it
            (> 0; covers the latency of a message in flight).
    """

    def __init__(self, rates_hz: Mapping[str, float | None], *, grace_periods: float = 2.0
                 ) -> None:
        for name, rate in rates_hz.items():
            if rate is not None and not (math.isfinite(rate) and rate > 0):
                raise ValueError(f"detector rate of {name!r} must be finite and > 0, got {rate}")
        if not (math.isfinite(grace_periods) and grace_periods > 0):
            raise ValueError(f"grace_periods must be finite and > 0, got {grace_periods}")
        self._ledgers = {name: _Ledger(rate) for name, rate in rates_hz.items()}
        self.grace_periods = grace_periods

    def start(self, robot: str, now_s: float) -> None:
        """The robot's detector is live from ``now_s`` (its robot joined): no look before it
        is inferred."""
        ledger = self._ledgers[robot]
        ledger.accounted_s = now_s if ledger.accounted_s is None else max(ledger.accounted_s,
                                                                          now_s)

    def stop(self, robot: str) -> None:
        """The robot is lost: nothing is inferred for it until :meth:`start` again."""
        ledger = self._ledgers[robot]
        ledger.accounted_s = None
        ledger.pending.clear()

    def positive(self, robot: str, t_s: float, xy: tuple[float, float], *, received_s: float
                 ) -> None:
        """A positives-only report: the detector saw the target at ``xy`` in its frame of
        ``t_s``; the message arrived at ``received_s`` (the caller's clock)."""
        self.explicit(robot, t_s, (xy,), received_s=received_s)

    def explicit(self, robot: str, t_s: float, detections_xy: tuple[tuple[float, float], ...],
                 *, received_s: float) -> None:
        """A reported look: the detections of the frame of ``t_s`` (empty: saw nothing)."""
        ledger = self._ledgers[robot]
        ledger.pending.append(Look(robot, t_s, tuple(detections_xy)))
        if ledger.accounted_s is not None:
            ledger.accounted_s = max(ledger.accounted_s, received_s)

    def take(self, robot: str, now_s: float) -> list[Look]:
        """The looks of the robot due at a sensing step at ``now_s``: every look reported
        since the last call, then, for a detector with a rate, the silent looks whose grace
        has passed (inferred, "saw nothing", stamped at their assumed times)."""
        ledger = self._ledgers[robot]
        looks, ledger.pending = ledger.pending, []
        rate = ledger.rate_hz
        if rate is None or ledger.accounted_s is None:
            return looks
        horizon = now_s - self.grace_periods / rate
        due = math.floor((horizon - ledger.accounted_s) * rate + 1e-9)
        if due <= 0:
            return looks
        first = ledger.accounted_s
        ledger.accounted_s = first + due / rate
        skip = max(0, due - MAX_INFERRED_LOOKS)
        looks.extend(Look(robot, first + (i + 1) / rate, (), inferred=True)
                     for i in range(skip, due))
        return looks
