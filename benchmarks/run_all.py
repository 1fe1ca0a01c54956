"""Run every benchmark, then rebuild BENCHMARKS.md from the per-area results.

    .venv/bin/python benchmarks/run_all.py            # full figures (tens of minutes)
    .venv/bin/python benchmarks/run_all.py --collect  # only rebuild BENCHMARKS.md

Each ``bench_*.py`` prints the machine it ran on with its figures and writes its section to
``benchmarks/results/<area>.md``; BENCHMARKS.md is ``benchmarks/summary.md`` (the headline
table, written by hand from those sections) followed by every section.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
# Order of the sections in BENCHMARKS.md: the layers from the bottom up.
SECTIONS = ["maps-io", "world-model", "shortest-path", "planner", "planner-quality",
            "quality-suite", "sim", "envs", "cli", "ros", "ros-discovery", "tests"]
SCRIPTS = ["bench_maps.py", "bench_sensor.py", "bench_shortest_path.py", "bench_planner.py",
           "bench_sim.py", "bench_envs.py", "bench_bench.py", "bench_ros.py",
           "bench_discovery.py"]


def collect() -> Path:
    """Write BENCHMARKS.md (atomically) from summary.md and the results sections."""
    parts = [(HERE / "summary.md").read_text(encoding="utf-8").rstrip()]
    for name in SECTIONS:
        section = HERE / "results" / f"{name}.md"
        if section.exists():
            parts.append(section.read_text(encoding="utf-8").rstrip())
    out = REPO / "BENCHMARKS.md"
    tmp = out.with_name(".BENCHMARKS.md.tmp")
    tmp.write_text("\n\n".join(parts) + "\n", encoding="utf-8")
    tmp.replace(out)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--collect", action="store_true", help="only rebuild BENCHMARKS.md")
    args = parser.parse_args()
    if not args.collect:
        for script in SCRIPTS:
            print(f"== {script}", flush=True)
            cmd = [sys.executable, str(HERE / script)]
            if script in ("bench_shortest_path.py", "bench_sim.py"):
                cmd.append("--write")
            done = subprocess.run(cmd, cwd=REPO, check=False)
            if done.returncode != 0:
                print(f"{script} failed with exit status {done.returncode}", file=sys.stderr)
                return done.returncode
    print(f"wrote {collect()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
