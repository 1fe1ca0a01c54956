"""Ablation of the default planner's levers on the TUNE half of the quality split.

Each row is a planner configuration (cumulative: a row adds one lever to the one above),
run on the same paired episodes as the two frontier baselines: 3 robots starting together
at one seeded entry point (the scenarios' ``start: {mode: entry}``), a static target drawn
at least 5 m away, 400 s limit. Per world the mean, median
and p90 of the time to find (an episode that ends without a find counts its end time) are
divided by the best of nearest-frontier and coordinated-frontier on the same seeds; the
table shows the geometric mean of those ratios over the worlds, the per-world mean ratio,
and the episodes that ended ``exhausted`` or without a find.

Tune worlds (the fixed split of the quality suite): HouseExpo 1eb932/4244ce/4fe59c,
turtlebot3_world (its TurtleBot3 robots), nav2 depot, the paper's 13 m world.

Run: ``.venv/bin/python benchmarks/bench_ablation.py [--quick] [--episodes N] [--workers W]``
(``--quick``: 4 worlds × 8 episodes).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from _machine import machine_line

HOUSE = "floorplans/houseexpo_png/"
WORLDS: dict[str, dict[str, Any]] = {
    "he-1eb932": {"world": {"data_map": HOUSE + "1eb932a28c3b80449c06b59a35fbf549.png"},
                  "resolution_m": 0.1},
    "he-4244ce": {"world": {"data_map": HOUSE + "4244ce9026a4eb5e1dff61d805612849.png"},
                  "resolution_m": 0.1},
    "he-4fe59c": {"world": {"data_map": HOUSE + "4fe59c031b761e642e2e1d66b0c68dcc.png"},
                  "resolution_m": 0.1},
    "tb3-world": {"world": {"data_map": "rosmaps/turtlebot3_world/map.yaml"},
                  "agent_defaults": {"max_speed_mps": 0.22, "max_yaw_rate_rps": 2.0,
                                     "max_accel_mps2": 1.0, "radius_m": 0.1,
                                     "fov_half_width_m": 0.8, "range_m": 1.5}},
    "depot": {"world": {"data_map": "rosmaps/nav2_bringup/depot.yaml"}},
    "paper-13m": {"world": {"builtin": "paper-13m"},
                  "agent_defaults": {"max_speed_mps": 1.0, "fov_half_width_m": 2.0,
                                     "range_m": 3.0}},
}
QUICK = ("he-1eb932", "he-4fe59c", "depot", "paper-13m")
BASELINES = ("nearest-frontier", "coordinated-frontier")

# (label, planner, PlannerConfig overrides): cumulative rows, the paper preset first
PAPER_OFF = {"distinct_goals": False, "fallback": False, "allocation_share": 1.0,
             "utility": "difference", "objective": "occupancy"}
FIX = {**PAPER_OFF, "distinct_goals": True, "fallback": True}
ROWS: list[tuple[str, str, dict[str, Any]]] = [
    ("paper (Algorithm 1 as before)", "paper", {}),
    ("+ distinct goals, never give up", "hierarchical", FIX),
    ("+ objective: target (belief × Pd)", "hierarchical", {**FIX, "objective": "target"}),
    ("+ speed-aware allocation = hierarchical (default)", "hierarchical", {}),
    ("(tried) default + information per second", "hierarchical", {"utility": "rate"}),
    ("(tried) default, allocation share 0.3", "hierarchical", {"allocation_share": 0.3}),
]

_SPECS: dict[tuple[str, int], Any] = {}


def base_spec(world: str, agents: int) -> Any:
    from teamsearch.sim.loading import scenario_from_dict

    key = (world, agents)
    if key not in _SPECS:
        d: dict[str, Any] = {"id": f"ablation-{world}", "agents_count": agents,
                             "target": {"motion": "static"},
                             "start": {"mode": "entry", "min_target_distance_m": 5.0},
                             "mode": "one-time", "dt_s": 0.2, "replan_period_s": 2.0,
                             "max_time_s": 400}
        d.update(WORLDS[world])
        _SPECS[key] = scenario_from_dict(d, source=world)
    return _SPECS[key]


def run_one(task: tuple[str, int, str, str, dict[str, Any] | None, int]) -> dict[str, Any]:
    from teamsearch.planning import make_planner
    from teamsearch.sim import Simulator

    world, agents, label, name, overrides, seed = task
    spec = base_spec(world, agents)
    cfg = dataclasses.replace(spec.planner, **(overrides or {}))
    res = Simulator(spec, make_planner(name, cfg), seed).run()
    t = res.time_to_find_s if res.found else res.sim_time_s
    return {"world": world, "label": label, "seed": seed, "T": float(t), "found": res.found,
            "end": res.end_reason, "plan_ms": float(np.median(res.plan_ms))
            if len(res.plan_ms) else 0.0}


def table(rows: list[dict[str, Any]], labels: list[str]) -> str:
    by: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        by[(r["world"], r["label"])].append(r)
    worlds = sorted({r["world"] for r in rows})

    def stats(w: str, lab: str) -> tuple[float, float, float]:
        t = np.array([r["T"] for r in by[(w, lab)]])
        return float(t.mean()), float(np.median(t)), float(np.percentile(t, 90))

    def gm(x: list[float]) -> float:
        return float(np.exp(np.mean(np.log(x))))

    head = ("| planner | mean | median | p90 | " + " | ".join(worlds)
            + " | exhausted | not found |")
    out = [head, "|" + "---|" * (6 + len(worlds))]
    for lab in labels:
        ratios: list[list[float]] = [[], [], []]
        per_world = []
        for w in worlds:
            s = stats(w, lab)
            best = [min(stats(w, b)[k] for b in BASELINES) for k in range(3)]
            for k in range(3):
                ratios[k].append(s[k] / best[k])
            per_world.append(f"{s[0]:.1f} s ({s[0] / best[0]:.2f})")
        exh = sum(r["end"] == "exhausted" for w in worlds for r in by[(w, lab)])
        miss = sum(not r["found"] for w in worlds for r in by[(w, lab)])
        out.append(f"| {lab} | {gm(ratios[0]):.2f} | {gm(ratios[1]):.2f} | "
                   f"{gm(ratios[2]):.2f} | " + " | ".join(per_world) + f" | {exh} | {miss} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--episodes", type=int, default=None)
    ap.add_argument("--seed0", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--agents", type=int, default=3)
    ap.add_argument("--rows", default="all", help="comma-separated row numbers (0 = paper)")
    a = ap.parse_args(argv)
    worlds = list(QUICK if a.quick else WORLDS)
    n = a.episodes or (8 if a.quick else 16)
    picked = ROWS if a.rows == "all" else [ROWS[int(i)] for i in a.rows.split(",")]
    variants = [(b, b, None) for b in BASELINES] + picked
    tasks = [(w, a.agents, lab, name, ov, s) for w in worlds
             for s in range(a.seed0, a.seed0 + n) for lab, name, ov in variants]
    t0 = time.time()
    with ProcessPoolExecutor(a.workers) as ex:
        rows = list(ex.map(run_one, tasks, chunksize=1))
    print(machine_line())
    print(f"{len(rows)} episodes ({n} per world and planner, {a.agents} robots, entry start) "
          f"in {time.time() - t0:.0f} s\n")
    print(table(rows, [lab for lab, _, _ in picked]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
