"""The ``teamsearch ros ...`` subcommands (wired into :mod:`teamsearch.cli`).

::

    teamsearch ros serve --params FILE                   centralised search server
    teamsearch ros agent --name NAME --rank K --params FILE   one decentralised agent
    teamsearch ros sim SCENARIO [--seed S] [--time-scale X] [--rate HZ] [--max-time S]
    teamsearch ros demo [SCENARIO] [--agents] [--time-scale X (default 3)]   sim + serve (or
                                                         agents), one command
    teamsearch ros params SCENARIO [--out FILE]          a parameters file for a scenario
    teamsearch ros record --params FILE --out BAG         record a live search (rosbag2, MCAP)
    teamsearch ros rviz-config [--params FILE]           an RViz config for the search topics

Handlers return the exit status; a bad flag or file raises
:class:`~teamsearch.errors.InputError`, which the main CLI prints as one line (exit 2).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from teamsearch.errors import InputError
from teamsearch.ros.params import AGENT_NODE, SERVER_NODE, SIM_NODE, RosParams, load_params

DEFAULT_SCENARIO = "paper-13m-3r-v1"


def _number(kind: type[int] | type[float], minimum: float, *, strict: bool = False) -> Any:
    """An argparse type: a finite ``kind`` ≥ ``minimum`` (> when ``strict``)."""
    what = "a whole number" if kind is int else "a number"
    bound = f"{'>' if strict else '>='} {minimum:g}"

    def parse(text: str) -> int | float:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what} {bound}, got {text!r}") from None
        if not math.isfinite(value) or value < minimum or (strict and value == minimum):
            raise argparse.ArgumentTypeError(f"must be {bound}, got {text}")
        return value

    return parse


_positive_float = _number(float, 0.0, strict=True)
_rank = _number(int, 1)
_seed = _number(int, 0)


def add_ros_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``ros`` and its subcommands to an argparse ``subparsers``; returns the ``ros`` parser.

    Each leaf parser sets ``handler``: ``args.handler(args) -> int``.
    """
    ros: argparse.ArgumentParser = subparsers.add_parser(
        "ros", help="ROS 2 nodes: serve | agent | sim | demo | params"
    )
    sub = ros.add_subparsers(dest="ros_command", metavar="ROS_COMMAND", required=True)

    serve = sub.add_parser("serve", help="centralised search server")
    serve.add_argument("--params", required=True, type=Path, help="parameters YAML")
    serve.add_argument("--node-name", default=SERVER_NODE, help="node name / params section")
    serve.add_argument("--quiet", action="store_true", help="no JSON event lines on stdout")
    serve.set_defaults(handler=cmd_serve)

    agent = sub.add_parser("agent", help="one decentralised agent (runs on the robot)")
    agent.add_argument("--name", required=True, help="this robot's name (a key of robots:)")
    agent.add_argument("--rank", type=_rank, default=None, help="its rank, 1 = leader")
    agent.add_argument("--params", required=True, type=Path, help="parameters YAML")
    agent.add_argument("--quiet", action="store_true", help="no JSON event lines on stdout")
    agent.set_defaults(handler=cmd_agent)

    sim = sub.add_parser("sim", help="simulated robots over ROS (no Gazebo)")
    sim.add_argument("scenario", help="registered scenario id or scenario YAML")
    sim.add_argument("--seed", type=_seed, default=0)
    sim.add_argument(
        "--params",
        type=Path,
        default=None,
        help="parameters YAML (default: derived from the scenario)",
    )
    sim.add_argument(
        "--time-scale",
        dest="time_scale",
        type=_positive_float,
        default=1.0,
        help="simulated seconds per wall second (default 1)",
    )
    sim.add_argument(
        "--rate",
        dest="rate_hz",
        type=_positive_float,
        default=None,
        help="publish poses and /clock at this rate, per simulated second (default: every "
        "simulation step)",
    )
    sim.add_argument(
        "--max-time",
        dest="max_time_s",
        type=_positive_float,
        default=None,
        help="end after this many simulated seconds",
    )
    sim.add_argument(
        "--progress-every",
        dest="progress_every_s",
        type=_positive_float,
        default=None,
        help="print a progress line every S simulated seconds",
    )
    sim.add_argument(
        "--wait-for-plans",
        dest="wait_for_plans_s",
        type=float,
        default=30.0,
        help="hold the clock at 0 until every robot has a path, at most S wall "
        "seconds (0: start at once; default 30)",
    )
    sim.add_argument(
        "--lockstep",
        dest="lockstep_s",
        type=_positive_float,
        default=None,
        help="never run more than S simulated seconds ahead of the newest stamp heard from "
        "each planner (heartbeats, plans): a starved planner holds the clock (default: off)",
    )
    sim.add_argument("--quiet", action="store_true", help="no JSON event lines on stdout")
    sim.set_defaults(handler=cmd_sim)

    demo = sub.add_parser("demo", help="sim + serve (or --agents) as subprocesses, one command")
    demo.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO)
    demo.add_argument("--seed", type=_seed, default=0)
    demo.add_argument("--time-scale", dest="time_scale", type=_positive_float, default=3.0,
                      help="simulated seconds per wall second (default 3)")
    demo.add_argument("--max-time", dest="max_time_s", type=_positive_float, default=None,
                      help="end after this many simulated seconds (default: the scenario's)")
    demo.add_argument("--quiet", action="store_true",
                      help="print nothing; the exit status says found (0) or not (1)")
    demo.add_argument(
        "--agents",
        action="store_true",
        help="decentralised: one `ros agent` per robot instead of `ros serve`",
    )
    demo.add_argument(
        "--network",
        action="store_true",
        help="allow DDS beyond localhost (default: localhost only)",
    )
    demo.set_defaults(handler=cmd_demo)

    params = sub.add_parser("params", help="write a parameters YAML matching a scenario")
    params.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO)
    params.add_argument("--out", type=Path, default=None, help="file (default: stdout)")
    params.set_defaults(handler=cmd_params)
    _add_record_parsers(sub)
    return ros


# ------------------------------------------------------------------ recording (issue 18)
def _add_record_parsers(sub: Any) -> None:
    rec = sub.add_parser("record", help="record a live search into a rosbag2 folder (MCAP)")
    rec.add_argument("--params", required=True, type=Path, help="the team's parameters YAML")
    rec.add_argument("--out", required=True, type=Path, help="the bag folder to create")
    rec.add_argument("--max-time", dest="max_time_s", type=_positive_float, default=None,
                     help="stop at this node time, s (default: at SIGINT/SIGTERM)")
    rec.add_argument("--quiet", action="store_true", help="no JSON progress lines on stdout")
    rec.set_defaults(handler=cmd_record)
    rviz = sub.add_parser("rviz-config", help="print an RViz 2 config for the search topics")
    rviz.add_argument("--params", type=Path, default=None,
                      help="the team's parameters YAML (default: paper-13m-3r-v1's team)")
    rviz.set_defaults(handler=cmd_rviz_config)


def cmd_record(args: argparse.Namespace) -> int:
    """``ros record``: the search's topics into ``--out`` until SIGINT/SIGTERM."""
    from teamsearch.fileio import read_text
    from teamsearch.record import require_record_extra

    require_record_extra("ros record")
    from teamsearch.ros.record import RECORD_NODE, run_record

    params = load_params(args.params, node_names=(SERVER_NODE, RECORD_NODE))
    return run_record(params, read_text(args.params), args.out, max_time_s=args.max_time_s,
                      quiet=args.quiet)


def cmd_rviz_config(args: argparse.Namespace) -> int:
    """``ros rviz-config``: an RViz 2 display config on stdout."""
    from teamsearch.record.viewers import rviz_config
    from teamsearch.ros.params import example_params_path

    path = args.params or example_params_path()
    sys.stdout.write(rviz_config(load_params(path, node_names=(SERVER_NODE,))))
    return 0


def load_scenario_ref(name: str) -> Any:
    """A registered scenario id or a scenario YAML path, as a ``ScenarioSpec``."""
    from teamsearch.sim.loading import load_scenario
    from teamsearch.sim.scenarios import get_scenario, list_scenarios

    if name in list_scenarios():
        return get_scenario(name)
    path = Path(name)
    if path.suffix in (".yaml", ".yml") and path.exists():
        return load_scenario(path)
    raise InputError(
        "scenario",
        f"{name!r} is neither a registered scenario "
        f"({', '.join(list_scenarios())}) nor a scenario YAML file",
    )


def cmd_serve(args: argparse.Namespace) -> int:
    """``ros serve``."""
    from teamsearch.ros.server import serve

    params = load_params(args.params, node_names=(args.node_name,))
    return serve(params, events=None if args.quiet else sys.stdout)


def cmd_agent(args: argparse.Namespace) -> int:
    """``ros agent``."""
    from teamsearch.ros.agent import run_agent

    params = load_params(args.params, node_names=(AGENT_NODE, f"{AGENT_NODE}_{args.name}"))
    return run_agent(
        params, name=args.name, rank=args.rank, events=None if args.quiet else sys.stdout
    )


def cmd_sim(args: argparse.Namespace) -> int:
    """``ros sim``: 0 when the target was found, 1 otherwise."""
    from teamsearch.ros.simnode import run_sim

    spec = load_scenario_ref(args.scenario)
    params = None if args.params is None else load_params(args.params, node_names=(SIM_NODE,))
    return run_sim(
        spec,
        seed=args.seed,
        params=params,
        time_scale=args.time_scale,
        max_time_s=args.max_time_s,
        progress_every_s=args.progress_every_s,
        wait_for_plans_s=max(0.0, args.wait_for_plans_s),
        rate_hz=args.rate_hz,
        lockstep_s=args.lockstep_s,
        out=None if args.quiet else sys.stdout,
    )


def cmd_params(args: argparse.Namespace) -> int:
    """``ros params``: the parameters of a scenario's team as a ROS parameters file."""
    from teamsearch.ros.params import dump_params, params_from_scenario

    params = params_from_scenario(load_scenario_ref(args.scenario))
    text = commented_params(dump_params(params), args.scenario)
    if args.out is None:
        sys.stdout.write(text)
    else:
        from teamsearch.fileio import atomic_write_text

        atomic_write_text(args.out, text)
    return 0


def commented_params(text: str, scenario: str) -> str:
    """A parameters YAML ``text`` with the comments of the shipped example file
    (:func:`~teamsearch.ros.params.example_params_path`): its header, with the commands that
    use the file, and the end-of-line comment of every key the example explains (once)."""
    from teamsearch.ros.params import example_params_path

    example = example_params_path().read_text(encoding="utf-8").splitlines()
    notes: dict[str, str] = {}
    for line in example:
        key, sep, rest = line.strip().partition(":")
        _value, hash_, comment = rest.partition("#")
        if sep and hash_ and key.isidentifier():
            notes.setdefault(key, comment.strip())
    header = [f"# teamsearch ROS 2 parameters for the team of scenario {scenario}. Used by:"]
    header += [ln.replace("paper-13m-3r-v1", scenario) for ln in example[2:]
               if ln.startswith("#")]
    out = []
    for line in text.splitlines():
        key = line.strip().partition(":")[0]
        note = notes.pop(key, None)  # once, at the key's first line (robot1's for a robot)
        out.append(f"{line.ljust(28)}  # {note}" if note else line)
    return "\n".join([*header, *out]) + "\n"


def demo_commands(
    params_path: Path,
    scenario: str,
    *,
    seed: int,
    time_scale: float,
    max_time_s: float | None,
    agents: RosParams | None,
) -> dict[str, list[str]]:
    """The command lines ``ros demo`` starts: ``sim`` plus ``serve`` or one ``agent`` each."""
    base = [sys.executable, "-m", "teamsearch.ros"]
    sim = [
        *base,
        "sim",
        scenario,
        "--seed",
        str(seed),
        "--params",
        str(params_path),
        "--time-scale",
        str(time_scale),
    ]
    if max_time_s is not None:
        sim += ["--max-time", str(max_time_s)]
    cmds = {"sim": sim}
    if agents is None:
        cmds["serve"] = [*base, "serve", "--params", str(params_path)]
    else:
        for robot in agents.ranked():
            cmds[f"agent:{robot.name}"] = [
                *base,
                "agent",
                "--name",
                robot.name,
                "--rank",
                str(robot.rank),
                "--params",
                str(params_path),
            ]
    return cmds


def cmd_demo(args: argparse.Namespace) -> int:
    """``ros demo``: the end-to-end ROS demo in one command; prints the sim's summary line."""
    from teamsearch.ros.params import params_from_scenario, write_params

    spec = load_scenario_ref(args.scenario)
    params = params_from_scenario(spec)
    env = dict(os.environ)
    if not args.network:
        env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        if env.get("ROS_DISTRO") == "humble":
            env.setdefault("ROS_LOCALHOST_ONLY", "1")
    env.setdefault("PYTHONUNBUFFERED", "1")
    with tempfile.TemporaryDirectory(prefix="teamsearch-ros-demo-") as tmp:
        params_path = Path(tmp) / "params.yaml"
        write_params(params, params_path)
        cmds = demo_commands(
            params_path,
            args.scenario,
            seed=args.seed,
            time_scale=args.time_scale,
            max_time_s=args.max_time_s,
            agents=params if args.agents else None,
        )
        procs: dict[str, subprocess.Popen[str]] = {}
        try:
            for name, cmd in cmds.items():
                procs[name] = subprocess.Popen(
                    cmd,
                    env=env,
                    text=True,
                    stdout=subprocess.PIPE if name == "sim" else subprocess.DEVNULL,
                )
            if not args.quiet:
                sys.stderr.write(
                    f"teamsearch ros demo: started {', '.join(procs)}; waiting for "
                    "the target to be found...\n"
                )
            sim = procs["sim"]
            planners = [p for n, p in procs.items() if n != "sim"]
            gave_up: list[str] = []

            def watch() -> None:
                # If every planning process has died there is nobody to send plans: stop.
                while sim.poll() is None:
                    if all(p.poll() is not None for p in planners):
                        gave_up.extend(
                            f"{n} (exit {p.returncode})" for n, p in procs.items() if n != "sim"
                        )
                        sim.terminate()
                        return
                    time.sleep(0.2)

            threading.Thread(target=watch, daemon=True).start()
            summary: dict[str, Any] | None = None
            assert sim.stdout is not None
            for line in sim.stdout:
                try:
                    doc = json.loads(line)
                except json.JSONDecodeError:
                    continue
                if doc.get("event") == "summary":
                    summary = doc
                    if not args.quiet:
                        sys.stdout.write(line)
            rc = sim.wait()
        finally:
            for p in procs.values():
                if p.poll() is None:
                    p.terminate()
            deadline = time.monotonic() + 5
            for p in procs.values():
                try:
                    p.wait(timeout=max(0.1, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    p.kill()
    if gave_up:
        raise InputError("ros demo", f"the planning processes died: {', '.join(gave_up)}")
    if summary is None:
        raise InputError("ros demo", f"the sim ended (exit {rc}) without a summary")
    return 0 if summary.get("found") else 1
