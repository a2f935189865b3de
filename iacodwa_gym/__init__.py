"""iacodwa_gym: IndoorAGV-v0, a Gymnasium benchmark for indoor AGV navigation on grid maps."""

from typing import Any

from iacodwa_gym.maps import MapError, MapMeta, OccupancyGrid, list_maps, load_map, save_map
from iacodwa_gym.registration import ENV_ID, register_envs

register_envs()

# The env pulls in pymunk; it is imported on first use of these names.
_LAZY = {
    "IndoorAGVEnv": "iacodwa_gym.env",
    "EnvConfig": "iacodwa_gym.config",
    "RewardWeights": "iacodwa_gym.config",
    "ConfigError": "iacodwa_gym.validation",
    "RandomMapEnv": "iacodwa_gym.wrappers",
    "RecordEpisode": "iacodwa_gym.wrappers",
    "RobotPreset": "iacodwa_gym.robot",
    "PRESETS": "iacodwa_gym.robot",
    "get_preset": "iacodwa_gym.robot",
    "SensorConfig": "iacodwa_gym.sensors",
    "get_sensor": "iacodwa_gym.sensors",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'iacodwa_gym' has no attribute {name!r}")


__all__ = [
    "ENV_ID",
    "MapError",
    "MapMeta",
    "OccupancyGrid",
    "list_maps",
    "load_map",
    "save_map",
    *_LAZY,
]
__version__ = "0.1.0"
