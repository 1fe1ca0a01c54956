"""Planning: shortest paths, frontiers, cell decomposition, information gain, team planners.

The paper's planner is :class:`HierarchicalPlanner` (``make_planner("hierarchical")``); see
:mod:`teamsearch.planning.hierarchical` for Algorithm 1 and :mod:`teamsearch.planning.types`
for the utility U(s) = IG(s) − c(s), the travel time priced at the robot's information rate.
A heterogeneous team on a shared map:

>>> import numpy as np
>>> from teamsearch.geometry import Frame
>>> occ = np.full((20, 20), -1, np.int8)      # 10 m x 10 m at 0.5 m, mostly unknown
>>> occ[:, :6] = 0                            # the explored strip on the left
>>> occ[8:12, 3] = 100                        # a known obstacle
>>> view = PlanningView.from_arrays(Frame(0.0, 0.0, 0.5, 20, 20), occ)
>>> team = [RobotState(RobotSpec("scout", 1.5, 1.0, 3.0, 0.2, rank=1), 1.0, 1.0),
...         RobotState(RobotSpec("mule", 0.5, 1.5, 2.0, 0.3, rank=2), 1.0, 8.0)]
>>> plan = make_planner("hierarchical", PlannerConfig(horizon_s=6.0)).plan(
...     view, team, np.random.default_rng(0))
>>> for p in plan.plans:
...     print(p.robot, p.status, np.round(p.waypoints_xy, 2).tolist(), round(p.utility, 2))
scout ok [[1.0, 1.0], [4.75, 4.75], [6.25, 4.75]] 1.57
mule ok [[1.0, 8.0], [2.75, 8.25]] -0.21
"""

from teamsearch.planning.baselines import (
    CoordinatedFrontierPlanner,
    LawnmowerPlanner,
    NearestFrontierPlanner,
    RandomFrontierPlanner,
)
from teamsearch.planning.decomposition import (
    DecompCell,
    Decomposition,
    vertical_cell_decomposition,
)
from teamsearch.planning.frontiers import FrontierCluster, frontier_clusters, frontier_mask
from teamsearch.planning.hierarchical import HierarchicalPlanner
from teamsearch.planning.information import (
    ClaimLedger,
    fov_half_width_cells,
    fov_mask,
    information_gain,
)
from teamsearch.planning.paths import (
    GridPath,
    SearchTree,
    distance_field_from,
    shortest_path,
    shortest_path_tree,
    shortest_paths_from,
    traversal_cost,
)
from teamsearch.planning.registry import available_planners, make_planner, register_planner
from teamsearch.planning.reparam import densify, path_length_m, reparameterize
from teamsearch.planning.types import (
    Candidate,
    Planner,
    PlannerConfig,
    PlanningView,
    RobotPlan,
    RobotSpec,
    RobotState,
    TeamPlan,
)

__all__ = [
    "Candidate",
    "ClaimLedger",
    "CoordinatedFrontierPlanner",
    "DecompCell",
    "Decomposition",
    "FrontierCluster",
    "GridPath",
    "HierarchicalPlanner",
    "LawnmowerPlanner",
    "NearestFrontierPlanner",
    "Planner",
    "PlannerConfig",
    "PlanningView",
    "RandomFrontierPlanner",
    "RobotPlan",
    "RobotSpec",
    "RobotState",
    "SearchTree",
    "TeamPlan",
    "available_planners",
    "densify",
    "distance_field_from",
    "fov_half_width_cells",
    "fov_mask",
    "frontier_clusters",
    "frontier_mask",
    "information_gain",
    "make_planner",
    "path_length_m",
    "register_planner",
    "reparameterize",
    "shortest_path",
    "shortest_path_tree",
    "shortest_paths_from",
    "traversal_cost",
    "vertical_cell_decomposition",
]
