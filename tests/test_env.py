"""IndoorAGV-v0 (:mod:`iacodwa_gym.env`): registration, API checkers, determinism, the step
(velocity limits, goal, timeout, rewards), reset and its options, bad input, soak.

The physics, config, observation types and rendering have their own test modules."""

from __future__ import annotations

import copy
import gc
import math
import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest

import iacodwa_gym  # noqa: F401  (registers IndoorAGV-v0)
from iacodwa_gym.env import IndoorAGVEnv
from iacodwa_gym.maps import OccupancyGrid
from iacodwa_gym.robot import QBOT2E, next_velocity
from iacodwa_gym.validation import ConfigError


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


def test_pickle_and_deepcopy_continue_identically(wall_map):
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


def test_step_info_ranges_and_scan_points_match_the_observation(wall_map):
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


# --------------------------------------------------------------------- step: drive, goal, time
def test_velocity_follows_the_acceleration_limits(open_map):
    env = IndoorAGVEnv(map=open_map(), start=(1.5, 5.0, 0.0), goal=(8.5, 5.0), robot="paper")
    env.reset(seed=0)
    v = w = 0.0
    for a in ([1.0, 1.0], [1.0, -1.0], [-1.0, 0.3], [0.2, 0.0]):
        v_cmd, w_cmd = env.robot.action_to_command(a)
        _, _, _, _, info = env.step(np.array(a, np.float32))
        v, w = next_velocity(env.robot, v, w, v_cmd, w_cmd, env.dt)
        assert info["velocity"] == (pytest.approx(v), pytest.approx(w))


def test_scripted_controller_reaches_the_goal(open_map):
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


def test_timeout_truncates_with_reason(open_map):
    env = IndoorAGVEnv(map=open_map(), start=(1.5, 5.0, 0.0), goal=(8.5, 5.0), max_steps=7)
    env.reset(seed=0)
    for i in range(7):
        _, _, term, trunc, info = env.step(np.array([-1.0, 0.0], np.float32))
        assert not term and trunc == (i == 6)
    assert info["reason"] == "timeout" and not info["is_success"] and "metrics" in info


def test_default_time_budget_formula(open_map):
    env = IndoorAGVEnv(map=open_map(), start=(1.5, 5.0, 0.0), goal=(8.5, 5.0))
    env.reset(seed=0)
    r, g = env.robot, env.geodesic.at(1.5, 5.0)
    budget = env.config.time_budget_factor * (
        g / r.v_max + math.pi / r.omega_max + r.v_max / r.lin_acc
    )
    assert env.max_steps == math.ceil(budget / env.dt - 1e-9)
    assert g == pytest.approx(7.0, abs=0.03)


# --------------------------------------------------------------------- rewards
def test_reward_is_the_sum_of_named_terms_and_progress_is_geodesic(open_map, wall_map):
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


def test_start_goal_options_and_sampling(open_map, wall_map):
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


# --------------------------------------------------------------------- bad input
def test_bad_start_goal_and_options_are_clear_errors(wall_map):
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


def test_actions_nan_raise_and_out_of_range_clip(open_map):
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


# ------------------------------------------------------------------ copies and misuse (#14)
def _drive_into_the_wall(wall_map):
    env = IndoorAGVEnv(
        map=wall_map(),
        start=(8.8, 2.5, 0.0),
        goal=(1.5, 2.5),
        max_steps=500,
        sensor_noise=0.01,
        actuation_noise=0.05,
        on_collision="continue",
    )
    env.reset(seed=5)
    for _ in range(80):
        *_, info = env.step(np.array([1.0, 0.0], np.float32))
        if info["collision"]:
            break
    assert info["collision"], "the robot should be pressed against the wall"
    return env


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_copy_taken_at_a_wall_contact_continues_exactly(wall_map, how):
    env = _drive_into_the_wall(wall_map)
    clone = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    rng = np.random.default_rng(1)
    actions = np.vstack([np.tile([1.0, 0.3], (20, 1)), rng.uniform(-1, 1, (30, 2))])
    for a in actions.astype(np.float32):
        ref, got = env.step(a), clone.step(a)
        assert same(ref, got)
        assert ref[4]["pose"] == got[4]["pose"]
    assert np.array_equal(clone.trajectory, env.trajectory)


def test_step_after_the_episode_ended_is_an_error(wall_map):
    env = IndoorAGVEnv(map=wall_map(), start=(1.5, 2.5, 0.0), goal=(8.5, 2.5), max_steps=3)
    env.reset(seed=0)
    for _ in range(3):
        *_, trunc, _ = env.step(np.zeros(2, np.float32))
    assert trunc
    with pytest.raises(RuntimeError, match="episode has ended.*call reset"):
        env.step(np.zeros(2, np.float32))
    env.reset(seed=0)
    env.step(np.zeros(2, np.float32))  # a reset starts a new episode


@pytest.mark.parametrize(
    "action", ["12", b"12", {"a": 1}, {0: 0.1, 1: 0.2}, [[0.1, 0.2]], [0.1], [True, False], None]
)
def test_malformed_actions_name_the_action_space(action):
    env = IndoorAGVEnv(map="aco_classic_20x20")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2,\) in the action space Box\(-1\.0, 1\.0"):
        env.step(action)


def test_actions_as_lists_tuples_and_int_arrays_still_work():
    a, b = IndoorAGVEnv(map="aco_classic_20x20"), IndoorAGVEnv(map="aco_classic_20x20")
    a.reset(seed=0)
    b.reset(seed=0)
    for act in ([0.5, -0.25], (0.5, -0.25)):
        assert same(a.step(np.array(act, np.float64)), b.step(act))
    assert same(a.step(np.array([1, 0])), b.step([1, 0]))


@pytest.mark.parametrize(
    "options, message",
    [
        ("map=caves", "reset options must be a dict"),
        ([("start", 1)], "must be a dict"),
        ({"strat": (1, 1)}, "unknown reset option 'strat'"),
    ],
)
def test_bad_reset_options_are_named(options, message):
    env = IndoorAGVEnv(map="aco_classic_20x20")
    with pytest.raises(ConfigError, match=message):
        env.reset(seed=0, options=options)
