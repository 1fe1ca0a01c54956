"""RViz markers of the planner's candidate goals (``visualization_msgs/MarkerArray``): a
sphere per candidate (the chosen one larger and opaque) and its utility as text, coloured by
robot. The message conversions and checks are in :mod:`teamsearch.ros.messages`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from teamsearch.ros.messages import make_header

__all__ = ["CandidateMarker", "candidate_markers"]


@dataclass(frozen=True)
class CandidateMarker:
    """One candidate goal to draw: where, its utility, whether it was chosen, whose it is."""

    robot: str
    x_m: float
    y_m: float
    utility: float
    chosen: bool


_PALETTE = (
    (0.90, 0.10, 0.10),
    (0.10, 0.45, 0.90),
    (0.10, 0.70, 0.20),
    (0.95, 0.60, 0.05),
    (0.60, 0.20, 0.80),
    (0.05, 0.70, 0.70),
    (0.55, 0.35, 0.15),
    (0.95, 0.30, 0.65),
)


def _marker(header: Header, ns: str, id_: int, type_: int, x: float, y: float, z: float) -> Marker:
    m = Marker()
    m.header = header
    m.ns = ns
    m.id = id_
    m.type = type_
    m.action = Marker.ADD
    m.pose.position = Point(x=x, y=y, z=z)
    m.pose.orientation.w = 1.0
    return m


def candidate_markers(
    candidates: Sequence[CandidateMarker], *, robots: Sequence[str], frame_id: str, t_s: float
) -> MarkerArray:
    """A ``MarkerArray``: a sphere per candidate goal (the chosen one larger and opaque) and a
    text marker with its utility; the first marker is ``DELETEALL`` so stale ones vanish.

    >>> ma = candidate_markers([CandidateMarker("r1", 1.0, 2.0, 3.5, True)], robots=["r1"],
    ...     frame_id="map", t_s=0.0)
    >>> [m.type for m in ma.markers], ma.markers[2].text
    ([0, 2, 9], 'r1 3.50')
    """
    header = make_header(frame_id, t_s)
    out = MarkerArray()
    clear = Marker()
    clear.header = header
    clear.action = Marker.DELETEALL
    markers = [clear]
    colour_of = {name: _PALETTE[i % len(_PALETTE)] for i, name in enumerate(robots)}
    for i, cand in enumerate(candidates):
        r, g, b = colour_of.get(cand.robot, (0.5, 0.5, 0.5))
        size = 0.4 if cand.chosen else 0.2
        sphere = _marker(header, f"{cand.robot}/goals", i, Marker.SPHERE, cand.x_m, cand.y_m, 0.0)
        sphere.scale.x = sphere.scale.y = sphere.scale.z = size
        sphere.color = ColorRGBA(r=r, g=g, b=b, a=1.0 if cand.chosen else 0.5)
        text = _marker(
            header, f"{cand.robot}/utility", i, Marker.TEXT_VIEW_FACING, cand.x_m, cand.y_m, 0.3
        )
        text.scale.z = 0.25
        text.color = ColorRGBA(r=r, g=g, b=b, a=1.0)
        text.text = f"{cand.robot} {cand.utility:.2f}"
        markers += [sphere, text]
    out.markers = markers
    return out
