"""Several targets (issue 16, item 3): the time to find all of k = 1 / 2 / 4 static targets
against the same team's time to 95 % coverage.

Runs ``multi-target-25m-3r-v1`` (the paper's 25 m world, 3 robots, static targets at random
cells outside the robots' first views, ``goal: all``, 600 s) with its first k targets, and the
same scenario in ``mode: coverage`` (no target: until 95 % of the reachable free area was
seen), ``--episodes`` seeds each (the same seeds: the same robot starts), and prints per row
the episodes that met the goal, the mean and p90 time, and the ratio of the mean to the
coverage mean (target: <= 1.1 for k = 4).

Usage: ``python benchmarks/bench_targets.py [--episodes N] [--workers W] [--ks 1,2,4]``
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from _machine import machine_lines
from teamsearch.sim import get_scenario
from teamsearch.sim.simulator import Simulator

SCENARIO = "multi-target-25m-3r-v1"


def episode(args: tuple[int, int]) -> float | None:
    """Time to find all ``k`` targets (k = 0: time to 95 % coverage), or None."""
    k, seed = args
    spec = get_scenario(SCENARIO)
    if k == 0:
        spec = dataclasses.replace(spec, mode="coverage", extra_targets=())
    else:
        spec = dataclasses.replace(spec, extra_targets=spec.extra_targets[:k - 1])
    res = Simulator(spec, "hierarchical", seed).run()
    return res.time_to_95_coverage_s if k == 0 else (res.time_to_find_s if res.found else None)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--ks", default="1,2,4")
    args = parser.parse_args(argv)
    print("\n".join(machine_lines()))
    print(f"{SCENARIO}, {args.episodes} episodes per row (600 s limit)")
    print("| targets (goal: all) | met | mean time | p90 | / mean time to 95 % coverage | wall |")
    print("|---|---|---|---|---|---|")
    with ProcessPoolExecutor(args.workers) as pool:
        t0 = time.perf_counter()
        cover = list(pool.map(episode, [(0, s) for s in range(args.episodes)]))
        ok = [t for t in cover if t is not None]
        base = statistics.mean(ok) if ok else float("nan")
        print(f"| coverage (no target) | {len(ok)}/{len(cover)} | {base:.1f} s | "
              f"{np.percentile(ok, 90) if ok else float('nan'):.1f} s | 1.00 | "
              f"{time.perf_counter() - t0:.0f} s |", flush=True)
        for k in (int(v) for v in args.ks.split(",")):
            t0 = time.perf_counter()
            res = list(pool.map(episode, [(k, s) for s in range(args.episodes)]))
            ok = [t for t in res if t is not None]
            mean = statistics.mean(ok) if ok else float("nan")
            print(f"| {k} | {len(ok)}/{len(res)} | {mean:.1f} s | "
                  f"{np.percentile(ok, 90) if ok else float('nan'):.1f} s | {mean / base:.2f} | "
                  f"{time.perf_counter() - t0:.0f} s |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
