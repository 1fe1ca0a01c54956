"""Summary statistics of Monte Carlo episodes: mean, median and a t confidence interval.

The interval of a mean is Student's t interval

    mean ± t_{(1+c)/2, n-1} · s / √n,     s² = Σ (x_i - mean)² / (n - 1),

with ``c`` the confidence (0.95 by default). It is exact for normal samples and close to the
bootstrap percentile interval for the episode counts we run (n ≥ 10); unlike the bootstrap it is
a deterministic function of the sample, so a summary never depends on a resampling seed. With
fewer than two values the interval is undefined and reported as ``None``.

Reference: Student (W. S. Gosset), "The probable error of a mean", Biometrika 6(1), 1908.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from scipy.special import stdtrit  # the Student t quantile; scipy.stats costs ~1 s to import


@dataclass(frozen=True)
class SampleSummary:
    """Location and spread of one sample (NaN and ``None`` values are left out).

    Attributes:
        n: number of values summarised.
        mean: arithmetic mean, ``None`` if ``n == 0``.
        median: median, ``None`` if ``n == 0``.
        std: sample standard deviation (``n - 1`` in the denominator), ``None`` if ``n < 2``.
        ci_low: lower end of the ``confidence`` t interval of the mean, ``None`` if ``n < 2``.
        ci_high: upper end of that interval, ``None`` if ``n < 2``.
        confidence: the interval's confidence level in (0, 1).
    """

    n: int
    mean: float | None
    median: float | None
    std: float | None
    ci_low: float | None
    ci_high: float | None
    confidence: float = 0.95

    def to_dict(self) -> dict[str, float | int | None]:
        """JSON-ready mapping with the field names as keys."""
        return {
            "n": self.n,
            "mean": self.mean,
            "median": self.median,
            "std": self.std,
            "ci_low": self.ci_low,
            "ci_high": self.ci_high,
            "confidence": self.confidence,
        }


def summarize(
    values: Iterable[float | None],
    *,
    confidence: float = 0.95,
    bounds: tuple[float | None, float | None] = (None, None),
) -> SampleSummary:
    """Mean, median and the Student t interval of the mean of ``values``.

    ``None`` and NaN entries (an episode that did not find the target has no time to find) are
    dropped before summarising; the caller reports how many were dropped (e.g. a success rate).

    Args:
        values: the sample, in any unit (the summary keeps it).
        confidence: level of the interval, in (0, 1).
        bounds: the quantity's physical range ``(low, high)`` (``None``: unbounded); the
            interval is clipped to it (a time is never negative, an efficiency never above 1),
            which only matters for small, spread-out samples.

    Returns:
        A :class:`SampleSummary`.

    Raises:
        ValueError: if ``confidence`` is not in (0, 1).

    >>> s = summarize([1.0, 2.0, 3.0, None])
    >>> s.n, s.mean, s.median, s.std
    (3, 2.0, 2.0, 1.0)
    >>> round(s.ci_low, 4), round(s.ci_high, 4)  # 2 ± 4.3027 / √3
    (-0.4841, 4.4841)
    >>> summarize([1.0, 2.0, 3.0], bounds=(0.0, None)).ci_low  # a time is never negative
    0.0
    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must lie in (0, 1), got {confidence}")
    kept = [float(v) for v in values if v is not None and not math.isnan(float(v))]
    x = np.asarray(kept, dtype=np.float64)
    n = int(x.size)
    if n == 0:
        return SampleSummary(0, None, None, None, None, None, confidence)
    mean = float(np.mean(x))
    median = float(np.median(x))
    if n < 2:
        return SampleSummary(1, mean, median, None, None, None, confidence)
    std = float(np.std(x, ddof=1))
    t = float(stdtrit(n - 1, 0.5 + confidence / 2.0))
    half = t * std / math.sqrt(n)
    low, high = mean - half, mean + half
    if bounds[0] is not None:
        low = max(low, bounds[0])
    if bounds[1] is not None:
        high = min(high, bounds[1])
    return SampleSummary(n, mean, median, std, low, high, confidence)


def success_rate(flags: Iterable[bool]) -> float | None:
    """Fraction of ``True`` in ``flags``, ``None`` for an empty sample.

    >>> success_rate([True, False, True, True])
    0.75
    """
    f = [bool(v) for v in flags]
    if not f:
        return None
    return sum(f) / len(f)
