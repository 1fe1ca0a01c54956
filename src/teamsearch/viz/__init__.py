"""teamsearch.viz."""
