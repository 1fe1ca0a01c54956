"""The small subcommands: ``demo``, ``run``, ``suites``, ``scenarios``, ``planners``,
``warm-up`` and ``ros``."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, TextIO

from teamsearch.cli.args import DEMO_SCENARIO, PROG, _Parser
from teamsearch.cli.episode import _run_one
from teamsearch.cli.output import _table
from teamsearch.errors import InputError, TeamsearchError


# ------------------------------------------------------------------ subcommands
def _cmd_demo(args: argparse.Namespace, stdout: TextIO) -> int:
    from teamsearch.experiments.warmup import DEMO_SCOPE, WarmUpScope, warm_up_scope

    # on a fresh install only the kernels of the demo's kind compile before its clock starts
    # (`make demo` runs the whole `teamsearch warm-up` after the demo's result)
    with warm_up_scope(WarmUpScope((args.planner,), DEMO_SCOPE.episodes)):
        return _run_one(
            DEMO_SCENARIO,
            agents=None,
            planner=args.planner,
            seed=args.seed,
            out_dir=args.out,
            max_time_s=None,
            animation=not args.no_animation,
            video=args.video,
            stdout=stdout,
        )


def _cmd_run(args: argparse.Namespace, stdout: TextIO) -> int:
    out = args.out
    if out is None:
        stem = Path(args.scenario).stem if Path(args.scenario).suffix else args.scenario
        out = Path("runs") / f"{stem}-{args.planner}-s{args.seed}"
    return _run_one(
        args.scenario,
        agents=args.agents,
        planner=args.planner,
        seed=args.seed,
        out_dir=out,
        max_time_s=args.max_time,
        animation=not args.no_animation,
        video=args.video,
        stdout=stdout,
        start=args.start,
        resolution_m=args.resolution,
        mode=args.mode,
        record=args,
    )


def _cmd_suites(args: argparse.Namespace, stdout: TextIO) -> int:
    from teamsearch.experiments.suites import get_suite, list_suites

    for sid in list_suites():
        s = get_suite(sid)
        stdout.write(f"{s.id}: {s.description}\n")
        stdout.write(f"  planners: {', '.join(s.planners)}; reference: best of "
                     f"{', '.join(s.frontier_baselines) or '-'}\n")
        stdout.write(f"  starts: {', '.join(s.starts)}; {s.episodes} episodes per cell, "
                     f"seed {s.seed}\n")
        rows = [["world", "half", "robots", "scenario"]]
        for w in s.worlds:
            scen = w.scenario if isinstance(w.scenario, str) else _world_label(w.scenario)
            rows.append([w.name, w.split, ",".join(map(str, w.agents)), scen])
        _table(rows, stdout)
        quick = s.select(quick=True)
        stdout.write(f"  --quick: {', '.join(c.ref for c in quick.cells)}; robots "
                     f"{','.join(map(str, quick.cells[0].agents))}; {quick.episodes} episodes; "
                     f"{', '.join(quick.planners)}\n\n")
    return 0


def _world_label(scenario: Any) -> str:
    world = scenario.get("world", {}) if isinstance(scenario, dict) else {}
    for key in ("data_map", "map", "builtin"):
        if isinstance(world, dict) and key in world:
            return str(world[key])
    return "inline"


def _cmd_scenarios(args: argparse.Namespace, stdout: TextIO) -> int:
    from teamsearch.sim.scenarios import get_scenario, scenario_entries

    rows = [["id", "map", "agents", "mode", "description"]]
    for e in scenario_entries():
        try:
            spec = get_scenario(e.id)
            world = (
                f"{spec.world.name} ({spec.true_map.frame.width_m:g}x"
                f"{spec.true_map.frame.height_m:g} m)"
            )
            rows.append([e.id, world, str(len(spec.agents)), spec.mode, e.description])
        except TeamsearchError as exc:
            rows.append([e.id, "(unavailable)", "-", "-", f"{e.description} [{exc}]"])
    _table(rows, stdout)
    return 0


def _cmd_planners(args: argparse.Namespace, stdout: TextIO) -> int:
    from teamsearch.planning.registry import available_planners

    for name in available_planners():
        stdout.write(name + "\n")
    return 0


def _cmd_warm_up(args: argparse.Namespace, stdout: TextIO) -> int:
    from teamsearch.experiments.warmup import warm_up

    sys.stderr.write("warm-up: compiling numba kernels (about 20-60 s after an install)...\n")
    report = warm_up()
    stdout.write(
        f"warm-up: {report.compiled} kernel specialisations compiled, {report.episodes} short "
        f"episodes, {report.seconds:.1f} s\n"
    )
    return 0


def _cmd_ros(args: argparse.Namespace, stdout: TextIO) -> int:
    try:
        from teamsearch.ros import cli as ros_cli
    except ImportError as exc:
        raise InputError(
            "ros", f"needs ROS 2 (rclpy): pip install 'teamsearch[ros]' ({exc})"
        ) from None
    parser = _Parser(prog=PROG)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    ros_cli.add_ros_parser(sub)
    ns = parser.parse_args(["ros", *args.ros_args])
    handler: Callable[[argparse.Namespace], int] = ns.handler
    try:
        return int(handler(ns))
    except ImportError as exc:  # rclpy or a message package is imported by the node itself
        raise InputError(
            "ros", f"needs ROS 2 (rclpy): pip install 'teamsearch[ros]' ({exc})"
        ) from None
