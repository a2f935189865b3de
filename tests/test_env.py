"""IndoorAGV-v0: registration, API checkers, determinism, physics, rewards, rendering, config."""

from __future__ import annotations

import copy
import gc
import math
import pickle
import subprocess
import sys
import types
import warnings

import gymnasium as gym
import numpy as np
import pytest

import iacodwa_gym  # noqa: F401  (registers IndoorAGV-v0)
from iacodwa_gym.config import EnvConfig
from iacodwa_gym.env import IndoorAGVEnv
from iacodwa_gym.maps import MapMeta, OccupancyGrid
from iacodwa_gym.maps.geodesic import geodesic_field, point_clearance
from iacodwa_gym.physics import build_static_geometry, merge_rectangles
from iacodwa_gym.robot import PAPER, QBOT2E, next_velocity
from iacodwa_gym.validation import ConfigError


def open_map(h: int = 10, w: int = 10, res: float = 1.0, **meta) -> OccupancyGrid:
    return OccupancyGrid(np.zeros((h, w), dtype=bool), res, (0.0, 0.0), MapMeta(**meta))


def wall_map() -> OccupancyGrid:
    """12 x 5 m with a wall along column 10 (x in [10, 11])."""
    cells = np.zeros((5, 12), dtype=bool)
    cells[:, 10] = True
    return OccupancyGrid(cells, 1.0)


def u_trap_map() -> OccupancyGrid:
    """A U-shaped trap opening away from the goal: straight-line shaping would lead into it."""
    cells = np.zeros((15, 15), dtype=bool)
    cells[3:12, 9] = True  # the trap's back wall, between start and goal
    cells[3, 4:10] = True
    cells[11, 4:10] = True
    return OccupancyGrid(cells, 1.0)


def same(a, b) -> bool:
    """Exact equality of observations / infos (arrays, dicts, tuples, floats, objects)."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b)
    if isinstance(a, OccupancyGrid):
        return np.array_equal(a.cells, b.cells) and a.resolution == b.resolution
    return a == b


def rollout(env, seed: int, n: int, action_seed: int = 0):
    rng = np.random.default_rng(action_seed)
    out = [env.reset(seed=seed)]
    for _ in range(n):
        step = env.step(rng.uniform(-1.2, 1.2, 2).astype(np.float32))
        out.append(step)
        if step[2] or step[3]:
            out.append(env.reset())
    return out


# --------------------------------------------------------------------- registration
def test_import_registers_and_module_prefix_works_without_import():
    assert "IndoorAGV-v0" in gym.registry
    code = (
        "import sys, gymnasium as gym\n"
        "env = gym.make('iacodwa_gym:IndoorAGV-v0')\n"
        "obs, info = env.reset(seed=0)\n"
        "assert 'iacodwa_gym' in sys.modules and obs.shape == env.observation_space.shape\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


# --------------------------------------------------------------------- API checkers
@pytest.mark.parametrize(
    "kwargs",
    [{}, {"observation": "dict"}, {"sensor": "kinect", "robot": "paper"}, {"map": "rooms"}],
)
def test_gymnasium_check_env_without_warnings(kwargs):
    from gymnasium.utils.env_checker import check_env

    env = gym.make("IndoorAGV-v0", render_mode="rgb_array", **kwargs)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=False)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("observation", ["flat", "dict"])
def test_sb3_check_env_without_warnings(observation):
    from stable_baselines3.common.env_checker import check_env

    env = IndoorAGVEnv(observation=observation)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    assert [str(w.message) for w in caught] == []


def test_spaces():
    env = IndoorAGVEnv(n_beams=32)
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    box = env.observation_space
    assert box.shape == (37,) and box.dtype == np.float32
    assert np.isfinite(box.low).all() and np.isfinite(box.high).all()
    d = IndoorAGVEnv(observation="dict", n_beams=32).observation_space
    assert set(d.spaces) == {"scan", "goal", "velocity"}
    assert d["scan"].shape == (32,) and d["goal"].shape == (3,) and d["velocity"].shape == (2,)
    obs, _ = env.reset(seed=1)
    for _ in range(100):
        assert box.contains(obs)
        obs, *_ = env.step(env.action_space.sample())


# --------------------------------------------------------------------- determinism, copies
@pytest.mark.parametrize(
    "kwargs",
    [{}, {"actuation_noise": 0.05, "sensor_noise": 0.02, "dropout": 0.1, "map": "caves"}],
)
def test_seeded_rollout_is_deterministic(kwargs):
    a = rollout(IndoorAGVEnv(**kwargs), seed=11, n=200)
    b = rollout(IndoorAGVEnv(**kwargs), seed=11, n=200)
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert same(x, y)
    c = rollout(IndoorAGVEnv(**kwargs), seed=12, n=200)
    assert not all(same(x, y) for x, y in zip(a, c))


def test_pickle_and_deepcopy_continue_identically():
    env = IndoorAGVEnv(map=wall_map(), start=(1.5, 2.5, 0.0), goal=(8.5, 2.5), sensor_noise=0.01)
    env.reset(seed=3)
    for _ in range(20):
        env.step(np.array([0.5, 0.1], np.float32))
    clones = [pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]
    actions = np.random.default_rng(0).uniform(-1, 1, (40, 2)).astype(np.float32)
    ref = [env.step(a) for a in actions]
    for clone in clones:
        got = [clone.step(a) for a in actions]
        for x, y in zip(ref, got):
            assert same(x, y)
        assert np.array_equal(clone.trajectory, env.trajectory)


def test_make_vec_sync_and_async():
    for mode in ("sync", "async"):
        envs = gym.make_vec("IndoorAGV-v0", num_envs=2, vectorization_mode=mode)
        try:
            obs, info = envs.reset(seed=[1, 2])
            assert obs.shape == (2, envs.single_observation_space.shape[0])
            assert not np.array_equal(obs[0], obs[1])  # two seeds, two headings
            assert info["pose"].shape == (2,) and len(info["pose"][0]) == 3
            for _ in range(30):
                obs, rew, term, trunc, info = envs.step(envs.action_space.sample())
            assert obs.dtype == np.float32 and rew.shape == (2,)
        finally:
            envs.close()


def test_sb3_subproc_vec_env():
    from stable_baselines3.common.vec_env import SubprocVecEnv

    def make():
        return gym.make("iacodwa_gym:IndoorAGV-v0")

    venv = SubprocVecEnv([make, make], start_method="fork")  # fork: no torch re-import
    try:
        venv.seed(5)
        obs = venv.reset()
        assert obs.shape == (2, 69)
        for _ in range(20):
            obs, rew, done, infos = venv.step(np.zeros((2, 2), np.float32))
        assert all("pose" in i for i in infos)
    finally:
        venv.close()


def test_step_info_ranges_and_scan_points_match_the_observation():
    env = IndoorAGVEnv(map=wall_map(), start=(7.5, 2.5, 0.3), goal=(1.5, 2.5), n_beams=90)
    obs, info = env.reset(seed=0)
    for _ in range(3):
        ranges, points, hit = info["ranges"], info["scan_points"], info["scan_hit"]
        np.testing.assert_allclose(obs[:90], ranges / env.sensor.max_range, rtol=1e-6)
        assert points.shape == (90, 2) and hit.dtype == bool
        np.testing.assert_array_equal(hit, ranges < env.sensor.max_range)
        assert 10 < hit.sum() < 90
        x, y, th = info["pose"]
        a = th + env.sensor.angles
        np.testing.assert_allclose(
            points, np.stack([x + ranges * np.cos(a), y + ranges * np.sin(a)], 1)
        )
        # Every hit point is on an obstacle's boundary: blocked just beyond it.
        beyond = points[hit] + 1e-6 * np.stack([np.cos(a[hit]), np.sin(a[hit])], 1)
        assert env.grid.is_blocked(beyond).all()
        obs, _, _, _, info = env.step(np.array([0.0, 1.0], np.float32))


# --------------------------------------------------------------------- physics
@pytest.mark.parametrize("robot", [QBOT2E, PAPER])
def test_driving_into_a_wall_stops_at_the_wall(robot):
    env = IndoorAGVEnv(
        map=wall_map(),
        robot=robot,
        start=(1.5, 2.5, 0.0),
        goal=(1.5, 0.8),
        on_collision="continue",
        max_steps=400,
    )
    env.reset(seed=0)
    gaps, hits = [], []
    for _ in range(400):
        _, _, term, trunc, info = env.step(np.array([1.0, 0.0], np.float32))
        gaps.append(10.0 - info["pose"][0])
        hits.append(info["collision"])
        if term or trunc:
            break
    gaps = np.array(gaps)
    # The centre never gets nearer than the radius (up to one sub-step of travel) ...
    assert gaps.min() >= 0.9 * robot.radius
    # ... and it does reach the wall, is reported in contact and is stalled there.
    assert gaps[-1] == pytest.approx(robot.radius, abs=0.01)
    assert hits[-1] and any(hits) and not hits[0]
    assert info["velocity"][0] == pytest.approx(0.0, abs=0.05)
    assert info["reward_terms"]["collision"] < 0
    # In the default mode the first contact ends the episode.
    env = IndoorAGVEnv(map=wall_map(), robot=robot, start=(7.5, 2.5, 0.0), goal=(1.5, 0.8))
    env.reset(seed=0)
    for _ in range(400):
        _, _, term, trunc, info = env.step(np.array([1.0, 0.0], np.float32))
        if term or trunc:
            break
    assert term and not trunc and info["reason"] == "collision" and not info["is_success"]
    assert info["metrics"]["collision"] and 10.0 - info["pose"][0] >= 0.9 * robot.radius


def test_velocity_follows_the_acceleration_limits():
    env = IndoorAGVEnv(map=open_map(), start=(1.5, 5.0, 0.0), goal=(8.5, 5.0), robot="paper")
    env.reset(seed=0)
    v = w = 0.0
    for a in ([1.0, 1.0], [1.0, -1.0], [-1.0, 0.3], [0.2, 0.0]):
        v_cmd, w_cmd = env.robot.action_to_command(a)
        _, _, _, _, info = env.step(np.array(a, np.float32))
        v, w = next_velocity(env.robot, v, w, v_cmd, w_cmd, env.dt)
        assert info["velocity"] == (pytest.approx(v), pytest.approx(w))


def test_scripted_controller_reaches_the_goal():
    env = IndoorAGVEnv(map=open_map(12, 12), start=(1.5, 1.5, 0.0), goal=(9.5, 10.5))
    obs, info = env.reset(seed=0)
    gx, gy = info["goal"]
    for _ in range(env.max_steps):
        x, y, th = info["pose"]
        bearing = math.atan2(gy - y, gx - x) - th
        bearing = (bearing + math.pi) % (2 * math.pi) - math.pi
        w = np.clip(2.0 * bearing / env.robot.omega_max, -1, 1)
        a = np.array([1.0 if abs(bearing) < 0.5 else -1.0, w], np.float32)
        obs, rew, term, trunc, info = env.step(a)
        if term or trunc:
            break
    assert term and info["reason"] == "goal" and info["is_success"]
    assert info["reward_terms"]["goal"] == env.config.reward_weights.goal
    assert math.dist(info["pose"][:2], env.goal) < env.config.goal_tolerance
    m = info["metrics"]
    assert m["success"] and m["steps"] == env.steps and m["path_length"] > 10.0
    traj = env.unwrapped.trajectory
    assert traj.shape == (env.steps + 1, 3)
    np.testing.assert_allclose(traj[0, :2], [1.5, 1.5])
    np.testing.assert_allclose(traj[-1], info["pose"])


def test_timeout_truncates_with_reason():
    env = IndoorAGVEnv(map=open_map(), start=(1.5, 5.0, 0.0), goal=(8.5, 5.0), max_steps=7)
    env.reset(seed=0)
    for i in range(7):
        _, _, term, trunc, info = env.step(np.array([-1.0, 0.0], np.float32))
        assert not term and trunc == (i == 6)
    assert info["reason"] == "timeout" and not info["is_success"] and "metrics" in info


def test_default_time_budget_formula():
    env = IndoorAGVEnv(map=open_map(), start=(1.5, 5.0, 0.0), goal=(8.5, 5.0))
    env.reset(seed=0)
    r, g = env.robot, env.geodesic.at(1.5, 5.0)
    budget = env.config.time_budget_factor * (
        g / r.v_max + math.pi / r.omega_max + r.v_max / r.lin_acc
    )
    assert env.max_steps == math.ceil(budget / env.dt - 1e-9)
    assert g == pytest.approx(7.0, abs=0.03)


# --------------------------------------------------------------------- rewards, geodesic
def test_reward_is_the_sum_of_named_terms_and_progress_is_geodesic():
    env = IndoorAGVEnv(
        map=open_map(),
        start=(1.5, 5.0, 0.0),
        goal=(8.5, 5.0),
        reward_weights={"clearance": 0.5, "time": 0.02},
    )
    env.reset(seed=0)
    g0 = env.geodesic.at(1.5, 5.0)
    total = 0.0
    for _ in range(30):
        _, rew, _, _, info = env.step(np.array([1.0, 0.0], np.float32))
        terms = info["reward_terms"]
        assert set(terms) == {"progress", "time", "collision", "goal", "clearance"}
        assert rew == pytest.approx(sum(terms.values()))
        assert terms["time"] == -0.02
        total += terms["progress"]
    assert total == pytest.approx(g0 - info["geodesic_to_goal"])
    assert total > 0.5  # it drove towards the goal
    # Near a wall the clearance penalty is active.
    env = IndoorAGVEnv(
        map=wall_map(),
        start=(9.7, 2.5, math.pi / 2),
        goal=(1.5, 2.5),
        reward_weights={"clearance": 1.0},
    )
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([-1.0, 0.0], np.float32))
    assert info["reward_terms"]["clearance"] < -0.1


def test_geodesic_field_goes_around_walls():
    grid = u_trap_map()
    goal = (13.5, 7.5)
    geo = geodesic_field(grid, goal, QBOT2E.radius)
    steps = 0.05 * np.array(
        [[1, 0], [-1, 0], [0, 1], [0, -1], [0.7, 0.7], [-0.7, 0.7], [0.7, -0.7], [-0.7, -0.7]]
    )
    # Starts inside the trap (off its symmetry axis, where the field has a ridge).
    for start in [(6.5, 6.2), (6.5, 8.9), (5.0, 5.0), (8.2, 10.3)]:
        # Out of the trap's mouth (x = 4) and around an arm: far longer than straight.
        assert geo.at(*start) > math.dist(start, goal) + 6.0
        # Following the field downhill leaves through the mouth and ends at the goal.
        p = np.array(start)
        for _ in range(1000):
            values = [geo.at(*(p + d)) for d in steps]
            k = int(np.argmin(values))
            if values[k] >= geo.at(*p):
                break
            p = p + steps[k]
            assert not grid.is_blocked(p)
        assert math.dist(p, goal) < 0.1
    # Free space: close to the straight distance (8-connected Dijkstra: within 8 %).
    free = geodesic_field(open_map(), (8.5, 8.5), 0.1)
    d = math.dist((1.5, 1.5), (8.5, 8.5))
    assert d - 0.05 <= free.at(1.5, 1.5) <= 1.09 * d
    assert free.at(8.5, 8.5) <= 0.1 / math.sqrt(2) + 1e-9  # bilinear between sample centres
    straight = geodesic_field(open_map(), (8.5, 5.0), 0.1)
    assert straight.at(1.5, 5.0) == pytest.approx(7.0, abs=0.03)


def test_point_clearance_is_exact():
    grid = wall_map()
    c = point_clearance(grid.cells, 1.0, 0.0, 0.0, 9.3, 2.5, 5.0)
    assert c == pytest.approx(0.7)
    c = point_clearance(grid.cells, 1.0, 0.0, 0.0, 4.0, 0.3, 5.0)
    assert c == pytest.approx(0.3)  # the map's edge
    assert point_clearance(grid.cells, 1.0, 0.0, 0.0, 10.5, 2.5, 5.0) == 0.0
    assert point_clearance(grid.cells, 1.0, 0.0, 0.0, 4.0, 2.5, 0.5) == 0.5  # capped


# --------------------------------------------------------------------- static geometry
def test_merge_rectangles_covers_blocked_cells_exactly():
    rng = np.random.default_rng(0)
    cells = rng.random((30, 40)) < 0.35
    cells[5:15, 10:30] = True
    rects = merge_rectangles(cells)
    cover = np.zeros(cells.shape, dtype=int)
    for r0, c0, r1, c1 in rects:
        cover[r0:r1, c0:c1] += 1
    assert np.array_equal(cover, cells.astype(int))  # exact and disjoint
    assert len(rects) < 0.6 * cells.sum()
    assert len(merge_rectangles(np.ones((7, 9), dtype=bool))) == 1
    assert len(merge_rectangles(np.zeros((7, 9), dtype=bool))) == 0


def test_fresh_space_every_reset_with_merged_boxes_and_walls():
    import pymunk

    grid = wall_map()
    env = IndoorAGVEnv(map=grid, start=(1.5, 2.5), goal=(8.5, 2.5))
    env.reset(seed=0)
    first = env.space
    shapes = list(first.shapes)
    assert len(shapes) == 1 + 1 + 4  # the robot, the wall column as one box, four edge walls
    env.reset(seed=1)
    assert env.space is not first and first.gravity == (0.0, 0.0)
    space = pymunk.Space()
    assert build_static_geometry(space, grid) == 5


# --------------------------------------------------------------------- reset, maps, options
def test_reset_info_carries_what_a_planner_needs():
    env = IndoorAGVEnv()
    obs, info = env.reset(seed=0)
    for key in ("grid", "resolution", "origin", "start", "goal", "robot", "pose", "velocity"):
        assert key in info
    grid = info["grid"]
    assert isinstance(grid, OccupancyGrid) and info["resolution"] == grid.resolution
    assert info["robot"] is QBOT2E and info["velocity"] == (0.0, 0.0)
    assert info["pose"][:2] == info["start"]
    assert grid.meta.start is None or info["start"] == tuple(grid.meta.start)


def test_start_goal_options_and_sampling():
    grid = open_map(8, 8)
    env = IndoorAGVEnv(map=grid, min_start_goal_distance=3.0)
    _, i1 = env.reset(seed=1)
    _, i2 = env.reset(seed=1)
    _, i3 = env.reset(seed=2)
    assert (i1["start"], i1["goal"]) == (i2["start"], i2["goal"])
    assert (i1["start"], i1["goal"]) != (i3["start"], i3["goal"])
    for info in (i1, i3):
        assert math.dist(info["start"], info["goal"]) >= 3.0
    _, info = env.reset(seed=0, options={"start": (2.5, 2.5, 1.0), "goal": (6.5, 6.5)})
    assert info["start"] == (2.5, 2.5) and info["goal"] == (6.5, 6.5) and info["pose"][2] == 1.0
    _, info = env.reset(seed=0, options={"goal": (6.5, 6.5)})
    assert info["goal"] == (6.5, 6.5) and math.dist(info["start"], info["goal"]) >= 3.0
    _, info = env.reset(seed=0, options={"map": wall_map()})
    assert info["grid"].shape == (5, 12)
    # Connected on the robot's configuration space: never across the wall.
    for s in range(10):
        _, info = env.reset(seed=s, options={"map": wall_map()})
        assert (info["start"][0] < 10) == (info["goal"][0] < 10)


def test_generator_family_draws_a_map_per_episode():
    env = IndoorAGVEnv(map="rectangles", map_size=16)
    _, a = env.reset(seed=4)
    _, b = env.reset(seed=5)
    _, c = env.reset(seed=4)
    assert a["grid"].shape == (16, 16)
    assert not np.array_equal(a["grid"].cells, b["grid"].cells)
    assert np.array_equal(a["grid"].cells, c["grid"].cells) and a["start"] == c["start"]


# --------------------------------------------------------------------- validation
def test_unknown_keyword_names_it_and_lists_the_valid_ones():
    with pytest.raises(ConfigError) as err:
        gym.make("IndoorAGV-v0", n_beam=10)
    msg = str(err.value)
    assert "'n_beam'" in msg and "n_beams" in msg and "goal_tolerance" in msg
    assert set(EnvConfig.keywords()) >= {
        "map",
        "start",
        "goal",
        "robot",
        "sensor",
        "n_beams",
        "max_range",
        "dt",
        "goal_tolerance",
        "render_mode",
    }


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"dt": -0.1}, "dt"),
        ({"dt": 5.0}, "dt"),
        ({"goal_tolerance": 0.0}, "goal_tolerance"),
        ({"n_beams": 0}, "n_beams"),
        ({"n_beams": 2.5}, "n_beams"),
        ({"max_range": -1.0}, "max_range"),
        ({"observation": "image"}, "observation"),
        ({"on_collision": "bounce"}, "on_collision"),
        ({"robot": "roomba"}, "robot"),
        ({"robot": {"v_max": -1}}, "v_max"),
        ({"sensor": "sonar"}, "sensor"),
        ({"reward_weights": {"progres": 1.0}}, "progres"),
        ({"reward_weights": {"goal": -1.0}}, "goal"),
        ({"dropout": 1.5}, "dropout"),
        ({"map": 42}, "map"),
        ({"map": "no_such_map"}, "no_such_map"),
        ({"map_size": 2}, "map_size"),
        ({"start": (1.0, math.nan)}, "start"),
        ({"goal": (1.0, 2.0, 3.0)}, "goal"),
        ({"render_mode": "ansi"}, "render_mode"),
        ({"max_steps": 0}, "max_steps"),
    ],
)
def test_out_of_range_keywords_are_errors_naming_them(kwargs, match):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gym.make's own warning about render_mode="ansi"
        with pytest.raises(ConfigError, match=match):
            gym.make("IndoorAGV-v0", **kwargs)


def test_bad_start_goal_and_options_are_clear_errors():
    env = IndoorAGVEnv(map=wall_map(), start=(10.5, 2.5), goal=(1.5, 2.5))
    with pytest.raises(ConfigError, match="start.*blocked"):
        env.reset(seed=0)
    env = IndoorAGVEnv(map=wall_map(), start=(9.9, 2.5), goal=(1.5, 2.5))
    with pytest.raises(ConfigError, match="start.*from an obstacle"):
        env.reset(seed=0)
    env = IndoorAGVEnv(map=wall_map(), start=(1.5, 2.5), goal=(11.5, 2.5))
    with pytest.raises(ConfigError, match="not connected"):
        env.reset(seed=0)
    env = IndoorAGVEnv(map=wall_map())
    with pytest.raises(ConfigError, match="unknown reset option .goall.*valid: map, start, goal"):
        env.reset(seed=0, options={"goall": (1, 1)})


def test_actions_nan_raise_and_out_of_range_clip():
    env = IndoorAGVEnv(map=open_map(), start=(1.5, 5.0, 0.0), goal=(8.5, 5.0))
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2, np.float32))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([math.nan, 0.0], np.float32))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([0.0, -math.inf]))
    with pytest.raises(ValueError, match="two"):
        env.step(np.zeros(3))
    a = rollout(IndoorAGVEnv(map=open_map(), start=(1.5, 5.0, 0.0), goal=(8.5, 5.0)), 0, 0)
    big = IndoorAGVEnv(map=open_map(), start=(1.5, 5.0, 0.0), goal=(8.5, 5.0))
    ref = IndoorAGVEnv(map=open_map(), start=(1.5, 5.0, 0.0), goal=(8.5, 5.0))
    big.reset(seed=0)
    ref.reset(seed=0)
    assert a
    for _ in range(5):
        assert same(big.step(np.array([5.0, -9.0])), ref.step(np.array([1.0, -1.0], np.float32)))


# --------------------------------------------------------------------- rendering
def test_rgb_array_frames_show_the_scene():
    env = IndoorAGVEnv(
        map=open_map(), start=(1.5, 5.0, 0.0), goal=(8.5, 5.0), render_mode="rgb_array"
    )
    env.reset(seed=0)
    f0 = env.render()
    assert f0.dtype == np.uint8 and f0.ndim == 3 and f0.shape[2] == 3 and f0.shape[0] >= 300
    scale = f0.shape[0] / 10  # pixels per metre
    robot_px = f0[int((10 - 5.0) * scale), int((1.5 - 0.1) * scale)]  # behind the heading line
    assert robot_px[0] > 150 and robot_px[1] < 100  # red robot
    goal_px = f0[int((10 - 5.0) * scale), int(8.5 * scale)]
    assert goal_px[1] > goal_px[0]  # green goal marker
    for _ in range(20):
        env.step(np.array([1.0, 0.5], np.float32))
    env.set_overlay(path=[(1.5, 5.0), (5.0, 8.0), (8.5, 5.0)], key_nodes=[(5.0, 8.0)])
    f1 = env.render()
    assert f1.shape == f0.shape and not np.array_equal(f0, f1)
    blue = (f1[..., 2] > 180) & (f1[..., 0] < 100)
    assert blue.sum() > 50  # the global path overlay
    with pytest.raises(ValueError, match="path"):
        env.set_overlay(path=[1, 2, 3])


def test_human_mode_renders_without_display(monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    env = IndoorAGVEnv(map=open_map(), start=(1.5, 5.0), goal=(8.5, 5.0), render_mode="human")
    env.reset(seed=0)
    assert env.render() is None
    env.step(np.array([1.0, 0.0], np.float32))
    assert env._renderer is not None and env._renderer.fig is not None
    env.close()
    assert env._renderer is None


def test_record_video_gets_frames(tmp_path, monkeypatch):
    frames: list = []

    class FakeClip:
        def __init__(self, images, fps):
            frames.extend(images)
            self.fps = fps

        def write_videofile(self, path, logger=None):
            open(path, "wb").close()

    for name in ("moviepy", "moviepy.video", "moviepy.video.io"):
        monkeypatch.setitem(sys.modules, name, types.ModuleType(name))
    clip_mod = types.ModuleType("moviepy.video.io.ImageSequenceClip")
    clip_mod.ImageSequenceClip = FakeClip
    monkeypatch.setitem(sys.modules, "moviepy.video.io.ImageSequenceClip", clip_mod)
    from gymnasium.wrappers import RecordVideo

    env = RecordVideo(
        gym.make("IndoorAGV-v0", render_mode="rgb_array"),
        str(tmp_path / "videos"),
        episode_trigger=lambda e: True,
    )
    env.reset(seed=0)
    for _ in range(15):
        _, _, term, trunc, _ = env.step(np.array([0.5, 0.2], np.float32))
        if term or trunc:
            break
    env.close()
    assert len(frames) >= 10
    assert all(f.dtype == np.uint8 and f.shape == frames[0].shape for f in frames)


# --------------------------------------------------------------------- soak
@pytest.mark.slow
def test_soak_random_steps_without_memory_growth():
    import tracemalloc

    env = gym.make("IndoorAGV-v0", map="paper_50x50" if _has_map("paper_50x50") else None)
    rng = np.random.default_rng(0)
    env.reset(seed=0)

    def run(n: int) -> int:
        episodes = 0
        actions = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        for a in actions:
            obs, rew, term, trunc, info = env.step(a)
            assert np.isfinite(obs).all() and math.isfinite(rew)
            if term or trunc:
                env.reset()
                episodes += 1
        return episodes

    run(10_000)
    tracemalloc.start()
    gc.collect()  # pymunk objects hold reference cycles: count live memory only
    before = tracemalloc.take_snapshot()
    episodes = run(45_000)
    gc.collect()
    middle = tracemalloc.take_snapshot()
    episodes += run(45_000)
    gc.collect()
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    first = sum(s.size_diff for s in middle.compare_to(before, "filename"))
    total = sum(s.size_diff for s in after.compare_to(before, "filename"))
    assert episodes > 100
    # Bytes: one leaked space or trajectory per episode would add megabytes.
    assert total < 1_000_000
    assert total - first < 500_000  # and the second half adds nothing to speak of


def _has_map(name: str) -> bool:
    try:
        from iacodwa_gym.maps import load_map

        load_map(name)
        return True
    except Exception:  # noqa: BLE001
        return False
