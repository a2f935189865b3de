"""IndoorAGV-v0 as a Gymnasium vector env: K robots on one map, stepped together.

``gym.make_vec("IndoorAGV-v0", num_envs=K, vectorization_mode="vector_entry_point", **kwargs)``
returns an :class:`IndoorAGVVectorEnv`. Robot ``k`` plays exactly the episodes of
``gym.make("IndoorAGV-v0", **kwargs)`` reset with seed ``seed + k`` (Gymnasium's vector
seeding) and given the same actions: same observations, rewards, terminations, truncations and
info values, bit for bit (``tests/test_vector_env.py``).

Design: the K robots live in one pymunk space (:class:`iacodwa_gym.physics.StaticWorld`: the
map's static boxes once, the robots in one collision group so they never touch), so a physics
sub-step is one ``space.step`` for all of them, and the drive of every control body is written
in one batch (``pymunk.batch``). The K scans are one compiled call. Each robot's episode logic
(start and goal, geodesic field, step budget, reward terms, final metrics) is that of an
:class:`~iacodwa_gym.env.IndoorAGVEnv` it owns, which also keeps its random generator.

Autoreset: Gymnasium's next-step mode (``metadata["autoreset_mode"]``): the step after a robot's
episode ends resets it (its action is ignored), returning the reset observation, reward 0, not
terminated, not truncated, and the reset's info entries.

Infos: Gymnasium's vector convention (``info[key]`` an array over robots, ``info["_" + key]`` a
mask of the robots that have it); the per-step entries are numeric arrays (``pose`` (K, 3),
``velocity`` (K, 2), ``ranges`` (K, n), ``scan_points`` (K, n, 2), ``scan_hit`` (K, n),
``reward_terms`` a dict of (K,) arrays, ...), the reset's and the final step's entries
(``grid``, ``reason``, ``metrics``, ...) as Gymnasium builds them.

Not yet: moving obstacles (``people``, ``movers``), generator-family maps and the ``map``
reset option (each robot would need its own world), rendering.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pymunk.batch as pmb
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space, concatenate, create_empty_array
from numba import njit

from iacodwa_gym.env import IndoorAGVEnv
from iacodwa_gym.maps.geodesic import point_clearance
from iacodwa_gym.maps.lazy_geodesic import GeodesicBatch
from iacodwa_gym.physics import StaticWorld, merge_rectangles
from iacodwa_gym.registration import ENV_ID
from iacodwa_gym.sensors import cast_rays, endpoints_into
from iacodwa_gym.validation import ConfigError

_DRIVE_FIELDS = pmb.BodyFields.ANGLE | pmb.BodyFields.VELOCITY | pmb.BodyFields.ANGULAR_VELOCITY
_STATE_FIELDS = _DRIVE_FIELDS | pmb.BodyFields.POSITION


@njit(cache=True)
def _drive_rows(buf, stride, o_a, o_v, o_w, disc_rows, ctrl_rows, v, w):
    """:meth:`DiffDriveBody.drive` for every robot, in a batch record buffer: the control body
    gets the disc's angle, speed ``v`` along it and angular velocity ``w``."""
    for i in range(disc_rows.shape[0]):
        theta = buf[disc_rows[i] * stride + o_a]
        base = ctrl_rows[i] * stride
        buf[base + o_a] = theta
        buf[base + o_v] = v[i] * math.cos(theta)
        buf[base + o_v + 1] = v[i] * math.sin(theta)
        buf[base + o_w] = w[i]


@njit(cache=True)
def _py_max(a: float, b: float) -> float:
    """Python's ``max(a, b)`` (the first of equals, as -0.0 and 0.0)."""
    return b if b > a else a


@njit(cache=True)
def _py_min(a: float, b: float) -> float:
    """Python's ``min(a, b)``."""
    return b if b < a else a


@njit(cache=True)
def _commands(acts, v, w, dt, v_min, v_max, omega_max, acc_v, dec_v, acc_w, dec_w, out_v, out_w):
    """``robot.accelerate(robot, v, w, *robot.action_to_command(a0, a1), dt)`` per robot, with
    the same operations in the same order (``robot.window_limits``)."""
    for i in range(acts.shape[0]):
        a0 = acts[i, 0]
        a1 = acts[i, 1]
        a0 = -1.0 if a0 < -1.0 else (1.0 if a0 > 1.0 else a0)
        a1 = -1.0 if a1 < -1.0 else (1.0 if a1 > 1.0 else a1)
        v_cmd = v_min + 0.5 * (a0 + 1.0) * (v_max - v_min)
        w_cmd = a1 * omega_max
        v_lo = _py_min(_py_max(v[i] - dec_v * dt, v_min), v_max)
        v_hi = _py_max(_py_min(v[i] + acc_v * dt, v_max), v_min)
        w_lo = _py_min(_py_max(w[i] - dec_w * dt, -omega_max), omega_max)
        w_hi = _py_max(_py_min(w[i] + acc_w * dt, omega_max), -omega_max)
        v_lo = _py_min(v_lo, v_hi)
        w_lo = _py_min(w_lo, w_hi)
        out_v[i] = _py_min(_py_max(v_cmd, v_lo), v_hi)
        out_w[i] = _py_min(_py_max(w_cmd, w_lo), w_hi)


@njit(cache=True)
def _wrap_into(a, out):
    """``env._wrap`` per angle: (a + pi) % (2 pi) - pi, Python's float modulo."""
    for i in range(a.shape[0]):
        out[i] = (a[i] + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def _observe_many(ranges, poses, goal, dist, diag, v, w, inv_range, v_scale, omega_max, obs):
    """``FlatObservation.observe`` per robot (``dist``: the goal distance, CPython's hypot);
    the scan scaled in float32 as numpy does it."""
    n = ranges.shape[1]
    for i in range(ranges.shape[0]):
        for j in range(n):
            obs[i, j] = np.float32(ranges[i, j]) * inv_range
        dx = goal[i, 0] - poses[i, 0]
        dy = goal[i, 1] - poses[i, 1]
        bearing = math.atan2(dy, dx) - poses[i, 2]
        obs[i, n] = _py_min(dist[i] / diag, 1.0)
        obs[i, n + 1] = math.sin(bearing)
        obs[i, n + 2] = math.cos(bearing)
        obs[i, n + 3] = v[i] / v_scale
        obs[i, n + 4] = w[i] / omega_max


@njit(cache=True)
def _scan_many(cells, res, ox, oy, poses, angles, max_range, min_range, ranges):
    """:func:`cast_rays` from each pose (m, 3) into ``ranges`` (m, n), the blind zone applied."""
    for i in range(poses.shape[0]):
        cast_rays(
            cells, res, ox, oy, poses[i, 0], poses[i, 1], poses[i, 2], angles, max_range, ranges[i]
        )
        if min_range > 0:
            for j in range(ranges.shape[1]):
                if ranges[i, j] < min_range:
                    ranges[i, j] = min_range


@njit(cache=True)
def _endpoints_many(poses, angles, ranges, max_range, points, hit):
    for i in range(poses.shape[0]):
        endpoints_into(
            poses[i, 0], poses[i, 1], poses[i, 2], angles, ranges[i], max_range, points[i], hit[i]
        )


class IndoorAGVVectorEnv(VectorEnv):
    """K IndoorAGV-v0 robots on one fixed map in one pymunk world (see the module docstring).

    Args:
        num_envs: K, the number of robots (>= 1).
        render_mode: must be None (rendering is the single env's).
        **kwargs: IndoorAGV-v0's keywords (:class:`~iacodwa_gym.config.EnvConfig`), the same
            for every robot.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, render_mode: str | None = None, **kwargs: Any) -> None:
        if (
            isinstance(num_envs, bool)
            or not isinstance(num_envs, (int, np.integer))
            or num_envs < 1
        ):
            raise ConfigError(
                f"{ENV_ID} vector env: num_envs must be an integer >= 1, got {num_envs!r}"
            )
        if render_mode is not None:
            raise ConfigError(
                f"{ENV_ID} vector env: render_mode must be None (render a single env), got"
                f" {render_mode!r}"
            )
        K = int(num_envs)
        first = IndoorAGVEnv(**kwargs)
        cfg = first.config
        if getattr(cfg, "has_movers", False):
            raise ConfigError(
                f"{ENV_ID} vector env: people and movers are not simulated by the vector env"
                " yet; use gym.make_vec(..., vectorization_mode='sync')"
            )
        if first._family is not None:
            raise ConfigError(
                f"{ENV_ID} vector env: map must be a fixed map (a name, a file or an"
                f" OccupancyGrid), not the generator family {first._family!r} (every robot"
                " would need its own world); use vectorization_mode='sync'"
            )
        self.envs = [first] + [IndoorAGVEnv(**kwargs) for _ in range(K - 1)]
        self.num_envs = K
        self.config = cfg
        self.robot = first.robot
        self.sensor = first.sensor
        self.dt = first.dt
        self.grid = first._fixed_map
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, K)
        self.action_space = batch_space(self.single_action_space, K)
        self.render_mode = None
        self.metadata = {**self.metadata, "render_fps": first.metadata["render_fps"]}
        rects = merge_rectangles(self.grid.cells)
        self.world = StaticWorld(self.grid, rects)
        for k, env in enumerate(self.envs):
            env._fixed_map = self.grid  # one map object: the per-map caches are keyed on it
            env._world = self.world
            env._slot = k
            env._rect_cache = (self.grid, rects)
        self._autoreset = np.zeros(K, dtype=bool)
        self._geo: GeodesicBatch | None = None
        self._obs = create_empty_array(self.single_observation_space, K)
        n = first.sensor.n_beams
        self._n = n
        self._angles = first._angles
        self._pm = pmb.Buffer()
        self._layout = pmb.get_body_layout(_DRIVE_FIELDS)
        self._state_layout = pmb.get_body_layout(_STATE_FIELDS)
        self._rows_dirty = True
        self._started = False
        # Each robot's episode state, read from its env at its reset (the env's own copies are
        # written back when the episode ends, for its final metrics).
        self._v = np.zeros(K)
        self._w = np.zeros(K)
        self._g = np.zeros(K)
        self._steps = np.zeros(K, dtype=np.int64)
        self._max_steps = np.zeros(K, dtype=np.int64)
        self._colls = np.zeros(K, dtype=np.int64)
        self._goal = np.zeros((K, 2))
        self._diag = math.hypot(*self.grid.size_m)
        self._ids: dict[int, tuple[Any, int, int]] = {}

    # ----------------------------------------------------------------- reset
    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset every robot: robot k with ``seed + k`` (or ``seed[k]``), all with ``options``
        (``start``, ``goal``; not ``map``)."""
        super().reset(seed=int(seed) if isinstance(seed, (int, np.integer)) else None)
        K = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * K
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + k for k in range(K)]
        else:
            seeds = list(seed)
            if len(seeds) != K:
                raise ValueError(f"{ENV_ID} vector env: {len(seeds)} seeds for {K} robots")
        if options is not None and "map" in options:
            raise ConfigError(
                f"{ENV_ID} vector env: the map reset option is not supported (one world holds"
                " every robot); make a vector env per map"
            )
        infos: dict[str, Any] = {}
        obs = []
        for k in range(K):
            o, info = self._reset_one(k, seeds[k], options)
            obs.append(o)
            infos = self._add_reset_info(infos, info, k)
        self._obs = concatenate(self.single_observation_space, obs, self._obs)
        self._autoreset[:] = False
        self._started = True
        return self._copy_obs(), infos

    def _reset_one(self, k: int, seed: int | None, options: dict[str, Any] | None):
        env = self.envs[k]
        lead = self.envs[0]
        if k > 0 and lead._site is not None:
            # The map's site (lattice, feasible cells, geodesic base) is shared by the robots.
            env._site = lead._site
        obs, info = env.reset(seed=seed, options=options)
        base = env._site.geodesic_base
        if self._geo is None or self._geo.base is not base:
            self._geo = GeodesicBatch(base, self.num_envs)
            for j in range(k):
                self._geo.set(j, self.envs[j]._geo)
        self._geo.set(k, env._geo)
        self._v[k] = env._v
        self._w[k] = env._omega
        self._g[k] = env._g
        self._steps[k] = env.steps
        self._max_steps[k] = env.max_steps
        self._colls[k] = env._collisions
        self._goal[k] = (env._gx, env._gy)
        self._rows_dirty = True
        return obs, info

    # ----------------------------------------------------------------- step
    def step(self, actions: Any) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict]:
        if not self._started:
            raise RuntimeError(f"{ENV_ID} vector env: call reset() before step()")
        K = self.num_envs
        acts = np.asarray(actions)
        if acts.shape != (K, 2) or acts.dtype.kind not in "iuf":
            raise ValueError(
                f"{ENV_ID} vector env: actions must be numbers of shape ({K}, 2) in"
                f" {self.action_space}, got shape {acts.shape} dtype {acts.dtype}"
            )
        resetting = np.flatnonzero(self._autoreset)
        stepping = np.flatnonzero(~self._autoreset)
        if not np.isfinite(acts[stepping]).all():
            raise ValueError(f"{ENV_ID} vector env: actions must be finite (no NaN/inf)")
        rewards = np.zeros(K)
        terminated = np.zeros(K, dtype=bool)
        truncated = np.zeros(K, dtype=bool)
        infos: dict[str, Any] = {}
        if len(stepping):
            self._step_robots(stepping, acts, rewards, terminated, truncated, infos)
        for k in resetting.tolist():
            o, info = self._reset_one(int(k), None, None)
            self._set_obs(int(k), o)
            infos = self._add_reset_info(infos, info, int(k))
        self._autoreset = terminated | truncated
        return self._copy_obs(), rewards, terminated, truncated, infos

    def autoreset_now(self) -> tuple[Any, dict[str, Any]]:
        """Reset now the robots whose episode ended at the last step (instead of at the next
        step), as a same-step autoreset would: returns the observations of all robots (the
        reset ones replaced) and the reset infos (vector convention). The next step then
        steps every robot. (The SB3 adapter's autoreset.)"""
        infos: dict[str, Any] = {}
        for k in np.flatnonzero(self._autoreset).tolist():
            o, info = self._reset_one(int(k), None, None)
            self._set_obs(int(k), o)
            infos = self._add_reset_info(infos, info, int(k))
        self._autoreset[:] = False
        return self._copy_obs(), infos

    def _refresh_rows(self) -> None:
        """Rows of every robot's disc and control body in pymunk's batch records."""
        ids = pmb.Buffer()
        pmb.get_space_bodies(self.world.space, pmb.BodyFields.BODY_ID, ids)
        order = {v: i for i, v in enumerate(memoryview(ids.int_buf()).cast("P").tolist())}
        self._n_bodies = len(order)
        disc = np.full(self.num_envs, -1, dtype=np.int64)
        ctrl = np.full(self.num_envs, -1, dtype=np.int64)
        for k, agent in self.world.agents.items():
            known = self._ids.get(k)
            if known is None or known[0] is not agent:
                known = self._ids[k] = (agent, agent.body.id, agent.control.id)
            disc[k] = order[known[1]]
            ctrl[k] = order[known[2]]
        self._disc_rows, self._ctrl_rows = disc, ctrl
        stride = max(self._layout.float_stride, self._state_layout.float_stride)
        # Room beyond the records, so pymunk never reallocates this (numpy's) storage.
        self._records = np.zeros(self._n_bodies * stride + 16)
        self._pm = pmb.Buffer()
        self._pm.set_float_buf(self._records)
        self._rows_dirty = False

    def _physics(self, rows: np.ndarray, v_phys: np.ndarray, w_phys: np.ndarray) -> np.ndarray:
        """The physics sub-steps of one control period for robots ``rows``; their (m, 6)
        disc states (x, y, angle, vx, vy, omega) after it."""
        if self._rows_dirty:
            self._refresh_rows()
        space = self.world.space
        pm, rec = self._pm, self._records
        lay = self._layout
        stride = lay.float_stride
        o_a = lay[pmb.BodyFields.ANGLE][0]
        o_v = lay[pmb.BodyFields.VELOCITY][0]
        o_w = lay[pmb.BodyFields.ANGULAR_VELOCITY][0]
        disc, ctrl = self._disc_rows[rows], self._ctrl_rows[rows]
        dts = self.envs[0]._dt_sub
        for _ in range(self.envs[0]._substeps):
            pm.clear()
            pmb.get_space_bodies(space, _DRIVE_FIELDS, pm)
            _drive_rows(rec, stride, o_a, o_v, o_w, disc, ctrl, v_phys, w_phys)
            pmb.set_space_bodies(space, _DRIVE_FIELDS, pm)
            space.step(dts)
        pm.clear()
        pmb.get_space_bodies(space, _STATE_FIELDS, pm)
        sl = self._state_layout
        st = sl.float_stride
        recs = rec[: self._n_bodies * st].reshape(self._n_bodies, st)[disc]
        p, a = sl[pmb.BodyFields.POSITION][0], sl[pmb.BodyFields.ANGLE][0]
        v, w = sl[pmb.BodyFields.VELOCITY][0], sl[pmb.BodyFields.ANGULAR_VELOCITY][0]
        return recs[:, [p, p + 1, a, v, v + 1, w]]

    def _step_robots(self, rows, acts, rewards, terminated, truncated, infos) -> None:
        """One control period of the robots ``rows`` (none of them resetting): the steps of
        :meth:`IndoorAGVEnv.step`, each compiled for all robots where it is arithmetic."""
        envs = self.envs
        robot = self.robot
        cfg = self.config
        K = self.num_envs
        m = len(rows)
        row_list = rows.tolist()
        v_now = self._v[rows]
        w_now = self._w[rows]
        v_new = np.empty(m)
        w_new = np.empty(m)
        # Eq. (20) (robot.accelerate of the mapped action), then the wheel slip.
        _commands(
            acts[rows].astype(np.float64),
            v_now,
            w_now,
            self.dt,
            robot.v_min,
            robot.v_max,
            robot.omega_max,
            robot.lin_acc,
            robot.lin_dec,
            robot.ang_acc,
            robot.ang_dec,
            v_new,
            w_new,
        )
        v_phys, w_phys = v_new, w_new
        if cfg.actuation_noise > 0:
            v_phys, w_phys = v_new.copy(), w_new.copy()
            for i, k in enumerate(row_list):
                slip = envs[k].np_random.normal(0.0, cfg.actuation_noise, 2)
                v, w = float(v_new[i]), float(w_new[i])
                half = 0.5 * robot.wheel_base * w
                right = (v + half) * (1.0 + slip[0])
                left = (v - half) * (1.0 + slip[1])
                v_phys[i] = 0.5 * (right + left)
                w_phys[i] = (right - left) / robot.wheel_base
        states = self._physics(rows, v_phys, w_phys)
        poses = np.empty((m, 3))
        poses[:, :2] = states[:, :2]
        _wrap_into(states[:, 2].copy(), poses[:, 2])
        # Contacts: a stalled robot's wheels turn no faster than its body moves.
        collided = np.zeros(m, dtype=bool)
        for i, k in enumerate(row_list):
            if envs[k]._contacts.take():
                collided[i] = True
                x, y, a, vx, vy, om = states[i].tolist()
                v_new[i], w_new[i] = robot.clip_command(vx * math.cos(a) + vy * math.sin(a), om)
        self._colls[rows] += collided
        self._v[rows] = v_new
        self._w[rows] = w_new
        self._steps[rows] += 1
        pose_list = poses.tolist()
        goal = self._goal[rows]
        dist = np.empty(m)
        for i, k in enumerate(row_list):
            pose = tuple(pose_list[i])
            envs[k]._traj.append(pose)
            # CPython's hypot (the single env's), not the C library's.
            dist[i] = math.hypot(goal[i, 0] - pose[0], goal[i, 1] - pose[1])
        # The scans and observations: compiled calls, then each robot's sensor noise.
        sensor = self.sensor
        n = self._n
        grid = self.grid
        ranges = np.empty((m, n))
        _scan_many(
            grid.cells,
            grid.resolution,
            grid.origin[0],
            grid.origin[1],
            poses,
            self._angles,
            sensor.max_range,
            sensor.min_range,
            ranges,
        )
        if sensor.noisy:
            for i, k in enumerate(row_list):
                sensor.corrupt(ranges[i], envs[k].np_random)
        points = np.empty((m, n, 2))
        hit = np.empty((m, n), dtype=np.bool_)
        _endpoints_many(poses, self._angles, ranges, sensor.max_range, points, hit)
        flat = np.empty((m, n + 5), dtype=np.float32)
        obs_type = envs[0]._obs_type
        _observe_many(
            ranges,
            poses,
            goal,
            dist,
            self._diag,
            v_new,
            w_new,
            np.float32(obs_type.inv_range),
            obs_type.v_scale,
            obs_type.omega_max,
            flat,
        )
        if isinstance(self._obs, dict):
            self._obs["scan"][rows] = flat[:, :n]
            self._obs["goal"][rows] = flat[:, n : n + 3]
            self._obs["velocity"][rows] = flat[:, n + 3 :]
        else:
            self._obs[rows] = flat
        # The reward terms (IndoorAGVEnv._reward_terms), in the same order of operations.
        g = self._geo.at(rows, poses[:, 0].copy(), poses[:, 1].copy())
        wts = envs[0]._w
        reached = dist < cfg.goal_tolerance
        terms = {
            "progress": wts.progress * (self._g[rows] - g),
            "time": np.full(m, -wts.time),
            "collision": np.where(collided, -wts.collision, 0.0),
            "goal": np.where(reached, wts.goal, 0.0),
        }
        if wts.clearance > 0:
            r, sd = robot.radius, wts.safety_distance
            ox, oy = grid.origin
            clear = np.empty(m)
            for i, (x, y, _) in enumerate(pose_list):
                c = point_clearance(grid.cells, grid.resolution, ox, oy, x, y, r + sd) - r
                clear[i] = -wts.clearance * max(0.0, 1.0 - c / sd)
            terms["clearance"] = clear
        self._g[rows] = g
        total = np.zeros(m)  # sum() starts from 0
        for value in terms.values():
            total = total + value
        rewards[rows] = total
        term = reached | (collided & envs[0]._terminate_on_collision)
        trunc = ~term & (self._steps[rows] >= self._max_steps[rows])
        terminated[rows] = term
        truncated[rows] = trunc
        # Infos (vector convention), then the final step's entries of the robots that ended.
        mask = np.zeros(K, dtype=bool)
        mask[rows] = True

        def full(values: np.ndarray) -> np.ndarray:
            out = np.zeros((K, *values.shape[1:]), dtype=values.dtype)
            out[rows] = values
            return out

        terms_info: dict[str, Any] = {}
        for name, value in terms.items():
            terms_info[name] = full(value)
            terms_info["_" + name] = mask.copy()
        for key, value in (
            ("pose", full(poses)),
            ("velocity", full(np.stack([v_new, w_new], axis=1))),
            ("reward_terms", terms_info),
            ("collision", full(collided)),
            ("distance_to_goal", full(dist)),
            ("geodesic_to_goal", full(g)),
            ("ranges", full(ranges)),
            ("scan_points", full(points)),
            ("scan_hit", full(hit)),
        ):
            infos[key] = value
            infos["_" + key] = mask.copy()
        for i in np.flatnonzero(term | trunc).tolist():
            k = row_list[i]
            env = envs[k]
            self._sync(k, ranges[i], points[i], hit[i])
            env._done = True
            end: dict[str, Any] = {}
            env._end_info(end, bool(reached[i]), bool(collided[i]))
            self._add_info(infos, end, k)
            self.world.remove(k)  # out of the space until its reset
            self._rows_dirty = True

    def _sync(self, k: int, ranges: np.ndarray, points: np.ndarray, hit: np.ndarray) -> None:
        """Write robot k's episode state back into its env (for its final metrics)."""
        env = self.envs[k]
        env._v = float(self._v[k])
        env._omega = float(self._w[k])
        env._g = float(self._g[k])
        env.steps = int(self._steps[k])
        env._collisions = int(self._colls[k])
        env._last_ranges, env._last_points, env._last_hit = ranges, points, hit

    # ----------------------------------------------------------------- helpers
    _POINT_KEYS = {"pose": 3, "velocity": 2, "start": 2, "goal": 2, "origin": 2}

    def _add_reset_info(self, infos: dict[str, Any], info: dict[str, Any], k: int) -> dict:
        """A reset's info into the vector infos, its points (pose, velocity, start, goal,
        origin) as float arrays (K, d) like the step infos' pose and velocity."""
        for key, d in self._POINT_KEYS.items():
            if key in info and key not in infos:
                infos[key] = np.zeros((self.num_envs, d))
        return self._add_info(infos, info, k)

    def _set_obs(self, k: int, obs: Any) -> None:
        if isinstance(self._obs, dict):
            for key, value in obs.items():
                self._obs[key][k] = value
        else:
            self._obs[k] = obs

    def _copy_obs(self) -> Any:
        if isinstance(self._obs, dict):
            return {key: value.copy() for key, value in self._obs.items()}
        return self._obs.copy()

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()

    def __getstate__(self) -> dict[str, Any]:
        raise TypeError(
            f"{ENV_ID} vector env: its robots share one pymunk world and cannot be pickled or"
            " copied; copy a single env, or build a new vector env"
        )

    def __repr__(self) -> str:
        return f"IndoorAGVVectorEnv({ENV_ID}, num_envs={self.num_envs}, map={self.grid!r})"
