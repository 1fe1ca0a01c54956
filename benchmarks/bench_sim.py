"""Simulator benchmark: per-step cost, its growth, episodes/s, and the paper's search-time claim.

Run: ``.venv/bin/python benchmarks/bench_sim.py [--quick] [--write] [--sections a,b,c,d]``.

(a) One simulation step — sense + fuse + control, NO replanning — for 10 robots on a
    200 × 200 map (20 m × 20 m at 0.1 m, rectangular obstacles), every robot driving (a robot
    that reaches its goal is given a new path between timed steps, untimed). Target ≤ 5 ms.
    With the split into the per-robot pieces (ray sensor, DWA) and the team fusion.
(b) Growth: the same step for 1, 3, 10, 20 robots on 200 × 200 and for 10 robots on
    100 × 100, 200 × 200, 400 × 400 maps (side by side in one run, as ratios to the base).
(c) Episodes/s of the paper's scenarios with the hierarchical planner, one process.
(d) Search time on the 13 m scenario with 1, 2 and 3 robots, paired seeds (the same seed gives
    the same target; robots added in rank order): does adding a second robot more than halve
    the time to find, as the paper claims?
(e) Episode throughput: episodes per CPU-second of 3-robot HouseExpo house episodes (quality-v1
    entry cells, hierarchical planner, as ``teamsearch bench`` runs them), each round in a fresh
    process after ``warm_up``; with ``--baseline DIR`` (another checkout, e.g. a ``git worktree``
    of an older commit) the two trees take turns, round by round, and the episodes' summaries
    (minus wall-clock fields) must be identical.
(f) Where a step's CPU goes, 50 robots on the nav2 warehouse (1006 × 1674 cells at 0.03 m):
    ray casts, map update, searched layer and missed looks, belief, DWA, replanning; with
    ``--baseline DIR`` side by side with the other tree.

``--write`` stores the markdown in ``benchmarks/results/sim.md`` (temp file + rename).
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from _machine import machine_lines
from teamsearch.sim import ScenarioSpec, Simulator, get_scenario, run_episode, scenario_from_dict
from teamsearch.sim.simulator import Robot

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results" / "sim.md"
STEP_TARGET_MS = 5.0


def square_world(side_cells: int, robots: int, resolution_m: float = 0.1) -> ScenarioSpec:
    """A side × side world with a regular pattern of rectangular obstacles."""
    side = side_cells * resolution_m
    obstacles = []
    step = side / 4
    for i in range(4):
        for j in range(4):
            x, y = (i + 0.35) * step, (j + 0.35) * step
            obstacles.append({"x_min_m": x, "y_min_m": y, "x_max_m": x + 0.3 * step,
                              "y_max_m": y + 0.2 * step})
    return scenario_from_dict({
        "id": f"bench-{side_cells}-{robots}r",
        "world": {"boundary": {"x_min_m": 0.0, "y_min_m": 0.0, "x_max_m": side,
                               "y_max_m": side}, "obstacles": obstacles},
        "resolution_m": resolution_m, "agents_count": robots, "max_time_s": 1e5,
        "agent_defaults": {"detection_probability": 0.01},
        "dt_s": 0.1, "replan_period_s": 1e5,
    }, source="bench")


def _timed_step(sim: Simulator) -> float:
    """Seconds of one ``step(replan=False)``; untimed upkeep keeps every robot driving."""
    if any(_idle(r) for r in sim.robots):
        sim.replan("bench")
    while sim.done:  # found, or nothing left to explore: start another episode
        sim.reset(seed=sim.seed + 1)
    t0 = time.perf_counter()
    sim.step(replan=False)
    return time.perf_counter() - t0


def step_costs_ms(specs: dict[Any, ScenarioSpec], steps: int, block: int = 10) -> dict[Any, float]:
    """Median wall time (ms) of ``Simulator.step(replan=False)`` for each spec, with every
    robot driving; the specs take turns in blocks of ``block`` steps so that all of them see
    the same machine load (the comparison is side by side)."""
    sims = {k: Simulator(spec, "nearest-frontier", 0) for k, spec in specs.items()}
    for sim in sims.values():
        for _ in range(10):  # warm-up: JIT and caches
            _timed_step(sim)
    times: dict[Any, list[float]] = {k: [] for k in sims}
    for _ in range(max(1, steps // block)):
        for k, sim in sims.items():
            times[k].extend(_timed_step(sim) for _ in range(block))
    return {k: 1000.0 * statistics.median(v) for k, v in times.items()}


def _idle(robot: Robot) -> bool:
    mode = getattr(robot.controller, "mode", "track")
    return mode in ("idle", "arrived")


def piece_costs_ms(spec: ScenarioSpec, reps: int) -> dict[str, float]:
    """Median per-call cost of the pieces of one step, for the robots of ``spec``."""
    from teamsearch.control.clearance import ClearanceField

    sim = Simulator(spec, "nearest-frontier", 0)
    for _ in range(20):
        if not sim.done:
            sim.step(replan=False)
    frame = spec.true_map.frame
    xy = np.array([[r.state.x_m, r.state.y_m] for r in sim.robots])
    out: dict[str, list[float]] = {"sense (per robot)": [], "DWA (per robot)": [],
                                   "grid + belief fusion (team)": [],
                                   "clearance field rebuild": []}
    blocking = ~spec.true_map.passable()
    for _ in range(reps):
        t0 = time.perf_counter()
        obs = [rb.sensor.sense(blocking, frame, rb.state.x_m, rb.state.y_m, [[0.5, 0.5]],
                               rb.rng, agent=rb.name) for rb in sim.robots]
        out["sense (per robot)"].append((time.perf_counter() - t0) / len(sim.robots))
        t0 = time.perf_counter()
        for i, rb in enumerate(sim.robots):
            rb.controller.command(rb.state, sim.clearance, np.delete(xy, i, axis=0))
        out["DWA (per robot)"].append((time.perf_counter() - t0) / len(sim.robots))
        t0 = time.perf_counter()
        sim.grid_map.update(np.concatenate([o.cells for o in obs]),
                            np.concatenate([o.occupied for o in obs]))
        sim.belief.update(obs, sim.clearance.occupied)
        out["grid + belief fusion (team)"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        ClearanceField.from_occupied(frame, sim.clearance.occupied)
        out["clearance field rebuild"].append(time.perf_counter() - t0)
    return {k: 1000.0 * statistics.median(v) for k, v in out.items()}


def section_step(quick: bool) -> list[str]:
    steps = 60 if quick else 200
    spec = square_world(200, 10)
    ms = step_costs_ms({0: spec}, steps)[0]
    pieces = piece_costs_ms(spec, 20 if quick else 60)
    met = "met" if ms <= STEP_TARGET_MS else "NOT met"
    lines = ["### (a) One step, 10 robots, 200 × 200 cells (sense + fuse + control, no replanning)",
             "", f"median {ms:.2f} ms per step over {steps} steps — target ≤ {STEP_TARGET_MS} ms: "
             f"**{met}**", "", "| piece | median ms |", "|---|---|"]
    lines += [f"| {k} | {v:.3f} |" for k, v in pieces.items()]
    return [*lines, ""]


def section_growth(quick: bool) -> list[str]:
    steps = 40 if quick else 120
    cases = ((1, 200), (3, 200), (10, 200), (20, 200), (10, 100), (10, 400))
    ms = step_costs_ms({case: square_world(case[1], case[0]) for case in cases}, steps)
    base = ms[(10, 200)]
    lines = ["### (b) How the step cost grows (ratio to 10 robots on 200 × 200; the cases take "
             "turns in blocks of 10 steps)", "",
             "| robots | map cells | ms/step | ratio |", "|---|---|---|---|"]
    lines += [f"| {r} | {side} × {side} | {t:.2f} | {t / base:.2f} |"
              for (r, side), t in ms.items()]
    return [*lines, ""]


def section_episodes(quick: bool) -> list[str]:
    plan = [("paper-13m-1r-v1", 5), ("paper-13m-2r-v1", 5), ("paper-13m-3r-v1", 5),
            ("paper-25m-5r-v1", 3), ("paper-35m-10r-v1", 2), ("apartment-2r-v1", 3)]
    if quick:
        plan = [(s, 1) for s, _ in plan]
    lines = ["### (c) Episodes per second, hierarchical planner, one process", "",
             "| scenario | episodes | found | mean sim time s | mean wall s | episodes/s "
             "| median plan ms |", "|---|---|---|---|---|---|---|"]
    for sid, n in plan:
        spec = get_scenario(sid)
        t0 = time.perf_counter()
        res = [run_episode(spec, "hierarchical", seed) for seed in range(n)]
        wall = time.perf_counter() - t0
        plan_ms = np.concatenate([r.plan_ms for r in res])
        lines.append(
            f"| {sid} | {n} | {sum(r.found for r in res)}/{n} | "
            f"{np.mean([r.sim_time_s for r in res]):.1f} | {wall / n:.2f} | {n / wall:.2f} | "
            f"{np.median(plan_ms):.1f} |")
    return [*lines, ""]


def _ci(values: list[float]) -> tuple[float, float, float]:
    a = np.asarray(values, dtype=float)
    mean = float(a.mean())
    if len(a) < 2:
        return mean, float("nan"), float("nan")
    half = float(stats.t.ppf(0.975, len(a) - 1) * a.std(ddof=1) / math.sqrt(len(a)))
    return mean, mean - half, mean + half


PLANNER_SET: dict[str, Any] = {}
"""PlannerConfig overrides for section (d), from ``--planner-set key=value``."""


def section_search_time(quick: bool) -> list[str]:
    """Section (d) with the scenarios' planner config, then with the planner's default
    travel cost (1 bit/s) for comparison (unless ``--planner-set`` asks for something else)."""
    if PLANNER_SET:
        return _search_time(quick, dict(PLANNER_SET))
    return [*_search_time(quick, {}), *_search_time(quick, {"travel_cost_weight": 1.0})]


def _search_time(quick: bool, overrides: dict[str, Any]) -> list[str]:
    seeds = 5 if quick else 20
    results: dict[int, list[Any]] = {}
    max_t = {}
    for n in (1, 2, 3):
        spec = get_scenario(f"paper-13m-{n}r-v1")
        if overrides:
            spec = spec.with_overrides(planner=dataclasses.replace(spec.planner, **overrides))
        max_t[n] = spec.max_time_s
        results[n] = [run_episode(spec, "hierarchical", s) for s in range(seeds)]
    tuned = (f", planner overrides {overrides}" if overrides else
             f", the scenarios' planner config: travel_cost_weight "
             f"{get_scenario('paper-13m-1r-v1').planner.travel_cost_weight:g}")
    lines = [f"### (d) Search time on the 13 m scenario, 1 vs 2 vs 3 robots ({seeds} paired "
             f"seeds, hierarchical{tuned})", "",
             "Unfound episodes count at the time limit (a lower bound on their time).", "",
             "| robots | found | mean time to find s [95% CI] | median s | mean T95 s "
             "| coverage efficiency |", "|---|---|---|---|---|---|"]
    times: dict[int, list[float]] = {}
    for n, res in results.items():
        t = [r.time_to_find_s if r.found else max_t[n] for r in res]
        times[n] = t
        m, lo, hi = _ci(t)
        t95 = [r.time_to_95_coverage_s for r in res if r.time_to_95_coverage_s is not None]
        eff = [r.coverage_efficiency for r in res if r.coverage_efficiency is not None]
        lines.append(
            f"| {n} | {sum(r.found for r in res)}/{len(res)} | {m:.1f} [{lo:.1f}, {hi:.1f}] | "
            f"{statistics.median(t):.1f} | {np.mean(t95) if t95 else float('nan'):.1f} | "
            f"{np.mean(eff) if eff else float('nan'):.2f} |")
    r12 = np.mean(times[1]) / np.mean(times[2])
    r23 = np.mean(times[2]) / np.mean(times[3])
    paired = np.array(times[1]) / np.maximum(np.array(times[2]), 1e-9)
    halved = int(np.sum(paired > 2.0))
    verdict = "holds" if r12 > 2.0 else "does NOT hold"
    lines += ["", f"- mean T(1) / T(2) = **{r12:.2f}**; mean T(2) / T(3) = {r23:.2f}",
              f"- per seed, the second robot more than halved the time in {halved}/{seeds} "
              "episodes",
              f"- the paper's claim (\"adding an agent reduces the time by more than half\") "
              f"**{verdict}** here for 1 → 2 robots", ""]
    return lines


BASELINE: list[Path] = []
"""Section (e)/(f)'s other tree, from ``--baseline``."""
HOUSES = ("quality-v1/house-1eb932/entry", "quality-v1/house-5c4be7/entry")
WAREHOUSE = REPO.parent / "shared/data/rosmaps/nav2_bringup/warehouse.yaml"


def child_throughput(episodes: int) -> dict[str, Any]:
    """Run ``episodes`` seeds of every house cell here; CPU seconds and the summaries."""
    from teamsearch.experiments.episode import resolve_scenario
    from teamsearch.experiments.warmup import warm_up

    warm_up()
    summaries: list[dict[str, Any]] = []
    cpu = 0.0
    steps = 0
    for ref in HOUSES:
        spec = resolve_scenario(ref, 3)
        for seed in range(episodes):
            c0 = time.process_time()
            sim = Simulator(spec, "hierarchical", seed, record_history=True,
                            snapshot_every_steps=1 << 40, max_snapshots=2)
            summary = sim.run().to_summary()
            cpu += time.process_time() - c0
            steps += sim.steps
            summary.pop("wall_s")
            summary.pop("plan_ms")
            summaries.append(json.loads(json.dumps(summary)))
    return {"cpu_s": cpu, "episodes": episodes * len(HOUSES), "steps": steps,
            "summaries": summaries}


PARTS = (("ray casts (sensor)", "teamsearch.sensing.sensor", "RaySensor", "sense"),
         ("map update", "teamsearch.maps.logodds", "OccupancyGridMap", "update"),
         ("searched layer + missed looks", "teamsearch.session.layers", "SearchedLayer",
          "integrate"),
         ("belief correction", "teamsearch.belief.target", "TargetBelief", "update"),
         ("belief prediction", "teamsearch.belief.target", "TargetBelief", "predict"),
         ("fusion, whole (session.integrate)", "teamsearch.session.session", "SearchSession",
          "integrate"),
         ("DWA (all robots)", "teamsearch.control.controller|teamsearch.control.dwa",
          "DWAController", "command"),
         ("replanning", "teamsearch.sim.simulator", "Simulator", "_replan"),
         ("step, whole", "teamsearch.sim.simulator", "Simulator", "step"))


def child_parts(agents: int, sim_s: float) -> dict[str, Any]:
    """CPU ms per step of each part (by wrapping the callables) over ``sim_s`` simulated s."""
    import importlib

    from teamsearch.experiments.episode import resolve_scenario
    from teamsearch.experiments.warmup import warm_up

    spent: dict[str, float] = {}

    def wrap(label: str, owner: Any, name: str) -> None:
        fn = getattr(owner, name)
        spent[label] = 0.0

        def timed(*a: Any, **k: Any) -> Any:
            c0 = time.process_time()
            try:
                return fn(*a, **k)
            finally:
                spent[label] += time.process_time() - c0

        setattr(owner, name, timed)

    warm_up()
    sim = Simulator(resolve_scenario(str(WAREHOUSE), agents=agents), "hierarchical", 0)
    def owner(modules: str, cls: str) -> Any:  # "a|b": the first module (of either tree) with it
        for module in modules.split("|"):
            try:
                found = importlib.import_module(module)
            except ImportError:
                continue
            if hasattr(found, cls):
                return getattr(found, cls)
        raise ImportError(f"no {cls} in {modules}")

    for label, modules, cls, name in PARTS:
        wrap(label, owner(modules, cls), name)
    steps = 0
    c0 = time.process_time()
    while sim.time_s < sim_s and not sim.done:
        sim.step()
        steps += 1
    cpu = time.process_time() - c0
    return {"steps": steps, "sim_s": sim.time_s, "cpu_s": cpu,
            "ms_per_step": {k: 1e3 * v / max(steps, 1) for k, v in spent.items()}}


def _child(tree: Path, *args: str) -> dict[str, Any]:
    """Run this script's child mode with ``tree``'s sources; its JSON answer."""
    env = dict(os.environ, PYTHONPATH=str(tree / "src"))
    out = subprocess.run([sys.executable, __file__, *args], env=env, check=True,
                         capture_output=True, text=True).stdout
    answer: dict[str, Any] = json.loads(out.strip().splitlines()[-1])
    return answer


def _trees() -> list[tuple[str, Path]]:
    trees = [("this tree", REPO)]
    return [*trees, (f"baseline {BASELINE[0]}", BASELINE[0])] if BASELINE else trees


def section_throughput(quick: bool) -> list[str]:
    episodes, rounds = (3, 2) if quick else (8, 3)
    runs: dict[str, list[dict[str, Any]]] = {name: [] for name, _ in _trees()}
    for _ in range(rounds):  # the trees take turns: both see the same machine load
        for name, tree in _trees():
            runs[name].append(_child(tree, "--child-throughput", str(episodes)))
    lines = [f"### (e) Episode throughput: 3 robots, {', '.join(HOUSES)}, hierarchical "
             f"({episodes} seeds each per round, {rounds} rounds, trees alternating)", "",
             "| tree | episodes per CPU-second (median round) | CPU ms per step | rounds |",
             "|---|---|---|---|"]
    rate: dict[str, float] = {}
    for name, rs in runs.items():
        rate[name] = statistics.median(r["episodes"] / r["cpu_s"] for r in rs)
        per_step = statistics.median(1e3 * r["cpu_s"] / r["steps"] for r in rs)
        each = ", ".join(f"{r['episodes'] / r['cpu_s']:.3f}" for r in rs)
        lines.append(f"| {name} | {rate[name]:.3f} | {per_step:.2f} | {each} |")
    # the keys both trees report (a newer tree may add fields), as one digest per round
    shared = set.intersection(*(set(r["summaries"][0]) for rs in runs.values() for r in rs))
    digests = {hashlib.sha256(json.dumps([{k: e[k] for k in sorted(shared)}
                                          for e in r["summaries"]]).encode()).hexdigest()
               for rs in runs.values() for r in rs}
    if BASELINE:
        names = list(runs)
        lines += ["", f"- speed-up (median rounds): **{rate[names[0]] / rate[names[1]]:.2f}×** "
                  "episodes per CPU-second",
                  f"- summaries identical across trees and rounds ({len(shared)} fields "
                  f"both report): **{'yes' if len(digests) == 1 else 'NO'}**"]
    return [*lines, ""]


def section_parts(quick: bool) -> list[str]:
    sim_s = 1.0 if quick else 3.0
    res = {name: _child(tree, "--child-parts", "50", str(sim_s)) for name, tree in _trees()}
    names = list(res)
    lines = [f"### (f) CPU ms per step by part, 50 robots on the warehouse ({sim_s:g} simulated "
             "s from the first plan; parts nest: fusion holds the map, layer and belief rows)",
             "", "| part | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for label, *_ in PARTS:
        lines.append(f"| {label} | " + " | ".join(
            f"{res[n]['ms_per_step'][label]:.1f}" for n in names) + " |")
    lines.append("| real-time factor per CPU (sim s / CPU s) | " + " | ".join(
        f"{res[n]['sim_s'] / res[n]['cpu_s']:.2f}×" for n in names) + " |")
    return [*lines, ""]


SECTIONS: dict[str, Callable[[bool], list[str]]] = {
    "a": section_step, "b": section_growth, "c": section_episodes, "d": section_search_time,
    "e": section_throughput, "f": section_parts,
}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer steps and episodes")
    ap.add_argument("--write", action="store_true", help=f"write {RESULTS}")
    ap.add_argument("--sections", default="a,b,c,d,e,f",
                    help="comma-separated subset of a,b,c,d,e,f")
    ap.add_argument("--baseline", type=Path, help="another checkout for sections e and f")
    ap.add_argument("--child-throughput", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--child-parts", nargs=2, help=argparse.SUPPRESS)
    ap.add_argument("--planner-set", action="append", default=[], metavar="KEY=VALUE",
                    help="PlannerConfig override for section d (repeatable)")
    args = ap.parse_args(argv)
    if args.child_throughput is not None:
        print(json.dumps(child_throughput(args.child_throughput)))
        return 0
    if args.child_parts is not None:
        print(json.dumps(child_parts(int(args.child_parts[0]), float(args.child_parts[1]))))
        return 0
    if args.baseline is not None:
        BASELINE.append(args.baseline.resolve())
    for item in args.planner_set:
        key, _, value = item.partition("=")
        PLANNER_SET[key] = float(value)
    out = ["## Simulator", "", *machine_lines(), "",
           "Wall times are medians on a shared 2-core machine (other jobs running: see the load "
           "average); they vary by up to 2× between runs. Simulated times in (d) do not.", ""]
    for key in args.sections.split(","):
        t0 = time.perf_counter()
        out += SECTIONS[key.strip()](args.quick)
        print(f"[section {key} took {time.perf_counter() - t0:.0f} s]", file=sys.stderr)
    text = "\n".join(out) + "\n"
    print(text)
    if args.write:
        RESULTS.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=RESULTS.parent, prefix=".sim-", suffix=".md")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, RESULTS)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
