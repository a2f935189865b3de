"""IndoorAGV-v0: a differential-drive robot with a range sensor on a grid map, in pymunk.

The environment composes the map (:mod:`iacodwa_gym.maps`), the robot preset
(:mod:`iacodwa_gym.robot`), the sensor (:mod:`iacodwa_gym.sensors`) and the episode metrics
(:mod:`iacodwa_gym.metrics`). See :class:`IndoorAGVEnv` and docs/ENV.md.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pymunk
from gymnasium import spaces
from numba import njit
from scipy import ndimage

from iacodwa_gym import maps as _maps
from iacodwa_gym.maps import MapError, OccupancyGrid, bilinear_at
from iacodwa_gym.metrics import trajectory_metrics
from iacodwa_gym.robot import DiffDriveBody, RobotPreset, get_preset
from iacodwa_gym.sensors import SensorConfig, cast_rays, endpoints_into, get_sensor
from iacodwa_gym.validation import check_number

ENV_ID = "IndoorAGV-v0"
ROBOT_COLLISION_TYPE = 1
WALL_COLLISION_TYPE = 2
GENERATOR_FAMILIES = ("caves", "rectangles", "rooms", "maze")
OBSERVATION_TYPES = ("flat", "dict")
ON_COLLISION = ("terminate", "continue")
RENDER_MODES = ("human", "rgb_array")
GEODESIC_SPACING = 0.1  # metres: target lattice spacing of the geodesic distance field
GEODESIC_MAX_SAMPLES = 1_000_000
START_MARGIN = 0.01  # metres of clearance beyond the radius at a drawn start or goal
MAX_SUBSTEP_TRAVEL = 0.1  # a physics sub-step moves the robot at most this fraction of its radius


class ConfigError(ValueError):
    """An env keyword or reset option is unknown or out of range; the message names it."""


# --------------------------------------------------------------------- configuration
@dataclass(frozen=True)
class RewardWeights:
    """Weights of the named reward terms (see :class:`IndoorAGVEnv`, Rewards).

    Attributes:
        progress: per metre of geodesic distance to the goal gained.
        time: subtracted every step.
        collision: subtracted on a step with a contact.
        goal: added on reaching the goal.
        clearance: weight of the clearance penalty (0 = off).
        safety_distance: metres between body and obstacle below which the clearance penalty
            grows linearly from 0 to ``clearance``.
    """

    progress: float = 1.0
    time: float = 0.01
    collision: float = 10.0
    goal: float = 10.0
    clearance: float = 0.0
    safety_distance: float = 0.3

    def __post_init__(self) -> None:
        for f in fields(self):
            positive = f.name == "safety_distance"
            value = check_number(
                "reward_weights",
                f.name,
                getattr(self, f.name),
                low=0.0,
                low_open=positive,
                unit="m" if positive else "",
                error=ConfigError,
            )
            object.__setattr__(self, f.name, value)

    @classmethod
    def from_spec(cls, spec: RewardWeights | Mapping[str, Any] | None) -> RewardWeights:
        if spec is None:
            return cls()
        if isinstance(spec, RewardWeights):
            return spec
        if isinstance(spec, Mapping):
            valid = [f.name for f in fields(cls)]
            unknown = sorted(set(spec) - set(valid))
            if unknown:
                raise ConfigError(
                    f"unknown reward weight(s) {unknown}; valid weights: {', '.join(valid)}"
                )
            return cls(**spec)
        raise ConfigError(
            f"reward_weights must be a mapping or RewardWeights, got {type(spec).__name__}"
        )


DEFAULT_MAP = "aco_classic_20x20"


@dataclass(frozen=True)
class EnvConfig:
    """Everything configurable in IndoorAGV-v0; each field is a keyword of ``gym.make``.

    Attributes:
        map: a shipped map name or a map file path (``load_map``), an :class:`OccupancyGrid`,
            or a generator family name ("caves", "rectangles", "rooms", "maze") to draw a new
            map every episode. None: ``DEFAULT_MAP`` ("aco_classic_20x20").
        map_size: cells (int, or (rows, cols)) of generated maps (None: the family's default).
        map_resolution: metres per cell of generated maps.
        start: (x, y) or (x, y, theta) in metres / radians, or None (map metadata, else
            sampled). A start without theta gets a heading drawn uniformly.
        goal: (x, y) in metres, or None (map metadata, else sampled).
        robot: preset name ("qbot2e", "paper"), a RobotPreset, or a mapping of overrides.
        sensor: sensor name ("lidar", "kinect"), a SensorConfig, or a mapping of overrides.
        n_beams: override of the sensor's beam count.
        max_range: override of the sensor's range, metres.
        dt: control period, seconds (None: the robot preset's, 0.1 s).
        physics_substeps: pymunk steps per control period (None: the fewest that keep each
            sub-step's travel at v_max below ``MAX_SUBSTEP_TRAVEL`` radii, at least 2).
        goal_tolerance: metres; the goal is reached when the centre is closer than this.
        observation: "flat" (one Box) or "dict" (scan, goal, velocity).
        on_collision: "terminate" the episode on contact, or "continue" driving.
        reward_weights: a RewardWeights or a mapping of its fields.
        max_steps: steps before truncation (None: derived from the geodesic start-goal
            distance, see ``time_budget_factor``).
        time_budget_factor: the derived budget is this factor times the time to drive the
            geodesic distance at v_max plus a half turn plus a start from rest.
        actuation_noise: std of the multiplicative per-wheel speed noise (wheel slip); 0 = off.
        sensor_noise: std of additive range noise, metres; 0 = off.
        dropout: probability that a beam returns nothing; 0 = off.
        min_start_goal_distance: metres between sampled start and goal (straight line).
    """

    map: Any = None
    map_size: int | tuple[int, int] | None = None
    map_resolution: float = 1.0
    start: tuple[float, ...] | None = None
    goal: tuple[float, float] | None = None
    robot: Any = "qbot2e"
    sensor: Any = "lidar"
    n_beams: int | None = None
    max_range: float | None = None
    dt: float | None = None
    physics_substeps: int | None = None
    goal_tolerance: float = 0.2
    observation: str = "flat"
    on_collision: str = "terminate"
    reward_weights: Any = field(default_factory=RewardWeights)
    max_steps: int | None = None
    time_budget_factor: float = 3.0
    actuation_noise: float = 0.0
    sensor_noise: float = 0.0
    dropout: float = 0.0
    min_start_goal_distance: float = 2.0

    @classmethod
    def keywords(cls) -> tuple[str, ...]:
        """The valid keywords (the config's fields and ``render_mode``)."""
        return tuple(sorted([f.name for f in fields(cls)] + ["render_mode"]))

    @classmethod
    def from_kwargs(cls, kwargs: Mapping[str, Any]) -> EnvConfig:
        """Build from keywords; an unknown keyword is an error that lists the valid ones."""
        valid = {f.name for f in fields(cls)}
        unknown = sorted(set(kwargs) - valid)
        if unknown:
            raise ConfigError(
                f"{ENV_ID}: unknown keyword(s) {unknown}; valid keywords: "
                f"{', '.join(cls.keywords())}"
            )
        return cls(**kwargs)

    def __post_init__(self) -> None:  # noqa: C901 (one check per field, in order)
        def fail(name: str, msg: str) -> None:
            raise ConfigError(f"{ENV_ID}: {name} {msg}, got {getattr(self, name)!r}")

        def number(name: str, lo: float, hi: float, lo_open: bool = False) -> float:
            value = check_number(
                ENV_ID, name, getattr(self, name), lo, hi, lo_open, error=ConfigError
            )
            object.__setattr__(self, name, value)
            return value

        # map
        m = self.map
        if m is not None and not isinstance(m, (str, Path, OccupancyGrid)):
            fail("map", "must be a map name, a path, an OccupancyGrid or a generator family")
        size = self.map_size
        if size is not None:
            if isinstance(size, (int, np.integer)) and not isinstance(size, bool):
                size = (int(size), int(size))
            if (
                not isinstance(size, (tuple, list))
                or len(size) != 2
                or not all(
                    isinstance(s, (int, np.integer)) and not isinstance(s, bool) for s in size
                )
                or not all(4 <= s <= 4096 for s in size)
            ):
                fail("map_size", "must be None, an int or (rows, cols) with sides in [4, 4096]")
            object.__setattr__(self, "map_size", (int(size[0]), int(size[1])))
        number("map_resolution", 0.0, 100.0, lo_open=True)
        # robot and sensor
        try:
            robot = get_preset(self.robot)
        except ValueError as err:
            raise ConfigError(f"{ENV_ID}: robot: {err}") from None
        object.__setattr__(self, "robot", robot)
        for name, lo, hi in (
            ("n_beams", 1, 4096),
            ("physics_substeps", 1, 1000),
            ("max_steps", 1, 10**9),
        ):
            value = getattr(self, name)
            if value is None:
                continue
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, np.integer))
                or not lo <= value <= hi
            ):
                fail(name, f"must be None or an integer in [{lo}, {hi}]")
            object.__setattr__(self, name, int(value))
        if self.max_range is not None:
            number("max_range", 0.0, 1000.0, lo_open=True)
        number("sensor_noise", 0.0, 10.0)
        number("dropout", 0.0, 0.99)
        try:
            sensor = get_sensor(self.sensor, n_beams=self.n_beams, max_range=self.max_range)
            noise = {}
            if self.sensor_noise > 0:
                noise["noise_std"] = self.sensor_noise
            if self.dropout > 0:
                noise["dropout"] = self.dropout
            sensor = get_sensor(sensor, **noise)
        except ValueError as err:
            raise ConfigError(f"{ENV_ID}: sensor: {err}") from None
        object.__setattr__(self, "sensor", sensor)
        # time
        if self.dt is None:
            object.__setattr__(self, "dt", robot.dt)
        number("dt", 0.0, 1.0, lo_open=True)
        number("goal_tolerance", 0.0, 100.0, lo_open=True)
        number("time_budget_factor", 0.0, 1000.0, lo_open=True)
        number("actuation_noise", 0.0, 1.0)
        number("min_start_goal_distance", 0.0, 1e6)
        if self.observation not in OBSERVATION_TYPES:
            fail("observation", f"must be one of {', '.join(OBSERVATION_TYPES)}")
        if self.on_collision not in ON_COLLISION:
            fail("on_collision", f"must be one of {', '.join(ON_COLLISION)}")
        object.__setattr__(self, "reward_weights", RewardWeights.from_spec(self.reward_weights))
        object.__setattr__(self, "start", _check_point(self.start, "start", allow_theta=True))
        object.__setattr__(self, "goal", _check_point(self.goal, "goal", allow_theta=False))

    @property
    def substeps(self) -> int:
        """Physics sub-steps per control period."""
        if self.physics_substeps is not None:
            return self.physics_substeps
        travel = self.robot.v_max * float(self.dt)
        return max(2, math.ceil(travel / (MAX_SUBSTEP_TRAVEL * self.robot.radius) - 1e-9))


def _check_point(p: Any, name: str, allow_theta: bool) -> tuple[float, ...] | None:
    if p is None:
        return None
    try:
        arr = np.asarray(p, dtype=float)
    except (TypeError, ValueError):
        arr = np.zeros(0)
    sizes = (2, 3) if allow_theta else (2,)
    if arr.ndim != 1 or arr.size not in sizes or not np.isfinite(arr).all():
        shape = "(x, y) or (x, y, theta)" if allow_theta else "(x, y)"
        raise ConfigError(f"{ENV_ID}: {name} must be {shape} finite numbers, got {p!r}")
    return tuple(float(v) for v in arr)


# --------------------------------------------------------------------- maps
def resolve_map(spec: Any) -> OccupancyGrid:
    """A fixed map from a shipped name, a file path or an OccupancyGrid (not a family)."""
    if isinstance(spec, OccupancyGrid):
        return spec
    try:
        return _maps.load_map(spec)
    except (MapError, OSError, KeyError) as err:
        raise ConfigError(
            f"{ENV_ID}: map {str(spec)!r}: {err} (or use a generator family:"
            f" {', '.join(GENERATOR_FAMILIES)})"
        ) from None


def _generate_map(
    family: str,
    rng: np.random.Generator,
    size: tuple[int, int] | None,
    resolution: float,
    radius: float,
) -> OccupancyGrid:
    try:
        from iacodwa_gym.generators import generate
    except ImportError as err:
        raise ConfigError(
            f"{ENV_ID}: map {family!r} is a generator family but iacodwa_gym.generators is not"
            f" available ({err})"
        ) from None
    kwargs: dict[str, Any] = {"resolution": resolution, "robot_radius": radius}
    if size is not None:
        kwargs["size"] = size
    return generate(family, rng, **kwargs)


# --------------------------------------------------------------------- static geometry
@njit(cache=True)
def merge_rectangles(cells: np.ndarray) -> np.ndarray:
    """Cover the blocked cells with disjoint rectangles, greedily.

    Row-major scan: each uncovered blocked cell starts a rectangle that grows right while the
    cells are blocked and uncovered, then down while the whole span is.

    Returns:
        (n, 4) int64 ``(row0, col0, row1, col1)``, ends exclusive.
    """
    h, w = cells.shape
    used = np.zeros((h, w), dtype=np.bool_)
    out = np.empty((h * w, 4), dtype=np.int64)
    n = 0
    for r in range(h):
        for c in range(w):
            if not cells[r, c] or used[r, c]:
                continue
            c1 = c
            while c1 < w and cells[r, c1] and not used[r, c1]:
                c1 += 1
            r1 = r + 1
            while r1 < h:
                ok = True
                for cc in range(c, c1):
                    if not cells[r1, cc] or used[r1, cc]:
                        ok = False
                        break
                if not ok:
                    break
                r1 += 1
            used[r:r1, c:c1] = True
            out[n, 0] = r
            out[n, 1] = c
            out[n, 2] = r1
            out[n, 3] = c1
            n += 1
    return out[:n].copy()


def build_static_geometry(
    space: pymunk.Space,
    grid: OccupancyGrid,
    collision_type: int = WALL_COLLISION_TYPE,
    rects: np.ndarray | None = None,
) -> int:
    """Add the map's blocked cells (merged boxes) and four walls around it to ``space``.

    Returns:
        the number of static shapes added.
    """
    if rects is None:
        rects = merge_rectangles(grid.cells)
    res = grid.resolution
    ox, oy = grid.origin
    h = grid.height
    xmin, ymin, xmax, ymax = grid.bounds
    t = max(1.0, res)  # wall thickness, metres
    boxes = [
        (ox + c0 * res, oy + (h - r1) * res, ox + c1 * res, oy + (h - r0) * res)
        for r0, c0, r1, c1 in rects.tolist()
    ]
    boxes += [
        (xmin - t, ymin - t, xmax + t, ymin),
        (xmin - t, ymax, xmax + t, ymax + t),
        (xmin - t, ymin, xmin, ymax),
        (xmax, ymin, xmax + t, ymax),
    ]
    body = space.static_body
    shapes = []
    for left, bottom, right, top in boxes:
        shape = pymunk.Poly.create_box_bb(body, pymunk.BB(left, bottom, right, top))
        shape.friction = 0.5
        shape.elasticity = 0.0
        shape.collision_type = collision_type
        shapes.append(shape)
    space.add(*shapes)
    return len(shapes)


# --------------------------------------------------------------------- geodesic distance
@njit(cache=True)
def _dijkstra(
    free: np.ndarray, seeds_r: np.ndarray, seeds_c: np.ndarray, seeds_d: np.ndarray, spacing: float
) -> np.ndarray:
    """8-connected Dijkstra on a lattice, no corner cutting, from seeds with initial values."""
    h, w = free.shape
    dist = np.full((h, w), np.inf)
    diag = spacing * math.sqrt(2.0)
    drs = (-1, 1, 0, 0, -1, -1, 1, 1)
    dcs = (0, 0, -1, 1, -1, 1, -1, 1)
    heap = [(np.inf, -1)]
    heap.pop()
    for k in range(seeds_r.shape[0]):
        r = seeds_r[k]
        c = seeds_c[k]
        if seeds_d[k] < dist[r, c]:
            dist[r, c] = seeds_d[k]
            heapq.heappush(heap, (seeds_d[k], r * w + c))
    while len(heap) > 0:
        d, idx = heapq.heappop(heap)
        r = idx // w
        c = idx - r * w
        if d > dist[r, c]:
            continue
        for k in range(8):
            nr = r + drs[k]
            nc = c + dcs[k]
            if nr < 0 or nr >= h or nc < 0 or nc >= w or not free[nr, nc]:
                continue
            if k >= 4:
                if not free[nr, c] or not free[r, nc]:
                    continue
                nd = d + diag
            else:
                nd = d + spacing
            if nd < dist[nr, nc]:
                dist[nr, nc] = nd
                heapq.heappush(heap, (nd, nr * w + nc))
    return dist


@njit(cache=True)
def point_clearance(
    cells: np.ndarray, res: float, ox: float, oy: float, x: float, y: float, limit: float
) -> float:
    """Exact distance (metres) from a point to the nearest blocked cell or the map's edge.

    Only cells within ``limit`` metres are examined: the result is ``min(distance, limit)``.
    0 inside a blocked cell or outside the map.
    """
    h, w = cells.shape
    u = (x - ox) / res
    v = (y - oy) / res
    if u < 0.0 or v < 0.0 or u > w or v > h:
        return 0.0
    best = min(limit / res, u, v, w - u, h - v)
    n = int(math.ceil(best)) + 1
    i0 = int(math.floor(u))
    j0 = int(math.floor(v))
    for j in range(max(j0 - n, 0), min(j0 + n + 1, h)):
        dy = max(j - v, 0.0, v - (j + 1))
        if dy >= best:
            continue
        row = h - 1 - j
        for i in range(max(i0 - n, 0), min(i0 + n + 1, w)):
            if not cells[row, i]:
                continue
            dx = max(i - u, 0.0, u - (i + 1))
            d = math.sqrt(dx * dx + dy * dy)
            if d < best:
                best = d
    return best * res


@njit(cache=True)
def _clearances(cells, res, ox, oy, xs, ys, limit):
    out = np.empty(xs.shape[0])
    for k in range(xs.shape[0]):
        out[k] = point_clearance(cells, res, ox, oy, xs[k], ys[k], limit)
    return out


def clearances(grid: OccupancyGrid, xy: Any, limit: float) -> np.ndarray:
    """:func:`point_clearance` at many points (n, 2), metres, capped at ``limit``."""
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    return _clearances(
        grid.cells,
        grid.resolution,
        grid.origin[0],
        grid.origin[1],
        np.ascontiguousarray(p[:, 0]),
        np.ascontiguousarray(p[:, 1]),
        float(limit),
    )


def _labels_at(lattice: OccupancyGrid, comp: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Component label of the lattice sample under each point, else of a neighbouring one."""
    h, w = comp.shape
    rc = lattice.world_to_cell(xy).reshape(-1, 2)
    r = np.clip(rc[:, 0], 0, h - 1)
    c = np.clip(rc[:, 1], 0, w - 1)
    labs = comp[r, c]
    if (labs == 0).any():
        near = ndimage.maximum_filter(comp, size=3, mode="constant")
        labs = np.where(labs > 0, labs, near[r, c])
    return labs.astype(np.int64)


@dataclass(frozen=True, eq=False)
class GeodesicField:
    """Shortest-path distance (metres) to the goal in the robot's configuration space.

    Computed by 8-connected Dijkstra (no corner cutting) on a lattice finer than the map
    (spacing about ``GEODESIC_SPACING``) whose samples within the robot radius of a blocked
    cell or of the map's edge are blocked; looked up by bilinear interpolation. Samples the
    robot cannot reach hold the value of the nearest reachable sample plus the straight
    distance to it, so the field is finite everywhere and rises away from free space.

    Attributes:
        values: (H, W) metres, row 0 at the top.
        reachable: (H, W) bool, samples connected to the goal.
        spacing: metres between samples.
        origin: world (x, y) of the lattice's bottom-left corner (the map's).
    """

    values: np.ndarray
    reachable: np.ndarray
    spacing: float
    origin: tuple[float, float]

    def __call__(self, xy: Any) -> np.ndarray:
        """Geodesic distance at world points ``(..., 2)``, metres."""
        p = np.asarray(xy, dtype=float)
        flat = p.reshape(-1, 2)
        out = np.array([self.at(float(a), float(b)) for a, b in flat])
        return out.reshape(p.shape[:-1])

    def at(self, x: float, y: float) -> float:
        """Geodesic distance at one world point, metres."""
        return bilinear_at(self.values, self.spacing, self.origin[0], self.origin[1], x, y)

    def reaches(self, xy: Any) -> bool:
        """Whether a world point is within 1.5 samples of a sample connected to the goal."""
        x, y = (float(v) for v in xy)
        h, w = self.reachable.shape
        c = int(math.floor((x - self.origin[0]) / self.spacing))
        r = h - 1 - int(math.floor((y - self.origin[1]) / self.spacing))
        r0, r1 = max(r - 1, 0), min(r + 2, h)
        c0, c1 = max(c - 1, 0), min(c + 2, w)
        return bool(r0 < r1 and c0 < c1 and self.reachable[r0:r1, c0:c1].any())


def configuration_lattice(grid: OccupancyGrid, radius: float) -> OccupancyGrid:
    """The map refined to about ``GEODESIC_SPACING`` and inflated by ``radius`` (edge too)."""
    k = max(1, math.ceil(grid.resolution / GEODESIC_SPACING - 1e-9))
    k = max(1, min(k, int(math.sqrt(GEODESIC_MAX_SAMPLES / grid.cells.size))))
    fine = np.kron(grid.cells, np.ones((k, k), dtype=bool)) if k > 1 else grid.cells
    lattice = OccupancyGrid(fine, grid.resolution / k, grid.origin)
    return lattice.inflate(radius, outside_blocked=True)


def geodesic_field(
    grid: OccupancyGrid, goal: Any, radius: float, lattice: OccupancyGrid | None = None
) -> GeodesicField:
    """The geodesic distance to ``goal`` for a disc of ``radius`` metres (see GeodesicField)."""
    if lattice is None:
        lattice = configuration_lattice(grid, radius)
    s = lattice.resolution
    free = ~lattice.cells
    gx, gy = (float(v) for v in goal)
    h, w = free.shape
    gc = min(max(int(math.floor((gx - grid.origin[0]) / s)), 0), w - 1)
    gr = min(max(h - 1 - int(math.floor((gy - grid.origin[1]) / s)), 0), h - 1)
    free = free.copy()
    free[gr, gc] = True  # the goal's own sample is always a seed
    # Seeds: the free samples within two spacings of the goal, at their straight distance
    # (one seed at the goal's sample would add up to a diagonal spacing everywhere).
    rr, cc = np.mgrid[max(gr - 2, 0) : min(gr + 3, h), max(gc - 2, 0) : min(gc + 3, w)]
    rr, cc = rr.ravel(), cc.ravel()
    keep = free[rr, cc]
    rr, cc = rr[keep], cc[keep]
    centres = lattice.cell_to_world(np.stack([rr, cc], axis=1))
    d0 = np.hypot(centres[:, 0] - gx, centres[:, 1] - gy)
    near = (d0 <= 2.0 * s) | ((rr == gr) & (cc == gc))
    dist = _dijkstra(free, rr[near].astype(np.int64), cc[near].astype(np.int64), d0[near], s)
    reachable = np.isfinite(dist)
    edt, (ir, ic) = ndimage.distance_transform_edt(~reachable, return_indices=True)
    values = np.where(reachable, dist, dist[ir, ic] + edt * s)
    return GeodesicField(np.ascontiguousarray(values), reachable, s, grid.origin)


# --------------------------------------------------------------------- collisions
class ContactMonitor:
    """Counts robot-wall contacts; pymunk's collision callbacks write into it."""

    def __init__(self) -> None:
        self.touching = 0  # contacts in progress
        self.begins = 0  # contacts begun since the last ``take``

    def take(self) -> bool:
        """Whether a contact began or persisted since the last call; resets the counter."""
        hit = self.begins > 0 or self.touching > 0
        self.begins = 0
        return hit


def _on_begin(arbiter: pymunk.Arbiter, space: pymunk.Space, monitor: ContactMonitor) -> None:
    monitor.touching += 1
    monitor.begins += 1
    arbiter.process_collision = True


def _on_separate(arbiter: pymunk.Arbiter, space: pymunk.Space, monitor: ContactMonitor) -> None:
    monitor.touching = max(monitor.touching - 1, 0)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


# --------------------------------------------------------------------- the env
class IndoorAGVEnv(gym.Env):
    """A differential-drive AGV with a range sensor drives to a goal on an indoor grid map.

    ## Description

    The robot (by default a Quanser QBot 2e: a 0.354 m disc, 0.7 m/s, 180 deg/s) starts at a
    pose on an occupancy-grid map and must reach a goal point without hitting the walls. The
    world is simulated in pymunk: blocked cells are merged into static boxes, the map is
    walled in, the robot is a dynamic disc driven as a unicycle through a kinematic control
    body (pivot and gear joints), and collisions are real contacts. A 360 degree lidar (or a
    Kinect-like depth fan) is ray cast against the same cells. The planners of Xiao et al.
    (2022) (IACO, DWA, IDWA, IACO-DWA) and learned policies are played in it.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``: ``a0`` maps linearly to the commanded linear velocity in
    ``[v_min, v_max]`` (v_min = 0: forward only), ``a1`` to the commanded angular velocity in
    ``[-omega_max, omega_max]`` (``robot.action_to_command``). The command is reached within
    the acceleration limits (Eq. 20 of the article; ``robot.next_velocity``). Out-of-range
    actions are clipped; NaN or infinite actions raise ``ValueError``.

    ## Observation Space

    ``observation="flat"`` (default): ``Box(float32)`` of ``n_beams + 5`` values:

    | index          | value                                         | range   |
    |----------------|-----------------------------------------------|---------|
    | 0 .. n-1       | beam range / max_range (beam angles: sensor)  | [0, 1]  |
    | n              | distance to the goal / map diagonal           | [0, 1]  |
    | n + 1, n + 2   | sin, cos of the goal's bearing (robot frame)  | [-1, 1] |
    | n + 3          | v / max(v_max, -v_min)                        | [-1, 1] |
    | n + 4          | omega / omega_max                             | [-1, 1] |

    ``observation="dict"``: ``Dict(scan=Box(0, 1, (n,)), goal=Box(-1, 1, (3,)),
    velocity=Box(-1, 1, (2,)))`` with the same values.

    ## Rewards

    A sum of named terms, each reported in ``info["reward_terms"]`` (weights in
    ``reward_weights``): ``progress`` = w * (decrease of the geodesic distance to the goal,
    metres, computed at reset on the map inflated by the robot radius, so the shaping leads
    around walls, not into dead ends); ``time`` = -w every step; ``collision`` = -w on a step
    with a contact; ``goal`` = +w on reaching the goal; ``clearance`` = -w * max(0, 1 -
    c / safety_distance) with c the body's clearance (off by default).

    ## Starting State

    ``start``/``goal`` keywords or reset options, else the map's metadata, else drawn from
    ``np_random``: a goal at the centre of a free cell with room for the robot, and a start
    cell connected to it in the robot's configuration space, at least
    ``min_start_goal_distance`` away. A start without a heading gets one drawn uniformly.
    The velocity starts at zero. Reset's info carries what a planner needs: ``grid`` (the
    OccupancyGrid), ``resolution``, ``origin``, ``start``, ``goal``, ``robot`` (the preset),
    ``sensor``, ``dt``, ``pose``, ``velocity``; every step's info has ``pose``, ``velocity``,
    ``reward_terms``, ``collision``, ``ranges``, ``scan_points`` and ``scan_hit``.

    ## Episode End

    Terminated when the centre is within ``goal_tolerance`` (0.2 m; the article uses 0.05 m)
    of the goal, or on a contact if ``on_collision="terminate"``. Truncated after
    ``max_steps`` steps, by default ``ceil(time_budget_factor * (g / v_max + pi / omega_max +
    v_max / lin_acc) / dt)`` with g the geodesic start-goal distance. The final step's info
    has ``reason`` ("goal", "collision", "timeout"), ``is_success`` and ``metrics``.

    ## Arguments

    ``gym.make("IndoorAGV-v0", **kwargs)`` with the fields of :class:`EnvConfig` (``map``,
    ``map_size``, ``map_resolution``, ``start``, ``goal``, ``robot``, ``sensor``,
    ``n_beams``, ``max_range``, ``dt``, ``physics_substeps``, ``goal_tolerance``,
    ``observation``, ``on_collision``, ``reward_weights``, ``max_steps``,
    ``time_budget_factor``, ``actuation_noise``, ``sensor_noise``, ``dropout``,
    ``min_start_goal_distance``) and ``render_mode`` ("human", "rgb_array"). Unknown or
    out-of-range keywords raise :class:`ConfigError`, naming the keyword.

    ## Version History

    * v0: initial version.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 10}

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ConfigError(
                f"{ENV_ID}: render_mode must be None or one of {', '.join(RENDER_MODES)},"
                f" got {render_mode!r}"
            )
        self.render_mode = render_mode
        self.config = EnvConfig.from_kwargs(kwargs)
        cfg = self.config
        self.robot: RobotPreset = cfg.robot
        self.sensor: SensorConfig = cfg.sensor
        self.dt = float(cfg.dt)
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / self.dt))}
        self._substeps = cfg.substeps
        self._dt_sub = self.dt / self._substeps
        self._family = (
            cfg.map if isinstance(cfg.map, str) and cfg.map in GENERATOR_FAMILIES else None
        )
        self._fixed_map = None
        if self._family is None:
            self._fixed_map = resolve_map(DEFAULT_MAP if cfg.map is None else cfg.map)
        n = self.sensor.n_beams
        self._n = n
        self._angles = np.ascontiguousarray(self.sensor.angles)
        self._inv_range = 1.0 / self.sensor.max_range
        self._v_scale = max(self.robot.v_max, -self.robot.v_min)
        box_low = np.concatenate([np.zeros(n + 1), -np.ones(4)]).astype(np.float32)
        box_high = np.ones(n + 5, dtype=np.float32)
        if cfg.observation == "flat":
            self.observation_space = spaces.Box(box_low, box_high, dtype=np.float32)
        else:
            self.observation_space = spaces.Dict(
                {
                    "scan": spaces.Box(0.0, 1.0, (n,), np.float32),
                    "goal": spaces.Box(
                        np.array([0, -1, -1], np.float32), np.ones(3, np.float32), dtype=np.float32
                    ),
                    "velocity": spaces.Box(-1.0, 1.0, (2,), np.float32),
                }
            )
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self._dict_obs = cfg.observation == "dict"
        self._terminate_on_collision = cfg.on_collision == "terminate"
        self._w = cfg.reward_weights
        # Per-grid caches (identity of the grid object) and per-episode state.
        self._lattice_cache: tuple[Any, ...] | None = None
        self._rect_cache: tuple[Any, ...] | None = None
        self._geo_cache: tuple[Any, ...] | None = None
        self.grid: OccupancyGrid | None = None
        self.start: np.ndarray | None = None
        self.goal: np.ndarray | None = None
        self.space: pymunk.Space | None = None
        self._agent: DiffDriveBody | None = None
        self._contacts = ContactMonitor()
        self._traj: list[tuple[float, float, float]] = []
        self._overlay_path: np.ndarray | None = None
        self._overlay_nodes: np.ndarray | None = None
        self._renderer: _Renderer | None = None
        self._last_ranges = np.zeros(n)
        self._last_points = np.zeros((n, 2))
        self._last_hit = np.zeros(n, dtype=bool)
        self.max_steps = 0
        self.steps = 0

    # ----------------------------------------------------------------- reset
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        super().reset(seed=seed)
        opts = dict(options or {})
        unknown = sorted(set(opts) - {"map", "start", "goal"})
        if unknown:
            raise ConfigError(
                f"{ENV_ID}: unknown reset option(s) {unknown}; valid options: map, start, goal"
            )
        cfg = self.config
        rng = self.np_random
        map_spec = opts.get("map")
        radius = self.robot.radius
        family = self._family
        if map_spec is not None:
            family = (
                map_spec if isinstance(map_spec, str) and map_spec in GENERATOR_FAMILIES else None
            )
            grid = None if family else resolve_map(map_spec)
        else:
            grid = self._fixed_map
        if family is not None:
            grid = _generate_map(family, rng, cfg.map_size, cfg.map_resolution, radius)
        start = _check_point(opts["start"], "start option", True) if "start" in opts else cfg.start
        goal = _check_point(opts["goal"], "goal option", False) if "goal" in opts else cfg.goal
        from_meta = (
            start is None
            and goal is None
            and grid.meta.start is not None
            and grid.meta.goal is not None
        )
        if from_meta:
            start, goal = tuple(grid.meta.start), tuple(grid.meta.goal)
        self.grid = grid
        try:
            start, goal, geo = self._episode_points(grid, start, goal)
        except ConfigError:
            if not (from_meta and family is not None):
                raise
            # A generated map's own start/goal may not suit this robot: draw others.
            start, goal, geo = self._episode_points(grid, None, None)
        theta = start[2] if len(start) == 3 else float(rng.uniform(-math.pi, math.pi))
        self.start = np.array(start[:2], dtype=float)
        self.goal = np.array(goal, dtype=float)
        self._geo = geo
        self._geo_values = geo.values
        self._gx, self._gy = float(goal[0]), float(goal[1])
        self._diag = math.hypot(*grid.size_m)
        self._cells = grid.cells
        self._res = grid.resolution
        self._ox, self._oy = grid.origin
        self._build_space(grid, (self.start[0], self.start[1], theta))
        self._v = 0.0
        self._omega = 0.0
        self._g = geo.at(self.start[0], self.start[1])
        r = self.robot
        budget = cfg.time_budget_factor * (
            self._g / r.v_max + math.pi / r.omega_max + r.v_max / r.lin_acc
        )
        self.max_steps = cfg.max_steps or max(1, math.ceil(budget / self.dt - 1e-9))
        self.steps = 0
        self._collisions = 0
        self._traj = [(float(self.start[0]), float(self.start[1]), _wrap(float(theta)))]
        self._overlay_path = None
        self._overlay_nodes = None
        pose = self._traj[0]
        obs = self._observe(pose[0], pose[1], pose[2])
        info = {
            "grid": grid,
            "resolution": grid.resolution,
            "origin": grid.origin,
            "start": (float(self.start[0]), float(self.start[1])),
            "goal": (self._gx, self._gy),
            "robot": self.robot,
            "sensor": self.sensor,
            "dt": self.dt,
            "goal_tolerance": cfg.goal_tolerance,
            "max_steps": self.max_steps,
            "pose": pose,
            "velocity": (0.0, 0.0),
            "ranges": self._last_ranges,
            "scan_points": self._last_points,
            "scan_hit": self._last_hit,
        }
        if self.render_mode == "human":
            self.render()
        return obs, info

    def _episode_points(self, grid: OccupancyGrid, start: Any, goal: Any):
        """Checked (or drawn) start and goal, and the geodesic field to the goal."""
        start, goal = self._place(grid, start, goal)
        geo = self._geodesic(grid, goal)
        if not geo.reaches(start[:2]):
            raise ConfigError(
                f"{ENV_ID}: start {start[:2]} and goal {goal} are not connected for a robot of"
                f" radius {self.robot.radius:g} m on {grid!r}"
            )
        return start, goal, geo

    def _place(self, grid: OccupancyGrid, start: Any, goal: Any):
        """Check given start/goal; draw the missing ones from np_random."""
        r = self.robot.radius
        tol = self.config.goal_tolerance
        if start is not None:
            self._check_clearance(grid, start[:2], "start", r, strict=True)
        if goal is not None:
            self._check_clearance(grid, goal, "goal", max(r - tol, 0.0), strict=False)
        if start is not None and goal is not None:
            return tuple(start), tuple(goal)
        lattice, cells_xy, labels = self._feasible_cells(grid)
        comp = self._lattice_cache[2][2]
        if len(cells_xy) == 0:
            raise ConfigError(f"{ENV_ID}: no free cell has room for the robot on {grid!r}")
        rng = self.np_random
        min_d = self.config.min_start_goal_distance

        def draw_near(p: Any, what: str) -> tuple[float, float]:
            lab = int(_labels_at(lattice, comp, np.asarray([p[:2]], dtype=float))[0])
            d = np.hypot(*(cells_xy - np.asarray(p[:2], dtype=float)).T)
            cand = np.flatnonzero((labels == lab) & (d >= min_d))
            if lab == 0 or len(cand) == 0:
                raise ConfigError(
                    f"{ENV_ID}: no {what} can be drawn at least {min_d:g} m from {tuple(p)}"
                    f" and connected to it on {grid!r}"
                )
            return tuple(float(v) for v in cells_xy[cand[rng.integers(len(cand))]])

        if start is not None:
            return tuple(start), draw_near(start, "goal")
        if goal is not None:
            return draw_near(goal, "start"), tuple(goal)
        for _ in range(100):
            i = int(rng.integers(len(cells_xy)))
            d = np.hypot(*(cells_xy - cells_xy[i]).T)
            cand = np.flatnonzero((labels == labels[i]) & (d >= min_d))
            if len(cand):
                j = int(cand[rng.integers(len(cand))])
                return tuple(float(v) for v in cells_xy[j]), tuple(float(v) for v in cells_xy[i])
        raise ConfigError(
            f"{ENV_ID}: no start/goal pair at least {min_d:g} m apart with room for the robot"
            f" on {grid!r}"
        )

    def _check_clearance(self, grid, p, name: str, need: float, strict: bool) -> None:
        x, y = float(p[0]), float(p[1])
        if not grid.contains((x, y)) or grid.is_blocked((x, y)):
            raise ConfigError(
                f"{ENV_ID}: {name} {(x, y)} is outside the map or in a blocked cell of {grid!r}"
            )
        c = point_clearance(
            grid.cells, grid.resolution, grid.origin[0], grid.origin[1], x, y, need + 1.0
        )
        if c < need or (strict and c <= need):
            raise ConfigError(
                f"{ENV_ID}: {name} {(x, y)} is {c:.3f} m from an obstacle; the robot needs"
                f" {'more than ' if strict else ''}{need:.3f} m"
            )

    def _lattice(self, grid: OccupancyGrid) -> OccupancyGrid:
        if self._lattice_cache is None or self._lattice_cache[0] is not grid:
            self._lattice_cache = (grid, configuration_lattice(grid, self.robot.radius), None)
        return self._lattice_cache[1]

    def _feasible_cells(self, grid: OccupancyGrid) -> tuple[OccupancyGrid, np.ndarray, np.ndarray]:
        """Centres (n, 2) of free cells with room for the robot and their C-space component
        labels (n,), cached per grid; plus the configuration lattice."""
        lattice = self._lattice(grid)
        if self._lattice_cache[2] is None:
            xy = grid.cell_to_world(grid.free_cells())
            need = self.robot.radius + START_MARGIN
            clear = clearances(grid, xy, need + 1.0)
            xy = xy[clear > need]
            comp, _ = ndimage.label(~lattice.cells)
            labs = _labels_at(lattice, comp, xy)
            keep = labs > 0
            self._lattice_cache = (grid, lattice, (xy[keep], labs[keep], comp))
        xy, labs, _ = self._lattice_cache[2]
        return lattice, xy, labs

    def _geodesic(self, grid: OccupancyGrid, goal: Any) -> GeodesicField:
        key = (float(goal[0]), float(goal[1]))
        cache = self._geo_cache
        if cache is not None and cache[0] is grid and cache[1] == key:
            return cache[2]
        geo = geodesic_field(grid, key, self.robot.radius, self._lattice(grid))
        self._geo_cache = (grid, key, geo)
        return geo

    def _build_space(self, grid: OccupancyGrid, pose: tuple[float, float, float]) -> None:
        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        space.iterations = 10
        space.collision_slop = 5e-4  # metres (pymunk's default is meant for pixels)
        if self._rect_cache is None or self._rect_cache[0] is not grid:
            self._rect_cache = (grid, merge_rectangles(grid.cells))
        self.n_static_shapes = build_static_geometry(
            space, grid, WALL_COLLISION_TYPE, self._rect_cache[1]
        )
        self._agent = DiffDriveBody(space, self.robot, pose, ROBOT_COLLISION_TYPE)
        self._contacts = ContactMonitor()
        space.on_collision(
            ROBOT_COLLISION_TYPE,
            WALL_COLLISION_TYPE,
            begin=_on_begin,
            separate=_on_separate,
            data=self._contacts,
        )
        self.space = space

    # ----------------------------------------------------------------- step
    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        if self._agent is None:
            raise RuntimeError(f"{ENV_ID}: call reset() before step()")
        try:
            a0 = float(action[0])
            a1 = float(action[1])
            n_act = len(action)
        except (TypeError, IndexError, ValueError) as err:
            raise ValueError(f"{ENV_ID}: action must be two numbers, got {action!r}") from err
        if n_act != 2 or not (math.isfinite(a0) and math.isfinite(a1)):
            raise ValueError(
                f"{ENV_ID}: action must be two finite numbers (no NaN/inf), got {action!r}"
            )
        robot = self.robot
        a0 = -1.0 if a0 < -1.0 else (1.0 if a0 > 1.0 else a0)
        a1 = -1.0 if a1 < -1.0 else (1.0 if a1 > 1.0 else a1)
        v_cmd = robot.v_min + 0.5 * (a0 + 1.0) * (robot.v_max - robot.v_min)
        w_cmd = a1 * robot.omega_max
        dt = self.dt
        # Eq. (20): the drive reaches the command within the acceleration limits.
        v = self._v
        if v_cmd > v:
            v = min(v_cmd, v + robot.lin_acc * dt)
        else:
            v = max(v_cmd, v - robot.lin_dec * dt)
        w = self._omega
        if w_cmd > w:
            w = min(w_cmd, w + robot.ang_acc * dt)
        else:
            w = max(w_cmd, w - robot.ang_dec * dt)
        v_phys, w_phys = v, w
        if self.config.actuation_noise > 0:
            slip = self.np_random.normal(0.0, self.config.actuation_noise, 2)
            half = 0.5 * robot.wheel_base * w
            right = (v + half) * (1.0 + slip[0])
            left = (v - half) * (1.0 + slip[1])
            v_phys = 0.5 * (right + left)
            w_phys = (right - left) / robot.wheel_base
        agent = self._agent
        space = self.space
        dts = self._dt_sub
        for _ in range(self._substeps):
            agent.drive(v_phys, w_phys)
            space.step(dts)
        body = agent.body
        pos = body.position
        x = pos.x
        y = pos.y
        theta = _wrap(body.angle)
        collided = self._contacts.take()
        if collided:
            # Stalled against a wall: the wheels turn no faster than the body moves.
            self._collisions += 1
            v, w = robot.clip_command(*agent.measured_velocity)
        self._v = v
        self._omega = w
        self.steps += 1
        pose = (x, y, theta)
        self._traj.append(pose)
        obs = self._observe(x, y, theta)
        # Reward terms.
        wts = self._w
        g = bilinear_at(self._geo_values, self._geo.spacing, self._ox, self._oy, x, y)
        progress = wts.progress * (self._g - g)
        self._g = g
        dist = math.hypot(self._gx - x, self._gy - y)
        reached = dist < self.config.goal_tolerance
        terms = {
            "progress": progress,
            "time": -wts.time,
            "collision": -wts.collision if collided else 0.0,
            "goal": wts.goal if reached else 0.0,
        }
        if wts.clearance > 0:
            sd = wts.safety_distance
            c = (
                point_clearance(self._cells, self._res, self._ox, self._oy, x, y, robot.radius + sd)
                - robot.radius
            )
            terms["clearance"] = -wts.clearance * max(0.0, 1.0 - c / sd)
        reward = float(sum(terms.values()))
        terminated = reached or (collided and self._terminate_on_collision)
        truncated = not terminated and self.steps >= self.max_steps
        info: dict[str, Any] = {
            "pose": pose,
            "velocity": (v, w),
            "reward_terms": terms,
            "collision": collided,
            "distance_to_goal": dist,
            "geodesic_to_goal": g,
            "ranges": self._last_ranges,
            "scan_points": self._last_points,
            "scan_hit": self._last_hit,
        }
        if terminated or truncated:
            reason = "goal" if reached else ("collision" if collided else "timeout")
            info["reason"] = reason
            info["is_success"] = reached
            info["metrics"] = trajectory_metrics(
                self.trajectory, self.grid, robot.radius, dt, reason, collisions=self._collisions
            )
        if self.render_mode == "human":
            self.render()
        return obs, reward, bool(terminated), bool(truncated), info

    def _observe(self, x: float, y: float, theta: float) -> Any:
        n = self._n
        ranges = np.empty(n)
        cast_rays(
            self._cells,
            self._res,
            self._ox,
            self._oy,
            x,
            y,
            theta,
            self._angles,
            self.sensor.max_range,
            ranges,
        )
        sensor = self.sensor
        if sensor.min_range > 0:
            np.maximum(ranges, sensor.min_range, out=ranges)
        if sensor.noisy:
            sensor.corrupt(ranges, self.np_random)
        self._last_ranges = ranges
        points = np.empty((n, 2))
        hit = np.empty(n, dtype=np.bool_)
        endpoints_into(x, y, theta, self._angles, ranges, sensor.max_range, points, hit)
        self._last_points = points
        self._last_hit = hit
        dx = self._gx - x
        dy = self._gy - y
        bearing = math.atan2(dy, dx) - theta
        obs = np.empty(n + 5, dtype=np.float32)
        obs[:n] = ranges
        obs[:n] *= self._inv_range
        obs[n] = min(math.hypot(dx, dy) / self._diag, 1.0)
        obs[n + 1] = math.sin(bearing)
        obs[n + 2] = math.cos(bearing)
        obs[n + 3] = self._v / self._v_scale
        obs[n + 4] = self._omega / self.robot.omega_max
        if self._dict_obs:
            return {"scan": obs[:n], "goal": obs[n : n + 3], "velocity": obs[n + 3 :]}
        return obs

    # ----------------------------------------------------------------- accessors
    @property
    def trajectory(self) -> np.ndarray:
        """(N, 3) poses (x, y, theta) of the episode so far, the start included."""
        return np.array(self._traj, dtype=float).reshape(-1, 3)

    @property
    def pose(self) -> tuple[float, float, float]:
        """The robot's current (x, y, theta)."""
        return self._traj[-1]

    @property
    def velocity(self) -> tuple[float, float]:
        """The drive's current (v, omega)."""
        return (self._v, self._omega)

    @property
    def geodesic(self) -> GeodesicField:
        """The episode's geodesic distance field to the goal."""
        return self._geo

    def set_overlay(self, path: Any = None, key_nodes: Any = None) -> None:
        """Draw a global path (N, 2) and key nodes (K, 2), metres, in the rendering.

        Cleared at every reset; None removes an item.
        """
        self._overlay_path = None if path is None else _as_xy(path, "path")
        self._overlay_nodes = None if key_nodes is None else _as_xy(key_nodes, "key_nodes")

    # ----------------------------------------------------------------- rendering
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render method without specifying any render mode. "
                f'You can specify the render_mode at initialization, e.g. gym.make("{ENV_ID}",'
                ' render_mode="rgb_array")'
            )
            return None
        if self.grid is None:
            raise RuntimeError(f"{ENV_ID}: call reset() before render()")
        if self._renderer is None or self._renderer.grid is not self.grid:
            self._renderer = _Renderer(self.grid)
        frame = self._renderer.draw(self)
        if self.render_mode == "rgb_array":
            return frame
        self._renderer.show(frame)
        return None

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None  # matplotlib windows do not travel
        return state


def _as_xy(points: Any, name: str) -> np.ndarray:
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] < 2 or not np.isfinite(p[:, :2]).all():
        raise ValueError(f"set_overlay: {name} must be finite (N, 2) points, got shape {p.shape}")
    return p[:, :2].copy()


# --------------------------------------------------------------------- renderer
class _Renderer:
    """Frames drawn with numpy and PIL; the "human" mode shows them with matplotlib."""

    TARGET_PX = 640

    def __init__(self, grid: OccupancyGrid) -> None:
        self.grid = grid
        h, w = grid.shape
        self.scale = max(1, min(48, self.TARGET_PX // max(h, w)))
        s = self.scale
        free = np.array([245, 245, 240], np.uint8)
        wall = np.array([40, 40, 48], np.uint8)
        img = np.where(grid.cells[:, :, None], wall, free)
        img = np.repeat(np.repeat(img, s, axis=0), s, axis=1)
        if s >= 8:  # faint cell lines
            img[::s, :, :] = (img[::s, :, :] * 0.9).astype(np.uint8)
            img[:, ::s, :] = (img[:, ::s, :] * 0.9).astype(np.uint8)
        self.base = np.ascontiguousarray(img)
        self.fig = None
        self.im = None

    def px(self, xy: Any) -> np.ndarray:
        """World points to pixel coordinates (column, row)."""
        g = self.grid
        p = np.asarray(xy, dtype=float).reshape(-1, 2)
        u = (p[:, 0] - g.origin[0]) / g.resolution * self.scale
        v = (g.height - (p[:, 1] - g.origin[1]) / g.resolution) * self.scale
        return np.stack([u, v], axis=1)

    def draw(self, env: IndoorAGVEnv) -> np.ndarray:
        from PIL import Image, ImageDraw

        img = Image.fromarray(self.base)
        d = ImageDraw.Draw(img)
        m = self.scale / self.grid.resolution  # pixels per metre
        x, y, theta = env.pose
        # Lidar beams.
        ranges = env._last_ranges
        a = theta + env._angles
        hits = np.stack([x + ranges * np.cos(a), y + ranges * np.sin(a)], axis=1)
        c = tuple(self.px((x, y))[0])
        for hx, hy in self.px(hits):
            d.line([c, (hx, hy)], fill=(250, 170, 170), width=1)
        # Global path and key nodes.
        if env._overlay_path is not None and len(env._overlay_path) >= 2:
            d.line([tuple(p) for p in self.px(env._overlay_path)], fill=(60, 110, 220), width=2)
        if env._overlay_nodes is not None:
            for px, py in self.px(env._overlay_nodes):
                r = max(2.0, 0.12 * m)
                d.rectangle([px - r, py - r, px + r, py + r], outline=(60, 110, 220), width=2)
        # Trajectory.
        if len(env._traj) >= 2:
            pts = self.px(np.asarray(env._traj)[:, :2])
            d.line([tuple(p) for p in pts], fill=(230, 120, 20), width=2)
        # Goal with its tolerance.
        gx, gy = self.px(env.goal)[0]
        rt = max(3.0, env.config.goal_tolerance * m)
        d.ellipse([gx - rt, gy - rt, gx + rt, gy + rt], outline=(20, 160, 60), width=2)
        d.line([gx - rt, gy, gx + rt, gy], fill=(20, 160, 60), width=1)
        d.line([gx, gy - rt, gx, gy + rt], fill=(20, 160, 60), width=1)
        # Robot and heading.
        rr = max(2.0, env.robot.radius * m)
        d.ellipse(
            [c[0] - rr, c[1] - rr, c[0] + rr, c[1] + rr], fill=(200, 40, 40), outline=(90, 0, 0)
        )
        d.line(
            [c, (c[0] + rr * 1.4 * math.cos(theta), c[1] - rr * 1.4 * math.sin(theta))],
            fill=(255, 255, 255),
            width=max(1, int(rr / 4)),
        )
        return np.asarray(img, dtype=np.uint8)

    def show(self, frame: np.ndarray) -> None:
        import matplotlib
        import matplotlib.pyplot as plt

        if self.fig is None:
            self.fig, ax = plt.subplots(figsize=(6, 6 * frame.shape[0] / frame.shape[1]))
            ax.set_axis_off()
            self.im = ax.imshow(frame)
            self.fig.tight_layout()
            interactive = matplotlib.get_backend().lower() not in {
                "agg",
                "pdf",
                "ps",
                "svg",
                "cairo",
                "template",
                "pgf",
            }
            self.interactive = interactive
            if interactive:
                plt.ion()
                plt.show(block=False)
        else:
            self.im.set_data(frame)
        self.fig.canvas.draw_idle()
        self.fig.canvas.flush_events()
        if self.interactive:
            plt.pause(1e-3)

    def close(self) -> None:
        if self.fig is not None:
            import matplotlib.pyplot as plt

            plt.close(self.fig)
            self.fig = None
