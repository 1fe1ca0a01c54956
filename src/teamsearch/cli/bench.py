"""``teamsearch bench``: a Monte Carlo comparison or a versioned suite, resumable."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any, TextIO

from teamsearch.cli.episode import _figures_available
from teamsearch.cli.output import _check_planner, _fmt, _say_written, _table
from teamsearch.cli.record import _record_bench_episodes
from teamsearch.errors import InputError


def _bench_backend(args: argparse.Namespace) -> Any:
    from teamsearch.experiments.bench import ProcessBackend, SerialBackend

    if args.scheduler is not None:
        from teamsearch.experiments.distributed import DaskBackend

        return DaskBackend(args.scheduler, workers=args.workers)
    if args.workers > 1:
        return ProcessBackend(args.workers, preload=("teamsearch.experiments.episode",))
    return SerialBackend()


def _cmd_bench(args: argparse.Namespace, stdout: TextIO) -> int:
    from tqdm import tqdm

    from teamsearch.experiments.bench import default_bench_folder, run_bench
    from teamsearch.experiments.episode import resolve_scenario, run_task, team_size

    settings = _bench_settings(args, stdout)
    for i, ref in enumerate(settings.scenarios):  # every scenario and size valid before any runs
        sizes = settings.team_sizes[i] if settings.team_sizes else settings.agents or (None,)
        for n in sizes:
            resolve_scenario(ref, n, settings.max_time_s, settings.start, settings.resolution_m,
                             settings.mode)
    if args.out is None:
        args.out = default_bench_folder(settings)
    _print_bench_size(settings, args, stdout)
    if args.dry_run:
        return 0
    bar: list[Any] = []

    def on_start(total: int, done: int) -> None:
        if done:
            stdout.write(f"resuming: {done} of {total} episodes already in {args.out}\n")
            stdout.flush()
        bar.append(
            tqdm(
                total=total,
                initial=done,
                unit="episode",
                file=sys.stderr,
                dynamic_ncols=True,
                mininterval=0.5,
                desc="bench",
            )
        )

    backend = _bench_backend(args)
    busy_s: list[float] = []  # each new episode's wall time in its worker

    def on_row(row: Mapping[str, Any]) -> None:
        bar[0].update(1)
        busy_s.append(float(row.get("wall_s") or 0.0))

    t0 = time.perf_counter()
    try:
        outcome = run_bench(
            settings,
            args.out,
            runner=run_task,
            backend=backend,
            team_size=team_size,
            on_start=on_start,
            on_row=on_row,
            cost=_episode_estimate(settings),
        )
    finally:
        if bar:
            bar[0].close()
        backend.close()
    elapsed = time.perf_counter() - t0  # the episodes and the summary, before plots and bags
    written = [args.out / "results.csv", args.out / "summary.json"]
    if not args.no_plots and _figures_available(stdout):
        from teamsearch.experiments.results import ResultsTable
        from teamsearch.viz.bench_plots import (
            plot_coverage_efficiency,
            plot_survival,
            plot_time_to_find,
        )

        written.append(plot_time_to_find(outcome.groups, args.out / "time_to_find.png"))
        written.append(
            plot_coverage_efficiency(outcome.groups, args.out / "coverage_efficiency.png")
        )
        rows_all = ResultsTable.open(args.out / "results.csv").rows
        written.append(plot_survival(rows_all, args.out / "survival.png"))
    written += _record_bench_episodes(args, settings, team_size, stdout)
    _print_bench(outcome.groups, settings, stdout)
    stdout.write(f"\nran {outcome.ran} episodes, kept {outcome.skipped} finished before\n")
    if outcome.throughput.get("episodes_per_cpu_minute") is not None:
        stdout.write(f"{outcome.throughput['episodes_per_cpu_minute']:.1f} episodes per "
                     f"CPU-minute ({outcome.throughput['episode_cpu_s']:.1f} CPU s in "
                     f"{outcome.throughput['episodes']} episodes)\n")
    if outcome.ran and args.scheduler in (None, "local"):  # a remote cluster's size is unknown
        workers = max(1, int(args.workers))
        stdout.write(f"{workers} worker{'s' * (workers != 1)} busy "
                     f"{100 * sum(busy_s) / (workers * elapsed):.0f} % of the "
                     f"{elapsed:.1f} s the episodes took\n")
    _say_written(written, stdout)
    return 0


def _episode_estimate(settings: Any) -> Callable[[Any], float]:
    """A bench task's rough wall time (:func:`estimate_episode_wall_s`), one scenario
    resolved per (scenario, team)."""
    from teamsearch.experiments.episode import resolve_scenario
    from teamsearch.experiments.estimate import estimate_episode_wall_s

    wall: dict[tuple[str, int, bool], float] = {}

    def estimate(task: Any) -> float:
        key = (task.scenario, task.agents, task.override_agents)
        if key not in wall:
            spec = resolve_scenario(task.scenario, task.agents if task.override_agents else None,
                                    settings.max_time_s, settings.start, settings.resolution_m,
                                    settings.mode)
            wall[key] = estimate_episode_wall_s(spec)
        return wall[key]

    return estimate


def _print_bench_size(settings: Any, args: argparse.Namespace, stdout: TextIO) -> None:
    """``bench: 12,180 episodes (...), about 9.5 h on 2 workers; into runs/...`` before any
    episode runs (and all that ``--dry-run`` prints)."""
    from teamsearch.experiments.bench import bench_tasks
    from teamsearch.experiments.episode import team_size
    from teamsearch.experiments.estimate import format_duration

    tasks = bench_tasks(settings, team_size)
    estimate = _episode_estimate(settings)
    total = sum(estimate(task) for task in tasks)
    workers = max(1, int(args.workers))
    worlds = len(settings.scenarios)
    teams = len({t.agents for t in tasks})
    stdout.write(
        f"bench: {len(tasks):,} episodes ({worlds} scenario{'s' * (worlds != 1)}, "
        f"{teams} team size{'s' * (teams != 1)}, {len(settings.planners)} "
        f"planner{'s' * (len(settings.planners) != 1)}, {settings.episodes} episodes each), "
        f"about {format_duration(total / workers)} on {workers} worker"
        f"{'s' * (workers != 1)} (a rough estimate); into {args.out}\n")
    stdout.flush()


def _print_bench(groups: Sequence[Any], settings: Any, stdout: TextIO) -> None:
    """The per (world, start, team, planner) table and, with baselines, the aggregate one."""
    from teamsearch.experiments.bench import reference_baselines
    from teamsearch.experiments.quality import FACTORS, aggregate, cell_labels

    coverage = settings.mode == "coverage"
    rows = [["world", "start", "robots", "planner", "found" if not coverage else "covered",
             "mean [95 % CI] s", "median", "p90", "worst", "exh.", "find eff.",
             "cov. eff.", "speed", "sweep", "order", "driven/planned", "plan ms"]]
    for g in groups:
        world, start = cell_labels(str(g["scenario"]), settings.start)
        t = g["time_to_find_s"] if not coverage else g["time_to_95_coverage_s"]
        ci = f"[{_fmt(t['ci_low'])}, {_fmt(t['ci_high'])}]" if t["ci_low"] is not None else ""
        done = g["covered"] if coverage else g["found"]
        rows.append([
            world, start, str(g["agents"]), g["planner"], f"{done}/{g['episodes']}",
            f"{_fmt(t['mean'])} {ci}".strip(), _fmt(t["median"]), _fmt(t.get("p90")),
            _fmt(t.get("worst")), str(g.get("exhausted", 0)), _fmt(g.get("find_efficiency"), ".2f"),
            _fmt(g["coverage_efficiency"]["mean"], ".2f"),
            *(_fmt((g.get("time_decomposition") or {}).get(k), ".2f") for k in FACTORS),
            _fmt(g["path_ratio"]["mean"], ".2f"),
            _fmt(g["plan_ms"]["median"]),
        ])
    _table(rows, stdout)
    baselines = reference_baselines(settings)
    if coverage or not baselines:
        return
    stdout.write(f"\nover worlds, against the best of {', '.join(baselines)} per world "
                 "(geometric mean of the per-world ratios; < 1 = faster):\n")
    agg = [["start", "robots", "planner", "worlds", "mean ratio", "p90 ratio", "success",
            "exhausted", "speed", "sweep", "order"]]
    for a in aggregate(groups, baselines, settings.start):
        agg.append([a["start"], str(a["agents"]), a["planner"], str(a["worlds"]),
                    _fmt(a["ratio_of_means"], ".2f"), _fmt(a["p90_ratio"], ".2f"),
                    _fmt(100 * (a["success_rate"] or 0.0), ".0f", " %"), str(a["exhausted"]),
                    *(_fmt(a.get(k), ".2f") for k in FACTORS)])
    _table(agg, stdout)


def _bench_settings(args: argparse.Namespace, stdout: TextIO) -> Any:
    """The :class:`BenchSettings` of a ``bench`` command line (a suite's, or the flags')."""
    from teamsearch.experiments.bench import BenchSettings
    from teamsearch.planning.registry import available_planners

    planners = None if args.planners is None else tuple(args.planners)
    if planners == ("all",):
        planners = available_planners()
    for name in planners or ():
        _check_planner(name, "--planners")
    if args.suite is None:
        if args.quick or args.split:
            raise InputError("--quick" if args.quick else "--split", "needs --suite")
        if not args.scenarios:
            raise InputError("bench", "give SCENARIO|MAP arguments (scenario ids, suite "
                             "cells, files or maps) or --suite ID")
        return BenchSettings(
            scenarios=tuple(args.scenarios),
            planners=planners or ("hierarchical",),
            agents=args.agents,
            episodes=10 if args.episodes is None else args.episodes,
            seed=0 if args.seed is None else args.seed,
            max_time_s=args.max_time,
            start=args.start,
            resolution_m=args.resolution,
            mode=args.mode,
        )
    from teamsearch.experiments.suites import get_suite

    if args.scenarios:
        raise InputError("--suite", "give scenarios or --suite, not both")
    if args.resolution is not None:
        raise InputError("--resolution", "a suite's worlds set their own resolution")
    suite = get_suite(args.suite)
    sel = suite.select(split=args.split, quick=args.quick, agents=args.agents,
                       starts=None if args.start is None else (args.start,))
    if planners is None:
        known = set(available_planners())
        missing = [p for p in sel.planners if p not in known]
        for p in missing:
            stdout.write(f"note: planner {p!r} of {suite.id} is not registered: left out\n")
        planners = tuple(p for p in sel.planners if p in known)
        if not planners:
            raise InputError("--suite", f"none of the planners of {suite.id} is registered")
    return BenchSettings(
        scenarios=tuple(c.ref for c in sel.cells),
        planners=planners,
        agents=None,
        episodes=sel.episodes if args.episodes is None else args.episodes,
        seed=suite.seed if args.seed is None else args.seed,
        max_time_s=args.max_time,
        mode=args.mode,
        team_sizes=tuple(c.agents for c in sel.cells),
        suite=suite.id,
        split=args.split,
        quick=bool(args.quick),
    )
