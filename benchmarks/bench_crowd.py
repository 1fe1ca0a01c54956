"""A specific person among look-alikes (issue 16, item 1): confirmed finds, wrong confirmations
and the time to a confirmed find, against the crowd's size and the detector-triggered baseline.

Runs ``crowd-25m-3r-v1`` (the paper's 25 m world, 3 robots, the target's identity scores
~ N(0.8, 0.15) among look-alikes ~ N(0.5, 0.15) walking at 0.3 m/s, one-time, 400 s) with the
crowd's size replaced (``--sizes``), and ``crowd-25m-3r-triggered-v1`` (the same, but the find
is the first report scoring >= 0.8) with 10 look-alikes; ``--no-verify`` leaves the tracks out
of the planner's view (verification value off) to show what weighing them buys. Per row:
confirmed finds within the limit, wrong confirmations, the mean time to a confirmed find
(correct or not), the mean verification looks, and the CPU time per simulator step.

``--plan-speed`` instead times one team plan with 20 uncertain tracks in the planner's view
against the same plan without them (CPU medians of ``--repeats`` plans, the issue's target
<= 1.5x). ``--step-speed`` times the simulator's step (CPU, planning included) over the first
40 simulated seconds of ``--repeats`` seeds with no look-alikes and with 20, side by side (the
issue's target: a crowd of 20 adds <= 50 %).

``--figure PATH`` draws, from the confirmed-find rows of the run, the mean time to a confirmed
find (95 % t interval) and the wrong-confirmation rate (95 % Clopper-Pearson interval) against
the crowd's size, with the triggered baseline's rate beside them.

Usage: ``python benchmarks/bench_crowd.py [--episodes N] [--workers W] [--sizes 0,5,10,20]``
``[--figure docs/images/crowd-size.png] [--plan-speed] [--step-speed] [--repeats N]``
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
from teamsearch.experiments.stats import summarize
from teamsearch.sim import get_scenario
from teamsearch.sim.simulator import Simulator

SCENARIO = "crowd-25m-3r-v1"
BASELINE = "crowd-25m-3r-triggered-v1"
Episode = tuple[bool, float | None, bool | None, int, float, float | None]


def episode(args: tuple[str, int, bool, int]) -> Episode:
    """``(confirmed, time to it, wrong, verification looks, CPU s per step, distance of the
    confirmed track from the target)``."""
    scenario, size, verify, seed = args
    spec = get_scenario(scenario)
    spec = dataclasses.replace(spec, crowd=dataclasses.replace(spec.crowd, count=size))
    t0 = time.process_time()
    sim = Simulator(spec, "hierarchical", seed)
    if not verify and sim.session.identity is not None:
        sim.session.identity.worth_verifying = list  # type: ignore[method-assign]
    res = sim.run()
    cpu = (time.process_time() - t0) / max(1, sim.steps)
    track = sim.session.identity.confirmed if sim.session.identity is not None else None
    off = None if track is None else float(np.hypot(track.x_m - sim.target_xy[0],
                                                    track.y_m - sim.target_xy[1]))
    return (res.found, res.time_to_find_s, res.wrong_confirmation, res.verification_looks, cpu,
            off)


def plan_speed(repeats: int) -> None:
    """CPU time of a team plan with 20 uncertain tracks vs none (module docstring)."""
    sim = Simulator(get_scenario(SCENARIO), "hierarchical", 0)
    for _ in range(50):
        sim.step()
    tracker = sim.session.identity
    assert tracker is not None
    rng = np.random.default_rng(0)
    free = np.argwhere(sim.spec.true_map.free_mask)
    xy = sim.spec.true_map.frame.cell_to_world(free[rng.choice(len(free), 20, replace=False)])
    for k, (x, y) in enumerate(xy):
        tracker.observe(sim.time_s + 0.001 * k, [(float(x), float(y), 0.68)], sigma_m=0.3)
    poses = {r.name: (r.state.x_m, r.state.y_m, r.state.theta_rad) for r in sim.robots}
    out = {}
    for label, identity in (("no tracks", None), ("20 tracks", tracker)):
        sim.session.identity = identity
        times = []
        for _ in range(repeats):
            t0 = time.process_time()
            sim.session.plan(sim.time_s, poses, ("external",))
            times.append(time.process_time() - t0)
        out[label] = statistics.median(times)
    print(f"tracks worth verifying: {len(tracker.worth_verifying())}")
    print(f"team plan, CPU median of {repeats}: no tracks {1000 * out['no tracks']:.1f} ms, "
          f"20 tracks {1000 * out['20 tracks']:.1f} ms "
          f"({out['20 tracks'] / out['no tracks']:.2f}x; target <= 1.5x)")


def step_speed(seeds: int, window_s: float = 40.0) -> None:
    """CPU ms per simulator step with no look-alikes vs 20, the same seeds side by side."""
    spec = get_scenario(SCENARIO)
    total = {0: [0.0, 0], 20: [0.0, 0]}
    for seed in range(seeds):
        for size in (0, 20):
            sim = Simulator(dataclasses.replace(
                spec, crowd=dataclasses.replace(spec.crowd, count=size)), "hierarchical", seed)
            while not sim.done and sim.time_s < window_s:
                t0 = time.process_time()
                sim.step()
                total[size][0] += time.process_time() - t0
                total[size][1] += 1
    ms = {k: 1000.0 * t / max(1, n) for k, (t, n) in total.items()}
    print(f"simulator step, CPU mean over the first {window_s:g} s of {seeds} seeds: "
          f"no crowd {ms[0]:.2f} ms, 20 look-alikes {ms[20]:.2f} ms "
          f"(+{ms[20] / ms[0] - 1:.0%}; target <= +50 %)")


def rate_interval(k: int, n: int) -> tuple[float, float]:
    """The 95 % Clopper-Pearson interval of a rate of ``k`` in ``n``."""
    from scipy.stats import beta

    lo = 0.0 if k == 0 else float(beta.ppf(0.025, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(0.975, k + 1, n - k))
    return lo, hi


def figure(by_size: dict[int, list[Episode]], baseline: list[Episode] | None, path: Path) -> None:
    """Left: mean time to a confirmed find against the crowd's size; right: the rate of wrong
    confirmations (and the triggered baseline's, with 10 look-alikes)."""
    from teamsearch.viz._io import new_figure, save_figure
    from teamsearch.viz.palette import series_color

    sizes = sorted(by_size)
    fig = new_figure(10.0, 3.6)
    left, right = fig.subplots(1, 2)
    for i, size in enumerate(sizes):
        t = summarize([r[1] for r in by_size[size] if r[0]])
        if t.mean is not None:
            lo = t.mean if t.ci_low is None else t.ci_low
            hi = t.mean if t.ci_high is None else t.ci_high
            left.errorbar([size], [t.mean], yerr=[[t.mean - lo], [hi - t.mean]], fmt="o",
                          color=series_color(0), capsize=4)
        n = len(by_size[size])
        k = sum(bool(r[2]) for r in by_size[size])
        lo, hi = rate_interval(k, n)
        right.errorbar([size], [k / n], yerr=[[k / n - lo], [hi - k / n]], fmt="o",
                       color=series_color(0), capsize=4,
                       label=f"confirmed (n={n} per size)" if i == 0 else None)
    if baseline:
        n = len(baseline)
        k = sum(bool(r[2]) for r in baseline)
        lo, hi = rate_interval(k, n)
        right.errorbar([10.5], [k / n], yerr=[[k / n - lo], [hi - k / n]], fmt="s",
                       color=series_color(1), capsize=4,
                       label=f"triggered: first score >= 0.8 (n={n})")
    right.axhline(0.01, color="0.5", linestyle=":", linewidth=1.0, label="target 1 %")
    right.set_yscale("symlog", linthresh=0.02, linscale=1.5)
    right.set_ylim(0.0, 1.0)
    right.set_yticks([0.0, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0],
                     ["0", "1 %", "2 %", "5 %", "10 %", "20 %", "50 %", "100 %"])
    left.set_xlabel("look-alikes in the crowd")
    left.set_ylabel("mean time to a confirmed find (s), 95 % CI")
    left.set_ylim(bottom=0.0)
    right.set_xlabel("look-alikes in the crowd")
    right.set_ylabel("wrong confirmations (episodes), 95 % CI")
    for ax in (left, right):
        ax.set_xticks(sizes)
        ax.grid(True, alpha=0.3)
    right.legend(fontsize=7)
    fig.suptitle(f"{SCENARIO}: 3 robots, the target (score 0.8) among walking look-alikes "
                 "(0.5), sigma 0.15", fontsize=10)
    save_figure(fig, path)


def spec_p(scenario: str) -> float:
    """The scenario's confirm_probability."""
    return get_scenario(scenario).search.confirm_probability


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--sizes", default="0,5,10,20")
    parser.add_argument("--baseline-episodes", type=int, default=None)
    parser.add_argument("--no-verify", action="store_true")
    parser.add_argument("--plan-speed", action="store_true")
    parser.add_argument("--step-speed", action="store_true")
    parser.add_argument("--figure", type=Path, default=None)
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args(argv)
    print("\n".join(machine_lines()))
    if args.plan_speed:
        plan_speed(args.repeats)
        return 0
    if args.step_speed:
        step_speed(args.repeats)
        return 0
    rows = [(SCENARIO, int(n), not args.no_verify, args.episodes) for n in args.sizes.split(",")]
    base_n = args.episodes if args.baseline_episodes is None else args.baseline_episodes
    if base_n:
        rows.append((BASELINE, 10, not args.no_verify, base_n))
    print(f"{SCENARIO} (400 s limit), verification value {'off' if args.no_verify else 'on'}")
    print("| rule | look-alikes | confirmed | wrong confirmations | mean time to confirmed find "
          "| verification looks | CPU ms/step | wall |")
    print("|---|---|---|---|---|---|---|---|")
    by_size: dict[int, list[Episode]] = {}
    baseline: list[Episode] | None = None
    with ProcessPoolExecutor(args.workers) as pool:
        for scenario, size, verify, n in rows:
            t0 = time.perf_counter()
            res = list(pool.map(episode, [(scenario, size, verify, s) for s in range(n)]))
            if scenario == BASELINE:
                baseline = res
            else:
                by_size[size] = res
            found = [r for r in res if r[0]]
            times = [r[1] for r in found if r[1] is not None]
            wrong = sum(bool(r[2]) for r in res)
            rule = ("triggered (score >= 0.8)" if scenario == BASELINE
                    else f"confirmed (p >= {spec_p(scenario)})")
            print(f"| {rule} | {size} | {len(found)}/{n} | {wrong}/{n} ({wrong / n:.1%}) | "
                  f"{statistics.mean(times) if times else float('nan'):.1f} s | "
                  f"{statistics.mean(r[3] for r in res):.0f} | "
                  f"{1000 * statistics.mean(r[4] for r in res):.2f} | "
                  f"{time.perf_counter() - t0:.0f} s |", flush=True)
            if wrong:
                print("  wrong (seed: confirmed track's distance from the target): " + ", ".join(
                    f"{k}: {r[5]:.1f} m" for k, r in enumerate(res) if r[2]), flush=True)
            if len(found) < n:
                print("  unconfirmed at the limit (seeds): " + ", ".join(
                    str(k) for k, r in enumerate(res) if not r[0]), flush=True)
    if args.figure is not None:
        figure(by_size, baseline, args.figure)
        print(f"wrote {args.figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
