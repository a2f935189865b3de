"""iacodwa_gym: IndoorAGV-v0, a Gymnasium benchmark for indoor AGV navigation on grid maps."""

from iacodwa_gym.maps import MapError, MapMeta, OccupancyGrid

__all__ = ["MapError", "MapMeta", "OccupancyGrid"]
__version__ = "0.1.0"
