"""Recording (issue 18): ``run --record``/``--live``, ``bench --record-episodes`` and
``teamsearch evaluate BAG``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any, TextIO

from teamsearch.cli.args import PROG, _positive_float, _whole_number
from teamsearch.cli.output import _fmt, _make_dir, _say_written, _table, _write_json
from teamsearch.errors import InputError


# ------------------------------------------------------------------ recording (issue 18)
def _add_record(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--record",
        action="store_true",
        help="also write the run as a ROS 2 bag, <out>/bag/ (rosbag2, MCAP storage: the live "
        "nodes' topics plus /truth/...); needs teamsearch[record]",
    )
    p.add_argument(
        "--live",
        action="store_true",
        help="serve the same topics over the Foxglove WebSocket protocol while the run goes "
        "on (ws://127.0.0.1:8765), at --live-speed simulated seconds per wall second",
    )
    p.add_argument("--live-port", type=int, default=8765, help="live server port (default 8765)")
    p.add_argument(
        "--live-host", default="127.0.0.1", help="live server address (default 127.0.0.1)"
    )
    p.add_argument(
        "--live-speed",
        type=_positive_float,
        default=1.0,
        help="with --live: simulated seconds per wall second (default 1)",
    )


def _open_recorder(out_dir: Path, spec: Any, planner: str, seed: int, args: Any) -> Any:
    from teamsearch.record import require_record_extra

    require_record_extra("--live" if args.live else "--record")
    from teamsearch.record.recorder import Outputs, open_recorder

    if not 0 <= args.live_port <= 65535:
        raise InputError("--live-port", f"must be 0..65535, got {args.live_port}")
    outputs = Outputs(
        bag_dir=out_dir / "bag" if args.record else None,
        live_port=args.live_port if args.live else None,
        live_host=args.live_host,
    )
    rec = open_recorder(
        outputs, spec, planner=planner, seed=seed, live_speed=args.live_speed if args.live else None
    )
    if args.live:
        port = rec.sink.live_port
        sys.stderr.write(f"{PROG}: live on ws://{args.live_host}:{port} (Foxglove: Open "
                         "connection -> Foxglove WebSocket)\n")
        sys.stderr.flush()
    return rec


def _add_record_episodes(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--record-episodes",
        type=lambda text: _whole_number(text, 0),
        default=0,
        metavar="N",
        help="also write the first N episodes as ROS 2 bags, <out>/bags/<episode>/ (each "
        "episode run again with its seed: the same episode); needs teamsearch[record]",
    )


def _record_bench_episodes(
    args: argparse.Namespace, settings: Any, team_size: Any, stdout: TextIO
) -> list[Path]:
    """The first ``--record-episodes`` tasks of the bench, run again into bags (same seed,
    same episode: the simulator is deterministic)."""
    if not args.record_episodes:
        return []
    from teamsearch.record import require_record_extra

    require_record_extra("--record-episodes")
    from teamsearch.experiments.bench import bench_tasks
    from teamsearch.experiments.episode import run_recorded, task_scenario
    from teamsearch.record.recorder import Outputs, open_recorder

    written = []
    for task in bench_tasks(settings, team_size)[: args.record_episodes]:
        stem = Path(task.scenario).stem if Path(task.scenario).suffix else task.scenario
        name = f"{stem.replace('/', '-')}-{task.planner}-n{task.agents}-e{task.episode}"
        bag = args.out / "bags" / name
        if bag.exists():  # a resumed bench keeps the bags it wrote
            continue
        spec = task_scenario(task)
        rec = open_recorder(Outputs(bag_dir=bag), spec, planner=task.planner, seed=task.seed)
        try:
            result = run_recorded(spec, task.planner, task.seed, on_step=rec.observe)
            rec.close(result.end_reason, result.sim_time_s)
        finally:
            rec.close()
        written.append(bag)
    return written


def _add_evaluate_parser(sub: Any) -> None:
    e = sub.add_parser(
        "evaluate",
        help="the simulator's metrics (summary.json, figures) from a ROS 2 bag of a search",
    )
    e.add_argument("bag", type=Path, metavar="BAG", help="a rosbag2 folder (MCAP or sqlite3)")
    e.add_argument("--out", type=Path, help="output folder (default <BAG>/../evaluate)")
    e.add_argument(
        "--params",
        type=Path,
        metavar="FILE",
        help="the robots' specs as a teamsearch ROS parameters file (default: the bag's own "
        "/teamsearch/params)",
    )
    e.add_argument(
        "--topics",
        metavar="FROM:=TO,...",
        help="remap topics, e.g. /map:=/slam/map,/robot1/pose:=/robot1/odom",
    )
    e.set_defaults(handler=_cmd_evaluate)


def _cmd_evaluate(args: argparse.Namespace, stdout: TextIO) -> int:
    from teamsearch.record import require_record_extra

    require_record_extra("evaluate")
    from teamsearch.record.evaluate import evaluate_bag, parse_remaps
    from teamsearch.record.figures import plot_evaluation

    bag = Path(args.bag)
    result = evaluate_bag(bag, params_file=args.params, remap=parse_remaps(args.topics))
    summary = result.summary
    out_dir = _make_dir(args.out if args.out is not None else bag.parent / "evaluate")
    cut = summary["evaluate"]["cut"]
    if cut:
        sys.stderr.write(f"{PROG}: warning: {bag}: {cut}\n")
    _write_json(out_dir / "summary.json", summary)
    rows = [["robot", "poses", "path length", "idle time"]]
    for name, length in summary["path_length_m"].items():
        rows.append(
            [
                name,
                str(summary["evaluate"]["poses"][name]),
                _fmt(length, ".1f", " m"),
                _fmt(summary["evaluate"]["idle_time_s"][name], ".1f", " s"),
            ]
        )
    _table(rows, stdout)
    stdout.write("\n")
    _table(
        [
            ["result", "value"],
            ["target found", "yes" if summary["found"] else "no"],
            ["time to find", _fmt(summary["time_to_find_s"], ".1f", " s")],
            ["time to 95 % coverage", _fmt(summary["time_to_95_coverage_s"], ".1f", " s")],
            ["coverage efficiency", _fmt(summary["coverage_efficiency"], ".2f", " (T_lb / T_95)")],
            ["final coverage", _fmt(100 * summary["final_coverage"], ".1f", " %")],
            ["field-of-view overlap", _fmt(summary["evaluate"]["fov_overlap"], ".2f")],
            ["bag time", _fmt(summary["sim_time_s"], ".1f", " s")],
        ],
        stdout,
    )
    written = [out_dir / "summary.json", *plot_evaluation(result, out_dir)]
    _say_written(written, stdout)
    return 0
