"""IndoorAGV-v0: a differential-drive robot with a range sensor on a grid map, in pymunk.

The environment composes the map (:mod:`iacodwa_gym.maps`), the robot preset
(:mod:`iacodwa_gym.robot`) and its pymunk body (:mod:`iacodwa_gym.physics`), the sensor
(:mod:`iacodwa_gym.sensors`), the observation types (:mod:`iacodwa_gym.observations`), the
renderer (:mod:`iacodwa_gym.rendering`) and the episode metrics (:mod:`iacodwa_gym.metrics`).
See :class:`IndoorAGVEnv` and docs/ENV.md.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
import pymunk
from gymnasium import spaces

from iacodwa_gym.config import DEFAULT_MAP, EnvConfig, check_point
from iacodwa_gym.maps.generators import GENERATOR_FAMILIES, generate
from iacodwa_gym.maps.geodesic import point_clearance
from iacodwa_gym.maps.grid import MapError, OccupancyGrid
from iacodwa_gym.maps.io import load_map
from iacodwa_gym.maps.lazy_geodesic import LazyGeodesicField
from iacodwa_gym.metrics import trajectory_metrics
from iacodwa_gym.moving_world import EnvMovers
from iacodwa_gym.observations import OBSERVATIONS
from iacodwa_gym.physics import (
    ContactMonitor,
    DiffDriveBody,
    StaticWorld,
    merge_rectangles,
)
from iacodwa_gym.registration import ENV_ID
from iacodwa_gym.rendering import RENDER_MODES, FrameState, Renderer
from iacodwa_gym.robot import RobotPreset, accelerate, action_to_command
from iacodwa_gym.sensors import SensorConfig, cast_rays, endpoints_into
from iacodwa_gym.site import MapSite, place
from iacodwa_gym.validation import ConfigError, reject_unknown

RESET_OPTIONS = ("map", "start", "goal")


def resolve_map(spec: Any) -> OccupancyGrid:
    """A fixed map from a shipped name, a file path or an OccupancyGrid (not a family)."""
    if isinstance(spec, OccupancyGrid):
        return spec
    try:
        return load_map(spec)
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
    kwargs: dict[str, Any] = {"resolution": resolution, "robot_radius": radius}
    if size is not None:
        kwargs["size"] = size
    return generate(family, rng, **kwargs)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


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
    metres, on the map inflated by the robot radius, so the shaping leads around walls, not
    into dead ends; computed on demand where the robot goes, with the full field's values);
    ``time`` = -w every step; ``collision`` = -w on a step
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

    ## Moving obstacles

    With ``people=N`` (ORCA or the social force model) or ``movers=[...]`` (scripted shuttles,
    waypoint loops, DynaBARN-style random curves) the world has moving discs: kinematic
    pymunk bodies that push the robot (a contact is a collision, as with a wall), never enter
    blocked cells, and are seen by the lidar and the Kinect fan. Every step's info then has
    ``mover_collision``; with ``observe_movers=True`` reset's and every step's info has
    ``movers`` (``position`` (M, 2), ``velocity`` (M, 2), ``radius`` (M,), ``kind``); the
    final metrics add ``spl``, ``danger_frequency``, ``min_separation``,
    ``mean_min_separation``, ``mean_jerk``, ``rms_jerk``, ``timeout``. Without them nothing
    changes. See docs/CROWDS.md.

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
    ``min_start_goal_distance``, ``render_size``, and the moving obstacles' ``people``,
    ``people_model``, ``people_radius``, ``people_speed``, ``people_see_robot``,
    ``people_layout``, ``people_span``, ``movers``, ``observe_movers``) and ``render_mode``
    ("human", "rgb_array"). Unknown or out-of-range keywords raise :class:`ConfigError`, naming the
    keyword. Frames show the global path of :meth:`set_overlay` and the caption of
    :meth:`set_caption` (both reached through any wrapper with ``env.get_wrapper_attr``).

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
        self._v_scale = max(self.robot.v_max, -self.robot.v_min)
        self._obs_type = OBSERVATIONS[cfg.observation](
            n, self.sensor.max_range, self._v_scale, self.robot.omega_max
        )
        self.observation_space = self._obs_type.space()
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self._terminate_on_collision = cfg.on_collision == "terminate"
        self._w = cfg.reward_weights
        # Per-grid caches (identity of the grid object) and per-episode state.
        self._site: MapSite | None = None  # lattice, feasible cells, geodesic fields
        self._rect_cache: tuple[Any, ...] | None = None
        self._world: StaticWorld | None = None  # the static pymunk world, kept across resets
        self._slot = 0  # this robot's slot in the world (a vector env shares one world)
        self.grid: OccupancyGrid | None = None
        self.start: np.ndarray | None = None
        self.goal: np.ndarray | None = None
        self.space: pymunk.Space | None = None
        self._agent: DiffDriveBody | None = None
        self._contacts = ContactMonitor()
        # The pose the world was built at and the drive of every control period since: a
        # copy rebuilds its pymunk space from them (pymunk's own copy drops the contact state).
        self._start_pose: tuple[float, float, float] | None = None
        self._drive_log: list[tuple[float, float]] = []
        self._done = False
        self._traj: list[tuple[float, float, float]] = []
        self._overlay_path: np.ndarray | None = None
        self._overlay_nodes: np.ndarray | None = None
        self._caption: str | None = None
        self._renderer: Renderer | None = None
        self._last_ranges = np.zeros(n)
        self._last_points = np.zeros((n, 2))
        self._last_hit = np.zeros(n, dtype=bool)
        # Moving obstacles (docs/CROWDS.md): inactive without people or scripted movers, so a
        # static world runs exactly the code it always ran.
        self._movers = EnvMovers(cfg, self.dt)
        self.max_steps = 0
        self.steps = 0

    # ----------------------------------------------------------------- reset
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        super().reset(seed=seed)
        if options is not None and not isinstance(options, Mapping):
            raise ConfigError(
                f"{ENV_ID}: reset options must be a dict with keys {', '.join(RESET_OPTIONS)},"
                f" got {type(options).__name__} {options!r:.60}"
            )
        opts = dict(options or {})
        reject_unknown(ENV_ID, opts, RESET_OPTIONS, what="reset option")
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
        start = check_point(opts["start"], "start option", True) if "start" in opts else cfg.start
        goal = check_point(opts["goal"], "goal option", False) if "goal" in opts else cfg.goal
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
        self._gx, self._gy = float(goal[0]), float(goal[1])
        self._diag = math.hypot(*grid.size_m)
        self._cells = grid.cells
        self._res = grid.resolution
        self._ox, self._oy = grid.origin
        # A suite's world: seed % worlds; the movers' phases and generator from np_random.
        self._movers.reset(grid, seed, rng, tuple(self.start), tuple(self.goal), radius)
        self._build_space(grid, (self.start[0], self.start[1], theta))
        self._start_pose = (self.start[0], self.start[1], theta)
        self._drive_log = []
        self._done = False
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
        self._caption = None
        pose = self._traj[0]
        obs = self._observe(pose)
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
        if self._movers.active and cfg.observe_movers:
            info["movers"] = self._movers.crowd.state()
        if self._movers.world_id is not None:
            info["suite_world"] = self._movers.world_id
        if self.render_mode == "human":
            self.render()
        return obs, info

    def _episode_points(self, grid: OccupancyGrid, start: Any, goal: Any):
        """Checked (or drawn) start and goal, and the geodesic field to the goal."""
        cfg = self.config
        site = self._site_of(grid)
        start, goal = place(
            site, start, goal, self.np_random, cfg.goal_tolerance, cfg.min_start_goal_distance
        )
        geo = self._geodesic(grid, goal)
        geo.aim(start[:2])  # the search settles least near the start
        if not geo.reaches(start[:2]):
            raise ConfigError(
                f"{ENV_ID}: start {start[:2]} and goal {goal} are not connected for a robot of"
                f" radius {self.robot.radius:g} m on {grid!r}"
            )
        return start, goal, geo

    def _site_of(self, grid: OccupancyGrid) -> MapSite:
        """This grid's site (lattice, feasible cells, geodesic base), kept while the map is."""
        if self._site is None or self._site.grid is not grid:
            self._site = MapSite(grid, self.robot.radius)
        return self._site

    def _geodesic(self, grid: OccupancyGrid, goal: Any) -> LazyGeodesicField:
        return self._site_of(grid).geodesic(goal)

    def _build_space(self, grid: OccupancyGrid, pose: tuple[float, float, float]) -> None:
        if self._rect_cache is None or self._rect_cache[0] is not grid:
            self._rect_cache = (grid, merge_rectangles(grid.cells))
        if not self._movers.active:
            # The static boxes are built once per map; a reset only replaces the robot.
            if self._world is None or self._world.grid is not grid:
                self._world = StaticWorld(grid, self._rect_cache[1])
            self._agent, self._contacts = self._world.place(self._slot, self.robot, pose)
            self.space, self.n_static_shapes = self._world.space, self._world.n_static
            return
        # With movers: a world of this env's own (never shared with other robots), kept across
        # resets; a reset replaces the robot and the movers (removed, then added in the same
        # order, so the space holds what a fresh one would).
        world = self._movers.world_for(grid, self._rect_cache[1])
        self._agent, self._contacts = world.place(0, self.robot, pose)
        self.space, self.n_static_shapes = world.space, world.n_static
        self._movers.add_bodies()

    # ----------------------------------------------------------------- step
    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        if self._agent is None:
            raise RuntimeError(f"{ENV_ID}: call reset() before step()")
        if self._done:
            raise RuntimeError(
                f"{ENV_ID}: the episode has ended (terminated or truncated); call reset()"
                " before step()"
            )
        v_cmd, w_cmd = action_to_command(self.robot, *self._check_action(action))
        pose, collided = self._simulate(v_cmd, w_cmd)
        obs = self._observe(pose)
        terms, reached, dist, g = self._reward_terms(pose, collided)
        reward = float(sum(terms.values()))
        terminated = reached or (collided and self._terminate_on_collision)
        truncated = not terminated and self.steps >= self.max_steps
        info = self._step_info(pose, terms, collided, dist, g)
        if terminated or truncated:
            self._done = True
            self._end_info(info, reached, collided)
        if self.render_mode == "human":
            self.render()
        return obs, reward, bool(terminated), bool(truncated), info

    def _check_action(self, action: Any) -> tuple[float, float]:
        """The action's two entries as floats; a malformed or non-finite action raises.

        Only a numeric array or sequence of shape (2,) is an action: a string (``"12"``), a
        mapping or a nested sequence is refused, naming the action space.
        """
        if isinstance(action, (str, bytes, Mapping)):
            raise self._bad_action(action)
        try:
            arr = np.asarray(action)
        except (TypeError, ValueError) as err:
            raise self._bad_action(action) from err
        if arr.shape != (2,) or arr.dtype.kind not in "iuf":
            raise self._bad_action(action)
        a0 = float(arr[0])
        a1 = float(arr[1])
        if not (math.isfinite(a0) and math.isfinite(a1)):
            raise ValueError(
                f"{ENV_ID}: action must be two finite numbers (no NaN/inf), got {action!r}"
            )
        return a0, a1

    def _bad_action(self, action: Any) -> ValueError:
        # Built only on failure: formatting the space and the action costs more than a step.
        return ValueError(
            f"{ENV_ID}: action must be two numbers: a numeric array or sequence of shape (2,)"
            f" in the action space {self.action_space}, got {action!r:.80}"
        )

    def _simulate(self, v_cmd: float, w_cmd: float) -> tuple[tuple[float, float, float], bool]:
        """One control period: Eq. (20), wheel slip, the physics sub-steps; the new pose and
        whether a contact began or lasted."""
        robot = self.robot
        # Eq. (20): the drive reaches the command within the acceleration limits.
        v, w = accelerate(robot, self._v, self._omega, v_cmd, w_cmd, self.dt)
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
        self._drive_log.append((v_phys, w_phys))
        movers = self._movers if self._movers.active else None
        if movers is not None:
            movers.decide(self._traj[-1], self._v, robot.radius)
        for _ in range(self._substeps):
            agent.drive(v_phys, w_phys)
            space.step(dts)
        body = agent.body
        pos = body.position
        pose = (pos.x, pos.y, _wrap(body.angle))
        collided = self._contacts.take()
        if movers is not None:
            collided = movers.after_period() or collided
        if collided:
            # Stalled against a wall: the wheels turn no faster than the body moves.
            self._collisions += 1
            v, w = robot.clip_command(*agent.measured_velocity)
        self._v = v
        self._omega = w
        self.steps += 1
        self._traj.append(pose)
        return pose, collided

    def _reward_terms(
        self, pose: tuple[float, float, float], collided: bool
    ) -> tuple[dict[str, float], bool, float, float]:
        """The named reward terms, whether the goal is reached, the straight and the
        geodesic distance to the goal."""
        x, y = pose[0], pose[1]
        robot = self.robot
        wts = self._w
        g = self._geo.at(x, y)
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
        return terms, reached, dist, g

    def _step_info(self, pose, terms, collided: bool, dist: float, g: float) -> dict[str, Any]:
        info = {
            "pose": pose,
            "velocity": (self._v, self._omega),
            "reward_terms": terms,
            "collision": collided,
            "distance_to_goal": dist,
            "geodesic_to_goal": g,
            "ranges": self._last_ranges,
            "scan_points": self._last_points,
            "scan_hit": self._last_hit,
        }
        if self._movers.active:
            info.update(self._movers.step_info(self.config.observe_movers))
        return info

    def _end_info(self, info: dict[str, Any], reached: bool, collided: bool) -> None:
        """The final step's ``reason``, ``is_success`` and ``metrics``."""
        reason = "goal" if reached else ("collision" if collided else "timeout")
        info["reason"] = reason
        info["is_success"] = reached
        info["metrics"] = trajectory_metrics(
            self.trajectory,
            self.grid,
            self.robot.radius,
            self.dt,
            reason,
            collisions=self._collisions,
        )
        if self._movers.active:
            reference = self._geo.at(self.start[0], self.start[1])
            info["metrics"].update(
                self._movers.metrics(self.trajectory, self.robot.radius, reason, reference)
            )

    def _observe(self, pose: tuple[float, float, float]) -> Any:
        """Scan at ``pose`` (noise drawn from np_random), keep it for info, and observe."""
        x, y, theta = pose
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
        if self._movers.active:
            self._movers.scan(x, y, theta, self._angles, ranges)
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
        return self._obs_type.observe(
            ranges, pose, (self._gx, self._gy), self._diag, (self._v, self._omega)
        )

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
    def geodesic(self) -> LazyGeodesicField:
        """The episode's geodesic distance field to the goal."""
        return self._geo

    def set_overlay(self, path: Any = None, key_nodes: Any = None) -> None:
        """Draw a global path (N, 2) and key nodes (K, 2), metres, in the rendering.

        Cleared at every reset; None removes an item.
        """
        self._overlay_path = None if path is None else _as_xy(path, "path")
        self._overlay_nodes = None if key_nodes is None else _as_xy(key_nodes, "key_nodes")

    def set_caption(self, text: str | None = None) -> None:
        """Draw one line of text (e.g. policy, step, time, return) at the top left of the
        rendering; cleared at every reset, None removes it. Reach it through any wrapper
        with ``env.get_wrapper_attr("set_caption")``."""
        if text is not None and not isinstance(text, str):
            raise TypeError(f"set_caption: text must be a str or None, got {type(text).__name__}")
        self._caption = text or None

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
            self._renderer = Renderer(self.grid, self.config.render_size)
        frame = self._renderer.draw(self.frame_state())
        if self.render_mode == "rgb_array":
            return frame
        self._renderer.show(frame)
        return None

    def frame_state(self) -> FrameState:
        """What a frame shows now (the renderer's only input)."""
        return FrameState(
            grid=self.grid,
            pose=self.pose,
            trajectory=self.trajectory,
            ranges=self._last_ranges,
            beam_angles=self._angles,
            start=(float(self.start[0]), float(self.start[1])),
            goal=(float(self.goal[0]), float(self.goal[1])),
            goal_tolerance=self.config.goal_tolerance,
            robot_radius=self.robot.radius,
            overlay_path=self._overlay_path,
            overlay_nodes=self._overlay_nodes,
            caption=self._caption,
            **self._movers.frame(),
        )

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None  # matplotlib windows do not travel
        # pymunk's pickle of a Space drops its contact state (arbiters, cached impulses), so
        # a copy taken at a wall would drift (up to ~5e-4 m): the copy rebuilds the space
        # instead, from the start pose and the logged drive of every control period.
        state["space"] = None
        state["_world"] = None
        state["_agent"] = None
        state["_contacts"] = ContactMonitor()
        # the movers' bodies: rebuilt from their log (EnvMovers.__getstate__), as the robot
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        if self._start_pose is not None and self.grid is not None:
            self._replay_physics()

    def _replay_physics(self) -> None:
        """Rebuild the pymunk world at the episode's start pose and replay the logged drive
        (no randomness is drawn: the log holds the drive after any actuation noise), leaving
        the space, body and contacts exactly as the original's."""
        self._build_space(self.grid, self._start_pose)
        agent, space, dts = self._agent, self.space, self._dt_sub
        bodies = self._movers.bodies
        for k, (v_phys, w_phys) in enumerate(self._drive_log):
            if bodies is not None:
                bodies.move(self._movers.vel_log[k])
            for _ in range(self._substeps):
                agent.drive(v_phys, w_phys)
                space.step(dts)
            self._contacts.take()
            if bodies is not None:
                bodies.contacts.take()


def _as_xy(points: Any, name: str) -> np.ndarray:
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] < 2 or not np.isfinite(p[:, :2]).all():
        raise ValueError(f"set_overlay: {name} must be finite (N, 2) points, got shape {p.shape}")
    return p[:, :2].copy()
