"""The shipped maps: the folder they are installed in and the lookup of their files by name.

The top-level ``maps/`` folder of the repository is installed as the package
``iacodwa_gym.maps.data`` (map files, ``.meta.yaml`` sidecars, README, img/); it is a real
directory in an editable install and in a wheel alike, found through ``importlib.resources``.
A shipped map is a map file with a ``<name>.meta.yaml`` sidecar beside it.
"""

from __future__ import annotations

import difflib
from importlib.resources import files
from pathlib import Path

from iacodwa_gym.maps.grid import MapError

META_SUFFIX = ".meta.yaml"
# Order of preference when a shipped map name matches several files.
MAP_SUFFIXES = (".yaml", ".yml", ".map", ".txt", ".npy", ".pgm", ".png")
# choice: a Path, not a Traversable: the data package is always a plain directory on disk.
SHIPPED_MAPS_DIR = Path(str(files("iacodwa_gym.maps.data")))


def _shipped_index() -> dict[str, Path]:
    folder = SHIPPED_MAPS_DIR
    index: dict[str, Path] = {}
    if not folder.is_dir():
        return index
    for sidecar in folder.glob("*" + META_SUFFIX):
        name = sidecar.name[: -len(META_SUFFIX)]
        for suffix in MAP_SUFFIXES:
            candidate = folder / (name + suffix)
            if candidate.is_file():
                index[name] = candidate
                break
    return index


def list_maps() -> list[str]:
    """Names of the shipped maps (each a map file with a ``.meta.yaml`` sidecar), sorted."""
    return sorted(_shipped_index())


def shipped_map_path(name: str) -> Path:
    """Path of the map file of a shipped map.

    Raises:
        MapError: no shipped map has that name (the message lists them).
    """
    index = _shipped_index()
    if name not in index:
        close = difflib.get_close_matches(name, list(index), n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise MapError(
            f"no map file or shipped map named {name!r}{hint} (shipped maps:"
            f" {', '.join(sorted(index)) or 'none'}; folder {SHIPPED_MAPS_DIR})"
        )
    return index[name]
