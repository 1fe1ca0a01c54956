"""One planner knob at a time, paired with a finished ``teamsearch bench`` run.

Re-runs the ``hierarchical`` episodes of a bench's ``results.csv`` (same scenarios, same
seeds: the same entry, starts and target) with ``PlannerConfig`` overrides, and compares each
world's mean and p90 time to find with the best of nearest-frontier and coordinated-frontier
on those seeds (geometric mean over the worlds; < 1 = faster). An episode that ends without a
find counts its end time. Use it on a TUNE-half run only.

Run: ``.venv/bin/python benchmarks/bench_knobs.py runs/tune6 horizon_s=20 travel_cost_weight=2``
(each ``key=value`` is one variant; ``a=1,b=2`` sets two fields together; ``spec.key=value``
sets a ``ScenarioSpec`` field instead, e.g. ``spec.replan_period_s=1``).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import time
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from _machine import machine_line

BASELINES = ("nearest-frontier", "coordinated-frontier")


def _time(row: dict[str, str]) -> float:
    return float(row["time_to_find_s"] if row["found"] == "true" else row["sim_time_s"])


def _episode(task: tuple[str, int, dict[str, Any]]) -> tuple[str, float]:
    from teamsearch.experiments.episode import resolve_scenario
    from teamsearch.sim.simulator import Simulator

    ref, seed, overrides = task
    spec = resolve_scenario(ref)
    scenario = {k[len("spec."):]: v for k, v in overrides.items() if k.startswith("spec.")}
    planner = {k: v for k, v in overrides.items() if not k.startswith("spec.")}
    spec = dataclasses.replace(spec, planner=dataclasses.replace(spec.planner, **planner),
                               **scenario)
    summary = Simulator(spec, "hierarchical", seed).run().to_summary()
    return ref, float(summary["time_to_find_s"] if summary.get("found")
                      else summary["sim_time_s"])


def _variant(text: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for part in text.split(","):
        key, _, value = part.partition("=")
        try:
            out[key] = json.loads(value)  # numbers, true/false, null
        except ValueError:
            out[key] = value  # a bare word: objective=target
    return out


def _ratios(times: dict[str, list[float]], base: dict[str, dict[str, list[float]]]
            ) -> tuple[float, float]:
    gm = []
    for ref, t in times.items():
        best = min(np.mean(base[ref][b]) for b in BASELINES)
        best90 = min(np.percentile(base[ref][b], 90) for b in BASELINES)
        gm.append((np.mean(t) / best, np.percentile(t, 90) / best90))
    a = np.array(gm)
    return math.exp(np.log(a[:, 0]).mean()), math.exp(np.log(a[:, 1]).mean())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("bench_dir", type=Path, help="a `teamsearch bench --out` folder")
    ap.add_argument("variants", nargs="+", help="key=value[,key=value] PlannerConfig overrides")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    print(machine_line())
    rows = list(csv.DictReader((args.bench_dir / "results.csv").open()))
    base: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        base[r["scenario"]][r["planner"]].append(_time(r))
    mine = [(r["scenario"], int(r["seed"])) for r in rows if r["planner"] == "hierarchical"]
    default = {ref: p["hierarchical"] for ref, p in base.items()}
    print(f"{'variant':40s} mean ratio  p90 ratio  ({len(mine)} episodes, {len(base)} worlds)")
    print(f"{'default (from the bench)':40s} {_ratios(default, base)[0]:10.3f}  "
          f"{_ratios(default, base)[1]:9.3f}")
    for text in args.variants:
        overrides = _variant(text)
        t0 = time.perf_counter()
        with ProcessPoolExecutor(args.workers) as ex:
            out = list(ex.map(_episode, [(ref, seed, overrides) for ref, seed in mine]))
        times: dict[str, list[float]] = defaultdict(list)
        for ref, t in out:
            times[ref].append(t)
        m, p = _ratios(times, base)
        print(f"{text:40s} {m:10.3f}  {p:9.3f}  ({time.perf_counter() - t0:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
