"""The shipped maps: the builders of the generated ones (``paper_50x50``, ``indoor_lab``), the
writer of the indoor lab's ROS files, and (re-exported from :mod:`iacodwa_gym.maps.catalogue`)
the lookup of the shipped map files by name through ``importlib.resources``.

Both generated maps are seeded: ``python scripts/render_maps.py --rebuild`` writes them again
byte for byte.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy import ndimage

from iacodwa_gym.maps.catalogue import SHIPPED_MAPS_DIR, list_maps, shipped_map_path
from iacodwa_gym.maps.formats import format_pgm
from iacodwa_gym.maps.generators import LICENCE, Point, rectangles
from iacodwa_gym.maps.grid import MapMeta, OccupancyGrid
from iacodwa_gym.maps.io import save_meta

__all__ = [
    "SHIPPED_MAPS_DIR",
    "indoor_lab_image",
    "indoor_lab_meta",
    "list_maps",
    "paper_50x50_map",
    "shipped_map_path",
    "write_indoor_lab",
]


# ===================================================================== shipped map builders
PAPER_50X50_SEED = 2022
PAPER_50X50_START = (3.5, 0.5)
PAPER_50X50_GOAL = (47.5, 45.5)
PAPER_50X50_KWARGS: dict[str, Any] = {
    "size": (50, 50),
    "resolution": 1.0,
    "density": 0.26,
    "min_side": 2,
    "max_side": 7,
    "l_shapes": 0.45,
    "gap": 2,
    "clear_radius": 2.0,
    "start": PAPER_50X50_START,
    "goal": PAPER_50X50_GOAL,
    "min_corridor": 2,
}


def paper_50x50_map(seed: int = PAPER_50X50_SEED) -> OccupancyGrid:
    """The shipped ``paper_50x50`` map: 50x50 cells of 1 m, mixed rectangles and L-shapes
    placed at random (seeded), at least 2 free cells between obstacles, start (3.5, 0.5) and
    goal (47.5, 45.5) joined by a route at least 2 cells wide (the setting of the article's
    Section 6.3.2, whose own map is not public)."""
    g = rectangles(np.random.default_rng(seed), **PAPER_50X50_KWARGS)
    meta = MapMeta(
        name="paper_50x50",
        source=(
            f"generated: iacodwa_gym.maps.shipped.paper_50x50_map(seed={seed}), i.e."
            f" rectangles(np.random.default_rng({seed}), **PAPER_50X50_KWARGS); rebuild with"
            " python scripts/render_maps.py --rebuild. Setting of Xiao et al. (2022),"
            " Section 6.3.2 (their map is not public)"
        ),
        licence=LICENCE,
        start=PAPER_50X50_START,
        goal=PAPER_50X50_GOAL,
    )
    return OccupancyGrid(g.cells, g.resolution, g.origin, meta)


# ------------------------------------------------------------------- indoor lab (ROS map)
INDOOR_LAB_SEED = 7
INDOOR_LAB_RESOLUTION = 0.05  # metres per pixel, as a Kinect/gmapping map
INDOOR_LAB_ROOM = (8.0, 6.0)  # inner width, height of the room, metres
INDOOR_LAB_WALL = 0.15  # metres
INDOOR_LAB_MARGIN = 0.10  # unknown (never seen) border outside the walls, metres
INDOOR_LAB_START = (1.0, 1.0)  # in room coordinates (metres from the inner bottom-left)
INDOOR_LAB_GOAL = (7.0, 5.0)
INDOOR_LAB_TASKS = {"to_island_desk": (INDOOR_LAB_START, (4.0, 3.75))}
# Furniture in room coordinates: (x0, y0, x1, y1), metres.
INDOOR_LAB_FURNITURE = {
    "bench_top": (0.8, 5.3, 3.2, 6.0),
    "bench_right": (7.3, 1.8, 8.0, 4.2),
    "island_desk": (3.0, 2.6, 4.8, 3.4),
    "desk_bottom": (5.2, 0.0, 6.8, 0.6),
    "pillar": (5.8, 3.9, 6.2, 4.3),
}
PGM_OCCUPIED, PGM_UNKNOWN, PGM_FREE = 0, 205, 254  # ROS map_saver's pixel values


def indoor_lab_image(seed: int = INDOOR_LAB_SEED) -> np.ndarray:
    """Pixels (row 0 = top; 0 occupied, 205 unknown, 254 free) of the shipped ``indoor_lab``
    map: an 8 m x 6 m lab at 0.05 m per pixel with walls, benches, a desk island, a pillar,
    a few boxes placed at random, and sensor-noise speckle along wall and furniture edges,
    like a map built from a Kinect depth camera."""
    rng = np.random.default_rng(seed)
    res = INDOOR_LAB_RESOLUTION
    border = INDOOR_LAB_MARGIN + INDOOR_LAB_WALL
    width_m = INDOOR_LAB_ROOM[0] + 2 * border
    height_m = INDOOR_LAB_ROOM[1] + 2 * border
    w, h = round(width_m / res), round(height_m / res)

    def px(x0: float, y0: float, x1: float, y1: float) -> tuple[slice, slice]:
        """Pixel window of a rectangle in room coordinates."""
        c0 = round((x0 + border) / res)
        c1 = round((x1 + border) / res)
        r0 = h - round((y1 + border) / res)
        r1 = h - round((y0 + border) / res)
        return slice(max(r0, 0), min(r1, h)), slice(max(c0, 0), min(c1, w))

    img = np.full((h, w), PGM_UNKNOWN, dtype=np.uint8)
    m = round(INDOOR_LAB_MARGIN / res)
    img[m : h - m, m : w - m] = PGM_OCCUPIED  # walls
    img[px(0.0, 0.0, *INDOOR_LAB_ROOM)] = PGM_FREE
    solid = np.zeros((h, w), dtype=bool)
    for x0, y0, x1, y1 in INDOOR_LAB_FURNITURE.values():
        solid[px(x0, y0, x1, y1)] = True
    # A few boxes, 0.3-0.5 m, kept 0.9 m away from everything else and from the task points.
    keep_clear = [INDOOR_LAB_START, INDOOR_LAB_GOAL] + [g for _, g in INDOOR_LAB_TASKS.values()]
    boxes = 0
    for _ in range(200):
        if boxes == 4:
            break
        bw, bh = rng.uniform(0.3, 0.5, size=2)
        x0 = rng.uniform(0.3, INDOOR_LAB_ROOM[0] - 0.3 - bw)
        y0 = rng.uniform(0.3, INDOOR_LAB_ROOM[1] - 0.3 - bh)
        grow = px(x0 - 0.9, y0 - 0.9, x0 + bw + 0.9, y0 + bh + 0.9)
        if solid[grow].any():
            continue
        if any(
            x0 - 0.9 < p[0] < x0 + bw + 0.9 and y0 - 0.9 < p[1] < y0 + bh + 0.9 for p in keep_clear
        ):
            continue
        solid[px(x0, y0, x0 + bw, y0 + bh)] = True
        boxes += 1
    img[solid] = PGM_OCCUPIED
    # Sensor noise: speckle in a 2-pixel band in front of walls and furniture, occupied or
    # unknown (depth shadows), and rare isolated false returns in the open.
    occupied = img == PGM_OCCUPIED
    band = ndimage.binary_dilation(occupied, iterations=2) & (img == PGM_FREE)
    u = rng.random((h, w))
    img[band & (u < 0.06)] = PGM_OCCUPIED
    img[band & (u >= 0.06) & (u < 0.10)] = PGM_UNKNOWN
    lone = (img == PGM_FREE) & (rng.random((h, w)) < 0.0004)
    img[lone] = PGM_OCCUPIED
    return img


def indoor_lab_meta(seed: int = INDOOR_LAB_SEED) -> MapMeta:
    """Metadata of the shipped ``indoor_lab`` map (start, goal and tasks in world metres)."""
    off = INDOOR_LAB_MARGIN + INDOOR_LAB_WALL

    def world(p: Point) -> Point:
        return (round(p[0] + off, 6), round(p[1] + off, 6))

    return MapMeta(
        name="indoor_lab",
        source=(
            f"generated: iacodwa_gym.maps.shipped.indoor_lab_image(seed={seed}); rebuild with"
            " python scripts/render_maps.py --rebuild. A made-up lab in the spirit of the"
            " QBot 2e / Kinect map of Xiao et al. (2022), Section 6.4 (their map is not public)"
        ),
        licence=LICENCE,
        start=world(INDOOR_LAB_START),
        goal=world(INDOOR_LAB_GOAL),
        tasks={k: (world(s), world(g)) for k, (s, g) in INDOOR_LAB_TASKS.items()},
    )


def write_indoor_lab(folder: Path, seed: int = INDOOR_LAB_SEED) -> Path:
    """Write ``indoor_lab.yaml``, ``indoor_lab.pgm`` and ``indoor_lab.meta.yaml`` (ROS
    map_server format: origin (0, 0), trinary, map_saver thresholds) into ``folder``."""
    folder = Path(folder)
    img = indoor_lab_image(seed)
    (folder / "indoor_lab.pgm").write_bytes(format_pgm(img))
    doc = {
        "image": "indoor_lab.pgm",
        "resolution": INDOOR_LAB_RESOLUTION,
        "origin": [0.0, 0.0, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
        "mode": "trinary",
    }
    path = folder / "indoor_lab.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    save_meta(indoor_lab_meta(seed), folder / "indoor_lab.meta.yaml")
    return path
