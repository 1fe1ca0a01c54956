"""teamsearch.sensing."""
