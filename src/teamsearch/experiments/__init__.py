"""teamsearch.experiments."""
