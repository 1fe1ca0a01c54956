"""Planning: shortest paths, frontiers, cell decomposition, information gain, team planners.

The paper's planner is :class:`HierarchicalPlanner` (``make_planner("hierarchical")``); see
:mod:`teamsearch.planning.hierarchical` for Algorithm 1 and :mod:`teamsearch.planning.types`
for the utility U(s) = IG(s) − w_c·|s|/v_max.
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
