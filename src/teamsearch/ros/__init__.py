"""teamsearch.ros."""
