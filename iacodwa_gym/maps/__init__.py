"""Maps: the one coordinate convention and the grid (:mod:`~iacodwa_gym.maps.grid`), the
robot's configuration space (:mod:`~iacodwa_gym.maps.geodesic`), map files
(:mod:`~iacodwa_gym.maps.io`, :mod:`~iacodwa_gym.maps.formats`), procedural families
(:mod:`~iacodwa_gym.maps.generators`) and the shipped maps (:mod:`~iacodwa_gym.maps.shipped`).

The public names are re-exported here: ``from iacodwa_gym.maps import load_map`` works.
"""

from iacodwa_gym.maps.catalogue import (
    META_SUFFIX,
    SHIPPED_MAPS_DIR,
    list_maps,
    shipped_map_path,
)
from iacodwa_gym.maps.grid import (
    NEIGHBOUR_COSTS,
    NEIGHBOUR_OFFSETS,
    DistanceField,
    MapError,
    MapMeta,
    OccupancyGrid,
    bilinear_at,
    inflation_kernel,
    neighbour_mask,
    polyline_free_uw,
    segment_free_uw,
)
from iacodwa_gym.maps.io import (
    Scenario,
    barn_world,
    load_map,
    meta_path,
    read_scen,
    resolve_map_path,
    save_map,
    save_meta,
)

__all__ = [
    "META_SUFFIX",
    "NEIGHBOUR_COSTS",
    "NEIGHBOUR_OFFSETS",
    "SHIPPED_MAPS_DIR",
    "DistanceField",
    "MapError",
    "MapMeta",
    "OccupancyGrid",
    "Scenario",
    "barn_world",
    "bilinear_at",
    "inflation_kernel",
    "list_maps",
    "load_map",
    "meta_path",
    "neighbour_mask",
    "polyline_free_uw",
    "read_scen",
    "resolve_map_path",
    "save_map",
    "save_meta",
    "segment_free_uw",
    "shipped_map_path",
]
