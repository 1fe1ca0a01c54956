"""teamsearch.maps."""
