"""planners.guidance (the guided observation of ``ppo-guided``), GuidedPolicy, far-corner
placement, and a tiny guided training run."""

from __future__ import annotations

import json
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import iacodwa_gym  # noqa: F401  (registers IndoorAGV-v0)
from iacodwa_gym.maps import OccupancyGrid
from iacodwa_gym.maps.corners import far_corners
from iacodwa_gym.maps.generators import generate
from iacodwa_gym.maps.grid import MapError
from iacodwa_gym.robot import get_preset
from iacodwa_gym.validation import ConfigError
from iacodwa_gym.wrappers import RandomMapEnv
from planners.guidance import (
    PATH_STEP,
    Guidance,
    GuidanceConfig,
    GuidedObservation,
    guided_observation,
    plan_path,
    resample,
    waypoint_features,
)

ROOT = Path(__file__).resolve().parents[1]
ROBOT = get_preset("qbot2e")


def _line(length: float = 10.0) -> np.ndarray:
    return resample(np.array([[0.0, 0.0], [length, 0.0]]))


# ------------------------------------------------------------------ the feature function


def test_features_are_in_the_robot_frame_and_scaled():
    cfg = GuidanceConfig(n_waypoints=4, spacing=1.0)
    pts = _line()
    ahead = waypoint_features(pts, 0, (0.0, 0.0, 0.0), cfg).reshape(-1, 2)
    np.testing.assert_allclose(ahead, [[0.25, 0], [0.5, 0], [0.75, 0], [1.0, 0]], atol=1e-6)
    # facing +y (left of the path's direction): the path lies to the right, y < 0
    right = waypoint_features(pts, 0, (0.0, 0.0, math.pi / 2), cfg).reshape(-1, 2)
    np.testing.assert_allclose(right[:, 0], 0.0, atol=1e-6)
    np.testing.assert_allclose(right[:, 1], -ahead[:, 0], atol=1e-6)
    # past the end of the path every waypoint is its last point (the goal)
    end = waypoint_features(pts, len(pts) - 1, (9.0, 0.0, 0.0), cfg).reshape(-1, 2)
    np.testing.assert_allclose(end, [[0.25, 0]] * 4, atol=1e-6)


def test_far_waypoints_are_clipped_to_the_bounds():
    cfg = GuidanceConfig(n_waypoints=2, spacing=0.5)
    f = waypoint_features(_line(), 0, (-50.0, 30.0, 0.3), cfg)
    assert f.dtype == np.float32 and np.all(np.abs(f) <= 1.0) and np.abs(f).max() == 1.0


@settings(max_examples=60, deadline=None)
@given(
    x=st.floats(-20, 20),
    y=st.floats(-20, 20),
    theta=st.floats(-10, 10),
    turn=st.floats(-math.pi, math.pi),
    index=st.integers(0, 200),
)
def test_features_are_bounded_and_invariant_under_a_rigid_motion(x, y, theta, turn, index):
    cfg = GuidanceConfig()
    path = np.array([[0.0, 0.0], [6.0, 0.0], [6.0, 8.0], [-3.0, 8.0]])
    pts = resample(path)
    index = min(index, len(pts) - 1)
    f = waypoint_features(pts, index, (x, y, theta), cfg)
    assert f.shape == (cfg.size,) and np.all(np.isfinite(f)) and np.all(np.abs(f) <= 1.0)
    # rotate the world by `turn` about the origin and shift it: the robot-frame view is the same
    c, s = math.cos(turn), math.sin(turn)
    rot = np.array([[c, -s], [s, c]])
    moved = pts @ rot.T + (2.0, -1.0)
    px, py = rot @ (x, y) + (2.0, -1.0)
    g = waypoint_features(moved, index, (px, py, theta + turn), cfg)
    np.testing.assert_allclose(g, f, atol=1e-4)


def test_resample_keeps_the_ends_and_the_step():
    pts = resample(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.55]]))
    np.testing.assert_allclose(pts[0], [0, 0])
    np.testing.assert_allclose(pts[-1], [1.0, 0.55])
    steps = np.hypot(*np.diff(pts, axis=0).T)
    assert np.all(steps <= PATH_STEP + 1e-9) and len(pts) == 17


def test_config_is_validated_and_names_unknown_keys():
    with pytest.raises(ConfigError, match="n_waypoints"):
        GuidanceConfig(n_waypoints=0)
    with pytest.raises(ConfigError, match="spacing"):
        GuidanceConfig(spacing=-1.0)
    with pytest.raises(ConfigError, match="spacin.*spacing"):
        GuidanceConfig.from_dict({"spacin": 1.0})
    cfg = GuidanceConfig.from_dict({"n_waypoints": 3, "spacing": 1})
    assert cfg.size == 6 and cfg.scale == 3.0 and GuidanceConfig.from_dict(cfg.to_dict()) == cfg


def _info(cells: np.ndarray, start, goal, theta: float = 0.0) -> dict:
    grid = OccupancyGrid(cells.astype(bool), 1.0)
    return {"grid": grid, "start": start, "goal": goal, "robot": ROBOT, "pose": (*start, theta)}


def test_path_goes_round_a_wall_and_the_projection_follows_it():
    cells = np.zeros((6, 6), dtype=bool)
    cells[0:5, 3] = True  # a wall from the top, open in the bottom row
    info = _info(cells, (0.5, 5.5), (5.5, 5.5))
    path, found = plan_path(info)
    assert found and np.allclose(path[0], (0.5, 5.5)) and np.allclose(path[-1], (5.5, 5.5))
    assert path[:, 1].min() < 1.0  # down to the opening
    guide = Guidance(GuidanceConfig(n_waypoints=2, spacing=0.5))
    f = guide.reset(info).reshape(-1, 2)
    assert np.all(f[:, 1] < -0.3)  # heading +x, the path goes down (diagonally): to the right
    # the goal side of the wall is near in a straight line, but far along the path: a pose
    # there does not move the projection past the window
    before = guide.index
    guide.update((4.5, 5.5, 0.0))
    assert guide.index - before <= math.ceil(guide.config.window / PATH_STEP)


def test_no_path_is_a_status_with_waypoints_to_the_goal():
    cells = np.zeros((5, 5), dtype=bool)
    cells[:, 2] = True  # a wall with no opening
    info = _info(cells, (0.5, 2.5), (4.5, 2.5))
    path, found = plan_path(info)
    assert not found and np.allclose(path, [(0.5, 2.5), (4.5, 2.5)])
    guide = Guidance()
    f = guide.reset(info).reshape(-1, 2)
    assert not guide.found and np.all(f[:, 0] > 0) and np.allclose(f[:, 1], 0.0, atol=1e-6)


def test_update_before_reset_is_a_clear_error():
    with pytest.raises(RuntimeError, match="before reset"):
        Guidance().update((0.0, 0.0, 0.0))


def test_guided_observation_appends_the_features():
    obs = np.arange(3, dtype=np.float32)
    out = guided_observation(obs, np.array([0.5, -0.5], np.float32))
    assert out.dtype == np.float32 and out.tolist() == [0, 1, 2, 0.5, -0.5]


# ------------------------------------------------------------------ far corners


def test_far_corners_on_an_open_map_are_opposite_corner_cells():
    grid = OccupancyGrid(np.zeros((10, 20), dtype=bool), 1.0)
    assert far_corners(grid, 0) == ((0.5, 0.5), (19.5, 9.5))
    assert far_corners(grid, 1) == ((19.5, 0.5), (0.5, 9.5))
    assert far_corners(grid, 3) == ((0.5, 9.5), (19.5, 0.5))
    with pytest.raises(MapError, match="corner must be 0..3"):
        far_corners(grid, 4)
    assert far_corners(OccupancyGrid(np.ones((3, 3), dtype=bool), 1.0), 0) is None


def test_far_corners_stay_in_the_largest_region():
    cells = np.zeros((10, 10), dtype=bool)
    cells[7, 0:3] = True
    cells[7:10, 2] = True  # a pocket at the bottom-left corner, cut off
    grid = OccupancyGrid(cells, 1.0)
    start, goal = far_corners(grid, 0, robot_radius=0.2)
    inflated = grid.inflate(0.2, outside_blocked=True)
    assert inflated.connected(start, goal)
    assert start != (0.5, 0.5) and goal == (9.5, 9.5)


def test_random_map_env_far_corner_episodes():
    env = RandomMapEnv(map=["rooms", "maze"], map_size=30, corner_fraction=1.0)
    for seed in range(3):
        _, info = env.reset(seed=seed)
        grid = info["grid"]
        pairs = [far_corners(grid, k, ROBOT.radius) for k in range(4)]
        assert (tuple(info["start"]), tuple(info["goal"])) in pairs
    # corner_fraction 0 draws nothing more: the episodes of a wrapper without the option
    a = RandomMapEnv(map="mixed", map_size=24)
    b = RandomMapEnv(map="mixed", map_size=24, corner_fraction=0.0)
    for seed in range(3):
        (_, ia), (_, ib) = a.reset(seed=seed), b.reset(seed=seed)
        assert ia["start"] == ib["start"] and ia["episode_seed"] == ib["episode_seed"]
    with pytest.raises(ValueError, match="corner_fraction"):
        RandomMapEnv(corner_fraction=1.5)


def test_far_corner_specs_are_unseen_maps_from_opposite_corners():
    from iacodwa_bench.far_corners import far_corner_specs

    specs = far_corner_specs("ppo-guided", ["caves"], [20, 30], range(3))
    assert [s.seed for s in specs] == [0, 1, 2, 0, 1, 2]
    s = specs[4]  # caves 30x30, seed 1: corner 1
    grid = generate("caves", np.random.default_rng(1), size=30, robot_radius=ROBOT.radius)
    assert np.array_equal(s.env_kwargs["map"].cells, grid.cells)
    assert (s.env_kwargs["start"], s.env_kwargs["goal"]) == far_corners(grid, 1, ROBOT.radius)


# ------------------------------------------------------------------ models (SB3)


sb3 = pytest.importorskip("stable_baselines3")


def _guided_env(**kwargs) -> gym.Env:
    return GuidedObservation(RandomMapEnv(map="mixed", map_size=24, **kwargs))


@pytest.fixture(scope="module")
def guided_model(tmp_path_factory):
    """An untrained PPO on the guided observation, exported in the safe format."""
    import torch

    from planners.learned import export_policy

    torch.set_num_threads(1)
    env = _guided_env()
    model = sb3.PPO("MlpPolicy", env, n_steps=64, batch_size=32, seed=0, device="cpu")
    path = tmp_path_factory.mktemp("guided") / "best_policy.json"
    export_policy(model, "ppo", path, guidance=GuidanceConfig().to_dict())
    return model, path


def test_safe_round_trip_acts_as_the_sb3_model(guided_model):
    from planners.learned import GuidedPolicy

    model, path = guided_model
    doc = json.loads(path.read_text())
    assert doc["guidance"] == GuidanceConfig().to_dict()
    assert doc["observation_space"]["shape"] == [
        gym.make("IndoorAGV-v0").observation_space.shape[0] + 10
    ]
    policy = GuidedPolicy(model=path)
    env = _guided_env(corner_fraction=1.0)
    obs, _ = env.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(20):
        want, _ = model.predict(obs, deterministic=True)
        got, _ = policy.policy.predict(obs, deterministic=True)
        np.testing.assert_allclose(got, want, atol=1e-6)
        obs, *_ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))


def test_wrapper_and_policy_see_the_same_observations(guided_model):
    from planners.learned import GuidedPolicy
    from planners.policy import PolicyFeed

    _, path = guided_model
    policy = GuidedPolicy(model=path)
    trained = _guided_env(corner_fraction=1.0)  # what training sees
    played = PolicyFeed(RandomMapEnv(map="mixed", map_size=24, corner_fraction=1.0), policy)
    for seed in (1, 2):
        a, _ = trained.reset(seed=seed)
        b, _ = played.reset(seed=seed)
        for step in range(150):
            np.testing.assert_array_equal(policy.model_input(b), a, err_msg=f"step {step}")
            action, _ = policy.predict(b)
            a, _, term, trunc, _ = trained.step(action)
            b, *_ = played.step(action)
            if term or trunc:
                break
        assert step > 5
        np.testing.assert_array_equal(policy.global_path, trained.guidance.path)


def test_registry_and_model_kinds_are_kept_apart(guided_model):
    from planners.learned import GuidedPolicy, ModelError
    from planners.policies import DESCRIPTIONS, ORIGIN, make_policy

    _, path = guided_model
    assert isinstance(make_policy("ppo-guided", model=path), GuidedPolicy)
    assert DESCRIPTIONS["ppo-guided"].startswith("ours") and ORIGIN["ppo-guided"] == "ours"
    with pytest.raises(ModelError, match="play it as ppo-guided"):
        make_policy("ppo", model=path)
    with pytest.raises(ModelError, match="not a guided model"):
        make_policy("ppo-guided", model=ROOT / "planners" / "models" / "ppo")
    policy = make_policy("ppo-guided", model=path)
    with pytest.raises(RuntimeError, match="before reset"):
        policy.predict(np.zeros(69, np.float32))
    assert policy.env_observation_space == gym.make("IndoorAGV-v0").observation_space


def test_tiny_guided_training_run_gives_a_loadable_model(tmp_path):
    import yaml

    from iacodwa_bench.commands import train as train_cli
    from iacodwa_bench.evaluation import evaluate
    from iacodwa_bench.far_corners import far_corner_specs
    from iacodwa_bench.train_config import DEFAULT_CONFIG_DIR, load_config
    from planners.learned import GuidedPolicy

    cfg = load_config("ppo", DEFAULT_CONFIG_DIR / "ppo-guided.yml")
    assert cfg.guidance == GuidanceConfig().to_dict() and cfg.env_kwargs["map"] == "mixed"
    doc = yaml.safe_load((DEFAULT_CONFIG_DIR / "ppo-guided.yml").read_text())
    doc["IndoorAGV-v0"].update(n_steps=64, batch_size=64, n_epochs=1)
    doc["IndoorAGV-v0"]["policy_kwargs"]["net_arch"] = [16]
    doc["IndoorAGV-v0"]["env_kwargs"]["map_size"] = 20
    config = tmp_path / "guided.yml"
    config.write_text(yaml.safe_dump(doc))
    out = tmp_path / "run"
    argv = ["--algo", "ppo", "--config", str(config), "--timesteps", "256", "--n-envs", "2",
            "--eval-freq", "256", "--eval-episodes", "1", "--out", str(out), "--no-progress",
            "--env-kwargs", "max_steps=100"]  # fmt: skip
    assert train_cli.main(argv) == 0
    saved = json.loads((out / "best_policy.json").read_text())
    assert saved["guidance"] == GuidanceConfig().to_dict()
    assert json.loads((out / "last_policy.json").read_text())["guidance"] == saved["guidance"]
    policy = GuidedPolicy(model=out)
    assert policy.path == out / "best_policy.json"
    spec = far_corner_specs("ppo-guided", ["rooms"], [20], [0], {"max_steps": 50},
                            {"model": str(out)})  # fmt: skip
    (episode,) = evaluate(spec)
    assert episode["policy"] == "ppo-guided" and len(episode["global_path"]) >= 2


def test_seed_curves_average_the_common_evaluations(tmp_path):
    from iacodwa_bench.training import plot_seed_curves

    runs = []
    for k, rates in enumerate(([0.0, 0.5, 1.0], [0.5, 0.5])):
        run = tmp_path / f"s{k}"
        run.mkdir()
        lines = ["timesteps,eval_success_rate"]
        lines += [f"{100 * (i + 1)},{r}" for i, r in enumerate(rates)]
        (run / "learning_curve.csv").write_text("\n".join(lines) + "\n")
        runs.append(run)
    out = plot_seed_curves(runs, tmp_path / "curves.png")
    assert out == {"timesteps": [100.0, 200.0], "mean": [0.25, 0.5], "min": [0.0, 0.5],
                   "max": [0.5, 0.5]}  # fmt: skip
    assert (tmp_path / "curves.png").stat().st_size > 1000


def test_shipped_guided_model_loads_and_plays_a_far_corner_episode():
    from iacodwa_bench.evaluation import evaluate
    from iacodwa_bench.far_corners import far_corner_specs
    from planners.learned import DEFAULT_MODEL_DIR, GuidedPolicy
    from planners.policies import make_policy

    folder = DEFAULT_MODEL_DIR / "ppo-guided"
    for name in ("best_policy.json", "best_policy.pt", "config.yml", "args.json",
                 "learning_curve.csv", "learning_curve.png"):  # fmt: skip
        assert (folder / name).is_file(), folder / name
    assert (folder / "best_policy.pt").stat().st_size < 1_000_000
    policy = make_policy("ppo-guided")
    assert isinstance(policy, GuidedPolicy) and policy.path == folder / "best_policy.json"
    assert policy.guidance_config == GuidanceConfig()
    # an open 20x20 rooms map from a far corner: the shipped model gets there without contact
    (episode,) = evaluate(far_corner_specs("ppo-guided", ["rooms"], [20], [0]))
    assert episode["success"] and not episode["collision"]


def test_far_corner_cli_aggregates_runs(tmp_path, capsys):
    from iacodwa_bench.commands import far_corners as cli

    paths = []
    for k, (ok, col) in enumerate(((1.0, 0.0), (0.5, 0.25))):
        row = {"family": "maze", "success_rate": ok, "collision_rate": col}
        paths.append(tmp_path / f"s{k}.json")
        paths[-1].write_text(json.dumps({"rows": [row]}))
    assert cli.main(["--aggregate", *map(str, paths)]) == 0
    out = capsys.readouterr().out
    assert "maze            2   75.0 [ 50.0, 100.0]         12.5 [  0.0,  25.0]" in out
    assert cli.main(["--aggregate", str(tmp_path / "missing.json")]) == 2


def test_seed_curves_join_a_run_and_its_continuation(tmp_path):
    from iacodwa_bench.training import plot_seed_curves

    parts = []
    for k, (t, r) in enumerate(((100, 0.5), (200, 1.0))):
        run = tmp_path / f"part{k}"
        run.mkdir()
        (run / "learning_curve.csv").write_text(f"timesteps,eval_success_rate\n{t},{r}\n")
        parts.append(run)
    out = plot_seed_curves([parts], tmp_path / "c.png")
    assert out["timesteps"] == [100.0, 200.0] and out["mean"] == [0.5, 1.0]


def test_far_corner_cli_stores_resumes_and_keeps_finished_files(tmp_path, capsys):
    from iacodwa_bench.commands import far_corners as cli

    store, out = tmp_path / "fc.sqlite", tmp_path / "fc.json"
    args = ["--policy", "astar-dwa", "--family", "rooms", "--sizes", "20", "--seeds", "2",
            "--store", str(store), "--no-progress"]  # fmt: skip
    assert cli.main([*args, "--json", str(out)]) == 0
    played = capsys.readouterr().out
    assert "astar-dwa     rooms           2/2" in played
    rows = json.loads(out.read_text())["rows"]
    assert [r["family"] for r in rows] == ["rooms", "all"] and rows[1]["episodes"] == 2
    # the finished file is not overwritten without --force
    assert cli.main([*args, "--json", str(out)]) == 2
    assert "exists; give --force" in capsys.readouterr().err
    # the table again from the store, nothing played
    assert cli.main([*args, "--from-store"]) == 0
    assert capsys.readouterr().out.splitlines()[1:] == played.splitlines()[1:-1]


def test_far_corner_cli_names_bad_arguments(tmp_path, capsys):
    from iacodwa_bench.commands import far_corners as cli

    with pytest.raises(SystemExit) as exit_:
        cli.main(["--policy", "dwa", "--model", str(tmp_path)])
    assert exit_.value.code == 2 and "--model is for a learned policy" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["--model", str(tmp_path / "none.json")])
    assert "--model: file not found" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["--from-store"])
    assert "--from-store needs --store FILE" in capsys.readouterr().err
