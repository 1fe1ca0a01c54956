"""The replanning rate limiter's contract, shared by the session and the ROS agents."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.session.replanlimit import ReplanLimiter

_REASONS = ("r1:arrived", "r2:stuck", "period", "team-changed", "r2:joined", "position-changed")
_IMMEDIATE = st.sets(st.sampled_from(("joined", "position-changed", "stuck")))
# one tick: how far the clock moves, the events reported, whether the driver tries to plan
_TICK = st.tuples(st.floats(0.0, 0.4), st.lists(st.sampled_from(_REASONS), max_size=3),
                  st.booleans())


@settings(max_examples=200, deadline=None)
@given(min_interval_s=st.sampled_from((0.0, 0.25, 0.5, 1.0)), immediate=_IMMEDIATE,
       ticks=st.lists(_TICK, min_size=1, max_size=60))
def test_plans_respect_the_interval_and_no_reason_is_lost(
        min_interval_s: float, immediate: set[str], ticks: list[tuple[float, list[str], bool]]
) -> None:
    limiter = ReplanLimiter(min_interval_s, immediate=immediate)
    t = 0.0
    last: float | None = None
    waiting: list[str] = []  # a reference model: every reason reported since the last plan
    for dt, events, attempt in ticks:
        t += dt
        for reason in events:
            limiter.request(reason)
            if reason not in waiting:
                waiting.append(reason)
        assert limiter.pending == tuple(waiting)  # kept once each, oldest first, none lost
        reasons = limiter.pending
        at_once = any(r.rpartition(":")[2] in immediate for r in reasons)
        ready = last is None or t - last >= min_interval_s - 1e-9
        assert limiter.admits(t, reasons) == (bool(reasons) and (ready or at_once))
        assert not limiter.admits(t, ())  # nothing to plan for: no plan
        if attempt and limiter.admits(t, reasons):
            if not at_once:
                assert last is None or t - last >= min_interval_s - 1e-9
            limiter.planned(t)
            last = t
            waiting.clear()
            assert limiter.pending == () and limiter.last_plan_s == t
            assert limiter.ready(t) == (min_interval_s == 0.0)


@settings(max_examples=100, deadline=None)
@given(min_interval_s=st.floats(0.0, 10.0), since=st.floats(0.0, 20.0), immediate=_IMMEDIATE)
def test_a_reason_served_at_once_passes_inside_the_interval_and_others_wait(
        min_interval_s: float, since: float, immediate: set[str]) -> None:
    limiter = ReplanLimiter(min_interval_s, immediate=immediate)
    assert limiter.ready(0.0)  # never planned: ready
    limiter.planned(0.0)
    for kind in immediate:
        assert limiter.admits(since, [f"r9:{kind}"])
        assert limiter.admits(since, ["period", kind])  # the waiting ones come along
    assert limiter.admits(since, ["r1:arrived"]) == (since >= min_interval_s - 1e-9)


@pytest.mark.parametrize("bad", [-0.1, float("nan"), float("inf")])
def test_a_bad_interval_is_refused(bad: float) -> None:
    with pytest.raises(ValueError, match="min_interval_s"):
        ReplanLimiter(bad)
