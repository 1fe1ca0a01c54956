"""One warning per dropped message, rate-limited per (topic, reason).

A node that drops a bad message must say so, but a sensor publishing a broken pose at 50 Hz must
not flood the log. :class:`RateLimitedLogger` logs the first drop of each ``(topic, reason)``
pair at once, then at most one line per ``period_s`` for that pair, and that line says how many
drops it stood for. It does not import rclpy: anything with a ``warning(str)`` method works
(an ``rclpy`` node's ``get_logger()``, a :mod:`logging` logger).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol


class WarningSink(Protocol):
    """What :class:`RateLimitedLogger` writes to."""

    def warning(self, message: str) -> object:
        """Log one warning line."""
        ...


@dataclass(frozen=True)
class DropRecord:
    """The tally of one ``(topic, reason)`` pair.

    Attributes:
        topic: where the message came from.
        reason: why it was dropped.
        count: messages dropped so far.
        logged: warning lines written for the pair.
    """

    topic: str
    reason: str
    count: int
    logged: int


class RateLimitedLogger:
    """Counts dropped messages and logs them, at most once per ``period_s`` per pair.

    Args:
        sink: where warnings go (``node.get_logger()``).
        period_s: minimum interval between two lines for the same ``(topic, reason)``, s.
        clock: a monotonic clock in seconds (injectable for tests).

    >>> class Sink:
    ...     def __init__(self): self.lines = []
    ...     def warning(self, m): self.lines.append(m)
    >>> now = [0.0]
    >>> sink = Sink(); log = RateLimitedLogger(sink, period_s=5.0, clock=lambda: now[0])
    >>> [log.drop("/r1/pose", "NaN in position") for _ in range(3)]
    [True, False, False]
    >>> now[0] = 6.0; log.drop("/r1/pose", "NaN in position")
    True
    >>> for line in sink.lines: print(line)
    dropped message on /r1/pose: NaN in position
    dropped message on /r1/pose: NaN in position (3 dropped since last warning)
    >>> log.total_dropped
    4
    """

    def __init__(
        self,
        sink: WarningSink,
        *,
        period_s: float = 5.0,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if period_s < 0:
            raise ValueError(f"period_s must be >= 0, got {period_s}")
        self._sink = sink
        self._period_s = float(period_s)
        self._clock = clock
        self._last_logged: dict[tuple[str, str], float] = {}
        self._since_logged: dict[tuple[str, str], int] = {}
        self._counts: dict[tuple[str, str], int] = {}
        self._logged: dict[tuple[str, str], int] = {}

    def drop(self, topic: str, reason: str) -> bool:
        """Record one dropped message; returns whether a line was written now."""
        key = (topic, reason)
        self._counts[key] = self._counts.get(key, 0) + 1
        self._since_logged[key] = self._since_logged.get(key, 0) + 1
        now = self._clock()
        last = self._last_logged.get(key)
        if last is not None and now - last < self._period_s:
            return False
        pending = self._since_logged[key]
        suffix = (
            f" ({pending} dropped since last warning)" if last is not None and pending > 1 else ""
        )
        self._sink.warning(f"dropped message on {topic}: {reason}{suffix}")
        self._last_logged[key] = now
        self._since_logged[key] = 0
        self._logged[key] = self._logged.get(key, 0) + 1
        return True

    @property
    def total_dropped(self) -> int:
        """All messages dropped so far."""
        return sum(self._counts.values())

    def records(self) -> tuple[DropRecord, ...]:
        """One :class:`DropRecord` per ``(topic, reason)`` seen, in first-seen order."""
        return tuple(
            DropRecord(topic, reason, count, self._logged.get((topic, reason), 0))
            for (topic, reason), count in self._counts.items()
        )
