"""From what a user typed to a simulated episode: scenario references, team size, one bench task.

A *scenario reference* is what ``teamsearch run`` and ``teamsearch bench`` accept:

0. a suite cell ``<suite>/<world>/<entry|random>`` (:mod:`teamsearch.experiments.suites`),
   e.g. ``quality-v1/house-5c4be7/entry``;
1. a registered scenario id (``teamsearch scenarios`` lists them), e.g. ``paper-13m-3r-v1``;
2. a scenario YAML file (a mapping with a ``world`` key; :func:`teamsearch.sim.load_scenario`);
3. any map file the loader reads (ROS map YAML, Moving AI ``.map``, floor-plan image, world
   YAML with rectangles): :func:`teamsearch.sim.scenario_from_map` puts default robots on it
   (1 m/s, 2 m field-of-view half-width, see :data:`teamsearch.sim.specs.AGENT_DEFAULTS`),
   three unless a team size is given, with starts and target drawn from the episode seed.

Changing the team size of a scenario (``--agents N``): with fewer robots than the scenario has,
the first ``N`` in rank order are kept (the leader always stays); with more, copies of the
lowest-ranked robot are appended (same capabilities, ranks ``len+1 .. N``, names ``r<rank>``,
random starts from the seed, since a copied explicit start would put two robots on one spot).
"""

from __future__ import annotations

import functools
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from teamsearch.errors import InputError
from teamsearch.experiments.bench import BenchTask
from teamsearch.experiments.results import Row, flatten_summary
from teamsearch.experiments.warmup import warm_up
from teamsearch.sim.metrics import COVERAGE_GOAL, EpisodeResult, Snapshot, path_following
from teamsearch.sim.scenarios import resolve_scenario as _sim_resolve
from teamsearch.sim.simulator import Simulator
from teamsearch.sim.specs import AgentSpec, ScenarioSpec


def with_team_size(spec: ScenarioSpec, n: int) -> ScenarioSpec:
    """``spec`` with ``n`` robots (see the module docstring for how robots are added/removed).

    Raises:
        InputError: ``n`` < 1 (source ``--agents``).
    """
    if n < 1:
        raise InputError("--agents", f"must be >= 1, got {n}")
    agents = sorted(spec.agents, key=lambda a: a.rank)
    if n == len(agents):
        return spec
    if n < len(agents):
        new: list[AgentSpec] = agents[:n]
    else:
        template = agents[-1]
        taken = {a.name for a in agents}
        new = list(agents)
        for rank in range(len(agents) + 1, n + 1):
            name = f"r{rank}"
            while name in taken:
                name += "x"
            taken.add(name)
            new.append(
                replace(template, name=name, rank=rank, start_xy_m=None, start_theta_rad=None)
            )
    resolved = dict(spec.resolved)
    resolved["agents"] = [dict(a.__dict__) for a in new]
    resolved["team_size_override"] = {"from": len(agents), "to": n}
    return replace(spec, agents=tuple(new), resolved=resolved)


def with_max_time(spec: ScenarioSpec, max_time_s: float) -> ScenarioSpec:
    """``spec`` with another simulated time limit (source ``--max-time`` when invalid)."""
    if not max_time_s > 0:
        raise InputError("--max-time", f"must be > 0 simulated seconds, got {max_time_s}")
    return spec.with_overrides(max_time_s=float(max_time_s))


@functools.lru_cache(maxsize=32)
def resolve_scenario(
    ref: str,
    agents: int | None = None,
    max_time_s: float | None = None,
    start: str | None = None,
    resolution_m: float | None = None,
    mode: str | None = None,
) -> ScenarioSpec:
    """The scenario a user means by ``ref``, with an optional team size and time limit.

    ``ref`` is resolved by :func:`teamsearch.sim.scenarios.resolve_scenario` (a bare map gets
    ``agents`` default robots, three if ``None``); a scenario with another team size goes
    through :func:`with_team_size`; :func:`with_max_time` applies the time limit. Cached per
    process (a :class:`ScenarioSpec` is immutable), so a worker that runs many episodes of one
    scenario reads its map once.

    Args:
        ref: scenario id, scenario YAML file or map file.
        agents: team size override, or ``None`` for the scenario's own.
        max_time_s: simulated time limit override, or ``None``.
        start: start mode override (``entry`` or ``random``, see
            :meth:`~teamsearch.sim.specs.ScenarioSpec.with_start_mode`), or ``None``.
        resolution_m: cell side of a bare map (a plain image needs it), or ``None``.
        mode: search mode override (``one-time``, ``continuous`` or ``coverage``, see
            :meth:`~teamsearch.sim.specs.ScenarioSpec.with_mode`), or ``None``.

    Raises:
        InputError: unknown id and no such file, unreadable or invalid file, bad overrides.
    """
    from teamsearch.experiments.suites import cell_scenario, parse_cell_ref

    if agents is not None and agents < 1:
        raise InputError("--agents", f"must be >= 1, got {agents}")
    if parse_cell_ref(ref) is not None:  # a suite cell <suite>/<world>/<start>
        if resolution_m is not None:
            raise InputError("--resolution", f"applies to a map file, not to the suite cell "
                             f"{ref!r}")
        spec = cell_scenario(ref)
        if agents is not None:
            spec = with_team_size(spec, agents)
    else:
        try:  # a bare map gets `agents` default robots; a scenario must already have them
            spec = _sim_resolve(ref, agents=agents, resolution_m=resolution_m)
        except InputError as exc:
            if exc.key != "--agents" or agents is None:
                raise
            spec = with_team_size(_sim_resolve(ref), agents)
    if max_time_s is not None:
        spec = with_max_time(spec, max_time_s)
    if start is not None:
        if start not in ("entry", "random"):
            raise InputError("--start", f"expected 'entry' or 'random', got {start!r}")
        spec = spec.with_start_mode("entry" if start == "entry" else "random")
    if mode is not None:
        if mode not in ("one-time", "continuous", "coverage"):
            raise InputError("--mode", f"expected one-time, continuous or coverage, got {mode!r}")
        spec = spec.with_mode("coverage" if mode == "coverage" else
                              "continuous" if mode == "continuous" else "one-time")
    return spec


SNAPSHOT_PERIOD_S = 0.5
"""Simulated time between the knowledge snapshots of a recorded run (animation frames)."""
SNAPSHOT_BUDGET_BYTES = 200_000_000
"""Memory allowed for the snapshots of a recorded run (known map int8 + belief float32)."""


def run_recorded(
    spec: ScenarioSpec,
    planner: str,
    seed: int,
    *,
    on_time: Callable[[float], None] | None = None,
    poll_s: float = 0.25,
    on_step: Callable[[Simulator], None] | None = None,
) -> EpisodeResult:
    """One episode with its history, snapshotting the team's knowledge every
    :data:`SNAPSHOT_PERIOD_S` simulated seconds, at most :data:`SNAPSHOT_BUDGET_BYTES` of them
    (the simulator thins older snapshots when the cap is reached), plus one of the final state.

    The summary equals that of :func:`teamsearch.sim.simulator.run_episode` with the same
    arguments: recording does not change the episode.

    Args:
        spec: the scenario.
        planner: a registered planner name.
        seed: the episode seed.
        on_time: called about every ``poll_s`` wall seconds, from a helper thread, with the
            simulated time reached (for a progress bar); it must not touch the simulator.
        poll_s: its period, s.
        on_step: called with the simulator after its reset and after every step (an
            observer, e.g. :class:`teamsearch.record.BagRecorder`; it must not change it).
    """
    warm_up()  # compile/load every kernel before the clock starts: none of it in plan_ms
    per_snapshot = 5 * spec.true_map.frame.size
    cap = int(max(2, min(150, SNAPSHOT_BUDGET_BYTES // max(per_snapshot, 1))))
    sim = Simulator(
        spec,
        planner,
        seed,
        record_history=True,
        snapshot_every_steps=max(1, round(SNAPSHOT_PERIOD_S / spec.dt_s)),
        max_snapshots=cap,
    )

    def advance() -> EpisodeResult:
        if on_step is None:
            return sim.run()
        on_step(sim)
        while not sim.done:  # what sim.run() does, with the observer after every step
            sim.step()
            on_step(sim)
        return sim.result()

    if on_time is None:
        result = advance()
    else:
        stop = threading.Event()

        def report() -> None:
            while not stop.wait(poll_s):
                on_time(sim.time_s)

        watcher = threading.Thread(target=report, name="teamsearch-progress", daemon=True)
        watcher.start()
        try:
            result = advance()
        finally:
            stop.set()
            watcher.join()
        on_time(sim.time_s)
    hist = result.history
    if hist is not None and (not hist.snapshots or hist.snapshots[-1].time_s < sim.time_s):
        # the last periodic snapshot may predate the end: add the final knowledge
        final = Snapshot(
            sim.time_s,
            np.array(sim.grid_map.to_occupancy_map().occupancy),
            np.asarray(sim.belief.probabilities, dtype=np.float32).copy(),
        )
        result = replace(result, history=replace(hist, snapshots=(*hist.snapshots, final)))
    return result


def team_size(ref: str) -> int:
    """The team size of scenario reference ``ref`` as written (no override)."""
    return len(resolve_scenario(ref).agents)


def task_scenario(task: BenchTask) -> ScenarioSpec:
    """The scenario of one bench task (its team size, time limit, start and mode applied)."""
    return resolve_scenario(
        task.scenario,
        task.agents if task.override_agents else None,
        task.max_time_s,
        task.start,
        task.resolution_m,
        task.mode,
    )


def run_task(task: BenchTask) -> Row:
    """Run one bench episode and return its results row (picklable, for worker processes).

    The row holds the task's key columns and seed, then the flattened
    :meth:`EpisodeResult.to_summary` (see :func:`~teamsearch.experiments.results.flatten_summary`),
    then ``find_bound_s`` (:func:`~teamsearch.sim.metrics.find_time_lower_bound_s` of the
    team on the reachable free area), and the team's ``path_driven_m``, ``path_planned_m``
    and ``path_ratio`` = driven / planned (:func:`~teamsearch.sim.metrics.path_following`;
    the episode records its poses and plans for it, which does not change the episode), and
    ``cpu_s``, the CPU seconds of this process in the episode (the bench's throughput).
    """
    spec = task_scenario(task)
    warm_up()  # once per worker process, before its first episode's clock starts
    cpu0 = time.process_time()
    sim = Simulator(spec, task.planner, task.seed, record_history=True,
                    snapshot_every_steps=1 << 40, max_snapshots=2)
    result = sim.run()
    cpu_s = time.process_time() - cpu0
    summary: Mapping[str, Any] = result.to_summary()
    row: Row = {
        "scenario": task.scenario,
        "planner": task.planner,
        "agents": task.agents,
        "episode": task.episode,
        "seed": task.seed,
    }
    for key, value in flatten_summary(summary).items():
        if key not in row:
            row[key] = value
    row["find_bound_s"] = result.t_lb_s / (2 * COVERAGE_GOAL)
    if result.history is not None:
        follow = path_following(result.history).values()
        driven, planned = sum(d for d, _ in follow), sum(p for _, p in follow)
        row["path_driven_m"], row["path_planned_m"] = driven, planned
        row["path_ratio"] = driven / planned if planned > 0 else None
    row["cpu_s"] = cpu_s
    return row
