"""teamsearch.belief."""
