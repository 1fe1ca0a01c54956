"""``python -m teamsearch.ros ARGS`` is ``teamsearch ros ARGS`` (used by ``ros demo``)."""

from __future__ import annotations

import sys


def main() -> int:
    """Run ``teamsearch ros`` with this process's arguments."""
    from teamsearch.cli import main as cli_main

    return cli_main(["ros", *sys.argv[1:]])


if __name__ == "__main__":
    sys.exit(main())
