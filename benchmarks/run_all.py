"""Run every benchmark script; with ``--write``, also rebuild BENCHMARKS.md from their sections.

    .venv/bin/python benchmarks/run_all.py            # every bench_*.py (tens of minutes)
    .venv/bin/python benchmarks/run_all.py --quick    # their --quick variants, where they have one
    .venv/bin/python benchmarks/run_all.py --write    # ... and update the tracked results
    .venv/bin/python benchmarks/run_all.py --collect  # only rebuild BENCHMARKS.md
    .venv/bin/python benchmarks/run_all.py --list     # what would run, with which flags

Every ``benchmarks/bench_*.py`` runs (found by name, so a new script is never left out), in
order, each printing the machine it ran on with its figures; its output is also kept in
``benchmarks/out/<script>.txt`` (git-ignored). BENCHMARKS.md is rebuilt only with ``--write``
(or ``--collect``): ``benchmarks/summary.md`` (the headline table, written by hand from the
sections) followed by every section ``benchmarks/results/<area>.md``. Those sections are
rewritten by bench_ros.py and bench_discovery.py on every run, and by bench_shortest_path.py and
bench_sim.py with ``--write``. One script, bench_knobs.py, is a tool that needs a finished bench
to work on: it is not run, and says so.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
OUT = HERE / "out"
# Order of the sections in BENCHMARKS.md: the layers from the bottom up.
SECTIONS = ["maps-io", "world-model", "shortest-path", "planner", "planner-quality",
            "quality-suite", "sim", "people", "envs", "record", "cli", "ros", "ros-discovery",
            "tests"]
NEEDS_INPUT = {
    "bench_knobs.py": "a finished `teamsearch bench --out` folder and PlannerConfig variants",
}
"""Scripts that are tools run on a user's own input, with what they need."""


def _flags(script: Path) -> set[str]:
    """The optional flags of a script that run_all may pass: ``--quick`` and ``--write``."""
    text = script.read_text(encoding="utf-8")
    return {f for f in ("--quick", "--write") if f'"{f}"' in text}


def scripts() -> list[Path]:
    """Every ``bench_*.py`` beside this file, sorted by name."""
    return sorted(HERE.glob("bench_*.py"))


def command(script: Path, *, quick: bool, write: bool) -> list[str] | None:
    """The command line of one script (None: it needs input, see :data:`NEEDS_INPUT`)."""
    if script.name in NEEDS_INPUT:
        return None
    flags = _flags(script)
    cmd = [sys.executable, str(script)]
    if quick and "--quick" in flags:
        cmd.append("--quick")
    if write and "--write" in flags:
        cmd.append("--write")
    return cmd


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


def _run(script: Path, cmd: list[str]) -> int:
    """Run one script, echoing its output and keeping it in ``benchmarks/out``."""
    OUT.mkdir(exist_ok=True)
    log = OUT / f"{script.stem}.txt"
    with subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          text=True) as proc, log.open("w", encoding="utf-8") as keep:
        assert proc.stdout is not None
        for line in proc.stdout:
            sys.stdout.write(line)
            keep.write(line)
        return proc.wait()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--collect", action="store_true", help="only rebuild BENCHMARKS.md")
    parser.add_argument("--quick", action="store_true", help="each script's --quick variant")
    parser.add_argument("--write", action="store_true",
                        help="let scripts write their sections and rebuild BENCHMARKS.md")
    parser.add_argument("--list", action="store_true", help="print the commands, run nothing")
    args = parser.parse_args()
    if not args.collect:
        failed = []
        for script in scripts():
            cmd = command(script, quick=args.quick, write=args.write)
            if cmd is None:
                print(f"== {script.name}: not run, it needs {NEEDS_INPUT[script.name]}",
                      flush=True)
                continue
            print(f"== {' '.join([script.name, *cmd[2:]])}", flush=True)
            if args.list:
                continue
            status = _run(script, cmd)
            if status != 0:
                print(f"{script.name} failed with exit status {status}", file=sys.stderr)
                failed.append(script.name)
        if failed:
            print(f"failed: {', '.join(failed)}", file=sys.stderr)
            return 1
        if args.list or not args.write:
            return 0
    print(f"wrote {collect()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
