"""Throughput of ``teamsearch bench`` and the README's planner comparison.

Runs the real command (``python -m teamsearch bench ...``) in subprocesses, end to end (start-up,
workers, results.csv, summary, plots), after an untimed warm-up that fills numba's on-disk cache:

1. **Target**: 100 episodes of ``paper-13m-3r-v1``, hierarchical planner, 2 workers, ≤ 60 s.
   Beside it, the same episodes on 1 worker: the efficiency T1 / (n·Tn), and the episodes
   per CPU-minute of each; then the same on 3-robot HouseExpo house episodes (--house-episodes).
2. Episodes/s for each paper scenario (13 m with 1/2/3 robots, 25 m with 5, 35 m with 10).
3. The comparison: ``paper-13m-3r-v1 --agents 1,2,3 --planners <all> --episodes K``, its table,
   and whether a second robot more than halves the mean search time (the paper's claim).

Outputs go to ``benchmarks/out/`` (git-ignored); the markdown report is printed and written to
``benchmarks/out/bench_bench.md``.

Usage::

    .venv/bin/python benchmarks/bench_bench.py [--episodes 100] [--compare-episodes 20]
        [--skip-compare] [--skip-rates] [--workers 2] [--house-episodes 6]
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from _machine import machine_lines

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "benchmarks" / "out" / "bench_bench"
TARGET_S = 60.0


def bench(name: str, args: list[str], *, fresh: bool = True) -> tuple[float, dict[str, Any]]:
    """Run ``teamsearch bench ARGS --out OUT/name``; return (wall seconds, summary.json)."""
    out = OUT / name
    if fresh and out.exists():
        shutil.rmtree(out)
    cmd = [sys.executable, "-m", "teamsearch", "bench", *args, "--out", str(out)]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.strip()[-2000:]}")
    summary: dict[str, Any] = json.loads((out / "summary.json").read_text())
    return wall, summary


def episodes_in(summary: dict[str, Any]) -> int:
    """Number of episodes a bench summary covers."""
    return sum(int(g["episodes"]) for g in summary["groups"])


SLOW_EPISODE_S = 5.0
"""An episode slower than this on the 13 m scenario is a numba compile in a fresh worker
(the on-disk cache is invalidated whenever a kernel's source file changes)."""


def episode_seconds(csv: Path) -> tuple[float, int, float]:
    """Σ of the episodes' own wall times (``wall_s``), the number slower than
    :data:`SLOW_EPISODE_S`, and the Σ without those, s."""
    from teamsearch.experiments.results import ResultsTable

    w = [float(str(r["wall_s"])) for r in ResultsTable.open(csv).rows]
    fast = [x for x in w if x <= SLOW_EPISODE_S]
    return float(sum(w)), len(w) - len(fast), float(sum(fast))


def censored_times(csv: Path) -> dict[tuple[str, int], np.ndarray]:
    """``time_to_find_s`` (found) or ``sim_time_s`` (not found) per planner and team size."""
    from teamsearch.experiments.results import ResultsTable

    acc: dict[tuple[str, int], list[float]] = {}
    for r in ResultsTable.open(csv).rows:
        t = r["time_to_find_s"] if r["found"] else r["sim_time_s"]
        acc.setdefault((str(r["planner"]), int(str(r["agents"]))), []).append(float(str(t)))
    return {k: np.asarray(v) for k, v in acc.items()}


def ratio_ci(a: np.ndarray, b: np.ndarray, rng: np.random.Generator) -> tuple[float, float]:
    """95 % percentile-bootstrap interval of mean(b) / mean(a) (2000 resamples of each)."""
    ia = rng.integers(0, len(a), size=(2000, len(a)))
    ib = rng.integers(0, len(b), size=(2000, len(b)))
    r = b[ib].mean(axis=1) / a[ia].mean(axis=1)
    lo, hi = np.percentile(r, [2.5, 97.5])
    return float(lo), float(hi)


def fmt(v: Any, spec: str = ".1f") -> str:
    """A number for a table cell, ``-`` for None."""
    return "-" if v is None else f"{v:{spec}}"


def cpu_rate(summary: dict[str, Any]) -> str:
    """The summary's episodes per CPU-minute (each episode's CPU time in its worker)."""
    rate = summary.get("throughput", {}).get("episodes_per_cpu_minute")
    return "–" if rate is None else f"{rate:.1f}"


HOUSES = ("quality-v1/house-1eb932/entry", "quality-v1/house-5c4be7/entry")


def efficiency(workers: int, episodes: int) -> list[str]:
    """1 vs ``workers`` workers on the same 3-robot house episodes (a few CPU s each, the
    quality suite's kind): T1 / (n·Tn), end to end and over the episodes' own wall times."""
    common = [*HOUSES, "--agents", "3", "--planners", "hierarchical", "--episodes",
              str(episodes), "--seed", "3", "--no-plots"]
    runs = {n: bench(f"houses-{n}w", [*common, "--workers", str(n)]) for n in (1, workers)}
    (t1, s1), (tn, sn) = runs[1], runs[workers]
    same = [g["time_to_find_s"]["mean"] for g in s1["groups"]] == [
        g["time_to_find_s"]["mean"] for g in sn["groups"]]
    work1, _, _ = episode_seconds(OUT / "houses-1w" / "results.csv")
    workn, _, _ = episode_seconds(OUT / f"houses-{workers}w" / "results.csv")
    return [
        f"### 1 vs {workers} workers on the same episodes: {', '.join(HOUSES)}, 3 robots, "
        f"{episodes} episodes each",
        "",
        "| workers | wall s | Σ episode wall s | episodes per CPU-minute |",
        "|---|---|---|---|",
        f"| 1 | {t1:.1f} | {work1:.1f} | {cpu_rate(s1)} |",
        f"| {workers} | {tn:.1f} | {workn:.1f} | {cpu_rate(sn)} |",
        "",
        f"Efficiency T1 / ({workers}·T{workers}) = **{t1 / (workers * tn):.2f}** end to end "
        f"(ideal 1.0; below it when the cores are shared with other jobs: the Σ of episode wall "
        f"times grows from {work1:.1f} to {workn:.1f} s on the same episodes); the same "
        f"results on both: **{'yes' if same else 'NO'}**.",
        "",
    ]


def main() -> int:
    """Run the benchmark and print its markdown report."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--compare-episodes", type=int, default=20)
    ap.add_argument("--house-episodes", type=int, default=6,
                    help="episodes per house for the 1 vs n workers efficiency")
    ap.add_argument("--skip-compare", action="store_true")
    ap.add_argument("--skip-rates", action="store_true", help="no per-scenario episodes/s")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    w = str(args.workers)
    lines = ["## teamsearch bench — `benchmarks/bench_bench.py`", "", *machine_lines(), ""]

    # warm-up: numba compiles into its on-disk cache once; not timed
    bench("warmup", ["paper-13m-3r-v1", "--episodes", "2", "--workers", w, "--no-plots"])

    common = ["paper-13m-3r-v1", "--planners", "hierarchical", "--seed", "1"]
    wall2, s2 = bench("target", [*common, "--episodes", str(args.episodes), "--workers", w])
    wall1, s1 = bench("serial", [*common, "--episodes", str(args.episodes), "--workers", "1"])
    rate2, rate1 = episodes_in(s2) / wall2, episodes_in(s1) / wall1
    work2, slow2, fast2 = episode_seconds(OUT / "target" / "results.csv")
    work1, slow1, _ = episode_seconds(OUT / "serial" / "results.csv")
    met = "met" if wall2 <= TARGET_S else "NOT met"
    lines += [
        f"### Target: {args.episodes} episodes of paper-13m-3r-v1 (hierarchical) on {w} workers",
        "",
        "| run | episodes | wall s | episodes/s | Σ episode wall s (in the workers) |"
        f" episodes > {SLOW_EPISODE_S:.0f} s (JIT) | episodes per CPU-minute |",
        "|---|---|---|---|---|---|---|",
        f"| {w} workers | {episodes_in(s2)} | {wall2:.1f} | {rate2:.2f} | {work2:.1f} | {slow2} |"
        f" {cpu_rate(s2)} |",
        f"| 1 worker | {episodes_in(s1)} | {wall1:.1f} | {rate1:.2f} | {work1:.1f} | {slow1} |"
        f" {cpu_rate(s1)} |",
        "",
        f"Driver overhead (start-up, pool, results, summary, plots): about "
        f"{wall1 - work1:.1f} s serial; with {w} workers the ideal is Σ/{w} + overhead = "
        f"{work2 / args.workers + wall1 - work1:.1f} s, or "
        f"{fast2 / args.workers + wall1 - work1:.1f} s without the JIT-compiling episodes.",
        "",
        f"Target ≤ {TARGET_S:.0f} s: **{met}** ({wall2:.1f} s, end to end including start-up,"
        f" summary and plots). Same episodes on 1 and {w} workers: efficiency T1 / ({w}·T{w}) = "
        f"**{wall1 / (args.workers * wall2):.2f}** end to end.",
        "",
        *efficiency(args.workers, args.house_episodes),
    ]

    if not args.skip_rates:
        lines += [
            "### Episodes/s on the paper scenarios (hierarchical, " + w + " workers)",
            "",
            "| scenario | robots | episodes | wall s | episodes/s | found | mean time to find s |",
            "|---|---|---|---|---|---|---|",
        ]
        for scenario, k in (
            ("paper-13m-1r-v1", 10),
            ("paper-13m-2r-v1", 10),
            ("paper-13m-3r-v1", 10),
            ("paper-25m-5r-v1", 6),
            ("paper-35m-10r-v1", 4),
        ):
            wall, s = bench(
                f"rate-{scenario}",
                [scenario, "--episodes", str(k), "--workers", w, "--seed", "2", "--no-plots"],
            )
            g = s["groups"][0]
            lines.append(
                f"| {scenario} | {g['agents']} | {g['episodes']} | {wall:.1f} | "
                f"{g['episodes'] / wall:.2f} | {g['found']}/{g['episodes']} | "
                f"{fmt(g['time_to_find_s']['mean'])} |"
            )
        lines.append("")

    if not args.skip_compare:
        from teamsearch.planning.registry import available_planners

        planners = "all"
        ke = str(args.compare_episodes)
        wall, s = bench(
            "compare",
            [
                "paper-13m-3r-v1",
                "--agents",
                "1,2,3",
                "--planners",
                planners,
                "--episodes",
                ke,
                "--workers",
                w,
                "--seed",
                "0",
            ],
        )
        lines += [
            f"### Planner comparison: paper-13m-3r-v1, 1–3 robots, {ke} paired episodes each "
            f"({wall:.0f} s)",
            "",
            "Time to find over the episodes that found the target (Student t 95 % CI); "
            "`found` is the success rate within the scenario's time limit.",
            "",
            "| planner | robots | found | mean s [95 % CI] | median s | plan ms (median) |",
            "|---|---|---|---|---|---|",
        ]
        by: dict[tuple[str, int], dict[str, Any]] = {}
        for g in s["groups"]:
            by[(g["planner"], int(g["agents"]))] = g
            t = g["time_to_find_s"]
            lines.append(
                f"| {g['planner']} | {g['agents']} | {g['found']}/{g['episodes']} | "
                f"{fmt(t['mean'])} [{fmt(t['ci_low'])}, {fmt(t['ci_high'])}] | "
                f"{fmt(t['median'])} | {fmt(g['plan_ms']['median'])} |"
            )
        lines += [
            "",
            "Does adding a second robot more than halve the mean search time? "
            "(ratio = mean with 2 robots / mean with 1; < 0.5 means yes)",
            "",
            "| planner | mean 1 robot s | mean 2 robots s | ratio 2/1 | more than halved? |"
            " ratio 3/1 | censored 2/1 [95 % bootstrap CI] |",
            "|---|---|---|---|---|---|---|",
        ]
        censored = censored_times(OUT / "compare" / "results.csv")
        rng = np.random.default_rng(np.random.SeedSequence(2024))
        for planner in available_planners():
            m = [by.get((planner, n), {}).get("time_to_find_s", {}).get("mean") for n in (1, 2, 3)]
            r2 = None if m[0] is None or m[1] is None else m[1] / m[0]
            r3 = None if m[0] is None or m[2] is None else m[2] / m[0]
            c = [censored.get((planner, n)) for n in (1, 2)]
            c2 = ci = None
            if c[0] is not None and c[1] is not None:
                c2 = float(c[1].mean() / c[0].mean())
                ci = ratio_ci(c[0], c[1], rng)
            verdict = "-" if r2 is None else ("yes" if r2 < 0.5 else "no")
            lines.append(
                f"| {planner} | {fmt(m[0])} | {fmt(m[1])} | {fmt(r2, '.3f')} | {verdict} | "
                f"{fmt(r3, '.2f')} | {fmt(c2, '.2f')} "
                f"{'' if ci is None else f'[{ci[0]:.2f}, {ci[1]:.2f}]'} |"
            )
        lines += [
            "",
            "`censored 2/1`: the same ratio when an episode that did not find the target counts "
            "with its full simulated time (a lower bound of its time to find), so failures of "
            "the single robot are not left out; its interval is a percentile bootstrap "
            "(seeded). Team sizes share episode seeds, but the target start depends on where "
            "the robots start (it is drawn outside their initial views), so the comparison "
            "across team sizes is not paired.",
            "",
        ]
        lines.append(f"Figures: {OUT / 'compare' / 'time_to_find.png'}")

    text = "\n".join(lines) + "\n"
    (OUT.parent / "bench_bench.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
