"""teamsearch.sim."""
