"""What the subcommands share: planner checks, atomic JSON, output folders and the printed
tables and episode summaries."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

from teamsearch.errors import InputError


# ------------------------------------------------------------------ shared helpers
def _check_planner(name: str, source: str) -> None:
    from teamsearch.planning.registry import POLICY_PREFIX, available_planners, make_planner

    if name.startswith(POLICY_PREFIX):  # loads and checks the policy file
        make_planner(name, source=source)
        return
    names = available_planners()
    if name not in names:
        raise InputError(source, f"unknown planner {name!r} (available: {', '.join(names)})")


def _write_json(path: Path, data: Any) -> None:
    from teamsearch.experiments.results import atomic_write_text

    atomic_write_text(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def _make_dir(path: Path) -> Path:
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(str(path), f"cannot create the output folder ({exc.strerror})") from None
    return path


def _fmt(value: Any, spec: str = ".1f", unit: str = "") -> str:
    if value is None:
        return "-"
    if isinstance(value, float) and not math.isfinite(value):
        return "-"
    return f"{value:{spec}}{unit}"


def _table(rows: Sequence[Sequence[str]], out: TextIO) -> None:
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    for k, r in enumerate(rows):
        out.write("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() + "\n")
        if k == 0:
            out.write("  ".join("-" * w for w in widths) + "\n")


def _say_written(paths: Sequence[Path], out: TextIO) -> None:
    folders = {p.parent for p in paths}
    if len(folders) == 1:
        out.write(f"\nwrote {folders.pop()}/: {'  '.join(p.name for p in paths)}\n")
    else:
        out.write("\nwrote " + ", ".join(str(p) for p in paths) + "\n")


def _print_episode(spec: Any, summary: dict[str, Any], out: TextIO) -> None:
    lengths = summary.get("path_length_m") or {}
    rows = [["robot", "rank", "speed", "coverage (FOV half-width)", "path length"]]
    for a in spec.agents:
        rows.append(
            [
                a.name,
                str(a.rank),
                f"{a.max_speed_mps:.2f} m/s",
                f"{a.fov_half_width_m:.2f} m",
                _fmt(lengths.get(a.name), ".1f", " m"),
            ]
        )
    _table(rows, out)
    plan = summary.get("plan_ms") or {}
    found = bool(summary.get("found"))
    out.write("\n")
    _table(
        [
            ["result", "value"],
            ["search ended", _end_words(summary)],
            ["target found", "yes" if found else "no"],
            ["time to find", _fmt(summary.get("time_to_find_s"), ".1f", " s (simulated)")],
            ["time to 95 % coverage", _fmt(summary.get("time_to_95_coverage_s"), ".1f", " s")],
            [
                "coverage efficiency",
                _fmt(summary.get("coverage_efficiency"), ".2f", " (T_lb / T_95, 1 = ideal)"),
            ],
            ["collisions", str(summary.get("collisions", "-"))],
            *(
                [
                    ["detections", str(summary.get("detections", "-"))],
                    [
                        "target in view",
                        _fmt(
                            100 * (summary.get("fraction_in_view") or 0.0), ".0f", " % of the time"
                        ),
                    ],
                    [
                        "mean time between detections",
                        _fmt(summary.get("mean_time_between_detections_s"), ".1f", " s"),
                    ],
                ]
                if summary.get("mode") == "continuous"
                else []
            ),
            [
                "plan time",
                f"median {_fmt(plan.get('median'), '.1f')} ms, "
                f"p95 {_fmt(plan.get('p95'), '.1f')} ms, {plan.get('count', 0)} plans",
            ],
            ["wall time", _fmt(summary.get("wall_s"), ".1f", " s")],
        ],
        out,
    )


END_REASONS = {
    "found": "target found",
    "covered": "95 % of the reachable free area seen",
    "max-time": "time limit",
    "exhausted": "nothing reachable left to look at",
}
"""The words of ``summary.json``'s ``end_reason`` in the result table."""


def _end_words(summary: dict[str, Any]) -> str:
    """``time limit at 300.0 s, 0.7 % of the reachable free area covered``."""
    reason = str(summary.get("end_reason", ""))
    words = END_REASONS.get(reason, reason or "-")
    coverage = summary.get("final_coverage")
    cov = "" if coverage is None else f", {100 * coverage:.1f} % of the reachable free area seen"
    return f"{words} at {_fmt(summary.get('sim_time_s'), '.1f', ' s')}{cov}"
