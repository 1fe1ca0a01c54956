"""Where the sweep factor goes: new, own-revisited and other-revisited view area, and transit.

Replays episodes of a suite's worlds (3 robots, entry start) and, for every robot and step,
splits the cells that entered its view (those it did not see the step before) into new to the
team, seen before by the same robot, and seen before only by others, each as a fraction of
the ideal strip 2a × distance. Over windows of 1 s per robot (a coarse grid adds a column of
cells only every few steps), the distance driven while less than a tenth of the ideal strip
was new is *transit* (driving through known space), under 0.6 *partial*, the rest *full*.

Run: ``.venv/bin/python benchmarks/bench_sweep_split.py --split tune --episodes 3 \\
    --planners hierarchical,coordinated-frontier``
"""

from __future__ import annotations

import argparse
import math
from collections import Counter

import numpy as np

from _machine import machine_line
from teamsearch.experiments.episode import resolve_scenario
from teamsearch.experiments.suites import get_suite
from teamsearch.experiments.warmup import warm_up
from teamsearch.planning.region import reachable_region
from teamsearch.sim.simulator import Simulator
from teamsearch.sim.specs import agent_footprints

WINDOW_S = 1.0


def replay(ref: str, planner: str, seed: int) -> Counter[str]:
    """Area (m²) and distance (m) sums of one episode."""
    spec = resolve_scenario(ref, 3)
    sim = Simulator(spec, planner, seed)
    frame = spec.true_map.frame
    cell_m2 = frame.resolution_m ** 2
    region = (reachable_region(spec.true_map, *agent_footprints(spec.agents),
                               spec.agents_start_cell_hint()) & spec.true_map.passable())
    n = len(sim.robots)
    team = np.zeros(frame.shape, dtype=bool)
    own = [np.zeros(frame.shape, dtype=bool) for _ in range(n)]
    before = [np.zeros(frame.shape, dtype=bool) for _ in range(n)]
    window = [[0.0, 0.0, 0.0] for _ in range(n)]  # distance, ideal, new
    steps_per_window = max(1, round(WINDOW_S / spec.dt_s))
    out: Counter[str] = Counter()

    def close(i: int) -> None:
        d, ideal, new = window[i]
        if d > 1e-9:
            frac = new / ideal
            out["transit" if frac < 0.1 else "partial" if frac < 0.6 else "full"] += d
        window[i] = [0.0, 0.0, 0.0]

    step = 0
    while not sim.done:
        prev = [(r.state.x_m, r.state.y_m) for r in sim.robots]
        sim.step()
        step += 1
        for i, (robot, obs) in enumerate(zip(sim.robots, sim.last_observations)):
            view = np.zeros(frame.shape, dtype=bool)
            view[obs.cells[:, 0], obs.cells[:, 1]] = True
            view &= region
            entered = view & ~before[i]
            new = entered & ~team
            ds = math.hypot(robot.state.x_m - prev[i][0], robot.state.y_m - prev[i][1])
            ideal = 2.0 * robot.spec.fov_half_width_m * ds
            out["distance"] += ds
            out["ideal"] += ideal
            out["entered"] += entered.sum() * cell_m2
            out["new"] += new.sum() * cell_m2
            out["own"] += (entered & team & own[i]).sum() * cell_m2
            out["other"] += (entered & team & ~own[i]).sum() * cell_m2
            w = window[i]
            w[0] += ds
            w[1] += ideal
            w[2] += new.sum() * cell_m2
            team |= view
            own[i] |= view
            before[i] = view
            if step % steps_per_window == 0:
                close(i)
    for i in range(n):
        close(i)
    return out


def _row(name: str, c: Counter[str]) -> str:
    ideal, dist = max(c["ideal"], 1e-9), max(c["distance"], 1e-9)
    return (f"| {name} | {c['entered'] / ideal:.2f} | {c['new'] / ideal:.2f} | "
            f"{c['own'] / ideal:.2f} | {c['other'] / ideal:.2f} | {c['transit'] / dist:.2f} | "
            f"{c['partial'] / dist:.2f} | {c['full'] / dist:.2f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", default="quality-v1")
    ap.add_argument("--split", choices=("tune", "report"), default="tune")
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--planners", default="hierarchical,coordinated-frontier")
    args = ap.parse_args()
    print(machine_line())
    warm_up()
    suite = get_suite(args.suite)
    worlds = [w for w in suite.worlds if w.split == args.split]
    print(f"{len(worlds)} worlds x {args.episodes} episodes, 3 robots, entry start; fractions of "
          "2a x distance (view area) and of the distance driven (transit/partial/full)")
    print("| planner / world | entered | new | own before | others before | transit | "
          "partial | full |")
    print("|---|---|---|---|---|---|---|---|")
    for planner in args.planners.split(","):
        total: Counter[str] = Counter()
        for w in worlds:
            c: Counter[str] = Counter()
            for k in range(args.episodes):
                c.update(replay(f"{args.suite}/{w.name}/entry", planner, args.seed + k))
            total.update(c)
            print(_row(f"{planner} / {w.name}", c), flush=True)
        print(_row(f"**{planner} / all**", total), flush=True)


if __name__ == "__main__":
    main()
