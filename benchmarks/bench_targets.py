"""Several targets (issue 16, item 3): the time to find all of k = 1 / 2 / 4 static targets
against the same team's time to 95 % coverage.

Runs ``multi-target-25m-3r-v1`` (the paper's 25 m world, 3 robots, static targets at random
cells outside the robots' first views, ``goal: all``, 600 s) with its first k targets, and the
same scenario in ``mode: coverage`` (no target: until 95 % of the reachable free area was
seen), ``--episodes`` seeds each (the same seeds: the same robot starts), and prints per row
the episodes that met the goal, the mean and p90 time, and the ratio of the mean to the
coverage mean (target: <= 1.1 for k = 4), with its paired 95 % bootstrap interval over the
seeds both met (the same seeds: the same starts). ``--figure PATH`` draws the mean time to find
all k targets against k beside the coverage mean. ``--scenario`` runs another several-target
scenario instead (e.g. ``multi-target-houseexpo-1eb932-3r-v1``: its first k targets).

Usage: ``python benchmarks/bench_targets.py [--scenario ID] [--episodes N] [--workers W]``
``[--ks 1,2,4] [--figure docs/images/multi-target.png]``
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from _machine import machine_lines
from teamsearch.experiments.quality import paired_bootstrap
from teamsearch.experiments.stats import summarize
from teamsearch.sim import get_scenario
from teamsearch.sim.simulator import Simulator

SCENARIO = "multi-target-25m-3r-v1"


def episode(args: tuple[str, int, int]) -> float | None:
    """Time to find all ``k`` targets (k = 0: time to 95 % coverage), or None."""
    scenario, k, seed = args
    spec = get_scenario(scenario)
    if k == 0:
        spec = dataclasses.replace(spec, mode="coverage", extra_targets=())
    else:
        spec = dataclasses.replace(spec, extra_targets=spec.extra_targets[:k - 1])
    res = Simulator(spec, "hierarchical", seed).run()
    return res.time_to_95_coverage_s if k == 0 else (res.time_to_find_s if res.found else None)


def figure(scenario: str, cover: list[float | None], by_k: dict[int, list[float | None]],
           path: Path) -> None:
    """Mean time to find all k targets (95 % t interval) against k, and the coverage mean."""
    from teamsearch.viz._io import new_figure, save_figure
    from teamsearch.viz.palette import series_color

    fig = new_figure(5.5, 3.8)
    ax = fig.subplots()
    c = summarize(cover)
    if c.mean is not None:
        ax.axhline(c.mean, color=series_color(1), linestyle="--",
                   label=f"mean time to 95 % coverage ({c.mean:.0f} s)")
        ax.axhline(1.1 * c.mean, color="0.5", linestyle=":", linewidth=1.0,
                   label="target: 1.1x coverage")
    for k, times in sorted(by_k.items()):
        t = summarize(times)
        if t.mean is None:
            continue
        lo = t.mean if t.ci_low is None else t.ci_low
        hi = t.mean if t.ci_high is None else t.ci_high
        ax.errorbar([k], [t.mean], yerr=[[t.mean - lo], [hi - t.mean]], fmt="o", capsize=4,
                    color=series_color(0),
                    label=f"time to find all k (n={t.n} per k)" if k == min(by_k) else None)
    ax.set_xticks(sorted(by_k))
    ax.set_xlabel("k static targets (goal: all)")
    ax.set_ylabel("mean time (s), 95 % CI")
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(f"{scenario}: 3 robots", fontsize=9)
    save_figure(fig, path)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenario", default=SCENARIO)
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--ks", default="1,2,4")
    parser.add_argument("--figure", type=Path, default=None)
    args = parser.parse_args(argv)
    print("\n".join(machine_lines()))
    limit = get_scenario(args.scenario).max_time_s
    print(f"{args.scenario}, {args.episodes} episodes per row ({limit:g} s limit)")
    print("| targets (goal: all) | met | mean time | p90 | / mean time to 95 % coverage "
          "[paired 95 %] | wall |")
    print("|---|---|---|---|---|---|")
    by_k: dict[int, list[float | None]] = {}
    with ProcessPoolExecutor(args.workers) as pool:
        t0 = time.perf_counter()
        cover = list(pool.map(episode, [(args.scenario, 0, s) for s in range(args.episodes)]))
        ok = [t for t in cover if t is not None]
        base = statistics.mean(ok) if ok else float("nan")
        print(f"| coverage (no target) | {len(ok)}/{len(cover)} | {base:.1f} s | "
              f"{np.percentile(ok, 90) if ok else float('nan'):.1f} s | 1.00 | "
              f"{time.perf_counter() - t0:.0f} s |", flush=True)
        for k in (int(v) for v in args.ks.split(",")):
            t0 = time.perf_counter()
            res = list(pool.map(episode, [(args.scenario, k, s) for s in range(args.episodes)]))
            by_k[k] = res
            ok = [t for t in res if t is not None]
            mean = statistics.mean(ok) if ok else float("nan")
            nan = float("nan")
            d = paired_bootstrap([nan if t is None else t for t in res],
                                 [nan if t is None else t for t in cover], seed=0)
            pair = ("n/a" if d.ratio_low is None or d.ratio_high is None
                    else f"{d.ratio:.2f} [{d.ratio_low:.2f}, {d.ratio_high:.2f}], {d.n} seeds")
            print(f"| {k} | {len(ok)}/{len(res)} | {mean:.1f} s | "
                  f"{np.percentile(ok, 90) if ok else nan:.1f} s | {mean / base:.2f} "
                  f"(paired {pair}) | {time.perf_counter() - t0:.0f} s |", flush=True)
    if args.figure is not None:
        figure(args.scenario, cover, by_k, args.figure)
        print(f"wrote {args.figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
