"""Paired A/B comparison of planner or simulator variants on the same episodes.

Every variant runs the same (world, seed) episodes — the same entry, starts and target — and
the script prints, per world, the mean time to find of each variant, and over worlds the
geometric mean of the per-world ratio of means against the FIRST variant with a 95 % paired
bootstrap interval (episodes resampled within each world, the same resample for both
variants), plus the time decomposition (speed, sweep, order) of each variant. A change is
beyond the noise when the interval excludes 1. An episode that ends without a find counts its
end time.

Run: ``.venv/bin/python benchmarks/bench_paired.py --split tune --episodes 20 \\
    base "turn:planner.turn_cost=true"``
Each variant is ``NAME`` (no overrides) or ``NAME:key=value[,key=value]`` with keys
``planner.<PlannerConfig field>``, ``control.<ControlSpec field>``, ``search.<SearchSpec
field>``, ``spec.<ScenarioSpec field>`` or ``team.speed_factors=f1/f2/...`` (a mixed
team: robot k at f_k of its top speed, to tune speed-aware allocation on the tune half);
``--planner`` names the planner (a variant may set
``planner=NAME`` instead).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from _machine import machine_line

Task = tuple[str, int, int, str, dict[str, Any]]


def _episode(task: Task) -> tuple[str, str, int, dict[str, float]]:
    from teamsearch.experiments.episode import resolve_scenario
    from teamsearch.experiments.warmup import warm_up
    from teamsearch.sim.simulator import Simulator

    ref, agents, seed, name, overrides = task
    warm_up()
    spec = resolve_scenario(ref, agents)
    groups: dict[str, dict[str, Any]] = defaultdict(dict)
    planner = overrides.get("planner", "hierarchical")
    patches = []
    for key, value in overrides.items():
        if key.startswith("mod."):  # experiments only: a module constant, restored after
            import importlib

            path, _, attr = key[4:].rpartition(".")
            module = importlib.import_module(path)
            patches.append((module, attr, getattr(module, attr)))
            setattr(module, attr, value)
        elif "." in key:
            head, _, field = key.partition(".")
            groups[head][field] = value
    changes: dict[str, Any] = dict(groups.pop("spec", {}))
    text = groups.pop("team", {}).get("speed_factors")
    if text is not None:
        # a mixed team: robot k drives at factors[k] of its top speed
        factors = [float(f) for f in str(text).split("/")]
        agents = spec.agents
        if len(factors) != len(agents):
            raise SystemExit(f"team.speed_factors: {len(factors)} factors for {len(agents)} "
                             "robots")
        changes["agents"] = tuple(dataclasses.replace(a, max_speed_mps=a.max_speed_mps * f)
                                  for a, f in zip(agents, factors, strict=True))
    for head, fields in groups.items():
        changes[head] = dataclasses.replace(getattr(spec, head), **fields)
    spec = dataclasses.replace(spec, **changes)
    t0 = time.process_time()
    try:
        result = Simulator(spec, planner, seed).run()
    finally:
        for module, attr, old in patches:
            setattr(module, attr, old)
    cpu = time.process_time() - t0
    d = result.decomposition
    t = result.time_to_find_s if result.found else result.sim_time_s
    out = {"time": float(t), "found": float(result.found), "cpu_s": cpu,
           **({} if d is None else d.to_dict())}
    return ref, name, seed, out


def _variant(text: str, default_planner: str) -> tuple[str, dict[str, Any]]:
    name, _, rest = text.partition(":")
    out: dict[str, Any] = {"planner": default_planner}
    for part in filter(None, rest.split(",")):
        key, _, value = part.partition("=")
        try:
            out[key] = json.loads(value)
        except ValueError:
            out[key] = value
    return name, out


def _geo_ratio(t: dict[str, dict[str, np.ndarray]], a: str, b: str,
               idx: dict[str, np.ndarray] | None = None) -> float:
    logs = []
    for ref, by in t.items():
        i = slice(None) if idx is None else idx[ref]
        logs.append(math.log(by[b][i].mean() / by[a][i].mean()))
    return math.exp(float(np.mean(logs)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("variants", nargs="+", help="NAME[:key=value,...]; the first is the base")
    ap.add_argument("--suite", default="quality-v1")
    ap.add_argument("--split", default="tune", choices=("tune", "report"))
    ap.add_argument("--worlds", default="", help="comma-separated world names (default all)")
    ap.add_argument("--agents", type=int, default=3)
    ap.add_argument("--start", default="entry")
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0, help="first episode seed")
    ap.add_argument("--planner", default="hierarchical")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--resamples", type=int, default=2000)
    args = ap.parse_args()
    from teamsearch.experiments.suites import get_suite

    suite = get_suite(args.suite)
    worlds = [w for w in suite.worlds if w.split == args.split
              and (not args.worlds or w.name in args.worlds.split(","))]
    refs = [f"{args.suite}/{w.name}/{args.start}" for w in worlds]
    variants = [_variant(v, args.planner) for v in args.variants]
    seeds = [args.seed + k for k in range(args.episodes)]
    tasks: list[Task] = [(ref, args.agents, s, name, ov) for ref in refs for s in seeds
                         for name, ov in variants]
    print(machine_line())
    print(f"{len(refs)} worlds x {len(seeds)} episodes x {len(variants)} variants, "
          f"{args.agents} robots, {args.start} start, {args.workers} workers", flush=True)
    t0 = time.perf_counter()
    res: dict[str, dict[str, dict[int, dict[str, float]]]] = defaultdict(
        lambda: defaultdict(dict))
    with ProcessPoolExecutor(args.workers) as ex:
        for k, (ref, name, seed, out) in enumerate(ex.map(_episode, tasks, chunksize=1)):
            res[ref][name][seed] = out
            if (k + 1) % max(1, len(tasks) // 10) == 0:
                print(f"  {k + 1}/{len(tasks)} episodes, {time.perf_counter() - t0:.0f} s",
                      flush=True)
    wall = time.perf_counter() - t0
    names = [n for n, _ in variants]
    times = {ref: {n: np.array([res[ref][n][s]["time"] for s in seeds]) for n in names}
             for ref in refs}
    head = f"{'world':14s}" + "".join(f"{n:>12s}" for n in names)
    print(head)
    for ref, w in zip(refs, worlds, strict=True):
        print(f"{w.name:14s}" + "".join(f"{times[ref][n].mean():12.1f}" for n in names))
    rng = np.random.default_rng(0)
    base = names[0]
    print(f"\nratio of means vs {base} (geometric mean over worlds), 95 % paired bootstrap:")
    for n in names:
        found = sum(res[ref][n][s]["found"] for ref in refs for s in seeds)
        cpu = sum(res[ref][n][s]["cpu_s"] for ref in refs for s in seeds)
        pooled = []
        for key in ("speed", "sweep", "order"):
            vals = []
            for ref in refs:
                rows = [res[ref][n][s] for s in seeds]
                ts, dr = sum(r["time_s"] for r in rows), sum(r["driven_m"] for r in rows)
                sw, se = sum(r["swept_m2"] for r in rows), sum(r["seen_m2"] for r in rows)
                ratio = float(np.mean([r["time_ratio"] for r in rows]))
                sp = dr / (ts * rows[0]["top_speed_mps"])
                vals.append({"speed": sp, "sweep": se / sw, "order": ratio * sp * se / sw}[key])
            pooled.append(math.exp(float(np.mean(np.log(vals)))))
        line = (f"{n:12s} found {int(found)}/{len(refs) * len(seeds)}  speed {pooled[0]:.3f}"
                f"  sweep {pooled[1]:.3f}  order {pooled[2]:.3f}  cpu/episode "
                f"{cpu / (len(refs) * len(seeds)):.2f} s")
        if n != base:
            r = _geo_ratio(times, base, n)
            boot = [_geo_ratio(times, base, n, {ref: rng.integers(0, len(seeds), len(seeds))
                                                for ref in refs})
                    for _ in range(args.resamples)]
            lo, hi = np.percentile(boot, [2.5, 97.5])
            verdict = "better" if hi < 1 else "worse" if lo > 1 else "within noise"
            line += f"  ratio {r:.3f} [{lo:.3f}, {hi:.3f}] {verdict}"
        print(line)
    print(f"\n{len(tasks)} episodes in {wall:.0f} s wall", flush=True)


if __name__ == "__main__":
    main()
