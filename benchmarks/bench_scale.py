"""Warehouse scale: belief prediction on 1000², a 100-robot team plan, 50 robots simulated.

Run: ``.venv/bin/python benchmarks/bench_scale.py [--quick]``.

(a) ``TargetBelief.predict`` with walls on 1000 × 1000 cells at 0.1 m (200 random rectangles),
    random walk 0.5 m/s, dt 0.1 s (the world-model benchmark's case, 25× the cells): median wall
    and CPU (``time.thread_time``) ms. Target ≤ 20 ms.
(b) One team plan of 100 robots (hierarchical planner, default config) on the nav2 warehouse map
    (1006 × 1674 cells at 0.03 m), inside a :class:`~teamsearch.sim.simulator.Simulator` after its
    first plan: median wall and CPU ms of ``Simulator.replan``. Target ≤ 250 ms median.
(c) The simulator with 50 robots on the warehouse: simulated seconds per wall second over a run
    of ``--sim-s`` simulated seconds (sensing, fusion, control and replanning). Target ≥ 10×.

All after :func:`teamsearch.experiments.warmup.warm_up`, so no compile time is counted.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from _machine import machine_lines
from teamsearch.belief import RandomWalkMotion, TargetBelief
from teamsearch.experiments.episode import resolve_scenario
from teamsearch.experiments.warmup import warm_up
from teamsearch.geometry import Frame
from teamsearch.sim.simulator import Simulator

WAREHOUSE = Path(__file__).resolve().parents[2] / "shared/data/rosmaps/nav2_bringup/warehouse.yaml"


def _times(fn, n: int) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    wall, cpu = [], []
    for _ in range(n):
        t0, c0 = time.perf_counter(), time.thread_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
    return float(np.median(wall) * 1e3), float(np.median(cpu) * 1e3)


def belief_predict(reps: int) -> str:
    rng = np.random.default_rng(3)
    n = 1000
    frame = Frame(0.0, 0.0, 0.1, n, n)
    occ = np.zeros((n, n), dtype=bool)
    for _ in range(200):
        r, c = rng.integers(0, n, 2)
        occ[r : r + rng.integers(2, 60), c : c + rng.integers(2, 60)] = True
    belief = TargetBelief.uniform(frame, ~occ)
    motion = RandomWalkMotion(0.5)
    belief.predict(0.1, motion, occ)
    wall, cpu = _times(lambda: belief.predict(0.1, motion, occ), reps)
    ok = "met" if wall <= 20 else "NOT met"
    return (f"| (a) TargetBelief.predict with walls, 1000×1000 | {wall:.1f} | {cpu:.1f} "
            f"| ≤ 20 ms: {ok} |")


def _warehouse(agents: int) -> Simulator:
    """A hierarchical-planner simulation of ``agents`` default robots on the warehouse map."""
    return Simulator(resolve_scenario(str(WAREHOUSE), agents=agents), "hierarchical", 0)


def team_plan(reps: int) -> str:
    sim = _warehouse(100)
    spec = sim.spec
    wall, cpu = _times(lambda: sim.replan("bench"), reps)
    ok = "met" if wall <= 250 else "NOT met"
    return (f"| (b) team plan, 100 robots, warehouse {spec.true_map.shape[0]}×"
            f"{spec.true_map.shape[1]} | {wall:.0f} | {cpu:.0f} | ≤ 250 ms median: {ok} |")


def simulate(sim_s: float) -> str:
    sim = _warehouse(50)
    t0 = time.perf_counter()
    start = sim.time_s
    while sim.time_s - start < sim_s and not sim.done:
        sim.step()
    wall = time.perf_counter() - t0
    factor = (sim.time_s - start) / wall
    ok = "met" if factor >= 10 else "NOT met"
    return (f"| (c) simulator, 50 robots, warehouse ({sim.time_s - start:.1f} simulated s) "
            f"| {wall * 1e3:.0f} total | | {factor:.1f}× real time, target ≥ 10×: {ok} |")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions")
    parser.add_argument("--sim-s", type=float, default=10.0, help="simulated seconds for (c)")
    args = parser.parse_args(argv)
    warm_up()
    lines = ["## Warehouse scale", "", *machine_lines(), "",
             "| case | wall ms (median) | CPU ms (median) | target |", "|---|---|---|---|"]
    print("\n".join(lines), flush=True)
    for row in (belief_predict(5 if args.quick else 20), team_plan(3 if args.quick else 7),
                simulate(args.sim_s)):
        print(row, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
