"""Geometry: the frame that owns world↔cell conversion."""

from teamsearch.geometry.frame import Frame

__all__ = ["Frame"]
