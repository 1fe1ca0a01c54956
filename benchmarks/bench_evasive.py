"""An evasive target (issue 16, item 2): found rate, time to find, how well the team keeps it
in view afterwards, escape-route blocking against converging, and survival curves against
evaders of 0.25 / 0.5 / 1.0 x the robots' speed.

Runs ``evasive-25m-3r-v1`` (the paper's 25 m world, 3 robots at 1 m/s, continuous search,
300 s; ``--scenario`` another evasive scenario, e.g. ``evasive-houseexpo-1eb932-3r-v1``) with
the evader's speed replaced, ``--episodes`` seeds each, on ``--workers`` processes,
and prints per speed and tracking behaviour: episodes with a true detection within the limit,
the mean time to the first one, and the fraction of the steps after it with the evader in
some robot's view (mean and worst episode). ``--block`` blocks escape routes
(``search.block_escapes: true``); the default converges every robot on the belief's mean, as
the session does. ``--compare 0.5`` runs every seed at that speed both ways (seed by seed, so
that a run stopped early still pairs) and prints the paired difference of the in-view
fractions with a 95 % paired bootstrap interval.
``--until-detection`` stops each episode at the first detection (survival curves only).
``--assume static`` replaces the team's assumed motion (random walk at the evader's speed) by
a static target, to show what that assumption costs. ``--out FILE`` appends every episode to
a JSON-lines file; ``--figure PATH`` draws the survival curves ``P(not yet detected by t)`` per
speed and the in-view fractions to a PNG, from the run and the episodes already in ``--out``;
``--episodes 0 --out FILE`` summarises the file (pairing the seeds run both ways).

Usage: ``python benchmarks/bench_evasive.py [--scenario ID] [--episodes N] [--first-seed S]
[--workers W] [--speeds 0.25,0.5,1] [--block] [--compare 0.5] [--until-detection] [--out FILE]
[--figure docs/images/evasive-survival.png]``
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from _machine import machine_lines
from teamsearch.experiments.quality import paired_bootstrap, survival_curve
from teamsearch.sim import get_scenario
from teamsearch.sim.simulator import Simulator
from teamsearch.sim.specs import MotionSpec

SCENARIO = "evasive-25m-3r-v1"

Result = tuple[float | None, float | None, float, float]


def episode(args: tuple[str, float, str, bool, int, bool]) -> Result:
    """``(time to the first true detection or None, fraction in view after it or None, CPU s
    of the episode, mean ms of a blocking computation)``; ``until_detection``: the episode
    stops at the first detection (no fraction)."""
    import teamsearch.session.pursuit as pursuit

    scenario, speed, assume, block, seed, until_detection = args
    timings: list[float] = []
    inner = pursuit.escape_goals

    def timed(*a, **k):  # type: ignore[no-untyped-def]
        t0 = time.perf_counter()
        out = inner(*a, **k)
        timings.append(time.perf_counter() - t0)
        return out

    pursuit.escape_goals = timed  # type: ignore[assignment]
    spec = get_scenario(scenario)
    spec = dataclasses.replace(spec, target=dataclasses.replace(spec.target, speed_mps=speed),
                               search=dataclasses.replace(spec.search, block_escapes=block))
    if assume == "static":
        spec = dataclasses.replace(spec, belief_motion=MotionSpec("static"))
    else:
        spec = dataclasses.replace(spec, belief_motion=MotionSpec("random-walk",
                                                                  speed_sigma_mps=speed))
    c0 = time.process_time()
    sim = Simulator(spec, "hierarchical", seed)
    first: float | None = None
    after = seen = 0
    frame = spec.true_map.frame
    while not sim.done:
        info = sim.step()
        if first is None and info.detected:
            first = info.time_s
            if until_detection:
                break
        if first is not None:
            cell = frame.point_to_cell(*sim.target_xy)
            after += 1
            seen += any(bool(np.any((o.cells[:, 0] == cell[0]) & (o.cells[:, 1] == cell[1])))
                        for o in sim.last_observations)
    pursuit.escape_goals = inner  # type: ignore[assignment]
    ms = 1000.0 * statistics.mean(timings) if timings else math.nan
    return first, (seen / after if after else None), time.process_time() - c0, ms


def _row(label: str, res: list[Result]) -> str:
    found = [t for t, _, _, _ in res if t is not None]
    kept = [f for _, f, _, _ in res if f is not None]
    ms = [m for *_, m in res if math.isfinite(m)]
    nan = float("nan")
    return (f"| {label} | {len(found)}/{len(res)} | "
            f"{statistics.mean(found) if found else nan:.1f} s | "
            f"{statistics.mean(kept) if kept else nan:.1%}, {min(kept) if kept else nan:.1%} | "
            f"{statistics.mean(r[2] for r in res):.2f} s | "
            f"{statistics.mean(ms) if ms else nan:.2f} ms |")


def _paired(on: list[Result], off: list[Result]) -> str:
    a = [r[1] if r[1] is not None else math.nan for r in on]
    b = [r[1] if r[1] is not None else math.nan for r in off]
    d = paired_bootstrap(a, b, seed=0)
    if d.mean_diff_s is None:
        return "paired in-view difference: no episode detected in both"
    lo = "n/a" if d.diff_low_s is None else f"{d.diff_low_s:+.1%}"
    hi = "n/a" if d.diff_high_s is None else f"{d.diff_high_s:+.1%}"
    return (f"paired in-view fraction, block - converge: {d.mean_diff_s:+.1%} "
            f"[{lo}, {hi}] over {d.n} episodes detected in both")


def _scenario(row: dict[str, object]) -> str:
    """The row's scenario (rows written before ``--scenario`` existed are ``SCENARIO``'s)."""
    return str(row.get("scenario", SCENARIO))


def _figure(rows: list[dict[str, object]], assume: str, scenario: str, limit_s: float,
            path: Path) -> None:
    """Left: ``P(not yet detected by t)`` per speed (one episode per seed: before the first
    detection blocking changes nothing); right: per speed and tracking behaviour, the share of
    episodes whose evader stayed in view at least a fraction ``f`` of the time after it."""
    from teamsearch.viz._io import new_figure, save_figure
    from teamsearch.viz.palette import series_color

    first: dict[float, dict[int, float]] = {}
    kept: dict[tuple[float, bool], dict[int, float]] = {}
    for row in rows:
        if row["assume"] != assume or _scenario(row) != scenario:
            continue
        speed, seed, t, f = (float(row["speed"]), int(row["seed"]),  # type: ignore[arg-type]
                             row["first_s"], row["in_view"])
        first.setdefault(speed, {})[seed] = math.inf if t is None else float(t)  # type: ignore[arg-type]
        if f is not None:
            kept.setdefault((speed, bool(row["block"])), {})[seed] = float(f)  # type: ignore[arg-type]
    fig = new_figure(10.0, 3.8)
    left, right = fig.subplots(1, 2)
    grid = np.linspace(0.0, limit_s, 601)
    speeds = sorted(first)
    for i, speed in enumerate(speeds):
        times = list(first[speed].values())
        left.step(grid, survival_curve(times, grid), where="post", color=series_color(i),
                  linewidth=1.5, label=f"evader {speed:g}x the robots' speed (n={len(times)})")
    fractions = np.linspace(0.0, 1.0, 201)
    for (speed, block), by_seed in sorted(kept.items()):
        f = np.array(list(by_seed.values()))
        right.step(fractions, [(f >= x).mean() for x in fractions], where="post",
                   color=series_color(speeds.index(speed)), linewidth=1.5,
                   linestyle="-" if block else "--",
                   label=f"{speed:g}x, {'blocking' if block else 'converging'} (n={f.size})")
    left.set_xlabel("simulated time t (s)")
    left.set_ylabel("P(evader not yet detected by t)")
    left.set_xlim(0.0, limit_s)
    right.set_xlabel("fraction f of the time after the first detection in some robot's view")
    right.set_ylabel("share of episodes in view ≥ f")
    right.axvline(0.8, color="0.5", linestyle=":", linewidth=1.0)
    right.set_xlim(0.5, 1.0)
    for ax in (left, right):
        ax.set_ylim(-0.02, 1.02)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"{scenario}: 3 robots at 1 m/s, continuous search, 300 s", fontsize=10)
    save_figure(fig, path)


def _summarise(rows: list[dict[str, object]], assume: str, scenario: str) -> None:
    """The table (and the paired comparison, on the seeds run both ways) of the episodes in
    ``rows`` (the ``--out`` file), per speed."""
    by: dict[tuple[float, bool], dict[int, Result]] = {}
    for row in rows:
        if row["assume"] == assume and _scenario(row) == scenario:
            key = (float(row["speed"]), bool(row["block"]))  # type: ignore[arg-type]
            ms = row["block_ms"]
            by.setdefault(key, {})[int(row["seed"])] = (  # type: ignore[call-overload]
                row["first_s"], row["in_view"], row["cpu_s"],
                math.nan if ms is None else ms)
    for speed in sorted({k[0] for k in by}):
        for block in (True, False):
            if (speed, block) in by:
                label = f"{speed:g}, {'block' if block else 'converge'}"
                print(_row(label, list(by[speed, block].values())))
        if (speed, True) in by and (speed, False) in by:
            seeds = sorted(set(by[speed, True]) & set(by[speed, False]))
            print(f"{speed:g}: on the {len(seeds)} seeds run both ways:")
            for block in (True, False):
                label = f"{speed:g}, {'block' if block else 'converge'}, paired seeds"
                print(_row(label, [by[speed, block][s] for s in seeds]))
            print(_paired([by[speed, True][s] for s in seeds],
                          [by[speed, False][s] for s in seeds]))


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenario", default=SCENARIO)
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--until-detection", action="store_true",
                        help="stop each episode at the first detection (survival curves only)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--speeds", default="0.25,0.5,1.0")
    parser.add_argument("--assume", choices=["random-walk", "static"], default="random-walk")
    parser.add_argument("--compare", default="",
                        help="speeds (comma-separated) at which every seed also runs "
                             "converging, paired with blocking")
    parser.add_argument("--block", action=argparse.BooleanOptionalAction, default=False,
                        help="block escape routes (default --no-block: converge every robot "
                             "on the mean, as the session does); without --compare")
    parser.add_argument("--out", type=Path, default=None,
                        help="append every episode to this JSON-lines file")
    parser.add_argument("--figure", type=Path, default=None,
                        help="write the survival curves (blocking on) to this PNG, from this "
                             "run and the episodes already in --out")
    args = parser.parse_args(argv)
    print("\n".join(machine_lines()))
    print(f"{args.scenario}, team assumes {args.assume}, {args.episodes} episodes per speed")
    print("| evader speed (x robots'), tracking | found within 300 s | mean time to find | "
          "in view after the find (mean, min) | CPU per episode | blocking plan |")
    print("|---|---|---|---|---|---|")
    compare = {float(v) for v in args.compare.split(",") if v}
    rows: list[dict[str, object]] = []
    if args.out is not None and args.out.exists():
        rows = [json.loads(line) for line in args.out.read_text().splitlines() if line]
    with ProcessPoolExecutor(args.workers) as pool:
        for speed in (float(v) for v in args.speeds.split(",")):
            blocks = [True, False] if speed in compare else [args.block]
            seeds = range(args.first_seed, args.first_seed + args.episodes)
            tasks = [(args.scenario, speed, args.assume, block, s, args.until_detection)
                     for s in seeds for block in blocks]
            by: dict[bool, list[Result]] = {block: [] for block in blocks}
            for task, r in zip(tasks, pool.map(episode, tasks)):
                block, seed = task[3], task[4]
                by[block].append(r)
                row = {"scenario": args.scenario, "speed": speed, "assume": args.assume,
                       "block": block, "seed": seed, "first_s": r[0], "in_view": r[1],
                       "cpu_s": r[2], "block_ms": None if math.isnan(r[3]) else r[3]}
                rows.append(row)
                if args.out is not None:
                    with args.out.open("a") as f:
                        f.write(json.dumps(row) + "\n")
            for block in blocks:
                if by[block]:
                    print(_row(f"{speed:g}, {'block' if block else 'converge'}", by[block]),
                          flush=True)
            if len(by) == 2 and by[True]:
                print(_paired(by[True], by[False]), flush=True)
    if args.episodes == 0:
        _summarise(rows, args.assume, args.scenario)
    if args.figure is not None:
        _figure(rows, args.assume, args.scenario, get_scenario(args.scenario).max_time_s,
                args.figure)
        print(f"wrote {args.figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
