"""The ``teamsearch`` command line: every subcommand, its flags and its handler."""

from __future__ import annotations

import argparse
from pathlib import Path

from teamsearch.cli.args import (
    PROG,
    _add_max_time,
    _add_start_and_resolution,
    _add_video,
    _int_list,
    _name_list,
    _Parser,
    _positive_int,
    _scheduler,
    _seed,
)
from teamsearch.cli.bench import _cmd_bench
from teamsearch.cli.commands import (
    _cmd_demo,
    _cmd_planners,
    _cmd_ros,
    _cmd_run,
    _cmd_scenarios,
    _cmd_suites,
    _cmd_warm_up,
)
from teamsearch.cli.record import _add_evaluate_parser, _add_record, _add_record_episodes


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``teamsearch`` command (used by ``main`` and the docs)."""
    p = _Parser(
        prog=PROG,
        description="Information-theoretic multi-robot target search (Kim, Gupta, Sentis).",
    )
    from teamsearch import __version__

    p.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    d = sub.add_parser("demo", help="3 heterogeneous robots search the embedded demo world")
    d.add_argument("--out", type=Path, default=Path("runs/demo"), help="output folder")
    d.add_argument("--seed", type=_seed, default=0, help="episode seed (default 0)")
    d.add_argument("--planner", default="hierarchical", help="planner (default hierarchical)")
    d.add_argument("--no-animation", action="store_true", help="skip the animation")
    _add_video(d)
    d.set_defaults(handler=_cmd_demo)

    r = sub.add_parser("run", help="one episode: summary.json, figures and animation")
    r.add_argument(
        "scenario",
        metavar="SCENARIO|MAP|FILE.yaml",
        help="a registered scenario id, a scenario YAML file, or any map file (default robots)",
    )
    r.add_argument("--agents", type=_positive_int, help="team size (default: the scenario's)")
    r.add_argument("--planner", default="hierarchical", help="planner (default hierarchical)")
    r.add_argument("--seed", type=_seed, default=0, help="episode seed (default 0)")
    r.add_argument(
        "--out", type=Path, help="output folder (default runs/<scenario>-<planner>-s<seed>)"
    )
    _add_max_time(r)
    _add_start_and_resolution(r)
    r.add_argument("--no-animation", action="store_true", help="skip the animation")
    _add_video(r)
    _add_record(r)
    r.set_defaults(handler=_cmd_run)

    b = sub.add_parser("bench", help="Monte Carlo comparison of planners and team sizes")
    b.add_argument(
        "scenarios",
        nargs="*",
        metavar="SCENARIO|MAP",
        help="registered scenario ids (see `teamsearch scenarios`), suite cells "
        "SUITE/WORLD/START, scenario YAML files or maps (or --suite)",
    )
    b.add_argument(
        "--suite",
        metavar="ID",
        help="run a versioned suite (see `teamsearch suites`): its worlds, team sizes, start "
        "modes and planners; --agents, --start and --planners narrow it",
    )
    b.add_argument(
        "--split",
        choices=("tune", "report"),
        help="with --suite: only the worlds of this half (default: both)",
    )
    b.add_argument(
        "--quick",
        action="store_true",
        help="with --suite: its small tuning variant (a few tune worlds, few episodes)",
    )
    b.add_argument(
        "--agents",
        type=_int_list,
        help="team sizes, e.g. 1,2,3 (default: the scenario's). Fewer robots keep the top of "
        "the hierarchy; more add copies of the lowest-ranked robot at random starts",
    )
    b.add_argument(
        "--planners",
        type=_name_list,
        help="comma-separated planner names, or 'all' (default hierarchical; a suite's own)",
    )
    b.add_argument(
        "--episodes",
        type=_positive_int,
        help="episodes per combination (default 10; a suite's own)",
    )
    b.add_argument("--seed", type=_seed, help="bench seed (default 0; a suite's own)")
    b.add_argument(
        "--out", type=Path, help="output folder (default runs/bench-<what it runs>-<hash of the "
        "settings but --episodes>: the same bench resumes there, more --episodes extend it)"
    )
    b.add_argument(
        "--dry-run", action="store_true",
        help="only print the number of episodes, the estimated time and the folder",
    )
    _add_max_time(b)
    _add_start_and_resolution(b)
    b.add_argument(
        "--workers", type=_positive_int, default=1, help="local worker processes (default 1)"
    )
    b.add_argument(
        "--scheduler",
        type=_scheduler,
        metavar="ADDRESS",
        help="run on a Dask cluster: tcp://HOST:PORT of its scheduler, or 'local' to start a "
        "LocalCluster of --workers processes on this machine",
    )
    b.add_argument("--no-plots", action="store_true", help="skip the figures")
    _add_record_episodes(b)
    b.set_defaults(handler=_cmd_bench)

    s = sub.add_parser("scenarios", help="list the registered scenarios")
    s.set_defaults(handler=_cmd_scenarios)
    su = sub.add_parser("suites", help="list the benchmark suites, their worlds and halves")
    su.set_defaults(handler=_cmd_suites)
    pl = sub.add_parser("planners", help="list the registered planners")
    pl.set_defaults(handler=_cmd_planners)
    w = sub.add_parser(
        "warm-up", help="compile every numba kernel into its on-disk cache (run after install)"
    )
    w.set_defaults(handler=_cmd_warm_up)

    _add_evaluate_parser(sub)

    ros = sub.add_parser(
        "ros", help="ROS 2 nodes: serve | agent | sim | demo | params (needs rclpy)", add_help=False
    )
    ros.add_argument("ros_args", nargs=argparse.REMAINDER)
    ros.set_defaults(handler=_cmd_ros)
    return p
