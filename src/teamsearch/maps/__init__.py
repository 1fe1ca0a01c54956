"""Maps: the occupancy map type, readers and writers for every map format, and map operations.

>>> from teamsearch.maps import load_map, inflate
>>> m = load_map("builtin:paper-13m")
>>> int(inflate(m, 0.25).occupied_mask.sum()) > int(m.occupied_mask.sum())
True
"""

from teamsearch.maps.builtin import builtin_map, builtin_world_names, builtin_world_spec
from teamsearch.maps.grid import FREE, OCCUPIED, UNKNOWN, OccupancyMap
from teamsearch.maps.image import load_image_map
from teamsearch.maps.io import load_map
from teamsearch.maps.movingai import (
    MovingAIScenarios,
    cell_to_movingai,
    load_movingai_grid,
    load_movingai_map,
    load_movingai_scenarios,
    movingai_to_cell,
)
from teamsearch.maps.ops import (
    crop_to_known,
    downsample,
    downsample_to,
    inflate,
    obstacle_distance_m,
    unknown_as_occupied,
)
from teamsearch.maps.ros_yaml import RosMapMetadata, load_ros_map, read_ros_metadata, save_map
from teamsearch.maps.world import (
    Rect,
    WorldSpec,
    load_world_map,
    load_world_spec,
    parse_world_spec,
    rasterize_world,
    world_map,
)

__all__ = [
    "FREE",
    "OCCUPIED",
    "UNKNOWN",
    "MovingAIScenarios",
    "OccupancyMap",
    "Rect",
    "RosMapMetadata",
    "WorldSpec",
    "builtin_map",
    "builtin_world_names",
    "builtin_world_spec",
    "cell_to_movingai",
    "crop_to_known",
    "downsample",
    "downsample_to",
    "inflate",
    "load_image_map",
    "load_map",
    "load_movingai_grid",
    "load_movingai_map",
    "load_movingai_scenarios",
    "load_ros_map",
    "load_world_map",
    "load_world_spec",
    "movingai_to_cell",
    "obstacle_distance_m",
    "parse_world_spec",
    "rasterize_world",
    "read_ros_metadata",
    "save_map",
    "unknown_as_occupied",
    "world_map",
]
