"""teamsearch.planning."""
