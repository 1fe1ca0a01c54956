"""teamsearch: information-theoretic hierarchical multi-robot target search.

An implementation of Kim, Gupta and Sentis, "Information-Theoretic Based Target Search with
Multiple Agents": an occupancy/entropy map and a Bayesian target belief fused from every robot's
ray sensor, a hierarchical team planner choosing each robot's path by information gain minus
travel cost, a dynamic-window controller, a simulator, baselines, benchmarks and ROS 2 nodes.
"""

from teamsearch.errors import InputError, OutOfBoundsError, PlanningError, TeamsearchError
from teamsearch.geometry.frame import Frame

__version__ = "0.1.0"

__all__ = [
    "Frame",
    "InputError",
    "OutOfBoundsError",
    "PlanningError",
    "TeamsearchError",
    "__version__",
]
