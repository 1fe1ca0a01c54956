"""The ``teamsearch`` command: parse, build the configuration, call the library, write results.

Subcommands::

    teamsearch demo [--out DIR]                      3 heterogeneous robots on demo-3r-v1
    teamsearch run SCENARIO|MAP|FILE.yaml [...]      one episode: summary.json + figures
    teamsearch bench SCENARIO|MAP... [...]           Monte Carlo comparison, resumable
    teamsearch bench --suite quality-v1 [--quick]    a versioned benchmark suite
    teamsearch evaluate BAG [--out DIR]              the same metrics from a ROS 2 bag
    teamsearch scenarios                             the registered scenarios
    teamsearch suites                                the benchmark suites
    teamsearch planners                              the registered planners
    teamsearch ros serve|agent|sim ...               ROS 2 nodes (needs rclpy)

Errors a user can cause (a bad flag, file or value) print ONE line
``teamsearch: error: <message>`` on stderr and exit with status 2; Ctrl-C exits with 130.
Every output file is written atomically (a temporary file in the same folder, then
``os.replace``), so an interrupted command leaves either the old file or the new one.

One file per job: :mod:`.args` (the parser class and flag types), :mod:`.parser` (every
subcommand's flags), :mod:`.commands` (the small subcommands), :mod:`.episode` (``demo`` and
``run``), :mod:`.bench`, :mod:`.record` (bags and ``evaluate``) and :mod:`.output` (what they
share); :func:`main` is here.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from teamsearch.cli.args import DEMO_SCENARIO, PROG, _UsageError
from teamsearch.cli.commands import _cmd_ros
from teamsearch.cli.episode import FEW_CELLS, LONG_EPISODE_S, size_notes
from teamsearch.cli.output import END_REASONS
from teamsearch.cli.parser import build_parser
from teamsearch.errors import TeamsearchError

__all__ = [
    "DEMO_SCENARIO",
    "END_REASONS",
    "FEW_CELLS",
    "LONG_EPISODE_S",
    "PROG",
    "build_parser",
    "main",
    "size_notes",
]

# ------------------------------------------------------------------ entry point
def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``teamsearch`` command; returns the exit status.

    Args:
        argv: the arguments after the program name (default ``sys.argv[1:]``).

    Returns:
        0 on success, 2 on a usage or input error (one line on stderr), 130 on Ctrl-C.

    >>> main(["bench", "x", "--episodes", "0"])
    2
    """
    try:
        try:
            argl = list(sys.argv[1:] if argv is None else argv)
            if argl[:1] == ["ros"]:  # everything after `ros` belongs to the ROS adapter
                return _cmd_ros(argparse.Namespace(ros_args=argl[1:]), sys.stdout)
            args = build_parser().parse_args(argl)
            return int(args.handler(args, sys.stdout))
        except _UsageError as exc:
            _error(str(exc))
        except TeamsearchError as exc:
            _error(str(exc))
        except SystemExit as exc:  # --help / --version
            return exc.code if isinstance(exc.code, int) else 0
    except KeyboardInterrupt:
        sys.stderr.write(f"\n{PROG}: interrupted\n")
        return 130
    return 2


def _error(message: str) -> None:
    line = " ".join(message.split())  # one line, whatever the message holds
    sys.stderr.write(f"{PROG}: error: {line}\n")
