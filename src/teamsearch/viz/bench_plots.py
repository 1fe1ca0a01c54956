"""Bench figures: time to find against team size (the paper's search-time figure), coverage
efficiency per planner.

Both read the per-group statistics of :func:`teamsearch.experiments.bench.summarize_rows`
(``summary.json["groups"]``). Error bars are the 95 % Student t intervals of the mean stored
there; a planner keeps its colour across both figures (:func:`~teamsearch.viz.palette.series_color`
by its first appearance).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from teamsearch.viz._io import new_figure, save_figure
from teamsearch.viz.palette import series_color

Group = Mapping[str, Any]


def _ordered(groups: Sequence[Group], key: str) -> list[Any]:
    seen: dict[Any, None] = {}
    for g in groups:
        seen.setdefault(g[key], None)
    return list(seen)


def _yerr(stat: Mapping[str, Any]) -> tuple[float, float]:
    mean, lo, hi = stat.get("mean"), stat.get("ci_low"), stat.get("ci_high")
    if mean is None or lo is None or hi is None:
        return (0.0, 0.0)
    return (float(mean) - float(lo), float(hi) - float(mean))


def plot_time_to_find(groups: Sequence[Group], path: Path) -> Path:
    """Mean simulated time to find the target against the number of robots, per planner.

    One column per scenario. Top: mean time to find over the episodes that found the target,
    with the 95 % t interval of the mean as error bars. Bottom: the success rate (episodes
    that found the target within the time limit), which the top panel is conditional on.

    Args:
        groups: per ``(scenario, planner, agents)`` statistics.
        path: the PNG to write (atomically).

    Returns:
        ``path``.
    """
    scenarios = _ordered(groups, "scenario")
    planners = _ordered(groups, "planner")
    fig = new_figure(4.6 * len(scenarios) + 0.8, 6.0)
    axes = fig.subplots(
        2, len(scenarios), squeeze=False, sharex="col", gridspec_kw={"height_ratios": [3, 1]}
    )
    offsets = np.linspace(-0.1, 0.1, len(planners)) if len(planners) > 1 else np.zeros(1)
    for col, scenario in enumerate(scenarios):
        ax, ax_rate = axes[0, col], axes[1, col]
        sizes: set[int] = set()
        for p_i, planner in enumerate(planners):
            gs = sorted(
                (g for g in groups if g["scenario"] == scenario and g["planner"] == planner),
                key=lambda g: int(g["agents"]),
            )
            if not gs:
                continue
            sizes.update(int(g["agents"]) for g in gs)
            color = series_color(p_i)
            x_all = np.array([int(g["agents"]) for g in gs], dtype=float) + offsets[p_i]
            rate = [100.0 * float(g.get("success_rate") or 0.0) for g in gs]
            ax_rate.plot(x_all, rate, color=color, marker="o", linewidth=1.2)
            pts = [g for g in gs if g["time_to_find_s"].get("mean") is not None]
            if not pts:
                continue
            x = np.array([int(g["agents"]) for g in pts], dtype=float) + offsets[p_i]
            y = [float(g["time_to_find_s"]["mean"]) for g in pts]
            err = np.array([_yerr(g["time_to_find_s"]) for g in pts]).T
            ax.errorbar(
                x, y, yerr=err, color=color, marker="o", capsize=3, label=planner, linewidth=1.5
            )
        ax.set_title(str(scenario))
        ax.set_ylabel("time to find target (simulated s)")
        ax.set_ylim(bottom=0)
        ax.grid(True, alpha=0.3)
        ax_rate.set_xlabel("number of robots")
        ax_rate.set_ylabel("found (%)")
        ax_rate.set_ylim(-5, 105)
        ax_rate.grid(True, alpha=0.3)
        if sizes:
            ax_rate.set_xticks(sorted(sizes))
    handles, labels = axes[0, 0].get_legend_handles_labels()
    if handles:
        fig.legend(
            handles, labels, loc="outside lower center", ncols=min(len(labels), 4), fontsize=8
        )
    fig.suptitle("Search time vs team size\n(mean, 95 % CI, over the episodes that found it)")
    return save_figure(fig, path)


def plot_coverage_efficiency(groups: Sequence[Group], path: Path) -> Path:
    """Coverage efficiency ``T_lb / T_95`` per planner, grouped by team size.

    One panel per scenario; bars are means over the episodes that observed 95 % of the free
    area (``n`` above each bar; a one-time search often ends at the find before that), error
    bars the 95 % t interval; 1.0 is the physical limit of a team with no overlap and no
    turning.

    Args:
        groups: per ``(scenario, planner, agents)`` statistics.
        path: the PNG to write (atomically).

    Returns:
        ``path``.
    """
    scenarios = _ordered(groups, "scenario")
    planners = _ordered(groups, "planner")
    fig = new_figure(4.8 * len(scenarios) + 1.6, 4.2)
    axes = fig.subplots(1, len(scenarios), squeeze=False)[0]
    width = 0.8 / max(1, len(planners))
    for ax, scenario in zip(axes, scenarios):
        sizes = sorted({int(g["agents"]) for g in groups if g["scenario"] == scenario})
        for p_i, planner in enumerate(planners):
            xs, ys, errs, counts = [], [], [], []
            for s_i, n in enumerate(sizes):
                g = next(
                    (
                        g
                        for g in groups
                        if g["scenario"] == scenario
                        and g["planner"] == planner
                        and int(g["agents"]) == n
                    ),
                    None,
                )
                if g is None or g["coverage_efficiency"].get("mean") is None:
                    continue
                xs.append(s_i + (p_i - (len(planners) - 1) / 2) * width)
                ys.append(float(g["coverage_efficiency"]["mean"]))
                errs.append(_yerr(g["coverage_efficiency"]))
                counts.append(int(g["coverage_efficiency"].get("n") or 0))
            if xs:
                ax.bar(
                    xs,
                    ys,
                    width=width,
                    color=series_color(p_i),
                    label=planner,
                    yerr=np.array(errs).T,
                    capsize=2,
                    ecolor="0.3",
                )
                for x, y, c in zip(xs, ys, counts):  # episodes that reached T_95
                    ax.text(x, min(y, 0.97) + 0.02, f"n={c}", ha="center", fontsize=6)
        ax.set_xticks(range(len(sizes)), [f"{n} robot{'s' if n > 1 else ''}" for n in sizes])
        ax.set_title(str(scenario))
        ax.set_ylabel("coverage efficiency T_lb / T_95 (1 = ideal)")
        ax.set_ylim(0, 1.05)
        ax.grid(True, axis="y", alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    if handles:
        fig.legend(
            handles, labels, loc="outside lower center", ncols=min(len(labels), 4), fontsize=8
        )
    fig.suptitle("Coverage efficiency (mean, 95 % CI; n = episodes that reached 95 % coverage)")
    return save_figure(fig, path)


def plot_survival(rows: Sequence[Mapping[str, Any]], path: Path) -> Path:
    """The survival curve ``P(not found by t)`` per planner, one panel per (start, team size).

    Episodes of several worlds are pooled on a dimensionless time, ``t / T_bound`` with
    ``T_bound = ½ · A / Σ 2 a_i v_i`` the episode's find bound (the curve of a perfect team
    reaches 0 at 2); a bench of one world is drawn in simulated seconds. An episode that never
    found the target keeps the curve above 0 (its share is the curve's floor).

    Args:
        rows: results rows (``results.csv``) with ``scenario``, ``planner``, ``agents``,
            ``found``, ``time_to_find_s`` and ``find_bound_s``.
        path: the PNG to write (atomically).

    Returns:
        ``path``.
    """
    from teamsearch.experiments.quality import cell_labels, survival_curve

    worlds = {cell_labels(str(r["scenario"]))[0] for r in rows}
    scaled = len(worlds) > 1
    panels = sorted({(cell_labels(str(r["scenario"]))[1], int(r["agents"])) for r in rows})
    planners = _ordered(rows, "planner")
    cols = min(3, max(1, len(panels)))
    nrows = -(-len(panels) // cols) if panels else 1
    fig = new_figure(4.4 * cols + 0.6, 3.4 * nrows + 0.9)
    axes = fig.subplots(nrows, cols, squeeze=False)
    for ax in axes.ravel()[len(panels):]:
        ax.set_visible(False)
    for ax, (start, agents) in zip(axes.ravel(), panels):
        sel = [r for r in rows if int(r["agents"]) == agents
               and cell_labels(str(r["scenario"]))[1] == start]
        times: dict[str, list[float]] = {}
        for r in sel:
            t = r.get("time_to_find_s")
            if not r.get("found") or t is None:
                value = float("inf")
            else:
                bound = r.get("find_bound_s")
                value = float(t) / float(bound) if scaled and bound else float(t)
            times.setdefault(str(r["planner"]), []).append(value)
        finite = [v for vs in times.values() for v in vs if np.isfinite(v)]
        t_max = max(finite, default=1.0) * 1.05
        grid = np.linspace(0.0, t_max, 300)
        for p_i, planner in enumerate(planners):
            if planner in times:
                ax.step(grid, survival_curve(times[planner], grid), where="post",
                        color=series_color(p_i), label=f"{planner} (n={len(times[planner])})",
                        linewidth=1.4)
        ax.set_title(f"{agents} robot{'s' if agents > 1 else ''}, {start} start", fontsize=9)
        ax.set_xlabel("t / find bound" if scaled else "simulated time t (s)")
        ax.set_ylabel("P(not found by t)")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6)
    pooled = f" (pooled over {len(worlds)} worlds)" if scaled else ""
    fig.suptitle(f"Survival of the search: P(target not found by t){pooled}")
    return save_figure(fig, path)
