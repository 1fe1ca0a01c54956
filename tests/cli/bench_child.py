"""``teamsearch bench ARGS`` in a child process that signals itself right after row K is on disk.

Usage: ``python tests/cli/bench_child.py K SIGNAL bench ARGS...``. The K-th
:meth:`ResultsTable.append` completes (row written, flushed, fsynced), then the process sends
itself ``SIGNAL`` (9: as ``kill -9`` would; 2: as Ctrl-C would). The interruption point is an
event, not a moment on the wall clock, so a loaded machine cannot make it land elsewhere.
"""

from __future__ import annotations

import os
import signal
import sys

from teamsearch.cli import main
from teamsearch.experiments.results import ResultsTable, Row


def run(after_rows: int, signum: int, argv: list[str]) -> int:
    """Run the CLI with ``argv``; signal this process after ``after_rows`` appended rows."""
    real_append = ResultsTable.append
    appended = [0]

    def append(self: ResultsTable, row: Row) -> None:
        real_append(self, row)
        appended[0] += 1
        if appended[0] == after_rows:
            os.kill(os.getpid(), signum)

    ResultsTable.append = append  # type: ignore[method-assign]
    # as in a terminal, even when this test run was started with SIGINT ignored (in background)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    return main(argv)


if __name__ == "__main__":
    sys.exit(run(int(sys.argv[1]), int(sys.argv[2]), sys.argv[3:]))
