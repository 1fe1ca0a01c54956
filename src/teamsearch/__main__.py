"""``python -m teamsearch`` runs the command line."""

from teamsearch.cli import main

raise SystemExit(main())
