"""Compile (or load from numba's on-disk cache) every numba kernel a run uses, before it runs.

teamsearch's inner loops are numba kernels with ``cache=True``: the first call of a kernel in a
process either compiles it (seconds; the first run after an install or a code change, about
20 s for all of them on one core) or loads the machine code numba cached on disk (milliseconds
each, still ≈ 0.5 s for all of them). :func:`warm_up` pays that price up front by running a few
short simulated episodes on the paper's 13 m world that take every code path a run takes: every
registered planner, a one-time and a continuous search, the static, constant-velocity and
random-walk belief models, the exact and the coarsened planning grid, occlusion-aware gains.

It is called

* by ``teamsearch warm-up`` (which ``make`` runs right after ``pip install``), so that the first
  real run finds a full cache;
* by a Dask :class:`~teamsearch.experiments.distributed.WarmUpPlugin` on each worker when it
  joins, before it receives episodes;
* before an episode's clock starts (``teamsearch run``/``demo``/``bench`` workers), so that no
  compile or cache-load time is counted in a plan's ``plan_ms``.

Once per process: a second call returns at once. The episodes are seeded and their results
discarded; nothing is written but numba's cache (``NUMBA_CACHE_DIR`` if set, else
``__pycache__`` beside the sources).

A run that knows it needs less can say so: inside ``with warm_up_scope(DEMO_SCOPE)`` (what
``teamsearch demo`` does), :func:`warm_up` runs only the episodes of the demo's kind (its planner,
a one-time search with a static belief, the exact planning grid), which on a fresh install
compiles in a fraction of the time of the whole set; the rest is compiled by the next unscoped
call (``teamsearch warm-up``, which ``make demo`` runs after the demo's result, or the next
``run`` before its clock starts), so no compile lands in a measured ``plan_ms`` either way.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

__all__ = ["DEMO_SCOPE", "WarmUpReport", "WarmUpScope", "warm_up", "warm_up_scenarios",
           "warm_up_scope"]


@dataclass(frozen=True)
class WarmUpScope:
    """The part of the warm-up a run needs: its planners and the warm-up episodes it takes.

    Attributes:
        planners: planner names (None: every registered one).
        episodes: ids of :func:`warm_up_scenarios` episodes (None: all of them).
    """

    planners: tuple[str, ...] | None = None
    episodes: tuple[str, ...] | None = None


DEMO_SCOPE = WarmUpScope(planners=("hierarchical",), episodes=("warm-up-one-time",))
"""What ``teamsearch demo`` (one-time search, static target, hierarchical planner on a small
world) needs before its clock starts."""


@dataclass(frozen=True)
class WarmUpReport:
    """What :func:`warm_up` did.

    Attributes:
        seconds: wall time of the call.
        compiled: kernel specialisations numba compiled (0 when its cache was complete or the
            process was already warm).
        episodes: short episodes run (0 for an already-warm process).
    """

    seconds: float
    compiled: int
    episodes: int


_LOCK = threading.Lock()
_DONE: WarmUpReport | None = None
_SCOPE: WarmUpScope | None = None
_WARMED: set[tuple[str, str]] = set()
"""(episode id, planner) pairs this process has already run, and ("walls", planner)."""


@contextlib.contextmanager
def warm_up_scope(scope: WarmUpScope) -> Iterator[None]:
    """Within the block, :func:`warm_up` called without a scope warms only ``scope``."""
    global _SCOPE
    previous, _SCOPE = _SCOPE, scope
    try:
        yield
    finally:
        _SCOPE = previous

_WORLD: dict[str, Any] = {"builtin": "paper-13m"}
_TEAM: list[dict[str, Any]] = [
    {"name": "a", "rank": 1, "max_speed_mps": 1.0, "fov_half_width_m": 2.0, "range_m": 3.0},
    {"name": "b", "rank": 2, "max_speed_mps": 0.6, "fov_half_width_m": 1.5, "range_m": 2.5,
     "false_alarm_probability": 0.002},
]


def warm_up_scenarios() -> list[tuple[dict[str, Any], tuple[str, ...]]]:
    """The short episodes :func:`warm_up` runs: ``(scenario mapping, planners)`` pairs.

    Every registered planner on a one-time search; the hierarchical planner on a continuous
    search (decay, moving target, random-walk belief), with a constant-velocity belief, on a
    coarsened planning grid and with occlusion-aware information gain.
    """
    from teamsearch.planning import available_planners

    base: dict[str, Any] = {"world": _WORLD, "agents": _TEAM, "max_time_s": 2.5, "dt_s": 0.2,
                            "replan_period_s": 1.0}
    one_time = {**base, "id": "warm-up-one-time"}
    continuous = {**base, "id": "warm-up-continuous", "mode": "continuous",
                  "decay_half_life_s": 10.0, "target": {"motion": "constant-velocity"},
                  "belief_motion": {"model": "random-walk", "speed_sigma_mps": 0.3}}
    velocity = {**base, "id": "warm-up-velocity",
                "target": {"motion": "random-waypoints"},
                "belief_motion": {"model": "constant-velocity", "vx_mps": 0.2, "vy_mps": 0.1,
                                  "sigma_m": 0.1}}
    coarse = {**base, "id": "warm-up-coarse",
              "planner": {"max_search_cells": 1024, "occlusion": True}}
    hier = ("hierarchical",)
    return [(one_time, tuple(available_planners())), (continuous, hier), (velocity, hier),
            (coarse, hier)]


def _plan_hugging_walls(planners: tuple[str, ...]) -> None:
    """Plans for robots standing inside an obstacle's inflation band (the start-escape path of
    the searches), with target probabilities, and the public path functions on their grid."""
    import numpy as np

    from teamsearch.geometry import Frame
    from teamsearch.planning import PlanningView, RobotSpec, RobotState, make_planner
    from teamsearch.planning.paths import (
        shortest_path,
        shortest_path_tree,
        shortest_paths_from,
        traversal_cost,
    )

    frame = Frame(0.0, 0.0, 0.25, 24, 24)
    occ = np.full(frame.shape, -1, dtype=np.int8)
    occ[:, :12] = 0
    occ[10, :8] = 100
    prob = np.full(frame.shape, 1.0 / occ.size)
    view = PlanningView.from_arrays(frame, occ, target_probability=prob)
    team = [RobotState(RobotSpec(f"r{i}", 1.0, 1.5, 2.0, radius_m=0.3, rank=i + 1),
                       0.6 + 0.5 * i, 2.4) for i in range(2)]
    for name in planners:
        make_planner(name).plan(view, team, np.random.default_rng(0))
    passable = occ != 100
    cost = traversal_cost(view.known, inflation_radius_m=0.3)
    shortest_path(passable, (9, 1), (20, 3))
    shortest_path(passable, (9, 1), (20, 3), cost=cost)
    shortest_path_tree(passable, (9, 1), cost=cost).path_to((20, 3))
    shortest_paths_from(passable, (9, 1), np.array([[20, 3], [0, 0]]), cost=cost)


def _predict_with_walls() -> None:
    """Belief predictions of every motion model through walls (a short episode may end before
    its robots have seen any wall, and the blur takes another kernel without walls)."""
    import numpy as np

    from teamsearch.belief import (
        ConstantVelocityMotion,
        RandomWalkMotion,
        StaticMotion,
        TargetBelief,
    )
    from teamsearch.geometry import Frame

    frame = Frame(0.0, 0.0, 0.25, 24, 24)
    walls = np.zeros(frame.shape, dtype=bool)
    walls[12, 2:20] = True
    for motion in (StaticMotion(0.2), RandomWalkMotion(0.3),
                   ConstantVelocityMotion(0.2, 0.1, 0.1)):
        belief = TargetBelief.uniform(frame, ~walls)
        belief.predict(0.2, motion, walls)


def _views_with_walls() -> None:
    """The planning view's consistency check (which far cells a reachable cell still sees):
    its kernel runs only once cells have been missed many times, which no warm-up episode
    lasts long enough for."""
    import numpy as np

    from teamsearch.planning.views import has_view

    reach = np.zeros((8, 8), dtype=bool)
    reach[:, :3] = True
    walls = np.zeros((8, 8), dtype=bool)
    walls[:, 4] = True
    has_view(np.array([[1, 6], [2, 3]]), reach, walls, 2, 3.0)


class _CompileCounter:
    """Counts numba compilations while installed (numba's event API)."""

    def __init__(self) -> None:
        from numba.core import event

        self.count = 0
        counter = self

        class _Listener(event.Listener):  # type: ignore[misc]
            def on_start(self, ev: Any) -> None:
                pass

            def on_end(self, ev: Any) -> None:
                counter.count += 1

        self._listener = _Listener()

    def __enter__(self) -> _CompileCounter:
        from numba.core import event

        event.register("numba:compile", self._listener)  # type: ignore[no-untyped-call]
        return self

    def __exit__(self, *exc: object) -> None:
        from numba.core import event

        event.unregister("numba:compile", self._listener)  # type: ignore[no-untyped-call]


def warm_up(scope: WarmUpScope | None = None) -> WarmUpReport:
    """Compile or load every numba kernel a run uses, once per process (see the module).

    Args:
        scope: only this part (default: the enclosing :func:`warm_up_scope`'s, else all).

    Returns:
        What was done; once everything is warm, later calls return the full warm-up's report.
    """
    global _DONE
    scope = scope if scope is not None else _SCOPE
    with _LOCK:
        if _DONE is not None:
            return _DONE
        from teamsearch.sim.loading import scenario_from_dict
        from teamsearch.sim.simulator import Simulator

        t0 = time.perf_counter()
        episodes = 0
        all_planners = warm_up_scenarios()[0][1]
        wanted = all_planners if scope is None or scope.planners is None else scope.planners
        with _CompileCounter() as counter:
            for data, planners in warm_up_scenarios():
                if scope is not None and scope.episodes is not None and \
                        data["id"] not in scope.episodes:
                    continue
                spec = scenario_from_dict(data, source="<warm-up>")
                for planner in planners:
                    if planner not in wanted or (data["id"], planner) in _WARMED:
                        continue
                    Simulator(spec, planner, 0).run()
                    _WARMED.add((data["id"], planner))
                    episodes += 1
            walls = tuple(p for p in all_planners if p in wanted and ("walls", p) not in _WARMED)
            if walls:
                _plan_hugging_walls(walls)
                _WARMED.update(("walls", p) for p in walls)
            if ("walls", "predict") not in _WARMED:
                _predict_with_walls()
                _views_with_walls()
                _WARMED.add(("walls", "predict"))
        report = WarmUpReport(time.perf_counter() - t0, counter.count, episodes)
        if scope is None:
            _DONE = report
        return report
