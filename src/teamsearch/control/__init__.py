"""teamsearch.control."""
