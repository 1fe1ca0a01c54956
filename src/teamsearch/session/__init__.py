"""One team-search session: maps, target belief, replanning events and plan application.

The simulator drives a :class:`SearchSession` with a simulated world and the ROS nodes drive
it with messages, so both run the same search loop.
"""

from teamsearch.session.layers import SearchedLayer, resample_to_frame
from teamsearch.session.looks import DetectorLooks, Look
from teamsearch.session.session import (
    FuseResult,
    SearchSession,
    SessionConfig,
    TargetEstimate,
    dense_path_crosses,
    split_reason,
)

__all__ = [
    "DetectorLooks",
    "FuseResult",
    "Look",
    "SearchSession",
    "SearchedLayer",
    "SessionConfig",
    "TargetEstimate",
    "dense_path_crosses",
    "resample_to_frame",
    "split_reason",
]
