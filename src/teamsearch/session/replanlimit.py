"""One replanning rate limiter, shared by the team session and the decentralised agents.

Events ask for a new plan (``"r1:arrived"``, ``"period"``, ``"position-changed"``…) far more
often than a plan is worth making. :class:`ReplanLimiter` lets at most one plan through per
``min_interval_s``; a reason that arrives in between is kept (once) and served by the next plan
the limiter lets through, so it is deferred, never lost. A few kinds of reason cannot wait —
a robot that just joined and has no path (``joined``, the session) or an agent whose place in
the hierarchy changed (``position-changed``, the agent): the limiter serves those at once, and
the waiting reasons with them. A reason's kind is its event, the part after the last ``:``
(``"r2:joined"`` → ``joined``; see :func:`teamsearch.session.split_reason`).

>>> limiter = ReplanLimiter(0.5, immediate={"joined"})
>>> limiter.admits(0.0, ["start"]); limiter.planned(0.0)
True
>>> limiter.request("r1:arrived"); limiter.admits(0.2, limiter.pending)
False
>>> limiter.admits(0.2, ["r2:joined", *limiter.pending]), limiter.admits(0.5, limiter.pending)
(True, True)
"""

from __future__ import annotations

import math
from collections.abc import Iterable

__all__ = ["ReplanLimiter"]

_SLACK_S = 1e-9
"""Two plans ``min_interval_s`` apart, up to float rounding of the clock, are far enough."""


class ReplanLimiter:
    """At most one plan per ``min_interval_s``, except for the reasons served at once.

    Args:
        min_interval_s: the shortest time between two plans, seconds (≥ 0, finite).
        immediate: the kinds of reason (events: ``"joined"``) that are served at once.

    Attributes:
        min_interval_s: as given.
        immediate: as given, frozen.
        last_plan_s: when the last plan was made (None: never).
    """

    def __init__(self, min_interval_s: float, immediate: Iterable[str] = ()) -> None:
        if not (math.isfinite(min_interval_s) and min_interval_s >= 0):
            raise ValueError(f"min_interval_s must be finite and >= 0, got {min_interval_s}")
        self.min_interval_s = float(min_interval_s)
        self.immediate = frozenset(immediate)
        self.last_plan_s: float | None = None
        self._pending: list[str] = []

    @property
    def pending(self) -> tuple[str, ...]:
        """The reasons requested since the last plan, oldest first, each once."""
        return tuple(self._pending)

    def request(self, reason: str) -> None:
        """Keep ``reason`` until the next plan (a reason already waiting is not added again)."""
        if reason not in self._pending:
            self._pending.append(reason)

    def ready(self, now_s: float) -> bool:
        """Never planned, or ``min_interval_s`` has passed since the last plan."""
        last = self.last_plan_s
        return last is None or now_s - last >= self.min_interval_s - _SLACK_S

    def serves_at_once(self, reasons: Iterable[str]) -> bool:
        """Whether one of ``reasons`` is of a kind served at once."""
        return any(reason.rpartition(":")[2] in self.immediate for reason in reasons)

    def admits(self, now_s: float, reasons: Iterable[str]) -> bool:
        """Whether a plan for ``reasons`` may be made at ``now_s``: there is a reason, and the
        limiter is :meth:`ready` or one of them is served at once."""
        reasons = tuple(reasons)
        return bool(reasons) and (self.ready(now_s) or self.serves_at_once(reasons))

    def planned(self, now_s: float) -> None:
        """Record a plan (or a planning cycle that failed) at ``now_s``: the waiting reasons
        are spent and the interval starts again."""
        self.last_plan_s = now_s
        self._pending.clear()
