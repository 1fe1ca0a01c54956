"""The headline ratio of a finished bench with a paired bootstrap interval over worlds.

For a ``teamsearch bench`` folder holding one planner and frontier baselines on several
worlds (paired seeds), prints the geometric mean over worlds of mean(planner) / mean(best
baseline of that world), where an episode that did not find the target counts its end time,
and a 95 % interval: episodes resampled within each world (the same resample for every
planner), the best baseline picked again in each resample.

Run: ``.venv/bin/python benchmarks/headline_interval.py runs/bench-.../results.csv``
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from collections import defaultdict

import numpy as np


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", help="results.csv of a finished bench")
    ap.add_argument("--planner", default="hierarchical")
    ap.add_argument("--baselines", default="nearest-frontier,coordinated-frontier")
    ap.add_argument("--resamples", type=int, default=2000)
    args = ap.parse_args()
    times: dict[tuple[str, str], dict[int, float]] = defaultdict(dict)
    with open(args.results, newline="", encoding="utf-8") as f:
        for r in csv.DictReader(f):
            t = r["time_to_find_s"] or r["sim_time_s"]
            times[(r["scenario"], r["planner"])][int(r["episode"])] = float(t)
    baselines = args.baselines.split(",")
    worlds = sorted({w for w, p in times if p == args.planner})
    missing = [(w, p) for w in worlds for p in baselines if (w, p) not in times]
    if not worlds or missing:
        sys.stderr.write(f"{args.results}: no rows of {args.planner} or of {missing}\n")
        return 2
    episodes = {w: sorted(times[(w, args.planner)]) for w in worlds}

    def ratio(sample: dict[str, list[int]]) -> float:
        logs = []
        for w in worlds:
            mine = np.mean([times[(w, args.planner)][k] for k in sample[w]])
            best = min(np.mean([times[(w, p)][k] for k in sample[w]]) for p in baselines)
            logs.append(math.log(mine / best))
        return math.exp(float(np.mean(logs)))

    rng = np.random.default_rng(0)
    boot = [ratio({w: list(rng.choice(episodes[w], len(episodes[w]))) for w in worlds})
            for _ in range(args.resamples)]
    lo, hi = np.percentile(boot, [2.5, 97.5])
    print(f"{args.planner} / best of {args.baselines} over {len(worlds)} worlds: "
          f"{ratio(episodes):.3f} [95 % paired bootstrap {lo:.3f}, {hi:.3f}]")
    return 0


if __name__ == "__main__":
    sys.exit(main())
