"""An evasive target (issue 16, item 2): found rate, time to find, and how well the team keeps
it in view afterwards, against evaders of 0.25 / 0.5 / 1.0 x the robots' speed.

Runs ``evasive-25m-3r-v1`` (the paper's 25 m world, 3 robots at 1 m/s, continuous search,
300 s) with the evader's speed replaced, ``--episodes`` seeds each, on ``--workers`` processes,
and prints per speed: episodes with a true detection within the limit, the mean time to the
first one, and the mean fraction of the steps after it with the evader in some robot's view.
``--assume static`` replaces the team's assumed motion (random walk at the evader's speed) by
a static target, to show what that assumption costs.

Usage: ``python benchmarks/bench_evasive.py [--episodes N] [--workers W] [--speeds 0.25,0.5,1]``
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
from teamsearch.sim.specs import MotionSpec

SCENARIO = "evasive-25m-3r-v1"


def episode(args: tuple[float, str, int]) -> tuple[float | None, float | None]:
    """``(time to the first true detection or None, fraction in view after it or None)``."""
    speed, assume, seed = args
    spec = get_scenario(SCENARIO)
    spec = dataclasses.replace(spec, target=dataclasses.replace(spec.target, speed_mps=speed))
    if assume == "static":
        spec = dataclasses.replace(spec, belief_motion=MotionSpec("static"))
    else:
        spec = dataclasses.replace(spec, belief_motion=MotionSpec("random-walk",
                                                                  speed_sigma_mps=speed))
    sim = Simulator(spec, "hierarchical", seed)
    first: float | None = None
    after = seen = 0
    frame = spec.true_map.frame
    while not sim.done:
        info = sim.step()
        if first is None and info.detected:
            first = info.time_s
        if first is not None:
            cell = frame.point_to_cell(*sim.target_xy)
            after += 1
            seen += any(bool(np.any((o.cells[:, 0] == cell[0]) & (o.cells[:, 1] == cell[1])))
                        for o in sim.last_observations)
    return first, (seen / after if after else None)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--speeds", default="0.25,0.5,1.0")
    parser.add_argument("--assume", choices=["random-walk", "static"], default="random-walk")
    args = parser.parse_args(argv)
    print("\n".join(machine_lines()))
    print(f"{SCENARIO}, team assumes {args.assume}, {args.episodes} episodes per speed")
    print("| evader speed (x robots') | found within 300 s | mean time to find | "
          "in view after the find (mean, min) | wall |")
    print("|---|---|---|---|---|")
    with ProcessPoolExecutor(args.workers) as pool:
        for speed in (float(v) for v in args.speeds.split(",")):
            t0 = time.perf_counter()
            res = list(pool.map(episode, [(speed, args.assume, s) for s in range(args.episodes)]))
            found = [t for t, _ in res if t is not None]
            kept = [f for _, f in res if f is not None]
            print(f"| {speed:g} | {len(found)}/{len(res)} | "
                  f"{statistics.mean(found) if found else float('nan'):.1f} s | "
                  f"{statistics.mean(kept) if kept else float('nan'):.0%}, "
                  f"{min(kept) if kept else float('nan'):.0%} | "
                  f"{time.perf_counter() - t0:.0f} s |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
