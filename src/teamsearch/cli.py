"""Command line (placeholder until the CLI lands)."""

from __future__ import annotations

from collections.abc import Sequence


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``teamsearch`` command."""
    return 0
